//! The `.ctrln` front-end: lexer, parser, name resolution, type checking and elaboration into
//! a [`Model`]. Grammar and semantics: `docs/language.md`.

use crate::error::Result;
use crate::model::Model;

/// Parse, check and elaborate a `.ctrln` text. `name` is used in diagnostics.
pub fn parse_model(name: &str, text: &str) -> Result<Model> {
    let _ = (name, text);
    todo!("lang front-end")
}

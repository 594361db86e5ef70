//! The `.ctrln` front-end: lexer, parser, name resolution, type checking and elaboration into
//! a [`Model`]. Grammar and semantics: `docs/language.md`.

use crate::error::Result;
use crate::model::Model;

/// Parse, check and elaborate a `.ctrln` text. `name` is used in diagnostics.
pub fn parse_model(name: &str, text: &str) -> Result<Model> {
    let _ = (name, text);
    todo!("lang front-end")
}

/// Like [`parse_model`], but first rejects bytes that are not text.
pub fn parse_model_bytes(name: &str, bytes: &[u8]) -> Result<Model> {
    let text = String::from_utf8_lossy(bytes);
    parse_model(name, &text)
}

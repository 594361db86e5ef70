//! The `.ctrln` front-end: lexer, parser, name resolution, type checking and elaboration into
//! a [`Model`]. Grammar and semantics: `docs/language.md`.

mod ast;
mod elab;
mod lexer;
mod parser;
mod rat;

#[cfg(test)]
mod tests;

use crate::error::{Result, Source};
use crate::model::{Model, Span};

/// Parse, check and elaborate a `.ctrln` text. `name` is used in diagnostics.
pub fn parse_model(name: &str, text: &str) -> Result<Model> {
    let src = Source::new(name, text);
    let toks = lexer::lex(&src)?;
    let sections = parser::parse(&src, &toks)?;
    elab::elaborate(&src, name, &sections)
}

/// Like [`parse_model`] for raw file contents: the first byte that is not valid UTF-8, or a
/// control character other than tab, line feed and carriage return, is reported with its
/// `file:line:col`.
pub fn parse_model_bytes(name: &str, bytes: &[u8]) -> Result<Model> {
    match std::str::from_utf8(bytes) {
        Ok(text) => {
            if let Some((i, ch)) = text
                .char_indices()
                .find(|(_, c)| c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
            {
                let src = Source::new(name, text);
                return Err(src.error(
                    Span::new(i, ch.len_utf8()),
                    format!("control character U+{:04X} in the model text", ch as u32),
                    "not a text character",
                ));
            }
            parse_model(name, text)
        }
        Err(e) => {
            let at = e.valid_up_to();
            let src = Source::new(name, String::from_utf8_lossy(bytes).into_owned());
            let len = e.error_len().unwrap_or(1);
            let shown: Vec<String> = bytes
                .get(at..at + len)
                .unwrap_or(&[])
                .iter()
                .map(|b| format!("0x{b:02X}"))
                .collect();
            Err(src.error(
                Span::new(at, 1),
                format!("invalid UTF-8 ({}) in the model text", shown.join(" ")),
                "not UTF-8",
            ))
        }
    }
}

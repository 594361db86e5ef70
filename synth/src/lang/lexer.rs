//! Tokens of the `.ctrln` language.

use super::rat::Rat;
use crate::error::{Result, Source};
use crate::model::Span;

/// A token kind.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Tok {
    Ident(String),
    /// An integer literal.
    Int(i64),
    /// A decimal literal such as `0.25` (exact).
    Dec(Rat),
    Bang,
    Semi,
    Colon,
    Comma,
    Eq,
    Assign,
    LParen,
    RParen,
    LBrack,
    RBrack,
    LBrace,
    RBrace,
    DotDot,
    Plus,
    Minus,
    Star,
    Slash,
    Lt,
    Le,
    Gt,
    Ge,
    Ne,
    Arrow,
    DArrow,
    OrOr,
    AndAnd,
    Or,
    And,
    Eof,
}

impl Tok {
    /// How the token is shown in messages.
    pub(crate) fn describe(&self) -> String {
        let s = match self {
            Tok::Ident(s) => return format!("`{s}`"),
            Tok::Int(i) => return format!("`{i}`"),
            Tok::Dec(r) => return format!("`{r}`"),
            Tok::Eof => return "end of file".to_string(),
            Tok::Bang => "!",
            Tok::Semi => ";",
            Tok::Colon => ":",
            Tok::Comma => ",",
            Tok::Eq => "=",
            Tok::Assign => ":=",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBrack => "[",
            Tok::RBrack => "]",
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::DotDot => "..",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::Ne => "!=",
            Tok::Arrow => "->",
            Tok::DArrow => "<->",
            Tok::OrOr => "||",
            Tok::AndAnd => "&&",
            Tok::Or => "|",
            Tok::And => "&",
        };
        format!("`{s}`")
    }
}

/// A token with its place.
#[derive(Clone, Debug)]
pub(crate) struct Token {
    pub tok: Tok,
    pub span: Span,
}

/// Split a text into tokens (comments and whitespace dropped). The last token is `Eof`.
pub(crate) fn lex(src: &Source) -> Result<Vec<Token>> {
    let text = src.text.as_str();
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0usize;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c == b' ' || c == b'\t' || c == b'\n' || c == b'\r' {
            i += 1;
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            i += 2;
            loop {
                if i + 1 >= bytes.len() {
                    return Err(src.error(
                        Span::new(start, 2),
                        "unterminated block comment",
                        "this `/*` is never closed by `*/`",
                    ));
                }
                if bytes[i] == b'*' && bytes[i + 1] == b'/' {
                    i += 2;
                    break;
                }
                i += 1;
            }
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Ident(text[start..i].to_string()),
                span: Span::new(start, i - start),
            });
            continue;
        }
        if c.is_ascii_digit() {
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            let int_end = i;
            let is_dec =
                bytes.get(i) == Some(&b'.') && bytes.get(i + 1).is_some_and(|b| b.is_ascii_digit());
            if is_dec {
                i += 1;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < bytes.len() && (bytes[i].is_ascii_alphabetic() || bytes[i] == b'_') {
                let mut j = i;
                while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                    j += 1;
                }
                return Err(src.error(
                    Span::new(start, j - start),
                    format!("malformed number `{}`", &text[start..j]),
                    "a number may not run into a name",
                ));
            }
            let span = Span::new(start, i - start);
            let too_big = || {
                src.error(
                    span,
                    format!("number `{}` is too large", &text[start..i]),
                    "does not fit in 64-bit exact arithmetic",
                )
            };
            let tok = if is_dec {
                let digits: String = text[start..i].chars().filter(|c| *c != '.').collect();
                let frac_len = i - int_end - 1;
                let num: i64 = digits.parse().map_err(|_| too_big())?;
                let den = u32::try_from(frac_len)
                    .ok()
                    .and_then(|f| 10i64.checked_pow(f))
                    .ok_or_else(too_big)?;
                Tok::Dec(Rat::new(num, den).ok_or_else(too_big)?)
            } else {
                Tok::Int(text[start..i].parse().map_err(|_| too_big())?)
            };
            out.push(Token { tok, span });
            continue;
        }
        let next = bytes.get(i + 1).copied();
        let next2 = bytes.get(i + 2).copied();
        let (tok, len) = match (c, next) {
            (b':', Some(b'=')) => (Tok::Assign, 2),
            (b'.', Some(b'.')) => (Tok::DotDot, 2),
            (b'<', Some(b'-')) if next2 == Some(b'>') => (Tok::DArrow, 3),
            (b'<', Some(b'=')) => (Tok::Le, 2),
            (b'>', Some(b'=')) => (Tok::Ge, 2),
            (b'!', Some(b'=')) => (Tok::Ne, 2),
            (b'-', Some(b'>')) => (Tok::Arrow, 2),
            (b'|', Some(b'|')) => (Tok::OrOr, 2),
            (b'&', Some(b'&')) => (Tok::AndAnd, 2),
            (b'!', _) => (Tok::Bang, 1),
            (b';', _) => (Tok::Semi, 1),
            (b':', _) => (Tok::Colon, 1),
            (b',', _) => (Tok::Comma, 1),
            (b'=', _) => (Tok::Eq, 1),
            (b'(', _) => (Tok::LParen, 1),
            (b')', _) => (Tok::RParen, 1),
            (b'[', _) => (Tok::LBrack, 1),
            (b']', _) => (Tok::RBrack, 1),
            (b'{', _) => (Tok::LBrace, 1),
            (b'}', _) => (Tok::RBrace, 1),
            (b'+', _) => (Tok::Plus, 1),
            (b'-', _) => (Tok::Minus, 1),
            (b'*', _) => (Tok::Star, 1),
            (b'/', _) => (Tok::Slash, 1),
            (b'<', _) => (Tok::Lt, 1),
            (b'>', _) => (Tok::Gt, 1),
            (b'|', _) => (Tok::Or, 1),
            (b'&', _) => (Tok::And, 1),
            _ => {
                let ch = text[i..].chars().next().unwrap_or('\u{fffd}');
                let shown = if ch.is_control() || ch.is_whitespace() {
                    format!("U+{:04X}", ch as u32)
                } else {
                    format!("`{ch}` (U+{:04X})", ch as u32)
                };
                return Err(src.error(
                    Span::new(i, ch.len_utf8()),
                    format!("unexpected character {shown}"),
                    "not part of the language",
                ));
            }
        };
        out.push(Token {
            tok,
            span: Span::new(start, len),
        });
        i += len;
    }
    out.push(Token {
        tok: Tok::Eof,
        span: Span::new(bytes.len(), 0),
    });
    Ok(out)
}

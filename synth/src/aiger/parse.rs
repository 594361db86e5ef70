//! The AIGER reader: ASCII and binary, AIGER 1.9 headers, symbols, comments, validation.
//!
//! Works on raw bytes with raw byte offsets; an error's offsets are mapped into the lossy
//! UTF-8 text of the file only when the diagnostic is built.

use super::{Aig, AigAnd, AigInput, AigJustice, AigLatch, AigSignal, Def, LatchReset, Literal};
use crate::error::{Error, Result, Source};
use crate::model::Span;
use std::collections::HashMap;

/// More implicit inputs than this in a binary file are refused (they cost no bytes, so the
/// file size does not bound them).
const MAX_IMPLICIT_INPUTS: u64 = 1 << 22;

/// A parse error at raw byte offsets.
#[derive(Debug)]
struct PErr {
    start: usize,
    len: usize,
    msg: String,
    label: String,
}

type PResult<T> = std::result::Result<T, PErr>;

fn perr(start: usize, len: usize, msg: impl Into<String>, label: impl Into<String>) -> PErr {
    PErr {
        start,
        len,
        msg: msg.into(),
        label: label.into(),
    }
}

/// A number with its raw span.
#[derive(Copy, Clone, Debug)]
struct Num {
    value: u64,
    start: usize,
    len: usize,
}

/// One line of the file (without its terminator).
#[derive(Copy, Clone, Debug)]
struct Line<'a> {
    start: usize,
    text: &'a [u8],
}

struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn at_end(&self) -> bool {
        self.pos >= self.bytes.len()
    }

    fn eof(&self, what: &str) -> PErr {
        perr(
            self.bytes.len(),
            0,
            format!("unexpected end of file: expected {what} (is the file truncated?)"),
            "the file ends here",
        )
    }

    /// The next line, checked to contain text only.
    fn line(&mut self, what: &str) -> PResult<Line<'a>> {
        if self.at_end() {
            return Err(self.eof(what));
        }
        let rest = self.bytes.get(self.pos..).unwrap_or(&[]);
        let n = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        let start = self.pos;
        let mut text = rest.get(..n).unwrap_or(&[]);
        self.pos += n + 1;
        if let Some(t) = text.strip_suffix(b"\r") {
            text = t;
        }
        for (i, &c) in text.iter().enumerate() {
            if (c < 0x20 && c != b'\t') || c == 0x7f {
                return Err(perr(
                    start + i,
                    1,
                    format!("non-text byte 0x{c:02x} where {what} was expected"),
                    "binary data here",
                )
                .with_hint(self.bytes));
            }
        }
        Ok(Line { start, text })
    }

    fn byte(&mut self, what: &str) -> PResult<u8> {
        match self.bytes.get(self.pos) {
            Some(&b) => {
                self.pos += 1;
                Ok(b)
            }
            None => Err(self.eof(what)),
        }
    }

    /// A binary-format unsigned number: 7 bits per byte, low bits first, high bit set on all
    /// but the last byte.
    fn varint(&mut self, what: &str) -> PResult<(u64, usize)> {
        let start = self.pos;
        let mut value: u64 = 0;
        let mut shift = 0u32;
        loop {
            let b = self.byte(what)?;
            if shift >= 35 || (shift == 28 && (b & 0x7f) > 0x0f) {
                return Err(perr(
                    start,
                    self.pos - start,
                    format!("binary number in {what} does not fit in 32 bits"),
                    "this encoding",
                ));
            }
            value |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok((value, start));
            }
            shift += 7;
        }
    }
}

impl PErr {
    /// For non-text bytes: suggest the binary format when the header says `aag`.
    fn with_hint(mut self, bytes: &[u8]) -> Self {
        if bytes.starts_with(b"aag") {
            self.msg
                .push_str(" (an ASCII `aag` file must be text; binary files use `aig`)");
        }
        self
    }
}

/// Split a line into tokens with their raw spans.
fn tokens<'a>(line: &Line<'a>) -> Vec<(usize, &'a [u8])> {
    let mut out = Vec::new();
    let mut i = 0;
    let t = line.text;
    while i < t.len() {
        while i < t.len() && (t[i] == b' ' || t[i] == b'\t') {
            i += 1;
        }
        let s = i;
        while i < t.len() && t[i] != b' ' && t[i] != b'\t' {
            i += 1;
        }
        if i > s {
            out.push((line.start + s, &t[s..i]));
        }
    }
    out
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 20 {
        let short: String = s.chars().take(20).collect();
        format!("{short}...")
    } else {
        s.into_owned()
    }
}

fn number(start: usize, tok: &[u8], what: &str) -> PResult<Num> {
    if tok.is_empty() || !tok.iter().all(u8::is_ascii_digit) {
        return Err(perr(
            start,
            tok.len(),
            format!("expected a number ({what}), found `{}`", show(tok)),
            "not a number",
        ));
    }
    let mut v: u64 = 0;
    for &d in tok {
        v = v * 10 + u64::from(d - b'0');
        if v > u64::from(u32::MAX) {
            return Err(perr(
                start,
                tok.len(),
                format!("number too large ({what})"),
                "does not fit in 32 bits",
            ));
        }
    }
    Ok(Num {
        value: v,
        start,
        len: tok.len(),
    })
}

/// The numbers of a line; their count must be in `min..=max`.
fn numbers(line: &Line, min: usize, max: usize, what: &str) -> PResult<Vec<Num>> {
    let toks = tokens(line);
    if toks.len() < min || toks.len() > max {
        let expect = if min == max {
            format!("{min}")
        } else {
            format!("{min} to {max}")
        };
        let (s, l) = match toks.get(max) {
            Some((s, t)) if toks.len() > max => (*s, t.len()),
            _ => (line.start, line.text.len()),
        };
        return Err(perr(
            s,
            l,
            format!(
                "{what}: expected {expect} number{}, found {}",
                if expect == "1" { "" } else { "s" },
                toks.len()
            ),
            if toks.len() > max {
                "unexpected extra token"
            } else {
                "this line"
            },
        ));
    }
    toks.into_iter().map(|(s, t)| number(s, t, what)).collect()
}

/// A literal use to check once every variable is defined.
#[derive(Copy, Clone, Debug)]
struct Use {
    lit: u32,
    start: usize,
    len: usize,
}

struct Parser<'a> {
    cur: Cursor<'a>,
    binary: bool,
    max_var: u32,
    defs: HashMap<u32, (Def, usize, usize)>,
    uses: Vec<Use>,
}

impl<'a> Parser<'a> {
    fn max_lit(&self) -> u64 {
        2 * u64::from(self.max_var) + 1
    }

    /// A literal that is used (must be <= 2M+1; definedness is checked later).
    fn use_lit(&mut self, n: Num, what: &str) -> PResult<u32> {
        if n.value > self.max_lit() {
            return Err(perr(
                n.start,
                n.len,
                format!(
                    "literal {} out of range in {what} (the header allows at most 2M+1 = {})",
                    n.value,
                    self.max_lit()
                ),
                "out of range",
            ));
        }
        let lit = n.value as u32;
        self.uses.push(Use {
            lit,
            start: n.start,
            len: n.len,
        });
        Ok(lit)
    }

    /// `count` lines of one literal each.
    fn signals(&mut self, count: u64, what: &str) -> PResult<Vec<AigSignal>> {
        let mut out = Vec::new();
        for _ in 0..count {
            let line = self.cur.line(&format!("{what} line"))?;
            let n = numbers(&line, 1, 1, what)?;
            let lit = self.use_lit(n[0], what)?;
            out.push(AigSignal { lit, name: None });
        }
        Ok(out)
    }

    /// A literal that defines a variable.
    fn define(&mut self, n: Num, def: Def, what: &str) -> PResult<u32> {
        if n.value > self.max_lit() {
            return Err(perr(
                n.start,
                n.len,
                format!(
                    "literal {} out of range for {what} (the header allows at most 2M+1 = {})",
                    n.value,
                    self.max_lit()
                ),
                "out of range",
            ));
        }
        if n.value < 2 {
            return Err(perr(
                n.start,
                n.len,
                format!("{what} cannot be the constant literal {}", n.value),
                "constants are predefined",
            ));
        }
        if n.value % 2 == 1 {
            return Err(perr(
                n.start,
                n.len,
                format!(
                    "{what} must be an even (positive) literal, found {}",
                    n.value
                ),
                "odd literal",
            ));
        }
        let var = (n.value / 2) as u32;
        if let Some((old, _, _)) = self.defs.get(&var) {
            let kind = match old {
                Def::Input(_) => "an input",
                Def::Latch(_) => "a latch",
                Def::And(_) => "an AND gate",
            };
            return Err(perr(
                n.start,
                n.len,
                format!("literal {} is defined twice (already {kind})", n.value),
                "redefined here",
            ));
        }
        self.defs.insert(var, (def, n.start, n.len));
        Ok(n.value as u32)
    }
}

#[derive(Copy, Clone)]
struct Header {
    m: u64,
    i: u64,
    l: u64,
    o: u64,
    a: u64,
    b: u64,
    c: u64,
    j: u64,
    f: u64,
}

pub(super) fn parse(name: &str, bytes: &[u8]) -> Result<Aig> {
    parse_inner(name, bytes).map_err(|e| to_error(name, bytes, e))
}

fn to_error(name: &str, bytes: &[u8], e: PErr) -> Error {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let start = map_offset(bytes, &text, e.start);
    let end = map_offset(bytes, &text, e.start.saturating_add(e.len)).max(start);
    Source::new(name, text).error(Span::new(start, end - start), e.msg, e.label)
}

/// A raw byte offset mapped into the lossy UTF-8 text, on a character boundary.
fn map_offset(bytes: &[u8], text: &str, raw: usize) -> usize {
    let raw = raw.min(bytes.len());
    let prefix = bytes.get(..raw).unwrap_or(bytes);
    let mut o = match std::str::from_utf8(prefix) {
        Ok(_) => raw,
        Err(_) => String::from_utf8_lossy(prefix).len(),
    };
    o = o.min(text.len());
    while o > 0 && !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

fn parse_header(cur: &mut Cursor) -> PResult<(bool, Header, Vec<Span>, String)> {
    if !(cur.bytes.starts_with(b"aag") || cur.bytes.starts_with(b"aig")) {
        let n = cur
            .bytes
            .iter()
            .take(16)
            .position(|&c| c == b'\n' || c == b' ')
            .unwrap_or(cur.bytes.len().min(3));
        return Err(perr(
            0,
            n,
            "not an AIGER file: expected the header `aag M I L O A` (ASCII) or `aig M I L O A` \
             (binary)",
            "expected `aag` or `aig`",
        ));
    }
    let line = cur.line("the header")?;
    let toks = tokens(&line);
    let binary = toks.first().is_some_and(|(_, t)| *t == b"aig");
    let fmt_ok = toks
        .first()
        .is_some_and(|(_, t)| *t == b"aig" || *t == b"aag");
    if !fmt_ok {
        let len = toks.first().map_or(0, |(_, t)| t.len());
        return Err(perr(
            0,
            len,
            "not an AIGER file: the header must start with `aag` or `aig`",
            "expected `aag` or `aig`",
        ));
    }
    let rest = toks.get(1..).unwrap_or(&[]);
    if rest.len() < 5 || rest.len() > 9 {
        return Err(perr(
            line.start,
            line.text.len(),
            format!(
                "malformed header: expected `M I L O A` with optional `B C J F` (5 to 9 \
                 numbers), found {} numbers",
                rest.len()
            ),
            "this header",
        ));
    }
    let mut v = [0u64; 9];
    let mut spans = vec![Span::new(0, 3)];
    let names = ["M", "I", "L", "O", "A", "B", "C", "J", "F"];
    for (k, (s, t)) in rest.iter().enumerate() {
        let what = format!("header field {}", names.get(k).copied().unwrap_or("?"));
        let n = number(*s, t, &what)?;
        if let Some(slot) = v.get_mut(k) {
            *slot = n.value;
        }
        spans.push(Span::new(n.start, n.len));
    }
    let h = Header {
        m: v[0],
        i: v[1],
        l: v[2],
        o: v[3],
        a: v[4],
        b: v[5],
        c: v[6],
        j: v[7],
        f: v[8],
    };
    let sp = |k: usize| spans.get(k).copied().unwrap_or_else(|| Span::new(0, 0));
    if h.m > (u64::from(u32::MAX) - 1) / 2 {
        let s = sp(1);
        return Err(perr(
            s.start,
            s.len,
            "maximum variable index M is too large",
            "2M+1 must fit in 32 bits",
        ));
    }
    if h.i + h.l + h.a > h.m {
        let s = sp(1);
        return Err(perr(
            s.start,
            s.len,
            format!(
                "header: M = {} is smaller than I + L + A = {}",
                h.m,
                h.i + h.l + h.a
            ),
            "too small",
        ));
    }
    if binary && h.i + h.l + h.a != h.m {
        let s = sp(1);
        return Err(perr(
            s.start,
            s.len,
            format!(
                "binary AIGER requires M = I + L + A, found M = {} and I + L + A = {}",
                h.m,
                h.i + h.l + h.a
            ),
            "must equal I + L + A",
        ));
    }
    // Everything except implicit binary inputs takes at least one byte (two in ASCII), so
    // counts beyond the file size can only mean truncation; checking first keeps memory
    // bounded.
    let explicit = h.l + h.o + h.b + h.c + h.j + h.f + h.a + if binary { 0 } else { h.i };
    let remaining = (cur.bytes.len() - cur.pos.min(cur.bytes.len())) as u64;
    if explicit > remaining {
        return Err(perr(
            cur.bytes.len(),
            0,
            format!(
                "unexpected end of file: the header announces {explicit} lines or gates but \
                 only {remaining} bytes follow (is the file truncated?)"
            ),
            "the file ends here",
        ));
    }
    if binary && h.i > MAX_IMPLICIT_INPUTS {
        let s = sp(2);
        return Err(perr(
            s.start,
            s.len,
            format!(
                "too many inputs ({}; at most {MAX_IMPLICIT_INPUTS} supported)",
                h.i
            ),
            "too many",
        ));
    }
    let header_text = String::from_utf8_lossy(line.text).into_owned();
    Ok((binary, h, spans, header_text))
}

fn parse_inner(name: &str, bytes: &[u8]) -> PResult<Aig> {
    let mut cur = Cursor { bytes, pos: 0 };
    let (binary, h, header_spans, header_text) = parse_header(&mut cur)?;
    let mut p = Parser {
        cur,
        binary,
        max_var: h.m as u32,
        defs: HashMap::new(),
        uses: Vec::new(),
    };

    // Inputs.
    let mut inputs = Vec::new();
    for k in 0..h.i as u32 {
        if p.binary {
            let lit = 2 * (k + 1);
            p.defs.insert(k + 1, (Def::Input(k), 0, 0));
            inputs.push(AigInput { lit, name: None });
        } else {
            let line = p.cur.line("an input line")?;
            let n = numbers(&line, 1, 1, "input")?;
            let lit = p.define(n[0], Def::Input(k), "an input")?;
            inputs.push(AigInput { lit, name: None });
        }
    }

    // Latches.
    let mut latches = Vec::new();
    for k in 0..h.l as u32 {
        let line = p.cur.line("a latch line")?;
        let (lit, rest) = if p.binary {
            let n = numbers(&line, 1, 2, "latch")?;
            let lit = 2 * (h.i as u32 + k + 1);
            p.defs.insert(lit / 2, (Def::Latch(k), line.start, 0));
            (lit, n)
        } else {
            let n = numbers(&line, 2, 3, "latch")?;
            let lit = p.define(n[0], Def::Latch(k), "a latch")?;
            (lit, n[1..].to_vec())
        };
        let next = p.use_lit(rest[0], "a latch's next state")?;
        let reset = match rest.get(1) {
            None => LatchReset::Zero,
            Some(r) if r.value == 0 => LatchReset::Zero,
            Some(r) if r.value == 1 => LatchReset::One,
            Some(r) if r.value == u64::from(lit) => LatchReset::Uninitialized,
            Some(r) => {
                return Err(perr(
                    r.start,
                    r.len,
                    format!(
                        "latch reset must be 0, 1 or the latch's own literal {lit}, found {}",
                        r.value
                    ),
                    "bad reset value",
                ))
            }
        };
        latches.push(AigLatch {
            lit,
            next,
            reset,
            name: None,
        });
    }

    let outputs = p.signals(h.o, "an output")?;
    let bad = p.signals(h.b, "a bad-state property")?;
    let constraints = p.signals(h.c, "an invariant constraint")?;
    let mut sizes = Vec::new();
    for _ in 0..h.j {
        let line = p.cur.line("a justice size line")?;
        let n = numbers(&line, 1, 1, "justice property size")?;
        sizes.push(n[0].value);
    }
    let mut justice = Vec::new();
    for size in sizes {
        let mut lits = Vec::new();
        for _ in 0..size {
            let line = p.cur.line("a justice literal line")?;
            let n = numbers(&line, 1, 1, "a justice literal")?;
            lits.push(p.use_lit(n[0], "a justice literal")?);
        }
        justice.push(AigJustice { lits, name: None });
    }
    let fairness = p.signals(h.f, "a fairness constraint")?;

    // AND gates.
    let mut ands = Vec::new();
    let mut and_spans: Vec<(usize, usize)> = Vec::new();
    for k in 0..h.a as u32 {
        if p.binary {
            let lhs = 2 * (h.i as u32 + h.l as u32 + k + 1);
            let (d0, s0) = p.cur.varint("an AND gate")?;
            let (d1, s1) = p.cur.varint("an AND gate")?;
            if d0 == 0 || d0 > u64::from(lhs) {
                return Err(perr(
                    s0,
                    p.cur.pos - s0,
                    format!("binary AND gate {lhs}: first delta {d0} must be between 1 and {lhs}"),
                    "bad delta",
                ));
            }
            let rhs0 = lhs - d0 as u32;
            if d1 > u64::from(rhs0) {
                return Err(perr(
                    s1,
                    p.cur.pos - s1,
                    format!(
                        "binary AND gate {lhs}: second delta {d1} exceeds the first fan-in \
                         {rhs0}"
                    ),
                    "bad delta",
                ));
            }
            let rhs1 = rhs0 - d1 as u32;
            p.defs.insert(lhs / 2, (Def::And(k), s0, 0));
            ands.push(AigAnd { lhs, rhs0, rhs1 });
            and_spans.push((s0, p.cur.pos - s0));
        } else {
            let line = p.cur.line("an AND gate line")?;
            let n = numbers(&line, 3, 3, "AND gate")?;
            let lhs = p.define(n[0], Def::And(k), "an AND gate")?;
            let rhs0 = p.use_lit(n[1], "an AND gate")?;
            let rhs1 = p.use_lit(n[2], "an AND gate")?;
            ands.push(AigAnd { lhs, rhs0, rhs1 });
            and_spans.push((n[0].start, n[0].len));
        }
    }

    // Symbols and comments.
    let mut aig = Aig {
        name: name.to_string(),
        binary,
        header_text,
        header_spans,
        max_var: h.m as u32,
        inputs,
        latches,
        outputs,
        bad,
        constraints,
        justice,
        fairness,
        ands,
        comments: None,
        defs: HashMap::new(),
    };
    let mut named: HashMap<(u8, usize), ()> = HashMap::new();
    while !p.cur.at_end() {
        let line = p.cur.line("a symbol or the comment section")?;
        let t = line.text;
        if t.iter().all(|c| *c == b' ' || *c == b'\t') {
            continue;
        }
        let kind = t[0];
        let digits = t
            .get(1..)
            .unwrap_or(&[])
            .iter()
            .take_while(|c| c.is_ascii_digit())
            .count();
        if kind == b'c' && digits == 0 {
            let rest = bytes.get(p.cur.pos.min(bytes.len())..).unwrap_or(&[]);
            aig.comments = Some(String::from_utf8_lossy(rest).into_owned());
            break;
        }
        let (count, what) = match kind {
            b'i' => (aig.inputs.len(), "input"),
            b'l' => (aig.latches.len(), "latch"),
            b'o' => (aig.outputs.len(), "output"),
            b'b' => (aig.bad.len(), "bad-state property"),
            b'c' => (aig.constraints.len(), "constraint"),
            b'j' => (aig.justice.len(), "justice property"),
            b'f' => (aig.fairness.len(), "fairness constraint"),
            _ => {
                let toks = tokens(&line);
                let (s, tok) = toks.first().copied().unwrap_or((line.start, t));
                return Err(perr(
                    s,
                    tok.len(),
                    format!(
                        "unexpected `{}` after the AND gates: expected a symbol (`i0 name`, \
                         `l0 name`, `o0 name`, ...) or the comment section `c`",
                        show(tok)
                    ),
                    "not a symbol",
                ));
            }
        };
        let sep = t.get(1 + digits).copied();
        if digits == 0 || sep != Some(b' ') {
            return Err(perr(
                line.start,
                t.len(),
                "malformed symbol: expected `<kind><position> <name>`, e.g. `i0 reset`",
                "malformed symbol",
            ));
        }
        let pos_tok = &t[1..1 + digits];
        let pos_num = number(line.start + 1, pos_tok, "symbol position")?;
        let pos = pos_num.value as usize;
        if pos >= count {
            return Err(perr(
                pos_num.start,
                pos_num.len,
                format!(
                    "symbol for {what} {pos}, but the file has only {count} {what}{}",
                    if count == 1 { "" } else { "s" }
                ),
                "no such position",
            ));
        }
        let name_bytes = &t[2 + digits..];
        let name_start = line.start + 2 + digits;
        let sym = match std::str::from_utf8(name_bytes) {
            Ok(s) if !s.is_empty() => s.to_string(),
            Ok(_) => {
                return Err(perr(
                    line.start,
                    t.len(),
                    "empty symbol name",
                    "name expected after the position",
                ))
            }
            Err(e) => {
                return Err(perr(
                    name_start + e.valid_up_to(),
                    1,
                    "symbol name is not valid UTF-8",
                    "invalid byte",
                ))
            }
        };
        if named.insert((kind, pos), ()).is_some() {
            return Err(perr(
                line.start,
                t.len(),
                format!("{what} {pos} is named twice"),
                "second symbol",
            ));
        }
        let slot = match kind {
            b'i' => aig.inputs.get_mut(pos).map(|x| &mut x.name),
            b'l' => aig.latches.get_mut(pos).map(|x| &mut x.name),
            b'o' => aig.outputs.get_mut(pos).map(|x| &mut x.name),
            b'b' => aig.bad.get_mut(pos).map(|x| &mut x.name),
            b'c' => aig.constraints.get_mut(pos).map(|x| &mut x.name),
            b'j' => aig.justice.get_mut(pos).map(|x| &mut x.name),
            _ => aig.fairness.get_mut(pos).map(|x| &mut x.name),
        };
        if let Some(slot) = slot {
            *slot = Some(sym);
        }
    }

    // Every used variable is defined.
    for u in &p.uses {
        let var = u.lit / 2;
        if var != 0 && !p.defs.contains_key(&var) {
            return Err(perr(
                u.start,
                u.len,
                format!(
                    "literal {} refers to variable {var}, which is not an input, latch or AND \
                     gate",
                    u.lit
                ),
                "undefined variable",
            ));
        }
    }

    // AND gates are acyclic.
    check_acyclic(&aig.ands, &p.defs, &and_spans)?;

    aig.defs = p.defs.into_iter().map(|(k, (d, _, _))| (k, d)).collect();
    Ok(aig)
}

/// Depth-first search over the AND gates; a gate reached again while on the search path is a
/// cycle.
fn check_acyclic(
    ands: &[AigAnd],
    defs: &HashMap<u32, (Def, usize, usize)>,
    spans: &[(usize, usize)],
) -> PResult<()> {
    // 0 = unvisited, 1 = on the path, 2 = done.
    let mut color = vec![0u8; ands.len()];
    let gate_of = |lit: Literal| match defs.get(&(lit / 2)) {
        Some((Def::And(k), _, _)) => Some(*k as usize),
        _ => None,
    };
    for root in 0..ands.len() {
        if color[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, u8)> = vec![(root, 0)];
        color[root] = 1;
        while let Some(top) = stack.last_mut() {
            let (g, child) = *top;
            if child >= 2 {
                color[g] = 2;
                stack.pop();
                continue;
            }
            top.1 += 1;
            let Some(gate) = ands.get(g) else {
                stack.pop();
                continue;
            };
            let lit = if child == 0 { gate.rhs0 } else { gate.rhs1 };
            if let Some(c) = gate_of(lit) {
                match color.get(c).copied() {
                    Some(0) => {
                        color[c] = 1;
                        stack.push((c, 0));
                    }
                    Some(1) => {
                        let (s, l) = spans.get(g).copied().unwrap_or((0, 0));
                        let cyc = ands.get(c).map_or(0, |x| x.lhs);
                        return Err(perr(
                            s,
                            l,
                            format!(
                                "cyclic definition: AND gate {cyc} depends on itself (through \
                                 gate {})",
                                gate.lhs
                            ),
                            "part of a combinational cycle",
                        ));
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

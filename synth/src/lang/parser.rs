//! Recursive-descent parser with a nesting limit.

use super::ast::*;
use super::lexer::{Tok, Token};
use crate::error::{Error, Result, Source};
use crate::model::Span;

/// The deepest expression tree (and parser recursion) accepted.
pub(crate) const MAX_DEPTH: u32 = 256;

const KEYWORDS: &[&str] = &[
    "if", "then", "else", "implies", "iff", "or", "xor", "and", "not", "in", "forall", "exists",
    "sum", "for", "true", "false", "horizon", "int", "bool", "real", "step",
];

struct Parser<'a> {
    src: &'a Source,
    toks: &'a [Token],
    pos: usize,
    nest: u32,
}

/// Parse a token stream into sections.
pub(crate) fn parse(src: &Source, toks: &[Token]) -> Result<Vec<Section>> {
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        nest: 0,
    };
    p.file()
}

fn is_kw(s: &str) -> bool {
    KEYWORDS.contains(&s)
}

impl<'a> Parser<'a> {
    fn peek(&self) -> &Tok {
        self.peek_at(0)
    }

    fn peek_at(&self, k: usize) -> &Tok {
        match self.toks.get(self.pos + k).or(self.toks.last()) {
            Some(t) => &t.tok,
            None => &Tok::Eof,
        }
    }

    fn span(&self) -> Span {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map(|t| t.span)
            .unwrap_or_default()
    }

    fn prev_end(&self) -> usize {
        match self.pos.checked_sub(1).and_then(|i| self.toks.get(i)) {
            Some(t) => t.span.start + t.span.len,
            None => 0,
        }
    }

    /// Span from `start` to the end of the previous token.
    fn since(&self, start: Span) -> Span {
        let end = self.prev_end().max(start.start);
        Span::new(start.start, end - start.start)
    }

    fn bump(&mut self) -> Token {
        let t = self
            .toks
            .get(self.pos)
            .or(self.toks.last())
            .cloned()
            .unwrap_or(Token {
                tok: Tok::Eof,
                span: Span::default(),
            });
        if self.pos < self.toks.len().saturating_sub(1) {
            self.pos += 1;
        }
        t
    }

    fn err(&self, span: Span, msg: impl Into<String>, label: impl Into<String>) -> Error {
        self.src.error(span, msg, label)
    }

    fn unexpected(&self, what: &str) -> Error {
        let t = self.peek().describe();
        self.err(
            self.span(),
            format!("expected {what}, found {t}"),
            format!("expected {what}"),
        )
    }

    fn eat(&mut self, t: &Tok) -> bool {
        if self.peek() == t {
            self.bump();
            true
        } else {
            false
        }
    }

    fn expect(&mut self, t: &Tok) -> Result<Span> {
        if self.peek() == t {
            Ok(self.bump().span)
        } else {
            Err(self.unexpected(&t.describe()))
        }
    }

    fn is_kw(&self, kw: &str) -> bool {
        matches!(self.peek(), Tok::Ident(s) if s == kw)
    }

    fn eat_kw(&mut self, kw: &str) -> bool {
        if self.is_kw(kw) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn expect_kw(&mut self, kw: &str) -> Result<()> {
        if self.eat_kw(kw) {
            Ok(())
        } else {
            Err(self.unexpected(&format!("`{kw}`")))
        }
    }

    fn ident(&mut self, what: &str) -> Result<Ident> {
        match self.peek().clone() {
            Tok::Ident(name) if !is_kw(&name) => {
                let span = self.bump().span;
                Ok(Ident { name, span })
            }
            Tok::Ident(name) => Err(self.err(
                self.span(),
                format!("`{name}` is a keyword and cannot be used as {what}"),
                "reserved word",
            )),
            _ => Err(self.unexpected(what)),
        }
    }

    /// `!name` with no space between: a section header (returns the name and span).
    fn section_header(&self) -> Option<(String, Span)> {
        let bang = self.toks.get(self.pos)?;
        let next = self.toks.get(self.pos + 1)?;
        match (&bang.tok, &next.tok) {
            (Tok::Bang, Tok::Ident(name)) if next.span.start == bang.span.start + 1 => {
                Some((name.clone(), bang.span.join(next.span)))
            }
            _ => None,
        }
    }

    fn file(&mut self) -> Result<Vec<Section>> {
        let mut sections: Vec<Section> = Vec::new();
        loop {
            if *self.peek() == Tok::Eof {
                return Ok(sections);
            }
            if let Some((name, span)) = self.section_header() {
                let Some(kind) = SectionKind::from_name(&name) else {
                    let names: Vec<String> = SectionKind::ALL
                        .iter()
                        .map(|(n, _)| format!("`!{n}`"))
                        .collect();
                    return Err(self
                        .err(
                            span,
                            format!("unknown section `!{name}`"),
                            "unknown section",
                        )
                        .with_help(format!(
                            "sections are {}; to negate a formula write `not {name}` or `! {name}`",
                            names.join(", ")
                        )));
                };
                self.bump();
                self.bump();
                sections.push(Section {
                    kind,
                    stmts: Vec::new(),
                });
                continue;
            }
            let Some(sec) = sections.last_mut() else {
                return Err(self
                    .err(
                        self.span(),
                        "statement outside of a section",
                        "no section header before this",
                    )
                    .with_help("start the file with a section header such as `!state`"));
            };
            let kind = sec.kind;
            let stmt = self.stmt(kind)?;
            if let Some(sec) = sections.last_mut() {
                sec.stmts.push(stmt);
            }
        }
    }

    fn stmt(&mut self, kind: SectionKind) -> Result<Stmt> {
        if let Some((name, span)) = self.section_header() {
            if SectionKind::from_name(&name).is_some() {
                return Err(self.err(
                    span,
                    format!("section header `!{name}` inside a `for` block"),
                    "close the block with `}` first",
                ));
            }
        }
        if self.is_kw("for") {
            let for_span = self.span();
            if matches!(
                kind,
                SectionKind::Typedef | SectionKind::Constant | SectionKind::Minimize
            ) {
                return Err(self.err(
                    for_span,
                    format!("`for` blocks are not allowed in `!{}`", kind.name()),
                    "not allowed here",
                ));
            }
            self.bump();
            let binders = self.binders()?;
            self.expect(&Tok::LBrace)?;
            let mut body = Vec::new();
            while *self.peek() != Tok::RBrace {
                if *self.peek() == Tok::Eof {
                    return Err(self.err(
                        for_span,
                        "unterminated `for` block",
                        "this block is never closed by `}`",
                    ));
                }
                self.nest_in()?;
                let s = self.stmt(kind);
                self.nest -= 1;
                body.push(s?);
            }
            self.bump();
            return Ok(Stmt::For { binders, body });
        }
        match kind {
            SectionKind::Typedef => {
                let name = self.ident("a type name")?;
                self.expect(&Tok::Eq)?;
                self.expect(&Tok::LBrace)?;
                let mut variants = vec![self.ident("an enumeration variant")?];
                while self.eat(&Tok::Comma) {
                    variants.push(self.ident("an enumeration variant")?);
                }
                self.expect(&Tok::RBrace)?;
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Typedef { name, variants })
            }
            SectionKind::Constant => {
                let name = self.ident("a constant name")?;
                let mut dims = None;
                if self.eat(&Tok::Colon) {
                    let start = self.span();
                    self.expect_kw("int")?;
                    let mut ds = Vec::new();
                    while self.eat(&Tok::LBrack) {
                        ds.push(self.expr()?);
                        self.expect(&Tok::RBrack)?;
                    }
                    if ds.is_empty() {
                        return Err(self.unexpected("`[` (table dimensions such as `int[5][5]`)"));
                    }
                    dims = Some((ds, self.since(start)));
                }
                self.expect(&Tok::Eq)?;
                if *self.peek() == Tok::LBrack {
                    let value = self.table_lit()?;
                    self.expect(&Tok::Semi)?;
                    Ok(Stmt::Table { name, dims, value })
                } else if let Some((_, span)) = dims {
                    Err(self.err(
                        span,
                        "a table type needs a table literal `[...]`",
                        "table type",
                    ))
                } else {
                    let expr = self.expr()?;
                    self.expect(&Tok::Semi)?;
                    Ok(Stmt::Const { name, expr })
                }
            }
            SectionKind::State | SectionKind::Input | SectionKind::Controllable => {
                let mut names = vec![self.lhs()?];
                while self.eat(&Tok::Comma) {
                    names.push(self.lhs()?);
                }
                self.expect(&Tok::Colon)?;
                let ty_start = self.span();
                let ty = self.ty()?;
                let ty_span = self.since(ty_start);
                let preferred = if self.eat(&Tok::Eq) {
                    Some(self.expr()?)
                } else {
                    None
                };
                let binders = self.suffix_binders()?;
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Decl {
                    names,
                    ty,
                    ty_span,
                    preferred,
                    binders,
                })
            }
            SectionKind::Definition => {
                let lhs = self.lhs()?;
                self.expect(&Tok::Eq)?;
                let expr = self.expr()?;
                let binders = self.suffix_binders()?;
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Def { lhs, expr, binders })
            }
            SectionKind::Transition => {
                let lhs = self.lhs()?;
                if *self.peek() == Tok::Eq {
                    return Err(self.unexpected("`:=`"));
                }
                self.expect(&Tok::Assign)?;
                let expr = self.expr()?;
                let binders = self.suffix_binders()?;
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Assign { lhs, expr, binders })
            }
            SectionKind::Minimize => {
                let expr = self.expr()?;
                let horizon = if self.eat_kw("horizon") {
                    Some(self.expr()?)
                } else {
                    None
                };
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Minimize { expr, horizon })
            }
            SectionKind::Initial
            | SectionKind::Assertion
            | SectionKind::Invariant
            | SectionKind::Reachable
            | SectionKind::Attractive
            | SectionKind::Recurrent => {
                let first = self.pos;
                let expr = self.expr()?;
                let label = self.label(first, self.pos);
                let binders = self.suffix_binders()?;
                self.expect(&Tok::Semi)?;
                Ok(Stmt::Formula {
                    expr,
                    label,
                    binders,
                })
            }
        }
    }

    /// The text of tokens `a..b`, with every gap (whitespace, comments) shown as one space.
    fn label(&self, a: usize, b: usize) -> String {
        let mut out = String::new();
        let mut prev_end: Option<usize> = None;
        for t in self.toks.get(a..b).unwrap_or(&[]) {
            if let Some(e) = prev_end {
                if t.span.start > e {
                    out.push(' ');
                }
            }
            out.push_str(
                self.src
                    .text
                    .get(t.span.start..t.span.start + t.span.len)
                    .unwrap_or(""),
            );
            prev_end = Some(t.span.start + t.span.len);
        }
        out
    }

    fn suffix_binders(&mut self) -> Result<Vec<Binder>> {
        if self.eat_kw("for") {
            self.binders()
        } else {
            Ok(Vec::new())
        }
    }

    fn binders(&mut self) -> Result<Vec<Binder>> {
        let mut v = vec![self.binder()?];
        while self.eat(&Tok::Comma) {
            v.push(self.binder()?);
        }
        Ok(v)
    }

    fn binder(&mut self) -> Result<Binder> {
        let var = self.ident("a loop variable")?;
        self.expect_kw("in")?;
        let lo = self.additive()?;
        self.expect(&Tok::DotDot)?;
        let hi = self.additive()?;
        Ok(Binder { var, lo, hi })
    }

    fn lhs(&mut self) -> Result<Lhs> {
        let name = self.ident("a name")?;
        let mut indices = Vec::new();
        while self.eat(&Tok::LBrack) {
            indices.push(self.expr()?);
            self.expect(&Tok::RBrack)?;
        }
        let span = self.since(name.span);
        Ok(Lhs {
            name,
            indices,
            span,
        })
    }

    fn ty(&mut self) -> Result<TypeAst> {
        if self.eat_kw("bool") {
            return Ok(TypeAst::Bool);
        }
        if self.eat_kw("int") {
            self.expect(&Tok::LBrack)?;
            let lo = self.additive()?;
            self.expect(&Tok::DotDot)?;
            let hi = self.additive()?;
            self.expect(&Tok::RBrack)?;
            return Ok(TypeAst::Int(lo, hi));
        }
        if self.eat_kw("real") {
            self.expect(&Tok::LBrack)?;
            let lo = self.additive()?;
            self.expect(&Tok::DotDot)?;
            let hi = self.additive()?;
            self.expect(&Tok::RBrack)?;
            if !self.eat_kw("step") {
                return Err(self.unexpected("`step` (a fixed-point type needs a resolution, e.g. `real[0.0..1.0] step 0.25`)"));
            }
            let step = self.additive()?;
            return Ok(TypeAst::Real(lo, hi, step));
        }
        match self.peek() {
            Tok::Ident(s) if !is_kw(s) => Ok(TypeAst::Named(self.ident("a type")?)),
            _ => Err(self.unexpected(
                "a type (`bool`, `int[lo..hi]`, `real[lo..hi] step r` or an enumeration name)",
            )),
        }
    }

    fn table_lit(&mut self) -> Result<TableLit> {
        if *self.peek() == Tok::LBrack {
            let start = self.span();
            self.nest_in()?;
            self.bump();
            let mut items = Vec::new();
            if *self.peek() != Tok::RBrack {
                items.push(self.table_lit()?);
                while self.eat(&Tok::Comma) {
                    items.push(self.table_lit()?);
                }
            }
            self.expect(&Tok::RBrack)?;
            self.nest -= 1;
            Ok(TableLit::List(items, self.since(start)))
        } else {
            Ok(TableLit::Leaf(self.expr()?))
        }
    }

    fn nest_in(&mut self) -> Result<()> {
        self.nest += 1;
        if self.nest > MAX_DEPTH {
            return Err(self.err(
                self.span(),
                format!("nested too deeply (more than {MAX_DEPTH} levels)"),
                "nesting limit reached here",
            ));
        }
        Ok(())
    }

    fn mk(&self, kind: ExprKind, span: Span, depth: u32) -> Result<Expr> {
        if depth > MAX_DEPTH {
            return Err(self.err(
                span,
                format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
                "split it with `!definition`s",
            ));
        }
        Ok(Expr { kind, span, depth })
    }

    fn bin(&self, op: BinOp, a: Expr, b: Expr) -> Result<Expr> {
        let span = a.span.join(b.span);
        let d = a.depth.max(b.depth) + 1;
        self.mk(ExprKind::Bin(op, Box::new(a), Box::new(b)), span, d)
    }

    /// A full expression (lowest precedence).
    pub(crate) fn expr(&mut self) -> Result<Expr> {
        self.nest_in()?;
        let r = self.iff();
        self.nest -= 1;
        r
    }

    fn iff(&mut self) -> Result<Expr> {
        let mut a = self.implies()?;
        loop {
            if self.eat(&Tok::DArrow) || self.eat_kw("iff") {
                let b = self.implies()?;
                a = self.bin(BinOp::Iff, a, b)?;
            } else {
                return Ok(a);
            }
        }
    }

    fn implies(&mut self) -> Result<Expr> {
        // Right associative: collect operands, fold from the right.
        let mut xs = vec![self.or()?];
        while self.eat(&Tok::Arrow) || self.eat_kw("implies") {
            xs.push(self.or()?);
        }
        let mut r = match xs.pop() {
            Some(x) => x,
            None => return Err(self.unexpected("an expression")),
        };
        while let Some(a) = xs.pop() {
            r = self.bin(BinOp::Implies, a, r)?;
        }
        Ok(r)
    }

    fn nary(&self, and: bool, xs: Vec<Expr>) -> Result<Expr> {
        let span = match (xs.first(), xs.last()) {
            (Some(a), Some(b)) => a.span.join(b.span),
            _ => self.span(),
        };
        let d = xs.iter().map(|x| x.depth).max().unwrap_or(0) + 1;
        let kind = if and {
            ExprKind::And(xs)
        } else {
            ExprKind::Or(xs)
        };
        self.mk(kind, span, d)
    }

    fn or(&mut self) -> Result<Expr> {
        let a = self.xor()?;
        let mut xs = vec![a];
        while self.eat(&Tok::OrOr) || self.eat(&Tok::Or) || self.eat_kw("or") {
            xs.push(self.xor()?);
        }
        if xs.len() == 1 {
            return Ok(xs.remove(0));
        }
        self.nary(false, xs)
    }

    fn xor(&mut self) -> Result<Expr> {
        let mut a = self.and()?;
        while self.eat_kw("xor") {
            let b = self.and()?;
            a = self.bin(BinOp::Xor, a, b)?;
        }
        Ok(a)
    }

    fn and(&mut self) -> Result<Expr> {
        let a = self.not()?;
        let mut xs = vec![a];
        while self.eat(&Tok::AndAnd) || self.eat(&Tok::And) || self.eat_kw("and") {
            xs.push(self.not()?);
        }
        if xs.len() == 1 {
            return Ok(xs.remove(0));
        }
        self.nary(true, xs)
    }

    fn not(&mut self) -> Result<Expr> {
        if *self.peek() == Tok::Bang || self.is_kw("not") {
            let start = self.bump().span;
            self.nest_in()?;
            let a = self.not();
            self.nest -= 1;
            let a = a?;
            let span = start.join(a.span);
            let d = a.depth + 1;
            return self.mk(ExprKind::Not(Box::new(a)), span, d);
        }
        self.cmp()
    }

    fn cmp(&mut self) -> Result<Expr> {
        let a = self.additive()?;
        let op = match self.peek() {
            Tok::Eq => BinOp::Eq,
            Tok::Ne => BinOp::Ne,
            Tok::Lt => BinOp::Lt,
            Tok::Le => BinOp::Le,
            Tok::Gt => BinOp::Gt,
            Tok::Ge => BinOp::Ge,
            Tok::Ident(s) if s == "in" => {
                self.bump();
                self.expect(&Tok::LBrace)?;
                let mut items = Vec::new();
                if *self.peek() != Tok::RBrace {
                    loop {
                        let x = self.additive()?;
                        if self.eat(&Tok::DotDot) {
                            let y = self.additive()?;
                            items.push(SetItem::Range(x, y));
                        } else {
                            items.push(SetItem::One(x));
                        }
                        if !self.eat(&Tok::Comma) {
                            break;
                        }
                    }
                }
                self.expect(&Tok::RBrace)?;
                let span = self.since(a.span);
                let d = a.depth + 1;
                return self.mk(ExprKind::In(Box::new(a), items), span, d);
            }
            _ => return Ok(a),
        };
        self.bump();
        let b = self.additive()?;
        if matches!(
            self.peek(),
            Tok::Eq | Tok::Ne | Tok::Lt | Tok::Le | Tok::Gt | Tok::Ge
        ) {
            return Err(self
                .err(
                    self.span(),
                    "comparisons do not chain",
                    "second comparison operator",
                )
                .with_help("write `a < b and b < c`"));
        }
        self.bin(op, a, b)
    }

    fn additive(&mut self) -> Result<Expr> {
        let mut a = self.mul()?;
        loop {
            let op = match self.peek() {
                Tok::Plus => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => return Ok(a),
            };
            self.bump();
            let b = self.mul()?;
            a = self.bin(op, a, b)?;
        }
    }

    fn mul(&mut self) -> Result<Expr> {
        let mut a = self.unary()?;
        loop {
            let op = match self.peek() {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => return Ok(a),
            };
            self.bump();
            let b = self.unary()?;
            a = self.bin(op, a, b)?;
        }
    }

    fn unary(&mut self) -> Result<Expr> {
        if *self.peek() == Tok::Minus {
            let start = self.bump().span;
            self.nest_in()?;
            let a = self.unary();
            self.nest -= 1;
            let a = a?;
            let span = start.join(a.span);
            let d = a.depth + 1;
            return self.mk(ExprKind::Neg(Box::new(a)), span, d);
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<Expr> {
        let start = self.span();
        match self.peek().clone() {
            Tok::Int(i) => {
                self.bump();
                self.mk(ExprKind::Num(super::rat::Rat::int(i)), start, 1)
            }
            Tok::Dec(r) => {
                self.bump();
                self.mk(ExprKind::Num(r), start, 1)
            }
            Tok::LParen => {
                self.bump();
                let mut e = self.expr()?;
                self.expect(&Tok::RParen)?;
                e.span = self.since(start);
                Ok(e)
            }
            Tok::Ident(s) => match s.as_str() {
                "true" | "false" => {
                    self.bump();
                    self.mk(ExprKind::Bool(s == "true"), start, 1)
                }
                "if" => {
                    self.bump();
                    let c = self.expr()?;
                    self.expect_kw("then")?;
                    let a = self.expr()?;
                    self.expect_kw("else")?;
                    let b = self.expr()?;
                    let span = self.since(start);
                    let d = c.depth.max(a.depth).max(b.depth) + 1;
                    self.mk(
                        ExprKind::Ite(Box::new(c), Box::new(a), Box::new(b)),
                        span,
                        d,
                    )
                }
                "forall" | "exists" | "sum" => {
                    self.bump();
                    let q = match s.as_str() {
                        "forall" => Quant::Forall,
                        "exists" => Quant::Exists,
                        _ => Quant::Sum,
                    };
                    let b = self.binder()?;
                    self.expect(&Tok::Colon)?;
                    let body = self.expr()?;
                    let span = self.since(start);
                    let d = body.depth.max(b.lo.depth).max(b.hi.depth) + 1;
                    self.mk(ExprKind::Quant(q, Box::new(b), Box::new(body)), span, d)
                }
                _ if is_kw(&s) => Err(self.unexpected("an expression")),
                _ => {
                    let name = self.ident("a name")?;
                    if *self.peek() == Tok::LParen {
                        self.bump();
                        let mut args = Vec::new();
                        if *self.peek() != Tok::RParen {
                            args.push(self.expr()?);
                            while self.eat(&Tok::Comma) {
                                args.push(self.expr()?);
                            }
                        }
                        self.expect(&Tok::RParen)?;
                        let span = self.since(start);
                        let d = args.iter().map(|a| a.depth).max().unwrap_or(0) + 1;
                        return self.mk(ExprKind::Call(name, args), span, d);
                    }
                    let mut idx = Vec::new();
                    while self.eat(&Tok::LBrack) {
                        idx.push(self.expr()?);
                        self.expect(&Tok::RBrack)?;
                    }
                    let span = self.since(start);
                    let d = idx.iter().map(|a| a.depth).max().unwrap_or(0) + 1;
                    self.mk(ExprKind::Name(name, idx), span, d)
                }
            },
            _ => Err(self.unexpected("an expression")),
        }
    }
}

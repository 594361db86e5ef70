//! Syntax tree of a `.ctrln` file, before name resolution.

use super::rat::Rat;
use crate::model::Span;

/// A section kind (`!state`, `!invariant`, ...).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum SectionKind {
    Typedef,
    Constant,
    State,
    Input,
    Controllable,
    Definition,
    Transition,
    Initial,
    Assertion,
    Invariant,
    Reachable,
    Attractive,
    Recurrent,
    Minimize,
}

impl SectionKind {
    pub const ALL: [(&'static str, SectionKind); 14] = [
        ("typedef", SectionKind::Typedef),
        ("constant", SectionKind::Constant),
        ("state", SectionKind::State),
        ("input", SectionKind::Input),
        ("controllable", SectionKind::Controllable),
        ("definition", SectionKind::Definition),
        ("transition", SectionKind::Transition),
        ("initial", SectionKind::Initial),
        ("assertion", SectionKind::Assertion),
        ("invariant", SectionKind::Invariant),
        ("reachable", SectionKind::Reachable),
        ("attractive", SectionKind::Attractive),
        ("recurrent", SectionKind::Recurrent),
        ("minimize", SectionKind::Minimize),
    ];

    pub fn from_name(s: &str) -> Option<SectionKind> {
        SectionKind::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, k)| *k)
    }

    pub fn name(self) -> &'static str {
        SectionKind::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }
}

/// A name with its place.
#[derive(Clone, Debug)]
pub(crate) struct Ident {
    pub name: String,
    pub span: Span,
}

/// `i in lo..hi` (hi exclusive).
#[derive(Clone, Debug)]
pub(crate) struct Binder {
    pub var: Ident,
    pub lo: Expr,
    pub hi: Expr,
}

/// A possibly indexed name on the left of a declaration or assignment: `pos[i]`.
#[derive(Clone, Debug)]
pub(crate) struct Lhs {
    pub name: Ident,
    pub indices: Vec<Expr>,
    pub span: Span,
}

/// A declared type.
#[derive(Clone, Debug)]
pub(crate) enum TypeAst {
    Bool,
    Int(Expr, Expr),
    Real(Expr, Expr, Expr),
    Named(Ident),
}

/// A table literal: nested lists of constant expressions.
#[derive(Clone, Debug)]
pub(crate) enum TableLit {
    Leaf(Expr),
    List(Vec<TableLit>, Span),
}

/// One statement (a `for` block or a section-specific item).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub(crate) enum Stmt {
    For {
        binders: Vec<Binder>,
        body: Vec<Stmt>,
    },
    Typedef {
        name: Ident,
        variants: Vec<Ident>,
    },
    Const {
        name: Ident,
        expr: Expr,
    },
    Table {
        name: Ident,
        dims: Option<(Vec<Expr>, Span)>,
        value: TableLit,
    },
    Decl {
        names: Vec<Lhs>,
        ty: TypeAst,
        ty_span: Span,
        preferred: Option<Expr>,
        binders: Vec<Binder>,
    },
    Def {
        lhs: Lhs,
        expr: Expr,
        binders: Vec<Binder>,
    },
    Assign {
        lhs: Lhs,
        expr: Expr,
        binders: Vec<Binder>,
    },
    Formula {
        expr: Expr,
        label: String,
        binders: Vec<Binder>,
    },
    Minimize {
        expr: Expr,
        horizon: Option<Expr>,
    },
}

/// A section with its statements.
#[derive(Clone, Debug)]
pub(crate) struct Section {
    pub kind: SectionKind,
    pub stmts: Vec<Stmt>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum BinOp {
    Implies,
    Iff,
    Xor,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Quant {
    Forall,
    Exists,
    Sum,
}

/// An element of an `in` set: a value or an inclusive range.
#[derive(Clone, Debug)]
pub(crate) enum SetItem {
    One(Expr),
    Range(Expr, Expr),
}

#[derive(Clone, Debug)]
pub(crate) enum ExprKind {
    Bool(bool),
    Num(Rat),
    Name(Ident, Vec<Expr>),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    Ite(Box<Expr>, Box<Expr>, Box<Expr>),
    In(Box<Expr>, Vec<SetItem>),
    Call(Ident, Vec<Expr>),
    Quant(Quant, Box<Binder>, Box<Expr>),
}

/// An expression with its source span and tree depth.
#[derive(Clone, Debug)]
pub(crate) struct Expr {
    pub kind: ExprKind,
    pub span: Span,
    pub depth: u32,
}

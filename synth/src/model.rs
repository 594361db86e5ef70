//! The elaborated model: what a `.ctrln` file means once names, types, constants, loops and
//! definitions are resolved. The front-end (`lang`) produces it; the bit-blaster (`encode`)
//! and the explicit-state oracle consume it.
//!
//! Everything numeric is an exact integer here. Enumerations are variant indices and
//! fixed-point reals are scaled integers (`value = k * step`); [`View`] remembers how to show
//! them. Expressions live in one arena ([`Model::exprs`]) and refer to each other by
//! [`ExprId`], so a definition used many times is one shared node.

use miette::SourceSpan;
use serde::{Deserialize, Serialize};

/// Index of a variable in [`Model::vars`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct VarId(pub u32);

/// Index of an expression node in [`Model::exprs`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ExprId(pub u32);

/// Index of a constant table in [`Model::tables`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TableId(pub u32);

/// Who sets a variable.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Role {
    /// A state variable (`!state`), updated by `!transition`.
    State,
    /// An uncontrollable input (`!input`), chosen by the environment.
    Input,
    /// A controllable input (`!controllable`), chosen by the controller.
    Controllable,
}

/// The value set of a variable.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Domain {
    /// `false` / `true`.
    Bool,
    /// The integers `lo..=hi`.
    Int {
        /// Smallest value.
        lo: i64,
        /// Largest value.
        hi: i64,
    },
}

/// How a variable's raw value is shown to people (traces, reports, ports).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum View {
    /// A Boolean.
    Bool,
    /// A plain bounded integer.
    Int,
    /// An enumeration: the raw value indexes `variants`.
    Enum {
        /// The `!typedef` name.
        type_name: String,
        /// Variant names in declaration order.
        variants: Vec<String>,
    },
    /// A fixed-point real: the raw integer `k` means `k * num / den`.
    Fixed {
        /// Numerator of the resolution.
        num: i64,
        /// Denominator of the resolution (positive).
        den: i64,
    },
}

/// A declared variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    /// The name as written (with indices of a family expanded, e.g. `pos[2]`).
    pub name: String,
    /// Who sets it.
    pub role: Role,
    /// Raw value set.
    pub domain: Domain,
    /// How to show it.
    pub view: View,
    /// Where it was declared.
    pub span: Span,
    /// For controllables: the preferred (raw) value that triangulation tries first.
    pub preferred: Option<i64>,
}

/// A byte range in the model's source text.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Span {
    /// Byte offset of the first character.
    pub start: usize,
    /// Length in bytes.
    pub len: usize,
}

impl Span {
    /// A span from `start` covering `len` bytes.
    pub fn new(start: usize, len: usize) -> Self {
        Span { start, len }
    }
    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        let start = self.start.min(other.start);
        let end = (self.start + self.len).max(other.start + other.len);
        Span {
            start,
            len: end - start,
        }
    }
}

impl From<Span> for SourceSpan {
    fn from(s: Span) -> SourceSpan {
        SourceSpan::new(s.start.into(), s.len)
    }
}

/// The type of an expression node.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Ty {
    /// Boolean.
    Bool,
    /// Exact integer.
    Int,
}

/// Integer comparison operators.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Cmp {
    /// `=`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl Cmp {
    /// The comparison on integers.
    pub fn holds(self, a: i64, b: i64) -> bool {
        match self {
            Cmp::Eq => a == b,
            Cmp::Ne => a != b,
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }
}

/// Rounding of a division by a positive constant (used to rescale fixed-point values).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Rounding {
    /// `floor(a / d)`.
    Floor,
    /// Nearest, ties upward: `floor((2a + d) / 2d)`.
    Nearest,
}

/// An expression node. Operands refer to other nodes of the same arena.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Expr {
    /// A Boolean constant.
    Bool(bool),
    /// An integer constant.
    Int(i64),
    /// The current value of a variable.
    Var(VarId),
    /// Boolean negation.
    Not(ExprId),
    /// Conjunction (empty: true).
    And(Vec<ExprId>),
    /// Disjunction (empty: false).
    Or(Vec<ExprId>),
    /// Boolean exclusive or.
    Xor(ExprId, ExprId),
    /// Boolean implication.
    Implies(ExprId, ExprId),
    /// Boolean equality.
    Iff(ExprId, ExprId),
    /// Integer comparison.
    Cmp(Cmp, ExprId, ExprId),
    /// Integer sum.
    Add(ExprId, ExprId),
    /// Integer difference.
    Sub(ExprId, ExprId),
    /// Integer negation.
    Neg(ExprId),
    /// Integer product.
    Mul(ExprId, ExprId),
    /// Division by a positive constant.
    Div(ExprId, i64, Rounding),
    /// Smaller of two integers.
    Min(ExprId, ExprId),
    /// Larger of two integers.
    Max(ExprId, ExprId),
    /// Absolute value.
    Abs(ExprId),
    /// `if c then a else b` (both branches of one type).
    Ite(ExprId, ExprId, ExprId),
    /// Integer set membership.
    In(ExprId, Vec<i64>),
    /// Constant table look-up `table[index]`; an index outside the table is a proof
    /// obligation violation.
    Table(TableId, ExprId),
}

/// An arena node: expression, its type, and where it came from.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Node {
    /// The expression.
    pub expr: Expr,
    /// Its type.
    pub ty: Ty,
    /// Source location.
    pub span: Span,
}

/// A constant integer table indexed from `lo`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Table {
    /// The name as declared (flattened for multi-dimensional tables).
    pub name: String,
    /// Index of the first entry.
    pub lo: i64,
    /// Entries.
    pub values: Vec<i64>,
}

/// A labelled Boolean formula: one conjunct of an objective section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clause {
    /// The formula.
    pub expr: ExprId,
    /// The text of the formula (for messages).
    pub label: String,
    /// Where it was written.
    pub span: Span,
}

/// A `!minimize` cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// The per-tick cost ζ (an integer expression).
    pub expr: ExprId,
    /// Declared horizon in ticks, when given.
    pub horizon: Option<u32>,
    /// Where it was written.
    pub span: Span,
}

/// A complete elaborated model.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// Model name (file stem).
    pub name: String,
    /// The file name and text the model came from (for diagnostics of later stages; empty
    /// for models built in code).
    pub source: ModelSource,
    /// Variables in declaration order.
    pub vars: Vec<Variable>,
    /// The expression arena.
    pub exprs: Vec<Node>,
    /// Constant tables.
    pub tables: Vec<Table>,
    /// Named definitions (`!definition`), kept for traces and reports.
    pub definitions: Vec<(String, ExprId)>,
    /// Next-state functions; a state variable without one keeps its value.
    pub transitions: Vec<(VarId, ExprId)>,
    /// Initial-state predicates (over state variables), conjoined.
    pub initial: Vec<Clause>,
    /// Environment assumptions (over states and uncontrollable inputs), conjoined.
    pub assertions: Vec<Clause>,
    /// Safety objective σ (over states and all inputs), conjoined.
    pub invariants: Vec<Clause>,
    /// Targets that must stay reachable.
    pub reachable: Vec<Clause>,
    /// Targets every run must reach.
    pub attractive: Vec<Clause>,
    /// Targets every run must visit infinitely often.
    pub recurrent: Vec<Clause>,
    /// Optional cost to minimise.
    pub minimize: Option<Cost>,
}

/// Where a model came from, so that later stages report `file:line:col` too.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelSource {
    /// File name as given.
    pub file: String,
    /// The full text.
    pub text: String,
}

/// A value of the model's semantics.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Value {
    /// Boolean.
    Bool(bool),
    /// Integer.
    Int(i64),
}

impl Value {
    /// The Boolean, or panic-free `false` for integers (callers type-check first).
    pub fn as_bool(self) -> bool {
        matches!(self, Value::Bool(true))
    }
    /// The integer (Booleans as 0/1).
    pub fn as_int(self) -> i64 {
        match self {
            Value::Int(i) => i,
            Value::Bool(b) => b as i64,
        }
    }
}

/// Why an expression has no value: a proof obligation failed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Undefined {
    /// The node whose obligation failed (a table look-up out of range, or an overflow of
    /// the exact 63-bit arithmetic).
    pub at: ExprId,
}

impl Model {
    /// The node of an expression.
    pub fn node(&self, e: ExprId) -> &Node {
        &self.exprs[e.0 as usize]
    }

    /// The declaration of a variable.
    pub fn var(&self, v: VarId) -> &Variable {
        &self.vars[v.0 as usize]
    }

    /// Push a node and return its id.
    pub fn push(&mut self, expr: Expr, ty: Ty, span: Span) -> ExprId {
        self.exprs.push(Node { expr, ty, span });
        ExprId((self.exprs.len() - 1) as u32)
    }

    /// Ids of the variables with the given role, in declaration order.
    pub fn vars_with(&self, role: Role) -> Vec<VarId> {
        (0..self.vars.len() as u32)
            .map(VarId)
            .filter(|v| self.var(*v).role == role)
            .collect()
    }

    /// The next-state function of a state variable, if it has one.
    pub fn transition(&self, v: VarId) -> Option<ExprId> {
        self.transitions
            .iter()
            .find(|(x, _)| *x == v)
            .map(|(_, e)| *e)
    }

    /// Reference semantics: evaluate `e` with variable values given by `env` (raw values,
    /// Booleans as 0/1). This is the deliberately simple interpreter that the bit-blaster and
    /// the explicit-state oracle are checked against.
    pub fn eval(&self, e: ExprId, env: &dyn Fn(VarId) -> i64) -> Result<Value, Undefined> {
        use Value::{Bool as B, Int as I};
        let ov = |x: Option<i64>| x.map(I).ok_or(Undefined { at: e });
        let int = |x: ExprId| self.eval(x, env).map(Value::as_int);
        let boo = |x: ExprId| self.eval(x, env).map(Value::as_bool);
        Ok(match &self.node(e).expr {
            Expr::Bool(b) => B(*b),
            Expr::Int(i) => I(*i),
            Expr::Var(v) => match self.var(*v).domain {
                Domain::Bool => B(env(*v) != 0),
                Domain::Int { .. } => I(env(*v)),
            },
            Expr::Not(a) => B(!boo(*a)?),
            Expr::And(xs) => {
                let mut r = true;
                for x in xs {
                    r &= boo(*x)?;
                }
                B(r)
            }
            Expr::Or(xs) => {
                let mut r = false;
                for x in xs {
                    r |= boo(*x)?;
                }
                B(r)
            }
            Expr::Xor(a, b) => B(boo(*a)? ^ boo(*b)?),
            Expr::Implies(a, b) => B(!boo(*a)? || boo(*b)?),
            Expr::Iff(a, b) => B(boo(*a)? == boo(*b)?),
            Expr::Cmp(op, a, b) => B(op.holds(int(*a)?, int(*b)?)),
            Expr::Add(a, b) => ov(int(*a)?.checked_add(int(*b)?))?,
            Expr::Sub(a, b) => ov(int(*a)?.checked_sub(int(*b)?))?,
            Expr::Neg(a) => ov(int(*a)?.checked_neg())?,
            Expr::Mul(a, b) => ov(int(*a)?.checked_mul(int(*b)?))?,
            Expr::Div(a, d, r) => {
                let a = int(*a)?;
                if *d <= 0 {
                    return Err(Undefined { at: e });
                }
                match r {
                    Rounding::Floor => I(a.div_euclid(*d)),
                    // floor((2a + d) / 2d), computed in i128 so it cannot overflow.
                    Rounding::Nearest => {
                        let q = (2 * a as i128 + *d as i128).div_euclid(2 * *d as i128);
                        ov(i64::try_from(q).ok())?
                    }
                }
            }
            Expr::Min(a, b) => I(int(*a)?.min(int(*b)?)),
            Expr::Max(a, b) => I(int(*a)?.max(int(*b)?)),
            Expr::Abs(a) => ov(int(*a)?.checked_abs())?,
            Expr::Ite(c, a, b) => {
                if boo(*c)? {
                    self.eval(*a, env)?
                } else {
                    self.eval(*b, env)?
                }
            }
            Expr::In(a, set) => B(set.contains(&int(*a)?)),
            Expr::Table(t, i) => {
                let t = &self.tables[t.0 as usize];
                let k = int(*i)? - t.lo;
                match usize::try_from(k).ok().and_then(|k| t.values.get(k)) {
                    Some(v) => I(*v),
                    None => return Err(Undefined { at: e }),
                }
            }
        })
    }
}

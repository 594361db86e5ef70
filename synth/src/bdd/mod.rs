//! The one small BDD interface that every algorithm in this crate goes through.
//!
//! Synthesis, verification and code generation never touch a BDD library directly: they are
//! generic over [`Engine`]. Engines are interchangeable (in the spirit of the Python `dd`
//! package): [`Biodivine`] on `biodivine-lib-bdd`, [`Oxidd`] on `oxidd` (complement-edge
//! BDDs in one shared manager) and [`Sifting`], our own package with dynamic variable
//! reordering. Generic tests run on all three.
//!
//! Variables are small index newtypes ([`Var`]); their index *is* their position in the static
//! variable order (index 0 is the root-most level), or, for [`Sifting`], in the initial order
//! (it moves variables between levels while it works; a variable keeps its index).
//!
//! Every operation that can grow a diagram returns `Result<_, Exhausted>`: an engine carries a
//! [`Budget`] (node limit and deadline), and an operation that would exceed it stops with a clear
//! reason instead of running the machine out of memory.

mod biodivine;
mod dag;
mod oxidd;
mod resift;
mod sifting;
#[cfg(test)]
mod tests;

pub use self::oxidd::{Oxidd, OxiddBdd};
pub use biodivine::Biodivine;
pub use dag::{Dag, DagNode, DagPart, NodeRef};
pub use sifting::{SiftStats, Sifting, SiftingBdd};

use std::fmt;
use std::time::{Duration, Instant};

/// A BDD variable. The index is the variable's level in the static order (0 = top).
#[derive(
    Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct Var(pub u32);

impl Var {
    /// The index as `usize`, for indexing per-variable tables.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "v{}", self.0)
    }
}

/// A resource limit that ended a computation.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Exhausted {
    /// A single diagram would have grown past the node limit.
    #[error("BDD node limit of {limit} nodes exceeded")]
    Nodes {
        /// The configured limit.
        limit: usize,
    },
    /// The time budget ran out.
    #[error("time budget of {:.1} s exceeded", .limit.as_secs_f64())]
    Time {
        /// The configured budget.
        limit: Duration,
    },
}

/// Resource limits for an engine: a per-diagram node limit and a wall-clock deadline.
#[derive(Clone, Copy, Debug, Default)]
pub struct Budget {
    /// Largest diagram (in nodes) any single operation may produce.
    pub max_nodes: Option<usize>,
    /// Time budget, counted from [`Budget::start`].
    pub timeout: Option<Duration>,
    /// When the clock started.
    pub start: Option<Instant>,
    /// Worker threads an engine may use for one operation (0 or 1: single-threaded).
    /// Engines without parallel operations ignore it.
    pub threads: usize,
}

impl Budget {
    /// No limits at all (single-threaded).
    pub fn unlimited() -> Self {
        Budget::default()
    }

    /// The same limits with `threads` worker threads.
    pub fn with_threads(self, threads: usize) -> Self {
        Budget { threads, ..self }
    }

    /// A budget with the given limits whose clock starts now.
    pub fn new(max_nodes: Option<usize>, timeout: Option<Duration>) -> Self {
        Budget {
            max_nodes,
            timeout,
            start: Some(Instant::now()),
            threads: 1,
        }
    }

    /// Fails when the deadline has passed.
    pub fn check_time(&self) -> Result<(), Exhausted> {
        if let (Some(limit), Some(start)) = (self.timeout, self.start) {
            if start.elapsed() > limit {
                return Err(Exhausted::Time { limit });
            }
        }
        Ok(())
    }
}

/// A binary Boolean operator.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// Conjunction.
    And,
    /// Disjunction.
    Or,
    /// Exclusive or.
    Xor,
    /// Equivalence.
    Iff,
    /// Implication `a -> b`.
    Imp,
    /// `a and not b`.
    AndNot,
}

impl Op {
    /// The operator applied to two Booleans.
    pub fn apply(self, a: bool, b: bool) -> bool {
        match self {
            Op::And => a && b,
            Op::Or => a || b,
            Op::Xor => a ^ b,
            Op::Iff => a == b,
            Op::Imp => !a || b,
            Op::AndNot => a && !b,
        }
    }
}

/// The BDD operations that synthesis, verification and code generation need.
///
/// All diagrams of one engine share its variable set; `num_vars` is fixed when the engine is
/// made. Implementations must be canonical: two diagrams are `==` exactly when they denote the
/// same function.
pub trait Engine: Sized {
    /// A diagram handle. Cheap to clone is nice but not required.
    type Bdd: Clone + PartialEq + Eq + std::hash::Hash + fmt::Debug;

    /// A short name for reports (`biodivine`, ...).
    const NAME: &'static str;

    /// Whether the engine reorders its variables dynamically (then the static order is only
    /// a starting point, and searching several is not worth building each).
    const REORDERS: bool = false;

    /// A fresh engine over `num_vars` variables with the given budget.
    fn new(num_vars: u32, budget: Budget) -> Self;

    /// Number of variables.
    fn num_vars(&self) -> u32;
    /// The budget in force.
    fn budget(&self) -> &Budget;
    /// Largest diagram produced so far (nodes), for reports.
    fn peak_nodes(&self) -> usize;
    /// Replace the node limit of the budget in force (`--max-nodes`), keeping every
    /// diagram. Returns `false` when the engine cannot (the default; its limit is then
    /// unchanged, and a caller that needs the new limit builds a fresh engine).
    fn set_max_nodes(&mut self, max_nodes: Option<usize>) -> bool {
        let _ = max_nodes;
        false
    }

    /// The constant function.
    fn constant(&self, value: bool) -> Self::Bdd;
    /// The literal `v` (when `positive`) or `!v`.
    fn literal(&self, v: Var, positive: bool) -> Self::Bdd;
    /// Negation (never grows the diagram).
    fn not(&self, a: &Self::Bdd) -> Self::Bdd;
    /// `a op b`.
    fn apply(&self, op: Op, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted>;
    /// `if c then t else e`.
    fn ite(&self, c: &Self::Bdd, t: &Self::Bdd, e: &Self::Bdd) -> Result<Self::Bdd, Exhausted>;
    /// `exists vars. a`.
    fn exists(&self, a: &Self::Bdd, vars: &[Var]) -> Result<Self::Bdd, Exhausted>;
    /// `forall vars. a`.
    fn forall(&self, a: &Self::Bdd, vars: &[Var]) -> Result<Self::Bdd, Exhausted>;
    /// Fused `exists vars. (a op b)` (the relational product when `op` is `And`).
    fn apply_exists(
        &self,
        op: Op,
        a: &Self::Bdd,
        b: &Self::Bdd,
        vars: &[Var],
    ) -> Result<Self::Bdd, Exhausted>;
    /// Fused `forall vars. (a op b)`.
    fn apply_forall(
        &self,
        op: Op,
        a: &Self::Bdd,
        b: &Self::Bdd,
        vars: &[Var],
    ) -> Result<Self::Bdd, Exhausted>;
    /// Cofactor: fix the given variables to constants.
    fn restrict(&self, a: &Self::Bdd, assignment: &[(Var, bool)]) -> Self::Bdd;
    /// Some function that agrees with `a` wherever `care` holds, as small as the engine
    /// finds cheaply (Coudert and Madre's `restrict` on the sifting engine). The default
    /// returns `a` itself.
    fn simplify(&self, a: &Self::Bdd, care: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        let _ = care;
        Ok(a.clone())
    }
    /// Simultaneous substitution (vector compose): every `v` in `subst` is replaced by its
    /// function at once. Variables not listed stay as they are.
    fn compose(&self, a: &Self::Bdd, subst: &[(Var, Self::Bdd)]) -> Result<Self::Bdd, Exhausted>;

    /// Rename variables (`from` → `to`). The default goes through [`Engine::compose`];
    /// engines override it with a structural relabelling when the map preserves the order.
    fn rename(&self, a: &Self::Bdd, map: &[(Var, Var)]) -> Result<Self::Bdd, Exhausted> {
        let subst: Vec<(Var, Self::Bdd)> = map.iter().map(|(f, t)| (*f, self.var(*t))).collect();
        self.compose(a, &subst)
    }

    /// Is this the constant `value`?
    fn is_const(&self, a: &Self::Bdd, value: bool) -> bool;
    /// Number of internal (decision) nodes.
    fn node_count(&self, a: &Self::Bdd) -> usize;
    /// The variables the function depends on, sorted.
    fn support(&self, a: &Self::Bdd) -> Vec<Var>;
    /// Evaluate under a full assignment indexed by variable.
    fn eval(&self, a: &Self::Bdd, assignment: &[bool]) -> bool;
    /// Number of satisfying assignments over all `num_vars` variables.
    fn sat_count(&self, a: &Self::Bdd) -> f64;
    /// One satisfying partial assignment (a cube), or `None` for the constant false.
    fn pick_cube(&self, a: &Self::Bdd) -> Option<Vec<(Var, bool)>>;

    /// Export the shared DAG of several roots (shared nodes appear once).
    fn to_dag(&self, roots: &[Self::Bdd]) -> Dag;
    /// Import one root of a DAG (the inverse of [`Engine::to_dag`]).
    fn import_dag(&self, dag: &Dag, root: NodeRef) -> Result<Self::Bdd, Exhausted>;

    // ----- Derived operations -------------------------------------------------------------

    /// `a and b`.
    fn and(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        self.apply(Op::And, a, b)
    }
    /// `a or b`.
    fn or(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        self.apply(Op::Or, a, b)
    }
    /// `a xor b`.
    fn xor(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        self.apply(Op::Xor, a, b)
    }
    /// `a <-> b`.
    fn iff(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        self.apply(Op::Iff, a, b)
    }
    /// `a -> b`.
    fn imp(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<Self::Bdd, Exhausted> {
        self.apply(Op::Imp, a, b)
    }
    /// The constant true.
    fn tt(&self) -> Self::Bdd {
        self.constant(true)
    }
    /// The constant false.
    fn ff(&self) -> Self::Bdd {
        self.constant(false)
    }
    /// The positive literal `v`.
    fn var(&self, v: Var) -> Self::Bdd {
        self.literal(v, true)
    }
    /// Conjunction of many diagrams (balanced, to keep intermediates small).
    fn and_all(&self, items: &[Self::Bdd]) -> Result<Self::Bdd, Exhausted> {
        self.fold_balanced(Op::And, items, true)
    }
    /// Disjunction of many diagrams (balanced).
    fn or_all(&self, items: &[Self::Bdd]) -> Result<Self::Bdd, Exhausted> {
        self.fold_balanced(Op::Or, items, false)
    }
    /// Balanced fold of `op` over `items`, `unit` for none.
    fn fold_balanced(
        &self,
        op: Op,
        items: &[Self::Bdd],
        unit: bool,
    ) -> Result<Self::Bdd, Exhausted> {
        match items.len() {
            0 => Ok(self.constant(unit)),
            1 => Ok(items[0].clone()),
            n => {
                let (l, r) = items.split_at(n / 2);
                let l = self.fold_balanced(op, l, unit)?;
                let r = self.fold_balanced(op, r, unit)?;
                self.apply(op, &l, &r)
            }
        }
    }
    /// Does `a` imply `b` everywhere?
    fn implies(&self, a: &Self::Bdd, b: &Self::Bdd) -> Result<bool, Exhausted> {
        let d = self.apply(Op::AndNot, a, b)?;
        Ok(self.is_const(&d, false))
    }
    /// The conjunction of literals of a cube.
    fn cube(&self, lits: &[(Var, bool)]) -> Result<Self::Bdd, Exhausted> {
        let mut sorted: Vec<(Var, bool)> = lits.to_vec();
        sorted.sort();
        let mut acc = self.tt();
        for (v, b) in sorted.into_iter().rev() {
            acc = self.and(&self.literal(v, b), &acc)?;
        }
        Ok(acc)
    }
}

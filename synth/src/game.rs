//! The symbolic game that every front-end produces and every algorithm solves.
//!
//! Semantics, one tick: in state `X` the environment picks uncontrollable inputs `U` with
//! `assume(X, U)`; the controller then picks controllable inputs `C`; `safe(X, U, C)` must
//! hold; then every latch updates at once, `x_i := f_i(X, U, C)`.
//!
//! Each state bit has a current and a next BDD variable, adjacent in the order; next-state
//! variables only appear in intermediate results (pre-images and images).

use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::model::{Span, View};
use serde::{Deserialize, Serialize};

/// What a BDD variable stands for.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BitRole {
    /// A current-state bit.
    State,
    /// The next-state copy of a state bit.
    Next,
    /// An uncontrollable input bit.
    Input,
    /// A controllable input bit.
    Control,
}

/// A BDD variable's name and role.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bit {
    /// Human-readable name (`pz[3]`, or an AIGER symbol).
    pub name: String,
    /// Role.
    pub role: BitRole,
}

/// A state bit with its next-state function.
#[derive(Clone, Debug)]
pub struct Latch<E: Engine> {
    /// Current-state variable.
    pub cur: Var,
    /// Next-state variable.
    pub next: Var,
    /// Next-state function over state, input and control bits.
    pub func: E::Bdd,
}

/// A controllable bit, in triangulation order.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Control {
    /// Its variable.
    pub var: Var,
    /// The value triangulation picks when both are allowed.
    pub prefer: bool,
}

/// A model-level variable made of bits (LSB first), for decoding traces and naming ports.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signal {
    /// The model name of the variable.
    pub name: String,
    /// State, input or control (never `Next`).
    pub role: BitRole,
    /// Its bits, least significant first (current-state variables for state).
    pub bits: Vec<Var>,
    /// Raw value = `offset + unsigned(bits)`.
    pub offset: i64,
    /// Largest raw value (codes above it are invalid).
    pub max: i64,
    /// How to show a raw value.
    pub view: View,
}

impl Signal {
    /// Decode a raw value from a full assignment.
    pub fn decode(&self, assignment: &[bool]) -> i64 {
        let mut u: i64 = 0;
        for (i, v) in self.bits.iter().enumerate() {
            if assignment[v.index()] {
                u |= 1 << i;
            }
        }
        self.offset + u
    }

    /// Write a raw value's code into an assignment.
    pub fn encode(&self, value: i64, assignment: &mut [bool]) {
        let u = value - self.offset;
        for (i, v) in self.bits.iter().enumerate() {
            assignment[v.index()] = (u >> i) & 1 == 1;
        }
    }

    /// Show a raw value as the model would write it.
    pub fn show(&self, raw: i64) -> String {
        match &self.view {
            View::Bool => (raw != 0).to_string(),
            View::Int => raw.to_string(),
            View::Enum { variants, .. } => variants
                .get(raw as usize)
                .cloned()
                .unwrap_or_else(|| format!("<invalid {raw}>")),
            View::Fixed { num, den } => {
                let x = raw as f64 * *num as f64 / *den as f64;
                format!("{x}")
            }
        }
    }
}

/// A labelled Boolean condition (an invariant conjunct, an obligation, a target).
#[derive(Clone, Debug)]
pub struct Guard<E: Engine> {
    /// Text for messages (`vz <= vmax`, `range of pz := ...`, `AIGER output 0`).
    pub label: String,
    /// Where it was written, for model games.
    pub span: Option<Span>,
    /// The condition.
    pub bdd: E::Bdd,
}

/// The kind of a liveness objective.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Goal {
    /// `!reachable`: from every reachable controlled state the target stays reachable.
    Reachable,
    /// `!attractive`: every run reaches the target.
    Attractive,
    /// Recurrence: every run visits the target infinitely often.
    Recurrent,
}

/// A liveness objective over current-state bits.
#[derive(Clone, Debug)]
pub struct Objective<E: Engine> {
    /// Which kind.
    pub goal: Goal,
    /// The target set.
    pub target: Guard<E>,
}

/// A symbolic game (see the module documentation for the semantics).
#[derive(Debug)]
pub struct Game<E: Engine> {
    /// The engine that owns every diagram below.
    pub engine: E,
    /// Name (model name or file stem).
    pub name: String,
    /// Every BDD variable, by index.
    pub bits: Vec<Bit>,
    /// State bits with their next-state functions.
    pub latches: Vec<Latch<E>>,
    /// Uncontrollable input bits.
    pub inputs: Vec<Var>,
    /// Controllable bits in triangulation order.
    pub controls: Vec<Control>,
    /// Model-level variables.
    pub signals: Vec<Signal>,
    /// Initial states (over current-state bits).
    pub init: E::Bdd,
    /// Environment assumption (over state and input bits).
    pub assume: E::Bdd,
    /// Safety conjuncts (over state, input and control bits), each must hold every tick.
    pub safe: Vec<Guard<E>>,
    /// Liveness objectives.
    pub objectives: Vec<Objective<E>>,
}

impl<E: Engine> Game<E> {
    /// Current-state variables.
    pub fn state_vars(&self) -> Vec<Var> {
        self.latches.iter().map(|l| l.cur).collect()
    }

    /// Next-state variables.
    pub fn next_vars(&self) -> Vec<Var> {
        self.latches.iter().map(|l| l.next).collect()
    }

    /// Controllable variables in triangulation order.
    pub fn control_vars(&self) -> Vec<Var> {
        self.controls.iter().map(|c| c.var).collect()
    }

    /// The conjunction of all safety conjuncts.
    pub fn safe_all(&self) -> Result<E::Bdd, Exhausted> {
        let items: Vec<E::Bdd> = self.safe.iter().map(|g| g.bdd.clone()).collect();
        self.engine.and_all(&items)
    }

    /// Rename a set over current-state variables to the same set over next-state variables.
    pub fn to_next(&self, s: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let map: Vec<(Var, Var)> = self.latches.iter().map(|l| (l.cur, l.next)).collect();
        self.engine.rename(s, &map)
    }

    /// Rename a set over next-state variables back to current-state variables.
    pub fn to_cur(&self, s: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let map: Vec<(Var, Var)> = self.latches.iter().map(|l| (l.next, l.cur)).collect();
        self.engine.rename(s, &map)
    }

    /// `S(f(X, U, C))`: a set over current-state variables pulled back through the
    /// next-state functions (the substituted pre-image).
    pub fn pull_back(&self, s: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let n = self.to_next(s)?;
        let map: Vec<(Var, E::Bdd)> = self
            .latches
            .iter()
            .map(|l| (l.next, l.func.clone()))
            .collect();
        self.engine.compose(&n, &map)
    }

    /// Number of current states in a set over current-state variables.
    pub fn count_states(&self, s: &E::Bdd) -> f64 {
        let other = self.engine.num_vars() as i32 - self.latches.len() as i32;
        self.engine.sat_count(s) / 2f64.powi(other)
    }

    /// The transition relation restricted by `guard` (over X, U, C), with X' bound: used by
    /// the independent forward checker.
    pub fn relation(&self, guard: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let mut parts = vec![guard.clone()];
        for l in &self.latches {
            parts.push(
                self.engine
                    .apply(Op::Iff, &self.engine.var(l.next), &l.func)?,
            );
        }
        self.engine.and_all(&parts)
    }

    /// The value of every next-state function for one full assignment.
    pub fn step_bits(&self, assignment: &[bool]) -> Vec<bool> {
        self.latches
            .iter()
            .map(|l| self.engine.eval(&l.func, assignment))
            .collect()
    }

    /// Name of a variable.
    pub fn bit_name(&self, v: Var) -> &str {
        &self.bits[v.index()].name
    }
}

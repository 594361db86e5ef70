//! The controller file (`dcs synth -o controller.json`): a self-contained, engine-neutral
//! description of the controlled program — variables, next-state functions, initial states,
//! assumptions, safety conjuncts, objectives and the triangulated controller — as roots of
//! one shared BDD [`Dag`]. `hdlgen`, `dcs verify` and `dcs run` read it back into any engine.

use crate::bdd::{Budget, Dag, Engine, Exhausted, NodeRef, Var};
use crate::game::{Bit, Control, Game, Goal, Guard, Latch, Objective, Signal};
use crate::solve::{Controller, Solution};
use serde::{Deserialize, Serialize};

/// The format tag written into every controller file.
pub const FORMAT: &str = "dcsflow-controller/1";

/// A latch in the file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatchEntry {
    /// Current-state variable.
    pub cur: Var,
    /// Next-state variable.
    pub next: Var,
    /// Root of the next-state function in [`ControllerFile::dag`].
    pub func: NodeRef,
}

/// A controllable bit in the file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControlEntry {
    /// Its variable.
    pub var: Var,
    /// Preferred value.
    pub prefer: bool,
    /// Root of its controller function `f_i(X, U, c_<i)`.
    pub func: NodeRef,
}

/// A labelled condition in the file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GuardEntry {
    /// Label.
    pub label: String,
    /// Root.
    pub root: NodeRef,
}

/// A liveness objective in the file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObjectiveEntry {
    /// Kind.
    pub goal: Goal,
    /// Target.
    pub target: GuardEntry,
}

/// Why a controller file is inconsistent.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FileError {
    /// The `format` tag is not [`FORMAT`].
    #[error("unknown format `{0}`, expected `{FORMAT}`")]
    Format(String),
    /// A DAG node names a missing variable or a child that does not come before it.
    #[error("DAG node {0} is malformed")]
    Node(usize),
    /// A root points past the end of the DAG.
    #[error("a root points outside the DAG")]
    Root,
    /// A variable index is out of range.
    #[error("a variable index is out of range")]
    Var,
}

/// The whole controller file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Model name.
    pub name: String,
    /// The engine that synthesized it.
    pub engine: String,
    /// Every BDD variable.
    pub bits: Vec<Bit>,
    /// Model-level variables.
    pub signals: Vec<Signal>,
    /// Uncontrollable inputs.
    pub inputs: Vec<Var>,
    /// State bits.
    pub latches: Vec<LatchEntry>,
    /// Controllable bits with their controller functions, in order.
    pub controls: Vec<ControlEntry>,
    /// Initial states.
    pub init: NodeRef,
    /// Environment assumption.
    pub assume: NodeRef,
    /// Safety conjuncts.
    pub safe: Vec<GuardEntry>,
    /// Liveness objectives.
    pub objectives: Vec<ObjectiveEntry>,
    /// Winning region.
    pub winning: NodeRef,
    /// All functions, shared.
    pub dag: Dag,
}

impl ControllerFile {
    /// Package a game and its triangulated controller.
    pub fn new<E: Engine>(game: &Game<E>, sol: &Solution<E>, ctl: &Controller<E>) -> Self {
        let e = &game.engine;
        let mut roots: Vec<E::Bdd> = Vec::new();
        let mut take = |b: &E::Bdd| {
            roots.push(b.clone());
            roots.len() - 1
        };
        let latches: Vec<(Var, Var, usize)> = game
            .latches
            .iter()
            .map(|l| (l.cur, l.next, take(&l.func)))
            .collect();
        let controls: Vec<(Var, bool, usize)> = game
            .controls
            .iter()
            .zip(&ctl.funcs)
            .map(|(c, (_, f))| (c.var, c.prefer, take(f)))
            .collect();
        let init = take(&game.init);
        let assume = take(&game.assume);
        let safe: Vec<(String, usize)> = game
            .safe
            .iter()
            .map(|g| (g.label.clone(), take(&g.bdd)))
            .collect();
        let objectives: Vec<(Goal, String, usize)> = game
            .objectives
            .iter()
            .map(|o| (o.goal, o.target.label.clone(), take(&o.target.bdd)))
            .collect();
        let winning = take(&sol.winning);
        let dag = e.to_dag(&roots);
        let r = |i: usize| dag.roots[i];
        ControllerFile {
            format: FORMAT.into(),
            name: game.name.clone(),
            engine: E::NAME.into(),
            bits: game.bits.clone(),
            signals: game.signals.clone(),
            inputs: game.inputs.clone(),
            latches: latches
                .iter()
                .map(|(cur, next, i)| LatchEntry {
                    cur: *cur,
                    next: *next,
                    func: r(*i),
                })
                .collect(),
            controls: controls
                .iter()
                .map(|(var, prefer, i)| ControlEntry {
                    var: *var,
                    prefer: *prefer,
                    func: r(*i),
                })
                .collect(),
            init: r(init),
            assume: r(assume),
            safe: safe
                .iter()
                .map(|(label, i)| GuardEntry {
                    label: label.clone(),
                    root: r(*i),
                })
                .collect(),
            objectives: objectives
                .iter()
                .map(|(goal, label, i)| ObjectiveEntry {
                    goal: *goal,
                    target: GuardEntry {
                        label: label.clone(),
                        root: r(*i),
                    },
                })
                .collect(),
            winning: r(winning),
            dag: dag.clone(),
        }
    }

    /// Check internal consistency (indices in range, children before parents), so that a
    /// hand-edited or truncated file is rejected instead of crashing a reader.
    pub fn validate(&self) -> Result<(), FileError> {
        let n = self.bits.len();
        let var_ok = |v: Var| v.index() < n;
        let ok_ref = |r: NodeRef, limit: usize| match r {
            NodeRef::Node(i) => (i as usize) < limit,
            _ => true,
        };
        if self.format != FORMAT {
            return Err(FileError::Format(self.format.clone()));
        }
        for (i, node) in self.dag.nodes.iter().enumerate() {
            if !var_ok(node.var) || !ok_ref(node.lo, i) || !ok_ref(node.hi, i) {
                return Err(FileError::Node(i));
            }
        }
        let m = self.dag.nodes.len();
        let mut roots = vec![self.init, self.assume, self.winning];
        roots.extend(self.latches.iter().map(|l| l.func));
        roots.extend(self.controls.iter().map(|c| c.func));
        roots.extend(self.safe.iter().map(|g| g.root));
        roots.extend(self.objectives.iter().map(|o| o.target.root));
        if roots.iter().any(|r| !ok_ref(*r, m)) {
            return Err(FileError::Root);
        }
        let mut vars: Vec<Var> = self.inputs.clone();
        vars.extend(self.latches.iter().flat_map(|l| [l.cur, l.next]));
        vars.extend(self.controls.iter().map(|c| c.var));
        vars.extend(self.signals.iter().flat_map(|s| s.bits.iter().copied()));
        if vars.iter().any(|v| !var_ok(*v)) {
            return Err(FileError::Var);
        }
        Ok(())
    }

    /// Rebuild the game and the controller on engine `E`. Call [`ControllerFile::validate`]
    /// first on untrusted input.
    pub fn load<E: Engine>(&self, budget: Budget) -> Result<(Game<E>, Controller<E>), Exhausted> {
        let e = E::new(self.bits.len() as u32, budget);
        let b = |r: NodeRef| e.import_dag(&self.dag, r);
        let latches = self
            .latches
            .iter()
            .map(|l| {
                Ok(Latch {
                    cur: l.cur,
                    next: l.next,
                    func: b(l.func)?,
                })
            })
            .collect::<Result<Vec<_>, Exhausted>>()?;
        let funcs = self
            .controls
            .iter()
            .map(|c| Ok((c.var, b(c.func)?)))
            .collect::<Result<Vec<_>, Exhausted>>()?;
        let guard = |g: &GuardEntry| -> Result<Guard<E>, Exhausted> {
            Ok(Guard {
                label: g.label.clone(),
                span: None,
                bdd: b(g.root)?,
            })
        };
        let safe = self
            .safe
            .iter()
            .map(guard)
            .collect::<Result<Vec<_>, Exhausted>>()?;
        let objectives = self
            .objectives
            .iter()
            .map(|o| {
                Ok(Objective {
                    goal: o.goal,
                    target: guard(&o.target)?,
                })
            })
            .collect::<Result<Vec<_>, Exhausted>>()?;
        let init = b(self.init)?;
        let assume = b(self.assume)?;
        let game = Game {
            name: self.name.clone(),
            bits: self.bits.clone(),
            latches,
            inputs: self.inputs.clone(),
            controls: self
                .controls
                .iter()
                .map(|c| Control {
                    var: c.var,
                    prefer: c.prefer,
                })
                .collect(),
            signals: self.signals.clone(),
            init,
            assume,
            safe,
            objectives,
            engine: e,
        };
        Ok((game, Controller { funcs }))
    }
}

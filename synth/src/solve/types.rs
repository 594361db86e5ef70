//! Result types of synthesis and verification.

use crate::bdd::{Engine, Exhausted, Var};
use crate::game::Control;
use serde::Serialize;

/// A progress callback: (phase, iteration, nodes of the iterate).
pub type Progress = std::sync::Arc<dyn Fn(&str, usize, usize) + Send + Sync>;

/// One fixpoint iteration (or one setup step), as reported to [`SynthOptions::trace`].
#[derive(Clone, Copy, Debug)]
pub struct IterationReport<'a> {
    /// The phase (`safety`, `relation`, `attractive`, ...).
    pub phase: &'a str,
    /// Iteration number within the phase (for `relation`: the number of parts).
    pub iteration: usize,
    /// Nodes of the iterate (for `relation`: of all parts together, unshared).
    pub nodes: usize,
    /// The engine's peak so far ([`crate::Engine::peak_nodes`]).
    pub peak_nodes: usize,
}

/// A statistics callback, called with every [`IterationReport`] (`dcs synth --stats`).
pub type Trace = std::sync::Arc<dyn Fn(&IterationReport<'_>) + Send + Sync>;

/// How the controllable pre-image `∃C. K ∧ Y(f)` is computed.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Preimage {
    /// Conjunctively partitioned relation `⋀ x'ᵢ ↔ fᵢ`, one part at a time, quantifying each
    /// next-state and controllable variable as soon as no remaining part mentions it
    /// (measured faster on every game tried; see the README).
    #[default]
    Partitioned,
    /// Substitute the next-state functions into `Y`, then quantify: the monolithic
    /// substituted pre-image.
    Substituted,
}

/// Options for [`crate::synthesize`].
#[derive(Clone)]
pub struct SynthOptions {
    /// Require every reachable controlled state to have an admissible input and an allowed
    /// choice for each (on by default; off only for experiments).
    pub deadlock_free: bool,
    /// Pre-image computation.
    pub preimage: Preimage,
    /// Called after every fixpoint iteration with (phase, iteration, nodes of the iterate).
    pub progress: Option<Progress>,
    /// Called after every fixpoint iteration with its statistics.
    pub trace: Option<Trace>,
    /// Stop the safety fixpoint as soon as an initial state leaves the iterate (the game is
    /// then unrealizable). The verdict and the counter-trace are those of the full fixpoint,
    /// but `winning` is the last iterate (a superset of the winning region) and `permissive`
    /// is not confined to it. Off by default (exact regions); `dcs synth` turns it on.
    pub early_stop: bool,
    /// Solve independent sub-games separately when the game decomposes exactly
    /// (docs/semantics.md, "Decomposition"); on by default. Turn it off when the permissive
    /// controller is restricted further by a cost (`!minimize`, [`crate::optimize`]).
    pub decompose: bool,
    /// How to use winning sinks when the game has some (docs/engines.md, "Winning sinks").
    /// The results are the same every way; only the work differs.
    pub sinks: SinkUse,
    /// Whether the safety fixpoint works inside the states reachable from the initial
    /// ones (off by default: exact regions).
    pub reach_care: ReachCare,
}

/// Whether the safety fixpoint works inside the reachable states: the states reachable
/// from the initial ones by moves that the assumptions and the safety condition allow.
/// Every move of those states stays inside, so the iterates there are exact, and they can
/// be simplified against that care set (Coudert–Madre `restrict`) while the fixpoint runs,
/// as can the next-state functions and the move relation. The verdict and any
/// counter-trace are unchanged; the winning region (and the permissive controller) is
/// then the reachable part of the winning region (docs/semantics.md, "Reachable care set").
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum ReachCare {
    /// The whole state space (the default).
    #[default]
    Off,
    /// Compute the reachable states first, to the end.
    On,
    /// Start without; once the safety fixpoint has run this long, compute the reachable
    /// states within about as long again (at least [`ReachCare::MIN_EFFORT`]), and use
    /// them from the next iterate on if they are done in time and the last iterate,
    /// simplified against them, has at most half its nodes (`dcs --reach-care auto` is
    /// [`ReachCare::AUTO`]).
    After(std::time::Duration),
}

impl ReachCare {
    /// After one second: most SYNTCOMP games are solved by then (docs/engines.md,
    /// "Round 6").
    pub const AUTO: ReachCare = ReachCare::After(std::time::Duration::from_secs(1));
    /// The least time [`ReachCare::After`] grants the reachable states.
    pub const MIN_EFFORT: std::time::Duration = std::time::Duration::from_secs(2);
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            deadlock_free: true,
            preimage: Preimage::default(),
            progress: None,
            trace: None,
            early_stop: false,
            decompose: true,
            sinks: SinkUse::Auto,
            reach_care: ReachCare::Off,
        }
    }
}

impl std::fmt::Debug for SynthOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SynthOptions")
            .field("deadlock_free", &self.deadlock_free)
            .field("preimage", &self.preimage)
            .field("progress", &self.progress.is_some())
            .field("trace", &self.trace.is_some())
            .field("early_stop", &self.early_stop)
            .field("decompose", &self.decompose)
            .field("sinks", &self.sinks)
            .field("reach_care", &self.reach_care)
            .finish()
    }
}

/// How synthesis uses winning sinks ([`SynthOptions::sinks`], `dcs synth --sinks`).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum SinkUse {
    /// Not at all: the plain pre-image and permissive controller.
    Off,
    /// In the safety fixpoint always; for `K` simplified against `A'` and for the
    /// permissive controller in pieces only when the simplification divides `K`'s nodes by
    /// 8 (the default).
    #[default]
    Auto,
    /// Always with `K` simplified against `A'`, and the permissive controller always in
    /// pieces (for tests and measurements).
    Always,
}

/// Realizable or not.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// A controller exists.
    Realizable,
    /// The environment can force a violation from some initial state.
    Unrealizable,
}

/// Where the time and the nodes went.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Stats {
    /// Fixpoint iterations per phase (`safety`, `attract`, ...).
    pub iterations: Vec<(String, usize)>,
    /// Seconds per phase.
    pub seconds: Vec<(String, f64)>,
    /// Nodes of the winning region.
    pub winning_nodes: usize,
    /// Nodes of the permissive controller K(X, U, C) (of its pieces together, shared nodes
    /// once, when it is kept in pieces: [`Solution::permissive_in_pieces`]).
    pub controller_nodes: usize,
    /// Winning-sink latches found, by name (docs/engines.md, "Winning sinks"): the safety
    /// fixpoint used them whenever its iterate contained their states.
    pub sinks: Vec<String>,
    /// Largest diagram the engine produced.
    pub peak_nodes: usize,
    /// Number of winning states.
    pub winning_states: f64,
    /// The safety fixpoint stopped early: an initial state left the iterate
    /// ([`SynthOptions::early_stop`]).
    pub stopped_early: bool,
    /// The independent sub-games solved separately ([`SynthOptions::decompose`]); empty when
    /// the game was solved as one.
    pub components: Vec<Component>,
}

/// One independent sub-game of a decomposed game (docs/semantics.md, "Decomposition").
#[derive(Clone, Debug, Default, Serialize)]
pub struct Component {
    /// Its model-level variables (state, input and controllable), in game order.
    pub signals: Vec<String>,
    /// Number of current-state bits.
    pub state_bits: usize,
    /// Number of uncontrollable input bits.
    pub input_bits: usize,
    /// Number of controllable bits.
    pub control_bits: usize,
    /// Labels of the objectives whose target was split over the components (attractive
    /// targets that are conjunctions of per-component traps); this component solves its part.
    pub split: Vec<String>,
    /// After solving: whether the component alone is realizable.
    pub realizable: bool,
    /// After solving: its winning states (over its own state bits).
    pub winning_states: f64,
    /// After solving: nodes of its permissive controller.
    pub permissive_nodes: usize,
    /// After solving: seconds spent on it.
    pub seconds: f64,
}

/// One tick of a counter-strategy trace (values as the model writes them).
#[derive(Clone, Debug, Serialize)]
pub struct TraceStep {
    /// State before the tick: (name, value).
    pub state: Vec<(String, String)>,
    /// The environment's inputs.
    pub inputs: Vec<(String, String)>,
    /// The controller's choice (the best it can do).
    pub controls: Vec<(String, String)>,
}

/// An environment strategy from an initial state that forces a violation.
#[derive(Clone, Debug, Serialize)]
pub struct CounterTrace {
    /// The ticks, first to last.
    pub steps: Vec<TraceStep>,
    /// What is violated at the end (an invariant label, `deadlock`, or an objective).
    pub violated: String,
}

/// The outcome of synthesis.
#[derive(Debug)]
pub struct Solution<E: Engine> {
    /// Realizable or not.
    pub verdict: Verdict,
    /// Same as `verdict == Realizable`.
    pub realizable: bool,
    /// Winning states (over current-state bits).
    pub winning: E::Bdd,
    /// The permissive controller K(X, U, C), the allowed choices: [`Solution::permissive`].
    permissive: Permissive<E>,
    /// Statistics.
    pub stats: Stats,
    /// Why not, when unrealizable.
    pub counter: Option<CounterTrace>,
    /// The per-component controllers when the game was decomposed (for triangulation).
    pub(crate) parts: Option<super::decompose::Parts<E>>,
}

/// A [`Solution`]'s permissive controller: built, or (games with winning sinks) kept as the
/// pieces `region ∧ ite(guard, inside, outside)` until it is asked for, because multiplying
/// the region out with the moves can take millions of nodes where the pieces take
/// thousands (docs/engines.md, "Winning sinks").
pub(crate) struct Permissive<E: Engine> {
    built: std::cell::OnceCell<E::Bdd>,
    pieces: Option<Pieces<E>>,
}

/// The pieces of a [`Permissive`] controller.
pub(crate) struct Pieces<E: Engine> {
    /// The winning region `W`.
    pub(crate) region: E::Bdd,
    /// `A'`: where no allowed move sets a sink.
    pub(crate) guard: E::Bdd,
    /// The moves where `A'` holds (exact there, anything elsewhere).
    pub(crate) inside: E::Bdd,
    /// The moves where `A'` fails (exact there).
    pub(crate) outside: E::Bdd,
}

impl<E: Engine> Pieces<E> {
    /// `region ∧ ite(guard, inside, outside)`.
    pub(crate) fn build(&self, e: &E) -> Result<E::Bdd, Exhausted> {
        e.and(
            &self.region,
            &e.ite(&self.guard, &self.inside, &self.outside)?,
        )
    }

    /// Nodes of the pieces together (shared nodes once).
    pub(crate) fn node_count(&self, e: &E) -> usize {
        let roots = [
            self.region.clone(),
            self.guard.clone(),
            self.inside.clone(),
            self.outside.clone(),
        ];
        e.to_dag(&roots).nodes.len()
    }
}

impl<E: Engine> Clone for Pieces<E> {
    fn clone(&self) -> Self {
        Pieces {
            region: self.region.clone(),
            guard: self.guard.clone(),
            inside: self.inside.clone(),
            outside: self.outside.clone(),
        }
    }
}

impl<E: Engine> Clone for Permissive<E> {
    fn clone(&self) -> Self {
        Permissive {
            built: self.built.clone(),
            pieces: self.pieces.clone(),
        }
    }
}

impl<E: Engine> std::fmt::Debug for Permissive<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Permissive")
            .field("built", &self.built.get().is_some())
            .field("in_pieces", &self.pieces.is_some())
            .finish()
    }
}

impl<E: Engine> Permissive<E> {
    /// A built controller.
    pub(crate) fn built(k: E::Bdd) -> Self {
        Permissive {
            built: std::cell::OnceCell::from(k),
            pieces: None,
        }
    }

    /// The built controller, or the pieces.
    pub(crate) fn into_parts(self) -> Result<E::Bdd, Pieces<E>> {
        match (self.built.into_inner(), self.pieces) {
            (Some(k), _) => Ok(k),
            (None, Some(p)) => Err(p),
            (None, None) => unreachable!("a permissive controller is built or in pieces"),
        }
    }

    /// A controller kept in pieces.
    pub(crate) fn pieces(p: Pieces<E>) -> Self {
        Permissive {
            built: std::cell::OnceCell::new(),
            pieces: Some(p),
        }
    }
}

impl<E: Engine> Solution<E> {
    /// A solution whose permissive controller is `permissive` (in whatever form).
    pub(crate) fn new(
        verdict: Verdict,
        winning: E::Bdd,
        permissive: Permissive<E>,
        stats: Stats,
        counter: Option<CounterTrace>,
    ) -> Self {
        Solution {
            realizable: verdict == Verdict::Realizable,
            verdict,
            winning,
            permissive,
            stats,
            counter,
            parts: None,
        }
    }

    /// The permissive controller `K(X, U, C)`, the allowed choices (docs/semantics.md). Built
    /// on the first call when synthesis kept it in pieces; later calls return the same
    /// diagram.
    pub fn permissive(&self, e: &E) -> Result<&E::Bdd, Exhausted> {
        if let Some(k) = self.permissive.built.get() {
            return Ok(k);
        }
        let p = self
            .permissive
            .pieces
            .as_ref()
            .expect("a permissive controller is built or in pieces");
        let k = p.build(e)?;
        Ok(self.permissive.built.get_or_init(|| k))
    }

    /// Replace the permissive controller (e.g. by a restriction of it).
    pub fn set_permissive(&mut self, k: E::Bdd) {
        self.permissive = Permissive::built(k);
        self.parts = None;
    }

    /// Whether the permissive controller is kept in pieces, not built yet.
    pub fn permissive_in_pieces(&self) -> bool {
        self.permissive.built.get().is_none()
    }

    /// The permissive controller, in the form it has, with every diagram mapped by `f` (e.g.
    /// into another engine).
    pub(crate) fn map_permissive<F: Engine>(
        &self,
        mut f: impl FnMut(&E::Bdd) -> Result<F::Bdd, Exhausted>,
    ) -> Result<Permissive<F>, Exhausted> {
        if let Some(k) = self.permissive.built.get() {
            return Ok(Permissive::built(f(k)?));
        }
        let p = self
            .permissive
            .pieces
            .as_ref()
            .expect("a permissive controller is built or in pieces");
        Ok(Permissive::pieces(Pieces {
            region: f(&p.region)?,
            guard: f(&p.guard)?,
            inside: f(&p.inside)?,
            outside: f(&p.outside)?,
        }))
    }

    /// Attach the per-component controllers of a decomposed game.
    pub(crate) fn with_parts(mut self, parts: Option<super::decompose::Parts<E>>) -> Self {
        self.parts = parts;
        self
    }

    /// The permissive controller when it is built.
    pub(crate) fn built_permissive(&self) -> Option<&E::Bdd> {
        self.permissive.built.get()
    }

    /// The components' own permissive controllers of a decomposed solution, while the
    /// whole permissive controller is still their conjunction (no restriction since).
    pub(crate) fn current_parts(&self) -> Option<&[(Vec<Control>, E::Bdd)]> {
        self.parts
            .as_ref()
            .filter(|p| self.built_permissive() == Some(&p.permissive))
            .map(|p| p.parts.as_slice())
    }

    /// A relation to triangulate from instead of the permissive controller, with the inputs
    /// where it matters (`guard`, within the winning region), when synthesis kept it in
    /// pieces and every move is allowed where `guard` fails: `inside` has a move wherever
    /// the controller must choose (winning states, inputs with `guard`), and every one of
    /// its moves there is allowed.
    pub(crate) fn narrow_moves(&self, e: &E) -> Option<(&E::Bdd, &E::Bdd)> {
        let p = self.permissive.pieces.as_ref()?;
        e.is_const(&p.outside, true)
            .then_some((&p.inside, &p.guard))
    }
}

impl<E: Engine> Clone for Solution<E> {
    fn clone(&self) -> Self {
        Solution {
            verdict: self.verdict,
            realizable: self.realizable,
            winning: self.winning.clone(),
            permissive: self.permissive.clone(),
            stats: self.stats.clone(),
            counter: self.counter.clone(),
            parts: self.parts.clone(),
        }
    }
}

/// Deterministic controller functions `c_i = f_i(X, U, c_<i)` in triangulation order.
#[derive(Debug)]
pub struct Controller<E: Engine> {
    /// One function per controllable bit.
    pub funcs: Vec<(Var, E::Bdd)>,
}

// Not derived: the engine itself need not be `Clone`, only its diagrams.
impl<E: Engine> Clone for Controller<E> {
    fn clone(&self) -> Self {
        Controller {
            funcs: self.funcs.clone(),
        }
    }
}

/// One check of [`crate::verify`].
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What was checked (`invariant vz <= 3`, `deadlock-freedom`, `attractive ...`).
    pub name: String,
    /// Whether it holds.
    pub ok: bool,
    /// A witness when it does not.
    pub detail: Option<String>,
}

/// The result of the independent check.
#[derive(Clone, Debug, Default, Serialize)]
pub struct VerifyReport {
    /// Every check.
    pub checks: Vec<Check>,
    /// Number of reachable closed-loop states.
    pub reachable_states: f64,
    /// Forward iterations until the reachable set was stable.
    pub iterations: usize,
}

impl VerifyReport {
    /// True when every check holds.
    pub fn ok(&self) -> bool {
        self.checks.iter().all(|c| c.ok)
    }
}

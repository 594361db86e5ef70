//! Synthesis algorithms: safety (greatest fixpoint of the controllable predecessor) under
//! environment assumptions with deadlock-freedom, recurrence (Büchi), attractivity
//! (attractor) and reachability (EF); triangulation; counter-strategy traces; and the
//! independent forward checker. The exact formulas are in `docs/semantics.md`.

mod care;
mod confine;
mod decompose;
mod explain;
mod lookahead;
mod optimal;
mod optimal_add;
mod optimal_levels;
mod preimage;
mod transfer;
mod triangulate;
mod types;
mod verify;

pub use confine::{closed_loop_reachable, confine_to_reachable, Confinement, ControllerCare};
pub use decompose::components;
pub use lookahead::{lookahead, Lookahead, LookaheadError};
pub use optimal::{
    optimize, resolve_horizon, Bound, BoundUse, CostValue, Horizon, Optimal, OptimalOptions,
    OptimalStats, ReachLowerEval, ReachLowerFn, Representation, ValueFunction,
};
pub use transfer::transfer;
pub use triangulate::{triangulate, triangulate_with, Extraction, MINIMIZE_ABOVE};
pub use types::{
    Check, Component, Controller, CounterTrace, IterationReport, Preimage, Progress, ReachCare,
    SinkUse, Solution, Stats, SynthOptions, Trace, TraceStep, Verdict, VerifyReport,
};
use types::{Permissive, Pieces};
pub use verify::verify;

use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::game::{Game, Goal};
use std::time::{Duration, Instant};

/// Shared pieces of one synthesis run.
pub(crate) struct Ctx<'a, E: Engine> {
    pub(crate) g: &'a Game<E>,
    pub(crate) inputs: Vec<Var>,
    pub(crate) controls: Vec<Var>,
    /// `∃U. assume`: the environment can move.
    pub(crate) adm: E::Bdd,
    /// Valid state codes.
    pub(crate) valid: E::Bdd,
    /// The partitioned transition relation.
    relation: preimage::Relation<E>,
    /// The reachable states once computed ([`ReachCare`]): the safety iterates are
    /// simplified against them and exact only inside them.
    care: Option<Care<E>>,
    /// Winning sinks ([`Sinks`]), when the game has any.
    sinks: Option<Sinks<E>>,
    opts: &'a SynthOptions,
    stats: Stats,
}

/// Latches whose value 1 is a winning sink: once set, a latch `l` stays set
/// (`f_l|_{l=1} ≡ 1`) and no safety conjunct can fail (`safe|_{l=1} ≡ 1`), like the
/// `AssumptionsAlreadyViolated` latch of a game translated from assumptions and guarantees.
/// Every safety iterate contains the states with a sink set (checked before each use: the
/// formula below is exact for any `Y` that does, whatever the latches are), so for such a
/// `Y`, `Y(f) = (⋁ f_l) ∨ Y₀(f)` with `Y₀ = Y|_{l=0}`, and
/// `CPre(Y) = ∀U. A' → ∃C. K' ∧ Y₀(f)` with `A' = assume ∧ ¬∃C. K ∧ ⋁ f_l` (the inputs
/// for which no allowed move sets a sink) and `K'` any function equal to `K` where `A'`
/// holds (`A'` does not depend on `C`): `K` simplified against `A'` when that is much
/// smaller, else `K`. `Y₀(f)` no longer composes the sinks' functions
/// (docs/engines.md, "Winning sinks").
struct Sinks<E: Engine> {
    /// The sink latches' current-state variables.
    vars: Vec<Var>,
    /// `⋁ f_l`.
    any_next: E::Bdd,
    /// The moves `K` for which `guard` and `moves` were computed.
    k: std::cell::RefCell<Option<SinkMoves<E>>>,
}

/// [`SinkMoves::moves`] is `K` simplified against `A'` when that divides its nodes by
/// at least this; otherwise `K` itself.
const SIMPLIFY_GAIN: usize = 8;

/// [`Sinks`]' pieces for one `K`.
struct SinkMoves<E: Engine> {
    k: E::Bdd,
    /// `∃C. K ∧ ⋁ f_l`: the inputs for which some allowed move sets a sink.
    set: E::Bdd,
    /// `A' = assume ∧ ¬∃C. K ∧ ⋁ f_l`.
    guard: E::Bdd,
    /// `K`, or `K` simplified against `A'` when that is much smaller ([`SIMPLIFY_GAIN`]):
    /// exact where `A'` holds.
    moves: E::Bdd,
    /// Whether `moves` is the simplified `K`: the sinks' logic was most of `K`.
    simplified: bool,
}

impl<'a, E: Engine> Ctx<'a, E> {
    pub(crate) fn new(g: &'a Game<E>, opts: &'a SynthOptions) -> Result<Self, Exhausted> {
        let e = &g.engine;
        let inputs = g.inputs.clone();
        let controls = g.control_vars();
        let adm = e.exists(&g.assume, &inputs)?;
        let valid = valid_states(g)?;
        let relation = preimage::Relation::new(g)?;
        let sinks = if opts.sinks == SinkUse::Off {
            None
        } else {
            Sinks::find(g)?
        };
        if let Some(t) = &opts.trace {
            t(&IterationReport {
                phase: "relation",
                iteration: relation.len(),
                nodes: relation.nodes(e),
                peak_nodes: e.peak_nodes(),
            });
        }
        Ok(Ctx {
            g,
            inputs,
            controls,
            adm,
            valid,
            relation,
            care: None,
            stats: Stats {
                sinks: sinks
                    .iter()
                    .flat_map(|s| &s.vars)
                    .map(|&v| g.bit_name(v).to_string())
                    .collect(),
                ..Stats::default()
            },
            sinks,
            opts,
        })
    }

    fn e(&self) -> &'a E {
        &self.g.engine
    }

    /// `CPre_K(Y)` given the pulled-back `Y(f(X,U,C))`.
    fn cpre_pulled(&self, k: &E::Bdd, pulled: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let m = self.e().apply_exists(Op::And, k, pulled, &self.controls)?;
        self.for_all_inputs(&self.g.assume, &m)
    }

    /// `∀U. guard → m`, with deadlock-freedom (`∃U. assume`) when the options ask for it:
    /// the outer half of `CPre`.
    fn for_all_inputs(&self, guard: &E::Bdd, m: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let e = self.e();
        let r = e.apply_forall(Op::Imp, guard, m, &self.inputs)?;
        if self.opts.deadlock_free {
            e.and(&r, &self.adm)
        } else {
            Ok(r)
        }
    }

    /// `∃C. K ∧ Y(f)`, by the configured pre-image method: the inner half of `CPre`.
    fn exists_moves(&self, k: &E::Bdd, y: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        if self.opts.preimage == Preimage::Substituted {
            let pulled = self.pull_back_in_care(y)?;
            return self.e().apply_exists(Op::And, k, &pulled, &self.controls);
        }
        self.relation.exists_moves(self.g, k, y, &self.controls)
    }

    /// `∃C. K ∧ Y(f)` in one state (`at` fixes every current-state bit), by the configured
    /// pre-image method; exact for the inputs that satisfy `assume` (the only ones a
    /// counter-trace looks at: with winning sinks, `K'` may allow moves elsewhere).
    pub(crate) fn exists_moves_at(
        &self,
        k: &E::Bdd,
        y: &E::Bdd,
        at: &[(Var, bool)],
    ) -> Result<E::Bdd, Exhausted> {
        // With winning sinks: the moves that set one, or else stay in Y₀ ([`Sinks`]).
        if let (Some(y0), Some(sinks)) = (self.sink_free_part(y), &self.sinks) {
            let e = self.e();
            let c = self.sink_moves(sinks, k)?;
            let set = e.restrict(&c.set, at);
            let moves = e.restrict(&c.moves, at);
            drop(c);
            let stay = self.plain_moves_at(&moves, &y0, at)?;
            return e.or(&set, &stay);
        }
        self.plain_moves_at(k, y, at)
    }

    /// [`Ctx::exists_moves_at`] by the configured pre-image method alone.
    fn plain_moves_at(
        &self,
        k: &E::Bdd,
        y: &E::Bdd,
        at: &[(Var, bool)],
    ) -> Result<E::Bdd, Exhausted> {
        if self.opts.preimage == Preimage::Substituted {
            return preimage::substituted_moves_at(self.g, k, y, &self.controls, at);
        }
        self.relation
            .exists_moves_at(self.g, k, y, &self.controls, at)
    }

    /// `CPre_K(Y)`, through the partitioned relation with early quantification.
    pub(crate) fn cpre(&self, k: &E::Bdd, y: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        if let Some(r) = self.cpre_sinks(k, y)? {
            return Ok(r);
        }
        self.for_all_inputs(&self.g.assume, &self.exists_moves(k, y)?)
    }

    /// [`SinkMoves`] for `k` (cached for the last `k`).
    fn sink_moves<'s>(
        &self,
        sinks: &'s Sinks<E>,
        k: &E::Bdd,
    ) -> Result<std::cell::Ref<'s, SinkMoves<E>>, Exhausted> {
        let e = self.e();
        let fresh = sinks.k.borrow().as_ref().is_none_or(|c| &c.k != k);
        if fresh {
            let set = e.apply_exists(Op::And, k, &sinks.any_next, &self.controls)?;
            let guard = e.apply(Op::AndNot, &self.g.assume, &set)?;
            // `K` simplified against `A'` only when that takes most of it away (the
            // assumption's logic, as on `factory_assembly_5x5_2_1errors`: 68,588 → 527
            // nodes); a milder simplification made the moving-obstacle games' iterations
            // slower (docs/engines.md, "Winning sinks").
            let simple = e.simplify(k, &guard)?;
            let simplified = self.opts.sinks == SinkUse::Always
                || e.node_count(&simple) * SIMPLIFY_GAIN <= e.node_count(k);
            let moves = if simplified { simple } else { k.clone() };
            *sinks.k.borrow_mut() = Some(SinkMoves {
                k: k.clone(),
                set,
                guard,
                moves,
                simplified,
            });
        }
        Ok(std::cell::Ref::map(sinks.k.borrow(), |c| {
            c.as_ref().expect("just set")
        }))
    }

    /// The permissive controller of the safety phase, `K ∧ W ∧ W(f)`: in pieces when the
    /// game has winning sinks ([`Sinks`]) and `W` contains their states, else built.
    fn confine_safety(&self, k: &E::Bdd, w: &E::Bdd) -> Result<Permissive<E>, Exhausted> {
        match self.confine_sinks(k, w)? {
            Some(p) => Ok(Permissive::pieces(p)),
            None => Ok(Permissive::built(self.confine(k, w)?)),
        }
    }

    /// [`Ctx::confine_safety`] by the winning sinks: with `A'` and `K'` as in [`Sinks`],
    /// `K ∧ W ∧ W(f) = W ∧ ite(A', K' ∧ W₀(f), K ∧ ((⋁ f_l) ∨ W₀(f)))` (where `A'` holds, no
    /// move of `K` sets a sink, and `K' = K`). The second branch is simplified against
    /// `¬A'`; when it becomes true (e.g. every move is allowed once the environment has broken
    /// its assumptions), `K' ∧ W₀(f)` alone is a relation any controller may follow
    /// ([`Solution::narrow_moves`]). `None` when `W` does not contain the sink states, or
    /// when `K` was not simplified ([`SinkMoves::simplified`]).
    fn confine_sinks(&self, k: &E::Bdd, w: &E::Bdd) -> Result<Option<Pieces<E>>, Exhausted> {
        let Some(w0) = self.sink_free_part(w) else {
            return Ok(None);
        };
        let sinks = self.sinks.as_ref().expect("sink_free_part");
        let e = self.e();
        let pulled = if self.opts.preimage == Preimage::Substituted {
            self.pull_back_in_care(&w0)?
        } else {
            self.relation.exists_moves(self.g, &e.tt(), &w0, &[])?
        };
        let c = self.sink_moves(sinks, k)?;
        if !c.simplified {
            // The sinks are a small part of `K` (the moving-obstacle games): the plain
            // product is cheap, and its minimal controllers are smaller than those of the
            // narrow relation (`moving_obstacle_16x16_3glitches`: 4,873 against 9,202
            // triangulated nodes).
            return Ok(None);
        }
        let inside = e.and(&c.moves, &pulled)?;
        let out = e.not(&c.guard);
        let set = e.simplify(&e.and(k, &sinks.any_next)?, &out)?;
        let stay = e.and(&e.simplify(k, &out)?, &pulled)?;
        let outside = e.or(&set, &stay)?;
        self.report("controller-inside", 0, e.node_count(&inside));
        self.report("controller-outside", 0, e.node_count(&outside));
        Ok(Some(Pieces {
            region: w.clone(),
            guard: c.guard.clone(),
            inside,
            outside,
        }))
    }

    /// `Y₀ = Y` with every sink latch 0, when the game has winning sinks ([`Sinks`]) and `Y`
    /// contains every state with a sink set (then `Y(f) = (⋁ f_l) ∨ Y₀(f)`).
    fn sink_free_part(&self, y: &E::Bdd) -> Option<E::Bdd> {
        let sinks = self.sinks.as_ref()?;
        let e = self.e();
        let all_in = sinks
            .vars
            .iter()
            .all(|&v| e.is_const(&e.restrict(y, &[(v, true)]), true));
        let zero: Vec<(Var, bool)> = sinks.vars.iter().map(|&v| (v, false)).collect();
        all_in.then(|| e.restrict(y, &zero))
    }

    /// `CPre_K(Y)` by the winning sinks ([`Sinks`]), when the game has some and `Y`
    /// contains every state with a sink set; `None` otherwise.
    fn cpre_sinks(&self, k: &E::Bdd, y: &E::Bdd) -> Result<Option<E::Bdd>, Exhausted> {
        let Some(y0) = self.sink_free_part(y) else {
            return Ok(None);
        };
        let sinks = self.sinks.as_ref().expect("sink_free_part");
        let c = self.sink_moves(sinks, k)?;
        let m = self.exists_moves(&c.moves, &y0)?;
        Ok(Some(self.for_all_inputs(&c.guard, &m)?))
    }

    fn progress(&self, phase: &str, it: usize, set: &E::Bdd) {
        if self.opts.progress.is_none() && self.opts.trace.is_none() {
            return;
        }
        let nodes = self.e().node_count(set);
        if let Some(p) = &self.opts.progress {
            p(phase, it, nodes);
        }
        self.report(phase, it, nodes);
    }

    fn report(&self, phase: &str, iteration: usize, nodes: usize) {
        if let Some(t) = &self.opts.trace {
            t(&IterationReport {
                phase,
                iteration,
                nodes,
                peak_nodes: self.e().peak_nodes(),
            });
        }
    }

    fn record(&mut self, phase: &str, iterations: usize, started: Instant) {
        self.stats.iterations.push((phase.to_string(), iterations));
        self.stats
            .seconds
            .push((phase.to_string(), started.elapsed().as_secs_f64()));
    }

    /// `Y(f(X,U,C))`, exact at the states of the care set (with the next-state functions
    /// simplified against it, when there is one).
    fn pull_back_in_care(&self, y: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        match &self.care {
            Some(c) => self.e().compose(&self.g.to_next(y)?, &c.funcs),
            None => self.g.pull_back(y),
        }
    }

    /// `νZ. Z ∩ CPre_K(Z)` from `start`; returns the iterates (first = start) and whether
    /// it stopped early because an initial state left the iterate (only when `early` is set).
    /// With a care set (the reachable states, closed under the moves of `k`), the iterates
    /// are simplified against it while they run and returned within it: exactly the plain
    /// iterates there. With `after` ([`ReachCare::After`]), the reachable states are tried
    /// once the fixpoint has run that long, and used from the next iterate on when they
    /// come within the effort of [`Ctx::reachable`] and the last iterate simplified against
    /// them has at most half its nodes.
    fn safety_from(
        &mut self,
        k: &E::Bdd,
        start: &E::Bdd,
        early: bool,
        after: Option<Duration>,
    ) -> Result<(Vec<E::Bdd>, bool), Exhausted> {
        let t = Instant::now();
        let e = self.e();
        let mut k = k.clone();
        let mut iterates = vec![start.clone()];
        let mut stopped = false;
        let mut after = after.filter(|_| self.care.is_none());
        loop {
            e.budget().check_time()?;
            if after.is_some_and(|a| t.elapsed() >= a) {
                after = None;
                let effort = t.elapsed().max(ReachCare::MIN_EFFORT);
                if let Some(r) = self.reachable(&k, Some(effort))? {
                    // Worth it only when the iterate shrinks inside the reachable states
                    // (on `moving_obstacle_64x64_28glitches` it grows: docs/engines.md).
                    let z = iterates.last().expect("nonempty");
                    let inside = e.simplify(z, &r)?;
                    if 2 * e.node_count(&inside) <= e.node_count(z) {
                        k = self.use_care(&k, r)?;
                    } else {
                        self.report("reachable (not used)", 0, e.node_count(&inside));
                    }
                }
            }
            let z = iterates.last().expect("nonempty");
            let mut next = e.and(z, &self.cpre(&k, z)?)?;
            if let Some(c) = &self.care {
                next = e.simplify(&next, &c.set)?;
            }
            self.progress("safety", iterates.len(), &next);
            if &next == z {
                break;
            }
            if let Some(c) = &self.care {
                // Inside the care set the iterates only shrink.
                if e.implies(&e.and(z, &c.set)?, &next)? {
                    break;
                }
            }
            // Every later iterate is a subset of this one: once an initial state has left,
            // the winning region cannot contain it.
            let lost = early && !e.implies(&self.g.init, &next)?;
            iterates.push(next);
            if lost {
                stopped = true;
                break;
            }
        }
        if let Some(c) = &self.care {
            iterates = iterates
                .iter()
                .map(|z| e.and(z, &c.set))
                .collect::<Result<_, _>>()?;
        }
        self.record("safety", iterates.len(), t);
        Ok((iterates, stopped))
    }

    /// Work inside the reachable states `r` from now on: keep them with the next-state
    /// functions simplified against them, and return `k` simplified against them.
    fn use_care(&mut self, k: &E::Bdd, r: E::Bdd) -> Result<E::Bdd, Exhausted> {
        let e = self.e();
        let funcs = self
            .g
            .latches
            .iter()
            .map(|l| Ok((l.next, e.simplify(&l.func, &r)?)))
            .collect::<Result<Vec<_>, Exhausted>>()?;
        let k = e.simplify(k, &r)?;
        if self.opts.trace.is_some() {
            let roots: Vec<E::Bdd> = funcs.iter().map(|(_, f)| f.clone()).collect();
            let shared = e.to_dag(&roots).len();
            self.report("care-functions", funcs.len(), shared);
            self.report("care-moves", 1, e.node_count(&k));
        }
        self.care = Some(Care { set: r, funcs });
        Ok(k)
    }

    /// `νZ. Z ∩ CPre_K(Z)` from `start`, to the fixpoint; returns the iterates.
    fn safety(&mut self, k: &E::Bdd, start: &E::Bdd) -> Result<Vec<E::Bdd>, Exhausted> {
        Ok(self.safety_from(k, start, false, None)?.0)
    }

    /// Attractor layers `A_0 = base`, `A_{k+1} = A_k ∪ (within ∩ CPre_K(A_k))`, with the
    /// pulled-back layers (`pulled[k] = A_k(f)`), to the fixpoint.
    fn attractor(
        &mut self,
        phase: &str,
        k: &E::Bdd,
        base: &E::Bdd,
        within: &E::Bdd,
    ) -> Result<Layers<E>, Exhausted> {
        let t = Instant::now();
        let e = self.e();
        let mut layers = vec![base.clone()];
        let mut pulled = Vec::new();
        loop {
            e.budget().check_time()?;
            let a = layers.last().expect("nonempty");
            let p = self.g.pull_back(a)?;
            let step = e.and(within, &self.cpre_pulled(k, &p)?)?;
            let next = e.or(a, &step)?;
            pulled.push(p);
            self.progress(phase, layers.len(), &next);
            if &next == a {
                break;
            }
            layers.push(next);
        }
        self.record(phase, layers.len(), t);
        Ok(Layers { layers, pulled })
    }

    /// The rank constraint of an attractor: in layer k ≥ 1 (outside `exempt`), the next
    /// state must be in layer k − 1.
    fn rank_constraint(&self, l: &Layers<E>, exempt: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let e = self.e();
        let all = l.layers.last().expect("nonempty");
        let mut acc = e.or(exempt, &e.not(all))?;
        for i in 1..l.layers.len() {
            let ring = e.apply(Op::AndNot, &l.layers[i], &l.layers[i - 1])?;
            let term = e.and(&ring, &l.pulled[i - 1])?;
            acc = e.or(&acc, &term)?;
        }
        Ok(acc)
    }

    /// The valid states reachable from the initial ones by moves that `k` allows,
    /// breadth-first from the frontier; `None` when `budget` ran out first (checked between
    /// image steps), and when there is no initial state (the region then stays exact).
    /// Moves to invalid codes are dropped: the iterates never hold those.
    fn reachable(
        &mut self,
        k: &E::Bdd,
        budget: Option<Duration>,
    ) -> Result<Option<E::Bdd>, Exhausted> {
        let t = Instant::now();
        let e = self.e();
        let mut reach = e.and(&self.g.init, &self.valid)?;
        if e.is_const(&reach, false) {
            return Ok(None);
        }
        let mut frontier = reach.clone();
        let mut steps = 0;
        loop {
            e.budget().check_time()?;
            if budget.is_some_and(|b| t.elapsed() > b) {
                self.report("reachable (given up)", steps, e.node_count(&reach));
                self.record("reachable (given up)", steps, t);
                return Ok(None);
            }
            steps += 1;
            let img = e.and(&self.relation.image(self.g, &frontier, k)?, &self.valid)?;
            let fresh = e.apply(Op::AndNot, &img, &reach)?;
            if e.is_const(&fresh, false) {
                break;
            }
            reach = e.or(&reach, &fresh)?;
            frontier = fresh;
            self.progress("reachable", steps, &reach);
        }
        self.record("reachable", steps, t);
        Ok(Some(reach))
    }

    /// `W ∩ K ∩ W(f)`: restrict a move relation to a region.
    fn confine(&self, k: &E::Bdd, w: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let e = self.e();
        if self.opts.preimage == Preimage::Substituted {
            // `w` lies within the care set, where the simplified functions are exact.
            let pulled = self.pull_back_in_care(w)?;
            return e.and(&e.and(k, w)?, &pulled);
        }
        // K ∧ W(f), through the partitioned relation (no controllable is quantified).
        let kw = e.and(k, w)?;
        self.relation.exists_moves(self.g, &kw, w, &[])
    }
}

/// The reachable states with the next-state functions simplified against them.
struct Care<E: Engine> {
    set: E::Bdd,
    /// Next-state variable → simplified next-state function (for the pull-back).
    funcs: Vec<(Var, E::Bdd)>,
}

/// Attractor layers with their pull-backs.
struct Layers<E: Engine> {
    layers: Vec<E::Bdd>,
    pulled: Vec<E::Bdd>,
}

impl<E: Engine> Sinks<E> {
    /// The game's winning sinks, if any.
    fn find(g: &Game<E>) -> Result<Option<Self>, Exhausted> {
        let e = &g.engine;
        let safe = g.safe_all()?;
        let mut vars = Vec::new();
        let mut any_next = e.ff();
        for l in &g.latches {
            let at = [(l.cur, true)];
            if e.is_const(&e.restrict(&l.func, &at), true)
                && e.is_const(&e.restrict(&safe, &at), true)
            {
                vars.push(l.cur);
                any_next = e.or(&any_next, &l.func)?;
            }
        }
        Ok((!vars.is_empty()).then(|| Sinks {
            vars,
            any_next,
            k: std::cell::RefCell::new(None),
        }))
    }
}

/// The valid state codes of a game (codes above a signal's maximum are not states).
pub(crate) fn valid_states<E: Engine>(g: &Game<E>) -> Result<E::Bdd, Exhausted> {
    let e = &g.engine;
    let mut acc = e.tt();
    for s in g
        .signals
        .iter()
        .filter(|s| s.role == crate::game::BitRole::State)
    {
        let limit = s.max - s.offset;
        if s.bits.is_empty() || limit >= (1i64 << s.bits.len()) - 1 {
            continue;
        }
        acc = e.and(&acc, &unsigned_le(e, &s.bits, limit as u64)?)?;
    }
    Ok(acc)
}

/// `unsigned(bits) <= k` (bits least significant first).
fn unsigned_le<E: Engine>(e: &E, bits: &[Var], k: u64) -> Result<E::Bdd, Exhausted> {
    // From the least significant bit upward: le_i means "bits[0..=i] <= k[0..=i]".
    let mut le = e.tt();
    for (i, v) in bits.iter().enumerate() {
        let x = e.var(*v);
        le = if (k >> i) & 1 == 1 {
            // x=0 → strictly less here, whatever below; x=1 → compare below.
            e.or(&e.not(&x), &le)?
        } else {
            e.and(&e.not(&x), &le)?
        };
    }
    Ok(le)
}

/// Compute the maximally permissive controller of a game (docs/semantics.md). With
/// [`SynthOptions::decompose`] (the default), independent sub-games are solved separately
/// and conjoined (docs/semantics.md, "Decomposition").
pub fn synthesize<E: Engine>(
    game: &Game<E>,
    opts: &SynthOptions,
) -> Result<Solution<E>, Exhausted> {
    // The product rule needs deadlock-freedom (docs/semantics.md, "Decomposition").
    if opts.decompose && opts.deadlock_free {
        if let Some(plan) = decompose::plan(game)? {
            return decompose::solve(game, plan, opts);
        }
    }
    let mut cx = Ctx::new(game, opts)?;
    let e = &game.engine;
    let k0 = e.and(&game.assume, &game.safe_all()?)?;

    // 1. Safety, within the reachable states when asked (docs/semantics.md, "Reachable
    // care set": the verdict and the counter-trace are the same, the region is the winning
    // region's reachable part).
    let mut k_safe = k0.clone();
    let mut start = cx.valid.clone();
    if opts.reach_care == ReachCare::On {
        if let Some(r) = cx.reachable(&k0, None)? {
            start = e.and(&start, &r)?;
            k_safe = cx.use_care(&k0, r)?;
        }
    }
    let after = match opts.reach_care {
        ReachCare::After(d) => Some(d),
        ReachCare::Off | ReachCare::On => None,
    };
    let (safety, stopped) = cx.safety_from(&k_safe, &start, opts.early_stop, after)?;
    drop(k_safe);
    let w_s = safety.last().expect("nonempty").clone();
    if stopped {
        // An initial state is losing: no later phase can change the verdict.
        let t = Instant::now();
        let counter = explain::safety_trace(&cx, &k0, &safety)?;
        cx.record("counter-trace", 1, t);
        let permissive = e.and(&k0, &w_s)?;
        let mut stats = cx.stats;
        stats.winning_nodes = e.node_count(&w_s);
        stats.controller_nodes = e.node_count(&permissive);
        stats.winning_states = game.count_states(&w_s);
        stats.peak_nodes = e.peak_nodes();
        stats.stopped_early = true;
        return Ok(Solution::new(
            Verdict::Unrealizable,
            w_s,
            Permissive::built(permissive),
            stats,
            Some(counter),
        ));
    }
    let mut w = w_s.clone();
    let t = Instant::now();
    // Kept in pieces when it came so and no objective below restricts it (then `k` is not
    // read before the end).
    let (mut k, pieces) = match cx.confine_safety(&k0, &w)?.into_parts() {
        Ok(k) => (k, None),
        Err(p) if game.objectives.is_empty() => (e.ff(), Some(p)),
        Err(p) => (p.build(e)?, None),
    };
    cx.record("controller", 1, t);
    let mut extra_ok = e.tt(); // further conditions on initial states (attractive)
    let mut failed_goal: Option<String> = None;

    let goals = |g: Goal| game.objectives.iter().filter(move |o| o.goal == g);

    // 2. Recurrent (Büchi).
    for obj in goals(Goal::Recurrent) {
        let t = Instant::now();
        let r = &obj.target.bdd;
        let mut z = w.clone();
        let mut outer = 0;
        loop {
            outer += 1;
            e.budget().check_time()?;
            let base = e.and(&e.and(r, &cx.cpre(&k, &z)?)?, &z)?;
            let att = cx.attractor("recurrent-inner", &k, &base, &z)?;
            let nz = e.and(att.layers.last().expect("nonempty"), &w)?;
            if nz == z {
                break;
            }
            z = nz;
        }
        cx.record("recurrent", outer, t);
        let base = e.and(&e.and(r, &cx.cpre(&k, &z)?)?, &z)?;
        let att = cx.attractor("recurrent-ranks", &k, &base, &z)?;
        let rank = cx.rank_constraint(&att, &base)?;
        k = e.and(&cx.confine(&k, &z)?, &rank)?;
        w = z;
        if !e.implies(&game.init, &w)? && failed_goal.is_none() {
            failed_goal = Some(format!("recurrent {}", obj.target.label));
        }
    }

    // 3. Attractive.
    for obj in goals(Goal::Attractive) {
        let base = e.and(&obj.target.bdd, &w)?;
        let att = cx.attractor("attractive", &k, &base, &w)?;
        let a = att.layers.last().expect("nonempty").clone();
        let rank = cx.rank_constraint(&att, &obj.target.bdd)?;
        k = e.and(&k, &rank)?;
        if !e.implies(&game.init, &a)? && failed_goal.is_none() {
            failed_goal = Some(format!("attractive {}", obj.target.label));
        }
        extra_ok = e.and(&extra_ok, &a)?;
    }

    // 4. Reachable (EF, cooperative).
    for obj in goals(Goal::Reachable) {
        let t = Instant::now();
        let target = &obj.target.bdd;
        let mut z = w.clone();
        let mut rounds = 0;
        let layers = loop {
            rounds += 1;
            e.budget().check_time()?;
            let kz = cx.confine(&k, &z)?;
            let layers = cooperative_layers(&cx, &kz, &e.and(target, &z)?, &z)?;
            let reach = layers.layers.last().expect("nonempty").clone();
            let start = e.and(&z, &reach)?;
            let nz = cx.safety(&kz, &start)?.pop().expect("nonempty");
            if nz == z {
                break layers;
            }
            z = nz;
        };
        cx.record("reachable", rounds, t);
        let kz = cx.confine(&k, &z)?;
        // Whenever some allowed choice gets closer to the target, take one.
        let mut rule = e.or(target, &e.not(&z))?;
        for i in 1..layers.layers.len() {
            let ring = e.apply(Op::AndNot, &layers.layers[i], &layers.layers[i - 1])?;
            let closer = &layers.pulled[i - 1];
            let can = e.apply_exists(Op::And, &kz, closer, &cx.controls)?;
            let term = e.and(&ring, &e.or(closer, &e.not(&can))?)?;
            rule = e.or(&rule, &term)?;
        }
        k = e.and(&kz, &rule)?;
        w = z;
        if !e.implies(&game.init, &w)? && failed_goal.is_none() {
            failed_goal = Some(format!("reachable {}", obj.target.label));
        }
    }

    let safe_ok = e.implies(&game.init, &w_s)?;
    let realizable = e.implies(&game.init, &e.and(&w, &extra_ok)?)?;
    let t = Instant::now();
    let counter = if realizable {
        None
    } else if !safe_ok {
        Some(explain::safety_trace(&cx, &k0, &safety)?)
    } else {
        Some(explain::liveness_note(
            &cx,
            &e.and(&w, &extra_ok)?,
            failed_goal.as_deref().unwrap_or("objective"),
        )?)
    };
    if counter.is_some() {
        cx.record("counter-trace", 1, t);
    }

    let mut stats = cx.stats;
    stats.winning_nodes = e.node_count(&w);
    stats.controller_nodes = match &pieces {
        Some(p) => p.node_count(e),
        None => e.node_count(&k),
    };
    let permissive = match pieces {
        Some(p) => Permissive::pieces(p),
        None => Permissive::built(k),
    };
    stats.winning_states = game.count_states(&w);
    stats.peak_nodes = e.peak_nodes();
    let verdict = if realizable {
        Verdict::Realizable
    } else {
        Verdict::Unrealizable
    };
    Ok(Solution::new(verdict, w, permissive, stats, counter))
}

/// Cooperative attractor: `E_0 = base`, `E_{k+1} = E_k ∪ {s ∈ within | ∃u ∃c. K ∧ next ∈ E_k}`.
fn cooperative_layers<E: Engine>(
    cx: &Ctx<'_, E>,
    k: &E::Bdd,
    base: &E::Bdd,
    within: &E::Bdd,
) -> Result<Layers<E>, Exhausted> {
    let e = cx.e();
    let mut uc = cx.inputs.clone();
    uc.extend(cx.controls.iter().copied());
    let mut layers = vec![base.clone()];
    let mut pulled = Vec::new();
    loop {
        e.budget().check_time()?;
        let a = layers.last().expect("nonempty");
        let p = cx.g.pull_back(a)?;
        let pre = e.apply_exists(Op::And, k, &p, &uc)?;
        let next = e.or(a, &e.and(&pre, within)?)?;
        pulled.push(p);
        if &next == a {
            break;
        }
        layers.push(next);
    }
    Ok(Layers { layers, pulled })
}

#[cfg(test)]
mod tests;

//! Optimal control for `!minimize` costs (docs/optimal.md): the paper's recursion
//!
//! ```text
//! η₁     = if K then ζ else ∞
//! ηᵢ₊₁   = if K then (Max_U ∘ Min_C(ηᵢ))[next] + ζ else ∞
//! ```
//!
//! where `K` is the maximally permissive controller of [`crate::synthesize`] (so safety, the
//! environment assumptions and every liveness section are already in it), `Max_U` ranges over
//! admissible inputs only, and `[next]` substitutes the next-state functions. Three horizons:
//! a declared `horizon N`, one step (greedy), and "until the target is reached" (least
//! fixpoint with first-improvement ranks, so the controller cannot loop on zero-cost
//! cycles). The result restricts `K` to the choices that attain the minimum — until a target
//! that is the model's only liveness section, the recursion ranges over every safe move
//! within the winning region instead (so the value is optimal over every safe strategy, not
//! only `K`'s rank-lowering ones) — always a subset of what safety synthesis allows, never a
//! trade of safety for cost.
//!
//! Value functions are algebraic decision diagrams of our own ([`optimal_add`]); the
//! alternative representation, BDDs partitioned by cost level ([`optimal_levels`]), is kept
//! for the measurements of docs/optimal.md.

use super::optimal_add::{AddError, AddId, Adds, Bin, PathBound, INF, NEG_INF};
use super::Solution;
use crate::bdd::{Engine, Exhausted};
use crate::error::{Error, Result, Source};
use crate::game::{Game, Goal};
use crate::model::Model;
use serde::Serialize;
use std::time::Instant;

/// Which horizon the recursion runs to.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Horizon {
    /// The model's declared `horizon N`; without one, until the target when the model has an
    /// attractive (else reachable) section; otherwise one step.
    #[default]
    Auto,
    /// One step: minimize the cost of the current tick only.
    Greedy,
    /// The worst-case cost of the next `N` ticks (receding horizon).
    Ticks(u32),
    /// The worst-case cost accumulated until the target is first reached.
    UntilTarget,
}

/// How value functions are represented.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Representation {
    /// Our hash-consed algebraic decision diagram (the default; see docs/optimal.md).
    #[default]
    Add,
    /// BDDs of the engine, one per cost level (bounded horizons only).
    Levels,
}

/// Bound pruning of the until-target fixpoint (docs/optimal.md, "Bound pruning"): a value
/// `V(s)` with `V(s) + L(s) > upper` is replaced by `∞`. Exact from the initial states as long
/// as `upper` is at least the optimal value from every initial state and `L` is admissible;
/// when the pruned fixpoint finds no value `≤ upper` from some initial state, [`optimize`]
/// runs again without the bound and reports [`BoundUse::Rejected`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Bound {
    /// An upper bound on the optimal value from every initial state (e.g. the cost of a
    /// heuristic solution).
    pub upper: i64,
    /// The admissible lower bound `L(s) = Σ table[value(name) − lowest value of name]` over
    /// these state variables (a Boolean's table is `[if false, if true]`; values past the
    /// end of a table count 0): `L(s)` must not exceed the cost of any run from an initial
    /// state to `s` (empty: `L = 0`).
    pub reach_lower: Vec<(String, Vec<i64>)>,
    /// A second admissible lower bound on the cost so far, evaluated per state during
    /// pruning (it need not be a sum of per-variable tables: e.g. a spanning-tree bound over a
    /// visited set). The state is pruned when `V(s) + max(L(s), f(s)) > upper`.
    pub reach_lower_fn: Option<ReachLowerFn>,
}

/// The evaluation of a [`ReachLowerFn`]: the codes of its state variables, in order.
pub type ReachLowerEval = dyn Fn(&[i64]) -> i64 + Send + Sync;

/// A per-state admissible lower bound `f(s)` of a [`Bound`]: `eval` receives, for each
/// variable of `vars` in that order, its code (value − lowest value of its range; a Boolean
/// 0 or 1) and must return at most the cost of any run from an initial state to a state
/// with those values. It is evaluated once per visited path of the value function down to
/// the last bit of `vars` (cost: about one call per finite state value per iteration), so
/// `vars` should be variables the values depend on.
#[derive(Clone)]
pub struct ReachLowerFn {
    /// The state variables whose codes `eval` reads.
    pub vars: Vec<String>,
    /// The bound.
    pub eval: std::sync::Arc<ReachLowerEval>,
}

impl std::fmt::Debug for ReachLowerFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReachLowerFn")
            .field("vars", &self.vars)
            .finish_non_exhaustive()
    }
}

impl PartialEq for ReachLowerFn {
    fn eq(&self, other: &Self) -> bool {
        self.vars == other.vars && std::sync::Arc::ptr_eq(&self.eval, &other.eval)
    }
}

impl Eq for ReachLowerFn {}

/// What became of a [`Bound`].
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub enum BoundUse {
    /// No bound was given.
    #[default]
    None,
    /// The values come from the pruned fixpoint.
    Used,
    /// The pruned fixpoint found no value `≤ upper` from some initial state (the bound was
    /// below the optimum, or the problem has no solution): the values come from a second,
    /// unpruned run.
    Rejected,
}

/// Options of [`optimize`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OptimalOptions {
    /// The horizon.
    pub horizon: Horizon,
    /// The value-function representation.
    pub representation: Representation,
    /// Compute values only on the states reachable from the initial states under `K`
    /// (`∞` elsewhere, where the restricted controller then keeps all of `K`): exact from the
    /// initial states, and much smaller diagrams when most of the winning region is
    /// unreachable (routing models).
    pub reachable_only: bool,
    /// Bound pruning ([`Horizon::UntilTarget`] with the ADD representation only).
    pub bound: Option<Bound>,
    /// Run the until-target recursion over `K` itself, with the attractive section's rank
    /// restriction (only rank-lowering moves), instead of over the safety-permissive relation
    /// (docs/optimal.md, "Until the target"): optimal only among the rank-lowering
    /// strategies. The old behaviour, kept for comparison (and as the tests' mutant).
    pub rank_restricted: bool,
}

/// A cost: a finite integer (raw units of the `!minimize` expression) or infinite.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum CostValue {
    /// A finite cost.
    Finite(i64),
    /// No strategy avoids an infinite cost (a forbidden move, an undefined cost, or a target
    /// the environment can keep away).
    Infinite,
}

impl CostValue {
    pub(crate) fn from_raw(v: i64) -> Self {
        if v == INF {
            CostValue::Infinite
        } else {
            CostValue::Finite(v)
        }
    }
}

impl std::fmt::Display for CostValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CostValue::Finite(v) => write!(f, "{v}"),
            CostValue::Infinite => write!(f, "infinite"),
        }
    }
}

/// Where the optimization time and nodes went.
#[derive(Clone, Debug, Default, Serialize)]
pub struct OptimalStats {
    /// Iterations of the recursion actually run (a bounded horizon stops early when the
    /// value function is stationary).
    pub iterations: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Nodes of the final value function.
    pub value_nodes: usize,
    /// Largest number of value-function nodes alive at once (ADD arena or level BDDs).
    pub peak_nodes: usize,
    /// BDD nodes of the restricted controller.
    pub controller_nodes: usize,
    /// Number of distinct finite values of the final value function.
    pub levels: usize,
    /// Whether a bound pruned the fixpoint.
    pub bound: BoundUse,
}

/// The value function `V(X)` over current-state variables.
pub struct ValueFunction {
    adds: Adds,
    root: AddId,
}

impl std::fmt::Debug for ValueFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ValueFunction")
            .field("nodes", &self.adds.size(&[self.root]))
            .finish()
    }
}

impl ValueFunction {
    /// The optimal worst-case cost from a state (a full assignment indexed by variable; only
    /// the current-state bits are read).
    pub fn eval(&self, assignment: &[bool]) -> CostValue {
        CostValue::from_raw(self.adds.eval(self.root, assignment))
    }
}

/// The result of [`optimize`].
#[derive(Debug)]
pub struct Optimal<E: Engine> {
    /// The restricted controller `K_opt(X, U, C)`: the cost-optimal allowed choices, inside
    /// `K` (until a lone target: inside the safety-permissive moves within the winning region,
    /// a superset of `K`; docs/optimal.md).
    pub permissive: E::Bdd,
    /// The horizon that was used (never [`Horizon::Auto`]).
    pub horizon: Horizon,
    /// The optimal value from the worst initial state (what the controller guarantees from
    /// every initial state).
    pub initial_worst: CostValue,
    /// The optimal value from the best initial state.
    pub initial_best: CostValue,
    /// The value function.
    pub value: ValueFunction,
    /// Statistics.
    pub stats: OptimalStats,
}

impl<E: Engine> Optimal<E> {
    /// The synthesis solution with its permissive controller replaced by the restricted one,
    /// ready for [`crate::triangulate`].
    pub fn restrict(&self, sol: &Solution<E>) -> Solution<E> {
        let mut s = sol.clone();
        s.set_permissive(self.permissive.clone());
        s
    }
}

fn src(model: &Model) -> Source {
    Source::new(model.source.file.clone(), model.source.text.clone())
}

/// Resolve [`Horizon::Auto`] for a model and game.
pub fn resolve_horizon<E: Engine>(model: &Model, game: &Game<E>, h: Horizon) -> Horizon {
    match h {
        Horizon::Auto => match model.minimize.as_ref().and_then(|c| c.horizon) {
            Some(n) => Horizon::Ticks(n),
            None if target(game).is_some() => Horizon::UntilTarget,
            None => Horizon::Greedy,
        },
        other => other,
    }
}

/// The target of [`Horizon::UntilTarget`]: the first attractive section, else the first
/// reachable one.
fn target<E: Engine>(game: &Game<E>) -> Option<&E::Bdd> {
    let of = |g: Goal| {
        game.objectives
            .iter()
            .find(|o| o.goal == g)
            .map(|o| &o.target.bdd)
    };
    of(Goal::Attractive).or_else(|| of(Goal::Reachable))
}

/// Compute the cost-optimal restriction of `sol.permissive` for the model's `!minimize`
/// cost. `game` must be the encoding of `model`, and `sol` its synthesis result. Returns
/// `Ok(None)` when the model has no `!minimize` section.
pub fn optimize<E: Engine>(
    model: &Model,
    game: &Game<E>,
    sol: &Solution<E>,
    opts: &OptimalOptions,
) -> Result<Option<Optimal<E>>> {
    let Some(cost) = &model.minimize else {
        return Ok(None);
    };
    let horizon = resolve_horizon(model, game, opts.horizon);
    let started = Instant::now();
    let overflow = || {
        src(model).error(
            cost.span,
            "the accumulated cost overflows 64-bit integers",
            "this cost",
        )
    };
    let lift = |e: AddError| match e {
        AddError::Exhausted(x) => Error::Exhausted(x),
        AddError::Overflow => overflow(),
    };
    if opts.representation == Representation::Levels && opts.bound.is_some() {
        return Err(src(model).error(
            cost.span,
            "bound pruning needs the ADD representation",
            "this cost",
        ));
    }
    if opts.representation == Representation::Levels {
        let Horizon::Ticks(n) = (match horizon {
            Horizon::Greedy => Horizon::Ticks(1),
            h => h,
        }) else {
            return Err(src(model).error(
                cost.span,
                "the cost-level representation supports bounded horizons only",
                "this cost",
            ));
        };
        let bits = crate::encode::encode_int_expr(model, game, cost.expr)?;
        let r = super::optimal_levels::run(game, sol, &bits, n).map_err(lift)?;
        let mut adds = Adds::new(*game.engine.budget());
        let root = r.value_add(&game.engine, &mut adds).map_err(lift)?;
        let stats = OptimalStats {
            iterations: r.iterations,
            seconds: started.elapsed().as_secs_f64(),
            value_nodes: r.value_nodes,
            peak_nodes: r.peak_nodes,
            controller_nodes: game.engine.node_count(&r.permissive),
            levels: r.levels,
            bound: BoundUse::None,
        };
        return Ok(Some(Optimal {
            permissive: r.permissive,
            horizon,
            initial_worst: r.initial_worst,
            initial_best: r.initial_best,
            value: ValueFunction { adds, root },
            stats,
        }));
    }
    if opts.bound.is_some() && horizon != Horizon::UntilTarget {
        return Err(src(model).error(
            cost.span,
            "bound pruning applies to the cost until the target only",
            "this cost",
        ));
    }
    let bits = crate::encode::encode_int_expr(model, game, cost.expr)?;
    // The moves the recursion ranges over: `K`, or for the cost until the target of a model
    // whose only liveness section is that target, every move the safety-permissive
    // controller allows within the winning region (`K`'s rank restriction would forbid
    // cheap moves that do not lower the worst-case number of steps; the first-improvement
    // argmin below guarantees progress instead).
    let moves =
        if horizon == Horizon::UntilTarget && game.objectives.len() == 1 && !opts.rank_restricted {
            safety_moves(game, sol)?
        } else {
            sol.permissive(&game.engine)?.clone()
        };
    let domain = if opts.reachable_only {
        reachable(game, &moves, &sol.winning)?
    } else {
        sol.winning.clone()
    };
    let mut run = AddRun::new(game, &moves, &bits, &domain).map_err(lift)?;
    if let Some(b) = &opts.bound {
        // The state variable a lower bound names.
        let state_signal = |name: &str| {
            game.signals
                .iter()
                .find(|s| s.name == name && s.role == crate::game::BitRole::State)
                .ok_or_else(|| {
                    src(model).error(
                        cost.span,
                        format!("the lower bound names `{name}`, which is not a state variable"),
                        "this cost",
                    )
                })
        };
        let mut l = run.adds.term(0);
        for (name, table) in &b.reach_lower {
            let sig = state_signal(name)?;
            let e = &game.engine;
            for (code, w) in table.iter().enumerate() {
                if *w == 0 {
                    continue;
                }
                // The BDD of `bits = code`.
                let mut is = e.constant(true);
                for (i, bit) in sig.bits.iter().enumerate() {
                    let one = (code >> i.min(63)) & 1 == 1 && i < 64;
                    is = e.and(&is, &e.literal(*bit, one))?;
                }
                if code >> sig.bits.len().min(63) != 0 {
                    is = e.constant(false);
                }
                let x = run.adds.of_bdd(e, &is, *w, 0).map_err(lift)?;
                l = run.adds.apply(Bin::Plus, l, x).map_err(lift)?;
            }
        }
        run.bound = Some((l, b.upper));
        if let Some(f) = &b.reach_lower_fn {
            let mut bits = Vec::new();
            for (slot, name) in f.vars.iter().enumerate() {
                let sig = state_signal(name)?;
                for (i, bit) in sig.bits.iter().enumerate().take(62) {
                    bits.push((bit.0, slot, 1i64 << i));
                }
            }
            bits.sort_unstable();
            run.path_bound = Some((bits, f.vars.len(), f.eval.clone()));
        }
    }
    let (k_opt, iterations) =
        match horizon {
            Horizon::Greedy => run.bounded(1),
            Horizon::Ticks(n) => run.bounded(n),
            Horizon::UntilTarget => match target(game) {
                Some(t) => run.until_target(t, &domain, sol.permissive(&game.engine)?),
                None => return Err(src(model).error(
                    cost.span,
                    "no horizon is declared and the model has no attractive or reachable target",
                    "this cost",
                )),
            },
            Horizon::Auto => run.bounded(1),
        }
        .map_err(|e| match e {
            RunError::Add(a) => lift(a),
            RunError::NoConvergence(n) => src(model).error(
                cost.span,
                format!(
                    "the cost to the target did not converge after {n} iterations \
                 (a negative-cost cycle?)"
                ),
                "this cost",
            ),
        })?;
    let e = &game.engine;
    let (worst, best) = run.initial_values().map_err(lift)?;
    let bound_use = match &opts.bound {
        None => BoundUse::None,
        Some(b) if matches!(worst, CostValue::Finite(w) if w <= b.upper) => BoundUse::Used,
        Some(_) => {
            // No value within the bound from some initial state: the bound was wrong (or
            // there is no solution). Never return the pruned values; solve again unpruned.
            drop(run);
            let again = OptimalOptions {
                bound: None,
                ..opts.clone()
            };
            return Ok(optimize(model, game, sol, &again)?.map(|mut o| {
                o.stats.bound = BoundUse::Rejected;
                o.stats.seconds = started.elapsed().as_secs_f64();
                o
            }));
        }
    };
    let levels = run.levels();
    let value_nodes = run.adds.size(&[run.v]);
    let mut adds = run.adds;
    let mut roots = [run.v];
    adds.compact(&mut roots).map_err(lift)?;
    let peak = adds.peak_nodes();
    let stats = OptimalStats {
        iterations,
        seconds: started.elapsed().as_secs_f64(),
        value_nodes,
        peak_nodes: peak,
        controller_nodes: e.node_count(&k_opt),
        levels,
        bound: bound_use,
    };
    Ok(Some(Optimal {
        permissive: k_opt,
        horizon,
        initial_worst: worst,
        initial_best: best,
        value: ValueFunction {
            adds,
            root: roots[0],
        },
        stats,
    }))
}

enum RunError {
    Add(AddError),
    NoConvergence(usize),
}

impl From<AddError> for RunError {
    fn from(e: AddError) -> Self {
        RunError::Add(e)
    }
}

impl From<Exhausted> for RunError {
    fn from(e: Exhausted) -> Self {
        RunError::Add(AddError::Exhausted(e))
    }
}

/// The ADD of a two's-complement bit-vector cost, `∞` where undefined.
pub(crate) fn cost_add<E: Engine>(
    e: &E,
    adds: &mut Adds,
    bits: &crate::encode::IntBits<E::Bdd>,
) -> std::result::Result<AddId, AddError> {
    if bits.lo < i128::from(i64::MIN) + 1 || bits.hi >= i128::from(i64::MAX) {
        return Err(AddError::Overflow);
    }
    let w = bits.bits.len();
    let mut acc = adds.term(0);
    for (i, b) in bits.bits.iter().enumerate() {
        let weight: i128 = if i + 1 == w && w > 0 {
            -(1i128 << i)
        } else {
            1i128 << i
        };
        if e.is_const(b, false) {
            continue;
        }
        let Ok(wt) = i64::try_from(weight) else {
            return Err(AddError::Overflow);
        };
        let bit = adds.of_bdd(e, b, wt, 0)?;
        // Partial sums may leave the final interval; they stay far from the infinities
        // because every width here is at most 64 bits of an interval inside i64.
        acc = adds.apply(Bin::Plus, acc, bit)?;
    }
    let inf = adds.term(INF);
    let def = adds.of_bdd(e, &bits.defined, 1, 0)?;
    adds.ite(def, acc, inf)
}

type PathBits = (
    Vec<(u32, usize, i64)>,
    usize,
    std::sync::Arc<ReachLowerEval>,
);

/// One ADD run: the fixed diagrams and the current value function.
struct AddRun<'a, E: Engine> {
    g: &'a Game<E>,
    /// The moves the recursion ranges over (`K`, or the safety-permissive moves).
    moves: &'a E::Bdd,
    adds: Adds,
    /// ζ on K, ∞ elsewhere (and where ζ is undefined): `K`'s restriction and the cost fused
    /// into one diagram, so each step adds it to `V[next]` in one apply.
    kc: AddId,
    /// 0/1 of the assumption.
    assume: AddId,
    /// 0/1 of the winning region.
    win: AddId,
    /// Next-state functions as 0/1 diagrams, indexed by current-state variable.
    subst: Vec<Option<AddId>>,
    u_mask: Vec<bool>,
    c_mask: Vec<bool>,
    /// Next-state variables (the pull-back through the relation abstracts them).
    next_mask: Vec<bool>,
    /// Current-state variable → its next-state variable, when that renaming preserves the
    /// variable order (else the pull-back composes with the next-state functions).
    to_next: Option<Vec<Option<u32>>>,
    /// The current value function.
    v: AddId,
    /// Bound pruning: the lower bound `L` and the upper bound.
    bound: Option<(AddId, i64)>,
    /// The per-state lower bound: `(variable, slot, weight)` sorted, the number of slots,
    /// the function.
    path_bound: Option<PathBits>,
    live_after_gc: usize,
}

impl<'a, E: Engine> AddRun<'a, E> {
    fn new(
        g: &'a Game<E>,
        moves: &'a E::Bdd,
        bits: &crate::encode::IntBits<E::Bdd>,
        domain: &E::Bdd,
    ) -> std::result::Result<Self, AddError> {
        let e = &g.engine;
        let mut adds = Adds::new(*e.budget());
        let cost = cost_add(e, &mut adds, bits)?;
        let k_inf = adds.of_bdd(e, moves, 0, INF)?;
        let kc = adds.apply(Bin::Plus, k_inf, cost)?;
        let assume = adds.of_bdd(e, &g.assume, 1, 0)?;
        let win = adds.of_bdd(e, domain, 1, 0)?;
        let n = e.num_vars() as usize;
        let mut subst = vec![None; n];
        for l in &g.latches {
            let f = adds.of_bdd(e, &l.func, 1, 0)?;
            if let Some(slot) = subst.get_mut(l.cur.index()) {
                *slot = Some(f);
            }
        }
        let mut u_mask = vec![false; n];
        for v in &g.inputs {
            if let Some(m) = u_mask.get_mut(v.index()) {
                *m = true;
            }
        }
        let mut c_mask = vec![false; n];
        for c in &g.controls {
            if let Some(m) = c_mask.get_mut(c.var.index()) {
                *m = true;
            }
        }
        let mut next_mask = vec![false; n];
        let mut map = vec![None; n];
        let mut pairs: Vec<(u32, u32)> = g.latches.iter().map(|l| (l.cur.0, l.next.0)).collect();
        pairs.sort_unstable();
        for (c, x) in &pairs {
            if let Some(m) = next_mask.get_mut(*x as usize) {
                *m = true;
            }
            if let Some(m) = map.get_mut(*c as usize) {
                *m = Some(*x);
            }
        }
        let monotone = pairs.windows(2).all(|w| w[0].1 < w[1].1);
        let to_next = monotone.then_some(map);
        let zero = adds.term(0);
        let inf = adds.term(INF);
        let v = adds.ite(win, zero, inf)?;
        Ok(AddRun {
            g,
            moves,
            adds,
            kc,
            assume,
            win,
            subst,
            u_mask,
            c_mask,
            next_mask,
            to_next,
            v,
            bound: None,
            path_bound: None,
            live_after_gc: 0,
        })
    }

    /// `η = if K then ζ + V[next] else ∞`, and `V' = Max_U ∘ Min_C(η)` (∞ outside the winning
    /// region; a winning state without admissible inputs has value 0). With `rows` (0 on the
    /// states whose value is wanted, ∞ elsewhere), η and `V'` are only computed there (∞
    /// elsewhere): the until-target fixpoint only reads them on its frontier. Returns η,
    /// `Min_C η` and `V'`.
    fn step(
        &mut self,
        v: AddId,
        rows: Option<AddId>,
    ) -> std::result::Result<(AddId, AddId, AddId), AddError> {
        let a = &mut self.adds;
        let pulled = a.compose(v, &self.subst)?;
        let kc = match rows {
            Some(r) => a.apply(Bin::Plus, self.kc, r)?,
            None => self.kc,
        };
        let eta = a.apply(Bin::Plus, kc, pulled)?;
        let m = a.abstract_vars(Bin::Min, eta, &self.c_mask)?;
        let out = self.max_u(m)?;
        Ok((eta, m, out))
    }

    /// The until-target step on the candidates, through the relation: `pulled =
    /// Min_X' (rel_rows + V')` (`rel_rows`: 0 on `K ∧ T` restricted to the candidates, ∞
    /// elsewhere; `v_next`: `V` renamed to next-state variables) is `V[next]` on the candidate
    /// moves, `m = Min_C (ζ + pulled)` and the argmin `ζ + pulled = m` are fused, so η is
    /// never built. Returns the argmin (0/1 over X, U, C) and `V'`.
    fn step_rel(
        &mut self,
        v_next: AddId,
        rel_rows: AddId,
    ) -> std::result::Result<(AddId, AddId), AddError> {
        let a = &mut self.adds;
        let pulled = a.min_plus(rel_rows, v_next, &self.next_mask)?;
        let m = a.min_plus(self.kc, pulled, &self.c_mask)?;
        let best = a.eq_plus(self.kc, pulled, m)?;
        let out = self.max_u(m)?;
        Ok((best, out))
    }

    /// `Max_U` over admissible inputs of `m(X, U)` (0 where no input is admissible), ∞
    /// outside the winning region.
    fn max_u(&mut self, m: AddId) -> std::result::Result<AddId, AddError> {
        let a = &mut self.adds;
        let mx = if self.u_mask.contains(&true) {
            let neg = a.term(NEG_INF);
            let masked = a.ite(self.assume, m, neg)?;
            let mx = a.abstract_vars(Bin::Max, masked, &self.u_mask)?;
            a.map(mx, |x| if x == NEG_INF { 0 } else { x })?
        } else {
            // No inputs: the maximum is over the one (empty) input, or over none (value 0)
            // where the assumption fails; `m` is never `−∞` (costs and values are finite or
            // `+∞`).
            let zero = a.term(0);
            a.ite(self.assume, m, zero)?
        };
        let inf = a.term(INF);
        a.ite(self.win, mx, inf)
    }

    /// Copying garbage collection when the arena has grown well past the live diagrams.
    fn maybe_gc(&mut self, extra: &mut [AddId]) -> std::result::Result<(), AddError> {
        let n = self.adds.arena_nodes();
        if n < 1 << 20 || n < 3 * self.live_after_gc {
            return Ok(());
        }
        let mut roots: Vec<AddId> = vec![self.kc, self.assume, self.win, self.v];
        roots.extend(self.bound.map(|b| b.0));
        let base = roots.len();
        let subst_at: Vec<usize> = (0..self.subst.len())
            .filter(|i| self.subst[*i].is_some())
            .collect();
        roots.extend(subst_at.iter().filter_map(|i| self.subst[*i]));
        let fixed = roots.len();
        roots.extend(extra.iter().copied());
        self.adds.compact(&mut roots)?;
        self.kc = roots[0];
        self.assume = roots[1];
        self.win = roots[2];
        self.v = roots[3];
        if let Some(b) = self.bound.as_mut() {
            b.0 = roots[4];
        }
        for (j, i) in subst_at.iter().enumerate() {
            self.subst[*i] = Some(roots[base + j]);
        }
        extra.copy_from_slice(&roots[fixed..]);
        self.live_after_gc = self.adds.arena_nodes();
        Ok(())
    }

    /// `K ∧ (η = Min_C η)`.
    fn argmin(&mut self, eta: AddId) -> std::result::Result<E::Bdd, AddError> {
        let m = self.adds.abstract_vars(Bin::Min, eta, &self.c_mask)?;
        let eq = self.adds.apply(Bin::Eq, eta, m)?;
        let e = &self.g.engine;
        let best = self.adds.bdd_of(e, eq, |x| x != 0)?;
        Ok(e.and(self.moves, &best)?)
    }

    /// Bounded horizon `n` (stops early when `V` is stationary).
    fn bounded(&mut self, n: u32) -> std::result::Result<(E::Bdd, usize), RunError> {
        let mut eta = None;
        let mut its = 0;
        for _ in 0..n.max(1) {
            self.g.engine.budget().check_time()?;
            let (et, _, nv) = self.step(self.v, None)?;
            its += 1;
            let stationary = nv == self.v && eta.is_some();
            self.v = nv;
            eta = Some(et);
            if stationary {
                break;
            }
            let mut extra = [et];
            self.maybe_gc(&mut extra)?;
            eta = Some(extra[0]);
        }
        let eta = match eta {
            Some(e) => e,
            None => self.step(self.v, None)?.0,
        };
        Ok((self.argmin(eta)?, its))
    }

    /// Least fixpoint of the cost until `target`, with first-improvement ranks.
    fn until_target(
        &mut self,
        target: &E::Bdd,
        domain: &E::Bdd,
        k: &E::Bdd,
    ) -> std::result::Result<(E::Bdd, usize), RunError> {
        let g = self.g;
        let e = &g.engine;
        let t = self.adds.of_bdd(e, target, 1, 0)?;
        let zero = self.adds.term(0);
        let inf = self.adds.term(INF);
        let tv = self.adds.ite(t, zero, inf)?;
        self.v = self.adds.ite(self.win, tv, inf)?;
        let cap = cap_iterations(g, domain);
        // Frontier: only states with a move into a state whose value changed can change
        // (V_k = F(V_{k-1}) and V_{k-1} = F(V_{k-2}) agree wherever no successor changed), and
        // their values only read the values of their successors.
        let rel = g.relation(self.moves)?;
        let mut from_next: Vec<crate::bdd::Var> = g.inputs.clone();
        from_next.extend(g.control_vars());
        let mut from_cur = from_next.clone();
        from_next.extend(g.next_vars());
        from_cur.extend(g.state_vars());
        let mut outside = e.apply(crate::bdd::Op::AndNot, domain, target)?;
        let mut changed = e.and(target, domain)?;
        if let Some((l, ub)) = self.bound {
            // States whose lower bound alone exceeds the upper bound are pruned whatever
            // their value: never candidates, and pruned targets are not a frontier.
            let above = self.adds.term(ub.saturating_add(1));
            let fits = self.adds.apply(Bin::Lt, l, above)?;
            let fits = self.adds.bdd_of(e, fits, |x| x != 0)?;
            outside = e.and(&outside, &fits)?;
            changed = e.and(&changed, &fits)?;
            self.v = self.prune(self.v)?;
        }
        // The choices that attain η of the iteration at which V(s) last improved, kept as a
        // BDD and updated on each iteration's improved states (`K ∧ (Q = Min_C Q)` of
        // docs/optimal.md). Where V(s) never improves (V = ∞: no finite worst case, e.g. an
        // input that can stall progress forever) the choices stay K's, whose attractor ranks
        // guarantee the target: the safety-permissive moves would allow idling there.
        let mut keep = k.clone();
        let mut its = 0usize;
        loop {
            e.budget().check_time()?;
            if its > cap {
                return Err(RunError::NoConvergence(its));
            }
            let cn = g.to_next(&changed)?;
            let pre = e.apply_exists(crate::bdd::Op::And, &rel, &cn, &from_next)?;
            let cand = e.and(&pre, &outside)?;
            if e.is_const(&cand, false) {
                break;
            }
            let rel_c = e.and(&cand, &rel)?;
            let img = e.exists(&rel_c, &from_cur)?;
            let succ = g.to_cur(&img)?;
            let succ_a = self.adds.of_bdd(e, &succ, 1, 0)?;
            let cand_a = self.adds.of_bdd(e, &cand, 1, 0)?;
            let inf = self.adds.term(INF);
            let vr = self.adds.ite(succ_a, self.v, inf)?;
            // η is only needed on the candidates: `nv` keeps `V` elsewhere, and `ch ⊆ cand`.
            let (best, nv) = match self.to_next.take() {
                Some(map) => {
                    let r = (|| {
                        let rel_rows = self.adds.of_bdd(e, &rel_c, 0, INF)?;
                        let v_next = self.adds.rename(vr, &map)?;
                        self.step_rel(v_next, rel_rows)
                    })();
                    self.to_next = Some(map);
                    r?
                }
                None => {
                    let cand_rows = self.adds.of_bdd(e, &cand, 0, INF)?;
                    let (eta, m, nv) = self.step(vr, Some(cand_rows))?;
                    (self.adds.apply(Bin::Eq, eta, m)?, nv)
                }
            };
            its += 1;
            let nv = self.prune(nv)?;
            let nv = self.adds.ite(cand_a, nv, self.v)?;
            let ch = self.adds.apply(Bin::Lt, nv, self.v)?;
            if self.adds.value(ch) == Some(0) {
                break;
            }
            self.v = nv;
            changed = self.adds.bdd_of(e, ch, |x| x != 0)?;
            let best = self.adds.bdd_of(e, best, |x| x != 0)?;
            keep = e.ite(&changed, &best, &keep)?;
            self.maybe_gc(&mut [])?;
        }
        // Outside the target: the choices that attain the first-improvement value.
        let keep = e.and(self.moves, &keep)?;
        let ok = e.or(&keep, &e.and(self.moves, target)?)?;
        Ok((ok, its))
    }

    /// Bound pruning of `v` (`V + max(L, f) > upper` becomes `∞`).
    fn prune(&mut self, v: AddId) -> std::result::Result<AddId, AddError> {
        let Some((l, ub)) = self.bound else {
            return Ok(v);
        };
        match &self.path_bound {
            None => self.adds.prune(v, l, ub),
            Some((bits, slots, f)) => {
                let eval = |c: &[i64]| f(c);
                let pb = PathBound {
                    bits,
                    slots: *slots,
                    eval: &eval,
                };
                self.adds.prune_path(v, l, ub, &pb)
            }
        }
    }

    /// Worst and best value over the initial states.
    fn initial_values(&mut self) -> std::result::Result<(CostValue, CostValue), AddError> {
        let e = &self.g.engine;
        let init = self.adds.of_bdd(e, &self.g.init, 1, 0)?;
        let all: Vec<bool> = vec![true; e.num_vars() as usize];
        let neg = self.adds.term(NEG_INF);
        let inf = self.adds.term(INF);
        let w = self.adds.ite(init, self.v, neg)?;
        let w = self.adds.abstract_vars(Bin::Max, w, &all)?;
        let b = self.adds.ite(init, self.v, inf)?;
        let b = self.adds.abstract_vars(Bin::Min, b, &all)?;
        let get = |x: Option<i64>| match x {
            Some(NEG_INF) | None => CostValue::Infinite,
            Some(v) => CostValue::from_raw(v),
        };
        Ok((get(self.adds.value(w)), get(self.adds.value(b))))
    }

    /// Distinct finite values of `V`.
    fn levels(&mut self) -> usize {
        let mut vals = std::collections::BTreeSet::new();
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![self.v];
        while let Some(x) = stack.pop() {
            if let Some(v) = self.adds.value(x) {
                if v != INF {
                    vals.insert(v);
                }
                continue;
            }
            if !seen.insert(x) {
                continue;
            }
            let (lo, hi) = self.adds.children(x);
            stack.push(lo);
            stack.push(hi);
        }
        vals.len()
    }
}

/// The safety-permissive moves within the winning region `W`: `assume ∧ safe ∧ W ∧ W(next)`
/// (a superset of `K`, a subset of what safety synthesis allows since `W ⊆ W_safe`).
fn safety_moves<E: Engine>(g: &Game<E>, sol: &Solution<E>) -> Result<E::Bdd> {
    let e = &g.engine;
    let k0 = e.and(&g.assume, &g.safe_all()?)?;
    let k = e.and(&k0, &sol.winning)?;
    let k = e.and(&k, &g.pull_back(&sol.winning)?)?;
    // `K` is inside (it is built from the same `k0` and keeps to `W`); the disjunction makes
    // that hold whatever the decomposition did.
    Ok(e.or(&k, sol.permissive(e)?)?)
}

/// The states reachable from the initial winning states under `moves` (forward images).
fn reachable<E: Engine>(g: &Game<E>, moves: &E::Bdd, winning: &E::Bdd) -> Result<E::Bdd> {
    let e = &g.engine;
    let rel = g.relation(moves)?;
    let mut quant = g.state_vars();
    quant.extend(g.inputs.iter().copied());
    quant.extend(g.control_vars());
    let mut r = e.and(&g.init, winning)?;
    loop {
        e.budget().check_time()?;
        let img = e.apply_exists(crate::bdd::Op::And, &r, &rel, &quant)?;
        let img = g.to_cur(&img)?;
        let nr = e.or(&r, &img)?;
        if nr == r {
            return Ok(r);
        }
        r = nr;
    }
}

/// An iteration cap for the until-target fixpoint: with non-negative costs it stabilizes
/// within (number of winning states + 1) iterations.
fn cap_iterations<E: Engine>(g: &Game<E>, winning: &E::Bdd) -> usize {
    let n = g.count_states(winning);
    if n.is_finite() && n < 1e9 {
        n as usize + 2
    } else {
        usize::MAX / 2
    }
}

//! Decomposition of a game into independent sub-games (docs/semantics.md, "Decomposition").
//!
//! The variables (current-state, input and controllable bits) are the nodes of a dependency
//! graph: every next-state function links its latch to the bits it reads, every safety
//! conjunct and every model-level variable links its bits. The initial condition, the
//! assumption and the liveness targets are single diagrams; each must *factor* over the
//! components (be the conjunction of its projections onto them), else the components it
//! touches are merged. A liveness target that spans several components is kept split only
//! when that is exact for the verdict and the winning region: an attractive target whose
//! factors are traps of the moves `assume ∧ safe`, as the last attractive objective of a game
//! without reachable objectives. Every other spanning target merges its components.
//!
//! Each component is then solved as a game of its own, on a fresh engine over the same
//! variable numbering, and the results are conjoined in the game's engine: the winning region
//! and the permissive controller are the conjunctions, and triangulation runs per component
//! ([`super::triangulate`]), so every controller bit reads only its own component's bits.

use super::types::{Component, Permissive, Solution, Stats, SynthOptions, Verdict};
use crate::bdd::{Dag, Engine, Exhausted, NodeRef, Var};
use crate::game::{BitRole, Control, Game, Goal, Guard, Latch, Objective};
use crate::union_find::UnionFind;
use std::time::Instant;

/// The per-component permissive controllers of a decomposed solution, for triangulation.
#[derive(Debug)]
pub(crate) struct Parts<E: Engine> {
    /// Each component's controllable bits (game order) with its permissive controller.
    pub(crate) parts: Vec<(Vec<Control>, E::Bdd)>,
    /// The conjunction they were combined into: triangulation uses the parts only while the
    /// solution's permissive controller is still this one (not restricted afterwards).
    pub(crate) permissive: E::Bdd,
}

impl<E: Engine> Clone for Parts<E> {
    fn clone(&self) -> Self {
        Parts {
            parts: self.parts.clone(),
            permissive: self.permissive.clone(),
        }
    }
}

/// One component: which game variables it owns.
struct Group {
    /// Membership by variable index (current-state, input and controllable bits).
    member: Vec<bool>,
    report: Component,
}

/// The decomposition of a game into at least two components.
pub(crate) struct Plan {
    groups: Vec<Group>,
}

/// The components of a game: one entry when it does not decompose (docs/semantics.md,
/// "Decomposition"). The result fields of each [`Component`] are zero here; [`crate::synthesize`]
/// reports them filled in [`Stats::components`].
pub fn components<E: Engine>(game: &Game<E>) -> Result<Vec<Component>, Exhausted> {
    Ok(match plan(game)? {
        Some(p) => p.groups.into_iter().map(|g| g.report).collect(),
        None => vec![Component {
            signals: game.signals.iter().map(|s| s.name.clone()).collect(),
            state_bits: game.latches.len(),
            input_bits: game.inputs.len(),
            control_bits: game.controls.len(),
            ..Component::default()
        }],
    })
}

/// Support of a diagram, next-state variables mapped to their current-state variables.
fn support<E: Engine>(e: &E, cur_of: &[usize], b: &E::Bdd) -> Vec<usize> {
    e.support(b)
        .iter()
        .map(|v| cur_of.get(v.index()).copied().unwrap_or(v.index()))
        .collect()
}

/// The distinct components (roots) among `vars`, in order of first appearance.
fn roots(uf: &mut UnionFind, vars: &[usize]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for v in vars {
        let r = uf.find(*v);
        if !out.contains(&r) {
            out.push(r);
        }
    }
    out
}

/// `∃ (support outside the variables in `keep`). f`.
fn project<E: Engine>(
    e: &E,
    f: &E::Bdd,
    keep: &dyn Fn(usize) -> bool,
) -> Result<E::Bdd, Exhausted> {
    let drop: Vec<Var> = e
        .support(f)
        .into_iter()
        .filter(|v| !keep(v.index()))
        .collect();
    e.exists(f, &drop)
}

/// The projections of `f` onto the components it touches, when `f` is their conjunction.
fn factor<E: Engine>(
    e: &E,
    uf: &mut UnionFind,
    cur_of: &[usize],
    f: &E::Bdd,
) -> Result<Option<Vec<E::Bdd>>, Exhausted> {
    let sup = support(e, cur_of, f);
    let rs = roots(uf, &sup);
    let comp: Vec<usize> = (0..cur_of.len()).map(|v| uf.find(cur_of[v])).collect();
    let mut parts = Vec::with_capacity(rs.len());
    for r in &rs {
        parts.push(project(e, f, &|v| comp.get(v) == Some(r))?);
    }
    let prod = e.and_all(&parts)?;
    Ok((prod == *f).then_some(parts))
}

/// Decide the components. `None` when the game does not decompose (one component).
pub(crate) fn plan<E: Engine>(game: &Game<E>) -> Result<Option<Plan>, Exhausted> {
    let e = &game.engine;
    let n = e.num_vars() as usize;
    if game.latches.len() < 2 {
        return Ok(None);
    }
    let mut cur_of: Vec<usize> = (0..n).collect();
    for l in &game.latches {
        if let Some(slot) = cur_of.get_mut(l.next.index()) {
            *slot = l.cur.index();
        }
    }
    let mut uf = UnionFind::new(n);
    for l in &game.latches {
        let mut vs = support(e, &cur_of, &l.func);
        vs.push(l.cur.index());
        uf.link(&vs);
    }
    for s in &game.signals {
        let vs: Vec<usize> = s.bits.iter().map(|v| cur_of[v.index()]).collect();
        uf.link(&vs);
    }
    for g in &game.safe {
        let vs = support(e, &cur_of, &g.bdd);
        uf.link(&vs);
    }
    let has_reachable = game.objectives.iter().any(|o| o.goal == Goal::Reachable);
    let last_attractive = game
        .objectives
        .iter()
        .rposition(|o| o.goal == Goal::Attractive);
    let mut split: Vec<usize> = Vec::new();
    loop {
        let mut changed = false;
        for f in [&game.init, &game.assume] {
            let sup = support(e, &cur_of, f);
            if roots(&mut uf, &sup).len() >= 2 && factor(e, &mut uf, &cur_of, f)?.is_none() {
                uf.link(&sup);
                changed = true;
            }
        }
        split.clear();
        for (i, o) in game.objectives.iter().enumerate() {
            let sup = support(e, &cur_of, &o.target.bdd);
            if roots(&mut uf, &sup).len() < 2 {
                continue;
            }
            let candidate =
                o.goal == Goal::Attractive && !has_reachable && last_attractive == Some(i);
            let ok = candidate
                && match factor(e, &mut uf, &cur_of, &o.target.bdd)? {
                    Some(parts) => all_traps(game, &mut uf, &cur_of, &parts)?,
                    None => false,
                };
            if ok {
                split.push(i);
            } else {
                uf.link(&sup);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }

    // Components, named by their first state bit; latch-free ones join the first component.
    let mut order: Vec<usize> = Vec::new();
    for l in &game.latches {
        let r = uf.find(l.cur.index());
        if !order.contains(&r) {
            order.push(r);
        }
    }
    if order.len() < 2 {
        return Ok(None);
    }
    let mut group_of = vec![0usize; n];
    for (v, slot) in group_of.iter_mut().enumerate() {
        let r = uf.find(cur_of[v]);
        *slot = order.iter().position(|x| *x == r).unwrap_or(0);
    }
    let mut groups: Vec<Group> = (0..order.len())
        .map(|_| Group {
            member: vec![false; n],
            report: Component::default(),
        })
        .collect();
    let nodes = game
        .latches
        .iter()
        .map(|l| (l.cur, BitRole::State))
        .chain(game.inputs.iter().map(|v| (*v, BitRole::Input)))
        .chain(game.controls.iter().map(|c| (c.var, BitRole::Control)));
    for (v, role) in nodes {
        let Some(g) = group_of.get(v.index()).and_then(|i| groups.get_mut(*i)) else {
            continue;
        };
        if let Some(m) = g.member.get_mut(v.index()) {
            *m = true;
        }
        match role {
            BitRole::State => g.report.state_bits += 1,
            BitRole::Input => g.report.input_bits += 1,
            _ => g.report.control_bits += 1,
        }
    }
    for s in &game.signals {
        let g = s.bits.first().map_or(0, |v| group_of[v.index()]);
        if let Some(g) = groups.get_mut(g) {
            g.report.signals.push(s.name.clone());
        }
    }
    for i in split {
        let sup = support(e, &cur_of, &game.objectives[i].target.bdd);
        let mut touched: Vec<usize> = sup.iter().map(|v| group_of[*v]).collect();
        touched.sort_unstable();
        touched.dedup();
        if touched.len() >= 2 {
            for g in touched {
                groups[g]
                    .report
                    .split
                    .push(game.objectives[i].target.label.clone());
            }
        }
    }
    Ok(Some(Plan { groups }))
}

/// Every part is a trap of the moves of its component: `T ∧ assume|comp ∧ safe|comp → T(f)`.
fn all_traps<E: Engine>(
    game: &Game<E>,
    uf: &mut UnionFind,
    cur_of: &[usize],
    parts: &[E::Bdd],
) -> Result<bool, Exhausted> {
    let e = &game.engine;
    let comp: Vec<usize> = (0..cur_of.len()).map(|v| uf.find(cur_of[v])).collect();
    for t in parts {
        let Some(r) = e.support(t).first().map(|v| comp[cur_of[v.index()]]) else {
            continue; // a constant part is trivially a trap
        };
        let inside = |v: usize| comp.get(v) == Some(&r);
        let mut moves = vec![t.clone(), project(e, &game.assume, &inside)?];
        for g in &game.safe {
            let s = e.support(&g.bdd);
            if s.first().is_some_and(|v| inside(v.index())) {
                moves.push(g.bdd.clone());
            }
        }
        let from = e.and_all(&moves)?;
        if !e.implies(&from, &game.pull_back(t)?)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Copies diagrams from one engine into another (same variable numbering).
fn transfer<E: Engine>(from: &E, to: &E, items: &[E::Bdd]) -> Result<Vec<E::Bdd>, Exhausted> {
    let dag: Dag = from.to_dag(items);
    dag.roots
        .iter()
        .map(|r: &NodeRef| to.import_dag(&dag, *r))
        .collect()
}

/// The sub-game of one component, on its own engine.
fn sub_game<E: Engine>(game: &Game<E>, g: &Group, first: bool) -> Result<Game<E>, Exhausted> {
    let e = &game.engine;
    let inside = |v: usize| g.member.get(v).copied().unwrap_or(false);
    let latches: Vec<&Latch<E>> = game
        .latches
        .iter()
        .filter(|l| inside(l.cur.index()))
        .collect();
    // A guard with no variables belongs to the first component.
    let mine = |b: &E::Bdd| match e.support(b).first() {
        Some(v) => inside(v.index()),
        None => first,
    };
    let safe: Vec<&Guard<E>> = game.safe.iter().filter(|s| mine(&s.bdd)).collect();
    let mut objectives: Vec<(Goal, &Guard<E>, E::Bdd)> = Vec::new();
    for o in &game.objectives {
        let sup = e.support(&o.target.bdd);
        if sup.is_empty() {
            if first {
                objectives.push((o.goal, &o.target, o.target.bdd.clone()));
            }
        } else if sup.iter().any(|v| inside(v.index())) {
            // Whole when local, its projection when split (the plan checked it factors).
            objectives.push((o.goal, &o.target, project(e, &o.target.bdd, &inside)?));
        }
    }
    let mut items: Vec<E::Bdd> = latches.iter().map(|l| l.func.clone()).collect();
    items.push(project(e, &game.init, &inside)?);
    items.push(project(e, &game.assume, &inside)?);
    items.extend(safe.iter().map(|s| s.bdd.clone()));
    items.extend(objectives.iter().map(|o| o.2.clone()));
    let sub = E::new(e.num_vars(), *e.budget());
    let mut moved = transfer(e, &sub, &items)?.into_iter();
    let mut next = || moved.next().unwrap_or_else(|| sub.ff());
    let latches = latches
        .iter()
        .map(|l| Latch {
            cur: l.cur,
            next: l.next,
            func: next(),
        })
        .collect();
    let init = next();
    let assume = next();
    let safe = safe
        .iter()
        .map(|s| Guard {
            label: s.label.clone(),
            span: s.span,
            bdd: next(),
        })
        .collect();
    let objectives = objectives
        .iter()
        .map(|(goal, t, _)| Objective {
            goal: *goal,
            target: Guard {
                label: t.label.clone(),
                span: t.span,
                bdd: next(),
            },
        })
        .collect();
    Ok(Game {
        name: game.name.clone(),
        bits: game.bits.clone(),
        latches,
        inputs: game
            .inputs
            .iter()
            .copied()
            .filter(|v| inside(v.index()))
            .collect(),
        controls: game
            .controls
            .iter()
            .copied()
            .filter(|c| inside(c.var.index()))
            .collect(),
        signals: game
            .signals
            .iter()
            .filter(|s| s.bits.first().map_or(first, |v| inside(v.index())))
            .cloned()
            .collect(),
        init,
        assume,
        safe,
        objectives,
        engine: sub,
    })
}

/// Solve every component on its own and combine the solutions.
pub(crate) fn solve<E: Engine>(
    game: &Game<E>,
    plan: Plan,
    opts: &SynthOptions,
) -> Result<Solution<E>, Exhausted> {
    let e = &game.engine;
    // Without initial states the game is realizable vacuously, but a component alone may
    // not be: compute every component's exact region then.
    let no_init = e.is_const(&game.init, false);
    let sub_opts = SynthOptions {
        decompose: false,
        early_stop: opts.early_stop && !no_init,
        ..opts.clone()
    };
    let mut stats = Stats::default();
    let mut winning = Vec::new();
    let mut permissive = Vec::new();
    let mut parts = Vec::new();
    let mut all_realizable = true;
    let mut peak = 0;
    for (i, g) in plan.groups.into_iter().enumerate() {
        let t = Instant::now();
        let sub = sub_game(game, &g, i == 0)?;
        let sol = super::synthesize(&sub, &sub_opts)?;
        if !sol.realizable && !no_init {
            // The verdict is final; solve as one game so that the region, the statistics
            // and the counter-trace are those of the whole game (over every variable).
            let whole = SynthOptions {
                decompose: false,
                ..opts.clone()
            };
            return super::synthesize(game, &whole);
        }
        let back = transfer(
            &sub.engine,
            e,
            &[sol.winning.clone(), sol.permissive(&sub.engine)?.clone()],
        )?;
        let (w, k) = match back.as_slice() {
            [w, k] => (w.clone(), k.clone()),
            _ => (e.ff(), e.ff()),
        };
        let st = sol.stats;
        for (phase, n) in st.iterations {
            stats.iterations.push((format!("c{}.{phase}", i + 1), n));
        }
        for (phase, s) in st.seconds {
            stats.seconds.push((format!("c{}.{phase}", i + 1), s));
        }
        stats.stopped_early |= st.stopped_early;
        peak = peak.max(st.peak_nodes);
        all_realizable &= sol.realizable;
        stats.components.push(Component {
            realizable: sol.realizable,
            winning_states: st.winning_states,
            permissive_nodes: st.controller_nodes,
            seconds: t.elapsed().as_secs_f64(),
            ..g.report
        });
        parts.push((sub.controls.clone(), k.clone()));
        winning.push(w);
        permissive.push(k);
    }
    let winning = e.and_all(&winning)?;
    let permissive = e.and_all(&permissive)?;
    // Every component realizable, or (without initial states) vacuously realizable.
    let realizable = no_init || all_realizable;
    stats.winning_nodes = e.node_count(&winning);
    stats.controller_nodes = e.node_count(&permissive);
    stats.winning_states = game.count_states(&winning);
    stats.peak_nodes = peak.max(e.peak_nodes());
    let verdict = if realizable {
        Verdict::Realizable
    } else {
        Verdict::Unrealizable
    };
    let parts = Parts {
        parts,
        permissive: permissive.clone(),
    };
    Ok(
        Solution::new(verdict, winning, Permissive::built(permissive), stats, None)
            .with_parts(Some(parts)),
    )
}

//! The second value-function representation, kept for the measurements of docs/optimal.md:
//! a value function is a list of disjoint engine BDDs, one per finite cost level (`∞` is the
//! complement of their union). Bounded horizons only.
//!
//! `η = ζ + V[next]` pairs every cost level with every value level (a quadratic number of
//! conjunctions); `Min_C` walks the levels upward (`∃C` of each, minus what a smaller level
//! already covers) and `Max_U` walks them downward over admissible inputs.

use super::optimal::{cost_add, CostValue};
use super::optimal_add::{AddError, AddId, Adds, INF};
use super::Solution;
use crate::bdd::Engine;
use crate::encode::IntBits;
use crate::game::Game;
use std::collections::BTreeMap;

type R<T> = Result<T, AddError>;

/// Cost levels: `(value, set)` pairs.
type Levels<B> = Vec<(i64, B)>;

/// The η levels and the `Min_C` levels of the last iteration.
type LastStep<B> = Option<(Levels<B>, Levels<B>)>;

/// What one run computed.
pub(crate) struct LevelsRun<E: Engine> {
    pub permissive: E::Bdd,
    pub iterations: usize,
    pub value_nodes: usize,
    pub peak_nodes: usize,
    pub levels: usize,
    pub initial_worst: CostValue,
    pub initial_best: CostValue,
    value: Vec<(i64, E::Bdd)>,
}

impl<E: Engine> LevelsRun<E> {
    /// The value function as an ADD (for [`super::optimal::ValueFunction`]).
    pub(crate) fn value_add(&self, e: &E, adds: &mut Adds) -> R<AddId> {
        let mut acc = adds.term(INF);
        for (v, b) in &self.value {
            let mask = adds.of_bdd(e, b, 1, 0)?;
            let t = adds.term(*v);
            acc = adds.ite(mask, t, acc)?;
        }
        Ok(acc)
    }
}

/// The horizon-`n` recursion on level BDDs.
pub(crate) fn run<E: Engine>(
    g: &Game<E>,
    sol: &Solution<E>,
    bits: &IntBits<E::Bdd>,
    n: u32,
) -> R<LevelsRun<E>> {
    let e = &g.engine;
    let controls = g.control_vars();
    // Cost levels, restricted to K (read off the cost's ADD: preprocessing, not the recursion).
    let mut adds = Adds::new(*e.budget());
    let cost = cost_add(e, &mut adds, bits)?;
    let mut values = std::collections::BTreeSet::new();
    let mut stack = vec![cost];
    let mut seen = std::collections::HashSet::new();
    while let Some(x) = stack.pop() {
        if let Some(v) = adds.value(x) {
            if v != INF {
                values.insert(v);
            }
            continue;
        }
        if seen.insert(x) {
            let (lo, hi) = adds.children(x);
            stack.push(lo);
            stack.push(hi);
        }
    }
    let mut zeta: Vec<(i64, E::Bdd)> = Vec::new();
    for v in values {
        let b = adds.bdd_of(e, cost, |x| x == v)?;
        let b = e.and(&b, sol.permissive(e)?)?;
        if !e.is_const(&b, false) {
            zeta.push((v, b));
        }
    }
    drop(adds);
    let adm = e.exists(&g.assume, &g.inputs)?;
    let stuck = e.apply(crate::bdd::Op::AndNot, &sol.winning, &adm)?;
    let mut value: Vec<(i64, E::Bdd)> = vec![(0, sol.winning.clone())];
    let mut peak = 0usize;
    let mut iterations = 0;
    let mut last: LastStep<E::Bdd> = None;
    for _ in 0..n.max(1) {
        e.budget().check_time()?;
        iterations += 1;
        // η levels.
        let pulled: Vec<(i64, E::Bdd)> = value
            .iter()
            .map(|(v, b)| g.pull_back(b).map(|p| (*v, p)))
            .collect::<Result<_, _>>()?;
        let mut eta: BTreeMap<i64, E::Bdd> = BTreeMap::new();
        for (a, za) in &zeta {
            for (b, pb) in &pulled {
                let both = e.and(za, pb)?;
                if e.is_const(&both, false) {
                    continue;
                }
                let key = a.checked_add(*b).ok_or(AddError::Overflow)?;
                let slot = eta.entry(key).or_insert_with(|| e.ff());
                *slot = e.or(slot, &both)?;
            }
        }
        // Min_C, ascending.
        let mut acc = e.ff();
        let mut m: Vec<(i64, E::Bdd)> = Vec::new();
        for (v, b) in &eta {
            let ex = e.exists(b, &controls)?;
            let new = e.apply(crate::bdd::Op::AndNot, &ex, &acc)?;
            acc = e.or(&acc, &ex)?;
            if !e.is_const(&new, false) {
                m.push((*v, new));
            }
        }
        // Max_U over admissible inputs, descending; ∞ first.
        let inf_su = e.apply(crate::bdd::Op::AndNot, &g.assume, &acc)?;
        let mut done = e.exists(&inf_su, &g.inputs)?;
        done = e.or(&done, &e.not(&sol.winning))?;
        let mut nv: Vec<(i64, E::Bdd)> = Vec::new();
        for (v, b) in m.iter().rev() {
            let a = e.apply_exists(crate::bdd::Op::And, &g.assume, b, &g.inputs)?;
            let new = e.apply(crate::bdd::Op::AndNot, &a, &done)?;
            done = e.or(&done, &a)?;
            if !e.is_const(&new, false) {
                nv.push((*v, new));
            }
        }
        if !e.is_const(&stuck, false) {
            let s = e.apply(crate::bdd::Op::AndNot, &stuck, &done)?;
            if let Some(slot) = nv.iter_mut().find(|(v, _)| *v == 0) {
                slot.1 = e.or(&slot.1, &s)?;
            } else if !e.is_const(&s, false) {
                nv.push((0, s));
            }
        }
        nv.sort_by_key(|(v, _)| *v);
        let size: usize = eta.values().map(|b| e.node_count(b)).sum::<usize>()
            + nv.iter().map(|(_, b)| e.node_count(b)).sum::<usize>();
        peak = peak.max(size);
        let stationary = nv == value;
        value = nv;
        last = Some((eta.into_iter().collect(), m));
        if stationary {
            break;
        }
    }
    let (eta, m) = last.unwrap_or_default();
    // K ∧ (η = Min_C η).
    let mut parts = Vec::new();
    for (v, b) in &eta {
        if let Some((_, mb)) = m.iter().find(|(x, _)| x == v) {
            parts.push(e.and(b, mb)?);
        }
    }
    let best = e.or_all(&parts)?;
    // Pairs with every move at ∞ keep all of K.
    let covered = e.exists(&best, &controls)?;
    let k = sol.permissive(e)?;
    let rest = e.apply(crate::bdd::Op::AndNot, k, &covered)?;
    let permissive = e.or(&e.and(&best, k)?, &rest)?;
    let mut worst = None;
    let mut bestv = None;
    let mut covered_init = e.ff();
    for (v, b) in &value {
        let i = e.and(b, &g.init)?;
        if !e.is_const(&i, false) {
            worst = Some(*v);
            if bestv.is_none() {
                bestv = Some(*v);
            }
            covered_init = e.or(&covered_init, &i)?;
        }
    }
    let some_inf = !e.implies(&g.init, &covered_init)?;
    let initial_worst = match (some_inf, worst) {
        (false, Some(v)) => CostValue::Finite(v),
        _ => CostValue::Infinite,
    };
    let initial_best = bestv.map_or(CostValue::Infinite, CostValue::Finite);
    let value_nodes = value.iter().map(|(_, b)| e.node_count(b)).sum();
    Ok(LevelsRun {
        permissive,
        iterations,
        value_nodes,
        peak_nodes: peak,
        levels: value.len(),
        initial_worst,
        initial_best,
        value,
    })
}

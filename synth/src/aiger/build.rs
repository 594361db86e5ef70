//! From an [`Aig`] to a safety [`Game`]: variable order, AND-gate diagrams, game fields.

use super::{Aig, AigOrder, Def, LatchReset, Literal};
use crate::bdd::{Budget, Engine, Exhausted, Var};
use crate::error::Result;
use crate::game::{Bit, BitRole, Control, Game, Guard, Latch, Signal};
use crate::model::View;
use std::collections::{HashMap, HashSet, VecDeque};

/// An input or a latch, by file index.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
enum Leaf {
    Input(u32),
    Latch(u32),
}

/// Inputs and latches in structural order (see the module documentation of `aiger`). With
/// `deep`, a latch's next-state function is searched as soon as the latch is reached.
fn structural_order(aig: &Aig, error: Literal, deep: bool) -> Vec<Leaf> {
    let mut seen: HashSet<u32> = HashSet::new();
    let mut order: Vec<Leaf> = Vec::new();
    let mut latch_queue: VecDeque<u32> = VecDeque::new();
    let dfs = |root: Literal,
               seen: &mut HashSet<u32>,
               order: &mut Vec<Leaf>,
               queue: &mut VecDeque<u32>| {
        let mut stack = vec![root / 2];
        while let Some(var) = stack.pop() {
            if var == 0 || !seen.insert(var) {
                continue;
            }
            match aig.def(var) {
                Some(Def::Input(i)) => order.push(Leaf::Input(i)),
                Some(Def::Latch(l)) => {
                    order.push(Leaf::Latch(l));
                    queue.push_back(l);
                    if deep {
                        if let Some(x) = aig.latches.get(l as usize) {
                            stack.push(x.next / 2);
                        }
                    }
                }
                Some(Def::And(k)) => {
                    if let Some(g) = aig.ands.get(k as usize) {
                        // Pushed second, popped first: the first fan-in is explored first.
                        stack.push(g.rhs1 / 2);
                        stack.push(g.rhs0 / 2);
                    }
                }
                None => {}
            }
        }
    };
    dfs(error, &mut seen, &mut order, &mut latch_queue);
    for c in &aig.constraints {
        dfs(c.lit, &mut seen, &mut order, &mut latch_queue);
    }
    while let Some(l) = latch_queue.pop_front() {
        if let Some(latch) = aig.latches.get(l as usize) {
            dfs(latch.next, &mut seen, &mut order, &mut latch_queue);
        }
    }
    for (i, x) in aig.inputs.iter().enumerate() {
        if !seen.contains(&(x.lit / 2)) {
            order.push(Leaf::Input(i as u32));
        }
    }
    for (l, x) in aig.latches.iter().enumerate() {
        if !seen.contains(&(x.lit / 2)) {
            order.push(Leaf::Latch(l as u32));
        }
    }
    order
}

/// The inputs and latches (as leaves) in the cone of `root`.
fn cone_leaves(aig: &Aig, root: Literal) -> Vec<Leaf> {
    let mut seen: HashSet<u32> = HashSet::new();
    let mut out = Vec::new();
    let mut stack = vec![root / 2];
    while let Some(var) = stack.pop() {
        if var == 0 || !seen.insert(var) {
            continue;
        }
        match aig.def(var) {
            Some(Def::Input(i)) => out.push(Leaf::Input(i)),
            Some(Def::Latch(l)) => out.push(Leaf::Latch(l)),
            Some(Def::And(k)) => {
                if let Some(g) = aig.ands.get(k as usize) {
                    stack.push(g.rhs1 / 2);
                    stack.push(g.rhs0 / 2);
                }
            }
            None => {}
        }
    }
    out
}

/// FORCE (Aloul, Markov, Sakallah 2003) on the leaves, started from `start`: every function
/// of the game (the error literal, each constraint, each latch's next-state function together
/// with the latch itself) is a hyperedge over the leaves it reads; each round moves every leaf
/// to the mean centre of gravity of its hyperedges and re-ranks. Keeps the order with the
/// smallest total hyperedge span seen in 24 rounds.
fn force_order(aig: &Aig, error: Literal, start: Vec<Leaf>) -> Vec<Leaf> {
    let index: HashMap<Leaf, usize> = start.iter().enumerate().map(|(i, l)| (*l, i)).collect();
    let mut edges: Vec<Vec<usize>> = Vec::new();
    let mut push = |leaves: Vec<Leaf>| {
        let e: Vec<usize> = leaves
            .iter()
            .filter_map(|l| index.get(l).copied())
            .collect();
        if e.len() > 1 {
            edges.push(e);
        }
    };
    push(cone_leaves(aig, error));
    for c in &aig.constraints {
        push(cone_leaves(aig, c.lit));
    }
    for (l, latch) in aig.latches.iter().enumerate() {
        let mut e = cone_leaves(aig, latch.next);
        e.push(Leaf::Latch(l as u32));
        push(e);
    }
    let n = start.len();
    let mut of_leaf: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, e) in edges.iter().enumerate() {
        for &i in e {
            if let Some(v) = of_leaf.get_mut(i) {
                v.push(k);
            }
        }
    }
    // pos[i]: the position of start[i] in the current order.
    let mut pos: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let span = |pos: &[f64]| -> f64 {
        edges
            .iter()
            .map(|e| {
                let (lo, hi) = e.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &i| {
                    (lo.min(pos[i]), hi.max(pos[i]))
                });
                hi - lo
            })
            .sum()
    };
    let mut best = (span(&pos), pos.clone());
    for _ in 0..24 {
        let cog: Vec<f64> = edges
            .iter()
            .map(|e| e.iter().map(|&i| pos[i]).sum::<f64>() / e.len() as f64)
            .collect();
        let target: Vec<f64> = (0..n)
            .map(|i| match of_leaf[i].len() {
                0 => pos[i],
                k => of_leaf[i].iter().map(|&e| cog[e]).sum::<f64>() / k as f64,
            })
            .collect();
        let mut rank: Vec<usize> = (0..n).collect();
        rank.sort_by(|&a, &b| {
            target[a]
                .total_cmp(&target[b])
                .then(pos[a].total_cmp(&pos[b]))
        });
        for (r, &i) in rank.iter().enumerate() {
            pos[i] = r as f64;
        }
        let s = span(&pos);
        if s < best.0 {
            best = (s, pos.clone());
        }
    }
    let mut order: Vec<(f64, Leaf)> = best.1.iter().copied().zip(start).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    order.into_iter().map(|(_, l)| l).collect()
}

fn file_order(aig: &Aig) -> Vec<Leaf> {
    (0..aig.inputs.len() as u32)
        .map(Leaf::Input)
        .chain((0..aig.latches.len() as u32).map(Leaf::Latch))
        .collect()
}

/// The AND gates in the cone of `roots`, in topological order (fan-ins first), each with the
/// number of references to it from gates of the cone and from the roots.
fn cone(aig: &Aig, roots: &[Literal]) -> (Vec<u32>, HashMap<u32, usize>) {
    let gate_of = |lit: Literal| match aig.def(lit / 2) {
        Some(Def::And(k)) => Some(k),
        _ => None,
    };
    let mut done: HashSet<u32> = HashSet::new();
    let mut topo = Vec::new();
    let mut refs: HashMap<u32, usize> = HashMap::new();
    for &r in roots {
        let Some(g0) = gate_of(r) else { continue };
        *refs.entry(g0).or_insert(0) += 1;
        if done.contains(&g0) {
            continue;
        }
        // Post-order: (gate, expanded?).
        let mut stack = vec![(g0, false)];
        while let Some((g, expanded)) = stack.pop() {
            if expanded {
                if done.insert(g) {
                    topo.push(g);
                }
                continue;
            }
            if done.contains(&g) {
                continue;
            }
            stack.push((g, true));
            if let Some(gate) = aig.ands.get(g as usize) {
                for lit in [gate.rhs1, gate.rhs0] {
                    if let Some(c) = gate_of(lit) {
                        if !done.contains(&c) {
                            stack.push((c, false));
                        }
                    }
                }
            }
        }
    }
    // Fan-in references, counted once per gate of the cone.
    for &g in &topo {
        if let Some(gate) = aig.ands.get(g as usize) {
            for lit in [gate.rhs0, gate.rhs1] {
                if let Some(c) = gate_of(lit) {
                    *refs.entry(c).or_insert(0) += 1;
                }
            }
        }
    }
    (topo, refs)
}

/// Total size of the diagrams a game is made of (next-state functions, safety, assumption).
fn game_size<E: Engine>(g: &Game<E>) -> usize {
    g.latches
        .iter()
        .map(|l| g.engine.node_count(&l.func))
        .chain(g.safe.iter().map(|s| g.engine.node_count(&s.bdd)))
        .sum::<usize>()
        + g.engine.node_count(&g.assume)
}

pub(super) fn game<E: Engine>(aig: &Aig, order: AigOrder, budget: Budget) -> Result<Game<E>> {
    let (error, _) = aig.error_literal()?;
    match order {
        AigOrder::Structural => build(aig, &structural_order(aig, error, false), budget),
        AigOrder::Deep => build(aig, &structural_order(aig, error, true), budget),
        AigOrder::File => build(aig, &file_order(aig), budget),
        AigOrder::Force => build(
            aig,
            &force_order(aig, error, structural_order(aig, error, false)),
            budget,
        ),
        AigOrder::Auto => auto(aig, error, budget),
    }
}

/// [`AigOrder::Auto`]: build the candidate orders under a node limit that grows by 4x, so
/// that the cost is close to that of the cheapest one; once one fits, each other must fit in
/// the first one's peak; keep the smallest game and rebuild it under the caller's budget.
/// Under a reordering engine ([`Engine::REORDERS`]) the limit does not grow: when no
/// candidate fits the first one, the structural order is built.
fn auto<E: Engine>(aig: &Aig, error: Literal, budget: Budget) -> Result<Game<E>> {
    use crate::error::Error;
    let structural = structural_order(aig, error, false);
    let candidates = [
        structural.clone(),
        structural_order(aig, error, true),
        force_order(aig, error, structural),
    ];
    let capped = |limit: usize| Budget {
        max_nodes: Some(budget.max_nodes.map_or(limit, |m| m.min(limit))),
        ..budget
    };
    let mut limit: usize = 1 << 16;
    loop {
        let probe = capped(limit);
        for (k, leaves) in candidates.iter().enumerate() {
            let first = match build::<E>(aig, leaves, probe) {
                Ok(g) => g,
                Err(Error::Exhausted(Exhausted::Nodes { .. })) => continue,
                Err(e) => return Err(e),
            };
            let mut best = (game_size(&first), first.engine.peak_nodes().max(1), leaves);
            let mut kept = Some(first);
            for (o, other) in candidates.iter().enumerate() {
                if o == k {
                    continue;
                }
                match build::<E>(aig, other, capped(best.1)) {
                    Ok(g) if game_size(&g) < best.0 => {
                        best = (game_size(&g), g.engine.peak_nodes().max(1), other);
                        kept = Some(g);
                    }
                    Ok(_) | Err(Error::Exhausted(Exhausted::Nodes { .. })) => {}
                    Err(e) => return Err(e),
                }
            }
            // Keep the winner when its engine can take the caller's node limit; rebuild
            // it under that limit otherwise.
            if let Some(mut g) = kept {
                if g.engine.set_max_nodes(budget.max_nodes) {
                    return Ok(g);
                }
            }
            return build(aig, best.2, budget);
        }
        // Under dynamic reordering the start order matters much less than the cost of
        // building candidates that do not fit a small limit: build the structural order
        // (docs/engines.md, "The sifting engine").
        if E::REORDERS {
            return build(aig, &candidates[0], budget);
        }
        match budget.max_nodes {
            Some(m) if m <= limit => return Err(Error::Exhausted(Exhausted::Nodes { limit: m })),
            _ => limit = limit.saturating_mul(4),
        }
    }
}

/// Build the game with inputs and latches placed in `leaves` order.
fn build<E: Engine>(aig: &Aig, leaves: &[Leaf], budget: Budget) -> Result<Game<E>> {
    let (error, error_name) = aig.error_literal()?;

    // Variables: one per input, two adjacent (cur, next) per latch.
    let mut input_var: Vec<Var> = vec![Var(0); aig.inputs.len()];
    let mut latch_var: Vec<(Var, Var)> = vec![(Var(0), Var(0)); aig.latches.len()];
    let mut bits: Vec<Bit> = Vec::new();
    for leaf in leaves {
        let v = Var(bits.len() as u32);
        match *leaf {
            Leaf::Input(i) => {
                let role = if aig.is_controllable(i as usize) {
                    BitRole::Control
                } else {
                    BitRole::Input
                };
                if let Some(slot) = input_var.get_mut(i as usize) {
                    *slot = v;
                }
                bits.push(Bit {
                    name: aig.input_name(i as usize),
                    role,
                });
            }
            Leaf::Latch(l) => {
                if let Some(slot) = latch_var.get_mut(l as usize) {
                    *slot = (v, Var(v.0 + 1));
                }
                let name = aig.latch_name(l as usize);
                let next_name = format!("{name}'");
                bits.push(Bit {
                    name,
                    role: BitRole::State,
                });
                bits.push(Bit {
                    name: next_name,
                    role: BitRole::Next,
                });
            }
        }
    }
    let num_vars = bits.len() as u32;
    let engine = E::new(num_vars, budget);
    if engine.num_vars() < num_vars {
        return Err(aig.header_error(
            1,
            format!(
                "the game needs {num_vars} BDD variables (inputs plus two per latch), more than \
                 the {} engine supports ({})",
                E::NAME,
                engine.num_vars()
            ),
            "too many variables",
        ));
    }

    // AND-gate diagrams in topological order, freed after their last use.
    let mut roots: Vec<Literal> = vec![error];
    roots.extend(aig.constraints.iter().map(|c| c.lit));
    roots.extend(aig.latches.iter().map(|l| l.next));
    let input_bdds: Vec<E::Bdd> = input_var.iter().map(|v| engine.var(*v)).collect();
    let latch_bdds: Vec<E::Bdd> = latch_var.iter().map(|v| engine.var(v.0)).collect();
    let mut root_bdds = bdds(aig, &engine, &input_bdds, &latch_bdds, &roots)?.into_iter();
    let mut next_root = || root_bdds.next().unwrap_or_else(|| engine.ff());
    let error_bdd = next_root();
    let constraint_bdds: Vec<E::Bdd> = aig.constraints.iter().map(|_| next_root()).collect();
    let mut latches = Vec::with_capacity(aig.latches.len());
    for l in 0..aig.latches.len() {
        let (cur, next) = latch_var.get(l).copied().unwrap_or((Var(0), Var(0)));
        latches.push(Latch {
            cur,
            next,
            func: next_root(),
        });
    }

    let assume = engine.and_all(&constraint_bdds)?;
    if let Some(v) = engine.support(&assume).into_iter().find(|v| {
        bits.get(v.index())
            .is_some_and(|b| b.role == BitRole::Control)
    }) {
        let name = bits.get(v.index()).map_or("?", |b| b.name.as_str());
        return Err(aig.header_error(
            7,
            format!(
                "the invariant constraints depend on the controllable input `{name}`; they are \
                 treated as environment assumptions and may only mention latches and \
                 uncontrollable inputs"
            ),
            "constraints",
        ));
    }

    let mut init_lits: Vec<(Var, bool)> = Vec::new();
    for (l, x) in aig.latches.iter().enumerate() {
        let cur = latch_var.get(l).map_or(Var(0), |v| v.0);
        match x.reset {
            LatchReset::Zero => init_lits.push((cur, false)),
            LatchReset::One => init_lits.push((cur, true)),
            LatchReset::Uninitialized => {}
        }
    }
    let init = engine.cube(&init_lits)?;

    let mut inputs = Vec::new();
    let mut controls = Vec::new();
    let mut signals = Vec::new();
    for (i, v) in input_var.iter().enumerate() {
        let role = if aig.is_controllable(i) {
            controls.push(Control {
                var: *v,
                prefer: false,
            });
            BitRole::Control
        } else {
            inputs.push(*v);
            BitRole::Input
        };
        signals.push(bool_signal(aig.input_name(i), role, *v));
    }
    for (l, v) in latch_var.iter().enumerate() {
        signals.push(bool_signal(aig.latch_name(l), BitRole::State, v.0));
    }

    let name = std::path::Path::new(aig.name())
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| aig.name().to_string());
    let safe = vec![Guard {
        label: format!("AIGER error output {error_name} stays 0"),
        span: None,
        bdd: engine.not(&error_bdd),
    }];
    Ok(Game {
        engine,
        name,
        bits,
        latches,
        inputs,
        controls,
        signals,
        init,
        assume,
        safe,
        objectives: Vec::new(),
    })
}

/// The diagrams of `roots`, given the diagram of every input (`inputs`, file order) and
/// latch (`latches`, file order); an input or latch without one reads as the constant false.
/// Only the AND gates in the cone of the roots are built, in topological order, and each is
/// dropped after its last use.
pub(super) fn bdds<E: Engine>(
    aig: &Aig,
    engine: &E,
    inputs: &[E::Bdd],
    latches: &[E::Bdd],
    roots: &[Literal],
) -> std::result::Result<Vec<E::Bdd>, Exhausted> {
    let (topo, mut refs) = cone(aig, roots);
    let mut gates: HashMap<u32, E::Bdd> = HashMap::new();
    let lit_bdd = |gates: &HashMap<u32, E::Bdd>, lit: Literal| -> E::Bdd {
        let var = lit / 2;
        let pos = match aig.def(var) {
            Some(Def::Input(i)) => inputs.get(i as usize).cloned(),
            Some(Def::Latch(l)) => latches.get(l as usize).cloned(),
            Some(Def::And(k)) => gates.get(&k).cloned(),
            None => None,
        }
        .unwrap_or_else(|| engine.ff());
        if lit % 2 == 1 {
            engine.not(&pos)
        } else {
            pos
        }
    };
    for &g in &topo {
        let Some(gate) = aig.ands.get(g as usize) else {
            continue;
        };
        let a = lit_bdd(&gates, gate.rhs0);
        let b = lit_bdd(&gates, gate.rhs1);
        let r = engine.and(&a, &b)?;
        gates.insert(g, r);
        for lit in [gate.rhs0, gate.rhs1] {
            if let Some(Def::And(c)) = aig.def(lit / 2) {
                if let Some(n) = refs.get_mut(&c) {
                    *n = n.saturating_sub(1);
                    if *n == 0 {
                        gates.remove(&c);
                    }
                }
            }
        }
    }
    Ok(roots.iter().map(|&r| lit_bdd(&gates, r)).collect())
}

fn bool_signal(name: String, role: BitRole, var: Var) -> Signal {
    Signal {
        name,
        role,
        bits: vec![var],
        offset: 0,
        max: 1,
        view: View::Bool,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{aiger_game_with, parse_aiger, AigOrder};
    use crate::bdd::{Biodivine, Budget, Engine, Sifting};

    /// `auto` compares the candidates when they are small, under either kind of engine: the
    /// reordering engine keeps the same one as the static engine, and it is a candidate.
    #[test]
    fn auto_compares_small_candidates() {
        // Error = l0 & i1; l0's next = i0 (the example of `deep_order_searches_latches_at_once`).
        let src = "aag 4 2 1 1 1\n2\n4\n6 2\n8\n8 6 4\n";
        let aig = parse_aiger("d.aag", src.as_bytes()).unwrap();
        let names = |g: &[crate::game::Bit]| g.iter().map(|b| b.name.clone()).collect::<Vec<_>>();
        let unlimited = Budget::unlimited();
        let auto_s = aiger_game_with::<Sifting>(&aig, AigOrder::Auto, unlimited).unwrap();
        let auto_b = aiger_game_with::<Biodivine>(&aig, AigOrder::Auto, unlimited).unwrap();
        assert_eq!(names(&auto_s.bits), names(&auto_b.bits));
        let candidates: Vec<Vec<String>> = [AigOrder::Structural, AigOrder::Deep, AigOrder::Force]
            .into_iter()
            .map(|o| names(&aiger_game_with::<Sifting>(&aig, o, unlimited).unwrap().bits))
            .collect();
        assert!(candidates.contains(&names(&auto_s.bits)));
        // The kept candidate (sifting) and the rebuilt one (biodivine) both run under the
        // caller's budget, not the probe's node limit.
        assert_eq!(auto_s.engine.budget().max_nodes, None);
        assert_eq!(auto_b.engine.budget().max_nodes, None);
        let capped = Budget {
            max_nodes: Some(1 << 20),
            ..unlimited
        };
        let auto_c = aiger_game_with::<Sifting>(&aig, AigOrder::Auto, capped).unwrap();
        assert_eq!(auto_c.engine.budget().max_nodes, Some(1 << 20));
    }
}

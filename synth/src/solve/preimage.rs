//! The controllable pre-image with a conjunctively partitioned transition relation and early
//! quantification: `∃C ∃X'. K(X,U,C) ∧ Y(X') ∧ ⋀ᵢ (x'ᵢ ↔ fᵢ(X,U,C))`, conjoining one part at a
//! time and quantifying every next-state or controllable variable as soon as no remaining
//! part mentions it. It never builds the monolithic substituted set `Y(f(X,U,C))`, which on
//! hard games is 100 times larger than `Y`.

use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::game::Game;
use std::collections::BTreeSet;

/// One part of the relation with its support.
struct Part<E: Engine> {
    bdd: E::Bdd,
    support: BTreeSet<Var>,
}

/// The latch parts `x'ᵢ ↔ fᵢ`, built once per synthesis run.
pub(crate) struct Relation<E: Engine> {
    /// Part per latch, indexed like `Game::latches`.
    parts: Vec<Part<E>>,
}

impl<E: Engine> Relation<E> {
    /// Build the parts of a game's transition relation. Built even when only the substituted
    /// pre-image runs: on the sifting engine the live parts `x'ᵢ ↔ fᵢ` keep each next-state
    /// bit near its current bit and its function's support, which the renaming
    /// `Y(X) → Y(X')` of every pull-back needs (built on first use instead,
    /// `moving_obstacle_24x24_8glitches` peaked at 0.84 M nodes by iteration 11 against
    /// 0.13 M: docs/engines.md, "The sifting engine").
    pub(crate) fn new(g: &Game<E>) -> Result<Self, Exhausted> {
        let e = &g.engine;
        let parts = g
            .latches
            .iter()
            .map(|l| {
                let bdd = e.iff(&e.var(l.next), &l.func)?;
                let support = e.support(&bdd).into_iter().collect();
                Ok(Part { bdd, support })
            })
            .collect::<Result<Vec<_>, Exhausted>>()?;
        Ok(Relation { parts })
    }

    /// Number of parts.
    pub(crate) fn len(&self) -> usize {
        self.parts.len()
    }

    /// Nodes of all parts (each counted alone).
    pub(crate) fn nodes(&self, e: &E) -> usize {
        self.parts.iter().map(|p| e.node_count(&p.bdd)).sum()
    }

    /// `∃C ∃X'. k ∧ y(X') ∧ relation`, for `y` over current-state variables.
    pub(crate) fn exists_moves(
        &self,
        g: &Game<E>,
        k: &E::Bdd,
        y: &E::Bdd,
        controls: &[Var],
    ) -> Result<E::Bdd, Exhausted> {
        self.exists_moves_at(g, k, y, controls, &[])
    }

    /// [`Relation::exists_moves`] cofactored by `at` (e.g. one full state): every part and
    /// `k` are cofactored before the product, which is the cofactor of the product, and far
    /// cheaper when `at` fixes the current state (counter-trace steps).
    pub(crate) fn exists_moves_at(
        &self,
        g: &Game<E>,
        k: &E::Bdd,
        y: &E::Bdd,
        controls: &[Var],
        at: &[(Var, bool)],
    ) -> Result<E::Bdd, Exhausted> {
        let e = &g.engine;
        let y_next = g.to_next(y)?;
        let ysup: BTreeSet<Var> = e.support(&y_next).into_iter().collect();
        let part = |bdd: &E::Bdd, support: Option<&BTreeSet<Var>>| -> Part<E> {
            if at.is_empty() {
                if let Some(support) = support {
                    return Part {
                        bdd: bdd.clone(),
                        support: support.clone(),
                    };
                }
            }
            let bdd = e.restrict(bdd, at);
            let support = e.support(&bdd).into_iter().collect();
            Part { bdd, support }
        };
        // Only latches whose next variable occurs in Y matter: for the others,
        // ∃x'. (x' ↔ f) is true.
        let mut items: Vec<Part<E>> = g
            .latches
            .iter()
            .zip(&self.parts)
            .filter(|(l, _)| ysup.contains(&l.next))
            .map(|(_, p)| part(&p.bdd, Some(&p.support)))
            .collect();
        items.push(part(k, None));
        let mut quantify: BTreeSet<Var> = g
            .latches
            .iter()
            .map(|l| l.next)
            .filter(|v| ysup.contains(v))
            .collect();
        quantify.extend(controls.iter().copied());

        product(e, y_next, ysup, items, quantify)
    }

    /// The image `∃X ∃U ∃C. from(X) ∧ guard ∧ relation`, renamed back to current-state
    /// variables: the successors of `from` under every move that `guard` (over X, U, C)
    /// allows.
    pub(crate) fn image(
        &self,
        g: &Game<E>,
        from: &E::Bdd,
        guard: &E::Bdd,
    ) -> Result<E::Bdd, Exhausted> {
        let e = &g.engine;
        let sup: BTreeSet<Var> = e.support(from).into_iter().collect();
        let mut items: Vec<Part<E>> = self
            .parts
            .iter()
            .map(|p| Part {
                bdd: p.bdd.clone(),
                support: p.support.clone(),
            })
            .collect();
        items.push(Part {
            bdd: guard.clone(),
            support: e.support(guard).into_iter().collect(),
        });
        let mut quantify: BTreeSet<Var> = g.latches.iter().map(|l| l.cur).collect();
        quantify.extend(g.inputs.iter().copied());
        quantify.extend(g.control_vars());
        let next = product(e, from.clone(), sup, items, quantify)?;
        g.to_cur(&next)
    }
}

/// `∃quantify. acc ∧ ⋀ items`, conjoining one item at a time (greedy: the item that lets
/// the most variables go, introducing the fewest) and quantifying each variable as soon as
/// no remaining item mentions it. `acc_sup` is (a superset of) `acc`'s support.
fn product<E: Engine>(
    e: &E,
    mut acc: E::Bdd,
    mut acc_sup: BTreeSet<Var>,
    mut items: Vec<Part<E>>,
    mut quantify: BTreeSet<Var>,
) -> Result<E::Bdd, Exhausted> {
    while !items.is_empty() {
        e.budget().check_time()?;
        let mut best: Option<(i64, usize, Vec<Var>)> = None;
        for (j, item) in items.iter().enumerate() {
            let dead: Vec<Var> = quantify
                .iter()
                .filter(|v| acc_sup.contains(v) || item.support.contains(v))
                .filter(|v| {
                    items
                        .iter()
                        .enumerate()
                        .all(|(o, other)| o == j || !other.support.contains(v))
                })
                .copied()
                .collect();
            let fresh = item.support.difference(&acc_sup).count() as i64;
            let score = 2 * dead.len() as i64 - fresh;
            if best.as_ref().is_none_or(|(s, _, _)| score > *s) {
                best = Some((score, j, dead));
            }
        }
        let Some((_, j, dead)) = best else { break };
        let item = items.swap_remove(j);
        acc = e.apply_exists(Op::And, &acc, &item.bdd, &dead)?;
        // The support of the product is within both supports minus the quantified
        // variables; the superset is enough for scheduling and saves a walk over the
        // accumulated diagram after every product (measured: 15 % of the time on oxidd).
        acc_sup.extend(item.support.iter().copied());
        for v in &dead {
            quantify.remove(v);
            acc_sup.remove(v);
        }
    }
    let rest: Vec<Var> = quantify
        .into_iter()
        .filter(|v| acc_sup.contains(v))
        .collect();
    e.exists(&acc, &rest)
}

/// `(∃C. k ∧ Y(f(X,U,C)))` cofactored by `at` (e.g. one full state, for counter-trace
/// steps), by the substituted method without the whole pre-image: the next-state functions
/// and `k` are cofactored first (in one state they depend on the inputs only), then `y` is
/// composed with them. Exact for any `at`: fixed controllables are ignored (they are
/// quantified), and a fixed variable that `y` keeps is fixed after the compose.
pub(crate) fn substituted_moves_at<E: Engine>(
    g: &Game<E>,
    k: &E::Bdd,
    y: &E::Bdd,
    controls: &[Var],
    at: &[(Var, bool)],
) -> Result<E::Bdd, Exhausted> {
    let e = &g.engine;
    let at: Vec<(Var, bool)> = at
        .iter()
        .copied()
        .filter(|(v, _)| !controls.contains(v))
        .collect();
    // Simultaneous substitution, so no renaming to next-state variables is needed.
    let map: Vec<(Var, E::Bdd)> = g
        .latches
        .iter()
        .map(|l| (l.cur, e.restrict(&l.func, &at)))
        .collect();
    let pulled = e.restrict(&e.compose(y, &map)?, &at);
    e.apply_exists(Op::And, &e.restrict(k, &at), &pulled, controls)
}

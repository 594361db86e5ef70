//! Triangulation: from the permissive relation `K(X, U, C)` to one deterministic function
//! per controllable bit, `c_i = f_i(X, U, c_<i)`, honouring the declared order and the
//! preferred values (docs/semantics.md, "Triangulation"), or, with
//! [`Extraction::Minimal`], the smallest functions the care sets allow, or, with
//! [`Extraction::Auto`], the first unless it is larger than [`MINIMIZE_ABOVE`] nodes.

use super::care::restrict_care;
use super::lookahead::lookahead;
use super::{Controller, Solution};
use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::error::Error;
use crate::game::{Control, Game};

/// How [`triangulate_with`] picks each controllable bit where the permissive controller
/// leaves a choice.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum Extraction {
    /// The documented rule: the preferred value whenever it still leaves an allowed
    /// completion, and the preferred value outside the winning region (total, predictable).
    #[default]
    Preferred,
    /// Care-set minimization: a bit is forced only where exactly one value leaves an allowed
    /// completion; everywhere else (both allowed, losing states, inadmissible inputs) it is a
    /// don't-care, and the function is the generalized cofactor (`restrict`) of the forced
    /// region. Ignores preferred values; gives the smallest circuits (SYNTCOMP's metric).
    /// On a game with winning sinks, "forced" is taken on a narrower relation that leaves
    /// every move free where the permissive controller does ([`crate::Solution`], docs/engines.md,
    /// "Winning sinks"): still only allowed choices.
    Minimal,
    /// [`Extraction::Preferred`], unless that controller has more than [`MINIMIZE_ABOVE`]
    /// shared BDD nodes ([`Controller::shared_node_count`]); then [`Extraction::Minimal`].
    /// The rule of `dcs sim` and of the cosimulation harness (collab3's mission manager:
    /// 207,894 preferred nodes, 38,267 minimized).
    Auto,
    /// Preferred values on the permissive controller projected onto the predicted state
    /// ([`crate::lookahead`]): every bit is a function of the next values of the state bits
    /// that are not latches and of the latches (`kq := k`), the form a block-RAM table
    /// needs. Fails ([`crate::LookaheadError`]) on a game without that structure.
    Lookahead,
}

/// [`Extraction::Auto`] minimizes controllers whose preferred extraction has more shared
/// BDD nodes than this.
pub const MINIMIZE_ABOVE: usize = 50_000;

/// Turn the permissive controller into one deterministic function per controllable bit,
/// following the preferred values ([`Extraction::Preferred`]).
pub fn triangulate<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
) -> Result<Controller<E>, Exhausted> {
    triangulate_rule(game, sol, false)
}

/// Turn the permissive controller into one deterministic function per controllable bit,
/// choosing free bits as `how` says. Every way makes only choices the permissive controller
/// allows. Only [`Extraction::Lookahead`] can fail on a solvable game (a resource limit
/// aside): [`crate::LookaheadError`] inside [`Error::Lookahead`].
pub fn triangulate_with<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
    how: Extraction,
) -> Result<Controller<E>, Error> {
    match how {
        Extraction::Lookahead => Ok(lookahead(game, sol)?.controller),
        Extraction::Auto => Ok(triangulate_auto(game, sol, MINIMIZE_ABOVE)?),
        Extraction::Preferred => Ok(triangulate_rule(game, sol, false)?),
        Extraction::Minimal => Ok(triangulate_rule(game, sol, true)?),
    }
}

/// [`Extraction::Preferred`] or, when `minimal`, [`Extraction::Minimal`].
fn triangulate_rule<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
    minimal: bool,
) -> Result<Controller<E>, Exhausted> {
    let e = &game.engine;
    // A decomposed solution: each component's bits from its own permissive controller, so
    // every function reads only its component's bits (unless K was restricted since).
    if let Some(parts) = sol.current_parts() {
        let mut funcs = Vec::with_capacity(game.controls.len());
        for (cs, k) in parts {
            funcs.extend(extract(e, cs, k, minimal, None)?);
        }
        // Back into the game's triangulation order.
        let pos = |v: Var| game.controls.iter().position(|c| c.var == v);
        funcs.sort_by_key(|(v, _)| pos(*v));
        return Ok(Controller { funcs });
    }
    // Minimal extraction leaves every unforced bit free, so with winning sinks it may work
    // on a narrower relation that has the same choices where they matter (docs/engines.md,
    // "Winning sinks"); the preferred-value rule needs the permissive controller itself.
    let (moves, region) = match sol.narrow_moves(e).filter(|_| minimal) {
        Some((m, guard)) => (m, Some((&sol.winning, guard))),
        None => (sol.permissive(e)?, None),
    };
    Ok(Controller {
        funcs: extract(e, &game.controls, moves, minimal, region)?,
    })
}

/// [`Extraction::Auto`] with the threshold `above` (tests use others than
/// [`MINIMIZE_ABOVE`]).
pub(crate) fn triangulate_auto<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
    above: usize,
) -> Result<Controller<E>, Exhausted> {
    let preferred = triangulate_rule(game, sol, false)?;
    if preferred.shared_node_count(&game.engine) <= above {
        return Ok(preferred);
    }
    drop(preferred);
    triangulate_rule(game, sol, true)
}

/// One function per bit of `cs` (in order) from the permissive relation `k`: care-set
/// minimized when `minimal`, else by the preferred values.
pub(crate) fn extract<E: Engine>(
    e: &E,
    cs: &[Control],
    k: &E::Bdd,
    minimal: bool,
    region: Option<(&E::Bdd, &E::Bdd)>,
) -> Result<Vec<(Var, E::Bdd)>, Exhausted> {
    // proj[i] = ∃c_{>i}. K, for i = n-1 down to 0.
    let mut proj: Vec<E::Bdd> = vec![e.ff(); cs.len()];
    let mut acc = k.clone();
    for i in (0..cs.len()).rev() {
        proj[i] = acc.clone();
        acc = e.exists(&acc, &[cs[i].var])?;
    }
    let mut funcs = Vec::with_capacity(cs.len());
    for (i, c) in cs.iter().enumerate() {
        let g1 = e.restrict(&proj[i], &[(c.var, true)]);
        let g0 = e.restrict(&proj[i], &[(c.var, false)]);
        let f = if minimal {
            // Forced to 1 on g1 ∧ ¬g0, to 0 on g0 ∧ ¬g1; free elsewhere.
            let forced = e.apply(Op::Xor, &g1, &g0)?;
            let f = restrict_care(e, &g1, &forced)?;
            // A narrow relation forces bits where every move is allowed too (outside the
            // winning region, or where a sink is set): free them (each restrict keeps the
            // function on its care set, so the last one agrees with `g1` on all three).
            match region {
                Some((w, guard)) => restrict_care(e, &restrict_care(e, &f, guard)?, w)?,
                None => f,
            }
        } else if c.prefer {
            e.apply(Op::Or, &g1, &e.not(&g0))?
        } else {
            e.apply(Op::AndNot, &g1, &g0)?
        };
        e.budget().check_time()?;
        funcs.push((c.var, f));
    }
    Ok(funcs)
}

impl<E: Engine> Controller<E> {
    /// Evaluate the controller for one tick: reads state and input bits of `assignment` and
    /// writes the controllable bits into it, in order. This is the software step function,
    /// the reference for every generated implementation.
    pub fn apply(&self, engine: &E, assignment: &mut [bool]) {
        for (v, f) in &self.funcs {
            assignment[v.index()] = engine.eval(f, assignment);
        }
    }

    /// Total number of BDD nodes over all output functions (not shared).
    pub fn node_count(&self, engine: &E) -> usize {
        self.funcs.iter().map(|(_, f)| engine.node_count(f)).sum()
    }

    /// Number of BDD nodes of all output functions together, shared nodes counted once
    /// (the nodes of the software evaluator's DAG, `CompiledController::node_count`).
    pub fn shared_node_count(&self, engine: &E) -> usize {
        let roots: Vec<E::Bdd> = self.funcs.iter().map(|(_, f)| f.clone()).collect();
        engine.to_dag(&roots).nodes.len()
    }
}

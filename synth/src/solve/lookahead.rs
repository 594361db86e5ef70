//! Lookahead extraction ([`super::Extraction::Lookahead`]): a controller that reads only the
//! *predicted* state, for models whose controls act through latches.
//!
//! In a model such as the generated `uav_altitude` the command `k` only sets a latch
//! (`kq := k`) and every other state variable's next value is a function of the state and
//! the inputs alone (`p' = p + 2v + kq + ep`). The next state is then `(N', c)` with
//! `N' = T_N(X, U)` known before the controller chooses, and a controller may be a function
//! `c = g(N', L)` of the predicted values `N'` and the latches `L` (docs/semantics.md,
//! "Lookahead extraction"). Such a controller can be a table addressed by `N'` (a block RAM
//! whose registered read is the latch itself, docs/hdlgen.md, "What limits Fmax").
//!
//! The relation it is taken from is the permissive controller `K` projected universally:
//! `G(N', L, C) = ∀(X_N, U). D ∧ (N' = T_N) → K`, where `D = ∃C. K` (the winning states
//! with admissible inputs). A move in `G` is allowed from every state and input that predict
//! the same `N'` with the same latches, so `G ⊆ K` on `D`. On the models of this project an
//! attractive objective's rank constraint does not break it: two states with the same
//! prediction have the same successors, and the lowest-ranked one is allowed from both.
//! Where `G` leaves no move for some reachable prediction, the extraction fails with that
//! prediction as its witness.

use super::triangulate::extract;
use super::{Controller, Solution};
use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::game::{BitRole, Control, Game};

/// Why a game has no lookahead controller.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum LookaheadError {
    /// A resource limit stopped the computation.
    #[error(transparent)]
    Exhausted(#[from] Exhausted),
    /// A controllable bit is not copied into any latch (`l := c`).
    #[error("lookahead extraction: controllable bit `{control}` is not latched (no state bit has `{control}` as its next value)")]
    #[diagnostic(help(
        "the lookahead form needs every control to act through a latch, as `kq := k`"
    ))]
    NotLatched {
        /// The control bit's name.
        control: String,
    },
    /// A state bit that is not a latch reads a controllable bit in its next value.
    #[error(
        "lookahead extraction: the next value of `{latch}` reads controllable bit `{control}`"
    )]
    #[diagnostic(help(
        "only latches (`l := c`) may read controls; every other next value must follow from the state and inputs"
    ))]
    ReadsControl {
        /// The state bit's name.
        latch: String,
        /// The control bit it reads.
        control: String,
    },
    /// Some prediction leaves no move that every state predicting it allows.
    #[error("lookahead extraction: no move is allowed from every state predicting {prediction}")]
    #[diagnostic(help(
        "the winning states that share this prediction allow different moves; use another --extraction"
    ))]
    NoCommonMove {
        /// The prediction, as `name = value` pairs (predicted values of the non-latch
        /// variables, current values of the latches).
        prediction: String,
    },
}

/// A lookahead controller and the table form it factors through.
#[derive(Debug)]
pub struct Lookahead<E: Engine> {
    /// The controller over state and input bits: `c_i = g_i(T_N(X, U), L, c_<i)`.
    pub controller: Controller<E>,
    /// The latches: (state bit, the controllable bit it copies).
    pub latched: Vec<(Var, Var)>,
    /// The predicted bits: (state bit, its next-state variable), for every other state bit.
    pub predicted: Vec<(Var, Var)>,
    /// The table form: one function per controllable bit, in triangulation order, over the
    /// predicted bits' next-state variables, the latches' current-state variables and the
    /// earlier controllable bits.
    pub table: Vec<(Var, E::Bdd)>,
}

/// The controls of one component and their permissive controller.
type Piece<E> = (Vec<Control>, <E as Engine>::Bdd);

/// Extract the lookahead controller of a realizable game (module docs): preferred values
/// wherever the projected relation leaves a choice.
pub fn lookahead<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
) -> Result<Lookahead<E>, LookaheadError> {
    let e = &game.engine;
    let controls = game.control_vars();
    // Latches copy a control; every other next value reads none.
    let mut latched = Vec::new();
    let mut predicted = Vec::new();
    for l in &game.latches {
        if let Some(&c) = controls.iter().find(|&&c| l.func == e.var(c)) {
            latched.push((l.cur, c));
            continue;
        }
        let support = e.support(&l.func);
        if let Some(&c) = support.iter().find(|v| controls.contains(v)) {
            return Err(LookaheadError::ReadsControl {
                latch: game.bit_name(l.cur).to_string(),
                control: game.bit_name(c).to_string(),
            });
        }
        predicted.push((l.cur, l.next));
    }
    if let Some(&c) = controls
        .iter()
        .find(|c| !latched.iter().any(|(_, lc)| lc == *c))
    {
        return Err(LookaheadError::NotLatched {
            control: game.bit_name(c).to_string(),
        });
    }
    // A decomposed solution: each component on its own permissive controller, so that a
    // function reads only its component's predictions (as `triangulate_with` does).
    // A component reads the predictions of the state bits its relation reads; the whole game
    // reads every prediction.
    let (pieces, whole): (Vec<Piece<E>>, bool) = match sol.current_parts() {
        Some(parts) => (parts.to_vec(), false),
        None => (
            vec![(game.controls.clone(), sol.permissive(e)?.clone())],
            true,
        ),
    };
    let mut table = Vec::with_capacity(controls.len());
    for (cs, k) in &pieces {
        table.extend(project(game, cs, k, &latched, &predicted, whole)?);
    }
    let pos = |v: Var| controls.iter().position(|&c| c == v);
    table.sort_by_key(|(v, _)| pos(*v));
    // Back over (X, U): c_i = g_i(T_N(X, U), L, c_<i).
    let subst: Vec<(Var, E::Bdd)> = game
        .latches
        .iter()
        .filter(|l| predicted.iter().any(|(cur, _)| *cur == l.cur))
        .map(|l| (l.next, l.func.clone()))
        .collect();
    let funcs = table
        .iter()
        .map(|(v, f)| Ok((*v, e.compose(f, &subst)?)))
        .collect::<Result<Vec<_>, Exhausted>>()?;
    Ok(Lookahead {
        controller: Controller { funcs },
        latched,
        predicted,
        table,
    })
}

/// The table functions of the controls `cs` from their permissive controller `k`: the
/// universal projection onto the latches and the predictions of every predicted bit (when
/// `whole`) or of the state bits `k` reads (a component of a decomposed game).
fn project<E: Engine>(
    game: &Game<E>,
    cs: &[Control],
    k: &E::Bdd,
    latched: &[(Var, Var)],
    predicted: &[(Var, Var)],
    whole: bool,
) -> Result<Vec<(Var, E::Bdd)>, LookaheadError> {
    let e = &game.engine;
    let controls: Vec<Var> = cs.iter().map(|c| c.var).collect();
    let read = e.support(k);
    let d = e.exists(k, &controls)?;
    // N' = T_N(X, U) for the predicted bits the table reads.
    let eqs = game
        .latches
        .iter()
        .filter(|l| {
            (whole || read.contains(&l.cur)) && predicted.iter().any(|(cur, _)| *cur == l.cur)
        })
        .map(|l| e.iff(&e.var(l.next), &l.func))
        .collect::<Result<Vec<_>, _>>()?;
    let eq = e.and_all(&eqs)?;
    let bad_moves = e.apply(Op::AndNot, &d, k)?;
    // Quantified away: every current-state bit but the latches, and the inputs.
    let mut hidden = e.support(&eq);
    hidden.extend(e.support(&bad_moves));
    hidden.sort_by_key(|v| v.index());
    hidden.dedup();
    let is_state = |v: &Var| game.latches.iter().any(|l| l.cur == *v);
    hidden.retain(|v| {
        (is_state(v) && !latched.iter().any(|(l, _)| l == v)) || game.inputs.contains(v)
    });
    let dom = e.apply_exists(Op::And, &d, &eq, &hidden)?;
    let bad = e.apply_exists(Op::And, &bad_moves, &eq, &hidden)?;
    let g = e.apply(Op::AndNot, &dom, &bad)?;
    // Every prediction some winning state makes must keep a move.
    let stuck = e.apply(Op::AndNot, &dom, &e.exists(&g, &controls)?)?;
    if let Some(cube) = e.pick_cube(&stuck) {
        return Err(LookaheadError::NoCommonMove {
            prediction: describe(game, &cube, predicted),
        });
    }
    e.budget().check_time()?;
    Ok(extract(e, cs, &g, false, None)?)
}

/// `name = value` for every state variable at a cube over the predicted bits' next-state
/// variables and the latches (unset bits read 0).
fn describe<E: Engine>(game: &Game<E>, cube: &[(Var, bool)], predicted: &[(Var, Var)]) -> String {
    let mut a = vec![false; game.engine.num_vars() as usize];
    for &(v, b) in cube {
        a[v.index()] = b;
    }
    // Show predicted bits at their current-state positions.
    for &(cur, next) in predicted {
        a[cur.index()] = a[next.index()];
    }
    game.signals
        .iter()
        .filter(|s| s.role == BitRole::State)
        .map(|s| {
            let next = s.bits.iter().any(|b| predicted.iter().any(|(c, _)| c == b));
            let prime = if next { "'" } else { "" };
            format!("{}{prime} = {}", s.name, s.show(s.decode(&a)))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

//! Confining a controller to the states its closed loop reaches (docs/semantics.md,
//! "Controller care set"): every function is replaced by its generalized cofactor on the
//! reachable states, so it keeps its value on every tick a run from an initial state can
//! see and is free (smaller) elsewhere.

use super::care::restrict_care;
use super::verify::ClosedLoop;
use super::Controller;
use crate::bdd::{Engine, Exhausted};
use crate::game::Game;

/// Where a controller's functions must follow the triangulation rule.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum ControllerCare {
    /// On every state and input: the rule of [`super::Extraction`] everywhere (the
    /// documented total controller).
    #[default]
    Total,
    /// On the states reachable from the initial winning states under the controller itself,
    /// for admissible inputs; elsewhere the functions are don't-cares
    /// ([`confine_to_reachable`]). Every run from an initial state is the same tick by tick.
    Reachable,
}

impl ControllerCare {
    /// `ctl` as this care set asks: as it is ([`ControllerCare::Total`]), or confined to
    /// its closed loop's reachable states ([`confine_to_reachable`], from `init ∧ winning`).
    pub fn apply<E: Engine>(
        self,
        game: &Game<E>,
        ctl: Controller<E>,
        winning: &E::Bdd,
    ) -> Result<Controller<E>, Exhausted> {
        match self {
            ControllerCare::Total => Ok(ctl),
            ControllerCare::Reachable => Ok(confine_to_reachable(game, &ctl, winning)?.0),
        }
    }
}

/// What [`confine_to_reachable`] found and did.
#[derive(Clone, Debug, PartialEq)]
pub struct Confinement {
    /// States reachable from the initial winning states in the closed loop.
    pub reachable_states: f64,
    /// Image steps until the reachable set was complete.
    pub iterations: usize,
    /// BDD nodes of the controller functions before (summed, not shared).
    pub nodes_before: usize,
    /// BDD nodes after.
    pub nodes_after: usize,
}

/// Confine `ctl` to the closed loop's reachable states: compute the states reachable from
/// `init ∧ winning` under `ctl` and admissible inputs, then replace each function `f_i` by
/// `restrict(f_i, R ∧ assume ∧ ⋀_{j<i} (c_j ↔ f_j))`, which agrees with `f_i` wherever a
/// run from an initial state can evaluate it. The closed loop therefore has the same
/// reachable states and the same choices on them; outside, the result may choose anything
/// (also moves the permissive controller forbids), which no run from an initial state sees.
///
/// ```
/// use synth::{confine_to_reachable, parse_model, synthesize, triangulate, verify, Biodivine,
///     Budget, SynthOptions};
/// // Starting at 0 and counting up to 3, `x` never exceeds 3: above, the choice is free.
/// let src = "!state x : int[0..7]; !controllable up : bool = true;
///            !transition x := if up and x < 7 then x + 1 else x;
///            !initial x = 0; !invariant x <= 3;";
/// let model = parse_model("count.ctrln", src).unwrap();
/// let game = synth::encode::<Biodivine>(&model, Budget::unlimited()).unwrap();
/// let sol = synthesize(&game, &SynthOptions::default()).unwrap();
/// let ctl = triangulate(&game, &sol).unwrap();
/// let (small, how) = confine_to_reachable(&game, &ctl, &sol.winning).unwrap();
/// assert_eq!(how.reachable_states, 4.0);
/// assert!(how.nodes_after <= how.nodes_before);
/// assert!(verify(&game, &small).unwrap().checks.iter().all(|c| c.ok));
/// ```
pub fn confine_to_reachable<E: Engine>(
    game: &Game<E>,
    ctl: &Controller<E>,
    winning: &E::Bdd,
) -> Result<(Controller<E>, Confinement), Exhausted> {
    let e = &game.engine;
    let start = e.and(&game.init, winning)?;
    let (reach, iterations) = ClosedLoop::new(game, ctl)?.reachable(&start)?;
    let mut care = e.and(&reach, &game.assume)?;
    let mut funcs = Vec::with_capacity(ctl.funcs.len());
    for (v, f) in &ctl.funcs {
        funcs.push((*v, restrict_care(e, f, &care)?));
        // Later bits read this one: on the care set it has its original value.
        care = e.and(&care, &e.iff(&e.var(*v), f)?)?;
        e.budget().check_time()?;
    }
    let confined = Controller { funcs };
    let how = Confinement {
        reachable_states: game.count_states(&reach),
        iterations,
        nodes_before: ctl.node_count(e),
        nodes_after: confined.node_count(e),
    };
    Ok((confined, how))
}

/// The states the closed loop of `ctl` reaches from `start` (over current-state bits) under
/// admissible inputs: the set [`confine_to_reachable`] confines to, for lowerings that fill
/// tables only where a run can look (`hdlgen --verilog-lowering table`).
pub fn closed_loop_reachable<E: Engine>(
    game: &Game<E>,
    ctl: &Controller<E>,
    start: &E::Bdd,
) -> Result<E::Bdd, Exhausted> {
    Ok(ClosedLoop::new(game, ctl)?.reachable(start)?.0)
}

//! Synthesis algorithms: safety (greatest fixpoint of the controllable predecessor) under
//! environment assumptions with deadlock-freedom, reachability, attractivity (attractor) and
//! recurrence (Büchi); triangulation; counter-strategy traces; and the independent forward
//! checker.

mod types;

pub use types::{Controller, CounterTrace, Solution, Stats, SynthOptions, Verdict, VerifyReport};

use crate::bdd::{Engine, Exhausted};
use crate::game::Game;

/// Compute the maximally permissive controller of a game.
pub fn synthesize<E: Engine>(
    game: &Game<E>,
    opts: &SynthOptions,
) -> Result<Solution<E>, Exhausted> {
    let _ = (game, opts);
    todo!()
}

/// Turn the permissive controller into one deterministic function per controllable bit.
pub fn triangulate<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
) -> Result<Controller<E>, Exhausted> {
    let _ = (game, sol);
    todo!()
}

/// Re-check the closed loop of `game` and `ctl` by forward reachability.
pub fn verify<E: Engine>(game: &Game<E>, ctl: &Controller<E>) -> Result<VerifyReport, Exhausted> {
    let _ = (game, ctl);
    todo!()
}

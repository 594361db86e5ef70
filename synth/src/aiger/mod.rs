//! AIGER front-end (ASCII `aag` and binary `aig`, AIGER 1.9 headers): SYNTCOMP safety games.

use crate::bdd::{Budget, Engine};
use crate::error::Result;
use crate::game::Game;

/// A parsed And-Inverter Graph.
#[derive(Clone, Debug, Default)]
pub struct Aig {}

/// Parse an AIGER file (ASCII or binary, detected from the header).
pub fn parse_aiger(name: &str, bytes: &[u8]) -> Result<Aig> {
    let _ = (name, bytes);
    todo!("aiger parser")
}

/// Build the safety game of an AIGER file: `controllable_*` inputs belong to the controller,
/// the single output is the error signal that must stay 0.
pub fn aiger_game<E: Engine>(aig: &Aig, budget: Budget) -> Result<Game<E>> {
    let _ = (aig, budget);
    todo!("aiger game")
}

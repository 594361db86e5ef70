//! Bit-blasting a [`Model`] into a symbolic [`Game`]: variable order, bit-vector arithmetic,
//! range obligations. Documented in `docs/encoding.md`.

use crate::bdd::{Budget, Engine};
use crate::error::Result;
use crate::game::Game;
use crate::model::Model;

/// Bit-blast a model into a game on engine `E`.
pub fn encode<E: Engine>(model: &Model, budget: Budget) -> Result<Game<E>> {
    let _ = (model, budget);
    todo!("bit-blaster")
}

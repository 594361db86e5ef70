//! Command-line inputs: limits to budgets, and files to games (through `synth::load_input`).

use crate::Limits;
use std::path::Path;
use std::time::Duration;
use synth::{load_input_with, Budget, Controller, Engine, Extraction, Game};

/// What a file turned into.
pub struct Loaded<E: Engine> {
    /// The game.
    pub game: Game<E>,
    /// The controller, when the file was a controller file.
    pub controller: Option<Controller<E>>,
    /// Seconds spent reading and checking the file.
    pub parse_s: f64,
    /// Seconds spent bit-blasting into BDDs.
    pub encode_s: f64,
    /// How to extract a controller from it (`--extraction`, else by where it came from).
    pub extraction: Extraction,
}

/// The budget the limits describe, clock starting now, with `--max-nodes` or else the
/// former fixed default of 20 M nodes (`dcs route`, whose value functions are not games).
pub fn budget(limits: &Limits) -> Budget {
    budget_with(limits, limits.max_nodes.unwrap_or(20_000_000))
}

/// The budget of the game commands: `--max-nodes` or the engine's memory-safe default
/// ([`Limits::node_limit`]).
pub fn game_budget(limits: &Limits) -> Budget {
    budget_with(limits, limits.node_limit())
}

fn budget_with(limits: &Limits, max_nodes: usize) -> Budget {
    Budget::new(Some(max_nodes), limits.timeout.map(Duration::from_secs_f64))
        .with_threads(limits.threads)
}

/// Read a file's bytes.
pub fn read(path: &Path) -> synth::Result<Vec<u8>> {
    synth::read_file(path)
}

/// Load any supported input.
pub fn load<E: Engine>(path: &Path, limits: &Limits) -> synth::Result<Loaded<E>> {
    let input = load_input_with::<E>(path, game_budget(limits), limits.order.into())?;
    Ok(Loaded {
        extraction: limits.extraction(input.origin.extraction()),
        game: input.game,
        controller: input.controller,
        parse_s: input.parse_s,
        encode_s: input.encode_s,
    })
}

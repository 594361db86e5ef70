//! Loading `hdlgen`'s MODEL argument: a `.ctrln` model or an AIGER game (synthesized here), or
//! a controller file written by `dcs synth -o`.

use crate::GenError;
use std::path::Path;
use std::time::Duration;
use synth::{
    load_input, synthesize, transfer, triangulate_with, Aig, Biodivine, Budget, Controller, Engine,
    Game, Origin, Preimage, Sifting, SynthOptions,
};

/// Resource limits for synthesis.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Largest BDD any single operation may build.
    pub max_nodes: usize,
    /// Time budget in seconds.
    pub timeout: Option<f64>,
    /// Solve independent sub-games separately ([`SynthOptions::decompose`], on by default).
    pub decompose: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_nodes: 20_000_000,
            timeout: None,
            decompose: true,
        }
    }
}

/// A game with its triangulated controller, ready to lower.
pub struct Design {
    /// The game (on the biodivine engine).
    pub game: Game<Biodivine>,
    /// The controller.
    pub controller: Controller<Biodivine>,
    /// The winning region (the reset state is picked inside it).
    pub winning: <Biodivine as Engine>::Bdd,
    /// The AIGER circuit, when the model was an AIGER game.
    pub aig: Option<Aig>,
    /// The file it came from.
    pub path: String,
}

/// Load and, for models and games, synthesize and triangulate.
pub fn load(path: &Path, limits: &Limits) -> Result<Design, GenError> {
    let name = path.display().to_string();
    let budget = Budget::new(
        Some(limits.max_nodes),
        limits.timeout.map(Duration::from_secs_f64),
    );
    let input = load_input::<Biodivine>(path, budget)?;
    let extraction = input.origin.extraction();
    let aig = match input.origin {
        Origin::Aiger(aig) => Some(*aig),
        Origin::Model | Origin::Controller => None,
    };
    let game = input.game;
    if let (Some(controller), Some(winning)) = (input.controller, input.winning) {
        return Ok(Design {
            game,
            controller,
            winning,
            aig,
            path: name,
        });
    }
    let opts = SynthOptions {
        decompose: limits.decompose,
        ..SynthOptions::default()
    };
    if aig.is_some() {
        // AIGER games: solve under the sifting engine's dynamic order (it solves far more
        // SYNTCOMP games), then move the winning region and the permissive controller
        // (unique functions, so exactly what biodivine would have computed) into the
        // biodivine game, which triangulates and lowers as before.
        let fast = load_input::<Sifting>(path, budget)?;
        let fast_opts = SynthOptions {
            preimage: Preimage::Substituted,
            ..opts.clone()
        };
        let sol = synthesize(&fast.game, &fast_opts)?;
        if !sol.realizable {
            return Err(GenError::Unrealizable(name));
        }
        if let Some(sol) = transfer(&fast.game, &sol, &game)? {
            let controller = triangulate_with(&game, &sol, extraction)?;
            return Ok(Design {
                winning: sol.winning.clone(),
                game,
                controller,
                aig,
                path: name,
            });
        }
    }
    let sol = synthesize(&game, &opts)?;
    if !sol.realizable {
        return Err(GenError::Unrealizable(name));
    }
    let controller = triangulate_with(&game, &sol, extraction)?;
    Ok(Design {
        winning: sol.winning.clone(),
        game,
        controller,
        aig,
        path: name,
    })
}

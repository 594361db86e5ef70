//! Loading `hdlgen`'s MODEL argument: a `.ctrln` model or an AIGER game (synthesized here), or
//! a controller file written by `dcs synth -o`.

use crate::GenError;
use std::path::Path;
use std::time::Duration;
use synth::{
    aiger_game_with, encode, parse_aiger, parse_model_bytes, synthesize, triangulate, Aig,
    AigOrder, Biodivine, Budget, Controller, ControllerFile, Engine, Error, Game, Source, Span,
    SynthOptions,
};

/// Resource limits for synthesis.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Largest BDD any single operation may build.
    pub max_nodes: usize,
    /// Time budget in seconds.
    pub timeout: Option<f64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_nodes: 20_000_000,
            timeout: None,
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

fn read(path: &Path) -> Result<Vec<u8>, GenError> {
    std::fs::read(path).map_err(|source| {
        GenError::Synth(Error::Io {
            path: path.display().to_string(),
            source,
        })
    })
}

/// Byte offset of a 1-based line and column.
fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (off + col.saturating_sub(1)).min(text.len().saturating_sub(1));
        }
        off += l.len();
    }
    text.len().saturating_sub(1)
}

/// Load and, for models and games, synthesize and triangulate.
pub fn load(path: &Path, limits: &Limits) -> Result<Design, GenError> {
    let name = path.display().to_string();
    let bytes = read(path)?;
    let budget = Budget::new(
        Some(limits.max_nodes),
        limits.timeout.map(Duration::from_secs_f64),
    );
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let solve = |game: Game<Biodivine>, aig: Option<Aig>| -> Result<Design, GenError> {
        let sol = synthesize(&game, &SynthOptions::default())?;
        if !sol.realizable {
            return Err(GenError::Unrealizable(name.clone()));
        }
        let controller = triangulate(&game, &sol)?;
        Ok(Design {
            winning: sol.winning.clone(),
            game,
            controller,
            aig,
            path: name.clone(),
        })
    };
    match ext.as_str() {
        "ctrln" => {
            let mut model = parse_model_bytes(&name, &bytes)?;
            if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                model.name = stem.to_string();
            }
            let game = encode::<Biodivine>(&model, budget)?;
            solve(game, None)
        }
        "aag" | "aig" => {
            let aig = parse_aiger(&name, &bytes)?;
            let game = aiger_game_with::<Biodivine>(&aig, AigOrder::Auto, budget)?;
            solve(game, Some(aig))
        }
        "json" => {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let src = Source::new(name.clone(), text.clone());
            let file: ControllerFile = serde_json::from_str(&text).map_err(|e| {
                let offset = offset_of(&text, e.line(), e.column());
                src.error(
                    Span::new(offset, 1),
                    format!("not a controller file: {e}"),
                    "here",
                )
            })?;
            file.validate().map_err(|e| {
                src.error(
                    Span::new(0, 1),
                    format!("inconsistent controller file: {e}"),
                    "in this file",
                )
            })?;
            let (game, controller) = file.load::<Biodivine>(budget)?;
            let winning = game.engine.import_dag(&file.dag, file.winning)?;
            Ok(Design {
                game,
                controller,
                winning,
                aig: None,
                path: name,
            })
        }
        _ => Err(
            Source::new(name, String::from_utf8_lossy(&bytes).into_owned())
                .error(
                    Span::new(0, 0),
                    format!(
                    "unknown input type `.{ext}`: expected .ctrln, .aag, .aig or a controller .json"
                ),
                    "this file",
                )
                .into(),
        ),
    }
}

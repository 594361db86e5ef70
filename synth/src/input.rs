//! Loading a file named on a command line: a `.ctrln` model, an AIGER game (`.aag`, `.aig`)
//! or a controller file (`.json`, written by `dcs synth -o`). Every tool reads its inputs
//! through [`load_input`], so they accept the same files and report the same errors.

use crate::aiger::{aiger_game_with, parse_aiger, Aig, AigOrder};
use crate::bdd::{Budget, Engine};
use crate::encode::encode;
use crate::error::{Error, Result, Source};
use crate::export::ControllerFile;
use crate::game::Game;
use crate::lang::parse_model_bytes;
use crate::model::Span;
use crate::solve::Controller;
use std::path::Path;
use std::time::Instant;

/// What a loaded file was.
#[derive(Clone, Debug)]
pub enum Origin {
    /// A `.ctrln` model.
    Model,
    /// An AIGER game (kept, for writers of the SYNTCOMP output format).
    Aiger(Box<Aig>),
    /// A controller file.
    Controller,
}

impl Origin {
    /// How controllers of this input are extracted: AIGER games declare no preferred values,
    /// so their controllers are care-set minimized ([`crate::Extraction::Minimal`], SYNTCOMP's size
    /// metric); models keep the preferred-value rule.
    pub fn extraction(&self) -> crate::Extraction {
        match self {
            Origin::Aiger(_) => crate::Extraction::Minimal,
            Origin::Model | Origin::Controller => crate::Extraction::Preferred,
        }
    }
}

/// A loaded input: its game, and for controller files the controller and winning region.
pub struct Input<E: Engine> {
    /// The game.
    pub game: Game<E>,
    /// What the file was.
    pub origin: Origin,
    /// The controller, for controller files.
    pub controller: Option<Controller<E>>,
    /// The winning region, for controller files.
    pub winning: Option<E::Bdd>,
    /// Seconds spent reading and checking the file.
    pub parse_s: f64,
    /// Seconds spent building BDDs.
    pub encode_s: f64,
}

/// Read a whole file, as an [`Error::Io`] on failure.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Parse a controller file, reporting JSON errors at their `file:line:col`.
pub fn parse_controller_file(name: &str, bytes: &[u8]) -> Result<ControllerFile> {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let src = Source::new(name, text.clone());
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
    Ok(file)
}

/// Load any supported input, by its extension. A `.ctrln` model takes its name from the file
/// stem. AIGER games get the [`AigOrder::Auto`] variable order.
pub fn load_input<E: Engine>(path: &Path, budget: Budget) -> Result<Input<E>> {
    load_input_with(path, budget, AigOrder::Auto)
}

/// [`load_input`] with the variable order for AIGER games.
pub fn load_input_with<E: Engine>(
    path: &Path,
    budget: Budget,
    order: AigOrder,
) -> Result<Input<E>> {
    let name = path.display().to_string();
    let bytes = read_file(path)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let t = Instant::now();
    let (game, origin, controller, winning, parse_s) = match ext.as_str() {
        "ctrln" => {
            let mut model = parse_model_bytes(&name, &bytes)?;
            if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                model.name = stem.to_string();
            }
            let parse_s = t.elapsed().as_secs_f64();
            (encode::<E>(&model, budget)?, Origin::Model, None, None, parse_s)
        }
        "aag" | "aig" => {
            let aig = parse_aiger(&name, &bytes)?;
            let parse_s = t.elapsed().as_secs_f64();
            let game = aiger_game_with::<E>(&aig, order, budget)?;
            (game, Origin::Aiger(Box::new(aig)), None, None, parse_s)
        }
        "json" => {
            let file = parse_controller_file(&name, &bytes)?;
            let parse_s = t.elapsed().as_secs_f64();
            let (game, ctl) = file.load::<E>(budget)?;
            let winning = game.engine.import_dag(&file.dag, file.winning)?;
            (game, Origin::Controller, Some(ctl), Some(winning), parse_s)
        }
        _ => {
            return Err(
                Source::new(name, String::from_utf8_lossy(&bytes).into_owned()).error(
                    Span::new(0, 0),
                    format!(
                        "unknown input type `.{ext}`: expected .ctrln, .aag, .aig or a controller .json"
                    ),
                    "this file",
                ),
            )
        }
    };
    Ok(Input {
        game,
        origin,
        controller,
        winning,
        parse_s,
        encode_s: t.elapsed().as_secs_f64() - parse_s,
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

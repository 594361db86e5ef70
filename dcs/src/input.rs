//! Loading a command-line input into a game: `.ctrln`, `.aag`/`.aig`, or a controller file.

use crate::Limits;
use std::path::Path;
use std::time::{Duration, Instant};
use synth::{
    aiger_game_with, encode, parse_aiger, parse_model_bytes, AigOrder, Budget, Controller,
    ControllerFile, Engine, Error, Game, Source, Span,
};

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
}

/// The budget the limits describe, clock starting now.
pub fn budget(limits: &Limits) -> Budget {
    Budget::new(
        Some(limits.max_nodes),
        limits.timeout.map(Duration::from_secs_f64),
    )
}

/// Read a file's bytes.
pub fn read(path: &Path) -> synth::Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Load any supported input.
pub fn load<E: Engine>(path: &Path, budget: Budget) -> synth::Result<Loaded<E>> {
    let name = path.display().to_string();
    let bytes = read(path)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let t = Instant::now();
    match ext.as_str() {
        "ctrln" => {
            let mut model = parse_model_bytes(&name, &bytes)?;
            if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                model.name = stem.to_string();
            }
            let parse_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let game = encode::<E>(&model, budget)?;
            Ok(Loaded {
                game,
                controller: None,
                parse_s,
                encode_s: t.elapsed().as_secs_f64(),
            })
        }
        "aag" | "aig" => {
            let aig = parse_aiger(&name, &bytes)?;
            let parse_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let game = aiger_game_with::<E>(&aig, AigOrder::Auto, budget)?;
            Ok(Loaded {
                game,
                controller: None,
                parse_s,
                encode_s: t.elapsed().as_secs_f64(),
            })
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
                src.error(Span::new(0, 1), format!("inconsistent controller file: {e}"), "in this file")
            })?;
            let parse_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let (game, ctl) = file.load::<E>(budget)?;
            Ok(Loaded {
                game,
                controller: Some(ctl),
                parse_s,
                encode_s: t.elapsed().as_secs_f64(),
            })
        }
        _ => Err(Source::new(name, String::from_utf8_lossy(&bytes).into_owned())
            .error(
                Span::new(0, 0),
                format!("unknown input type `.{ext}`: expected .ctrln, .aag, .aig or a controller .json"),
                "this file",
            )),
    }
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

//! `dcs verify`: the independent closed-loop check.

use crate::input::{self, Loaded};
use crate::Limits;
use serde_json::json;
use std::path::Path;
use std::time::Instant;
use synth::{synthesize, verify, Controller, Engine, Game, Source, Span};

/// Run `dcs verify`.
pub fn run(
    file: &Path,
    controller: Option<&Path>,
    json: bool,
    limits: &Limits,
) -> synth::Result<u8> {
    crate::with_engine!(limits.engine, go(file, controller, json, limits))
}

/// Bring a controller file's functions into the model's own game, after checking that the
/// file was made for this model (same variables, in the same order).
fn adopt<E: Engine>(game: &Game<E>, path: &Path) -> synth::Result<Controller<E>> {
    let bytes = input::read(path)?;
    let name = path.display().to_string();
    let file = synth::parse_controller_file(&name, &bytes)?;
    let src = Source::new(name, String::from_utf8_lossy(&bytes).into_owned());
    let whole = Span::new(0, 1);
    if file.bits != game.bits {
        return Err(src.error(
            whole,
            format!(
                "this controller was made for a model with different variables than `{}`",
                game.name
            ),
            "this file",
        ));
    }
    let funcs = file
        .controls
        .iter()
        .map(|c| Ok((c.var, game.engine.import_dag(&file.dag, c.func)?)))
        .collect::<Result<Vec<_>, synth::Exhausted>>()?;
    Ok(Controller { funcs })
}

fn go<E: Engine>(
    file: &Path,
    controller: Option<&Path>,
    json: bool,
    limits: &Limits,
) -> synth::Result<u8> {
    let t = Instant::now();
    let Loaded {
        game,
        controller: from_file,
        extraction,
        ..
    } = input::load::<E>(file, limits)?;
    let ctl = match (from_file, controller) {
        (_, Some(path)) => adopt(&game, path)?,
        (Some(c), None) => c,
        (None, None) => {
            let sol = synthesize(&game, &limits.synth_options())?;
            if !sol.realizable {
                say!("UNREALIZABLE");
                say!("violated: no controller exists, so no objective can be guaranteed");
                return Ok(1);
            }
            limits.controller(&game, &sol, extraction)?
        }
    };
    let report = verify(&game, &ctl)?;
    let secs = t.elapsed().as_secs_f64();
    let failed: Vec<&str> = report
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| c.name.as_str())
        .collect();
    if json {
        say!(
            "{}",
            json!({
                "holds": report.ok(),
                "model": game.name,
                "checks": report.checks,
                "reachable_states": report.reachable_states,
                "iterations": report.iterations,
                "seconds": secs,
            })
        );
    } else {
        for c in &report.checks {
            if c.ok {
                say!("ok    {}", c.name);
            } else {
                say!("FAIL  {}: {}", c.name, c.detail.as_deref().unwrap_or("-"));
            }
        }
        say!(
            "closed loop: {} reachable states, {} forward iterations, {:.3} s",
            report.reachable_states,
            report.iterations,
            secs
        );
        if failed.is_empty() {
            say!("verified: all {} checks hold", report.checks.len());
        } else {
            say!("violated: {}", failed.join("; "));
        }
    }
    Ok(if report.ok() { 0 } else { 1 })
}

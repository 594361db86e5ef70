//! `dcs run`: simulate the closed loop on inputs from a CSV file, print the trace as CSV.

use crate::input::{self, Loaded};
use crate::{Limits, EXIT_UNREALIZABLE};
use std::path::Path;
use synth::{synthesize, BitRole, CompiledController, Engine, Signal, Source, Span, View};

/// Run `dcs run`.
pub fn run(file: &Path, inputs: &Path, limits: &Limits) -> synth::Result<u8> {
    crate::with_engine!(limits.engine, go(file, inputs, limits))
}

/// Parse one value as the model writes it (true/false, integers, enum variants, decimals).
fn parse_value(sig: &Signal, text: &str) -> Result<i64, String> {
    let t = text.trim();
    let raw = match &sig.view {
        View::Bool => match t {
            "true" | "1" => 1,
            "false" | "0" => 0,
            _ => return Err(format!("`{t}` is not a Boolean (true/false/1/0)")),
        },
        View::Int => t
            .parse::<i64>()
            .map_err(|_| format!("`{t}` is not an integer"))?,
        View::Enum { variants, .. } => match variants.iter().position(|v| v == t) {
            Some(i) => i as i64,
            None => return Err(format!("`{t}` is not one of {}", variants.join(", "))),
        },
        View::Fixed { num, den } => {
            let x: f64 = t.parse().map_err(|_| format!("`{t}` is not a number"))?;
            let k = x * *den as f64 / *num as f64;
            let r = k.round();
            if (k - r).abs() > 1e-6 {
                return Err(format!(
                    "`{t}` is not a multiple of the resolution {}",
                    *num as f64 / *den as f64
                ));
            }
            r as i64
        }
    };
    if raw < sig.offset || raw > sig.max {
        return Err(format!("`{t}` is outside the domain of `{}`", sig.name));
    }
    Ok(raw)
}

fn go<E: Engine>(file: &Path, inputs: &Path, limits: &Limits) -> synth::Result<u8> {
    let Loaded {
        game,
        controller,
        extraction,
        ..
    } = input::load::<E>(file, limits)?;
    let e = &game.engine;
    let (ctl, start_set) = match controller {
        Some(c) => (c, game.init.clone()),
        None => {
            let sol = synthesize(&game, &limits.synth_options())?;
            if !sol.realizable {
                say!("UNREALIZABLE");
                return Ok(EXIT_UNREALIZABLE);
            }
            let start = e.and(&game.init, &sol.winning)?;
            (limits.controller(&game, &sol, extraction)?, start)
        }
    };
    let bytes = input::read(inputs)?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let src = Source::new(inputs.display().to_string(), text.clone());
    let input_sigs: Vec<&Signal> = game
        .signals
        .iter()
        .filter(|s| s.role == BitRole::Input)
        .collect();

    // Lines with their byte offsets; '#' comments and blank lines are skipped.
    let mut lines = Vec::new();
    let mut off = 0;
    for l in text.split_inclusive('\n') {
        let body = l.trim_end_matches(['\n', '\r']);
        if !body.trim().is_empty() && !body.trim_start().starts_with('#') {
            lines.push((off, body));
        }
        off += l.len();
    }
    let cells = |start: usize, line: &str| -> Vec<(Span, String)> {
        let mut v = Vec::new();
        let mut pos = 0;
        for c in line.split(',') {
            v.push((Span::new(start + pos, c.len().max(1)), c.trim().to_string()));
            pos += c.len() + 1;
        }
        v
    };
    let mut rows = lines.into_iter();
    let columns: Vec<usize> = match rows.next() {
        None if input_sigs.is_empty() => vec![],
        None => {
            return Err(src.error(
                Span::new(0, 0),
                "empty input file: expected a header naming the inputs",
                "here",
            ))
        }
        Some((start, header)) => {
            let mut cols = Vec::new();
            for (span, name) in cells(start, header) {
                match input_sigs.iter().position(|s| s.name == name) {
                    Some(i) => cols.push(i),
                    None => {
                        let known: Vec<&str> = input_sigs.iter().map(|s| s.name.as_str()).collect();
                        return Err(src
                            .error(
                                span,
                                format!("`{name}` is not an uncontrollable input"),
                                "unknown column",
                            )
                            .with_help(format!("the inputs are: {}", known.join(", "))));
                    }
                }
            }
            if let Some(missing) = (0..input_sigs.len()).find(|i| !cols.contains(i)) {
                return Err(src.error(
                    Span::new(start, header.len().max(1)),
                    format!("the header lacks the input `{}`", input_sigs[missing].name),
                    "header",
                ));
            }
            cols
        }
    };

    let mut a = vec![false; e.num_vars() as usize];
    match e.pick_cube(&start_set) {
        Some(cube) => {
            for (v, b) in cube {
                a[v.index()] = b;
            }
        }
        None => {
            eprintln!("the model has no initial state");
            return Ok(1);
        }
    }
    // The compiled step function (differential-tested against `Controller::apply`).
    let step = CompiledController::new(&ctl, e);
    let shown = |role: BitRole| game.signals.iter().filter(move |s| s.role == role);
    let mut header = vec!["tick".to_string()];
    for role in [BitRole::State, BitRole::Input, BitRole::Control] {
        header.extend(shown(role).map(|s| s.name.clone()));
    }
    header.push("safe".into());
    say!("{}", header.join(","));
    for (tick, (start, line)) in rows.enumerate() {
        let vals = cells(start, line);
        if vals.len() != columns.len() {
            return Err(src.error(
                Span::new(start, line.len().max(1)),
                format!("expected {} values, found {}", columns.len(), vals.len()),
                "this row",
            ));
        }
        for ((span, text), col) in vals.iter().zip(&columns) {
            let sig = input_sigs[*col];
            let raw = parse_value(sig, text).map_err(|m| src.error(*span, m, "bad value"))?;
            sig.encode(raw, &mut a);
        }
        if !e.eval(&game.assume, &a) {
            return Err(src.error(
                Span::new(start, line.len().max(1)),
                format!("these inputs violate the model's assertions at tick {tick}"),
                "inadmissible inputs",
            ));
        }
        step.apply_bools(&mut a);
        let safe = game.safe.iter().all(|g| e.eval(&g.bdd, &a));
        let mut row = vec![tick.to_string()];
        for role in [BitRole::State, BitRole::Input, BitRole::Control] {
            row.extend(shown(role).map(|s| s.show(s.decode(&a))));
        }
        row.push(safe.to_string());
        say!("{}", row.join(","));
        let next = game.step_bits(&a);
        for (l, b) in game.latches.iter().zip(next) {
            a[l.cur.index()] = b;
        }
    }
    Ok(0)
}

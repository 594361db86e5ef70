//! `dcs synth`.

use crate::input::{self, Loaded};
use crate::{Limits, EXIT_UNREALIZABLE};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use synth::{
    optimize, parse_model_bytes, synthesize, BitRole, ControllerFile, CounterTrace, Engine, Error,
    Horizon, IterationReport, Model, Optimal, OptimalOptions, Progress, SynthOptions, Trace,
};

/// A spinner on stderr when stderr is a terminal.
pub fn progress() -> (Option<Progress>, Option<ProgressBar>) {
    if !std::io::stderr().is_terminal() {
        return (None, None);
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(120));
    let b = bar.clone();
    let cb: Progress = Arc::new(move |phase: &str, it: usize, nodes: usize| {
        b.set_message(format!("{phase}: iteration {it}, {nodes} nodes"));
    });
    (Some(cb), Some(bar))
}

/// The `dcs synth` switches besides the limits.
#[derive(Clone, Copy, Debug)]
pub struct SynthArgs<'a> {
    /// Print one JSON report after the verdict line.
    pub json: bool,
    /// Write the controller file here.
    pub output: Option<&'a Path>,
    /// Statistics on stderr (`--stats`).
    pub stats: bool,
    /// The exact winning region also on unrealizable games (`--full-fixpoint`).
    pub full_fixpoint: bool,
}

/// Run `dcs synth`.
pub fn run(file: &Path, args: &SynthArgs<'_>, limits: &Limits) -> synth::Result<u8> {
    crate::with_engine!(limits.engine, go(file, args, limits))
}

/// `--stats`: one stderr line per fixpoint iteration, timed from `start`.
fn stats_trace(start: Instant) -> Trace {
    Arc::new(move |r: &IterationReport<'_>| {
        eprintln!(
            "stats: {:8.3} s {} {}: {} nodes, peak {} nodes",
            start.elapsed().as_secs_f64(),
            r.phase,
            r.iteration,
            r.nodes,
            r.peak_nodes
        );
    })
}

/// `--stats`: the loaded game's sizes.
fn print_game_stats<E: Engine>(game: &synth::Game<E>, seconds: f64) {
    let e = &game.engine;
    let funcs: Vec<E::Bdd> = game.latches.iter().map(|l| l.func.clone()).collect();
    let safe: Vec<E::Bdd> = game.safe.iter().map(|s| s.bdd.clone()).collect();
    eprintln!(
        "stats: {seconds:8.3} s game: {} state, {} uncontrollable, {} controllable bits; \
         next-state functions {} nodes (shared), safety {} nodes, assumption {} nodes, \
         peak {} nodes",
        game.latches.len(),
        count(game, BitRole::Input),
        count(game, BitRole::Control),
        e.to_dag(&funcs).len(),
        e.to_dag(&safe).len(),
        e.node_count(&game.assume),
        e.peak_nodes()
    );
}

fn count(loaded_game: &synth::Game<impl Engine>, role: BitRole) -> usize {
    loaded_game.bits.iter().filter(|b| b.role == role).count()
}

/// `--stats`: the independent sub-games, when the game was decomposed.
fn print_components(components: &[synth::Component]) {
    for (i, c) in components.iter().enumerate() {
        eprintln!(
            "stats: component {} of {}: {}; {} state, {} uncontrollable, {} controllable bits; \
             {}, {} winning states, permissive controller {} nodes, {:.3} s{}",
            i + 1,
            components.len(),
            c.signals.join(" "),
            c.state_bits,
            c.input_bits,
            c.control_bits,
            if c.realizable {
                "realizable"
            } else {
                "unrealizable"
            },
            c.winning_states,
            c.permissive_nodes,
            c.seconds,
            if c.split.is_empty() {
                String::new()
            } else {
                format!("; split target: {}", c.split.join(", "))
            }
        );
    }
}

/// Print a counter-strategy trace for people.
pub fn print_trace(t: &CounterTrace) {
    let fmt = |vals: &[(String, String)]| {
        vals.iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    say!("counter-strategy from an initial state (the environment wins):");
    let mut prev: Vec<(String, String)> = Vec::new();
    for (i, s) in t.steps.iter().enumerate() {
        // After the first tick, show only the state variables that changed.
        let changed: Vec<(String, String)> = if i == 0 {
            s.state.clone()
        } else {
            s.state
                .iter()
                .filter(|kv| !prev.contains(kv))
                .cloned()
                .collect()
        };
        let label = if i == 0 { "state" } else { "changes" };
        say_part!("  tick {i}: {label} {}", fmt(&changed));
        if !s.inputs.is_empty() {
            say_part!(" | environment {}", fmt(&s.inputs));
        }
        if !s.controls.is_empty() {
            say_part!(" | controller's best {}", fmt(&s.controls));
        }
        say!();
        prev = s.state.clone();
    }
    say!("  violated: {}", t.violated);
}

fn go<E: Engine>(file: &Path, args: &SynthArgs<'_>, limits: &Limits) -> synth::Result<u8> {
    let SynthArgs { json, output, .. } = *args;
    let total = Instant::now();
    let Loaded {
        game,
        parse_s,
        encode_s,
        extraction,
        ..
    } = input::load::<E>(file, limits)?;
    if args.stats {
        print_game_stats(&game, total.elapsed().as_secs_f64());
    }
    // `!minimize` restricts K further: solve such models as one game.
    let minimize = minimize_model(file)?;
    let base = limits.synth_options();
    let (cb, bar) = progress();
    let opts = SynthOptions {
        progress: cb,
        trace: args.stats.then(|| stats_trace(total)),
        early_stop: !args.full_fixpoint,
        decompose: base.decompose && minimize.is_none(),
        ..base
    };
    let t = Instant::now();
    let sol = synthesize(&game, &opts);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let sol = sol?;
    let synth_s = t.elapsed().as_secs_f64();
    // `!minimize`: restrict K to its cost-optimal choices before triangulating.
    if args.stats {
        print_components(&sol.stats.components);
    }
    let optimal = match (sol.realizable, minimize) {
        (true, Some(model)) => optimize(&model, &game, &sol, &OptimalOptions::default())?,
        _ => None,
    };
    let sol = match &optimal {
        Some(o) => o.restrict(&sol),
        None => sol,
    };
    let t = Instant::now();
    let ctl = if sol.realizable {
        Some(limits.controller(&game, &sol, extraction)?)
    } else {
        None
    };
    let tri_s = t.elapsed().as_secs_f64();
    let e = &game.engine;
    let ctl_nodes = ctl.as_ref().map(|c| {
        let roots: Vec<E::Bdd> = c.funcs.iter().map(|(_, f)| f.clone()).collect();
        e.to_dag(&roots).len()
    });
    if let (Some(path), Some(c)) = (output, &ctl) {
        let file = ControllerFile::new(&game, &sol, c);
        let text = serde_json::to_string(&file).unwrap_or_default();
        std::fs::write(path, text).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
    }
    let total_s = total.elapsed().as_secs_f64();
    say!(
        "{}",
        if sol.realizable {
            "REALIZABLE"
        } else {
            "UNREALIZABLE"
        }
    );
    if let (Some(o), false) = (&optimal, json) {
        say!("{}", optimal_line(o));
    }
    let st = &sol.stats;
    if json {
        let report = json!({
            "verdict": if sol.realizable { "realizable" } else { "unrealizable" },
            "model": game.name,
            "file": file.display().to_string(),
            "engine": E::NAME,
            "seconds": {
                "parse": parse_s, "encode": encode_s, "synthesis": synth_s,
                "triangulation": tri_s, "total": total_s,
            },
            "bits": {
                "state": game.latches.len(), "inputs": game.inputs.len(),
                "controls": game.controls.len(),
            },
            "bdd": {
                "winning_nodes": st.winning_nodes,
                "permissive_nodes": st.controller_nodes,
                "permissive_in_pieces": sol.permissive_in_pieces(),
                "controller_nodes": ctl_nodes,
                "peak_nodes": st.peak_nodes,
            },
            "winning_states": st.winning_states,
            "stopped_early": st.stopped_early,
            "sinks": st.sinks,
            "iterations": st.iterations,
            "phase_seconds": st.seconds,
            "counter_trace": sol.counter,
            "components": st.components,
            "optimal": optimal.as_ref().map(|o| json!({
                "initial_worst": o.initial_worst,
                "initial_best": o.initial_best,
                "horizon": o.horizon,
                "iterations": o.stats.iterations,
                "seconds": o.stats.seconds,
                "value_nodes": o.stats.value_nodes,
                "peak_value_nodes": o.stats.peak_nodes,
                "controller_nodes": o.stats.controller_nodes,
                "value_levels": o.stats.levels,
            })),
        });
        say!("{report}");
    } else {
        say!("model: {} ({})", game.name, file.display());
        say!(
            "bits: {} state, {} uncontrollable, {} controllable",
            game.latches.len(),
            count(&game, BitRole::Input),
            count(&game, BitRole::Control)
        );
        if st.stopped_early {
            say!(
                "winning states: none from the initial states (stopped early; at most {} states, --full-fixpoint for the exact region)",
                st.winning_states
            );
        } else {
            say!("winning states: {}", st.winning_states);
        }
        if !st.sinks.is_empty() {
            say!("winning sinks: {}", st.sinks.join(", "));
        }
        say!(
            "BDD nodes: winning region {}, permissive controller {}{}, triangulated controller {}, peak {}",
            st.winning_nodes,
            st.controller_nodes,
            if sol.permissive_in_pieces() {
                " (in pieces, not multiplied out)"
            } else {
                ""
            },
            ctl_nodes.map(|n| n.to_string()).unwrap_or_else(|| "-".into()),
            st.peak_nodes
        );
        let its: Vec<String> = st
            .iterations
            .iter()
            .map(|(p, n)| format!("{p} {n}"))
            .collect();
        say!("fixpoint iterations: {}", its.join(", "));
        say!(
            "time: parse {:.3} s, encode {:.3} s, synthesis {:.3} s, triangulation {:.3} s, total {:.3} s",
            parse_s, encode_s, synth_s, tri_s, total_s
        );
        if let Some(t) = &sol.counter {
            print_trace(t);
        }
        if let (Some(path), true) = (output, ctl.is_some()) {
            say!("controller written to {}", path.display());
        }
    }
    if sol.realizable {
        Ok(0)
    } else {
        if output.is_some() {
            eprintln!("no controller written: the specification is unrealizable");
        }
        Ok(EXIT_UNREALIZABLE)
    }
}

/// The model of a `.ctrln` file when it has a `!minimize` section (read again: the loaded
/// game does not keep its model).
fn minimize_model(file: &Path) -> synth::Result<Option<Model>> {
    let is_model = file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ctrln"));
    if !is_model {
        return Ok(None);
    }
    let bytes = input::read(file)?;
    let mut model = parse_model_bytes(&file.display().to_string(), &bytes)?;
    if let Some(stem) = file.file_stem().and_then(|s| s.to_str()) {
        model.name = stem.to_string();
    }
    Ok(model.minimize.is_some().then_some(model))
}

/// `optimal cost: V ...`: the line after the verdict.
fn optimal_line<E: Engine>(o: &Optimal<E>) -> String {
    let h = match o.horizon {
        Horizon::Greedy => "greedy (one tick)".to_string(),
        Horizon::Ticks(n) => format!("horizon {n} ticks"),
        Horizon::UntilTarget => "until the target".to_string(),
        Horizon::Auto => "auto".to_string(),
    };
    let spread = if o.initial_best == o.initial_worst {
        String::new()
    } else {
        format!(" (best initial state {})", o.initial_best)
    };
    format!(
        "optimal cost: {} from the initial states{spread}; {h}, {} iterations, {:.3} s",
        o.initial_worst, o.stats.iterations, o.stats.seconds
    )
}

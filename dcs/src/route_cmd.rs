//! `dcs route FILE --method {dcs,random,left-to-right,ga,aco}`: route planning on TSPLIB,
//! CVRPLIB and scenario instances. The first stdout line is exactly `length: L`.

use crate::{input, Limits};
use clap::ValueEnum;
use sim::route::{self, Instance, Meta, Method, Solved};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Routing methods.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodChoice {
    /// The synthesized optimal controller, run in closed loop.
    Dcs,
    /// A seeded random order.
    Random,
    /// Customers by increasing x coordinate (index order without coordinates).
    LeftToRight,
    /// Genetic algorithm.
    Ga,
    /// Ant colony optimization.
    Aco,
}

/// The arguments of `dcs route`.
#[derive(clap::Args, Debug)]
pub struct RouteArgs {
    /// Instance: TSPLIB `.tsp`, CVRPLIB `.vrp` or `scenario.toml`.
    pub file: PathBuf,
    /// How to plan.
    #[arg(long, value_enum)]
    pub method: MethodChoice,
    /// Seed of the random, GA and ACO methods.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// GA population / number of ants.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    pub population: u32,
    /// GA generations / ACO iterations.
    #[arg(long, default_value_t = 100)]
    pub iterations: u32,
    /// Fix the fleet size (at most K routes); default: the instance's.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    pub vehicles: Option<u32>,
    /// Print one JSON report (times, BDD sizes, peak memory) after the routes.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub limits: Limits,
}

/// Everything that can go wrong.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
enum RouteCmdError {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Input(#[from] synth::Error),
    #[error(transparent)]
    Solve(#[from] route::SolveError),
}

fn load(path: &Path) -> Result<Instance, synth::Error> {
    let bytes = input::read(path)?;
    let name = path.display().to_string();
    match String::from_utf8(bytes) {
        Ok(text) => route::load_instance(&name, &text),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            let src = synth::Source::new(name, text);
            Err(src.error(synth::Span::new(at, 1), "the file is not UTF-8", "here"))
        }
    }
}

fn method(m: MethodChoice) -> Method {
    match m {
        MethodChoice::Dcs => Method::Dcs,
        MethodChoice::Random => Method::Random,
        MethodChoice::LeftToRight => Method::LeftToRight,
        MethodChoice::Ga => Method::Ga,
        MethodChoice::Aco => Method::Aco,
    }
}

fn labels(inst: &Instance, r: &[usize]) -> Vec<String> {
    r.iter()
        .map(|&v| inst.labels.get(v).cloned().unwrap_or_else(|| v.to_string()))
        .collect()
}

fn report(inst: &Instance, a: &RouteArgs, s: &Solved) {
    say!("length: {}", inst.unit.show(s.length));
    for (i, r) in s.routes.iter().enumerate() {
        say!("route {}: {}", i + 1, labels(inst, r).join(" "));
    }
    if a.json {
        let v = serde_json::json!({
            "instance": inst.name,
            "method": method(a.method).name(),
            "length": inst.unit.value(s.length),
            "unit": match inst.unit { route::Unit::Native => "instance", route::Unit::Millimetre => "m" },
            "routes": s.routes.iter().map(|r| labels(inst, r)).collect::<Vec<_>>(),
            "nodes": inst.problem.dist.len(),
            "vehicles": inst.problem.vehicles,
            "capacity": inst.problem.capacity,
            "seed": a.seed,
            "population": a.population,
            "iterations": a.iterations,
            "time_s": s.seconds,
            "dcs": s.dcs.as_ref().map(|d| serde_json::json!({
                "synth_seconds": d.synth_seconds,
                "bdd_nodes": d.bdd_nodes,
                "peak_bytes": d.peak_bytes,
            })),
            "peak_rss_bytes": route::peak_rss_bytes(),
        });
        say!("{v}");
    }
}

fn run_inner(a: &RouteArgs) -> Result<(), RouteCmdError> {
    let mut inst = load(&a.file)?;
    if let Some(k) = a.vehicles {
        inst.problem.vehicles = Some(k as usize);
    }
    let meta = Meta {
        seed: a.seed,
        population: a.population as usize,
        iterations: a.iterations as usize,
    };
    let s = route::solve(
        &inst.problem,
        &inst.coords,
        method(a.method),
        meta,
        input::budget(&a.limits),
    )?;
    report(&inst, a, &s);
    Ok(())
}

/// Run `dcs route`: exit 0 with routes, 1 for a bad file or no solution.
pub fn run(a: &RouteArgs) -> ExitCode {
    match run_inner(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(RouteCmdError::Input(e)) => {
            let code = e.exit_code() as u8;
            eprintln!("{:?}", miette::Report::new(e));
            ExitCode::from(code)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

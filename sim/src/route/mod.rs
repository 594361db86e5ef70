//! Route planning (`dcs route`): instances from TSPLIB `.tsp`, CVRPLIB `.vrp` and
//! `scenario.toml` files, the baselines (random, left-to-right, GA, ACO), an explicit
//! dynamic program as the exact reference, the symbolic method ([`solve_dcs`]), an
//! independent route checker, the rank-sum test of the paper's Table 6, and the table
//! generator of `make tables`. See docs/route.md.

mod check;
mod cvrplib;
pub mod dcs;
mod events;
mod exact;
mod fly;
mod heur;
mod scenario;
mod stats;
pub mod tables;
mod tsplib;

pub use check::{check_routes, RouteViolation};
pub use cvrplib::{fleet_from_name, parse_sol, CvrpSolution};
pub use dcs::{solve_dcs, solve_dcs_with, DcsRoute, Pruning, RouteError, RouteProblem};
pub use events::{
    check_claim, event_free_tour, event_model, explicit_minmax, parse_event_scenario,
    random_schedule, run_schedule, worst_case, Contested, DcsEvents, EState, EventProblem,
    EventRun, EventViolation, ExplicitMinMax, FixedTour, FixedTourWaiting, Policy, Replan,
    EVENT_MAX_CONTESTED, EVENT_MAX_DENIALS, EVENT_MAX_NODES, EXPLICIT_MAX_STATES,
};
pub use exact::{solve_exact, EXACT_MAX_CUSTOMERS};
pub use fly::{fly_routes, FlyError};
pub use heur::Meta;
pub use scenario::{parse_scenario_instance, scenario_instance};
pub use stats::{erfc, midranks, normal_sf, rank_sum, RankSum, EXACT_MAX_N};
pub use tsplib::{nint, parse_tour, parse_tsplib, Layout, Metric, MAX_NODES};

use std::time::Instant;

/// Where an instance came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// TSPLIB `.tsp` / `.atsp`.
    Tsplib,
    /// CVRPLIB `.vrp`.
    Cvrplib,
    /// A `scenario.toml` (depot H, deliveries and waypoints as jobs).
    Scenario,
}

/// The distance unit of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// The file's own integer units.
    Native,
    /// Millimetres internally, printed as metres with three decimals.
    Millimetre,
}

impl Unit {
    /// A length as printed after `length:`.
    pub fn show(self, v: i64) -> String {
        match self {
            Unit::Native => v.to_string(),
            Unit::Millimetre => format!("{:.3}", v as f64 / 1000.0),
        }
    }

    /// A length as a number in the printed unit.
    pub fn value(self, v: i64) -> f64 {
        match self {
            Unit::Native => v as f64,
            Unit::Millimetre => v as f64 / 1000.0,
        }
    }
}

/// A routing instance: the problem plus what is needed to print and fly it.
pub struct Instance {
    /// Instance name.
    pub name: String,
    /// Source format.
    pub format: Format,
    /// Per node, the label printed in routes (TSPLIB ids, colours, `H`, `wp3`).
    pub labels: Vec<String>,
    /// Per node, a position for left-to-right orders (none for pure matrices).
    pub coords: Vec<Option<[f64; 2]>>,
    /// The problem.
    pub problem: RouteProblem,
    /// Distance unit.
    pub unit: Unit,
    /// Scenario instances: per node, the mission locations flown (empty otherwise).
    pub stops: Vec<Vec<usize>>,
}

/// Load an instance: a `.toml` file is a scenario, anything else TSPLIB or CVRPLIB.
pub fn load_instance(file: &str, text: &str) -> Result<Instance, synth::Error> {
    if file.ends_with(".toml") {
        parse_scenario_instance(file, text).map(|x| x.1)
    } else {
        parse_tsplib(file, text)
    }
}

/// The methods of `dcs route --method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The symbolic optimal controller ([`solve_dcs`]).
    Dcs,
    /// A seeded random order.
    Random,
    /// Customers by increasing x coordinate.
    LeftToRight,
    /// Genetic algorithm.
    Ga,
    /// Ant colony optimization.
    Aco,
}

impl Method {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Dcs => "dcs",
            Method::Random => "random",
            Method::LeftToRight => "left-to-right",
            Method::Ga => "ga",
            Method::Aco => "aco",
        }
    }
}

/// Facts about a symbolic solve.
#[derive(Clone, Debug, PartialEq)]
pub struct DcsFacts {
    /// Seconds building and synthesizing the model.
    pub synth_seconds: f64,
    /// BDD nodes of the controller.
    pub bdd_nodes: usize,
    /// Peak memory, when measured.
    pub peak_bytes: Option<u64>,
}

/// A checked solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// Routes (node indices, each from the depot back to the depot).
    pub routes: Vec<Vec<usize>>,
    /// Total length, recomputed by the checker.
    pub length: i64,
    /// Wall-clock seconds of the method.
    pub seconds: f64,
    /// For the symbolic method.
    pub dcs: Option<DcsFacts>,
}

/// Why a method gave no solution.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The symbolic method failed or is unavailable.
    #[error(transparent)]
    Dcs(#[from] RouteError),
    /// No order found that fits the fleet and capacity.
    #[error("no feasible routes found: the customers do not fit into the fleet with this method")]
    Infeasible,
    /// A method returned routes the checker rejects (a bug in that method).
    #[error("the {method} method returned invalid routes: {violation}")]
    Invalid {
        /// The method.
        method: &'static str,
        /// What is wrong.
        violation: RouteViolation,
    },
}

/// Run `method` on the problem; every result passes [`check_routes`].
pub fn solve(
    p: &RouteProblem,
    coords: &[Option<[f64; 2]>],
    method: Method,
    meta: Meta,
    budget: synth::Budget,
) -> Result<Solved, SolveError> {
    let t = Instant::now();
    let (routes, claimed, dcs) = if method == Method::Dcs {
        let r = solve_dcs(p, budget)?;
        let facts = DcsFacts {
            synth_seconds: r.synth_seconds,
            bdd_nodes: r.bdd_nodes,
            peak_bytes: r.peak_bytes,
        };
        (r.routes, r.length, Some(facts))
    } else {
        let s = heur::Split::new(p);
        let tour = match method {
            Method::Random => heur::random_tour(&s, meta.seed),
            Method::LeftToRight => heur::left_to_right(&s, coords),
            Method::Ga => heur::genetic(&s, meta),
            _ => heur::ant_colony(&s, meta),
        };
        let (routes, len) = s.routes(&tour).ok_or(SolveError::Infeasible)?;
        (routes, len, None)
    };
    let seconds = t.elapsed().as_secs_f64();
    let length = check_routes(p, &routes, Some(claimed)).map_err(|v| SolveError::Invalid {
        method: method.name(),
        violation: v,
    })?;
    Ok(Solved {
        routes,
        length,
        seconds,
        dcs,
    })
}

/// Peak resident memory of this process (`VmHWM`), where the OS reports it.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

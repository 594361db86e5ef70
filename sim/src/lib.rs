//! # dcs-sim: quadcopters and UAV missions in the loop
//!
//! The open replacement of the paper's Simscape platform:
//!
//! - [`plant`](Dynamics): the small-angle model (Equations 1-6) and the full nonlinear
//!   rigid-body model, integrated with fixed-step RK4 ([`rk4`], [`derivative`]).
//! - [`parse_scenario`]: `scenario.toml` files (arena, UAVs, boxes, targets, waypoints,
//!   wind, plant and controller parameters), errors with `file:line:col`.
//! - [`mission_text`], [`manager_text`] and [`AxisSpec::model_text`]: the generated `.ctrln`
//!   models, the mission manager for one and for several UAVs (the controller picks each
//!   UAV's next destination; mutual exclusion, no swaps, all delivered) and the per-axis
//!   controller (a sound abstraction: quantization, wind and lag are bounded inputs).
//! - [`simulate`]: the closed loop with seeded wind, counting safety violations on the
//!   continuous plant.
//! - [`route`]: route planning (`dcs route`): TSPLIB/CVRPLIB/scenario instances,
//!   baselines, the exact reference, the checker, the tables of the paper's Section 5.
//! - [`plot`]: top view with arrows, altitude and thrust against time (SVG or PNG).
//!
//! See docs/sim.md for the abstraction argument and measurements.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod control;
mod gen;
mod lag;
mod plant;
mod plot;
pub mod route;
mod run;
mod scenario;

pub use control::{
    AxisController, AxisMode, AxisState, AxisStep, Evaluator, MissionController, MissionView,
    SimError, SoftwareEvaluator, Synthesized,
};
pub use gen::{
    jobs, locations, manager_text, mission_text, plan_routes, routes_text, AxisSpec, Jobs,
    Locations,
};
pub use lag::{lag_bound, LagBound};
pub use plant::{
    derivative, derivative_nonlinear, derivative_small_angle, rk4, sin_cos, step_open, Actuation,
    Dynamics, Params, State, Trig,
};
pub use plot::plot;
pub use route::dcs::{
    routing_model, solve_dcs, solve_dcs_with, DcsRoute, Pruning, RouteError, RouteProblem,
};
pub use run::{
    axis_spec, mission_model, simulate, Controllers, SimOptions, SimResult, TraceRow, Violations,
};
pub use scenario::{parse_scenario, ControlParams, Item, ManagerKind, Scenario, Uav, Wind};

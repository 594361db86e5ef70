//! STUB of the symbolic routing method (`dcs route --method dcs`).
//!
//! The optimal-control work replaces this file wholesale; until then [`solve_dcs`] reports
//! [`RouteError::Unavailable`] so that callers (the CLI, the table generator) can be built
//! and their error paths tested.

/// A routing problem in integer distance units.
///
/// Node `depot` is where every route starts and ends; every other node is a customer to
/// visit exactly once. `dist[i][j]` is the cost of going from node `i` to node `j` (it may
/// be asymmetric). `demand[i]` is the load of customer `i` (0 for the depot); with a
/// `capacity`, the demands on one route must not exceed it. `vehicles` is the largest
/// number of routes (`None`: one route when there is no capacity, unlimited otherwise).
pub struct RouteProblem {
    /// Distance matrix, `n x n`.
    pub dist: Vec<Vec<i64>>,
    /// Index of the depot.
    pub depot: usize,
    /// Demand per node.
    pub demand: Vec<i64>,
    /// Vehicle capacity.
    pub capacity: Option<i64>,
    /// Largest number of routes.
    pub vehicles: Option<usize>,
}

/// The routes the synthesized optimal controller drives in closed loop.
pub struct DcsRoute {
    /// Routes as node indices, each starting and ending at the depot.
    pub routes: Vec<Vec<usize>>,
    /// Total length in the problem's units.
    pub length: i64,
    /// Seconds spent building and synthesizing the model.
    pub synth_seconds: f64,
    /// BDD nodes of the optimal controller.
    pub bdd_nodes: usize,
    /// Peak memory during synthesis, when measured.
    pub peak_bytes: Option<u64>,
}

/// Why the symbolic method gave no route.
#[derive(Debug, thiserror::Error)]
pub enum RouteError {
    /// The method is not built in yet.
    #[error("the dcs routing method is not available yet (optimal control is not merged)")]
    Unavailable,
}

/// Synthesize the optimal routing controller for `p` and run it in closed loop.
pub fn solve_dcs(p: &RouteProblem, budget: synth::Budget) -> Result<DcsRoute, RouteError> {
    let _ = (p, budget);
    Err(RouteError::Unavailable)
}

//! The independent route checker: every customer exactly once, every route from the
//! depot back to the depot, capacity and fleet size respected, and the length recomputed
//! from the matrix. It shares no code with the solvers.

use super::dcs::RouteProblem;

/// Why a set of routes is not a solution.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RouteViolation {
    /// A route does not start or end at the depot, or is too short to.
    #[error("route {route} does not start and end at the depot")]
    NotClosed {
        /// Route number (1-based).
        route: usize,
    },
    /// The depot inside a route.
    #[error("route {route} passes through the depot")]
    DepotInside {
        /// Route number (1-based).
        route: usize,
    },
    /// A route with no customer.
    #[error("route {route} visits no customer")]
    Empty {
        /// Route number (1-based).
        route: usize,
    },
    /// A node index outside the instance.
    #[error("route {route} names node index {node}, but the instance has {n} nodes")]
    NoSuchNode {
        /// Route number (1-based).
        route: usize,
        /// The bad index.
        node: usize,
        /// Number of nodes.
        n: usize,
    },
    /// A customer visited twice.
    #[error("customer index {node} is visited more than once")]
    Twice {
        /// The customer.
        node: usize,
    },
    /// A customer never visited.
    #[error("customer index {node} is never visited")]
    Missing {
        /// The customer.
        node: usize,
    },
    /// Too much load on one route.
    #[error("route {route} carries {load}, more than the capacity {capacity}")]
    Overload {
        /// Route number (1-based).
        route: usize,
        /// Its load.
        load: i64,
        /// The capacity.
        capacity: i64,
    },
    /// More routes than vehicles.
    #[error("{routes} routes but only {vehicles} vehicle(s)")]
    Fleet {
        /// Number of routes.
        routes: usize,
        /// Vehicles allowed.
        vehicles: usize,
    },
    /// The claimed length is not the length of the routes.
    #[error("claimed length {claimed}, but the routes are {actual} long")]
    Length {
        /// What the solver said.
        claimed: i64,
        /// What the matrix says.
        actual: i64,
    },
}

/// Check `routes` (node indices, each from the depot back to the depot) against the
/// problem; returns the recomputed total length. With `claimed`, the length must match.
///
/// Fleet: at most `vehicles` routes; without `vehicles`, one route when there is no
/// capacity (a TSP tour) and any number otherwise.
pub fn check_routes(
    p: &RouteProblem,
    routes: &[Vec<usize>],
    claimed: Option<i64>,
) -> Result<i64, RouteViolation> {
    let n = p.dist.len();
    let mut seen = vec![false; n];
    let mut total: i64 = 0;
    for (r, route) in routes.iter().enumerate() {
        let rn = r + 1;
        if route.len() < 2 || route.first() != Some(&p.depot) || route.last() != Some(&p.depot) {
            return Err(RouteViolation::NotClosed { route: rn });
        }
        if route.len() == 2 {
            return Err(RouteViolation::Empty { route: rn });
        }
        let mut load: i64 = 0;
        for &v in &route[1..route.len() - 1] {
            if v >= n {
                return Err(RouteViolation::NoSuchNode {
                    route: rn,
                    node: v,
                    n,
                });
            }
            if v == p.depot {
                return Err(RouteViolation::DepotInside { route: rn });
            }
            if seen[v] {
                return Err(RouteViolation::Twice { node: v });
            }
            seen[v] = true;
            load += p.demand.get(v).copied().unwrap_or(0);
        }
        if let Some(cap) = p.capacity {
            if load > cap {
                return Err(RouteViolation::Overload {
                    route: rn,
                    load,
                    capacity: cap,
                });
            }
        }
        for w in route.windows(2) {
            total += p
                .dist
                .get(w[0])
                .and_then(|row| row.get(w[1]))
                .copied()
                .unwrap_or(0);
        }
    }
    if let Some(v) = (0..n).find(|&v| v != p.depot && !seen[v]) {
        return Err(RouteViolation::Missing { node: v });
    }
    let allowed = match (p.vehicles, p.capacity) {
        (Some(k), _) => k,
        (None, None) => 1,
        (None, Some(_)) => usize::MAX,
    };
    if routes.len() > allowed {
        return Err(RouteViolation::Fleet {
            routes: routes.len(),
            vehicles: allowed,
        });
    }
    match claimed {
        Some(c) if c != total => Err(RouteViolation::Length {
            claimed: c,
            actual: total,
        }),
        _ => Ok(total),
    }
}

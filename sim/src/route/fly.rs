//! Fly given routes in the plant simulation: the per-axis controller and a mission
//! manager over those fixed routes (the route model of `dcs sim` for several UAVs, here
//! also for one), so a delivery order chosen by any method is measured as flown.

use super::Instance;
use crate::control::{AxisController, MissionController, SimError};
use crate::gen::{locations, routes_text};
use crate::run::{axis_spec, simulate, Controllers, SimOptions, SimResult};
use crate::scenario::Scenario;
use std::time::Instant;

/// Why routes could not be flown.
#[derive(Debug, thiserror::Error)]
pub enum FlyError {
    /// Building the controllers failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// More routes than UAVs.
    #[error("{routes} routes but the scenario has {uavs} UAV(s)")]
    TooManyRoutes {
        /// Routes given.
        routes: usize,
        /// UAVs in the scenario.
        uavs: usize,
    },
    /// The instance is not the scenario's (a node without mission locations).
    #[error("node {node} of the route has no mission location in this scenario")]
    NotScenario {
        /// The node index.
        node: usize,
    },
}

/// The mission locations UAV `i` flies for `route` (instance nodes from the depot back).
fn locations_of(inst: &Instance, i: usize, route: &[usize]) -> Result<Vec<usize>, FlyError> {
    let mut locs = vec![i];
    for &v in route.iter().filter(|&&v| v != inst.problem.depot) {
        match inst.stops.get(v) {
            Some(s) => locs.extend_from_slice(s),
            None => return Err(FlyError::NotScenario { node: v }),
        }
    }
    locs.push(i);
    Ok(locs)
}

/// Fly `routes` (UAV `i` flies `routes[i]`; UAVs without a route stay on their pad) with
/// wind seed `seed`. Returns the run and the seconds spent synthesizing its controllers.
pub fn fly_routes(
    sc: &Scenario,
    inst: &Instance,
    routes: &[Vec<usize>],
    seed: u64,
) -> Result<(SimResult, f64), FlyError> {
    if routes.len() > sc.uavs.len() {
        return Err(FlyError::TooManyRoutes {
            routes: routes.len(),
            uavs: sc.uavs.len(),
        });
    }
    let t = Instant::now();
    let mut plan = Vec::new();
    for i in 0..sc.uavs.len() {
        let r = routes.get(i).map(|r| r.as_slice()).unwrap_or(&[]);
        plan.push(locations_of(inst, i, r)?);
    }
    let loc = locations(sc);
    let boxes = (0..loc.points.len())
        .map(|l| (l >= loc.box0 && l < loc.target0).then(|| l - loc.box0))
        .collect();
    let axis = AxisController::new(axis_spec(sc))?;
    let mission = MissionController::with_routes(&routes_text(sc, &plan), plan, boxes)?;
    let mut ctl = Controllers {
        axis,
        mission,
        synthesis_s: t.elapsed().as_secs_f64(),
    };
    let opt = SimOptions {
        seed,
        ..SimOptions::default()
    };
    let res = simulate(sc, &mut ctl, &opt, &mut |_| {});
    Ok((res, ctl.synthesis_s))
}

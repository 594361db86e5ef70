//! Routing instances from `scenario.toml`: the depot is the home point H; every box is a
//! job "fly to the box, carry it to the target of its colour", every waypoint a job
//! "fly there". Node `i > 0` is job `i - 1`: boxes first, then waypoints (file order).
//!
//! `dist[i][j]` is the length of job `i` (box to target; 0 for a waypoint and the depot)
//! plus the leg from its end to the start of job `j`, in millimetres, each straight leg
//! rounded on its own; so the sum along a route is the horizontal path the mission flies
//! (take-off, landing and the plant's overshoot come on top in the simulation).

use super::dcs::RouteProblem;
use super::{Format, Instance, Unit};
use crate::gen::locations;
use crate::scenario::{parse_scenario, Scenario};
use synth::Error;

fn leg_mm(a: [f64; 2], b: [f64; 2]) -> i64 {
    ((a[0] - b[0]).hypot(a[1] - b[1]) * 1000.0).round() as i64
}

/// A job: label, start point, end point, the mission locations flown.
type Job = (String, [f64; 2], [f64; 2], Vec<usize>);

/// The routing instance of a parsed scenario.
pub fn scenario_instance(sc: &Scenario) -> Instance {
    let loc = locations(sc);
    // (label, start point, end point, mission locations flown)
    let mut jobs: Vec<Job> = vec![("H".to_string(), sc.home, sc.home, vec![0])];
    for (b, item) in sc.boxes.iter().enumerate() {
        let t = sc
            .targets
            .iter()
            .position(|t| t.color == item.color)
            .unwrap_or(0);
        let end = sc.targets.get(t).map(|t| t.pos).unwrap_or(item.pos);
        jobs.push((
            item.color.clone(),
            item.pos,
            end,
            vec![loc.box0 + b, loc.target0 + t],
        ));
    }
    for (w, p) in sc.waypoints.iter().enumerate() {
        jobs.push((format!("wp{}", w + 1), *p, *p, vec![loc.waypoint0 + w]));
    }
    let n = jobs.len();
    let dist: Vec<Vec<i64>> = jobs
        .iter()
        .enumerate()
        .map(|(i, a)| {
            jobs.iter()
                .enumerate()
                .map(|(j, b)| {
                    if i == j {
                        0
                    } else {
                        leg_mm(a.1, a.2) + leg_mm(a.2, b.1)
                    }
                })
                .collect()
        })
        .collect();
    let mut demand = vec![1; n];
    if let Some(d) = demand.first_mut() {
        *d = 0;
    }
    Instance {
        name: sc.name.clone(),
        format: Format::Scenario,
        labels: jobs.iter().map(|j| j.0.clone()).collect(),
        coords: jobs.iter().map(|j| Some(j.1)).collect(),
        stops: jobs.iter().map(|j| j.3.clone()).collect(),
        problem: RouteProblem {
            dist,
            depot: 0,
            demand,
            capacity: None,
            vehicles: Some(sc.uavs.len()),
        },
        unit: Unit::Millimetre,
    }
}

/// Parse a scenario file into its routing instance.
pub fn parse_scenario_instance(file: &str, text: &str) -> Result<(Scenario, Instance), Error> {
    let sc = parse_scenario(file, text)?;
    let inst = scenario_instance(&sc);
    Ok((sc, inst))
}

//! The closed loop: plant + synthesized axis controllers + mission manager, with seeded
//! wind, safety monitoring on the continuous state, and an optional trace.

use crate::control::{
    AxisController, AxisMode, AxisState, MissionController, SimError, Synthesized,
};
use crate::gen::{
    jobs, locations, manager_text, mission_text, plan_routes, routes_text, AxisSpec, Locations,
};
use crate::plant::{
    derivative_nonlinear, derivative_small_angle, rk4, Actuation, Dynamics, Params, State, Trig,
};
use crate::scenario::{ManagerKind, Scenario};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// Options of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Wind seed.
    pub seed: u64,
    /// Multiply the declared wind bound by this (1 = the declared bound).
    pub wind_scale: f64,
    /// Axis controller (the synthesized one, or the weakened one for tests).
    pub axis_mode: AxisMode,
    /// Record one trace row per tick and UAV.
    pub trace: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            seed: 0,
            wind_scale: 1.0,
            axis_mode: AxisMode::Bdd,
            trace: false,
        }
    }
}

/// One trace row (one tick, one UAV).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceRow {
    /// Control tick.
    pub tick: u64,
    /// Simulated time (s).
    pub time: f64,
    /// UAV index.
    pub uav: usize,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Altitude (m).
    pub z: f64,
    /// Velocity x (m/s).
    pub vx: f64,
    /// Velocity y (m/s).
    pub vy: f64,
    /// Velocity z (m/s).
    pub vz: f64,
    /// Roll (rad).
    pub phi: f64,
    /// Pitch (rad).
    pub theta: f64,
    /// Yaw (rad).
    pub psi: f64,
    /// Thrust (N) at the start of the tick.
    pub u1: f64,
    /// Roll torque (N m).
    pub u2: f64,
    /// Pitch torque (N m).
    pub u3: f64,
    /// Yaw torque (N m).
    pub u4: f64,
    /// Mission destination (location name).
    pub target: String,
    /// Carried box colour, or empty.
    pub carrying: String,
    /// Command levels of the x, y, z axis controllers.
    pub k: [i64; 3],
    /// Reference point (m).
    pub reference: [f64; 3],
}

/// Violations by kind (counted per tick and UAV, or per tick and pair).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Violations {
    /// An axis speed above the model's bound (plus half a cell).
    pub speed: u64,
    /// Altitude outside the settled band of the UAV's layer.
    pub altitude_band: u64,
    /// Two UAVs closer than the separation distance.
    pub separation: u64,
    /// Outside the arena or above the ceiling.
    pub arena: u64,
    /// A safety conjunct of the mission model failed (discrete).
    pub mission: u64,
}

impl Violations {
    /// Sum over every kind.
    pub fn total(&self) -> u64 {
        self.speed + self.altitude_band + self.separation + self.arena + self.mission
    }
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimResult {
    /// Scenario name.
    pub scenario: String,
    /// Every box delivered, every waypoint visited, every UAV back over its pad.
    pub mission_complete: bool,
    /// Violations of the safety invariant on the continuous plant (sum of `violations`).
    pub safety_violations: u64,
    /// By kind.
    pub violations: Violations,
    /// Ticks where a measured step left the axis model's error bounds.
    pub abstraction_misses: u64,
    /// Re-targets refused because the new state was outside the winning region.
    pub retarget_refusals: u64,
    /// Total horizontal-and-vertical path length (m).
    pub path_length_m: f64,
    /// Per UAV (m).
    pub path_length_per_uav_m: Vec<f64>,
    /// Control ticks simulated.
    pub ticks: u64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Controller kind.
    pub controller: String,
    /// Controller evaluation time per tick (all UAVs, axis and mission controllers), ns.
    pub ns_per_tick: f64,
    /// Delivery order: (UAV, box colour) in delivery order.
    pub deliveries: Vec<(usize, String)>,
    /// Wind seed.
    pub seed: u64,
    /// The recorded trace (empty unless asked for).
    #[serde(skip)]
    pub trace: Vec<TraceRow>,
}

/// The synthesized controllers of a scenario, reusable across runs.
#[derive(Debug)]
pub struct Controllers {
    /// The per-axis controller.
    pub axis: AxisController,
    /// The mission manager.
    pub mission: MissionController,
    /// Seconds spent generating and synthesizing both.
    pub synthesis_s: f64,
}

/// The axis model's numbers for a scenario: the disturbance bound is the wind force over
/// the mass, plus the attitude loop's lag computed by [`lag_bound`](crate::lag_bound),
/// plus the scenario's extra `lag_margin` (0 by default).
pub fn axis_spec(sc: &Scenario) -> AxisSpec {
    let c = &sc.control;
    let rv = c.accel_step * c.dt;
    let rp = c.rp();
    let lead = (c.lead / rp).round() as i64;
    AxisSpec {
        dt: c.dt,
        accel_step: c.accel_step,
        levels: c.levels,
        rate: c.max_jump,
        vmax: (c.vmax / rv).floor() as i64,
        pmax: lead + lead / 2 + 8,
        start: lead,
        arrive: c.arrive_raw(),
        band: c.band_raw(),
        ev: 1,
        ep: 2,
        disturbance: 0.0,
    }
    .with_disturbance(sc.wind.bound / sc.plant.m + crate::lag::lag_bound(sc).accel + c.lag_margin)
}

/// The mission model text `dcs sim` synthesizes for a scenario (`[manager] kind`): the
/// free manager ([`mission_text`] for one UAV, [`manager_text`] for several) or the
/// fixed-route scheduler ([`routes_text`] over [`plan_routes`]).
pub fn mission_model(sc: &Scenario) -> String {
    match (sc.manager, sc.uavs.len()) {
        (ManagerKind::Free, 1) => mission_text(sc),
        (ManagerKind::Free, _) => manager_text(sc),
        (ManagerKind::Routes, _) => routes_text(sc, &plan_routes(sc)),
    }
}

impl Controllers {
    /// Generate and synthesize the scenario's controllers.
    pub fn new(sc: &Scenario) -> Result<Self, SimError> {
        Self::new_with(sc, &mut |_, syn| Ok(syn))
    }

    /// [`Controllers::new`], handing each synthesized controller (`"axis"`, then
    /// `"mission"`) to `prepare` before it goes into the loop (`dcs-cosim` lowers them to
    /// RTL there).
    pub fn new_with(
        sc: &Scenario,
        prepare: &mut dyn FnMut(&str, Synthesized) -> Result<Synthesized, SimError>,
    ) -> Result<Self, SimError> {
        let t = Instant::now();
        let spec = axis_spec(sc);
        let syn = prepare("axis", Synthesized::build("axis", &spec.model_text())?)?;
        let axis = AxisController::from_synthesized(spec, syn)?;
        let syn = prepare(
            "mission",
            Synthesized::build("mission", &mission_model(sc))?,
        )?;
        let mission = match (sc.manager, sc.uavs.len()) {
            (ManagerKind::Free, 1) => MissionController::free(syn, 1)?,
            (ManagerKind::Free, n) => MissionController::manager(syn, jobs(sc), n)?,
            (ManagerKind::Routes, _) => {
                let routes = plan_routes(sc);
                let loc = locations(sc);
                let boxes = (0..loc.points.len())
                    .map(|l| (l >= loc.box0 && l < loc.target0).then(|| l - loc.box0))
                    .collect();
                MissionController::routes(syn, routes, boxes)?
            }
        };
        Ok(Controllers {
            axis,
            mission,
            synthesis_s: t.elapsed().as_secs_f64(),
        })
    }
}

struct Uav {
    s: State,
    axes: [AxisState; 3],
    /// Reference on the grid (raw, world).
    reference: [i64; 3],
    k: [i64; 3],
    u: Actuation,
    force: Vector3<f64>,
    next_gust: f64,
    path: f64,
    layer: i64,
}

/// What the attitude loop tracks during one control period: the attitude references and
/// the vertical acceleration, all constant over the period (computed once per tick).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Command {
    /// Roll reference (rad).
    pub(crate) phi_ref: f64,
    /// Pitch reference (rad).
    pub(crate) theta_ref: f64,
    /// Commanded vertical acceleration (m/s²).
    pub(crate) az: f64,
}

impl Command {
    pub(crate) fn new(dynamics: Dynamics, g: f64, acc: &Vector3<f64>) -> Command {
        let (phi_ref, theta_ref) = match dynamics {
            Dynamics::SmallAngle => (-acc.y / g, acc.x / g),
            Dynamics::Nonlinear => {
                let f = Vector3::new(acc.x, acc.y, acc.z + g);
                let n = f.norm().max(1e-9);
                ((-f.y / n).clamp(-1.0, 1.0).asin(), f.x.atan2(f.z))
            }
        };
        Command {
            phi_ref,
            theta_ref,
            az: acc.z,
        }
    }
}

/// The attitude loop (critically damped PD, natural frequency `omega`) and the thrust
/// for the commanded vertical acceleration, through the rotor limits. `tilt` is
/// `cos φ cos θ` (1 for the small-angle model).
#[inline]
fn actuate(prm: &Params, omega: f64, cmd: &Command, s: &State, tilt: f64) -> Actuation {
    let w2 = omega * omega;
    let d = 2.0 * omega;
    let u = Actuation {
        u1: prm.m * (prm.g + cmd.az) / tilt.max(0.5),
        u2: prm.ix * (w2 * (cmd.phi_ref - s.eta.x) - d * s.w.x),
        u3: prm.iy * (w2 * (cmd.theta_ref - s.eta.y) - d * s.w.y),
        u4: prm.iz * (w2 * (0.0 - s.eta.z) - d * s.w.z),
    };
    u.saturate(prm)
}

/// The closed-loop vector field: attitude loop and plant, the trigonometry done once.
#[inline]
pub(crate) fn closed_loop_field(
    dynamics: Dynamics,
    prm: &Params,
    omega: f64,
    cmd: &Command,
    s: &State,
    force: &Vector3<f64>,
) -> (State, Actuation) {
    match dynamics {
        Dynamics::SmallAngle => {
            let u = actuate(prm, omega, cmd, s, 1.0);
            (derivative_small_angle(prm, s, &u, force), u)
        }
        Dynamics::Nonlinear => {
            let t = Trig::of(&s.eta);
            let u = actuate(prm, omega, cmd, s, t.phi.1 * t.theta.1);
            (derivative_nonlinear(prm, s, &t, &u, force), u)
        }
    }
}

fn snap(x: f64, r: f64) -> i64 {
    (x / r).round() as i64
}

/// Run the closed loop once. `progress` is called every 100 ticks with the simulated time.
pub fn simulate(
    sc: &Scenario,
    ctl: &mut Controllers,
    opt: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> SimResult {
    let spec = ctl.axis.spec.clone();
    let (rp, rv) = (spec.rp(), spec.rv());
    let dt = sc.control.dt;
    let h = dt / sc.control.substeps as f64;
    let prm = sc.plant;
    let loc: Locations = locations(sc);
    let loc_raw: Vec<[i64; 2]> = loc
        .points
        .iter()
        .map(|(_, x, y)| [snap(*x, rp), snap(*y, rp)])
        .collect();
    let n = sc.uavs.len();
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let wind = sc.wind.bound * opt.wind_scale;
    let mut uavs: Vec<Uav> = sc
        .uavs
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let start = loc_raw.get(i).copied().unwrap_or([0, 0]);
            let s = State {
                p: Vector3::new(start[0] as f64 * rp, start[1] as f64 * rp, 0.0),
                ..State::default()
            };
            Uav {
                s,
                axes: [AxisState::default(); 3],
                reference: [start[0], start[1], 0],
                k: [0; 3],
                u: Actuation::default(),
                force: Vector3::zeros(),
                next_gust: 0.0,
                path: 0.0,
                layer: snap(u.altitude, rp),
            }
        })
        .collect();
    ctl.mission.reset();
    let mut a_axis = ctl.axis.synthesized().packed();
    let mut viol = Violations::default();
    let mut misses = 0u64;
    let mut refusals = 0u64;
    let mut ctl_ns: u128 = 0;
    let mut trace = Vec::new();
    let mut deliveries = Vec::new();
    let max_ticks = (sc.max_time / dt).ceil() as u64;
    let mut tick = 0u64;
    let mut complete = false;
    let speed_lim = (spec.vmax as f64 + 0.5) * rv;
    let band_lim = (spec.band as f64 + 0.5) * rp;
    let cruise = sc.control.vmax * 0.75 * dt / rp;
    let names: Vec<String> = loc.points.iter().map(|p| p.0.clone()).collect();
    let colours: Vec<String> = sc.boxes.iter().map(|b| b.color.clone()).collect();
    let mut arrived = vec![false; n];
    let mut view = ctl.mission.view();
    let mut after = view.clone();
    while tick < max_ticks {
        let time = tick as f64 * dt;
        let airborne = uavs
            .iter()
            .all(|u| u.reference[2] == u.layer && u.axes[2].settled);
        // Safety monitoring on the continuous state, at the sampling instant.
        for u in &uavs {
            if u.s.v.iter().any(|c| c.abs() > speed_lim) {
                viol.speed += 1;
            }
            if u.reference[2] == u.layer
                && u.axes[2].settled
                && (u.s.p.z - u.layer as f64 * rp).abs() > band_lim
            {
                viol.altitude_band += 1;
            }
            let p = u.s.p;
            if p.x < 0.0 || p.y < 0.0 || p.x > sc.size[0] || p.y > sc.size[1] || p.z > sc.ceiling {
                viol.arena += 1;
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                if (uavs[i].s.p - uavs[j].s.p).norm() < sc.separation {
                    viol.separation += 1;
                }
            }
        }
        if opt.trace {
            for (i, u) in uavs.iter().enumerate() {
                let load = view.load.get(i).copied().unwrap_or(0);
                trace.push(TraceRow {
                    tick,
                    time,
                    uav: i,
                    x: u.s.p.x,
                    y: u.s.p.y,
                    z: u.s.p.z,
                    vx: u.s.v.x,
                    vy: u.s.v.y,
                    vz: u.s.v.z,
                    phi: u.s.eta.x,
                    theta: u.s.eta.y,
                    psi: u.s.eta.z,
                    u1: u.u.u1,
                    u2: u.u.u2,
                    u3: u.u.u3,
                    u4: u.u.u4,
                    target: view
                        .dst
                        .get(i)
                        .and_then(|d| names.get(*d))
                        .cloned()
                        .unwrap_or_default(),
                    carrying: if load == 0 {
                        String::new()
                    } else {
                        colours.get(load - 1).cloned().unwrap_or_default()
                    },
                    k: u.k,
                    reference: [
                        u.reference[0] as f64 * rp,
                        u.reference[1] as f64 * rp,
                        u.reference[2] as f64 * rp,
                    ],
                });
            }
        }
        if ctl.mission.done() && view.pos.iter().zip(&view.dst).all(|(p, d)| p == d) {
            complete = true;
            break;
        }
        // Controllers: axis controllers of every UAV, then the mission manager.
        let t0 = Instant::now();
        for u in uavs.iter_mut() {
            if u.s.p.z <= 0.0 && u.s.v.z <= 0.0 {
                // On the ground the ground reaction, not the command, set the vertical
                // motion: the z axis restarts from the measurement with no command acting
                // (an initial state of the model, so it is winning).
                let err = u.s.p.z - u.reference[2] as f64 * rp;
                ctl.axis.grounded(&mut u.axes[2], err);
            }
            for ax in 0..3 {
                let err = u.s.p[ax] - u.reference[ax] as f64 * rp;
                let r = ctl
                    .axis
                    .step(&mut u.axes[ax], err, u.s.v[ax], opt.axis_mode, &mut a_axis);
                u.k[ax] = r.k;
                if r.miss {
                    misses += 1;
                }
            }
        }
        for (i, u) in uavs.iter().enumerate() {
            let moving = view.pos[i] != view.dst[i];
            let goal = loc_raw.get(view.dst[i]).copied().unwrap_or([0, 0]);
            arrived[i] = airborne
                && moving
                && u.reference[0] == goal[0]
                && u.reference[1] == goal[1]
                && u.axes[0].settled
                && u.axes[1].settled;
        }
        if !ctl.mission.step(&arrived) {
            viol.mission += 1;
        }
        ctl.mission.view_into(&mut after);
        ctl_ns += t0.elapsed().as_nanos();
        if ctl.axis.halted() || ctl.mission.halted() {
            // A checking evaluator (lockstep) found a mismatch: stop after this tick.
            tick += 1;
            break;
        }
        for i in 0..n {
            if view.load[i] > 0 && after.load[i] != view.load[i] {
                deliveries.push((
                    i,
                    colours.get(view.load[i] - 1).cloned().unwrap_or_default(),
                ));
            }
        }
        // Guidance: move each reference towards its goal, keeping the axis states winning.
        for (i, u) in uavs.iter_mut().enumerate() {
            let goal_xy = if airborne {
                loc_raw.get(after.dst[i]).copied().unwrap_or([0, 0])
            } else {
                [u.reference[0], u.reference[1]]
            };
            let goal = [goal_xy[0], goal_xy[1], u.layer];
            let d: [f64; 3] = std::array::from_fn(|a| (goal[a] - u.reference[a]) as f64);
            let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            if len == 0.0 {
                continue;
            }
            let scale = (cruise / len).min(1.0);
            let mut frac = 1.0;
            for _ in 0..4 {
                let delta: [i64; 3] = d.map(|x| (x * scale * frac).round() as i64);
                let mut ok = true;
                let mut cand = u.axes;
                for a in 0..3 {
                    if delta[a] != 0 {
                        cand[a].p -= delta[a];
                        cand[a].settled = false;
                        if cand[a].p.abs() > spec.start || !ctl.axis.winning(&cand[a], &mut a_axis)
                        {
                            ok = false;
                        }
                    }
                }
                if ok {
                    u.axes = cand;
                    for (a, dl) in delta.iter().enumerate() {
                        u.reference[a] += dl;
                    }
                    break;
                }
                frac /= 2.0;
                if frac < 0.2 {
                    refusals += 1;
                }
            }
        }
        // Plant: substeps of RK4 with the attitude loop inside the vector field.
        for u in uavs.iter_mut() {
            if time >= u.next_gust {
                u.force = Vector3::new(
                    rng.gen_range(-1.0..=1.0),
                    rng.gen_range(-1.0..=1.0),
                    rng.gen_range(-1.0..=1.0),
                ) * wind;
                u.next_gust = time + sc.wind.gust_period * rng.gen_range(0.5..1.5);
            }
            let acc = Vector3::new(
                u.k[0] as f64 * spec.accel_step,
                u.k[1] as f64 * spec.accel_step,
                u.k[2] as f64 * spec.accel_step,
            );
            let cmd = Command::new(sc.dynamics, prm.g, &acc);
            let omega = sc.control.attitude_omega;
            let force = u.force;
            u.u = closed_loop_field(sc.dynamics, &prm, omega, &cmd, &u.s, &force).1;
            let p0 = u.s.p;
            for _ in 0..sc.control.substeps {
                u.s = rk4(&u.s, h, |x| {
                    closed_loop_field(sc.dynamics, &prm, omega, &cmd, x, &force).0
                });
                if u.s.p.z < 0.0 {
                    // Ground contact.
                    u.s.p.z = 0.0;
                    u.s.v.z = u.s.v.z.max(0.0);
                }
            }
            u.path += (u.s.p - p0).norm();
        }
        std::mem::swap(&mut view, &mut after);
        tick += 1;
        if tick % 100 == 0 {
            progress(tick as f64 * dt);
        }
    }
    let per: Vec<f64> = uavs.iter().map(|u| u.path).collect();
    SimResult {
        scenario: sc.name.clone(),
        mission_complete: complete,
        safety_violations: viol.total(),
        violations: viol,
        abstraction_misses: misses,
        retarget_refusals: refusals,
        path_length_m: per.iter().sum(),
        path_length_per_uav_m: per,
        ticks: tick,
        sim_time_s: tick as f64 * dt,
        controller: match opt.axis_mode {
            AxisMode::Bdd => ctl.axis.evaluator().to_string(),
            AxisMode::Weak => "weak".into(),
        },
        ns_per_tick: if tick == 0 {
            0.0
        } else {
            ctl_ns as f64 / tick as f64
        },
        deliveries,
        seed: opt.seed,
        trace,
    }
}

//! The attitude loop's lag as a computed disturbance bound.
//!
//! The axis models assume that the commanded acceleration `k·A` acts as a constant over
//! the whole control period. In the plant it does not: the attitude loop (a critically
//! damped PD loop inside the vector field) needs time to tilt the thrust. The difference
//! is a deterministic function of the command history, independent of position,
//! velocity and wind (the translational dynamics do not feed back into the attitude
//! loop, and wind is an external force at the centre of mass). So the deviation adds to
//! the wind's, and its worst case can be computed by flying every pair of consecutive
//! commands through the very integrator the simulation uses.
//!
//! [`lag_bound`] does that for every `(previous, current)` pair of commanded acceleration
//! vectors the rate limit allows (at most `(2K+1)^6` pairs), starting each period from the attitude settled at the
//! previous command, and records the worst velocity and position deviation per axis and
//! the worst attitude residual at the period's end. The residual (the previous transient
//! not yet died out) is added through the linear bound of a critically damped mode
//! (`docs/sim.md`), with a factor 2 on `g` for the nonlinear plant's thrust geometry.

use crate::plant::{rk4, Dynamics, State};
use crate::run::{closed_loop_field, Command};
use crate::scenario::Scenario;
use nalgebra::Vector3;

/// The worst deviation of one control period from the constant commanded acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagBound {
    /// Worst velocity deviation on any axis at the period's end (m/s).
    pub dv: f64,
    /// Worst position deviation on any axis at the period's end (m).
    pub dp: f64,
    /// Worst attitude residual at the period's end: angle (rad) and rate (rad/s).
    pub residual: (f64, f64),
    /// The constant disturbance acceleration (m/s²) that covers both deviations:
    /// `max(dv / dt, 2 dp / dt²)`, residual included.
    pub accel: f64,
}

/// Fly every pair of consecutive commands for one period without wind and return the
/// worst deviation from the ideal double integrator (see the module documentation).
pub fn lag_bound(sc: &Scenario) -> LagBound {
    let c = &sc.control;
    let prm = sc.plant;
    let dt = c.dt;
    let h = dt / c.substeps.max(1) as f64;
    let omega = c.attitude_omega;
    let k = c.levels;
    let mut cmds = Vec::new();
    for x in -k..=k {
        for y in -k..=k {
            for z in -k..=k {
                cmds.push([x, y, z]);
            }
        }
    }
    let accel = |l: &[i64; 3]| l.map(|x| x as f64 * c.accel_step).into();
    let zero = Vector3::zeros();
    let (mut dv, mut dp, mut ra, mut rr) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for prev in &cmds {
        let before = Command::new(sc.dynamics, prm.g, &accel(prev));
        let settled = State {
            eta: Vector3::new(before.phi_ref, before.theta_ref, 0.0),
            ..State::default()
        };
        for now in &cmds {
            if prev
                .iter()
                .zip(now)
                .any(|(a, b)| (a - b).abs() > c.max_jump)
            {
                continue; // the controller never jumps this far (the rate limit)
            }
            let acc: Vector3<f64> = accel(now);
            let cmd = Command::new(sc.dynamics, prm.g, &acc);
            let mut s = settled;
            for _ in 0..c.substeps {
                s = rk4(&s, h, |x| {
                    closed_loop_field(sc.dynamics, &prm, omega, &cmd, x, &zero).0
                });
            }
            for a in 0..3 {
                dv = dv.max((s.v[a] - acc[a] * dt).abs());
                dp = dp.max((s.p[a] - acc[a] * dt * dt / 2.0).abs());
            }
            ra = ra
                .max((s.eta.x - cmd.phi_ref).abs())
                .max((s.eta.y - cmd.theta_ref).abs())
                .max(s.eta.z.abs());
            rr = rr.max(s.w.amax());
        }
    }
    // A residual (δ, δ') of a critically damped mode decays as (δ + (δ' + ωδ)t)e^{-ωt};
    // its integral is at most (2|δ| + |δ'|/ω)/ω, and the acceleration it causes at most
    // g (small angle) or, generously, 2g (nonlinear) times the angle.
    let gain = match sc.dynamics {
        Dynamics::SmallAngle => prm.g,
        Dynamics::Nonlinear => 2.0 * prm.g,
    };
    let w = omega.max(1e-9);
    let dv_r = gain * (2.0 * ra + rr / w) / w;
    let dv = dv + dv_r;
    let dp = dp + dv_r * dt;
    LagBound {
        dv,
        dp,
        residual: (ra, rr),
        accel: (dv / dt).max(2.0 * dp / (dt * dt)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::parse_scenario;

    fn scenario(omega: f64, substeps: usize) -> Scenario {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/delivery5.toml");
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let mut sc = match parse_scenario(path, &text) {
            Ok(s) => s,
            Err(e) => panic!("delivery5: {e:?}"),
        };
        sc.control.attitude_omega = omega;
        sc.control.substeps = substeps;
        sc
    }

    /// The small-angle plant is linear: a jump J of the commanded acceleration gives the
    /// closed-form deviations of a critically damped step response, J∫(1+ωt)e^{-ωt} in
    /// velocity and its double integral in position. One level is small enough not to
    /// saturate the rotors; three levels do saturate them, so the bound grows faster than
    /// the jump.
    #[test]
    fn small_angle_matches_the_closed_form() {
        let mut sc = scenario(40.0, 200);
        sc.dynamics = Dynamics::SmallAngle;
        sc.control.max_jump = 1;
        let b = lag_bound(&sc);
        let (w, dt) = (40.0, sc.control.dt);
        let j = sc.control.accel_step;
        let e = (-w * dt).exp();
        let iv = (2.0 - (2.0 + w * dt) * e) / w;
        let ip = 2.0 * dt / w - 3.0 / (w * w) + (3.0 + w * dt) * e / (w * w);
        assert!(
            (b.dv - j * iv).abs() < 1e-6 * j,
            "dv {} vs {}",
            b.dv,
            j * iv
        );
        assert!(
            (b.dp - j * ip).abs() < 1e-6 * j,
            "dp {} vs {}",
            b.dp,
            j * ip
        );
        sc.control.max_jump = 3;
        let big = lag_bound(&sc);
        assert!(
            big.dv > 3.0 * b.dv && big.dp > 3.0 * b.dp,
            "{big:?} vs {b:?}"
        );
    }

    /// A faster attitude loop lags less; the bound is what the axis model adds.
    #[test]
    fn faster_loops_lag_less_and_the_spec_uses_the_bound() {
        let slow = lag_bound(&scenario(20.0, 20));
        let fast = lag_bound(&scenario(60.0, 20));
        assert!(fast.accel < slow.accel);
        let sc = scenario(60.0, 20);
        let spec = crate::axis_spec(&sc);
        let want = sc.wind.bound / sc.plant.m + fast.accel + sc.control.lag_margin;
        assert!((spec.disturbance - want).abs() < 1e-12);
    }
}

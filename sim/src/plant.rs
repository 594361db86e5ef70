//! The quadcopter plant: the paper's small-angle model (Equations 1-6) and the full
//! nonlinear rigid-body model, integrated with fixed-step RK4.
//!
//! State (12 numbers): position `p` (world, z up), velocity `v` (world), Euler angles
//! `eta = (phi, theta, psi)` (roll, pitch, yaw; ZYX convention) and body rates `w`.
//! Inputs: `u1` total thrust (N) along the body z axis, `u2, u3, u4` torques (N m) about
//! the body x, y, z axes, plus an external force (wind, world frame, N).
//!
//! Small-angle model (paper): `x'' = g theta`, `y'' = -g phi`, `z'' = -g + u1/m`,
//! `phi'' = u2/Ix`, `theta'' = u3/Iy`, `psi'' = u4/Iz` (here `w` holds the Euler-angle
//! rates), plus wind/m on the translational accelerations.
//!
//! Nonlinear model: `p' = v`, `v' = R(eta) (0,0,u1)/m - g e_z + F/m`,
//! `eta' = W(eta)^-1 w`, `I w' = tau - w x I w`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Physical parameters of one quadcopter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Mass (kg).
    pub m: f64,
    /// Gravity (m/s²).
    pub g: f64,
    /// Moment of inertia about the body x axis (kg m²).
    pub ix: f64,
    /// Moment of inertia about the body y axis (kg m²).
    pub iy: f64,
    /// Moment of inertia about the body z axis (kg m²).
    pub iz: f64,
    /// Arm length: rotor distance from the centre (m).
    pub arm: f64,
    /// Largest thrust one rotor can give (N); the smallest is 0.
    pub rotor_max: f64,
    /// Yaw torque per newton of rotor thrust (m).
    pub yaw_coeff: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            m: 1.2,
            g: 9.81,
            ix: 0.0123,
            iy: 0.0123,
            iz: 0.0224,
            arm: 0.23,
            rotor_max: 6.0,
            yaw_coeff: 0.016,
        }
    }
}

/// Which equations of motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Dynamics {
    /// The paper's linearised model, Equations 1-6.
    SmallAngle,
    /// Full rigid-body dynamics with Euler angles.
    #[default]
    Nonlinear,
}

/// The 12-dimensional state of one quadcopter.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// Position (m), world frame, z up.
    pub p: Vector3<f64>,
    /// Velocity (m/s), world frame.
    pub v: Vector3<f64>,
    /// Euler angles (rad): roll, pitch, yaw.
    pub eta: Vector3<f64>,
    /// Body rates (rad/s); for the small-angle model, the Euler-angle rates.
    pub w: Vector3<f64>,
}

impl State {
    fn axpy(&self, h: f64, d: &State) -> State {
        State {
            p: self.p + d.p * h,
            v: self.v + d.v * h,
            eta: self.eta + d.eta * h,
            w: self.w + d.w * h,
        }
    }

    /// Mechanical energy: kinetic (translation and rotation) plus potential (J).
    pub fn energy(&self, prm: &Params) -> f64 {
        let inertia = Vector3::new(prm.ix, prm.iy, prm.iz);
        0.5 * prm.m * self.v.norm_squared()
            + 0.5 * self.w.component_mul(&self.w).dot(&inertia)
            + prm.m * prm.g * self.p.z
    }
}

/// Actuator values for one instant: thrust and torques.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Actuation {
    /// Total thrust (N).
    pub u1: f64,
    /// Roll torque (N m).
    pub u2: f64,
    /// Pitch torque (N m).
    pub u3: f64,
    /// Yaw torque (N m).
    pub u4: f64,
}

impl Actuation {
    /// Enforce the rotor limits: solve the "+" mixer for the four rotor thrusts, clamp each
    /// to `[0, rotor_max]` and return the thrust and torques they really give.
    pub fn saturate(self, prm: &Params) -> Actuation {
        let l = prm.arm.max(1e-9);
        let k = prm.yaw_coeff.max(1e-9);
        // u1 = f1+f2+f3+f4, u2 = l (f4 - f2), u3 = l (f3 - f1), u4 = k (f1 - f2 + f3 - f4).
        let q = self.u1 / 4.0;
        let f = [
            q - self.u3 / (2.0 * l) + self.u4 / (4.0 * k),
            q - self.u2 / (2.0 * l) - self.u4 / (4.0 * k),
            q + self.u3 / (2.0 * l) + self.u4 / (4.0 * k),
            q + self.u2 / (2.0 * l) - self.u4 / (4.0 * k),
        ]
        .map(|x| x.clamp(0.0, prm.rotor_max));
        Actuation {
            u1: f[0] + f[1] + f[2] + f[3],
            u2: l * (f[3] - f[1]),
            u3: l * (f[2] - f[0]),
            u4: k * (f[0] - f[1] + f[2] - f[3]),
        }
    }
}

/// Sines and cosines of the Euler angles, computed once per evaluation of the vector field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    /// `(sin, cos)` of roll.
    pub phi: (f64, f64),
    /// `(sin, cos)` of pitch.
    pub theta: (f64, f64),
    /// `(sin, cos)` of yaw.
    pub psi: (f64, f64),
}

impl Trig {
    /// The sines and cosines of `eta`.
    #[inline]
    pub fn of(eta: &Vector3<f64>) -> Trig {
        Trig {
            phi: sin_cos(eta.x),
            theta: sin_cos(eta.y),
            psi: sin_cos(eta.z),
        }
    }
}

/// `(sin x, cos x)`. For `|x| <= 1/2` (every attitude the controllers fly) the Taylor
/// series to degree 19/18, whose remainder is below `0.5^20 / 20! < 4e-25`, far under one
/// ulp: as exact as the library call and several times faster. Larger angles use it.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.5 {
        return x.sin_cos();
    }
    // sin x = x (1 - x²/(2·3) (1 - x²/(4·5) (1 - ...))), cos x likewise with (1·2), (3·4).
    const SIN: [f64; 9] = [
        1.0 / 6.0,
        1.0 / 20.0,
        1.0 / 42.0,
        1.0 / 72.0,
        1.0 / 110.0,
        1.0 / 156.0,
        1.0 / 210.0,
        1.0 / 272.0,
        1.0 / 342.0,
    ];
    const COS: [f64; 9] = [
        1.0 / 2.0,
        1.0 / 12.0,
        1.0 / 30.0,
        1.0 / 56.0,
        1.0 / 90.0,
        1.0 / 132.0,
        1.0 / 182.0,
        1.0 / 240.0,
        1.0 / 306.0,
    ];
    let x2 = x * x;
    let mut s = 1.0;
    let mut c = 1.0;
    for (a, b) in SIN.iter().zip(&COS).rev() {
        s = 1.0 - x2 * a * s;
        c = 1.0 - x2 * b * c;
    }
    (x * s, c)
}

/// Time derivative of the state under the given actuation and external force.
pub fn derivative(
    dynamics: Dynamics,
    prm: &Params,
    s: &State,
    u: &Actuation,
    force: &Vector3<f64>,
) -> State {
    match dynamics {
        Dynamics::SmallAngle => derivative_small_angle(prm, s, u, force),
        Dynamics::Nonlinear => derivative_nonlinear(prm, s, &Trig::of(&s.eta), u, force),
    }
}

/// The small-angle vector field (Equations 1-6 plus wind).
#[inline]
pub fn derivative_small_angle(
    prm: &Params,
    s: &State,
    u: &Actuation,
    force: &Vector3<f64>,
) -> State {
    let ext = force / prm.m;
    State {
        p: s.v,
        v: Vector3::new(
            prm.g * s.eta.y + ext.x,
            -prm.g * s.eta.x + ext.y,
            -prm.g + u.u1 / prm.m + ext.z,
        ),
        eta: s.w,
        w: Vector3::new(u.u2 / prm.ix, u.u3 / prm.iy, u.u4 / prm.iz),
    }
}

/// The rigid-body vector field, with the Euler angles' sines and cosines given.
#[inline]
pub fn derivative_nonlinear(
    prm: &Params,
    s: &State,
    t: &Trig,
    u: &Actuation,
    force: &Vector3<f64>,
) -> State {
    let ext = force / prm.m;
    let (sf, cf) = t.phi;
    let (st, ct) = t.theta;
    let (sp, cp) = t.psi;
    // Third column of R = Rz(psi) Ry(theta) Rx(phi).
    let r3 = Vector3::new(cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf);
    let acc = r3 * (u.u1 / prm.m) - Vector3::new(0.0, 0.0, prm.g) + ext;
    // Euler-angle rates from body rates (ZYX); singular at theta = ±90°, which
    // the controllers never approach (tilt stays below a few degrees).
    let ct_safe = if ct.abs() < 1e-9 { 1e-9 } else { ct };
    let tt = st / ct_safe;
    let (p, q, r) = (s.w.x, s.w.y, s.w.z);
    let eta_dot = Vector3::new(
        p + q * sf * tt + r * cf * tt,
        q * cf - r * sf,
        (q * sf + r * cf) / ct_safe,
    );
    // I w' = tau - w x I w, with I diagonal.
    let (ix, iy, iz) = (prm.ix, prm.iy, prm.iz);
    let w_dot = Vector3::new(
        (u.u2 - (iz - iy) * q * r) / ix,
        (u.u3 - (ix - iz) * r * p) / iy,
        (u.u4 - (iy - ix) * p * q) / iz,
    );
    State {
        p: s.v,
        v: acc,
        eta: eta_dot,
        w: w_dot,
    }
}

/// One classical RK4 step of length `h` of the ODE `s' = f(s)`.
pub fn rk4(s: &State, h: f64, mut f: impl FnMut(&State) -> State) -> State {
    let k1 = f(s);
    let k2 = f(&s.axpy(h / 2.0, &k1));
    let k3 = f(&s.axpy(h / 2.0, &k2));
    let k4 = f(&s.axpy(h, &k3));
    State {
        p: s.p + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * (h / 6.0),
        v: s.v + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * (h / 6.0),
        eta: s.eta + (k1.eta + (k2.eta + k3.eta) * 2.0 + k4.eta) * (h / 6.0),
        w: s.w + (k1.w + (k2.w + k3.w) * 2.0 + k4.w) * (h / 6.0),
    }
}

/// One RK4 step with constant (already saturated) actuation and external force.
pub fn step_open(
    dynamics: Dynamics,
    prm: &Params,
    s: &State,
    u: &Actuation,
    force: &Vector3<f64>,
    h: f64,
) -> State {
    rk4(s, h, |x| derivative(dynamics, prm, x, u, force))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1.0)
    }

    fn run(
        dynamics: Dynamics,
        s0: State,
        u: Actuation,
        f: Vector3<f64>,
        h: f64,
        n: usize,
    ) -> State {
        let prm = Params::default();
        let mut s = s0;
        for _ in 0..n {
            s = step_open(dynamics, &prm, &s, &u, &f, h);
        }
        s
    }

    #[test]
    fn series_sin_cos_matches_the_library() {
        let mut worst: f64 = 0.0;
        for i in -20_000..=20_000 {
            let x = i as f64 * 3e-5;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst error {worst:e}");
        assert_eq!(sin_cos(2.0), 2.0f64.sin_cos());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn free_fall_matches_closed_form() {
        let prm = Params::default();
        for dynamics in [Dynamics::SmallAngle, Dynamics::Nonlinear] {
            let s0 = State {
                p: Vector3::new(1.0, -2.0, 100.0),
                v: Vector3::new(0.5, 0.25, 3.0),
                ..State::default()
            };
            let t = 2.0;
            let s = run(
                dynamics,
                s0,
                Actuation::default(),
                Vector3::zeros(),
                0.01,
                200,
            );
            let z = 100.0 + 3.0 * t - 0.5 * prm.g * t * t;
            assert!(rel(s.p.z, z) < 1e-9, "{dynamics:?} z {} vs {z}", s.p.z);
            assert!(rel(s.v.z, 3.0 - prm.g * t) < 1e-9);
            assert!(rel(s.p.x, 1.0 + 0.5 * t) < 1e-9);
            assert!(rel(s.p.y, -2.0 + 0.25 * t) < 1e-9);
        }
    }

    #[test]
    fn constant_thrust_and_wind_match_closed_form() {
        let prm = Params::default();
        let u = Actuation {
            u1: 1.5 * prm.m * prm.g,
            ..Actuation::default()
        };
        let f = Vector3::new(0.3, -0.2, 0.0);
        for dynamics in [Dynamics::SmallAngle, Dynamics::Nonlinear] {
            let t = 3.0;
            let s = run(dynamics, State::default(), u, f, 0.02, 150);
            let az = u.u1 / prm.m - prm.g;
            assert!(rel(s.p.z, 0.5 * az * t * t) < 1e-9);
            assert!(rel(s.v.z, az * t) < 1e-9);
            assert!(rel(s.p.x, 0.5 * 0.3 / prm.m * t * t) < 1e-9);
            assert!(rel(s.p.y, -0.5 * 0.2 / prm.m * t * t) < 1e-9);
        }
    }

    #[test]
    fn constant_torque_matches_closed_form() {
        let prm = Params::default();
        // About one axis at a time, from rest: phi = tau/(2 I) t², exactly (no coupling).
        for axis in 0..3 {
            let mut u = Actuation {
                u1: prm.m * prm.g,
                ..Actuation::default()
            };
            let tau = 1e-3;
            let inertia = [prm.ix, prm.iy, prm.iz][axis];
            match axis {
                0 => u.u2 = tau,
                1 => u.u3 = tau,
                _ => u.u4 = tau,
            }
            for dynamics in [Dynamics::SmallAngle, Dynamics::Nonlinear] {
                let t = 0.5;
                let s = run(dynamics, State::default(), u, Vector3::zeros(), 0.005, 100);
                let ang = tau / (2.0 * inertia) * t * t;
                assert!(rel(s.eta[axis], ang) < 1e-9, "{dynamics:?} axis {axis}");
                assert!(rel(s.w[axis], tau / inertia * t) < 1e-9);
            }
        }
        // Small-angle x'' = g theta with theta = a t²/2: x = g a t⁴ / 24 (a quartic, which
        // RK4 integrates exactly up to rounding).
        let u = Actuation {
            u1: prm.m * prm.g,
            u3: 1e-3,
            ..Actuation::default()
        };
        let s = run(
            Dynamics::SmallAngle,
            State::default(),
            u,
            Vector3::zeros(),
            0.01,
            100,
        );
        let a = 1e-3 / prm.iy;
        let x = prm.g * a / 24.0;
        assert!(rel(s.p.x, x) < 1e-9, "{} vs {x}", s.p.x);
    }

    #[test]
    fn energy_is_conserved_without_thrust() {
        // Torque-free tumbling of an asymmetric body in free fall: translational plus
        // rotational kinetic energy plus potential energy stays constant.
        let prm = Params {
            ix: 0.01,
            iy: 0.02,
            iz: 0.03,
            ..Params::default()
        };
        let mut s = State {
            p: Vector3::new(0.0, 0.0, 50.0),
            v: Vector3::new(1.0, 0.0, 2.0),
            eta: Vector3::new(0.1, 0.2, 0.3),
            w: Vector3::new(0.3, 0.2, 0.5),
        };
        let e0 = s.energy(&prm);
        for _ in 0..1000 {
            s = step_open(
                Dynamics::Nonlinear,
                &prm,
                &s,
                &Actuation::default(),
                &Vector3::zeros(),
                1e-3,
            );
        }
        assert!(rel(s.energy(&prm), e0) < 1e-9, "{} vs {e0}", s.energy(&prm));
    }

    #[test]
    fn thrust_work_equals_energy_gain() {
        // Vertical thrust F through height dz does work F dz.
        let prm = Params::default();
        let u = Actuation {
            u1: 2.0 * prm.m * prm.g,
            ..Actuation::default()
        };
        let s0 = State::default();
        let s = run(Dynamics::Nonlinear, s0, u, Vector3::zeros(), 0.01, 300);
        let work = u.u1 * (s.p.z - s0.p.z);
        assert!(rel(s.energy(&prm) - s0.energy(&prm), work) < 1e-9);
    }

    #[test]
    fn mixer_saturates_and_is_exact_inside_limits() {
        let prm = Params::default();
        let u = Actuation {
            u1: 12.0,
            u2: 0.1,
            u3: -0.05,
            u4: 0.01,
        };
        let s = u.saturate(&prm);
        assert!(rel(s.u1, u.u1) < 1e-12 && rel(s.u2, u.u2) < 1e-12);
        assert!(rel(s.u3, u.u3) < 1e-12 && rel(s.u4, u.u4) < 1e-12);
        let big = Actuation {
            u1: 100.0,
            ..Actuation::default()
        }
        .saturate(&prm);
        assert!((big.u1 - 4.0 * prm.rotor_max).abs() < 1e-12);
    }
}

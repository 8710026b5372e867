//! The car-like robot (rear-wheel drive, front steering) as a [`ChainedSystem`] with n = 4: its
//! kinematics, the chained form of Murray and Sastry in the ordering of (11), and its reduced
//! dynamics (5) derived from the Lagrangian with the rolling constraints.
//!
//! Configuration q = [x, y, theta, phi]: the rear-axle midpoint, the heading and the steering
//! angle; wheelbase l, rear wheel radius r. Reduced velocities v = [v, w]: the rear-axle speed
//! along the heading and the steering rate. Inputs tau = [tau1, tau2]: the drive torque on the
//! rear axle and the steering torque.
//!
//! Kinematics (4), q' = S(q) v:
//!
//! ```text
//! x' = v cos(theta),  y' = v sin(theta),  theta' = v tan(phi) / l,  phi' = w,
//! S(q) = [[cos(theta), 0], [sin(theta), 0], [tan(phi) / l, 0], [0, 1]].
//! ```
//!
//! S spans the velocities allowed by the two no-slip constraints A(q) q' = 0: no lateral motion
//! of the rear axle, x' sin(theta) - y' cos(theta) = 0, and none of the front axle (at
//! (x + l cos(theta), y + l sin(theta)), rolling along theta + phi),
//! -x' sin(theta + phi) + y' cos(theta + phi) + l cos(phi) theta' = 0.
//!
//! # Chained form (11)
//!
//! With c = cos(theta), s = sin(theta), cp = cos(phi), sp = sin(phi):
//!
//! ```text
//! x1 = x,  x2 = y,  x3 = tan(theta),  x4 = tan(phi) / (l c^3),
//! u1 = v c,  u2 = x4'.
//! ```
//!
//! Then x1' = v c = u1, x2' = v s = x3 u1, x3' = theta' / c^2 = v tan(phi) / (l c^2) = x4 u1,
//! x4' = u2. Differentiating x4,
//!
//! ```text
//! x4' = w / (l c^3 cp^2) + 3 s tan(phi)^2 v / (l^2 c^4),
//! ```
//!
//! and solving for w with v = u1 / c gives v = T2(q) u:
//!
//! ```text
//! T2 = [[1/c, 0], [a, b]],  a = -3 s sp^2 / (l c^2),  b = l c^3 cp^2,
//! T2^-1 = [[c, 0], [-a c / b, 1 / b]].
//! ```
//!
//! Its derivative along the motion (theta' = v tan(phi) / l, phi' = w):
//!
//! ```text
//! T2'_11 = s theta' / c^2,
//! T2'_12 = 0,
//! T2'_21 = da/dtheta theta' + da/dphi w
//!        = -3 sp^2 (c^2 + 2 s^2) / (l c^3) theta' - 6 s sp cp / (l c^2) w,
//! T2'_22 = db/dtheta theta' + db/dphi w
//!        = -3 l c^2 s cp^2 theta' - 2 l c^3 sp cp w.
//! ```
//!
//! T1^-1: x = x1, y = x2, theta = atan(x3), phi = atan(x4 l cos^3(theta)) with
//! cos(theta) = 1 / sqrt(1 + x3^2).
//!
//! The chart is |theta| < pi/2 (x3 = tan(theta) measures the heading from the world x axis) and
//! |phi| < pi/2; T1 and T1^-1 refuse anything else with [`Error::Invalid`] naming `robot.theta`
//! or `robot.phi`. Inside it T2 is invertible (det T2 = b / c = l c^2 cp^2 > 0).
//!
//! # Dynamics (5)
//!
//! Modelling assumptions: a rigid chassis of mass m whose centre of mass is the rear-axle
//! midpoint and whose yaw inertia about it is I; a front wheel assembly that turns about a
//! vertical axis through the front-axle midpoint with inertia I_s and is otherwise massless, as
//! are the wheels (no spin inertia); rolling without slip (the two constraints above), no
//! friction, no gravity term (planar motion). The drive torque tau1 on the massless rear axle
//! makes the ground push it forward with tau1 / r; tau2 acts between chassis and front
//! assembly.
//!
//! Kinetic energy, with the assembly's absolute yaw rate theta' + phi':
//!
//! ```text
//! T = 1/2 m (x'^2 + y'^2) + 1/2 I theta'^2 + 1/2 I_s (theta' + phi')^2 = 1/2 q'^T M q',
//! M = [[m, 0, 0, 0], [0, m, 0, 0], [0, 0, I + I_s, I_s], [0, 0, I_s, I_s]]   (constant),
//! ```
//!
//! so the unconstrained equations have no Coriolis term, and Lagrange-d'Alembert reads
//! M q'' = E tau + A^T lambda, with the generalised force of tau
//! E = [[c / r, 0], [s / r, 0], [0, 0], [0, 1]] (tau1 / r along the heading; tau2 does the
//! work tau2 (theta' + phi') - tau2 theta' = tau2 phi'). Substituting q' = S v,
//! q'' = S v' + S' v and multiplying by S^T (S^T A^T = 0 removes the constraint forces):
//!
//! ```text
//! M1 = S^T M S,  C1 v = S^T M S' v,  B1 = S^T E.
//! ```
//!
//! With alpha = tan(phi) / l, k = 1 / (l cp^2) = d alpha / d phi and J = I + I_s, and
//! S' v = v (-s theta', c theta', k w, 0) (the chassis terms cancel: -m c s + m s c = 0):
//!
//! ```text
//! M1 = [[m + J alpha^2, I_s alpha], [I_s alpha, I_s]],
//! C1 v = k v w [J alpha, I_s],
//! B1 = [[1/r, 0], [0, 1]].
//! ```
//!
//! M1 is the kinetic energy restricted to the constraints, T = 1/2 v^T M1 v, and is positive
//! definite (det M1 = I_s (m + I alpha^2)). Of the matrices with C1 v as above, the one for
//! which M1' - 2 C1 is skew-symmetric (Property 2) has C1 + C1^T = M1' = k w [[2 J alpha, I_s],
//! [I_s, 0]], which fixes it:
//!
//! ```text
//! C1 = k w [[J alpha, 0], [I_s, 0]],   M1' - 2 C1 = k w I_s [[0, 1], [-1, 0]].
//! ```
//!
//! Hence d/dt (1/2 v^T M1 v) = v^T B1 tau = tau1 v / r + tau2 w: the constraint forces do no
//! work. The tests check these equations against a direct Newton-Euler derivation (chassis and
//! front assembly, the ground's lateral forces at both axles as unknowns), the energy balance by
//! integration, and the chained form with `check_system`.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix2, Vector2, Vector4};

use super::{Actuation, ChainedSystem};
use crate::chart::InputMatrix;
use crate::error::{Error, Result};
use crate::validate;

/// The field the heading's chart errors name.
const HEADING: &str = "robot.theta";
/// The field the steering angle's chart errors name.
const STEERING: &str = "robot.phi";

/// The car's inertial parameters, what a controller does not know: they enter M1 and C1 only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarInertia {
    /// Chassis mass m \[kg\], its centre of mass at the rear-axle midpoint.
    pub mass: f64,
    /// Chassis yaw inertia I about the rear-axle midpoint [kg m^2].
    pub yaw_inertia: f64,
    /// Inertia I_s of the front wheel assembly about its vertical (steering) axis [kg m^2].
    pub steering_inertia: f64,
}

impl CarInertia {
    /// The default car's: a 2 kg chassis with 0.3 kg m^2 of yaw inertia, a steering assembly of
    /// 0.02 kg m^2 (a small robot car; `scenarios/car_lane_change.toml`).
    pub const DEFAULT: CarInertia = CarInertia {
        mass: 2.0,
        yaw_inertia: 0.3,
        steering_inertia: 0.02,
    };

    /// Validated constructor: every number finite and > 0 (the error names the field).
    pub fn new(mass: f64, yaw_inertia: f64, steering_inertia: f64) -> Result<Self> {
        Ok(Self {
            mass: validate::positive("mass", mass)?,
            yaw_inertia: validate::positive("yaw_inertia", yaw_inertia)?,
            steering_inertia: validate::positive("steering_inertia", steering_inertia)?,
        })
    }
}

/// The car-like robot of the module documentation: what a controller knows, the geometry that
/// S, T1, T2 and B1 need. q = [x, y, theta, phi], v = [rear-axle speed, steering rate],
/// tau = [drive torque on the rear axle, steering torque].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Car {
    /// Distance l from the rear to the front axle \[m\].
    pub wheelbase: f64,
    /// Radius r of the driven rear wheels \[m\].
    pub wheel_radius: f64,
}

impl Car {
    /// The default car's geometry: a wheelbase of 0.5 m, rear wheels of 0.1 m.
    pub const DEFAULT: Car = Car {
        wheelbase: 0.5,
        wheel_radius: 0.1,
    };

    /// Validated constructor: both numbers finite and > 0 (the error names the field).
    pub fn new(wheelbase: f64, wheel_radius: f64) -> Result<Self> {
        Ok(Self {
            wheelbase: validate::positive("wheelbase", wheelbase)?,
            wheel_radius: validate::positive("wheel_radius", wheel_radius)?,
        })
    }
}

/// sin, cos of theta and phi and tan(phi), computed once per evaluation.
#[derive(Debug, Clone, Copy)]
struct Trig {
    s: f64,
    c: f64,
    sp: f64,
    cp: f64,
    tp: f64,
}

impl Trig {
    fn of(q: &Vector4<f64>) -> Self {
        let (s, c) = q[2].sin_cos();
        let (sp, cp) = q[3].sin_cos();
        Self {
            s,
            c,
            sp,
            cp,
            tp: sp / cp,
        }
    }
}

/// `angle` (the coordinate `field`, `what` in words, `symbol` in the chart's bound) if it is
/// inside the chart |angle| < pi/2; `why` says what the chart's coordinate needs.
fn check_angle(field: &str, what: &str, symbol: &str, why: &str, angle: f64) -> Result<f64> {
    validate::finite(field, angle)?;
    if angle.abs() < FRAC_PI_2 {
        return Ok(angle);
    }
    Err(Error::Invalid {
        field: field.into(),
        reason: format!("{what} {angle} rad is outside the car's chart |{symbol}| < pi/2 ({why})"),
    })
}

/// `theta` if it is inside the chart |theta| < pi/2 up to whole turns (T1 and T2 depend on
/// theta through tan, cos and sin only, so theta + 2 pi k is the same chart point).
fn check_heading(theta: f64) -> Result<f64> {
    let why = "tied to the world x axis: x3 = tan(theta)";
    check_angle(
        HEADING,
        "heading",
        "theta",
        why,
        crate::metrics::wrap_angle(validate::finite(HEADING, theta)?),
    )?;
    Ok(theta)
}

/// `phi` if it is inside the chart |phi| < pi/2.
fn check_steering(phi: f64) -> Result<f64> {
    let why = "x4 = tan(phi) / (l cos^3(theta))";
    check_angle(STEERING, "steering angle", "phi", why, phi)
}

impl Car {
    /// a and b of T2 = [[1/c, 0], [a, b]].
    fn t2_entries(&self, t: &Trig) -> (f64, f64) {
        let l = self.wheelbase;
        let a = -3.0 * t.s * t.sp * t.sp / (l * t.c * t.c);
        let b = l * t.c * t.c * t.c * t.cp * t.cp;
        (a, b)
    }
}

impl ChainedSystem<4> for Car {
    type Inertia = CarInertia;

    /// q' = [v cos(theta), v sin(theta), v tan(phi) / l, w].
    fn kinematics(&self, q: &Vector4<f64>, v: &Vector2<f64>) -> Vector4<f64> {
        let t = Trig::of(q);
        Vector4::new(v[0] * t.c, v[0] * t.s, v[0] * t.tp / self.wheelbase, v[1])
    }

    /// X = [x, y, tan(theta), tan(phi) / (l cos^3(theta))].
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `robot.x`, `robot.y`, `robot.theta` or `robot.phi` for a NaN
    /// or infinite coordinate; [`Error::Invalid`] naming `robot.theta` (or `robot.phi`) when
    /// |theta| >= pi/2 (or |phi| >= pi/2).
    fn t1(&self, q: &Vector4<f64>) -> Result<Vector4<f64>> {
        validate::finite("robot.x", q[0])?;
        validate::finite("robot.y", q[1])?;
        check_heading(q[2])?;
        check_steering(q[3])?;
        let t = Trig::of(q);
        Ok(Vector4::new(
            q[0],
            q[1],
            t.s / t.c,
            t.tp / (self.wheelbase * t.c * t.c * t.c),
        ))
    }

    /// q = [x1, x2, atan(x3), atan(x4 l cos^3(theta))].
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] for a NaN entry (naming `chained.x1` to `chained.x4`) or an infinite
    /// x1, x2; [`Error::Invalid`] naming `robot.theta` (or `robot.phi`) when x3 (or x4) is so
    /// large that the heading (or steering angle) reaches pi/2 in magnitude.
    fn t1_inverse(&self, x: &Vector4<f64>) -> Result<Vector4<f64>> {
        for (i, &xi) in x.iter().enumerate() {
            // x3, x4 = +-inf are the chart's edge, refused below with the coordinate's name
            if xi.is_nan() || (i < 2 && xi.is_infinite()) {
                validate::finite(&format!("chained.x{}", i + 1), xi)?;
            }
        }
        let theta = x[2].atan();
        if theta.abs() >= FRAC_PI_2 {
            return Err(Error::Invalid {
                field: HEADING.into(),
                reason: format!(
                    "x3 = tan(theta) = {} puts the heading at |theta| = pi/2, outside the car's \
                     chart |theta| < pi/2 (tied to the world x axis)",
                    x[2]
                ),
            });
        }
        let c = 1.0 / x[2].hypot(1.0);
        let phi = (x[3] * self.wheelbase * c * c * c).atan();
        if phi.abs() >= FRAC_PI_2 {
            return Err(Error::Invalid {
                field: STEERING.into(),
                reason: format!(
                    "x4 = {} puts the steering angle at |phi| = pi/2, outside the car's chart \
                     |phi| < pi/2",
                    x[3]
                ),
            });
        }
        Ok(Vector4::new(x[0], x[1], theta, phi))
    }

    /// T2 = [[1/c, 0], [a, b]], a = -3 s sp^2 / (l c^2), b = l c^3 cp^2.
    fn t2(&self, q: &Vector4<f64>) -> Matrix2<f64> {
        let t = Trig::of(q);
        let (a, b) = self.t2_entries(&t);
        Matrix2::new(1.0 / t.c, 0.0, a, b)
    }

    /// T2^-1 = [[c, 0], [-a c / b, 1 / b]]: u1 = v c, u2 = (w - a u1) / b.
    fn t2_inverse(&self, q: &Vector4<f64>) -> Matrix2<f64> {
        let t = Trig::of(q);
        let (a, b) = self.t2_entries(&t);
        Matrix2::new(t.c, 0.0, -a * t.c / b, 1.0 / b)
    }

    /// T2' along theta' = v tan(phi) / l, phi' = w (the module documentation's formulas).
    fn t2_dot(&self, q: &Vector4<f64>, v: &Vector2<f64>) -> Matrix2<f64> {
        let Trig { s, c, sp, cp, tp } = Trig::of(q);
        let l = self.wheelbase;
        let theta_dot = v[0] * tp / l;
        let w = v[1];
        let c2 = c * c;
        let d11 = s * theta_dot / c2;
        let d21 = -3.0 * sp * sp * (c2 + 2.0 * s * s) / (l * c2 * c) * theta_dot
            - 6.0 * s * sp * cp / (l * c2) * w;
        let d22 = -3.0 * l * c2 * s * cp * cp * theta_dot - 2.0 * l * c2 * c * sp * cp * w;
        Matrix2::new(d11, 0.0, d21, d22)
    }

    /// M1 = [[m + (I + I_s) alpha^2, I_s alpha], [I_s alpha, I_s]], alpha = tan(phi) / l.
    fn m1(&self, inertia: &CarInertia, q: &Vector4<f64>) -> Matrix2<f64> {
        let alpha = q[3].tan() / self.wheelbase;
        let is = inertia.steering_inertia;
        let j = inertia.yaw_inertia + is;
        Matrix2::new(inertia.mass + j * alpha * alpha, is * alpha, is * alpha, is)
    }

    /// C1 = w / (l cos^2(phi)) [[(I + I_s) alpha, 0], [I_s, 0]], with M1' - 2 C1 skew-symmetric.
    fn c1(&self, inertia: &CarInertia, q: &Vector4<f64>, v: &Vector2<f64>) -> Matrix2<f64> {
        let l = self.wheelbase;
        let (sp, cp) = q[3].sin_cos();
        let alpha = sp / (cp * l);
        let kw = v[1] / (l * cp * cp);
        let is = inertia.steering_inertia;
        let j = inertia.yaw_inertia + is;
        Matrix2::new(kw * j * alpha, 0.0, kw * is, 0.0)
    }

    /// B1 = [[1/r, 0], [0, 1]].
    fn b1(&self, _q: &Vector4<f64>) -> Matrix2<f64> {
        Matrix2::new(1.0 / self.wheel_radius, 0.0, 0.0, 1.0)
    }
}

/// B2^+ f = B1^-1 T2^-T f with B1^-1 = diag(r, 1): the drive and steering torques that produce
/// the chained-form force f. The car's charts give the general input map; the unicycle's
/// world-chart form has no meaning for it (NaN, which the simulators report as a divergence).
impl Actuation for Car {
    #[inline]
    fn b2_pinv_mul(&self, input: &InputMatrix, f: &Vector2<f64>) -> Vector2<f64> {
        match input {
            InputMatrix::General { t2_inv_t } => {
                let g = t2_inv_t * f;
                Vector2::new(self.wheel_radius * g[0], g[1])
            }
            InputMatrix::World { .. } => Vector2::from_element(f64::NAN),
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix6, Vector6};

    use super::*;
    use crate::chained::check_system;

    fn car() -> Car {
        Car::new(0.8, 0.15).unwrap()
    }

    fn inertia() -> CarInertia {
        CarInertia::new(3.0, 0.9, 0.05).unwrap()
    }

    /// v' = M1^-1 (B1 tau - C1 v) of (5).
    fn acceleration(
        car: &Car,
        inertia: &CarInertia,
        q: &Vector4<f64>,
        v: &Vector2<f64>,
        tau: &Vector2<f64>,
    ) -> Vector2<f64> {
        let rhs = car.b1(q) * tau - car.c1(inertia, q, v) * v;
        car.m1(inertia, q).lu().solve(&rhs).unwrap()
    }

    /// 1/2 v^T M1 v.
    fn energy(car: &Car, inertia: &CarInertia, q: &Vector4<f64>, v: &Vector2<f64>) -> f64 {
        0.5 * v.dot(&(car.m1(inertia, q) * v))
    }

    /// The state [q, v, work done by tau] and its rate under (4), (5) and the given C1.
    fn rate(
        car: &Car,
        inertia: &CarInertia,
        z: &[f64; 7],
        tau: &Vector2<f64>,
        with_c1: bool,
    ) -> [f64; 7] {
        let q = Vector4::new(z[0], z[1], z[2], z[3]);
        let v = Vector2::new(z[4], z[5]);
        let q_dot = car.kinematics(&q, &v);
        let v_dot = if with_c1 {
            acceleration(car, inertia, &q, &v, tau)
        } else {
            car.m1(inertia, &q).lu().solve(&(car.b1(&q) * tau)).unwrap()
        };
        let power = v.dot(&(car.b1(&q) * tau));
        [
            q_dot[0], q_dot[1], q_dot[2], q_dot[3], v_dot[0], v_dot[1], power,
        ]
    }

    /// RK4 from `z` over `t_end` with steps `h`, under tau(t); returns the final state and the
    /// extreme relative deviations of (energy - work) from the initial energy along the way.
    fn integrate(
        car: &Car,
        inertia: &CarInertia,
        mut z: [f64; 7],
        t_end: f64,
        h: f64,
        tau: impl Fn(f64) -> Vector2<f64>,
        with_c1: bool,
    ) -> ([f64; 7], f64) {
        let state = |z: &[f64; 7]| {
            (
                Vector4::new(z[0], z[1], z[2], z[3]),
                Vector2::new(z[4], z[5]),
            )
        };
        let (q0, v0) = state(&z);
        let e0 = energy(car, inertia, &q0, &v0);
        let mut worst: f64 = 0.0;
        let steps = (t_end / h).round() as usize;
        let add = |z: &[f64; 7], k: &[f64; 7], f: f64| {
            let mut out = *z;
            for i in 0..7 {
                out[i] += f * k[i];
            }
            out
        };
        for n in 0..steps {
            let t = n as f64 * h;
            let k1 = rate(car, inertia, &z, &tau(t), with_c1);
            let k2 = rate(
                car,
                inertia,
                &add(&z, &k1, h / 2.0),
                &tau(t + h / 2.0),
                with_c1,
            );
            let k3 = rate(
                car,
                inertia,
                &add(&z, &k2, h / 2.0),
                &tau(t + h / 2.0),
                with_c1,
            );
            let k4 = rate(car, inertia, &add(&z, &k3, h), &tau(t + h), with_c1);
            for i in 0..7 {
                z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let (q, v) = state(&z);
            let balance = energy(car, inertia, &q, &v) - z[6];
            worst = worst.max((balance - e0).abs() / e0);
        }
        (z, worst)
    }

    #[test]
    fn constructors_reject_bad_numbers_naming_the_field() {
        assert_eq!(
            Car::new(0.0, 0.1).unwrap_err(),
            Error::NonPositive {
                field: "wheelbase".into(),
                value: 0.0
            }
        );
        assert!(matches!(
            Car::new(1.0, f64::NAN),
            Err(Error::NonFinite { field, .. }) if field == "wheel_radius"
        ));
        for (args, name) in [
            ([-1.0, 1.0, 1.0], "mass"),
            ([1.0, 0.0, 1.0], "yaw_inertia"),
            ([1.0, 1.0, f64::INFINITY], "steering_inertia"),
        ] {
            let err = CarInertia::new(args[0], args[1], args[2]).unwrap_err();
            assert!(
                matches!(&err, Error::NonPositive { field, .. } | Error::NonFinite { field, .. }
                    if field == name),
                "{err}"
            );
        }
        assert!(Car::new(2.5, 0.3).is_ok() && CarInertia::new(1.0, 2.0, 0.1).is_ok());
    }

    #[test]
    fn the_car_passes_every_chained_system_check_across_the_chart() {
        let (car, inertia) = (car(), inertia());
        // check_system differentiates with a fixed step h = 1e-6, whose truncation error (h^2
        // times third derivatives) grows as the states approach the chart's edge (there |X'| is
        // ~7e3 and |T2'| ~1e3): each tolerance is about 2.5 times the largest residual seen,
        // and every residual shrinks by 100 when h shrinks by 10 (truncation, not a formula
        // error)
        for (q, v, tol) in [
            ([0.3, -1.2, 0.4, 0.2], [0.8, 1.1], 3e-9),
            ([2.0, 0.5, -0.9, -0.5], [-0.4, 0.2], 1e-8),
            ([-1.5, 3.0, 1.3, 0.7], [1.5, -2.0], 2e-7),
            ([0.1, 0.2, -1.3, 1.2], [0.9, 0.6], 2e-5),
            ([4.0, -2.0, 1.3, -1.2], [-1.2, -0.7], 5e-5),
            ([0.0, 0.0, 0.0, 0.0], [1.0, 0.0], 1e-12),
        ] {
            check_system(&car, &inertia, Vector4::from(q), Vector2::from(v), tol).unwrap();
        }
    }

    #[test]
    fn m1_dot_minus_2_c1_is_the_skew_matrix_of_property_2() {
        let (car, inertia) = (car(), inertia());
        let h = 1e-6;
        for (q, v) in [
            ([0.3, -1.2, 0.4, 0.2], [0.8, 1.1]),
            ([-1.5, 3.0, 1.3, 1.2], [1.5, -2.0]),
            ([0.0, 0.0, -0.7, -0.9], [-0.3, 0.4]),
        ] {
            let (q, v) = (Vector4::from(q), Vector2::from(v));
            let q_dot = car.kinematics(&q, &v);
            let m1_dot = (car.m1(&inertia, &(q + q_dot * h)) - car.m1(&inertia, &(q - q_dot * h)))
                / (2.0 * h);
            let s = m1_dot - car.c1(&inertia, &q, &v) * 2.0;
            let kw = v[1] / (car.wheelbase * q[3].cos().powi(2));
            let expected = Matrix2::new(0.0, 1.0, -1.0, 0.0) * (kw * inertia.steering_inertia);
            assert!(
                (s - expected).norm() < 1e-9 * (1.0 + m1_dot.norm()),
                "q = {q}: M1' - 2 C1 = {s}, expected {expected}"
            );
            assert!(expected.norm() > 1e-2, "{expected}");
        }
    }

    #[test]
    fn the_chained_coordinates_are_murray_and_sastry_s() {
        let car = car();
        let q = Vector4::new(0.7, -0.3, 0.5, -0.4);
        let x = car.t1(&q).unwrap();
        let expected = Vector4::new(
            0.7,
            -0.3,
            0.5f64.tan(),
            (-0.4f64).tan() / (0.8 * 0.5f64.cos().powi(3)),
        );
        assert!((x - expected).norm() < 1e-14, "{x} vs {expected}");
        // the check a = -3 sin(theta) sin^2(phi) / (l cos^2(theta)) and b = l c^3 cp^2
        let t2 = car.t2(&q);
        let a = -3.0 * 0.5f64.sin() * 0.4f64.sin().powi(2) / (0.8 * 0.5f64.cos().powi(2));
        let b = 0.8 * 0.5f64.cos().powi(3) * 0.4f64.cos().powi(2);
        assert!((t2 - Matrix2::new(1.0 / 0.5f64.cos(), 0.0, a, b)).norm() < 1e-14);
    }

    #[test]
    fn t1_and_its_inverse_refuse_the_chart_s_edge_naming_the_coordinate() {
        let car = car();
        let field_of = |r: Result<Vector4<f64>>| match r {
            Err(Error::Invalid { field, reason }) => (field, reason),
            other => panic!("expected Error::Invalid, got {other:?}"),
        };
        let (field, reason) = field_of(car.t1(&Vector4::new(0.0, 0.0, 1.6, 0.0)));
        assert_eq!(field, "robot.theta");
        assert!(
            reason.contains("1.6") && reason.contains("pi/2"),
            "{reason}"
        );
        let (field, reason) = field_of(car.t1(&Vector4::new(0.0, 0.0, 0.2, -1.6)));
        assert_eq!(field, "robot.phi");
        assert!(
            reason.contains("-1.6") && reason.contains("pi/2"),
            "{reason}"
        );
        assert_eq!(
            field_of(car.t1(&Vector4::new(0.0, 0.0, -1.6, 0.0))).0,
            "robot.theta"
        );
        assert!(matches!(
            car.t1(&Vector4::new(f64::NAN, 0.0, 0.0, 0.0)),
            Err(Error::NonFinite { field, .. }) if field == "robot.x"
        ));
        assert!(matches!(
            car.t1(&Vector4::new(0.0, 0.0, 0.0, f64::NAN)),
            Err(Error::NonFinite { field, .. }) if field == "robot.phi"
        ));
        // no finite X maps outside the chart; X at its edge (|theta| or |phi| = pi/2) is refused
        for (x, name) in [
            ([0.0, 0.0, f64::INFINITY, 0.0], "robot.theta"),
            ([0.0, 0.0, -1e17, 0.0], "robot.theta"),
            ([0.0, 0.0, 0.3, f64::NEG_INFINITY], "robot.phi"),
            ([0.0, 0.0, 0.3, -1e300], "robot.phi"),
        ] {
            assert_eq!(
                field_of(car.t1_inverse(&Vector4::from(x))).0,
                name,
                "X = {x:?}"
            );
        }
        assert!(matches!(
            car.t1_inverse(&Vector4::new(0.0, 0.0, 0.0, f64::NAN)),
            Err(Error::NonFinite { field, .. }) if field == "chained.x4"
        ));
        // the largest finite chained coordinates still come back inside the chart
        let q = car.t1_inverse(&Vector4::new(0.0, 0.0, 1e15, 1e50)).unwrap();
        assert!(q[2].abs() < FRAC_PI_2 && q[3].abs() < FRAC_PI_2, "{q}");
    }

    /// The ground's lateral forces as unknowns: Newton-Euler for the chassis (force tau1 / r
    /// along the heading and lambda_r sideways at the rear axle, lambda_f across the front
    /// wheel through the steering pivot, reaction -tau2) and for the front assembly
    /// (I_s (theta'' + phi'') = tau2), with the two no-slip constraints differentiated once.
    /// Returns v' = [x'' c + y'' s, phi''].
    fn newton_euler(
        car: &Car,
        inertia: &CarInertia,
        q: &Vector4<f64>,
        v: &Vector2<f64>,
        tau: &Vector2<f64>,
    ) -> Vector2<f64> {
        let (l, r) = (car.wheelbase, car.wheel_radius);
        let (m, i, is) = (inertia.mass, inertia.yaw_inertia, inertia.steering_inertia);
        let (s, c) = q[2].sin_cos();
        let (sp, cp) = q[3].sin_cos();
        let (spsi, cpsi) = (q[2] + q[3]).sin_cos();
        let (x_dot, y_dot) = (v[0] * c, v[0] * s);
        let theta_dot = v[0] * sp / cp / l;
        let phi_dot = v[1];
        let f = tau[0] / r;
        // unknowns [x'', y'', theta'', phi'', lambda_r, lambda_f]
        #[rustfmt::skip]
        let a = Matrix6::new(
            m, 0.0, 0.0, 0.0, s, spsi,
            0.0, m, 0.0, 0.0, -c, -cpsi,
            0.0, 0.0, i, 0.0, 0.0, -l * cp,
            0.0, 0.0, is, is, 0.0, 0.0,
            s, -c, 0.0, 0.0, 0.0, 0.0,
            -spsi, cpsi, l * cp, 0.0, 0.0, 0.0,
        );
        let rhs = Vector6::new(
            f * c,
            f * s,
            -tau[1],
            tau[1],
            -theta_dot * (x_dot * c + y_dot * s),
            (theta_dot + phi_dot) * (x_dot * cpsi + y_dot * spsi) + l * sp * phi_dot * theta_dot,
        );
        let z = a.lu().solve(&rhs).unwrap();
        Vector2::new(z[0] * c + z[1] * s, z[3])
    }

    #[test]
    fn m1_c1_b1_give_the_accelerations_of_a_direct_newton_euler_derivation() {
        let (car, inertia) = (car(), inertia());
        for (q, v, tau) in [
            ([0.3, -1.2, 0.4, 0.2], [0.8, 1.1], [0.5, -0.2]),
            ([2.0, 0.5, -0.9, -0.5], [-0.4, 0.2], [0.0, 0.0]),
            ([-1.5, 3.0, 1.3, 1.2], [1.5, -2.0], [-1.0, 0.3]),
            ([0.0, 0.0, 2.5, -1.0], [0.7, 3.0], [0.2, 0.1]),
        ] {
            let (q, v, tau) = (Vector4::from(q), Vector2::from(v), Vector2::from(tau));
            let reduced = acceleration(&car, &inertia, &q, &v, &tau);
            let direct = newton_euler(&car, &inertia, &q, &v, &tau);
            assert!(
                (reduced - direct).norm() < 1e-14 * (1.0 + direct.norm()),
                "q = {q}: (5) gives {reduced}, Newton-Euler {direct}"
            );
            // C1 v matters here (it is not a trivial agreement of two zero terms)
            let c1v = car.c1(&inertia, &q, &v) * v;
            assert!(v[1] == 0.0 || c1v.norm() > 1e-3, "{c1v}");
        }
    }

    #[test]
    fn without_torque_the_kinetic_energy_is_conserved() {
        let (car, inertia) = (car(), inertia());
        let z0 = [0.0, 0.0, 0.2, 0.3, 1.0, 0.8, 0.0];
        let zero = |_: f64| Vector2::zeros();
        let (z, drift) = integrate(&car, &inertia, z0, 2.0, 1e-3, zero, true);
        assert!(drift < 1e-13, "relative energy drift {drift:e}");
        // the motion is far from trivial: the steering swung and the speed changed
        assert!(
            (z[3] - z0[3]).abs() > 0.5 && (z[4] - z0[4]).abs() > 0.1,
            "{z:?}"
        );
        assert!(
            z[3].abs() < 1.4,
            "left the chart's interior: phi = {}",
            z[3]
        );
        // and the check is sharp: dropping C1 breaks it
        let (_, wrong) = integrate(&car, &inertia, z0, 2.0, 1e-3, zero, false);
        assert!(wrong > 1e-2, "energy without C1 drifts only {wrong:e}");
    }

    #[test]
    fn the_work_of_the_torques_is_the_change_in_kinetic_energy() {
        let (car, inertia) = (car(), inertia());
        // instantaneous: d/dt (1/2 v^T M1 v) along (4), (5) equals v^T B1 tau
        let h = 1e-6;
        for (q, v, tau) in [
            ([0.3, -1.2, 0.4, 0.2], [0.8, 1.1], [0.5, -0.2]),
            ([-1.5, 3.0, 1.3, 1.2], [1.5, -2.0], [-1.0, 0.3]),
            ([0.0, 0.0, -0.7, -0.9], [-0.3, 0.4], [0.4, 0.6]),
        ] {
            let (q, v, tau) = (Vector4::from(q), Vector2::from(v), Vector2::from(tau));
            let (q_dot, v_dot) = (
                car.kinematics(&q, &v),
                acceleration(&car, &inertia, &q, &v, &tau),
            );
            let e_dot = (energy(&car, &inertia, &(q + q_dot * h), &(v + v_dot * h))
                - energy(&car, &inertia, &(q - q_dot * h), &(v - v_dot * h)))
                / (2.0 * h);
            let power = v.dot(&(car.b1(&q) * tau));
            assert!(
                (e_dot - power).abs() < 1e-9 * (1.0 + power.abs()),
                "q = {q}: dE/dt = {e_dot}, v^T B1 tau = {power}"
            );
            assert!(power.abs() > 0.1, "{power}");
        }
        // integrated: energy minus the work done stays at the initial energy
        let tau = |t: f64| Vector2::new(0.2 + 0.3 * (1.5 * t).sin(), -0.05 * (2.0 * t).cos());
        let z0 = [1.0, -0.5, -0.3, 0.1, 0.5, -0.4, 0.0];
        let (z, drift) = integrate(&car, &inertia, z0, 2.0, 1e-3, tau, true);
        assert!(drift < 1e-12, "relative drift of energy - work: {drift:e}");
        assert!(z[6].abs() > 0.1, "the torques did little work: {}", z[6]);
    }
}

//! The car-like robot's true dynamics: the kinematics (4) and the reduced dynamics (5) of
//! [`crate::chained::car`], with the unicycle plant's real-world options (a sinusoidal
//! disturbance, viscous friction, a torque limit): the generic [`SystemDynamics`] of the car.

use super::system::SystemDynamics;
use crate::chained::car::Car;
use crate::chained::ChainedSystem;

/// The true car (q = [x, y, theta, phi], v = [rear-axle speed, steering rate],
/// tau = [drive torque, steering torque]):
///
/// ```text
/// q' = S(q) v = [v cos(theta), v sin(theta), v tan(phi) / l, w],
/// M1(q) v' + C1(q, v) v = B1 sat(tau) - d(t) - D v,
/// ```
///
/// with M1, C1, B1 those of [`Car`] and [`CarInertia`](crate::chained::CarInertia) (through [`ChainedSystem`]), d(t) a
/// [`SinusoidalDisturbance`](super::SinusoidalDisturbance) (force along the heading \[N\],
/// steering torque [N m]) and D = diag(d1, d2) >= 0 viscous friction; each torque clipped to
/// the limit when one is set. M1 is symmetric positive definite (det M1 = I_s (m + I
/// tan^2(phi) / l^2) > 0 wherever tan(phi) is finite).
pub type CarDynamics = SystemDynamics<Car, 4>;

impl SystemDynamics<Car, 4> {
    /// The car's geometry (what a controller may know).
    pub fn car(&self) -> &Car {
        self.system()
    }

    /// The kinetic energy 1/2 v^T M1(q) v of the state `x`.
    pub fn kinetic_energy(&self, x: &super::PlantState<4>) -> f64 {
        0.5 * x.v.dot(&(self.system().m1(self.inertia(), &x.q) * x.v))
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Vector2, Vector4};

    use super::*;
    use crate::chained::car::CarInertia;
    use crate::chained::unicycle::HeadingTrig;
    use crate::error::Error;
    use crate::plant::{Plant, PlantState, SinusoidalDisturbance};

    fn car() -> Car {
        Car::new(0.8, 0.15).unwrap()
    }

    fn inertia() -> CarInertia {
        CarInertia::new(3.0, 0.9, 0.05).unwrap()
    }

    fn plant() -> CarDynamics {
        CarDynamics::new(car(), inertia(), SinusoidalDisturbance::zero())
    }

    fn rate(p: &CarDynamics, t: f64, x: &PlantState<4>, tau: &Vector2<f64>) -> PlantState<4> {
        let mut dx = PlantState::new(Vector4::zeros(), Vector2::zeros());
        p.derivative(t, x, HeadingTrig::of(x.q[2]), tau, &mut dx);
        dx
    }

    /// RK4 with step `h` over `t_end` under zero torque; the energy after every step.
    fn energies(p: &CarDynamics, mut x: PlantState<4>, t_end: f64, h: f64) -> Vec<f64> {
        let tau = Vector2::zeros();
        let steps = (t_end / h).round() as usize;
        let add = |x: &PlantState<4>, k: &PlantState<4>, f: f64| {
            PlantState::new(x.q + k.q * f, x.v + k.v * f)
        };
        let mut out = vec![p.kinetic_energy(&x)];
        for n in 0..steps {
            let t = n as f64 * h;
            let k1 = rate(p, t, &x, &tau);
            let k2 = rate(p, t + h / 2.0, &add(&x, &k1, h / 2.0), &tau);
            let k3 = rate(p, t + h / 2.0, &add(&x, &k2, h / 2.0), &tau);
            let k4 = rate(p, t + h, &add(&x, &k3, h), &tau);
            x.q += (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0);
            x.v += (k1.v + k2.v * 2.0 + k3.v * 2.0 + k4.v) * (h / 6.0);
            out.push(p.kinetic_energy(&x));
        }
        out
    }

    #[test]
    fn the_derivative_solves_the_reduced_dynamics_of_the_car() {
        let disturbance = SinusoidalDisturbance::new([0.3, 0.1], [2.0, 3.0], [0.1, -0.4]).unwrap();
        let p = CarDynamics::new(car(), inertia(), disturbance)
            .with_friction([0.4, 0.02])
            .unwrap();
        let (car, inertia) = (car(), inertia());
        for (t, q, v, tau) in [
            (0.0, [0.3, -1.2, 0.4, 0.2], [0.8, 1.1], [0.5, -0.2]),
            (0.7, [2.0, 0.5, -0.9, -0.5], [-0.4, 0.2], [0.0, 0.0]),
            (1.9, [-1.5, 3.0, 1.3, 1.2], [1.5, -2.0], [-1.0, 0.3]),
            (4.2, [0.0, 0.0, 2.5, -1.0], [0.7, 3.0], [0.2, 0.1]),
        ] {
            let x = PlantState::new(Vector4::from(q), Vector2::from(v));
            let tau = Vector2::from(tau);
            let dx = rate(&p, t, &x, &tau);
            // the independent evaluation: nalgebra's LU on M1 v' = B1 tau - C1 v - d - D v
            let rhs = car.b1(&x.q) * tau
                - car.c1(&inertia, &x.q, &x.v) * x.v
                - disturbance.at(t)
                - Vector2::new(0.4 * v[0], 0.02 * v[1]);
            let expected = car.m1(&inertia, &x.q).lu().solve(&rhs).unwrap();
            assert!(
                (dx.v - expected).norm() < 1e-13 * (1.0 + expected.norm()),
                "q = {q:?}: v' = {}, LU gives {expected}",
                dx.v
            );
            let q_dot = car.kinematics(&x.q, &x.v);
            assert!(
                (dx.q - q_dot).norm() < 1e-14 * (1.0 + q_dot.norm()),
                "{}",
                dx.q
            );
        }
    }

    #[test]
    fn without_torque_or_friction_the_kinetic_energy_is_conserved() {
        let p = plant();
        let x0 = PlantState::new(Vector4::new(0.0, 0.0, 0.2, 0.3), Vector2::new(1.0, 0.8));
        let e = energies(&p, x0, 2.0, 1e-3);
        let e0 = e[0];
        let drift = e.iter().map(|ei| (ei - e0).abs() / e0).fold(0.0, f64::max);
        assert!(drift < 1e-10, "relative energy drift {drift:e}");
        assert!(e0 > 0.1, "{e0}");
    }

    #[test]
    fn friction_dissipates_energy() {
        let p = plant().with_friction([0.5, 0.05]).unwrap();
        let x0 = PlantState::new(Vector4::new(0.0, 0.0, 0.2, 0.3), Vector2::new(1.0, 0.8));
        let e = energies(&p, x0, 2.0, 1e-3);
        assert!(e.windows(2).all(|w| w[1] < w[0]), "energy rose somewhere");
        assert!(
            e[e.len() - 1] < 0.9 * e[0],
            "{} -> {}",
            e[0],
            e[e.len() - 1]
        );
    }

    #[test]
    fn the_torque_limit_clips_each_torque() {
        let p = plant().with_torque_limit(2.0).unwrap();
        assert_eq!(p.torque_limit(), Some(2.0));
        assert_eq!(
            p.applied_torque(&Vector2::new(5.0, -7.0)),
            Vector2::new(2.0, -2.0)
        );
        assert_eq!(
            p.applied_torque(&Vector2::new(-1.5, 0.3)),
            Vector2::new(-1.5, 0.3)
        );
        // no limit: everything passes
        assert_eq!(
            plant().applied_torque(&Vector2::new(50.0, -70.0)),
            Vector2::new(50.0, -70.0)
        );
    }

    #[test]
    fn bad_parameters_are_refused_naming_the_field() {
        assert_eq!(
            plant().with_friction([-1.0, 0.0]).unwrap_err(),
            Error::Negative {
                field: "robot.friction[0]".into(),
                value: -1.0
            }
        );
        assert!(matches!(
            plant().with_friction([0.0, f64::NAN]),
            Err(Error::NonFinite { field, .. }) if field == "robot.friction[1]"
        ));
        assert_eq!(
            plant().with_torque_limit(0.0).unwrap_err(),
            Error::NonPositive {
                field: "robot.torque_limit".into(),
                value: 0.0
            }
        );
        assert!(matches!(
            plant().with_torque_limit(f64::INFINITY),
            Err(Error::NonFinite { field, .. }) if field == "robot.torque_limit"
        ));
        let p = plant().with_friction([0.0, 0.0]).unwrap();
        assert_eq!(p.friction(), Vector2::zeros());
    }
}

//! The true system being controlled.
//!
//! A [`Plant`] owns its parameters and writes its state derivative in place. A controller never
//! sees a plant's parameters: the simulator hands it only the measured `q` and `v`.

mod disturbance;
mod noise;
pub mod random;
pub mod traction;
mod unicycle;

pub use disturbance::SinusoidalDisturbance;
pub use noise::{BandLimitedNoise, SensorNoise, NOISE_TERMS};
pub use unicycle::UnicycleDynamics;

use nalgebra::{Vector2, Vector3};

use crate::system::unicycle::HeadingTrig;

/// The mechanical state of a unicycle-type robot: configuration q = [x, y, theta] and the
/// reduced velocities v = [v1, v2] (linear speed along the heading, yaw rate), (4) and (29).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// q = [x, y, theta] [m, m, rad]
    pub q: Vector3<f64>,
    /// v = [v1, v2] [m/s, rad/s]
    pub v: Vector2<f64>,
}

impl PlantState {
    /// Number of scalars in the state.
    pub const DIM: usize = 5;

    /// A state from q and v.
    pub fn new(q: Vector3<f64>, v: Vector2<f64>) -> Self {
        Self { q, v }
    }

    /// Read a state from the first five entries of a flat slice [x, y, theta, v1, v2].
    /// Returns `None` if the slice is shorter than five.
    #[inline(always)]
    pub fn from_slice(y: &[f64]) -> Option<Self> {
        if y.len() < Self::DIM {
            return None;
        }
        Some(Self {
            q: Vector3::new(y[0], y[1], y[2]),
            v: Vector2::new(y[3], y[4]),
        })
    }

    /// Write the state into the first five entries of `y` (no-op if `y` is too short).
    #[inline(always)]
    pub fn write_to(&self, y: &mut [f64]) {
        if let Some(dst) = y.get_mut(..Self::DIM) {
            dst[..3].copy_from_slice(self.q.as_slice());
            dst[3..].copy_from_slice(self.v.as_slice());
        }
    }
}

/// What a controller may read from the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Measured configuration q.
    pub q: Vector3<f64>,
    /// Measured velocities v.
    pub v: Vector2<f64>,
}

/// The true, uncertain system: (1)-(5), for the unicycle (29).
pub trait Plant {
    /// Write the derivative of `x` at time `t` under wheel torques `tau` into `dx`. `tau` is
    /// what the wheels apply: the simulators pass [`Plant::applied_torque`] of the command.
    /// `trig` holds sin/cos of `x.q[2]`, already computed by the caller.
    fn derivative(
        &self,
        t: f64,
        x: &PlantState,
        trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState,
    );

    /// What a sensor reports for the true state `x` at time `t` (default: the exact state).
    fn measure(&self, _t: f64, x: &PlantState) -> Measurement {
        Measurement { q: x.q, v: x.v }
    }

    /// The torque the wheels really apply for a command `tau` (default: all of it). A plant
    /// with actuator limits saturates here; the simulators hand the result to
    /// [`Plant::derivative`] and record it in the log's `tau_applied`.
    fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        *tau
    }
}

/// A borrowed plant is a plant (so a simulator can run over borrowed parts).
impl<T: Plant + ?Sized> Plant for &T {
    #[inline(always)]
    fn derivative(
        &self,
        t: f64,
        x: &PlantState,
        trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState,
    ) {
        (**self).derivative(t, x, trig, tau, dx)
    }

    #[inline(always)]
    fn measure(&self, t: f64, x: &PlantState) -> Measurement {
        (**self).measure(t, x)
    }

    #[inline(always)]
    fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        (**self).applied_torque(tau)
    }
}

//! The true system being controlled.
//!
//! A [`Plant`] owns its parameters and writes its state derivative in place. A controller never
//! sees a plant's parameters: the simulator hands it only the measured `q` and `v`.

pub mod car;
mod disturbance;
mod noise;
pub mod random;
mod system;
pub mod traction;
mod unicycle;

pub use car::CarDynamics;
pub use disturbance::SinusoidalDisturbance;
pub use noise::{BandLimitedNoise, SensorNoise, NOISE_TERMS};
pub use system::SystemDynamics;
pub use unicycle::UnicycleDynamics;

use nalgebra::{SVector, Vector2};

use crate::chained::unicycle::HeadingTrig;

/// Each torque clipped to [-limit, limit] (no limit: the torque itself): what every plant's
/// [`Plant::applied_torque`] does.
#[inline(always)]
pub(crate) fn saturate(limit: Option<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
    match limit {
        None => *tau,
        Some(l) => Vector2::new(tau[0].clamp(-l, l), tau[1].clamp(-l, l)),
    }
}

/// Viscous friction coefficients, each >= 0 (errors name `field[i]`).
pub(crate) fn friction(field: &str, d: [f64; 2]) -> crate::error::Result<Vector2<f64>> {
    for (i, di) in d.iter().enumerate() {
        crate::validate::non_negative(&format!("{field}[{i}]"), *di)?;
    }
    Ok(d.into())
}

/// The mechanical state of a robot with `N` configuration coordinates and two reduced
/// velocities, (4): for the unicycle (N = 3, the default) q = [x, y, theta] and v = [v1, v2]
/// (linear speed along the heading, yaw rate), (29). Every robot here has its heading at q\[2\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState<const N: usize = 3> {
    /// q, the configuration (the unicycle's [x, y, theta] [m, m, rad])
    pub q: SVector<f64, N>,
    /// v, the reduced velocities (the unicycle's [v1, v2] [m/s, rad/s])
    pub v: Vector2<f64>,
}

impl<const N: usize> PlantState<N> {
    /// Number of scalars in the state: N + 2.
    pub const DIM: usize = N + 2;

    /// A state from q and v.
    pub fn new(q: SVector<f64, N>, v: Vector2<f64>) -> Self {
        Self { q, v }
    }

    /// Read a state from the first N + 2 entries of a flat slice [q, v]. Returns `None` if the
    /// slice is shorter.
    #[inline(always)]
    pub fn from_slice(y: &[f64]) -> Option<Self> {
        let y = y.get(..Self::DIM)?;
        Some(Self {
            q: SVector::from_column_slice(&y[..N]),
            v: Vector2::new(y[N], y[N + 1]),
        })
    }

    /// Write the state into the first N + 2 entries of `y` (no-op if `y` is too short).
    #[inline(always)]
    pub fn write_to(&self, y: &mut [f64]) {
        if let Some(dst) = y.get_mut(..Self::DIM) {
            dst[..N].copy_from_slice(self.q.as_slice());
            dst[N..].copy_from_slice(self.v.as_slice());
        }
    }
}

/// What a controller may read from the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const N: usize = 3> {
    /// Measured configuration q.
    pub q: SVector<f64, N>,
    /// Measured velocities v.
    pub v: Vector2<f64>,
}

/// The true, uncertain system: (1)-(5), for a robot with `N` configuration coordinates (the
/// unicycle (29) by default).
pub trait Plant<const N: usize = 3> {
    /// Write the derivative of `x` at time `t` under wheel torques `tau` into `dx`. `tau` is
    /// what the wheels apply: the simulators pass [`Plant::applied_torque`] of the command.
    /// `trig` holds sin/cos of `x.q[2]`, already computed by the caller.
    fn derivative(
        &self,
        t: f64,
        x: &PlantState<N>,
        trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState<N>,
    );

    /// What a sensor reports for the true state `x` at time `t` (default: the exact state).
    fn measure(&self, _t: f64, x: &PlantState<N>) -> Measurement<N> {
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
impl<const N: usize, T: Plant<N> + ?Sized> Plant<N> for &T {
    #[inline(always)]
    fn derivative(
        &self,
        t: f64,
        x: &PlantState<N>,
        trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState<N>,
    ) {
        (**self).derivative(t, x, trig, tau, dx)
    }

    #[inline(always)]
    fn measure(&self, t: f64, x: &PlantState<N>) -> Measurement<N> {
        (**self).measure(t, x)
    }

    #[inline(always)]
    fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        (**self).applied_torque(tau)
    }
}

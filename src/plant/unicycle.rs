//! The unicycle wheeled robot of Section 4, model (29), with optional real-world effects.

use nalgebra::{Vector2, Vector3};

use super::{BandLimitedNoise, Measurement, Plant, PlantState, SensorNoise, SinusoidalDisturbance};
use crate::chained::model::{Geometry, Inertia};
use crate::chained::unicycle::HeadingTrig;
use crate::error::Result;
use crate::validate;

/// The true unicycle dynamics (29):
///
/// x' = v1 cos(theta), y' = v1 sin(theta), theta' = v2,
/// M1 v' + C1 v + G1 + d1(t) = B1 sat(tau) - D v, with M1 = diag(m0, I0), C1 = 0, G1 = 0,
/// B1 = 1/R [[1, 1], [L, -L]].
///
/// The paper's plant has no friction (D = 0), no torque limit and exact sensors; each of those
/// is an option here: viscous friction D = diag(d1, d2), a symmetric limit on each wheel's
/// torque, a sinusoidal and a band-limited random disturbance d1(t), and sensor noise.
///
/// The saturation sat is [`Plant::applied_torque`]; [`Plant::derivative`] takes the torque it
/// returns (the simulators pass it), so a caller of `derivative` applies the limit first.
#[derive(Debug, Clone, PartialEq)]
pub struct UnicycleDynamics {
    inertia: Inertia,
    geometry: Geometry,
    disturbance: SinusoidalDisturbance,
    noise: Option<BandLimitedNoise>,
    friction: Vector2<f64>,
    torque_limit: Option<f64>,
    sensor: Option<SensorNoise>,
    /// 1/m0, 1/I0, 1/R, precomputed (divisions sit on the evaluation's critical path)
    inv: [f64; 3],
}

impl UnicycleDynamics {
    /// A plant from validated parameters (see [`Inertia::new`], [`Geometry::new`]).
    pub fn new(inertia: Inertia, geometry: Geometry, disturbance: SinusoidalDisturbance) -> Self {
        Self {
            inertia,
            geometry,
            disturbance,
            noise: None,
            friction: Vector2::zeros(),
            torque_limit: None,
            sensor: None,
            inv: [
                1.0 / inertia.mass,
                1.0 / inertia.inertia,
                1.0 / geometry.wheel_radius,
            ],
        }
    }

    /// Viscous friction D = diag(d1 [N s/m], d2 [N m s/rad]), both >= 0.
    pub fn with_friction(mut self, friction: [f64; 2]) -> Result<Self> {
        self.friction = super::friction("friction", friction)?;
        Ok(self)
    }

    /// Each wheel's torque is clipped to [-limit, limit] [N m] (limit > 0), by
    /// [`Plant::applied_torque`].
    pub fn with_torque_limit(mut self, limit: f64) -> Result<Self> {
        self.torque_limit = Some(validate::positive("torque_limit", limit)?);
        Ok(self)
    }

    /// Add a band-limited random disturbance to d1(t).
    pub fn with_noise_disturbance(mut self, noise: BandLimitedNoise) -> Self {
        self.noise = Some(noise);
        self
    }

    /// Corrupt what the controller reads.
    pub fn with_sensor_noise(mut self, sensor: SensorNoise) -> Self {
        self.sensor = if sensor.is_zero() { None } else { Some(sensor) };
        self
    }

    /// The true inertial parameters (for baselines that are allowed to know them, and tests).
    pub fn inertia(&self) -> &Inertia {
        &self.inertia
    }

    /// The true wheel geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The sinusoidal part of d1(t).
    pub fn disturbance(&self) -> &SinusoidalDisturbance {
        &self.disturbance
    }

    /// Viscous friction coefficients.
    pub fn friction(&self) -> Vector2<f64> {
        self.friction
    }

    /// The wheel torque limit, if any.
    pub fn torque_limit(&self) -> Option<f64> {
        self.torque_limit
    }

    /// Whether d(t) may be non-zero ([`UnicycleDynamics::total_disturbance`] is exactly zero
    /// otherwise).
    pub(crate) fn is_disturbed(&self) -> bool {
        !self.disturbance.is_zero() || self.noise.is_some()
    }

    /// Whether the controller reads the state exactly (no sensor noise).
    #[cfg(feature = "scenario")]
    pub(crate) fn measures_exactly(&self) -> bool {
        self.sensor.is_none()
    }

    /// 1/m0, 1/I0, 1/R, as [`Plant::derivative`] uses them.
    pub(crate) fn inverses(&self) -> [f64; 3] {
        self.inv
    }

    /// The torque the wheels really apply for a command `tau` (after saturation).
    #[inline(always)]
    pub fn saturate(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        super::saturate(self.torque_limit, tau)
    }

    /// d1(t): the sinusoid plus the band-limited noise.
    #[inline(always)]
    pub fn total_disturbance(&self, t: f64) -> Vector2<f64> {
        let d = self.disturbance.at(t);
        match &self.noise {
            None => d,
            Some(n) => d + n.at(t),
        }
    }
}

impl Plant for UnicycleDynamics {
    #[inline(always)]
    fn derivative(
        &self,
        t: f64,
        x: &PlantState,
        trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState,
    ) {
        let v1 = x.v[0];
        dx.q = Vector3::new(v1 * trig.cos, v1 * trig.sin, x.v[1]);
        let [inv_m, inv_i, inv_r] = self.inv;
        let d = self.total_disturbance(t);
        let force = (tau[0] + tau[1]) * inv_r - d[0] - self.friction[0] * x.v[0];
        let torque =
            self.geometry.half_axle * (tau[0] - tau[1]) * inv_r - d[1] - self.friction[1] * x.v[1];
        dx.v = Vector2::new(force * inv_m, torque * inv_i);
    }

    /// The command clipped to the torque limit, if any ([`UnicycleDynamics::saturate`]).
    #[inline(always)]
    fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        self.saturate(tau)
    }

    #[inline(always)]
    fn measure(&self, t: f64, x: &PlantState) -> Measurement {
        match &self.sensor {
            None => Measurement { q: x.q, v: x.v },
            Some(s) => s.measure(t, x),
        }
    }
}

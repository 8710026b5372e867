//! The unicycle wheeled robot of Section 4, model (29).

use nalgebra::{Vector2, Vector3};

use super::{Plant, PlantState, SinusoidalDisturbance};
use crate::chained::HeadingTrig;
use crate::model::{Geometry, Inertia};

/// The true unicycle dynamics (29):
///
/// x' = v1 cos(theta), y' = v1 sin(theta), theta' = v2,
/// M1 v' + C1 v + G1 + d1(t) = B1 tau, with M1 = diag(m0, I0), C1 = 0, G1 = 0,
/// B1 = 1/R [[1, 1], [L, -L]].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleDynamics {
    inertia: Inertia,
    geometry: Geometry,
    disturbance: SinusoidalDisturbance,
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
            inv: [
                1.0 / inertia.mass,
                1.0 / inertia.inertia,
                1.0 / geometry.wheel_radius,
            ],
        }
    }

    /// The true inertial parameters (for baselines that are allowed to know them, and tests).
    pub fn inertia(&self) -> &Inertia {
        &self.inertia
    }

    /// The true wheel geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The disturbance d1(t).
    pub fn disturbance(&self) -> &SinusoidalDisturbance {
        &self.disturbance
    }
}

impl Plant for UnicycleDynamics {
    #[inline]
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
        let d = self.disturbance.at(t);
        let force = (tau[0] + tau[1]) * inv_r - d[0];
        let torque = self.geometry.half_axle * (tau[0] - tau[1]) * inv_r - d[1];
        dx.v = Vector2::new(force * inv_m, torque * inv_i);
    }
}

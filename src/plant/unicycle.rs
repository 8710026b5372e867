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
}

impl UnicycleDynamics {
    /// A plant from validated parameters (see [`Inertia::new`], [`Geometry::new`]).
    pub fn new(inertia: Inertia, geometry: Geometry, disturbance: SinusoidalDisturbance) -> Self {
        Self {
            inertia,
            geometry,
            disturbance,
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
        let f = self.geometry.b1_mul(tau) - self.disturbance.at(t);
        dx.v = Vector2::new(f[0] / self.inertia.mass, f[1] / self.inertia.inertia);
    }
}

//! Charts: the chained coordinates a reference gives the robot's configuration.
//!
//! The paper's method needs a chained form (11), not one particular chart. Which chart to use is
//! a property of the reference ([`crate::Reference::chart_point`] and
//! [`crate::Reference::chained`], which must agree):
//!
//! - the **world chart** (the paper's, [`world_point`]): x1 = theta, x2 = x sin(theta) -
//!   y cos(theta), x3 = x cos(theta) + y sin(theta), taken in a fixed frame ([`Frame`]); its u1d = w_d must not vanish (Assumption 3), and its gains scale with the
//!   distance from the frame's origin;
//! - the **path chart** ([`PathChart`]): the robot's projection onto the reference's path, its
//!   lateral deviation and heading error (Samson's chained form), independent of any frame and
//!   with u1d = 1 for any forward motion, straight or curved; the car's counterpart
//!   ([`car_path_point`]) adds the steering coordinate x4.
//!
//! Each gives X = T1(q), u = T2^-1(q) v and the input map T2 the law needs for B2^+ (22).

mod car_path;
mod frame;
mod path;

pub use car_path::{car_path_configuration, car_path_point, PathJet};
pub use frame::Frame;
pub use path::{configuration, path_reference, PathChart};

use nalgebra::{Matrix2, SVector, Vector2};

use crate::chained::model::Geometry;
use crate::chained::unicycle::{b2_pinv_mul, t1_with, velocity_to_chained, HeadingTrig};
use crate::plant::Measurement;

/// The input map v = T2 u at one configuration, as the law needs it: B2^+ = (T2^T B1)^-1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputMatrix {
    /// The world chart: T2 = [[x2, 1], [1, 0]].
    World {
        /// x2
        x2: f64,
    },
    /// Any other chart: T2^-T, the transpose of T2^-1.
    General {
        /// T2^-T
        t2_inv_t: Matrix2<f64>,
    },
}

impl InputMatrix {
    /// B2^+ f = B1^-1 T2^-T f: the wheel torques that produce the chained-form force f.
    #[inline(always)]
    pub fn b2_pinv_mul(&self, geometry: &Geometry, f: &Vector2<f64>) -> Vector2<f64> {
        match self {
            InputMatrix::World { x2 } => b2_pinv_mul(geometry, *x2, f),
            InputMatrix::General { t2_inv_t } => {
                let g = t2_inv_t * f;
                // B1 = 1/R [[1, 1], [L, -L]], B1^-1 = R/2 [[1, 1/L], [1, -1/L]]
                let (r, l) = (geometry.wheel_radius, geometry.half_axle);
                Vector2::new(0.5 * r * (g[0] + g[1] / l), 0.5 * r * (g[0] - g[1] / l))
            }
        }
    }

    /// T2 (v = T2 u).
    pub fn t2(&self) -> Matrix2<f64> {
        match self {
            InputMatrix::World { x2 } => crate::chained::unicycle::t2(*x2),
            InputMatrix::General { t2_inv_t } => t2_inv_t
                .transpose()
                .try_inverse()
                .unwrap_or_else(|| Matrix2::from_element(f64::NAN)),
        }
    }

    /// Whether this is the world chart's (computed torque's M2, C2 are written for it).
    pub fn is_world(&self) -> bool {
        matches!(self, InputMatrix::World { .. })
    }
}

/// The measured configuration in a chart: X = T1(q), u = T2^-1(q) v and T2, for a chain of
/// length `N` (3 for the unicycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartPoint<const N: usize = 3> {
    /// X
    pub x: SVector<f64, N>,
    /// u
    pub u: Vector2<f64>,
    /// v = T2 u
    pub input: InputMatrix,
}

/// The world chart at the measurement `m` (`trig` = sin/cos of its heading), in the world
/// frame itself.
#[inline(always)]
pub fn world_point(m: &Measurement, trig: HeadingTrig) -> ChartPoint {
    let x = t1_with(&m.q, trig);
    let u = velocity_to_chained(x[1], &m.v);
    ChartPoint {
        x,
        u,
        input: InputMatrix::World { x2: x[1] },
    }
}

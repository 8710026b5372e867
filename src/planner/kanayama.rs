//! Kanayama's kinematic tracking law (Kanayama, Kimura, Miyazaki, Noguchi, 1990), the classic
//! unicycle baseline, as a [`KinematicPlanner`] so it drives the same torque loop as (17).

use nalgebra::{Vector2, Vector3};

use crate::error::Result;
use crate::fastmath;
use crate::planner::{KinematicPlanner, Plan};
use crate::reference::ChainedRef;
use crate::validate;

/// With the tracking error in the robot's frame, e = [e_x, e_y, e_theta] = R(theta)^T (q_d - q),
///
/// v_c = v_r cos(e_theta) + kx e_x,  w_c = w_r + v_r (ky e_y + ktheta sin(e_theta)),
///
/// returned as the chained u* = T2^-1 v_c (u1* = w_c, u2* = v_c - w_c x2) with its analytic
/// derivative. The error is computed from the chained states directly:
/// e_x = x3d cos(e_theta) + x2d sin(e_theta) - x3, e_y = x3d sin(e_theta) - x2d cos(e_theta) + x2,
/// e_theta = x1d - x1. There is no P here, so the cross term of (22) is zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KanayamaPlanner {
    kx: f64,
    ky: f64,
    ktheta: f64,
}

impl KanayamaPlanner {
    /// Validated constructor: kx [1/s], ky [1/m^2], ktheta [1/m], all > 0.
    pub fn new(kx: f64, ky: f64, ktheta: f64) -> Result<Self> {
        Ok(Self {
            kx: validate::positive("kx", kx)?,
            ky: validate::positive("ky", ky)?,
            ktheta: validate::positive("ktheta", ktheta)?,
        })
    }

    /// Kanayama et al.'s example gains: kx = 10, ky = 64, ktheta = 16.
    pub fn classic() -> Self {
        Self {
            kx: 10.0,
            ky: 64.0,
            ktheta: 16.0,
        }
    }

    /// (kx, ky, ktheta).
    pub fn gains(&self) -> (f64, f64, f64) {
        (self.kx, self.ky, self.ktheta)
    }
}

impl KinematicPlanner<3> for KanayamaPlanner {
    #[inline(always)]
    fn plan(&self, x: &Vector3<f64>, x_dot: &Vector3<f64>, r: &ChainedRef<3>) -> Plan<3> {
        let x_e = x - r.x;
        let x_e_dot = x_dot - r.x_dot;
        let (xd, xd_dot) = (r.x, r.x_dot);
        let eth = -x_e[0];
        let eth_dot = -x_e_dot[0];
        let (s, c) = fastmath::sin_cos(eth);
        let ex = xd[2] * c + xd[1] * s - x[2];
        let ey = xd[2] * s - xd[1] * c + x[1];
        let ex_dot =
            xd_dot[2] * c - xd[2] * s * eth_dot + xd_dot[1] * s + xd[1] * c * eth_dot - x_dot[2];
        let ey_dot =
            xd_dot[2] * s + xd[2] * c * eth_dot - xd_dot[1] * c + xd[1] * s * eth_dot + x_dot[1];
        // the reference's robot-frame velocities from the chained ones: v_r = u2d + x2d u1d,
        // w_r = u1d
        let (u1d, u2d) = (r.u[0], r.u[1]);
        let (u1d_dot, u2d_dot) = (r.u_dot[0], r.u_dot[1]);
        let vr = u2d + xd[1] * u1d;
        let vr_dot = u2d_dot + xd_dot[1] * u1d + xd[1] * u1d_dot;
        let (wr, wr_dot) = (u1d, u1d_dot);
        let vc = vr * c + self.kx * ex;
        let wc = wr + vr * (self.ky * ey + self.ktheta * s);
        let vc_dot = vr_dot * c - vr * s * eth_dot + self.kx * ex_dot;
        let wc_dot = wr_dot
            + vr_dot * (self.ky * ey + self.ktheta * s)
            + vr * (self.ky * ey_dot + self.ktheta * c * eth_dot);
        Plan {
            x_e,
            x_e_dot,
            u_star: Vector2::new(wc, vc - wc * x[1]),
            u_star_dot: Vector2::new(wc_dot, vc_dot - wc_dot * x[1] - wc * x_dot[1]),
            p_xe: Vector3::zeros(),
            cross: Vector2::zeros(),
        }
    }
}

//! Kanayama's law: the chained-coordinate error equals the robot-frame error, and u*' is the
//! derivative of u*.

use nalgebra::{Vector2, Vector3};
use nhtrack::chained::unicycle::{t1, t1_inverse};
use nhtrack::{ChainedRef, KanayamaPlanner, KinematicPlanner};

#[test]
fn u_star_matches_the_robot_frame_law() {
    let p = KanayamaPlanner::new(2.0, 5.0, 3.0).unwrap();
    let q = Vector3::new(1.2, -0.4, 0.7);
    let qd = Vector3::new(0.9, 0.3, 1.1);
    let (vr, wr) = (1.5, 0.8);
    let x = t1(&q);
    let xd = t1(&qd);
    let r = ChainedRef::<3> {
        x: xd,
        x_dot: Vector3::zeros(),
        u: Vector2::new(wr, vr - wr * xd[1]),
        u_dot: Vector2::zeros(),
    };
    let plan = p.plan(&x, &Vector3::zeros(), &r);
    // the law written in the robot frame
    let (s, c) = q[2].sin_cos();
    let (dx, dy) = (qd[0] - q[0], qd[1] - q[1]);
    let (ex, ey, eth) = (c * dx + s * dy, -s * dx + c * dy, qd[2] - q[2]);
    let vc = vr * eth.cos() + 2.0 * ex;
    let wc = wr + vr * (5.0 * ey + 3.0 * eth.sin());
    assert!((plan.u_star[0] - wc).abs() < 1e-12);
    assert!((plan.u_star[1] - (vc - wc * x[1])).abs() < 1e-12);
    assert!((t1_inverse(&x) - q).amax() < 1e-12);
}

#[test]
fn u_star_dot_is_the_derivative_of_u_star() {
    let p = KanayamaPlanner::classic();
    let x = |t: f64| Vector3::new(0.3 + 1.1 * t, 2.0 + 0.2 * (1.3 * t).sin(), 0.1 * t.cos());
    let x_dot = |t: f64| Vector3::new(1.1, 0.26 * (1.3 * t).cos(), -0.1 * t.sin());
    let r = |t: f64| ChainedRef::<3> {
        x: Vector3::new(t, 2.0 + 0.1 * t.sin(), 0.05 * t),
        x_dot: Vector3::new(1.0, 0.1 * t.cos(), 0.05),
        u: Vector2::new(1.0 + 0.2 * (0.7 * t).sin(), 0.3 * t.cos()),
        u_dot: Vector2::new(0.14 * (0.7 * t).cos(), -0.3 * t.sin()),
    };
    let h = 1e-6;
    for k in 0..30 {
        let t = 0.3 * k as f64;
        let plan = p.plan(&x(t), &x_dot(t), &r(t));
        let fd = (p.plan(&x(t + h), &x_dot(t + h), &r(t + h)).u_star
            - p.plan(&x(t - h), &x_dot(t - h), &r(t - h)).u_star)
            / (2.0 * h);
        assert!(
            (fd - plan.u_star_dot).amax() < 1e-5 * (1.0 + fd.amax()),
            "t = {t}: {fd} vs {}",
            plan.u_star_dot
        );
        assert_eq!(plan.cross, Vector2::zeros());
    }
}

#[test]
fn gains_are_validated() {
    assert!(KanayamaPlanner::new(0.0, 1.0, 1.0)
        .unwrap_err()
        .to_string()
        .starts_with("kx"));
    assert!(KanayamaPlanner::new(1.0, -1.0, 1.0)
        .unwrap_err()
        .to_string()
        .starts_with("ky"));
    assert!(KanayamaPlanner::new(1.0, 1.0, f64::NAN)
        .unwrap_err()
        .to_string()
        .starts_with("ktheta"));
}

//! The chained transform of Section 4 against the original model (29).

mod common;

use common::Rng;
use nalgebra::{Matrix2, Vector2, Vector3};
use nhtrack::chained::unicycle::{
    b2, b2_pinv, c2, chained_rate, chained_to_velocity, m2, t1, t1_inverse, t2, t2_inverse,
    velocity_to_chained,
};
use nhtrack::{Geometry, Inertia};

#[test]
fn t1_and_t2_round_trip_on_random_configurations() {
    let mut rng = Rng::new(1);
    for _ in 0..1000 {
        let q = Vector3::new(
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(-20.0, 20.0),
        );
        let back = t1_inverse(&t1(&q));
        assert!(
            (back - q).amax() < 1e-12 * (1.0 + q.amax()),
            "T1 round trip: {q} -> {back}"
        );
        let x2 = t1(&q)[1];
        let v = Vector2::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        let u = velocity_to_chained(x2, &v);
        assert!((chained_to_velocity(x2, &u) - v).amax() < 1e-12 * (1.0 + x2.abs()));
        assert!((t2(x2) * t2_inverse(x2) - Matrix2::identity()).amax() < 1e-12);
        assert!((t2(x2) * u - v).amax() < 1e-12 * (1.0 + x2.abs()));
    }
}

/// Integrate (29)'s kinematics under a random smooth v(t) and compare X' by central finite
/// difference with the chained kinematics (11) under u = T2^-1 v.
#[test]
fn chained_kinematics_equal_the_unicycle_kinematics_along_a_random_run() {
    let mut rng = Rng::new(7);
    let a: [f64; 6] = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
    let v_of = |t: f64| {
        Vector2::new(
            a[0] + a[1] * (a[2] * t).sin(),
            a[3] + a[4] * (a[5] * t).cos(),
        )
    };
    let f = |t: f64, q: &Vector3<f64>| {
        let v = v_of(t);
        Vector3::new(v[0] * q[2].cos(), v[0] * q[2].sin(), v[1])
    };
    let h = 1e-4;
    let mut q = Vector3::new(1.0, -2.0, 0.3);
    let mut t = 0.0;
    let mut qs = vec![(t, q)];
    for _ in 0..20_000 {
        let k1 = f(t, &q);
        let k2 = f(t + h / 2.0, &(q + k1 * (h / 2.0)));
        let k3 = f(t + h / 2.0, &(q + k2 * (h / 2.0)));
        let k4 = f(t + h, &(q + k3 * h));
        q += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
        t += h;
        qs.push((t, q));
    }
    let mut worst = 0.0f64;
    for k in (1..qs.len() - 1).step_by(97) {
        let (t, q) = qs[k];
        let x_dot_fd = (t1(&qs[k + 1].1) - t1(&qs[k - 1].1)) / (2.0 * h);
        let x = t1(&q);
        let u = velocity_to_chained(x[1], &v_of(t));
        let x_dot = chained_rate(&x, &u);
        worst = worst.max((x_dot_fd - x_dot).amax());
    }
    assert!(worst < 1e-6, "finite difference vs (11): {worst:e}");
}

#[test]
fn m2_and_b2_are_the_transformed_m1_and_b1() {
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let inertia = Inertia::new(rng.uniform(0.1, 5.0), rng.uniform(0.1, 5.0)).unwrap();
        let geometry = Geometry::new(rng.uniform(0.05, 0.5), rng.uniform(0.1, 2.0)).unwrap();
        let x2 = rng.uniform(-10.0, 10.0);
        let t = t2(x2);
        let m2_ref = t.transpose() * inertia.m1() * t;
        assert!((m2(&inertia, x2) - m2_ref).amax() < 1e-12 * m2_ref.amax());
        let b2_ref = t.transpose() * geometry.b1();
        assert!((b2(&geometry, x2) - b2_ref).amax() < 1e-12 * b2_ref.amax());
        let left = b2(&geometry, x2) * b2_pinv(&geometry, x2);
        assert!(
            (left - Matrix2::identity()).amax() < 1e-10,
            "B2 B2^+ = {left}"
        );
        // B2^+ = B2^T (B2 B2^T)^-1 computed the long way
        let b = b2(&geometry, x2);
        let pinv_ref = b.transpose() * (b * b.transpose()).try_inverse().unwrap();
        assert!((b2_pinv(&geometry, x2) - pinv_ref).amax() < 1e-9 * pinv_ref.amax());
        // C2 = T2^T M1 T2' with T2' = [[x2', 0], [0, 0]]
        let x2_dot = rng.uniform(-3.0, 3.0);
        let c2_ref = t.transpose() * inertia.m1() * Matrix2::new(x2_dot, 0.0, 0.0, 0.0);
        assert!((c2(&inertia, x2, x2_dot) - c2_ref).amax() < 1e-12 * (1.0 + c2_ref.amax()));
    }
}

/// Property 2 for the chained dynamics: M2' - 2 C2 is skew-symmetric, with M2' by central
/// finite difference along a trajectory x2(t).
#[test]
fn m2_dot_minus_two_c2_is_skew_symmetric() {
    let inertia = Inertia::new(0.7, 0.3).unwrap();
    let x2_of = |t: f64| 2.0 + 0.5 * (1.3 * t).sin() - 0.2 * t;
    let x2_dot_of = |t: f64| 0.65 * (1.3 * t).cos() - 0.2;
    let h = 1e-5;
    for k in 0..50 {
        let t = 0.2 * k as f64;
        let m2_dot = (m2(&inertia, x2_of(t + h)) - m2(&inertia, x2_of(t - h))) / (2.0 * h);
        let s = m2_dot - 2.0 * c2(&inertia, x2_of(t), x2_dot_of(t));
        let sym = s + s.transpose();
        assert!(
            sym.amax() < 1e-8,
            "M2' - 2 C2 + its transpose = {sym} at t = {t}"
        );
        // and it is not trivially zero
        assert!(s.amax() > 1e-3 || x2_dot_of(t).abs() < 1e-3);
    }
}

//! The Riccati equation (18) and the planner (17).

mod common;

use common::{max_abs_diff, Rng};
use nalgebra::{SVector, Vector2, Vector3};
use nhtrack::{ChainedRef, KinematicPlanner, RiccatiPlanner, RiccatiWeights};

/// Closed form for n = 3 (P2 is 2 x 2), A = s [[0, 1], [0, 0]], B = [0, 1]^T, Q = q I, R = r:
/// b = s sqrt(q r), c = sqrt(r (q + 2 s u b)) with u = 1, a = s b c / r.
fn closed_form(q: f64, r: f64, s: f64) -> [f64; 4] {
    let b = s * (q * r).sqrt();
    let c = (r * (q + 2.0 * s * b)).sqrt();
    let a = s * b * c / r;
    [a, b, b, c]
}

#[test]
fn paper_p2_matches_the_closed_form_and_solves_18() {
    let planner = RiccatiPlanner::<3>::paper().unwrap();
    for s in [1.0, -1.0] {
        let p2 = planner.p2(s);
        let expect = closed_form(10.0, 0.01, s);
        assert!(
            max_abs_diff(p2.as_slice(), &expect) < 1e-9,
            "P2 = {p2}, expected {expect:?}"
        );
        assert!(
            planner.riccati_residual(s) < 1e-10,
            "residual {}",
            planner.riccati_residual(s)
        );
    }
    assert!((planner.p1() - (10.0f64 * 0.01).sqrt()).abs() < 1e-15);
}

#[test]
fn scipy_values_for_a_four_state_chain() {
    // scipy.linalg.solve_continuous_are(A, B, 10 I3, [[0.01]]) with A = superdiagonal ones,
    // B = [0, 0, 1]^T (scipy 1.17.1):
    let scipy = [
        17.63111599885686,
        10.542812568257318,
        0.3162277660168379,
        10.542812568257318,
        18.271927368498243,
        0.557544842470225,
        0.3162277660168379,
        0.557544842470225,
        0.3333930065994241,
    ];
    let planner = RiccatiPlanner::<4>::paper().unwrap();
    let p2 = planner.p2(1.0);
    assert!(max_abs_diff(p2.as_slice(), &scipy) < 1e-9, "P2 = {p2}");
    assert!(planner.riccati_residual(1.0) < 1e-10);
    // u1d < 0: P2 = D P2 D with D = diag(1, -1, 1)
    let neg = planner.p2(-1.0);
    let d = [1.0, -1.0, 1.0];
    for i in 0..3 {
        for j in 0..3 {
            assert!((neg[(i, j)] - d[i] * d[j] * p2[(i, j)]).abs() < 1e-9);
        }
    }
}

/// With Q2(t) = |u1d| Q2 and r2(t) = r2 / |u1d|, (18) holds with P2' = 0 for every u1d != 0.
#[test]
fn riccati_18_holds_for_time_varying_u1d() {
    let planner = RiccatiPlanner::<5>::new(RiccatiWeights {
        q1: 3.0,
        r1: 0.2,
        q2: vec![1.0, 2.0, 3.0, 4.0],
        r2: 0.05,
    })
    .unwrap();
    let p = planner.p2(1.0);
    let scale = p.amax();
    for k in 0..200 {
        let t = 0.05 * k as f64;
        let u1d = 0.3 + 1.7 * (0.5 * t).sin().powi(2);
        assert!(planner.riccati_residual(u1d) < 1e-10 * scale.max(1.0) * u1d.max(1.0));
        assert!(planner.riccati_residual(-u1d) < 1e-10 * scale.max(1.0) * u1d.max(1.0));
    }
}

/// u*' from the planner equals a central finite difference of u* along a smooth run.
#[test]
fn u_star_dot_is_the_derivative_of_u_star() {
    let planner = RiccatiPlanner::<3>::paper().unwrap();
    let mut rng = Rng::new(11);
    let c: [f64; 8] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
    // a smooth chained state and reference, with consistent derivatives
    let x = |t: f64| Vector3::new(c[0] + t, c[1] + (t * c[2]).sin(), c[3] * t.cos());
    let x_dot = |t: f64| Vector3::new(1.0, c[2] * (t * c[2]).cos(), -c[3] * t.sin());
    let r = |t: f64| {
        let u1 = 1.2 + 0.3 * (c[4] * t).sin();
        let u1_dot = 0.3 * c[4] * (c[4] * t).cos();
        let u2 = c[5] * (c[6] * t).cos();
        let u2_dot = -c[5] * c[6] * (c[6] * t).sin();
        ChainedRef::<3> {
            x: Vector3::new(t, 2.0 + c[7] * t.sin(), c[7] * t.cos()),
            x_dot: Vector3::new(1.0, c[7] * t.cos(), -c[7] * t.sin()),
            u: Vector2::new(u1, u2),
            u_dot: Vector2::new(u1_dot, u2_dot),
        }
    };
    let h = 1e-6;
    for k in 0..40 {
        let t = 0.25 * k as f64;
        let p = planner.plan(&x(t), &x_dot(t), &r(t));
        let up = planner.plan(&x(t + h), &x_dot(t + h), &r(t + h)).u_star;
        let um = planner.plan(&x(t - h), &x_dot(t - h), &r(t - h)).u_star;
        let fd: Vector2<f64> = (up - um) / (2.0 * h);
        assert!(
            (fd - p.u_star_dot).amax() < 1e-5 * (1.0 + fd.amax()),
            "t = {t}: {fd} vs {}",
            p.u_star_dot
        );
    }
}

/// (17) and the cross term restated by hand for n = 3.
#[test]
fn plan_restates_17_and_the_cross_term() {
    let planner = RiccatiPlanner::<3>::paper().unwrap();
    let x = SVector::<f64, 3>::new(0.4, 2.3, -0.2);
    let xd = SVector::<f64, 3>::new(0.1, 2.0, 0.05);
    let r = ChainedRef::<3> {
        x: xd,
        x_dot: SVector::<f64, 3>::new(1.0, 0.05, 0.0),
        u: Vector2::new(1.0, 0.0),
        u_dot: Vector2::zeros(),
    };
    let p = planner.plan(&x, &SVector::<f64, 3>::new(1.1, -0.22, 0.3), &r);
    let e = x - xd;
    let [a, b, _, c] = closed_form(10.0, 0.01, 1.0);
    let p2z = [a * e[1] + b * e[2], b * e[1] + c * e[2]];
    let p1 = 0.1f64.sqrt();
    assert!((p.u_star[0] - (-p1 / 0.01 * e[0] + 1.0)).abs() < 1e-9);
    assert!((p.u_star[1] - (-p2z[1] / 0.01)).abs() < 1e-9);
    assert!((p.cross[0] - (p1 * e[0] + x[2] * p2z[0])).abs() < 1e-9);
    assert!((p.cross[1] - p2z[1]).abs() < 1e-9);
}

#[test]
fn bad_weights_are_named() {
    let mut w = RiccatiWeights::paper(3);
    w.q2 = vec![1.0];
    let e = RiccatiPlanner::<3>::new(w).unwrap_err().to_string();
    assert!(e.contains("q2"), "{e}");
    for (name, f) in [
        (
            "q1",
            (|w: &mut RiccatiWeights| w.q1 = 0.0) as fn(&mut RiccatiWeights),
        ),
        ("r1", |w| w.r1 = -1.0),
        ("r2", |w| w.r2 = f64::NAN),
        ("q2[1]", |w| w.q2[1] = 0.0),
    ] {
        let mut w = RiccatiWeights::paper(3);
        f(&mut w);
        let e = RiccatiPlanner::<3>::new(w).unwrap_err().to_string();
        assert!(e.starts_with(name), "{name}: {e}");
    }
}

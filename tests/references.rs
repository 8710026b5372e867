//! The references of `nhtrack::reference` (Circle, Arc, SpeedProfile, PathSpline): the
//! nonholonomic constraint, analytic derivatives against finite differences, the chained image,
//! agreement with closed forms and with an independent integration, and input validation.

use std::f64::consts::PI;

use nalgebra::SVector;
use nhtrack::chained::unicycle::HeadingTrig;
use nhtrack::reference::{
    Arc, ChainedRef, PathSpline, Reference, Requirement, Sines, SpeedProfile, Spline,
};
use nhtrack::{Circle, Error};

/// Finite-difference step [s].
const FD: f64 = 1e-5;

/// Central difference of a vector-valued function.
fn central<const D: usize>(f: impl Fn(f64) -> SVector<f64, D>, t: f64) -> SVector<f64, D> {
    (f(t + FD) - f(t - FD)) / (2.0 * FD)
}

/// The field an error names.
fn field(e: &Error) -> &str {
    match e {
        Error::NonFinite { field, .. }
        | Error::NonPositive { field, .. }
        | Error::Negative { field, .. }
        | Error::Length { field, .. }
        | Error::Invalid { field, .. } => field,
        _ => "",
    }
}

/// q_d' = S(q_d) v_d, v_d' and the chained image against finite differences at `times`.
fn check_consistency<R: Reference>(name: &str, r: &R, times: &[f64], tol: f64) {
    for &t in times {
        let s = r.sample(t);
        let dq = central(|t| r.sample(t).q, t);
        let (sin, cos) = s.q[2].sin_cos();
        let constraint = [s.v[0] * cos, s.v[0] * sin, s.v[1]];
        for k in 0..3 {
            assert!(
                (dq[k] - constraint[k]).abs() < tol,
                "{name}: q_d'[{k}] at t = {t}: finite difference {} vs S(q_d) v_d {}",
                dq[k],
                constraint[k]
            );
        }
        let dv = central(|t| r.sample(t).v, t);
        assert!(
            (dv - s.v_dot).amax() < tol,
            "{name}: v_d' at t = {t}: finite difference {dv} vs {}",
            s.v_dot
        );

        let c = r.chained(t);
        let from_sample = ChainedRef::from_sample(&s, HeadingTrig::of(s.q[2]));
        let scale = 1.0 + s.q.amax();
        assert!(
            (c.x - from_sample.x).amax() < 1e-12 * scale
                && (c.u - from_sample.u).amax() < 1e-12 * scale
                && (c.x_dot - from_sample.x_dot).amax() < 1e-12 * scale
                && (c.u_dot - from_sample.u_dot).amax() < 1e-12 * scale,
            "{name}: chained(t) and from_sample disagree at t = {t}"
        );
        let dx = central(|t| r.chained(t).x, t);
        assert!(
            (dx - c.x_dot).amax() < tol,
            "{name}: X_d' at t = {t}: finite difference {dx} vs {}",
            c.x_dot
        );
        let du = central(|t| r.chained(t).u, t);
        assert!(
            (du - c.u_dot).amax() < tol,
            "{name}: u_d' at t = {t}: finite difference {du} vs {}",
            c.u_dot
        );
        assert!(c.u[0] != 0.0, "{name}: u1d vanishes at t = {t}");
    }
}

fn grid(start: f64, end: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|k| start + (end - start) * k as f64 / n as f64)
        .collect()
}

fn wavy_profile() -> SpeedProfile {
    let v = Sines::new(1.5, &[0.3, 0.1], &[0.7, 2.3], &[0.2, 0.0]).unwrap();
    let w = Sines::new(0.8, &[0.3, 0.05], &[1.1, 0.0], &[0.5, 1.0]).unwrap();
    SpeedProfile::new(0.4, -1.2, 0.3, v, w, 20.0).unwrap()
}

/// An ellipse with semi-axes 3 and 1.5 travelled twice counter-clockwise, sampled every 0.1 s.
fn ellipse() -> (Vec<f64>, PathSpline) {
    let t = grid(0.0, 12.0, 120);
    let x: Vec<f64> = t.iter().map(|t| 3.0 * t.cos()).collect();
    let y: Vec<f64> = t.iter().map(|t| 1.5 * t.sin()).collect();
    let path = PathSpline::new(&t, &x, &y).unwrap();
    (t, path)
}

#[test]
fn every_reference_satisfies_the_constraint_and_its_derivatives() {
    let times = grid(0.05, 19.95, 97);
    check_consistency("Circle::paper", &Circle::paper(), &times, 1e-6);
    check_consistency(
        "Circle(1.5, -0.8)",
        &Circle::new(1.5, -0.8).unwrap(),
        &times,
        1e-6,
    );
    check_consistency(
        "Arc",
        &Arc::new(1.0, -0.5, 0.3, 1.5, -0.7).unwrap(),
        &times,
        1e-6,
    );
    check_consistency(
        "Arc backwards",
        &Arc::new(0.0, 0.0, 0.0, -1.2, 0.4).unwrap(),
        &times,
        1e-6,
    );
    check_consistency(
        "Arc on the spot",
        &Arc::new(1.0, 2.0, 3.0, 0.0, 0.5).unwrap(),
        &times,
        1e-6,
    );
    check_consistency("SpeedProfile", &wavy_profile(), &times, 1e-6);

    // away from the knots, where v2d' (which contains x''') jumps
    let (knots, path) = ellipse();
    let inside: Vec<f64> = knots
        .windows(2)
        .step_by(3)
        .map(|w| w[0] + 0.37 * (w[1] - w[0]))
        .collect();
    check_consistency("PathSpline ellipse", &path, &inside, 1e-6);
}

#[test]
fn arc_matches_its_closed_form() {
    let (x0, y0, th0, v, w) = (0.5, -1.0, 2.0, 1.3, 0.6);
    let arc = Arc::new(x0, y0, th0, v, w).unwrap();
    for t in grid(0.0, 50.0, 997) {
        let s = arc.sample(t);
        let th = th0 + w * t;
        let x = x0 + v / w * (th.sin() - th0.sin());
        let y = y0 - v / w * (th.cos() - th0.cos());
        assert!(
            (s.q[0] - x).abs() < 1e-12 && (s.q[1] - y).abs() < 1e-12 && (s.q[2] - th).abs() < 1e-12,
            "t = {t}: {} vs [{x}, {y}, {th}]",
            s.q
        );
        assert_eq!(s.v, nalgebra::Vector2::new(v, w));
        assert_eq!(s.v_dot, nalgebra::Vector2::zeros());
    }
    assert_eq!(arc.horizon(), f64::INFINITY);
    assert_eq!(arc.radius(), v / w);
}

#[test]
fn arc_with_a_large_radius_stays_accurate() {
    // radius 3e7 m: the closed form cancels, the Taylor series in w t converges fast
    let (x0, y0, th0, v, w) = (1.0, 2.0, 0.4, 3.0, 1e-7);
    let arc = Arc::new(x0, y0, th0, v, w).unwrap();
    let (s0, c0) = th0.sin_cos();
    for t in grid(0.0, 100.0, 100) {
        let s = arc.sample(t);
        let (wt, t2, t3) = (w * t, t * t / 2.0, t * t * t / 6.0);
        let x = x0 + v * (t * c0 - w * t2 * s0 - w * w * t3 * c0);
        let y = y0 + v * (t * s0 + w * t2 * c0 - w * w * t3 * s0);
        assert!(
            (s.q[0] - x).abs() < 1e-10 && (s.q[1] - y).abs() < 1e-10,
            "t = {t}: {} vs Taylor [{x}, {y}]",
            s.q
        );
        assert!((s.q[2] - (th0 + wt)).abs() < 1e-15);
        let th = th0 + wt;
        let xc = x0 + v / w * (th.sin() - s0);
        let yc = y0 - v / w * (th.cos() - c0);
        assert!(
            (s.q[0] - xc).abs() < 1e-6 && (s.q[1] - yc).abs() < 1e-6,
            "t = {t}: {} vs closed form [{xc}, {yc}]",
            s.q
        );
    }
}

#[test]
fn the_paper_circle_is_an_arc() {
    let circle = Circle::paper();
    let arc = Arc::new(0.0, -2.0, 0.0, 2.0, 1.0).unwrap();
    assert_eq!(circle.sample(0.0).q, nalgebra::Vector3::new(0.0, -2.0, 0.0));
    for t in grid(0.0, 20.0, 401) {
        let (a, b) = (circle.sample(t), arc.sample(t));
        assert!(
            (a.q - b.q).amax() < 1e-12 && a.v == b.v && a.v_dot == b.v_dot,
            "t = {t}: circle {} vs arc {}",
            a.q,
            b.q
        );
        let (ca, cb) = (circle.chained(t), arc.chained(t));
        assert!((ca.x - cb.x).amax() < 1e-12 && (ca.u - cb.u).amax() < 1e-12);
    }
}

#[test]
fn sines_value_derivative_and_integral() {
    let (c, a, f, p) = (0.3, [0.7, -0.2, 0.5], [1.3, 0.0, 1e-9], [0.4, 1.1, -0.6]);
    let s = Sines::new(c, &a, &f, &p).unwrap();
    assert_eq!(s.len(), 3);
    assert!(!s.is_empty());
    assert_eq!(s.max_frequency(), 1.3);
    for t in grid(-5.0, 30.0, 70) {
        let value: f64 = c + (0..3).map(|i| a[i] * (f[i] * t + p[i]).sin()).sum::<f64>();
        assert!((s.value(t) - value).abs() < 1e-14, "value at {t}");
        let fd = (s.value(t + FD) - s.value(t - FD)) / (2.0 * FD);
        assert!((s.derivative(t) - fd).abs() < 1e-9, "derivative at {t}");
        // closed forms: a/f (cos p - cos(f t + p)); a sin(p) t for f = 0; the tiny frequency
        // by its Taylor series a (t sin p + f t^2/2 cos p)
        let integral = c * t
            + a[0] / f[0] * (p[0].cos() - (f[0] * t + p[0]).cos())
            + a[1] * p[1].sin() * t
            + a[2] * (t * p[2].sin() + f[2] * t * t / 2.0 * p[2].cos());
        assert!(
            (s.integral(t) - integral).abs() < 1e-13,
            "integral at {t}: {} vs {integral}",
            s.integral(t)
        );
    }
    assert_eq!(Sines::constant(2.5).unwrap().integral(2.0), 5.0);
}

#[test]
fn constant_speed_profile_is_the_arc() {
    // zero-amplitude terms and a frequency-0 term of zero amplitude change nothing
    let v = Sines::new(2.0, &[0.0], &[1.0], &[0.3]).unwrap();
    let w = Sines::new(1.0, &[0.0, 0.0], &[0.0, 3.0], &[1.0, 0.0]).unwrap();
    let (x0, y0, th0) = (0.3, -0.7, 0.5);
    let profile = SpeedProfile::new(x0, y0, th0, v, w, 10.0).unwrap();
    let arc = Arc::new(x0, y0, th0, 2.0, 1.0).unwrap();
    assert_eq!(profile.horizon(), 10.0);
    let mut times = grid(0.0, 10.0, 730);
    times.extend([0.01, 0.02, 5.0, 9.99, 9.995]);
    for t in times {
        let (p, a) = (profile.sample(t), arc.sample(t));
        assert!(
            (p.q - a.q).amax() < 1e-12 && (p.v - a.v).amax() < 1e-15,
            "t = {t}: profile {} vs arc {} (difference {:e})",
            p.q,
            a.q,
            (p.q - a.q).amax()
        );
        assert_eq!(p.v_dot, nalgebra::Vector2::zeros());
    }
    let constant = SpeedProfile::new(
        x0,
        y0,
        th0,
        Sines::constant(2.0).unwrap(),
        Sines::constant(1.0).unwrap(),
        10.0,
    )
    .unwrap();
    assert!((constant.sample(7.3).q - arc.sample(7.3).q).amax() < 1e-12);
}

#[test]
fn speed_profile_matches_an_independent_rk4_integration() {
    let profile = wavy_profile();
    let v = |t: f64| 1.5 + 0.3 * (0.7 * t + 0.2).sin() + 0.1 * (2.3 * t).sin();
    let w = |t: f64| 0.8 + 0.3 * (1.1 * t + 0.5).sin() + 0.05 * 1f64.sin();
    let rate = |t: f64, q: [f64; 3]| [v(t) * q[2].cos(), v(t) * q[2].sin(), w(t)];
    let mut q = [0.4, -1.2, 0.3];
    let dt = 1e-3;
    let steps_per_second = 1000;
    for step in 0..20 * steps_per_second {
        let t = step as f64 * dt;
        let add =
            |q: [f64; 3], k: [f64; 3], h: f64| [q[0] + h * k[0], q[1] + h * k[1], q[2] + h * k[2]];
        let k1 = rate(t, q);
        let k2 = rate(t + dt / 2.0, add(q, k1, dt / 2.0));
        let k3 = rate(t + dt / 2.0, add(q, k2, dt / 2.0));
        let k4 = rate(t + dt, add(q, k3, dt));
        for i in 0..3 {
            q[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if (step + 1) % steps_per_second == 0 {
            let t = (step + 1) as f64 * dt;
            let s = profile.sample(t);
            for (i, &rk4) in q.iter().enumerate() {
                assert!(
                    (s.q[i] - rk4).abs() < 1e-9,
                    "t = {t}: q_d[{i}] = {} vs RK4 {rk4}",
                    s.q[i]
                );
            }
            assert!((s.v[0] - v(t)).abs() < 1e-14 && (s.v[1] - w(t)).abs() < 1e-14);
        }
    }
    // clamped outside [0, T]
    assert_eq!(profile.sample(-1.0), profile.sample(0.0));
    assert_eq!(profile.sample(25.0), profile.sample(20.0));
    assert_eq!(profile.horizon(), 20.0);
}

#[test]
fn path_spline_through_circle_samples_reproduces_the_circle() {
    let t = grid(0.0, 10.0, 200);
    let x: Vec<f64> = t.iter().map(|t| 2.0 * t.sin()).collect();
    let y: Vec<f64> = t.iter().map(|t| -2.0 * t.cos()).collect();
    let path = PathSpline::new(&t, &x, &y).unwrap();
    assert_eq!(path.horizon(), 10.0);
    assert_eq!(path.times(), &t[..]);
    let circle = Circle::paper();
    for tt in grid(1.0, 9.0, 1601) {
        let (p, c) = (path.sample(tt), circle.sample(tt));
        // x'' and y'' of a cubic spline carry an O(h^2) error, h^2 |x''''| / 12 = 4e-4 here:
        // w_d = (x' y'' - y' x'') / v^2 is off by up to 2e-4 (at the knots)
        assert!(
            (p.q - c.q).amax() < 1e-5
                && (p.v[0] - c.v[0]).abs() < 1e-5
                && (p.v[1] - c.v[1]).abs() < 3e-4,
            "t = {tt}: spline {} {} vs circle {} {}",
            p.q,
            p.v,
            c.q,
            c.v
        );
    }
    // through the points exactly, and the heading continuous across the knots and 2 pi
    for i in 0..t.len() {
        let s = path.sample(t[i]);
        assert!(
            (s.q[0] - x[i]).abs() < 1e-12 && (s.q[1] - y[i]).abs() < 1e-12,
            "knot {i}: {} vs [{}, {}]",
            s.q,
            x[i],
            y[i]
        );
    }
    let thetas: Vec<f64> = grid(0.0, 10.0, 10_000)
        .iter()
        .map(|&t| path.sample(t).q[2])
        .collect();
    assert!(thetas.windows(2).all(|w| (w[1] - w[0] - 1e-3).abs() < 1e-4));
    assert!((thetas[thetas.len() - 1] - 10.0).abs() < 1e-4);
    // clamped
    assert_eq!(path.sample(-3.0), path.sample(0.0));
    assert_eq!(path.sample(12.0), path.sample(10.0));
}

#[test]
fn path_spline_reproduces_a_cubic_exactly() {
    // not-a-knot splines reproduce cubics, on uneven knots and with the minimum 4 points
    let x = |t: f64| 0.5 + t;
    let y = |t: f64| t * t + 0.1 * t * t * t;
    for t in [
        vec![0.0, 0.4, 1.7, 3.0],
        vec![0.0, 0.1, 0.35, 0.9, 1.0, 1.8, 2.2, 3.0],
    ] {
        let xs: Vec<f64> = t.iter().map(|&t| x(t)).collect();
        let ys: Vec<f64> = t.iter().map(|&t| y(t)).collect();
        let path = PathSpline::new(&t, &xs, &ys).unwrap();
        for tt in grid(0.0, 3.0, 300) {
            let s = path.sample(tt);
            let (dx, dy, ddy, dddy) = (1.0, 2.0 * tt + 0.3 * tt * tt, 2.0 + 0.6 * tt, 0.6);
            let v2 = dx * dx + dy * dy;
            let w = ddy / v2;
            let w_dot = (dddy * v2 - ddy * 2.0 * dy * ddy) / (v2 * v2);
            assert!((s.q[0] - x(tt)).abs() < 1e-12 && (s.q[1] - y(tt)).abs() < 1e-12);
            assert!((s.q[2] - dy.atan2(dx)).abs() < 1e-12);
            assert!((s.v[0] - v2.sqrt()).abs() < 1e-11 && (s.v[1] - w).abs() < 1e-11);
            assert!((s.v_dot[0] - dy * ddy / v2.sqrt()).abs() < 1e-10);
            assert!((s.v_dot[1] - w_dot).abs() < 1e-10, "t = {tt}");
        }
    }
}

/// The largest jump of v2d' (the turn rate's rate) across the interior knots.
fn largest_jump_of_the_turn_rate_rate(path: &PathSpline, t: &[f64]) -> f64 {
    t[1..t.len() - 1]
        .iter()
        .map(|&k| (path.sample(k + 1e-9).v_dot[1] - path.sample(k - 1e-9).v_dot[1]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_quintic_path_has_a_continuous_turn_rate_rate_and_follows_the_circle_closer() {
    // the circle sampled every 0.25 s on uneven knots
    let t: Vec<f64> = (0..=40)
        .map(|k| 0.25 * k as f64 + if k % 3 == 1 { 0.05 } else { 0.0 })
        .collect();
    let x: Vec<f64> = t.iter().map(|t| 2.0 * t.sin()).collect();
    let y: Vec<f64> = t.iter().map(|t| -2.0 * t.cos()).collect();
    let fit = |spline| PathSpline::with_spline(&t, &x, &y, spline, Requirement::TurnRate).unwrap();
    let (cubic, quintic) = (fit(Spline::Cubic), fit(Spline::Quintic));
    let (jc, jq) = (
        largest_jump_of_the_turn_rate_rate(&cubic, &t),
        largest_jump_of_the_turn_rate_rate(&quintic, &t),
    );
    assert!(jc > 1e-4, "the cubic's w_d' jumps at the knots: {jc:e}");
    assert!(jq < 1e-7, "the quintic's w_d' is continuous: {jq:e}");
    // away from the natural ends the quintic is closer to the circle (w_d = 1, w_d' = 0)
    let circle = Circle::paper();
    let worst = |p: &PathSpline| {
        grid(2.0, 8.0, 600)
            .iter()
            .map(|&tt| {
                let (s, c) = (p.sample(tt), circle.sample(tt));
                (s.v[1] - c.v[1]).abs().max(s.v_dot[1].abs())
            })
            .fold(0.0, f64::max)
    };
    let (wc, wq) = (worst(&cubic), worst(&quintic));
    assert!(wq < 0.1 * wc, "quintic {wq:e} vs cubic {wc:e}");
    // through the points, and consistent with its own derivatives
    for i in 0..t.len() {
        let s = quintic.sample(t[i]);
        assert!((s.q[0] - x[i]).abs() < 1e-12 && (s.q[1] - y[i]).abs() < 1e-12);
    }
    check_consistency("quintic path", &quintic, &grid(0.3, 9.7, 40), 1e-6);
    // the same checks refuse what the cubic refuses: a straight stretch in the world chart
    let line: Vec<f64> = t.iter().map(|&t| 0.0 * t).collect();
    let e =
        PathSpline::with_spline(&t, &t, &line, Spline::Quintic, Requirement::TurnRate).unwrap_err();
    assert!(e.to_string().contains("Assumption 3"), "{e}");
    assert!(
        PathSpline::with_spline(&t, &t, &line, Spline::Quintic, Requirement::ForwardSpeed).is_ok()
    );
}

#[test]
fn speed_profile_rejects_a_rate_that_crosses_zero() {
    // w = 0.5 + sin t crosses zero first at t = 7 pi / 6 = 3.665
    let v = Sines::constant(1.0).unwrap();
    let w = Sines::new(0.5, &[1.0], &[1.0], &[0.0]).unwrap();
    let e = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w, 10.0).unwrap_err();
    assert_eq!(field(&e), "w");
    let msg = e.to_string();
    assert!(
        msg.contains("Assumption 3") && msg.contains("t = 3.66"),
        "{msg}"
    );

    // w = 1 + sin t only touches zero at t = 3 pi / 2 = 4.712, between grid points
    let w = Sines::new(1.0, &[1.0], &[1.0], &[0.0]).unwrap();
    let msg = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w, 10.0)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("Assumption 3") && msg.contains("t = 4.71"),
        "{msg}"
    );

    // a clockwise profile that comes close to zero is fine
    let w = Sines::new(-1.0001, &[1.0], &[1.0], &[PI]).unwrap();
    assert!(SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w, 10.0).is_ok());

    // w(0) = 0
    let w = Sines::new(0.0, &[1.0], &[1.0], &[0.0]).unwrap();
    let msg = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w, 10.0)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("Assumption 3") && msg.contains("t = 0.000"),
        "{msg}"
    );
    // w = 0 throughout
    let w = Sines::constant(0.0).unwrap();
    assert!(SpeedProfile::new(0.0, 0.0, 0.0, v, w, 10.0).is_err());
}

#[test]
fn speed_profile_and_sines_validate_their_input() {
    let v = Sines::constant(1.0).unwrap();
    let w = Sines::constant(1.0).unwrap();
    let e = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w.clone(), 0.0).unwrap_err();
    assert_eq!(field(&e), "horizon");
    let e = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w.clone(), f64::INFINITY).unwrap_err();
    assert_eq!(field(&e), "horizon");
    let e = SpeedProfile::new(0.0, 0.0, 0.0, v.clone(), w.clone(), 1e6).unwrap_err();
    assert_eq!(field(&e), "horizon");
    let e = SpeedProfile::new(f64::NAN, 0.0, 0.0, v.clone(), w.clone(), 1.0).unwrap_err();
    assert_eq!(field(&e), "x0");
    // a fast rate shrinks the knot spacing, and the sample stays consistent
    let fast = SpeedProfile::new(0.0, 0.0, 0.0, v, Sines::constant(500.0).unwrap(), 1.0).unwrap();
    assert!(fast.step() < 0.01);
    let arc = Arc::new(0.0, 0.0, 0.0, 1.0, 500.0).unwrap();
    assert!((fast.sample(0.777).q - arc.sample(0.777).q).amax() < 1e-12);

    assert_eq!(
        field(&Sines::new(0.0, &[1.0], &[], &[0.0]).unwrap_err()),
        "frequency"
    );
    assert_eq!(
        field(&Sines::new(0.0, &[1.0], &[1.0], &[]).unwrap_err()),
        "phase"
    );
    assert_eq!(
        field(&Sines::new(0.0, &[1.0], &[-1.0], &[0.0]).unwrap_err()),
        "frequency[0]"
    );
    assert_eq!(
        field(&Sines::new(0.0, &[1.0, f64::NAN], &[1.0, 1.0], &[0.0, 0.0]).unwrap_err()),
        "amplitude[1]"
    );
    assert_eq!(
        field(&Sines::new(f64::INFINITY, &[], &[], &[]).unwrap_err()),
        "offset"
    );
    assert_eq!(
        field(&Sines::new(0.0, &[1e300], &[1e300], &[0.0]).unwrap_err()),
        "amplitude"
    );
}

#[test]
fn path_spline_rejects_paths_against_assumption_3() {
    // a straight line: w = 0
    let t = grid(0.0, 10.0, 10);
    let x: Vec<f64> = t.clone();
    let y: Vec<f64> = t.iter().map(|t| 2.0 * t).collect();
    let e = PathSpline::new(&t, &x, &y).unwrap_err();
    assert_eq!(field(&e), "path");
    assert!(e.to_string().contains("Assumption 3"), "{e}");

    // a zigzag y = sin(t + 1): curvature -sin(t + 1) changes sign at t = pi - 1 = 2.142
    let t = grid(0.0, 10.0, 100);
    let y: Vec<f64> = t.iter().map(|t| (t + 1.0).sin()).collect();
    let e = PathSpline::new(&t, &t, &y).unwrap_err();
    assert_eq!(field(&e), "path");
    let msg = e.to_string();
    assert!(
        msg.contains("Assumption 3") && msg.contains("t = 2.14"),
        "{msg}"
    );

    // a cusp: (x, y) = ((t - 5)^3, (t - 5)^2) stops at t = 5
    let t = grid(0.0, 10.0, 40);
    let x: Vec<f64> = t.iter().map(|t| (t - 5.0).powi(3)).collect();
    let y: Vec<f64> = t.iter().map(|t| (t - 5.0).powi(2)).collect();
    let e = PathSpline::new(&t, &x, &y).unwrap_err();
    assert_eq!(field(&e), "path");
    let msg = e.to_string();
    assert!(
        msg.contains("t = 5.000") || msg.contains("t = 4.99"),
        "{msg}"
    );
}

#[test]
fn path_spline_validates_its_input() {
    let ok = [0.0, 1.0, 2.0, 3.0, 4.0];
    let xs = [2.0, 1.0, 0.0, -1.0, -2.0];
    let e = PathSpline::new(&[0.0, 1.0, 1.0, 2.0, 3.0], &xs, &xs).unwrap_err();
    assert_eq!(field(&e), "t");
    assert!(e.to_string().contains("increasing"), "{e}");
    let e = PathSpline::new(&[0.0, 1.0, 3.0, 2.0, 4.0], &xs, &xs).unwrap_err();
    assert_eq!(field(&e), "t");
    let e = PathSpline::new(&[0.0, 1.0, 2.0], &xs[..3], &xs[..3]).unwrap_err();
    assert_eq!(field(&e), "t");
    let e = PathSpline::new(&ok, &xs, &xs[..4]).unwrap_err();
    assert_eq!(field(&e), "y");
    let e = PathSpline::new(&ok, &xs[..4], &xs).unwrap_err();
    assert_eq!(field(&e), "x");
    let e = PathSpline::new(&ok, &[0.0, 1.0, f64::NAN, 1.0, 0.0], &xs).unwrap_err();
    assert_eq!(field(&e), "x[2]");
    let e = PathSpline::new(&[0.0, 1.0, 2.0, 3.0, f64::INFINITY], &xs, &xs).unwrap_err();
    assert_eq!(field(&e), "t[4]");
    // points too close in time for the fit
    let t = [0.0, 1e-310, 2e-310, 3e-310, 1.0];
    assert!(PathSpline::new(&t, &[0.0, 1.0, 0.0, 1.0, 0.0], &xs).is_err());
    // the heading turns too far within one segment: (x, y) = (s^2 / 2, s^3 / 3 - 0.01 s) turns
    // left throughout, by 1.94 pi between s = -9.9 and 9.9 (a cubic, so fitted exactly)
    let t = [-10.0, -9.9, 9.9, 10.0];
    let x = t.map(|s: f64| s * s / 2.0);
    let y = t.map(|s: f64| s * s * s / 3.0 - 0.01 * s);
    let e = PathSpline::new(&t, &x, &y).unwrap_err();
    assert_eq!(field(&e), "path");
    assert!(e.to_string().contains("add points"), "{e}");
    // with a knot at the vertex it is fine
    let t = [-10.0, -9.9, 0.0, 9.9, 10.0];
    let x = t.map(|s: f64| s * s / 2.0);
    let y = t.map(|s: f64| s * s * s / 3.0 - 0.01 * s);
    let path = PathSpline::new(&t, &x, &y).unwrap();
    let turn = path.sample(9.9).q[2] - path.sample(-9.9).q[2];
    assert!((turn - 1.94 * PI).abs() < 0.01 * PI, "turn {turn}");
}

#[test]
fn arc_rejects_a_zero_rate() {
    let e = Arc::new(0.0, 0.0, 0.0, 1.0, 0.0).unwrap_err();
    assert_eq!(field(&e), "rate");
    assert!(e.to_string().contains("Assumption 3"), "{e}");
    let e = Arc::new(0.0, 0.0, 0.0, f64::NAN, 1.0).unwrap_err();
    assert_eq!(field(&e), "speed");
    let e = Arc::new(0.0, f64::INFINITY, 0.0, 1.0, 1.0).unwrap_err();
    assert_eq!(field(&e), "y0");
}

#[test]
fn samples_never_panic_on_odd_times() {
    let (_, path) = ellipse();
    let profile = wavy_profile();
    let arc = Arc::new(0.0, 0.0, 0.0, 1.0, 1.0).unwrap();
    for t in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1e300,
        1e300,
        0.0,
        -0.0,
    ] {
        let _ = path.sample(t);
        let _ = path.chained(t);
        let _ = profile.sample(t);
        let _ = profile.chained(t);
        let _ = arc.sample(t);
    }
    assert_eq!(profile.sample(f64::INFINITY), profile.sample(20.0));
    assert_eq!(path.sample(f64::NEG_INFINITY), path.sample(0.0));
}

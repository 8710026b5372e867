//! The paper's closed loop: convergence, the Lyapunov function of Theorem 2, run vs step.

mod common;

use common::max_abs_diff;
use nhtrack::chained::unicycle::m2;
use nhtrack::{Inertia, Method, PaperSimulator, SimConfig};

fn tracking_error(sim: &PaperSimulator) -> f64 {
    let q = sim.state().q;
    let t = sim.time();
    let qd = [2.0 * t.sin(), -2.0 * t.cos(), t];
    (0..3).map(|i| (q[i] - qd[i]).powi(2)).sum::<f64>().sqrt()
}

/// x_e^T P x_e + 1/2 u_e^T M2 u_e (the weight term of V is left out: W* is unknown).
fn lyapunov(sim: &mut PaperSimulator) -> f64 {
    let e = sim.evaluate().unwrap();
    let s = e.signals;
    let xe = s.plan.x_e;
    let ue = s.u_e();
    let inertia = Inertia::new(0.5, 0.5).unwrap();
    xe.dot(&s.plan.p_xe) + 0.5 * ue.dot(&(m2(&inertia, s.x[1]) * ue))
}

#[test]
fn paper_preset_converges_and_v_decays() {
    let mut sim = PaperSimulator::paper().unwrap();
    assert!((tracking_error(&sim) - (9.0f64 + 4.0 + 0.25).sqrt()).abs() < 1e-12);
    let v0 = lyapunov(&mut sim);
    let mut log = sim.new_log(10.0, 1e-3, 10).unwrap();
    sim.run_into(10.0, 1e-3, 10, &mut log).unwrap();
    assert_eq!(log.len(), 1001);
    assert!((sim.time() - 10.0).abs() < 1e-12);
    let err = tracking_error(&sim);
    assert!(err < 1e-3, "||q - q_d|| at t = 10 s: {err:e}");
    let v10 = lyapunov(&mut sim);
    assert!(v10 < 1e-3 * v0, "V(10) = {v10:e}, V(0) = {v0:e}");
    // the log's last record is the final state
    let last = log.len() - 1;
    assert!(max_abs_diff(&log.q[3 * last..], sim.state().q.as_slice()) == 0.0);
}

#[test]
fn run_equals_the_same_number_of_steps() {
    let mut a = PaperSimulator::paper().unwrap();
    let mut log = a.new_log(0.5, 1e-3, 1).unwrap();
    a.run_into(0.5, 1e-3, 1, &mut log).unwrap();
    let mut b = PaperSimulator::paper().unwrap();
    for k in 0..500 {
        let e = b.step(1e-3).unwrap();
        assert!(max_abs_diff(&log.tau[2 * k..2 * k + 2], e.output.tau.as_slice()) < 1e-9);
    }
    assert!(max_abs_diff(a.joint_state(), b.joint_state()) < 1e-10);
    b.reset();
    assert_eq!(b.time(), 0.0);
    assert_eq!(b.state().q.as_slice(), &[3.0, 0.0, 0.5]);
    assert!(b.weights().iter().all(|&w| w == 0.0));
}

/// Euler converges to the RK4 solution at first order; RK4 itself is converged at dt = 1e-3
/// (with a boundary layer, so the right-hand side is smooth and orders are meaningful).
#[test]
fn integrators_converge_at_their_orders() {
    let mut cfg = SimConfig::paper();
    cfg.boundary = Some(0.5);
    let run = |cfg: &SimConfig, dt: f64| {
        let mut sim = cfg.build().unwrap();
        let mut log = sim.new_log(1.0, dt, 1_000_000).unwrap();
        sim.run_into(1.0, dt, 1_000_000, &mut log).unwrap();
        sim.joint_state()[..5].to_vec()
    };
    let fine = run(&cfg, 1e-4);
    let coarse = run(&cfg, 1e-3);
    assert!(
        max_abs_diff(&fine, &coarse) < 1e-5,
        "RK4 1e-3 vs 1e-4: {:e}",
        max_abs_diff(&fine, &coarse)
    );
    cfg.method = Method::Euler;
    let e1 = max_abs_diff(&run(&cfg, 4e-5), &fine);
    let e2 = max_abs_diff(&run(&cfg, 2e-5), &fine);
    let ratio = e1 / e2;
    assert!(
        (1.8..2.2).contains(&ratio),
        "Euler error ratio {ratio} ({e1:e} / {e2:e})"
    );
}

#[test]
fn uneven_span_ends_exactly_at_t_end() {
    let mut sim = PaperSimulator::paper().unwrap();
    let mut log = sim.new_log(0.0105, 1e-3, 1).unwrap();
    sim.run_into(0.0105, 1e-3, 1, &mut log).unwrap();
    assert_eq!(log.len(), 12);
    assert_eq!(*log.t.last().unwrap(), 0.0105);
    assert_eq!(sim.time(), 0.0105);
}

#[test]
fn divergence_is_reported_with_the_last_finite_state() {
    let mut cfg = SimConfig::paper();
    cfg.k1 = 1e6; // far beyond what RK4 at dt = 0.01 can integrate
    let mut sim = cfg.build().unwrap();
    let mut log = sim.new_log(5.0, 1e-2, 1).unwrap();
    match sim.run_into(5.0, 1e-2, 1, &mut log) {
        Err(nhtrack::Error::Divergence { t, last_state, .. }) => {
            assert!(t < 5.0);
            assert!(last_state.iter().all(|v| v.is_finite()));
            assert_eq!(sim.joint_state(), &last_state[..]);
            assert!(!log.is_empty());
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

/// The logged applied torque is what the integrator really applied: with no disturbance,
/// v(t_{k+1}) - v(t_k) = h M1^-1 B1 tau_applied exactly, for RK4 as for Euler.
#[test]
fn applied_torque_explains_the_velocity_update() {
    for method in [Method::Rk4, Method::Euler] {
        let mut cfg = SimConfig::paper();
        cfg.method = method;
        let mut sim = cfg.build().unwrap();
        let h = 1e-3;
        let mut log = sim.new_log(3.0, h, 1).unwrap();
        sim.run_into(3.0, h, 1, &mut log).unwrap();
        let geometry = nhtrack::Geometry::new(0.1, 1.0).unwrap();
        let mut worst = 0.0f64;
        for k in 0..log.len() - 1 {
            let tau = nalgebra::Vector2::new(log.tau_applied[2 * k], log.tau_applied[2 * k + 1]);
            let f = geometry.b1_mul(&tau);
            let dv = [f[0] / 0.5 * h, f[1] / 0.5 * h];
            for (j, dvj) in dv.iter().enumerate() {
                worst = worst.max((log.v[2 * (k + 1) + j] - log.v[2 * k + j] - dvj).abs());
            }
            if method == Method::Euler {
                assert_eq!(log.tau_applied[2 * k], log.tau[2 * k]);
            }
        }
        assert!(worst < 1e-12, "{method:?}: {worst:e}");
    }
}

//! Sampled-data mode: the controller ticks at a fixed period, the torque is held in between.

mod common;

use common::{max_abs_diff, Rng};
use nalgebra::{Vector2, Vector3};
use nhtrack::chained::unicycle::HeadingTrig;
use nhtrack::control::rbf::PAPER_CENTERS;
use nhtrack::{
    Circle, Error, Geometry, InputMap, Log, Measurement, Method, NeuralAdaptiveController,
    NeuralGains, PaperSimulator, PlantState, RbfNetwork, RiccatiPlanner, SampledController,
    SampledSimulator, SimConfig, Tracker,
};
use std::f64::consts::{PI, TAU};

type PaperSampled = SampledSimulator<
    nhtrack::UnicycleDynamics,
    Circle,
    RiccatiPlanner<3>,
    NeuralAdaptiveController,
>;

fn sampled(cfg: &SimConfig, period: f64, substeps: usize) -> PaperSampled {
    SampledSimulator::from_simulator(&cfg.build().unwrap(), period, substeps).unwrap()
}

fn tracking_error(q: &Vector3<f64>, t: f64) -> f64 {
    let qd = [2.0 * t.sin(), -2.0 * t.cos(), t];
    (0..3).map(|i| (q[i] - qd[i]).powi(2)).sum::<f64>().sqrt()
}

fn message<T: std::fmt::Debug>(r: nhtrack::Result<T>) -> String {
    r.unwrap_err().to_string()
}

/// With a smooth law (boundary layer) the sampled-data loop approaches the continuous one as
/// the control period shrinks, at first order once the period is short enough.
///
/// Near u_e = 0 the boundary layer makes the loop gain on u_e about (k1 + k2 / eps) / lambda_min(M2)
/// = 210 / 0.086 = 2.4e3 1/s, so the held torque is stable only for T < 2 / 2.4e3 = 8e-4 s:
/// at T = 1e-2 and 1e-3 s u_e limit-cycles (|u_e| about 1.8 and 0.05 late in the run), at
/// 5e-4 and 1e-4 s it settles and |q_sampled - q_continuous| / T is the same constant.
#[test]
fn sampled_approaches_continuous_as_period_shrinks() {
    let mut cfg = SimConfig::paper();
    cfg.boundary = Some(0.05);
    let t_end = 5.0;

    let mut cont = cfg.build().unwrap();
    let mut log = cont.new_log(t_end, 1e-4, 1_000_000).unwrap();
    cont.run_into(t_end, 1e-4, 1_000_000, &mut log).unwrap();
    let q_cont = cont.state().q;
    // the continuous reference is itself converged in dt
    let mut coarse = cfg.build().unwrap();
    let mut log2 = coarse.new_log(t_end, 2e-4, 1_000_000).unwrap();
    coarse.run_into(t_end, 2e-4, 1_000_000, &mut log2).unwrap();
    let ref_err = (coarse.state().q - q_cont).norm();
    eprintln!("continuous RK4 dt 2e-4 vs 1e-4 at t = {t_end}: |dq| = {ref_err:.3e}");
    assert!(ref_err < 1e-8, "{ref_err:e}");

    let mut diffs = Vec::new();
    for (period, substeps) in [(1e-2, 100), (1e-3, 10), (5e-4, 5), (1e-4, 1)] {
        let mut sim = sampled(&cfg, period, substeps);
        let mut log = sim.new_log(t_end, 1_000_000).unwrap();
        sim.run_into(t_end, 1_000_000, &mut log).unwrap();
        assert!((sim.time() - t_end).abs() < 1e-12);
        let dq = (sim.state().q - q_cont).norm();
        eprintln!(
            "period {period:.0e} s ({substeps} substeps): |q_sampled - q_continuous| at t = \
             {t_end} s = {dq:.3e}, ||q - q_d|| = {:.3e} (continuous {:.3e})",
            tracking_error(&sim.state().q, t_end),
            tracking_error(&q_cont, t_end)
        );
        diffs.push(dq);
    }
    assert!(
        diffs.windows(2).all(|w| w[1] < w[0]),
        "not monotone: {diffs:?}"
    );
    assert!(diffs[3] < 1e-3, "period 1e-4: {:e}", diffs[3]);
    // first order inside the stable range: dividing T by 5 divides the difference by 5
    let ratio = diffs[2] / diffs[3];
    eprintln!("difference ratio period 5e-4 / 1e-4: {ratio:.3} (first order: 5)");
    assert!((4.5..5.5).contains(&ratio), "ratio {ratio}");
}

/// The paper's preset, sgn as written, at 1 kHz with the torque held: it still converges.
#[test]
fn paper_preset_converges_sampled_at_1khz() {
    let mut sim = sampled(&SimConfig::paper(), 1e-3, 10);
    let mut log = sim.new_log(10.0, 1000).unwrap();
    sim.run_into(10.0, 1000, &mut log).unwrap();
    assert_eq!(log.len(), 11);
    for k in 0..log.len() {
        let q = Vector3::new(log.q[3 * k], log.q[3 * k + 1], log.q[3 * k + 2]);
        eprintln!(
            "sampled 1 kHz, sgn: t = {:>4.1} s  ||q - q_d|| = {:.3e}",
            log.t[k],
            tracking_error(&q, log.t[k])
        );
    }
    let err = tracking_error(&sim.state().q, sim.time());
    assert!((sim.time() - 10.0).abs() < 1e-12);
    assert!(err < 1e-2, "||q - q_d|| at t = 10 s: {err:e}");
    let tau_max = log.tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!(
        "sampled 1 kHz, sgn: ||q - q_d|| at 10 s = {err:.3e}, max |tau| (logged) = {tau_max:.2}"
    );
}

/// `update` is W += (t - t_prev) W'_prev followed by `Tracker::evaluate`, bit for bit.
#[test]
fn update_is_an_euler_step_then_the_tracker_evaluation() {
    let geometry = Geometry::new(0.1, 1.0).unwrap();
    // error-based input and wide nodes keep the activations away from zero, so that W^T psi
    // and W' matter (the paper's network is inert here)
    let input = InputMap::Error;
    let controller = NeuralAdaptiveController::new(
        geometry,
        NeuralGains::paper(),
        RbfNetwork::diagonal(input.dim(), 2, &PAPER_CENTERS, 20.0).unwrap(),
        input,
    )
    .unwrap();
    let tracker = Tracker::new(
        Circle::paper(),
        RiccatiPlanner::<3>::paper().unwrap(),
        controller,
    );
    let mut ctrl = SampledController::new(tracker.clone()).unwrap();
    let mut reference = tracker;
    let mut rng = Rng::new(7);
    let mut w = vec![0.0; ctrl.weight_len()];
    let mut w_dot = vec![0.0; w.len()];
    let mut t_prev: Option<f64> = None;
    let mut t = 0.0;
    for trial in 0..20 {
        // a jittering clock: the weights advance over the time that really passed
        t += rng.uniform(0.5e-3, 1.5e-3);
        let qd = [2.0 * t.sin(), -2.0 * t.cos(), t];
        let m = Measurement {
            q: Vector3::new(
                qd[0] + rng.uniform(-0.1, 0.1),
                qd[1] + rng.uniform(-0.1, 0.1),
                qd[2] + rng.uniform(-0.1, 0.1),
            ),
            v: Vector2::new(2.0 + rng.uniform(-0.2, 0.2), 1.0 + rng.uniform(-0.2, 0.2)),
        };
        if trial == 10 {
            // weights set from outside are the ones the next update advances
            w = (0..w.len()).map(|_| rng.uniform(-5.0, 5.0)).collect();
            ctrl.set_weights(&w).unwrap();
        }
        if let Some(tp) = t_prev {
            for (a, d) in w.iter_mut().zip(&w_dot) {
                *a += (t - tp) * d;
            }
        }
        let expected = reference
            .evaluate(t, &m, HeadingTrig::of(m.q[2]), &w, &mut w_dot)
            .unwrap();
        let u = ctrl.update(t, &m).unwrap();
        assert_eq!(u.evaluation, expected, "trial {trial}");
        assert_eq!(u.tau, expected.output.tau, "no limit: the law's torque");
        assert_eq!(ctrl.weight_rate(), &w_dot[..]);
        assert_eq!(ctrl.weights(), &w[..], "trial {trial}");
        assert!(
            w_dot.iter().any(|&d| d.abs() > 1e-6),
            "trial {trial}: W' vanishes, the check is empty"
        );
        // an update repeated at the same time changes nothing
        let again = ctrl.update(t, &m).unwrap();
        assert_eq!(again, u);
        assert_eq!(ctrl.weights(), &w[..]);
        t_prev = Some(t);
    }
    assert!(max_abs_diff(ctrl.weights(), &[0.0; 18]) > 0.0);
    // time going backwards is refused and changes nothing
    let before = ctrl.clone();
    let m = Measurement {
        q: Vector3::new(0.1, -1.9, 0.05),
        v: Vector2::new(2.0, 1.0),
    };
    assert!(message(ctrl.update(t - 1e-3, &m)).starts_with("t: time went backwards"));
    assert_eq!(ctrl, before);
    ctrl.reset();
    assert!(ctrl.weights().iter().all(|&w| w == 0.0));
    assert!(ctrl.last().is_none());
}

/// A heading wrapped to (-pi, pi] drives the controller exactly as the continuous heading does.
#[test]
fn a_wrapped_heading_gives_the_same_torques() {
    // a smooth switching law, so last-bit differences of the lifted heading stay last-bit
    let mut cfg = SimConfig::paper();
    cfg.boundary = Some(0.2);
    let mut sim = sampled(&cfg, 1e-3, 1);
    let mut ctrl = SampledController::new(sim.controller().tracker().clone()).unwrap();
    let mut wraps = 0;
    for _ in 0..12_000 {
        let t = sim.time();
        let u = sim.step().unwrap();
        let mut m = Measurement {
            q: u.evaluation.signals.q,
            v: u.evaluation.signals.v,
        };
        let raw = m.q[2];
        m.q[2] = (raw + PI).rem_euclid(TAU) - PI;
        wraps += usize::from((m.q[2] - raw).abs() > 1.0);
        let mine = ctrl.update(t, &m).unwrap();
        let d = (mine.tau - u.tau).norm();
        assert!(d < 1e-6 * (1.0 + u.tau.norm()), "t = {t}: {d:e}");
        assert!((mine.evaluation.signals.q[2] - raw).abs() < 1e-9);
    }
    assert!(
        wraps > 5000,
        "the heading must wrap for the check to mean something"
    );
}

/// The simulator's records are the ticks: the logged torque is the tick's torque at the logged
/// state, held (applied = tau); the last record is the final state; a span that is not a
/// multiple of the period ends with a shorter tick; `step` and `run_into` agree; reset works.
#[test]
fn log_layout_step_and_reset() {
    let cfg = SimConfig::paper();
    let mut sim = sampled(&cfg, 1e-2, 10);
    let mut log = sim.new_log(0.255, 3).unwrap();
    // 26 ticks (the last 5 ms long): records at ticks 0, 3, ..., 24 and the final state
    assert_eq!(log.capacity(), 10);
    sim.run_into(0.255, 3, &mut log).unwrap();
    assert_eq!(log.len(), 10);
    assert_eq!(log.capacity(), 10, "the log was reallocated");
    assert!((sim.time() - 0.255).abs() < 1e-15);
    assert!((log.t[8] - 0.24).abs() < 1e-12);
    assert_eq!(log.t[9], sim.time());
    assert_eq!(&log.q[27..30], sim.state().q.as_slice());
    assert_eq!(log.tau, log.tau_applied);

    // the same ticks one by one
    let mut b = sampled(&cfg, 1e-2, 10);
    let mut taus = Vec::new();
    for _ in 0..25 {
        taus.push(b.step().unwrap().tau);
        assert_eq!(b.held_torque(), *taus.last().unwrap());
    }
    // (step advances the clock by addition, run_into computes t0 + k T: last-bit differences)
    for (r, k) in (0..9).map(|r| (r, 3 * r)) {
        let d = max_abs_diff(&log.tau[2 * r..2 * r + 2], taus[k].as_slice());
        assert!(d < 1e-9, "record {r}: {d:e}");
    }
    assert!((b.time() - 0.25).abs() < 1e-12);

    // a continuous evaluation at the logged state gives the logged torque: same law
    let mut cont = cfg.build().unwrap();
    let state = PlantState::new(
        Vector3::new(log.q[12], log.q[13], log.q[14]),
        Vector2::new(log.v[8], log.v[9]),
    );
    cont.set_state(state, &log.weights[4 * 18..5 * 18], log.t[4])
        .unwrap();
    let e = cont.evaluate().unwrap();
    assert_eq!(e.output.tau.as_slice(), &log.tau[8..10]);

    b.reset();
    assert_eq!(b.time(), 0.0);
    assert_eq!(b.state().q.as_slice(), &[3.0, 0.0, 0.5]);
    assert_eq!(b.held_torque(), Vector2::zeros());
    let mut log2 = Log::default();
    b.run_into(0.255, 3, &mut log2).unwrap();
    assert_eq!(log2, log);

    // a zero-length run records the current state only
    b.run_into(b.time(), 1, &mut log2).unwrap();
    assert_eq!(log2.len(), 1);
    assert_eq!(log2.t[0], b.time());
}

/// Euler and RK4 for the plant between ticks agree as the plant step shrinks (and differ).
#[test]
fn plant_integration_methods_agree() {
    let mut cfg = SimConfig::paper();
    cfg.boundary = Some(0.05);
    let run = |method: Method, substeps: usize| {
        let mut cfg = cfg.clone();
        cfg.method = method;
        let mut sim = sampled(&cfg, 1e-3, substeps);
        assert_eq!(sim.method(), method);
        let mut log = sim.new_log(1.0, 1000).unwrap();
        sim.run_into(1.0, 1000, &mut log).unwrap();
        sim.state().q
    };
    let rk4 = run(Method::Rk4, 4);
    let euler_coarse = (run(Method::Euler, 1) - rk4).norm();
    let euler_fine = (run(Method::Euler, 50) - rk4).norm();
    eprintln!(
        "Euler vs RK4 plant at t = 1 s: 1 substep {euler_coarse:.3e}, 50 substeps {euler_fine:.3e}"
    );
    assert!(euler_fine < euler_coarse / 10.0);
    assert!(euler_fine > 0.0);
}

/// A blow-up is reported as `Divergence` with the last finite state, not as NaN.
#[test]
fn divergence_is_reported() {
    let mut cfg = SimConfig::paper();
    cfg.boundary = Some(0.05);
    // a control period far beyond the loop's bandwidth
    let mut sim = sampled(&cfg, 0.2, 10);
    sim.set_divergence_bound(1e3).unwrap();
    let mut log = sim.new_log(100.0, 1).unwrap();
    match sim.run_into(100.0, 1, &mut log) {
        Err(Error::Divergence { t, last_state, .. }) => {
            assert_eq!(last_state.len(), 5 + 18);
            assert!(last_state.iter().all(|v| v.is_finite() && v.abs() <= 1e3));
            assert_eq!(sim.time(), t);
            assert_eq!(&last_state[..3], sim.state().q.as_slice());
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}

#[test]
fn bad_arguments_name_the_field() {
    let tracker = || {
        Tracker::new(
            Circle::paper(),
            RiccatiPlanner::<3>::paper().unwrap(),
            NeuralAdaptiveController::paper(Geometry::new(0.1, 1.0).unwrap()).unwrap(),
        )
    };
    let cont = PaperSimulator::paper().unwrap();
    for bad in [0.0, -1e-3] {
        assert!(message(SampledSimulator::from_simulator(&cont, bad, 1))
            .starts_with("control_period must be > 0"));
    }
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(message(SampledSimulator::from_simulator(&cont, bad, 1))
            .starts_with("control_period must be finite"));
    }
    assert!(message(SampledSimulator::from_simulator(&cont, 0.0, 1)).starts_with("control_period"));
    assert!(message(SampledSimulator::from_simulator(&cont, 1e-3, 0)).starts_with("substeps"));

    let mut ctrl = SampledController::new(tracker()).unwrap();
    assert!(message(ctrl.set_weights(&[0.0; 3])).starts_with("weights must have length 18"));
    let mut w = vec![0.0; 18];
    w[4] = f64::NAN;
    assert!(message(ctrl.set_weights(&w)).starts_with("weights[4] must be finite"));
    let m = Measurement {
        q: Vector3::new(3.0, f64::NAN, 0.5),
        v: Vector2::zeros(),
    };
    assert!(message(ctrl.update(0.0, &m)).starts_with("measurement.q[1] must be finite"));
    let m = Measurement {
        q: Vector3::new(3.0, 0.0, 0.5),
        v: Vector2::new(0.0, f64::INFINITY),
    };
    assert!(message(ctrl.update(0.0, &m)).starts_with("measurement.v[1] must be finite"));
    assert!(message(ctrl.update(f64::NAN, &m)).starts_with("t must be finite"));
    assert!(ctrl.weights().iter().all(|&w| w == 0.0));

    let mut sim = SampledSimulator::from_simulator(&cont, 1e-3, 1).unwrap();
    let mut log = Log::default();
    sim.run_into(0.5, 1, &mut log).unwrap();
    assert!(message(sim.run_into(0.25, 1, &mut log)).starts_with("t_end"));
    assert!(message(sim.new_log(0.25, 1)).starts_with("t_end"));
    assert!(message(sim.run_into(f64::NAN, 1, &mut log)).starts_with("t_end must be finite"));
    assert!(message(sim.run_into(1.0, 0, &mut log)).starts_with("log_every"));
    assert!(message(sim.new_log(1.0, 0)).starts_with("log_every"));
    assert!(message(sim.set_divergence_bound(0.0)).starts_with("divergence_bound"));
    assert!(
        (sim.time() - 0.5).abs() < 1e-12,
        "a rejected call moved the clock"
    );
}

#[cfg(feature = "scenario")]
#[test]
fn the_held_torque_is_the_clipped_command_and_moves_the_robot_exactly() {
    // no friction, no disturbance: under a held torque v changes by h M1^-1 B1 tau per tick,
    // whatever the state, so each logged applied torque can be checked against the motion
    let mut s = nhtrack::scenario::Scenario::paper();
    s.robot.disturbance.amplitude = [0.0, 0.0];
    s.robot.disturbance.noise_amplitude = [0.0, 0.0];
    s.robot.friction = [0.0, 0.0];
    let limit = 5.0;
    s.robot.torque_limit = Some(limit);
    s.simulation.mode = nhtrack::scenario::ModeSpec::Sampled;
    s.simulation.control_period = 1e-3;
    s.simulation.t_end = 0.5;
    s.simulation.log_every = 1;
    let log = s.run().unwrap();
    let r = &s.robot;
    let mut clipped = 0;
    for k in 0..log.len() - 1 {
        let h = log.t[k + 1] - log.t[k];
        let (t1, t2) = (log.tau_applied[2 * k], log.tau_applied[2 * k + 1]);
        assert!(t1.abs() <= limit && t2.abs() <= limit);
        for j in 0..2 {
            let commanded = log.tau[2 * k + j];
            assert_eq!(log.tau_applied[2 * k + j], commanded.clamp(-limit, limit));
            clipped += usize::from(commanded.abs() > limit);
        }
        let dv1 = h * (t1 + t2) / (r.wheel_radius * r.mass);
        let dv2 = h * r.half_axle * (t1 - t2) / (r.wheel_radius * r.inertia);
        assert!(
            (log.v[2 * k + 2] - log.v[2 * k] - dv1).abs() < 1e-12,
            "tick {k}"
        );
        assert!(
            (log.v[2 * k + 3] - log.v[2 * k + 1] - dv2).abs() < 1e-12,
            "tick {k}"
        );
    }
    assert!(
        clipped > 10,
        "the limit must bind for the check to mean something"
    );
    // the simulator holds the clipped command, tick by tick
    let mut sim = s.build_sampled().unwrap();
    let mut differed = 0;
    for _ in 0..200 {
        let u = sim.step().unwrap();
        let expected = u.evaluation.output.tau.map(|x| x.clamp(-limit, limit));
        assert_eq!(
            u.tau, expected,
            "the controller commands within the robot's limit"
        );
        assert_eq!(sim.held_torque(), expected);
        differed += usize::from(expected != u.evaluation.output.tau);
    }
    assert!(
        differed > 10,
        "the command must exceed the limit on some ticks"
    );
}

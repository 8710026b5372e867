//! A scenario run with the components' types chosen once per run (the path Python, batches and
//! scenario files take) is the per-evaluation dispatched run bit for bit: on the paper's
//! combination (monomorphic loop over borrowed parts) and on every other (the fallback), through
//! divergence and interruption, and it leaves the simulator in the same state.

use nhtrack::scenario::{ControllerKind, Scenario};
use nhtrack::sim::dispatch::run_into_dispatched;
use nhtrack::Error;

fn scenarios() -> Vec<(&'static str, Scenario)> {
    let mut robust = Scenario::paper();
    robust.controller.kind = ControllerKind::Robust;
    let mut heavy = Scenario::paper();
    heavy.robot.mass *= 3.0;
    vec![
        ("paper", Scenario::paper()),
        ("heavy", heavy),
        ("robust", robust),
    ]
}

#[test]
fn dispatched_runs_are_the_per_evaluation_runs_bit_for_bit() {
    for (name, s) in scenarios() {
        let (mut a, mut b) = (s.build().unwrap(), s.build().unwrap());
        let (mut la, mut lb) = (
            a.new_log(3.0, 1e-3, 7).unwrap(),
            b.new_log(3.0, 1e-3, 7).unwrap(),
        );
        a.run_into(3.0, 1e-3, 7, &mut la).unwrap();
        run_into_dispatched(&mut b, 3.0, 1e-3, 7, &mut lb, u64::MAX, || false).unwrap();
        assert_eq!(la, lb, "{name}: logs");
        assert_eq!(a.joint_state(), b.joint_state(), "{name}: final state");
        assert_eq!(a.time(), b.time());
        assert_eq!(a.system().applied_tau, b.system().applied_tau, "{name}");
        // and both carry on identically
        let (ea, eb) = (a.step(1e-3).unwrap(), b.step(1e-3).unwrap());
        assert_eq!(ea, eb, "{name}: the next step");
        assert_eq!(a.joint_state(), b.joint_state());
    }
}

#[test]
fn divergence_and_interruption_are_reported_the_same_way() {
    for (name, s) in scenarios() {
        let (mut a, mut b) = (s.build().unwrap(), s.build().unwrap());
        // a bound the start already respects but the run soon breaks
        a.set_divergence_bound(3.2).unwrap();
        b.set_divergence_bound(3.2).unwrap();
        let (mut la, mut lb) = (
            a.new_log(5.0, 1e-3, 1).unwrap(),
            b.new_log(5.0, 1e-3, 1).unwrap(),
        );
        let ra = a.run_into(5.0, 1e-3, 1, &mut la).unwrap_err();
        let rb =
            run_into_dispatched(&mut b, 5.0, 1e-3, 1, &mut lb, u64::MAX, || false).unwrap_err();
        assert!(matches!(ra, Error::Divergence { .. }), "{name}: {ra}");
        assert_eq!(ra.to_string(), rb.to_string(), "{name}");
        assert_eq!(la, lb, "{name}: partial logs");
        assert_eq!(a.joint_state(), b.joint_state(), "{name}: restored state");
        assert_eq!(a.time(), b.time());

        let (mut a, mut b) = (s.build().unwrap(), s.build().unwrap());
        let mut calls = (0, 0);
        let ra = a
            .run_into_with(2.0, 1e-3, 1, &mut la, 300, || {
                calls.0 += 1;
                calls.0 == 2
            })
            .unwrap_err();
        let rb = run_into_dispatched(&mut b, 2.0, 1e-3, 1, &mut lb, 300, || {
            calls.1 += 1;
            calls.1 == 2
        })
        .unwrap_err();
        assert!(matches!(ra, Error::Interrupted { .. }), "{name}: {ra}");
        assert_eq!(ra.to_string(), rb.to_string());
        assert_eq!((la.len(), calls.0), (600, 2), "{name}");
        assert_eq!(la, lb, "{name}: interrupted logs");
        assert_eq!(a.joint_state(), b.joint_state());
    }
}

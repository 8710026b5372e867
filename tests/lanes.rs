//! The lane-parallel engine: each lane's metrics and divergence are those of its scenario run
//! alone by the scalar loop, bit for bit, for every lane width, whichever runs share its lanes,
//! with groups that do not fill the lanes; and the batch engine takes the lanes by itself.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use nhtrack::scenario::{ChannelGain, ReferenceSpec, Scenario, SwitchingSpec};
use nhtrack::sim::batch::{run_batch_with, run_one, Keep};
use nhtrack::sim::lanes::{lane_key, run_metrics, Engine, Kernel};

const THRESHOLDS: [f64; 2] = [0.1, 0.01];
/// Short pieces, so a run is cut several times (and its last step is a partial one).
const CHUNK: u64 = 700;

/// Thirteen runs that differ in every number the lanes read, one of which diverges.
fn scenarios() -> Vec<Scenario> {
    let base = || {
        let mut s = Scenario::paper();
        s.simulation.t_end = 1.5123;
        s.simulation.log_every = 3;
        s
    };
    let mut out = Vec::new();
    let mut with = |f: &dyn Fn(&mut Scenario)| {
        let mut s = base();
        f(&mut s);
        out.push(s);
    };
    with(&|_| {});
    with(&|s| {
        s.robot.mass = 0.5;
        s.robot.inertia = 2.0;
    });
    with(&|s| {
        s.robot.disturbance.amplitude = [0.3, 0.2];
        s.robot.disturbance.frequency = [2.0, 3.0];
        s.robot.disturbance.noise_amplitude = [0.2, 0.1];
        s.simulation.seed = 7;
    });
    with(&|s| s.robot.torque_limit = Some(4.0));
    with(&|s| s.robot.friction = [0.3, 0.1]);
    with(&|s| s.controller.leakage = 0.01);
    with(&|s| s.controller.network.input = "error".into());
    with(&|s| {
        s.controller.switching = SwitchingSpec::Boundary;
        s.controller.boundary = Some(0.1);
    });
    with(&|s| {
        s.reference = ReferenceSpec::Circle {
            radius: 3.0,
            rate: -0.8,
        };
        s.initial.q = vec![3.5, 0.5, -0.3];
    });
    with(&|s| {
        s.controller.k1 = ChannelGain::PerChannel([8.0, 12.0]);
        s.controller.k2 = ChannelGain::PerChannel([5.0, 15.0]);
        s.controller.gamma = 5.0;
    });
    with(&|s| {
        s.nominal.wheel_radius = Some(0.06);
        s.nominal.half_axle = Some(0.3);
    });
    // a stiff law that RK4 at this step cannot follow: it diverges within the run
    with(&|s| s.controller.k1 = ChannelGain::Both(5e4));
    with(&|s| {
        s.controller.network.centers = vec![-1.0, -0.4, 0.0, 0.3, 0.9, 1.5, -2.0, 0.7, 0.05];
        s.controller.network.width = 0.7;
        s.initial.v = [0.3, -0.2];
    });
    out
}

fn scalar(s: &Scenario) -> String {
    format!(
        "{:?}",
        s.run_metrics(&THRESHOLDS, CHUNK, 5_000, || false).unwrap()
    )
}

#[test]
fn every_lane_is_its_run_alone_bit_for_bit_at_every_width() {
    let s = scenarios();
    let key = lane_key(&s[0]).expect("the paper's run goes into lanes");
    for (i, x) in s.iter().enumerate() {
        assert_eq!(lane_key(x), Some(key), "scenario {i} shares the lanes");
    }
    let alone: Vec<String> = s.iter().map(scalar).collect();
    assert!(alone[11].contains("Divergence"), "{}", alone[11]);
    assert!(!alone[10].contains("Divergence"));
    // the runs differ, so agreement is not a coincidence of equal inputs
    for i in 1..alone.len() {
        assert_ne!(alone[i], alone[0], "scenario {i} is the paper's run");
    }
    let refs: Vec<&Scenario> = s.iter().collect();
    let cancel = AtomicBool::new(false);
    for kernel in Kernel::available() {
        let lanes = run_metrics(&refs, kernel, &THRESHOLDS, CHUNK, 5_000, &cancel).unwrap();
        assert_eq!(lanes.len(), s.len());
        for (i, (got, want)) in lanes.iter().zip(&alone).enumerate() {
            assert_eq!(&format!("{got:?}"), want, "{kernel:?}, scenario {i}");
        }
    }
    // another grouping: the diverging run in the first lanes, beside other runs
    let reversed: Vec<&Scenario> = s.iter().rev().collect();
    let four = Kernel::for_width(4).unwrap();
    let lanes = run_metrics(&reversed, four, &THRESHOLDS, CHUNK, 5_000, &cancel).unwrap();
    for (got, want) in lanes.iter().zip(alone.iter().rev()) {
        assert_eq!(&format!("{got:?}"), want);
    }
}

#[test]
fn runs_the_lanes_do_not_take_are_named_and_left_to_the_scalar_loop() {
    let mut noisy = Scenario::paper();
    noisy.robot.sensor.q_std = [0.01, 0.01, 0.0];
    let mut euler = Scenario::paper();
    euler.simulation.integrator = "euler".into();
    let mut scaled = Scenario::paper();
    scaled.controller.network.scale = vec![0.5; 10];
    for s in [&noisy, &euler, &scaled] {
        assert_eq!(lane_key(s), None);
    }
    let mut shorter = Scenario::paper();
    shorter.simulation.t_end = 5.0;
    assert_ne!(lane_key(&shorter), lane_key(&Scenario::paper()));
    let paper = Scenario::paper();
    let e = run_metrics(
        &[&paper, &noisy],
        Kernel::for_width(4).unwrap(),
        &THRESHOLDS,
        CHUNK,
        5_000,
        &AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("scenarios[1]"), "{e}");
    let e = Kernel::for_width(3).unwrap_err();
    assert!(e.to_string().starts_with("width"), "{e}");
    assert!(Engine::parse("16")
        .unwrap_err()
        .to_string()
        .starts_with("lanes"));
    assert_eq!(Engine::parse("4").unwrap(), Engine::Lanes(4));
}

#[test]
fn the_batch_takes_the_lanes_by_itself_and_gives_the_scalar_results() {
    let mut s = scenarios();
    // runs the lanes do not take, and a group of another horizon, among them
    let mut noisy = Scenario::paper();
    noisy.simulation.t_end = 1.0;
    noisy.robot.sensor.q_std = [0.01, 0.01, 0.0];
    s.insert(3, noisy);
    let mut other = Scenario::paper();
    other.simulation.t_end = 1.5;
    s.insert(6, other);
    let cancel = AtomicBool::new(false);
    let alone: Vec<_> = s
        .iter()
        .map(|x| {
            format!(
                "{:?}",
                run_one(x, Keep::Metrics, &THRESHOLDS, &cancel).unwrap()
            )
        })
        .collect();
    for engine in [
        Engine::Auto,
        Engine::Lanes(1),
        Engine::Lanes(8),
        Engine::Scalar,
    ] {
        for threads in [Some(1), Some(2)] {
            let done = AtomicUsize::new(0);
            let batch = run_batch_with(
                &s,
                threads,
                Keep::Metrics,
                &THRESHOLDS,
                &cancel,
                &done,
                engine,
            )
            .unwrap();
            assert_eq!(done.into_inner(), s.len());
            for (i, (got, want)) in batch.iter().zip(&alone).enumerate() {
                assert_eq!(
                    &format!("{got:?}"),
                    want,
                    "{engine:?}, {threads:?}, run {i}"
                );
            }
        }
    }
}

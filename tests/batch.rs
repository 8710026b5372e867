//! The batch engine: identical to one-by-one runs whatever the thread count; bad input named by
//! index before any work; divergence reported per scenario; cancellation.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use nhtrack::scenario::Scenario;
use nhtrack::sim::batch::{run_batch, run_one, Keep};

fn scenarios() -> Vec<Scenario> {
    (0..8)
        .map(|i| {
            let mut s = Scenario::paper();
            s.robot.mass = 0.5 + 0.25 * i as f64;
            s.robot.disturbance.noise_amplitude = [0.2, 0.1];
            s.simulation.seed = i as u64;
            s.simulation.t_end = 3.0;
            s.simulation.log_every = 10;
            s
        })
        .collect()
}

#[test]
fn batch_equals_one_by_one_for_any_thread_count() {
    let s = scenarios();
    let cancel = AtomicBool::new(false);
    let sequential: Vec<_> = s
        .iter()
        .map(|x| run_one(x, Keep::Full, &[0.1], &cancel).unwrap())
        .collect();
    for threads in [Some(1), Some(2), Some(3), None] {
        let done = AtomicUsize::new(0);
        let batch = run_batch(&s, threads, Keep::Full, &[0.1], &cancel, &done).unwrap();
        assert_eq!(batch, sequential, "threads = {threads:?}");
        assert_eq!(done.into_inner(), s.len());
    }
    // different seeds give different noise, so the runs really differ
    assert_ne!(sequential[0].log, sequential[1].log);
}

#[test]
fn a_bad_scenario_is_named_by_index_before_any_work() {
    let mut s = scenarios();
    s[5].robot.inertia = -1.0;
    let done = AtomicUsize::new(0);
    let e = run_batch(
        &s,
        Some(2),
        Keep::Metrics,
        &[0.1],
        &AtomicBool::new(false),
        &done,
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with("scenarios[5].robot.inertia"),
        "{e}"
    );
    assert_eq!(done.into_inner(), 0);
}

#[test]
fn divergence_is_reported_not_fatal() {
    let mut s = scenarios();
    s[2].controller.k1 = nhtrack::scenario::ChannelGain::Both(1e6);
    s[2].simulation.dt = 1e-2;
    let r = run_batch(
        &s,
        None,
        Keep::Metrics,
        &[0.1],
        &AtomicBool::new(false),
        &AtomicUsize::new(0),
    )
    .unwrap();
    assert!(r[2].diverged_at.is_some());
    assert!(r
        .iter()
        .enumerate()
        .all(|(i, x)| (i == 2) == x.diverged_at.is_some()));
    assert!(r[0].log.is_none());
    // the last third of a run that did not reach its end is unknown, in both ways of running
    for keep in [Keep::Metrics, Keep::Full] {
        let m = run_one(&s[2], keep, &[0.1], &AtomicBool::new(false))
            .unwrap()
            .metrics;
        assert!(m.tail.rms.is_nan() && m.tail_heading.max.is_nan());
        assert!(m.tail_torque_variation.is_nan() && m.position.rms.is_finite());
    }
    assert!(r[0].metrics.tail.rms.is_finite());
}

#[test]
fn decimation_keeps_every_stride_and_the_end() {
    let s = &scenarios()[0];
    let cancel = AtomicBool::new(false);
    let full = run_one(s, Keep::Full, &[0.1], &cancel)
        .unwrap()
        .log
        .unwrap();
    let dec = run_one(s, Keep::Decimated(7), &[0.1], &cancel)
        .unwrap()
        .log
        .unwrap();
    assert_eq!(
        dec.len(),
        (full.len() - 1) / 7 + 1 + usize::from(!(full.len() - 1).is_multiple_of(7))
    );
    assert_eq!(dec.t[1], full.t[7]);
    assert_eq!(dec.t.last(), full.t.last());
    assert_eq!(&dec.q[3..6], &full.q[21..24]);
}

#[test]
fn a_cancelled_batch_stops() {
    let s = scenarios();
    let cancel = AtomicBool::new(true);
    let e = run_batch(
        &s,
        Some(2),
        Keep::Metrics,
        &[0.1],
        &cancel,
        &AtomicUsize::new(0),
    )
    .unwrap_err();
    assert!(matches!(e, nhtrack::Error::Interrupted { .. }));
}

/// Metrics-only runs stream their metrics a piece of log at a time: the same numbers as the
/// whole log's, bit for bit, in both modes, with log_every not dividing the pieces' ends and a
/// t_end that dt does not divide.
#[test]
fn streamed_metrics_equal_the_whole_logs() {
    use nhtrack::scenario::{ModeSpec, Scenario};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/uncertain_robot.toml"
    ))
    .unwrap();
    let base = Scenario::from_toml_str(&text).unwrap();
    for (mode, log_every, t_end) in [
        (ModeSpec::Continuous, 1, 2.0),
        (ModeSpec::Continuous, 7, 2.0005),
        (ModeSpec::Sampled, 3, 2.0),
    ] {
        let mut s = base.clone();
        s.simulation.mode = mode;
        s.simulation.log_every = log_every;
        s.simulation.t_end = t_end;
        let log = s.run().unwrap();
        let mut whole = nhtrack::metrics::Metrics::from_log(&log, &[0.1, 0.01]).unwrap();
        whole.traction =
            Some(nhtrack::Traction::from_log(&log, s.robot.mass, s.robot.wheel_radius).unwrap());
        let (streamed, outcome) = s.run_metrics(&[0.1, 0.01], 300, 1000, || false).unwrap();
        outcome.unwrap();
        assert_eq!(
            streamed, whole,
            "{mode:?}, log_every {log_every}, t_end {t_end}"
        );
        assert!(whole.position.iae > 0.0 && whole.control_energy > 0.0);
    }
}

/// The threads of this process (Linux: /proc/self/task).
#[cfg(target_os = "linux")]
fn os_threads() -> usize {
    std::fs::read_dir("/proc/self/task").unwrap().count()
}

#[cfg(target_os = "linux")]
#[test]
fn a_batch_starts_no_more_threads_than_runs_and_refuses_past_the_most() {
    use std::sync::atomic::Ordering;
    let s: Vec<_> = scenarios().into_iter().take(3).collect();
    let cancel = AtomicBool::new(false);
    let e = run_batch(
        &s,
        Some(nhtrack::sim::batch::MAX_THREADS + 1),
        Keep::Metrics,
        &[0.1],
        &cancel,
        &AtomicUsize::new(0),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("threads: at most 1024"), "{e}");
    // 1024 threads asked for 3 runs: a watcher counts the process's threads while it runs
    let (stop, most) = (AtomicBool::new(false), AtomicUsize::new(0));
    let before = os_threads();
    let (many, one) = std::thread::scope(|scope| {
        scope.spawn(|| {
            while !stop.load(Ordering::Relaxed) {
                most.fetch_max(os_threads(), Ordering::Relaxed);
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        });
        let many = run_batch(
            &s,
            Some(1024),
            Keep::Metrics,
            &[0.1],
            &cancel,
            &AtomicUsize::new(0),
        );
        let one = run_batch(
            &s,
            Some(1),
            Keep::Metrics,
            &[0.1],
            &cancel,
            &AtomicUsize::new(0),
        );
        stop.store(true, Ordering::Relaxed);
        (many.unwrap(), one.unwrap())
    });
    assert_eq!(many, one);
    // the test harness may run other tests beside this one, each with a few threads
    let most = most.into_inner();
    assert!(
        most >= before && most < before + 64,
        "{before} threads before, {most} during"
    );
}

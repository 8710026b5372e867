//! Criterion benches of the lane-parallel engine: the cost of one robot-step (one RK4 step of
//! one robot's closed loop, with its metrics) by the scalar loop and by each compiled copy of
//! the lanes (1, 4 and 8 robots per pass), and that cost across batch sizes from 16 to 100,000
//! runs.
//!
//! cargo bench --bench lanes

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nhtrack::scenario::Scenario;
use nhtrack::sim::batch::{run_batch_with, Engine, Keep};
use nhtrack::sim::lanes::{run_metrics, Kernel};

/// `n` paper runs of `t_end` seconds whose masses differ (metrics only, a record every step).
fn batch(n: usize, t_end: f64) -> Vec<Scenario> {
    (0..n)
        .map(|i| {
            let mut s = Scenario::paper();
            s.robot.mass = 0.8 + 0.4 * (i % 97) as f64 / 97.0;
            s.simulation.t_end = t_end;
            s.simulation.log_every = 1;
            s
        })
        .collect()
}

fn run(s: &[Scenario], engine: Engine) -> usize {
    let (cancel, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    run_batch_with(s, Some(1), Keep::Metrics, &[0.1], &cancel, &done, engine)
        .unwrap()
        .len()
}

/// One thread, 16 runs of 2 s: the cost per robot-step of the scalar loop and of each copy of
/// the lanes' loop this CPU has (`Portable` is one robot per pass).
fn robot_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("robot_step");
    group.sample_size(10);
    let s = batch(16, 2.0);
    let refs: Vec<&Scenario> = s.iter().collect();
    group.throughput(Throughput::Elements(16 * 2000));
    group.bench_function("scalar", |b| b.iter(|| black_box(run(&s, Engine::Scalar))));
    for kernel in Kernel::available() {
        group.bench_function(format!("{kernel:?}"), |b| {
            b.iter(|| {
                let cancel = AtomicBool::new(false);
                black_box(run_metrics(&refs, kernel, &[0.1], 65_536, 5_000, &cancel).unwrap())
            })
        });
    }
    group.finish();
}

/// One thread, the CPU's lanes: the cost per robot-step from 16 to 100,000 runs of 0.1 s
/// (memory per run is its metrics, so the cost should not grow with the batch).
fn flat(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_size");
    group.sample_size(10);
    for n in [16usize, 1_000, 100_000] {
        let s = batch(n, 0.1);
        group.throughput(Throughput::Elements(n as u64 * 100));
        group.bench_with_input(BenchmarkId::from_parameter(n), &s, |b, s| {
            b.iter(|| black_box(run(s, Engine::Auto)))
        });
    }
    group.finish();
}

criterion_group!(benches, robot_step, flat);
criterion_main!(benches);

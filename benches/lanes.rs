//! Criterion benches of the lane-parallel engine: the cost of one robot-step (one RK4 step of
//! one robot's closed loop, with its metrics) by the scalar loop and by each compiled copy of
//! the lanes (1, 4 and 8 robots per pass), that cost across batch sizes from 16 to 100,000
//! runs, and a floor under it: the exponentials of a robot-step alone (`exp_floor`), which
//! every lane must compute as the run alone does.
//!
//! cargo bench --bench lanes

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nhtrack::scenario::Scenario;
use nhtrack::sim::batch::{run_batch_with, Engine, Keep};
use nhtrack::sim::lanes::{run_metrics, Kernel, Lanes};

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

/// The exponentials of `steps` robot-steps of four robots on AVX2 lanes, as the kernel takes
/// them: per RK4 stage, one four-wide exp per node (9, the paper's network) of the node's
/// distance to the stage's input, and the next stage's input depending on this stage's sum
/// (the loop's chain). Nothing else of the step.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exps_of_steps(steps: usize, x0: Lanes<4>) -> Lanes<4> {
    let centers: [f64; 9] = std::array::from_fn(|j| -1.0 + 0.25 * j as f64);
    let mut input = x0;
    for _ in 0..4 * steps {
        let mut sum = Lanes::splat(0.0);
        for c in centers {
            let off = input - c;
            sum += (-(off * off) * 2.0).exp();
        }
        input = sum * 1e-3 + x0;
    }
    input
}

/// One thread: the floor the exponentials set under a robot-step of the four-lane copy (what
/// `robot_step/Avx2x4` costs beyond it is the rest of the step).
fn exp_floor(c: &mut Criterion) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        let mut group = c.benchmark_group("exp_floor");
        let steps = 10_000;
        // four robots per pass
        group.throughput(Throughput::Elements(4 * steps as u64));
        let x0 = Lanes([-0.3, -0.2, -0.1, -0.4]);
        group.bench_function("Avx2x4", |b| {
            // SAFETY: the CPU has AVX2 (checked above).
            b.iter(|| black_box(unsafe { exps_of_steps(steps, black_box(x0)) }))
        });
        group.finish();
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = c;
}

criterion_group!(benches, robot_step, flat, exp_floor);
criterion_main!(benches);

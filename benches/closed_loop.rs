//! Criterion benches: one closed-loop RK4 step of the paper preset, a 10 s run into a
//! preallocated log, the RBF network alone across sizes, and the Riccati solve at construction.
//!
//! cargo bench --bench closed_loop

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nhtrack::{PaperSimulator, RbfNetwork, RiccatiPlanner};

fn paper_step(c: &mut Criterion) {
    let mut sim = PaperSimulator::paper().unwrap();
    // step from a converged state, as in most of a run
    for _ in 0..5000 {
        sim.step(1e-3).unwrap();
    }
    c.bench_function("paper_step_rk4", |b| {
        b.iter(|| {
            sim.step(black_box(1e-3)).unwrap();
        })
    });
}

fn paper_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper_run_into");
    group.sample_size(10);
    for t_end in [10.0, 100.0, 1000.0] {
        let mut sim = PaperSimulator::paper().unwrap();
        let mut log = sim.new_log(t_end, 1e-3, 1).unwrap();
        group.throughput(Throughput::Elements((t_end / 1e-3) as u64));
        group.bench_with_input(
            BenchmarkId::from_parameter(format!("{t_end}s")),
            &t_end,
            |b, &t_end| {
                b.iter(|| {
                    sim.reset();
                    sim.run_into(t_end, 1e-3, 1, &mut log).unwrap();
                    black_box(log.len())
                })
            },
        );
    }
    group.finish();
}

/// The same run through the run-time-chosen scenario types: dispatched per evaluation (`run_into`)
/// and once per run (`run_into_dispatched`, what Python, batches and scenario files use).
fn scenario_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("scenario_run_into");
    group.sample_size(20);
    let mut sim = nhtrack::scenario::Scenario::paper().build().unwrap();
    let mut log = sim.new_log(10.0, 1e-3, 1).unwrap();
    group.bench_function("10s", |b| {
        b.iter(|| {
            sim.reset();
            sim.run_into(10.0, 1e-3, 1, &mut log).unwrap();
            black_box(log.len())
        })
    });
    // what Python, batches and scenario files run: the types chosen once per run
    group.bench_function("10s_dispatched", |b| {
        b.iter(|| {
            sim.reset();
            nhtrack::sim::dispatch::run_into_dispatched(
                &mut sim,
                10.0,
                1e-3,
                1,
                &mut log,
                u64::MAX,
                || false,
            )
            .unwrap();
            black_box(log.len())
        })
    });
    group.finish();
}

/// Activation + W^T psi + weight rate. `rbf_eval` uses general centers (cost ~ l * dim);
/// `rbf_eval_diagonal` the paper's layout (all coordinates of a center equal; cost ~ l + dim).
fn rbf(c: &mut Criterion) {
    rbf_group(c, "rbf_eval", false);
    rbf_group(c, "rbf_eval_diagonal", true);
}

fn rbf_group(c: &mut Criterion, name: &str, diagonal: bool) {
    let mut group = c.benchmark_group(name);
    for dim in [4usize, 10, 16] {
        for nodes in [9usize, 81, 729] {
            let values: Vec<f64> = (0..nodes)
                .map(|i| -0.8 + 1.6 * i as f64 / nodes as f64)
                .collect();
            let net = if diagonal {
                RbfNetwork::diagonal(dim, 2, &values, 1.0).unwrap()
            } else {
                let centers = (0..nodes * dim)
                    .map(|k| values[k / dim] + 0.01 * (k % dim) as f64)
                    .collect();
                RbfNetwork::new(dim, 2, centers, &[1.0]).unwrap()
            };
            let x: Vec<f64> = (0..dim).map(|j| 0.1 * j as f64 - 0.3).collect();
            let w: Vec<f64> = (0..2 * nodes).map(|k| 1e-3 * k as f64).collect();
            let mut psi = vec![0.0; net.padded_nodes()];
            let mut w_dot = vec![0.0; 2 * nodes];
            group.throughput(Throughput::Elements((nodes * dim) as u64));
            group.bench_function(BenchmarkId::new(format!("dim{dim}"), nodes), |b| {
                b.iter(|| {
                    net.activations_padded(black_box(&x), &mut psi).unwrap();
                    let mut y = [0.0; 2];
                    net.output(&psi[..nodes], &w, &mut y).unwrap();
                    nhtrack::control::neural::weight_rate(
                        &psi[..nodes],
                        &y,
                        0.1,
                        0.0,
                        &w,
                        &mut w_dot,
                    )
                    .unwrap();
                    black_box(y)
                })
            });
        }
    }
    group.finish();
}

fn riccati(c: &mut Criterion) {
    c.bench_function("riccati_planner_new_n3", |b| {
        b.iter(|| black_box(RiccatiPlanner::<3>::paper().unwrap()))
    });
    c.bench_function("riccati_planner_new_n6", |b| {
        b.iter(|| black_box(RiccatiPlanner::<6>::paper().unwrap()))
    });
    c.bench_function("paper_simulator_new", |b| {
        b.iter(|| black_box(PaperSimulator::paper().unwrap()))
    });
}

criterion_group!(benches, paper_step, paper_run, scenario_run, rbf, riccati);
criterion_main!(benches);

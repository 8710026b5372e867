//! The floor for this arithmetic: the paper's closed loop (Section 4) hand-fused into one
//! function, with everything the library generalises hard-coded (n = 3, the circle, the 9-node
//! diagonal network, sgn, no disturbance), the state on the stack, and the library's own exp and
//! sin/cos. It is what a performance-minded user would write for exactly this case, and tells how
//! much the library's generality costs. It first checks that it reproduces the library's
//! trajectory, then times a 10 s run with a log, plain and compiled for AVX2.
//!
//! A third timing shows what the rest of the arithmetic costs on its own: the same AVX2 loop with
//! the transcendentals replaced by cheaper stand-ins (sin/cos by two multiply-adds, each exp by
//! a multiply-add and a max). It no longer computes the paper's closed loop (its state stays finite, which is
//! checked); it times the planner, network input, distances, sums, torque and RK4 updates.
//!
//! cargo bench --bench fused_floor

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nhtrack::fastmath::{exp, sin_cos};
use nhtrack::PaperSimulator;

/// Nine centers padded to twelve lanes (the padding sits far away: activation exactly 0).
const CENTERS: [f64; 12] = [
    -0.8, -0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5, 0.8, 1e300, 1e300, 1e300,
];
const NODES: usize = 9;
const DIM: usize = 5 + 2 * NODES;
const STEPS: usize = 10_000;
const DT: f64 = 1e-3;
/// A record: t, the joint state, the torque.
const RECORD: usize = 1 + DIM + 2;

/// P = diag{p1, P2} from the closed form of (18) with q = 10, r = 0.01, u1d = 1.
struct Gains {
    p1: f64,
    pa: f64,
    pb: f64,
    pc: f64,
}

impl Gains {
    fn paper() -> Self {
        let (q, r) = (10.0f64, 0.01f64);
        let b = (q * r).sqrt();
        let c = (r * (q + 2.0 * b)).sqrt();
        Self {
            p1: (q * r).sqrt(),
            pa: b * c / r,
            pb: b,
            pc: c,
        }
    }
}

/// The joint derivative at (t, y) and the torque: (29), T1/T2, (17), (22), (23). With
/// `EXACT` false, sin/cos and exp are replaced by cheap stand-ins of the same data flow (the
/// timing floor of everything else; the result is then not the paper's loop).
#[inline(always)]
fn rhs<const EXACT: bool>(g: &Gains, t: f64, y: &[f64; DIM], dy: &mut [f64; DIM]) -> (f64, f64) {
    let (x, yy, th, v1, v2) = (y[0], y[1], y[2], y[3], y[4]);
    let (s, c) = if EXACT {
        sin_cos(th)
    } else {
        (th * 1e-3, 1.0 - th * 1e-3)
    };
    let (x1, x2, x3) = (th, x * s - yy * c, x * c + yy * s);
    let (u1, u2) = (v2, v1 - v2 * x2);
    let (xd1, xd2) = (u1, x3 * u1);
    let (e1, e2, e3) = (x1 - t, x2 - 2.0, x3);
    let (ed1, ed2, ed3) = (xd1 - 1.0, xd2, u2);
    let pz1 = g.pa * e2 + g.pb * e3;
    let pz2 = g.pb * e2 + g.pc * e3;
    let pzd2 = g.pb * ed2 + g.pc * ed3;
    let k = g.p1 / 0.01;
    let (us1, us2) = (-k * e1 + 1.0, -pz2 / 0.01);
    let (usd1, usd2) = (-k * ed1, -pzd2 / 0.01);
    let z = [x1, x2, x3, xd1, xd2, u2, us1, us2, usd1, usd2];
    let (ue1, ue2) = (u1 - us1, u2 - us2);
    let mean = z.iter().sum::<f64>() / 10.0;
    let spread: f64 = z.iter().map(|v| (v - mean) * (v - mean)).sum();
    let mut psi = [0.0; 12];
    for (p, c) in psi.iter_mut().zip(CENTERS) {
        let o = mean - c;
        let a = spread + 10.0 * o * o;
        *p = if EXACT {
            exp(-a)
        } else {
            (1.0 - 1e-3 * a).max(0.0)
        };
    }
    let (mut n1, mut n2) = (0.0, 0.0);
    for i in 0..NODES {
        n1 += y[5 + 2 * i] * psi[i];
        n2 += y[6 + 2 * i] * psi[i];
        dy[5 + 2 * i] = -psi[i] * ue1 * 0.1;
        dy[6 + 2 * i] = -psi[i] * ue2 * 0.1;
    }
    let sgn = |e: f64| {
        if e > 0.0 {
            1.0
        } else if e < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    let f1 = n1 - 10.0 * ue1 - 10.0 * sgn(ue1) - 2.0 * (g.p1 * e1 + x3 * pz1);
    let f2 = n2 - 10.0 * ue2 - 10.0 * sgn(ue2) - 2.0 * pz2;
    // B2^+ with R = 0.1, L = 1; then M1 v' = B1 tau with m0 = I0 = 0.5
    let tau1 = 0.05 * (f1 - (x2 - 1.0) * f2);
    let tau2 = 0.05 * (-f1 + (x2 + 1.0) * f2);
    dy[0] = v1 * c;
    dy[1] = v1 * s;
    dy[2] = v2;
    dy[3] = (tau1 + tau2) * 10.0 * 2.0;
    dy[4] = (tau1 - tau2) * 10.0 * 2.0;
    (tau1, tau2)
}

/// 10 s of RK4 from the paper's initial state, one record per step into `log`.
#[inline(always)]
fn run<const EXACT: bool>(g: &Gains, log: &mut Vec<f64>) -> [f64; DIM] {
    let mut y = [0.0; DIM];
    (y[0], y[2]) = (3.0, 0.5);
    let (mut k1, mut k2, mut k3, mut k4) = ([0.0; DIM], [0.0; DIM], [0.0; DIM], [0.0; DIM]);
    log.clear();
    for k in 0..STEPS {
        let t = k as f64 * DT;
        let (a, b) = rhs::<EXACT>(g, t, &y, &mut k1);
        log.push(t);
        log.extend_from_slice(&y);
        log.extend_from_slice(&[a, b]);
        let mut tmp = [0.0; DIM];
        for j in 0..DIM {
            tmp[j] = y[j] + 0.5 * DT * k1[j];
        }
        rhs::<EXACT>(g, t + 0.5 * DT, &tmp, &mut k2);
        for j in 0..DIM {
            tmp[j] = y[j] + 0.5 * DT * k2[j];
        }
        rhs::<EXACT>(g, t + 0.5 * DT, &tmp, &mut k3);
        for j in 0..DIM {
            tmp[j] = y[j] + DT * k3[j];
        }
        rhs::<EXACT>(g, t + DT, &tmp, &mut k4);
        for j in 0..DIM {
            y[j] += DT / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
    }
    y
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<const EXACT: bool>(g: &Gains, log: &mut Vec<f64>) -> [f64; DIM] {
    run::<EXACT>(g, log)
}

fn fused_floor(c: &mut Criterion) {
    let g = Gains::paper();
    let mut log = Vec::with_capacity(STEPS * RECORD);
    // the fused loop is the same closed loop: it must reproduce the library's trajectory
    let mut sim = PaperSimulator::paper().unwrap();
    let mut lib_log = sim.new_log(10.0, DT, 1).unwrap();
    sim.run_into(10.0, DT, 1, &mut lib_log).unwrap();
    let fused = run::<true>(&g, &mut log);
    let gap = fused
        .iter()
        .zip(sim.joint_state())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        gap < 1e-9,
        "the fused loop disagrees with the library by {gap:e}"
    );

    let mut group = c.benchmark_group("fused_floor");
    group.sample_size(20);
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("10s", |b| b.iter(|| black_box(run::<true>(&g, &mut log))));
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU reports AVX2.
        group.bench_function("10s_avx2", |b| {
            b.iter(|| black_box(unsafe { run_avx2::<true>(&g, &mut log) }))
        });
        // SAFETY: as above.
        let stand_in = unsafe { run_avx2::<false>(&g, &mut log) };
        assert!(
            stand_in.iter().all(|v| v.is_finite()),
            "the stand-in loop left the finite range: its timing would mean nothing"
        );
        // SAFETY: as above.
        group.bench_function("10s_avx2_without_transcendentals", |b| {
            b.iter(|| black_box(unsafe { run_avx2::<false>(&g, &mut log) }))
        });
    }
    group.bench_function("library_10s", |b| {
        b.iter(|| {
            sim.reset();
            sim.run_into(10.0, DT, 1, &mut lib_log).unwrap();
            black_box(lib_log.len())
        })
    });
    group.finish();
}

/// One link per evaluation of a 10 s run (4 RK4 stages x 10 000 steps) of what the
/// transcendentals put on the chain: each evaluation needs sin/cos of its stage's heading, an exp
/// whose argument depends on them (the activations), and a multiply-add that forms the next
/// stage's input from the result. A 10 s run computed with these functions takes at least this
/// long on this machine.
#[inline(always)]
fn transcendental_chain(
    mut th: f64,
    sin_cos: impl Fn(f64) -> (f64, f64),
    exp: impl Fn(f64) -> f64,
) -> f64 {
    for _ in 0..4 * STEPS {
        let (s, c) = sin_cos(th);
        th += DT * exp(-(s * s + c));
    }
    th
}

/// A chain of 4 x 40 000 dependent multiplies: the time of one dependent multiply (4 cycles
/// on Intel cores since Skylake, 3 on AMD Zen), to read the chain above in multiplies per link.
fn multiply_chain(mut x: f64) -> f64 {
    for _ in 0..16 * STEPS {
        x *= 1.000_000_1;
    }
    x
}

fn chain_floor(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_floor");
    group.sample_size(30);
    group.throughput(Throughput::Elements(4 * STEPS as u64));
    group.bench_function("sin_cos_exp_chain_40000", |b| {
        b.iter(|| transcendental_chain(black_box(0.5), sin_cos, exp))
    });
    // the same chain with the standard library's (the platform libm's) functions
    group.bench_function("sin_cos_exp_chain_40000_std", |b| {
        b.iter(|| transcendental_chain(black_box(0.5), f64::sin_cos, f64::exp))
    });
    group.throughput(Throughput::Elements(16 * STEPS as u64));
    group.bench_function("multiply_chain_160000", |b| {
        b.iter(|| multiply_chain(black_box(1.0)))
    });
    group.finish();
}

criterion_group!(benches, fused_floor, chain_floor);
criterion_main!(benches);

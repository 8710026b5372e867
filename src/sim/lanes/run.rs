//! The stepping loop of a group of lanes, metrics only: the loop of
//! [`crate::scenario::Scenario::run_metrics`] (its pieces of `chunk_steps` steps, their times
//! and last steps, the records and the divergence checks) taken by every lane at once.

use super::kernel::{Capture, LaneLoop};
use super::{LaneOutcome, LaneParts};
use crate::error::{Error, Result};
use crate::fastmath::lanes::Lanes;
use crate::metrics::stream::{MetricsStream, Record};
use crate::metrics::Metrics;
use crate::scenario::within;
use crate::sim::continuous::{
    divergence, divides, grid_time, out_of_bounds, records_for, steps_between,
};
use crate::sim::integrate::Method;

/// What the runs of a group share, and each run's own numbers (indexed by run).
pub(crate) struct Spec<'a> {
    pub t_end: f64,
    pub step: f64,
    pub log_every: u64,
    pub chunk_steps: u64,
    pub check_every: u64,
    pub thresholds: &'a [f64],
    pub mass: Vec<f64>,
    pub wheel_radius: Vec<f64>,
    pub bound: Vec<f64>,
    pub y0: Vec<Vec<f64>>,
}

/// [`run`] compiled for AVX2.
///
/// # Safety
///
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn run_avx2<const L: usize>(
    parts: [LaneParts<'_>; L],
    spec: &Spec<'_>,
    lanes: [usize; L],
    interrupt: impl FnMut() -> bool,
) -> Result<Vec<LaneOutcome>> {
    run(parts, spec, lanes, interrupt)
}

/// [`run`] for any CPU.
pub(crate) fn run_portable<const L: usize>(
    parts: [LaneParts<'_>; L],
    spec: &Spec<'_>,
    lanes: [usize; L],
    interrupt: impl FnMut() -> bool,
) -> Result<Vec<LaneOutcome>> {
    run(parts, spec, lanes, interrupt)
}

/// Run lane i as run `lanes[i]` of `spec`.
#[inline(always)]
fn run<const L: usize>(
    parts: [LaneParts<'_>; L],
    spec: &Spec<'_>,
    lanes: [usize; L],
    mut interrupt: impl FnMut() -> bool,
) -> Result<Vec<LaneOutcome>> {
    let mut lp = LaneLoop::new(parts);
    let d = lp.state_len();
    let mut y: Vec<Lanes<L>> = (0..d)
        .map(|j| Lanes::from_fn(|i| spec.y0[lanes[i]][j]))
        .collect();
    let mut y_prev = y.clone();
    let bound = Lanes::<L>::from_fn(|i| spec.bound[lanes[i]]);
    let mut streams: [MetricsStream; L] = std::array::from_fn(|i| {
        MetricsStream::new(
            spec.thresholds,
            0.0,
            spec.t_end,
            spec.mass[lanes[i]],
            spec.wheel_radius[lanes[i]],
        )
    });
    let mut active = [true; L];
    let mut ended: [Option<Error>; L] = std::array::from_fn(|_| None);
    let mut scratch = vec![0.0; d];
    let named = |e| within("simulation", e);
    let (step, log_every) = (spec.step, spec.log_every);
    let total = steps_between(0.0, spec.t_end, step).map_err(named)?;
    let per = (spec.chunk_steps / log_every)
        .max(1)
        .saturating_mul(log_every);
    let (mut done, mut now) = (0u64, 0.0f64);
    'pieces: loop {
        let last = total - done <= per;
        let t_piece = if last {
            spec.t_end
        } else {
            grid_time(0.0, done + per, step)
        };
        let n = steps_between(now, t_piece, step)?;
        records_for(n, log_every)?;
        let t_start = now;
        let whole = divides(t_start, t_piece, step, n);
        for k in 0..n {
            let t = grid_time(t_start, k, step);
            let h = if k + 1 == n && !whole {
                t_piece - t
            } else {
                step
            };
            y_prev.copy_from_slice(&y);
            let (capture, applied) = lp.step(t, &mut y, h);
            if k % log_every == 0 {
                record(&lp, &mut streams, &active, t, &y_prev, &capture, &applied);
            }
            // the divergence check of each lane still running; a lane that stopped is held at
            // its last finite state
            // as `out_of_bounds` tests (NaN is out), without branches so that it vectorises
            let mut bad = [false; L];
            for v in &y {
                for (b, (x, m)) in bad.iter_mut().zip(v.0.iter().zip(&bound.0)) {
                    #[allow(clippy::neg_cmp_op_on_partial_ord)]
                    let out = !(x.abs() <= *m);
                    *b |= out;
                }
            }
            for i in 0..L {
                if !active[i] || !bad[i] {
                    continue;
                }
                lane_of(&y, i, &mut scratch);
                let (index, value) = out_of_bounds(&scratch, bound.0[i]).unwrap_or((0, f64::NAN));
                lane_of(&y_prev, i, &mut scratch);
                let e = divergence(t, k, index, value, bound.0[i], scratch.clone());
                ended[i] = Some(e.with_hint(Method::Rk4));
                active[i] = false;
            }
            if active.iter().any(|&a| !a) {
                for (v, p) in y.iter_mut().zip(&y_prev) {
                    *v = Lanes::select(active, *v, *p);
                }
                if !active.iter().any(|&a| a) {
                    break 'pieces;
                }
            }
            now = t + h;
            if (k + 1) % spec.check_every == 0 && interrupt() {
                return Err(Error::Interrupted { t: now });
            }
        }
        now = if n == 0 { t_start } else { t_piece };
        if last {
            let (capture, applied) = lp.evaluate(now, &y);
            record(&lp, &mut streams, &active, now, &y, &capture, &applied);
            break;
        }
        done += per;
    }
    let mut out = Vec::with_capacity(L);
    for (stream, end) in streams.iter().zip(ended) {
        out.push(match end {
            None => (stream.finish()?, Ok(())),
            Some(e) => {
                let metrics = if stream.is_empty() {
                    Metrics::unknown(spec.thresholds)
                } else {
                    stream.finish()?
                };
                (metrics, Err(e))
            }
        });
    }
    Ok(out)
}

/// Lane i of a joint state, into `out`.
#[inline(always)]
fn lane_of<const L: usize>(y: &[Lanes<L>], i: usize, out: &mut [f64]) {
    for (o, v) in out.iter_mut().zip(y) {
        *o = v.0[i];
    }
}

/// Feed each running lane's record at time `t`: the state `y` at `t`, the step's capture and
/// the torque applied over it. What is the same operation in every lane (the reference, the
/// largest |weight|) is taken on the lanes.
#[inline(always)]
fn record<const L: usize>(
    lp: &LaneLoop<'_, L>,
    streams: &mut [MetricsStream; L],
    active: &[bool; L],
    t: f64,
    y: &[Lanes<L>],
    c: &Capture<L>,
    applied: &[Lanes<L>; 2],
) {
    let q_ref = lp.circle().position(t);
    // `largest_abs` of each lane's weights, its rule on the lanes
    let mut max_abs_weight = Lanes::splat(0.0);
    for w in &y[5..] {
        let a = w.abs();
        max_abs_weight = Lanes::select(a.gt(max_abs_weight), a, max_abs_weight);
    }
    for i in 0..L {
        if !active[i] {
            continue;
        }
        streams[i].push(&Record {
            t,
            q: &[y[0].0[i], y[1].0[i], y[2].0[i]],
            q_ref: &[q_ref[0].0[i], q_ref[1].0[i], q_ref[2].0[i]],
            v: [y[3].0[i], y[4].0[i]],
            tau: [c.tau[0].0[i], c.tau[1].0[i]],
            applied: [applied[0].0[i], applied[1].0[i]],
            psi_max: c.psi_max.0[i],
            max_abs_weight: max_abs_weight.0[i],
        });
    }
}

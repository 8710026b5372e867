//! Many independent scenarios at once, on all cores (rayon). Each scenario's result depends
//! only on the scenario (its noise is seeded by its own `simulation.seed`), never on the thread
//! that ran it, so a batch is bit-identical to running the scenarios one by one.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::plant::traction::Traction;
use crate::scenario::{within, Scenario};
pub use crate::sim::lanes::Engine;
use crate::sim::log::Log;

/// What to keep of each run besides its metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keep {
    /// Only the metrics.
    Metrics,
    /// Every `stride`-th record of the log (and the last one).
    Decimated(usize),
    /// The whole log.
    Full,
}

/// One scenario's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Metrics of the run (of its finite part if it diverged).
    pub metrics: Metrics,
    /// The time at which it diverged, if it did.
    pub diverged_at: Option<f64>,
    /// The whole divergence error (message, step, last finite state), if it diverged.
    pub divergence: Option<Error>,
    /// The (possibly decimated) log, if asked for.
    pub log: Option<Log>,
}

/// Check every scenario before any work starts; the error names the index and the key.
pub fn validate_all(scenarios: &[Scenario]) -> Result<()> {
    for (i, s) in scenarios.iter().enumerate() {
        s.validate()
            .map_err(|e| within(&format!("scenarios[{i}]"), e))?;
    }
    Ok(())
}

fn decimate(log: &Log, stride: usize) -> Log {
    let n = log.len();
    let keep: Vec<usize> = (0..n).filter(|k| k % stride == 0 || *k + 1 == n).collect();
    log.records(&keep)
}

/// What a batch will hold, against the memory budget ([`crate::sim::memory`]): every kept log
/// (`keep`: all of them, or one in `stride` of their records), and one running log per thread.
///
/// # Errors
///
/// [`Error::Memory`] naming `keep` (what the batch keeps) or `simulation.log_every` (what
/// each run holds while it runs).
pub fn check_memory(scenarios: &[Scenario], threads: Option<usize>, keep: Keep) -> Result<()> {
    let mut kept = 0.0;
    let mut largest = 0.0f64;
    for s in scenarios {
        let b = s.log_bytes()?;
        // a metrics-only run holds one piece of its log at a time
        let held = match keep {
            Keep::Metrics => b.min(crate::sim::log::Log::bytes_for(
                STREAM_CHUNK + 1,
                4,
                2 * 729,
            )),
            _ => b,
        };
        largest = largest.max(held);
        kept += match keep {
            Keep::Metrics => 0.0,
            Keep::Full => b,
            Keep::Decimated(stride) => b / stride.max(1) as f64,
        };
    }
    let at_once = pool_threads(threads, scenarios.len());
    let running = largest * at_once as f64;
    let what = if at_once == 1 {
        "the log of the largest run".to_string()
    } else {
        format!("{at_once} runs at a time")
    };
    crate::sim::memory::check("simulation.log_every", running, &what)?;
    crate::sim::memory::check(
        "keep",
        kept + running,
        &format!("keeping {} trajectories", scenarios.len()),
    )
}

/// Steps of log a metrics-only run holds at a time.
pub const STREAM_CHUNK: u64 = 65_536;

/// Steps between two polls of a batch's `cancel`.
const CHECK_EVERY: u64 = 5_000;

/// The result of a metrics-only run from its metrics and how it ended (a divergence is the
/// run's result; any other error the batch's).
fn metrics_only(metrics: Metrics, outcome: Result<()>) -> Result<RunResult> {
    let (diverged_at, divergence) = match outcome {
        Ok(()) => (None, None),
        Err(e @ Error::Divergence { t, .. }) => (Some(t), Some(e)),
        Err(e) => return Err(e),
    };
    Ok(RunResult {
        metrics: if divergence.is_some() {
            metrics.without_tail()
        } else {
            metrics
        },
        diverged_at,
        divergence,
        log: None,
    })
}

/// Run one scenario (as its `[simulation]` says), checking `cancel` every few thousand steps.
pub fn run_one(
    s: &Scenario,
    keep: Keep,
    thresholds: &[f64],
    cancel: &AtomicBool,
) -> Result<RunResult> {
    if keep == Keep::Metrics {
        // metrics only: streamed, the log held a piece at a time
        let (metrics, outcome) = s.run_metrics(thresholds, STREAM_CHUNK, CHECK_EVERY, || {
            cancel.load(Ordering::Relaxed)
        })?;
        return metrics_only(metrics, outcome);
    }
    let (log, outcome) = s.run_recorded(CHECK_EVERY, || cancel.load(Ordering::Relaxed))?;
    let (diverged_at, divergence) = match outcome {
        Ok(()) => (None, None),
        Err(e @ Error::Divergence { t, .. }) => (Some(t), Some(e)),
        Err(e) => return Err(e),
    };
    if log.is_empty() {
        // a run that fails in its very first step records nothing: its metrics are unknown
        return match divergence {
            Some(_) => Ok(RunResult {
                metrics: Metrics::unknown(thresholds),
                diverged_at,
                divergence,
                log: (keep != Keep::Metrics).then(Log::default),
            }),
            None => Err(Error::Invalid {
                field: "scenario".into(),
                reason: "produced no record".into(),
            }),
        };
    }
    let mut metrics = Metrics::from_log(&log, thresholds)?;
    if divergence.is_some() {
        metrics = metrics.without_tail();
    }
    if !s.is_car() {
        metrics.traction = Some(Traction::from_log(
            &log,
            s.robot.mass,
            s.robot.wheel_radius,
        )?);
    }
    let log = match keep {
        Keep::Metrics => None,
        Keep::Full => Some(log),
        Keep::Decimated(stride) => Some(decimate(&log, stride.max(1))),
    };
    Ok(RunResult {
        metrics,
        diverged_at,
        divergence,
        log,
    })
}

/// The most threads a batch starts ([`run_batch`]'s `threads`).
pub const MAX_THREADS: usize = 1024;

/// The threads of a batch of `runs` runs: `threads`, or for None every core (as rayon counts
/// them: `RAYON_NUM_THREADS` if set, else the cores this process may use), and no more than
/// there are runs (the others would only be started and stopped). Counted without starting
/// rayon's global pool, which would stay for the life of the process.
fn pool_threads(threads: Option<usize>, runs: usize) -> usize {
    let cores = || {
        std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    };
    threads.unwrap_or_else(cores).clamp(1, runs.max(1))
}

/// Run every scenario on `threads` threads (None: all cores; at most [`MAX_THREADS`], and no
/// more than there are scenarios). `done` counts finished runs (for
/// progress reports); setting `cancel` stops the batch promptly with [`Error::Interrupted`].
/// A scenario that diverges does not stop the batch: its result says when.
///
/// Metrics-only runs that group into lanes ([`crate::sim::lanes`]) are run there, the others
/// one by one: [`run_batch_with`] and [`Engine::Auto`]. The results are the same either way.
pub fn run_batch(
    scenarios: &[Scenario],
    threads: Option<usize>,
    keep: Keep,
    thresholds: &[f64],
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Result<Vec<RunResult>> {
    run_batch_with(
        scenarios,
        threads,
        keep,
        thresholds,
        cancel,
        done,
        Engine::Auto,
    )
}

/// A batch's unit of work: one run by the scalar loop, or a group of runs in lanes.
enum Job {
    One(usize),
    Lanes(Vec<usize>),
}

/// [`run_batch`] with the stepping engine chosen: [`Engine::Scalar`] runs every scenario by
/// the scalar loop; [`Engine::Lanes`] and [`Engine::Auto`] put the metrics-only runs that share
/// a [`crate::sim::lanes::LaneKey`] into lanes of that width ([`Engine::width`]), the others,
/// and the leftover runs of a key that fill at most half the lanes, by the scalar loop. Every
/// engine gives the same results, bit for bit.
///
/// # Errors
///
/// As [`run_batch`]; [`Error::Invalid`] naming `engine` for a lane width other than 1, 4 or 8.
#[allow(clippy::too_many_arguments)]
pub fn run_batch_with(
    scenarios: &[Scenario],
    threads: Option<usize>,
    keep: Keep,
    thresholds: &[f64],
    cancel: &AtomicBool,
    done: &AtomicUsize,
    engine: Engine,
) -> Result<Vec<RunResult>> {
    validate_all(scenarios)?;
    check_memory(scenarios, threads, keep)?;
    for (i, th) in thresholds.iter().enumerate() {
        crate::validate::positive(&format!("thresholds[{i}]"), *th)?;
    }
    match threads {
        Some(0) => {
            return Err(Error::Invalid {
                field: "threads".into(),
                reason: "must be >= 1".into(),
            })
        }
        Some(n) if n > MAX_THREADS => {
            return Err(Error::Invalid {
                field: "threads".into(),
                reason: format!(
                    "at most {MAX_THREADS}, got {n} (each is an operating-system thread; None \
                     uses every core)"
                ),
            })
        }
        _ => {}
    }
    let kernel = match engine.width() {
        Some(w) => crate::sim::lanes::Kernel::for_width(w).map_err(|_| Error::Invalid {
            field: "engine".into(),
            reason: format!("lanes of 1, 4 or 8 robots, not {w}"),
        })?,
        None => crate::sim::lanes::Kernel::Portable,
    };
    let width = match (keep, engine.width()) {
        (Keep::Metrics, Some(_)) => Some(kernel.width()),
        _ => None,
    };
    let mut builder = rayon::ThreadPoolBuilder::new();
    builder = builder.num_threads(pool_threads(threads, scenarios.len()));
    let pool = builder.build().map_err(|e| Error::Invalid {
        field: "threads".into(),
        reason: e.to_string(),
    })?;
    let results: Vec<Result<Vec<(usize, RunResult)>>> = pool.install(|| {
        jobs(scenarios, width)
            .par_iter()
            .map(|job| {
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::Interrupted { t: 0.0 });
                }
                let named = |i: usize| {
                    move |e: Error| match e {
                        Error::Interrupted { .. } => e,
                        other => within(&format!("scenarios[{i}]"), other),
                    }
                };
                let out = match job {
                    Job::One(i) => {
                        let r =
                            run_one(&scenarios[*i], keep, thresholds, cancel).map_err(named(*i))?;
                        vec![(*i, r)]
                    }
                    Job::Lanes(group) => {
                        let refs: Vec<&Scenario> = group.iter().map(|&i| &scenarios[i]).collect();
                        let outcomes = crate::sim::lanes::run_metrics(
                            &refs,
                            kernel,
                            thresholds,
                            STREAM_CHUNK,
                            CHECK_EVERY,
                            cancel,
                        )
                        .map_err(named(group[0]))?;
                        let mut out = Vec::with_capacity(group.len());
                        for (&i, (metrics, outcome)) in group.iter().zip(outcomes) {
                            out.push((i, metrics_only(metrics, outcome).map_err(named(i))?));
                        }
                        out
                    }
                };
                done.fetch_add(out.len(), Ordering::Relaxed);
                Ok(out)
            })
            .collect()
    });
    let mut slots: Vec<Option<RunResult>> = vec![None; scenarios.len()];
    for r in results {
        for (i, run) in r? {
            slots[i] = Some(run);
        }
    }
    slots
        .into_iter()
        .map(|r| {
            r.ok_or_else(|| Error::Invalid {
                field: "scenarios".into(),
                reason: "a run produced no result".into(),
            })
        })
        .collect()
}

/// The batch's jobs: runs that share a lane key in groups of `width` (in their order), the
/// others alone, and so is a group at most half full (the rest of a key's runs); no lanes
/// without a width.
fn jobs(scenarios: &[Scenario], width: Option<usize>) -> Vec<Job> {
    let Some(width) = width else {
        return (0..scenarios.len()).map(Job::One).collect();
    };
    let keys: Vec<_> = scenarios
        .par_iter()
        .map(crate::sim::lanes::lane_key)
        .collect();
    let mut groups: std::collections::BTreeMap<_, Vec<usize>> = Default::default();
    let mut jobs = Vec::new();
    for (i, key) in keys.into_iter().enumerate() {
        match key {
            Some(k) => groups.entry(k).or_default().push(i),
            None => jobs.push(Job::One(i)),
        }
    }
    for group in groups.into_values() {
        for c in group.chunks(width) {
            // a pass costs the whole width: a group at most half full is cheaper run by run
            if width == 1 || 2 * c.len() > width {
                jobs.push(Job::Lanes(c.to_vec()));
            } else {
                jobs.extend(c.iter().map(|&i| Job::One(i)));
            }
        }
    }
    jobs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shapes of the jobs for `n` runs of one lane key and one run the lanes do not take.
    fn shapes(n: usize, width: Option<usize>) -> Vec<usize> {
        let mut s: Vec<Scenario> = (0..n).map(|_| Scenario::paper()).collect();
        let mut noisy = Scenario::paper();
        noisy.robot.sensor.q_std = [0.01, 0.0, 0.0];
        s.push(noisy);
        jobs(&s, width)
            .iter()
            .map(|j| match j {
                Job::One(_) => 0,
                Job::Lanes(g) => g.len(),
            })
            .collect()
    }

    #[test]
    fn groups_fill_the_lanes_and_small_leftovers_run_one_by_one() {
        // 0 marks a run alone
        assert_eq!(shapes(7, Some(4)), [0, 4, 3]);
        assert_eq!(shapes(6, Some(4)), [0, 4, 0, 0]);
        assert_eq!(shapes(9, Some(8)), [0, 8, 0]);
        assert_eq!(shapes(2, Some(1)), [0, 1, 1]);
        assert_eq!(shapes(3, None), [0, 0, 0, 0]);
    }
}

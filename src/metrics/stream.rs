//! The metrics of a run computed record by record, so a run can be summarised without holding
//! its log: [`MetricsStream`] gives the same numbers as [`Metrics::from_log`] and
//! [`crate::Traction::from_log`] on the whole log, bit for bit (the same operations in the same
//! order).

use crate::error::Result;
use crate::metrics::{largest_abs, torque_step, wrap_angle, ErrorIntegrals, Metrics};
use crate::plant::traction::{Traction, WheelTraction, GRAVITY};
use crate::sim::log::Log;

/// Trapezoidal integrals of one error signal, fed one record at a time.
#[derive(Debug, Clone, Copy)]
struct Integrals {
    iae: f64,
    ise: f64,
    itae: f64,
    max: f64,
    first: Option<(f64, f64)>,
    last: Option<(f64, f64)>,
}

impl Integrals {
    fn new() -> Self {
        Self {
            iae: 0.0,
            ise: 0.0,
            itae: 0.0,
            max: 0.0,
            first: None,
            last: None,
        }
    }

    fn push(&mut self, t: f64, e: f64) {
        let b = e.abs();
        if let Some((tp, a)) = self.last {
            let h = t - tp;
            self.iae += 0.5 * h * (a + b);
            self.ise += 0.5 * h * (a * a + b * b);
            self.itae += 0.5 * h * (tp * a + t * b);
        } else {
            self.first = Some((t, b));
        }
        self.max = self.max.max(b);
        self.last = Some((t, b));
    }

    fn finish(&self) -> ErrorIntegrals {
        let (t0, e0) = self.first.unwrap_or((0.0, 0.0));
        let (t1, e1) = self.last.unwrap_or((0.0, 0.0));
        let duration = t1 - t0;
        ErrorIntegrals {
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            rms: if duration > 0.0 {
                (self.ise / duration).sqrt()
            } else {
                e0
            },
            last: e1,
            max: self.max,
        }
    }
}

/// One record of a run, as [`MetricsStream`] reads it: the time, the configuration (x, y,
/// heading first) and its reference, the velocities, the commanded and the applied torque, the
/// largest activation and the largest |weight| ([`largest_abs`] of the weights).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Record<'a> {
    pub t: f64,
    pub q: &'a [f64],
    pub q_ref: &'a [f64],
    pub v: [f64; 2],
    pub tau: [f64; 2],
    pub applied: [f64; 2],
    pub psi_max: f64,
    pub max_abs_weight: f64,
}

/// The metrics of a run whose records arrive in order, from `t0` to `t_end`.
#[derive(Debug, Clone)]
pub struct MetricsStream {
    thresholds: Vec<f64>,
    /// per threshold: the time of the record after the last one above it, and whether the
    /// latest record is above
    settling: Vec<(Option<f64>, bool)>,
    tail_start: f64,
    position: Integrals,
    heading: Integrals,
    tail: Integrals,
    tail_heading: Integrals,
    energy: f64,
    variation: f64,
    tail_variation: f64,
    /// the latest step of the torque and whether it counts for the tail: added when the next
    /// record arrives (the step into the final record is left out, as in `Metrics`)
    pending: Option<(f64, bool)>,
    previous_applied: Option<(f64, [f64; 2])>,
    peak_torque: f64,
    max_activation: f64,
    max_abs_weight: f64,
    mass: f64,
    wheel_radius: f64,
    /// whether the friction each wheel needs is computed (the unicycle's wheels)
    traction: bool,
    wheels: [WheelTraction; 2],
    count: usize,
}

impl MetricsStream {
    /// A stream for a run from `t0` to `t_end` (the last third, the tail, starts at
    /// t0 + 2/3 (t_end - t0)), with settling `thresholds`, of a robot of `mass` and
    /// `wheel_radius` (for the friction it needs).
    pub fn new(thresholds: &[f64], t0: f64, t_end: f64, mass: f64, wheel_radius: f64) -> Self {
        Self {
            thresholds: thresholds.to_vec(),
            settling: vec![(None, false); thresholds.len()],
            tail_start: t0 + 2.0 / 3.0 * (t_end - t0),
            position: Integrals::new(),
            heading: Integrals::new(),
            tail: Integrals::new(),
            tail_heading: Integrals::new(),
            energy: 0.0,
            variation: 0.0,
            tail_variation: 0.0,
            pending: None,
            previous_applied: None,
            peak_torque: 0.0,
            max_activation: 0.0,
            max_abs_weight: 0.0,
            mass,
            wheel_radius,
            traction: true,
            wheels: [WheelTraction::default(); 2],
            count: 0,
        }
    }

    /// A stream for a robot whose wheels' traction is not modelled (the car): its metrics have
    /// no `traction`.
    pub fn without_traction(thresholds: &[f64], t0: f64, t_end: f64) -> Self {
        Self {
            traction: false,
            ..Self::new(thresholds, t0, t_end, f64::NAN, f64::NAN)
        }
    }

    /// Feed records `range` of `log` (of any robot whose configuration starts with x, y,
    /// heading).
    pub fn feed(&mut self, log: &Log, range: std::ops::Range<usize>) {
        let (nw, d) = (log.n_weights(), log.dim());
        for k in range {
            self.push(&Record {
                t: log.t[k],
                q: &log.q[d * k..d * k + 3],
                q_ref: &log.q_ref[d * k..d * k + 3],
                v: [log.v[2 * k], log.v[2 * k + 1]],
                tau: [log.tau[2 * k], log.tau[2 * k + 1]],
                applied: [log.tau_applied[2 * k], log.tau_applied[2 * k + 1]],
                psi_max: log.psi_max[k],
                max_abs_weight: largest_abs(&log.weights[nw * k..nw * (k + 1)]),
            });
        }
    }

    /// Feed one record (the next in time).
    pub(crate) fn push(&mut self, r: &Record<'_>) {
        let t = r.t;
        let normal = self.mass * GRAVITY / 2.0;
        let ex = r.q[0] - r.q_ref[0];
        let ey = r.q[1] - r.q_ref[1];
        let eth = wrap_angle(r.q[2] - r.q_ref[2]);
        let p = (ex * ex + ey * ey).sqrt();
        let norm = (p * p + eth * eth).sqrt();
        self.position.push(t, p);
        self.heading.push(t, eth);
        let in_tail = t >= self.tail_start;
        // a step of the torque counts for the tail when both its records are in it
        let tail_step = in_tail && self.tail.first.is_some();
        if in_tail {
            self.tail.push(t, p);
            self.tail_heading.push(t, eth);
        }
        for (i, &th) in self.thresholds.iter().enumerate() {
            let above = norm.is_nan() || norm >= th;
            let (settle, was_above) = &mut self.settling[i];
            if !above && (*was_above || self.count == 0) {
                *settle = Some(t);
            }
            *was_above = above;
        }
        let applied = r.applied;
        if let Some((tp, a)) = self.previous_applied {
            self.energy += (t - tp) * (a[0].powi(2) + a[1].powi(2));
            if let Some((step, tail)) = self.pending {
                self.variation += step;
                if tail {
                    self.tail_variation += step;
                }
            }
            self.pending = Some((torque_step(&a, &applied), tail_step));
        }
        self.previous_applied = Some((t, applied));
        for x in r.tau {
            self.peak_torque = self.peak_torque.max(x.abs());
        }
        if r.psi_max > self.max_activation {
            self.max_activation = r.psi_max;
        }
        // the largest of the record's then of every record's: the same number as the largest
        // over every weight of every record taken one at a time
        if r.max_abs_weight > self.max_abs_weight {
            self.max_abs_weight = r.max_abs_weight;
        }
        self.count += 1;
        if !self.traction {
            return;
        }
        let lateral = self.mass * r.v[0] * r.v[1] / 2.0;
        for (i, w) in self.wheels.iter_mut().enumerate() {
            let x = applied[i] / self.wheel_radius;
            // hypot(x, y) <= |x| + |y|: well below the peak, the peak cannot move, and the
            // record's costliest step is skipped (the result is the same)
            if (x.abs() + lateral.abs()) * (1.0 + 1e-12) / normal < w.peak {
                continue;
            }
            let mu = x.hypot(lateral) / normal;
            if mu.is_nan() && !w.peak.is_nan() {
                *w = WheelTraction {
                    peak: f64::NAN,
                    time: t,
                };
            } else if mu > w.peak {
                *w = WheelTraction { peak: mu, time: t };
            }
        }
    }

    /// Records fed so far.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether nothing was fed.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The metrics of what was fed (as [`Metrics::from_log`] with the traction set).
    ///
    /// # Errors
    ///
    /// [`crate::Error::Invalid`] when nothing was fed.
    pub fn finish(&self) -> Result<Metrics> {
        if self.count == 0 {
            return Err(crate::Error::Invalid {
                field: "trajectory".into(),
                reason: "is empty".into(),
            });
        }
        let t0 = self.position.first.map_or(0.0, |f| f.0);
        let t1 = self.position.last.map_or(0.0, |l| l.0);
        // no record in the last third: the last record alone, as from_log takes it
        let last_only = |whole: &Integrals, tail: &Integrals| {
            if tail.first.is_some() {
                tail.finish()
            } else {
                let mut last = Integrals::new();
                if let Some((t, e)) = whole.last {
                    last.push(t, e);
                }
                last.finish()
            }
        };
        let tail = last_only(&self.position, &self.tail);
        let tail_heading = last_only(&self.heading, &self.tail_heading);
        Ok(Metrics {
            duration: t1 - t0,
            position: self.position.finish(),
            heading: self.heading.finish(),
            settling: self
                .thresholds
                .iter()
                .zip(&self.settling)
                .map(|(&th, &(settle, above))| (th, if above { None } else { settle }))
                .collect(),
            peak_torque: self.peak_torque,
            control_energy: self.energy,
            max_activation: self.max_activation,
            max_abs_weight: self.max_abs_weight,
            tail,
            tail_heading,
            torque_variation: self.variation,
            tail_torque_variation: self.tail_variation,
            traction: self.traction.then_some(Traction {
                wheels: self.wheels,
            }),
        })
    }
}

//! Numbers that summarise a run: integral error measures, settling times, peak torque and
//! control energy, computed from a log's columns.

pub mod stream;

use crate::error::{Error, Result};

/// Integral measures of one error signal e(t) >= 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorIntegrals {
    /// integral of |e| dt
    pub iae: f64,
    /// integral of e^2 dt
    pub ise: f64,
    /// integral of t |e| dt
    pub itae: f64,
    /// sqrt(ISE / duration)
    pub rms: f64,
    /// e at the last record
    pub last: f64,
    /// max of e over the records
    pub max: f64,
}

impl ErrorIntegrals {
    /// Every measure NaN: a signal that was not recorded.
    pub fn unknown() -> Self {
        Self {
            iae: f64::NAN,
            ise: f64::NAN,
            itae: f64::NAN,
            rms: f64::NAN,
            last: f64::NAN,
            max: f64::NAN,
        }
    }
}

/// Summary of a run. Position error is sqrt((x - x_d)^2 + (y - y_d)^2); heading error is
/// theta - theta_d wrapped to (-pi, pi] (a full turn is no error); the tracking norm is
/// sqrt(position^2 + heading^2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metrics {
    /// duration covered by the records \[s\]
    pub duration: f64,
    /// position error measures \[m\]
    pub position: ErrorIntegrals,
    /// |heading error| measures \[rad\]
    pub heading: ErrorIntegrals,
    /// (threshold, first time after which the tracking norm stays below it; None if it is not
    /// below at the end)
    pub settling: Vec<(f64, Option<f64>)>,
    /// max over records and wheels of |tau| commanded by the law [N m]
    pub peak_torque: f64,
    /// integral of |tau_applied|^2 dt [N^2 m^2 s]
    pub control_energy: f64,
    /// largest RBF activation over the records (0 without a network)
    pub max_activation: f64,
    /// largest |W| entry over the records (0 without a network)
    pub max_abs_weight: f64,
    /// position error measures over the last third of the run (t >= t0 + 2/3 duration):
    /// what is left once the transient is over
    pub tail: ErrorIntegrals,
    /// |heading error| measures over the last third of the run
    pub tail_heading: ErrorIntegrals,
    /// total variation of the applied torque over the records, sum over records and wheels of
    /// |tau_applied(k) - tau_applied(k - 1)| [N m]: how much the torque chatters (it depends
    /// on the record spacing; compare runs logged alike). The final record is left out: its
    /// torque is the law at the final state, every other record's the torque applied over its
    /// step (the RK4 mean of the stages in continuous mode)
    pub torque_variation: f64,
    /// the same over the last third of the run [N m]
    pub tail_torque_variation: f64,
    /// the tyre friction each wheel needs ([`crate::Traction`]); set by runs that know their
    /// robot (scenarios, batches), `None` from columns alone
    pub traction: Option<crate::plant::traction::Traction>,
}

/// theta wrapped to (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a - tau * (a / tau).round();
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

/// |a - b| summed over the two wheels: one record's contribution to the torque's total
/// variation.
#[inline]
pub(crate) fn torque_step(before: &[f64], after: &[f64]) -> f64 {
    (after[0] - before[0]).abs() + (after[1] - before[1]).abs()
}

/// First time from which `err` stays below `threshold` to the end (0 if always below, None if
/// it is not below at the last record).
pub fn settling_time(t: &[f64], err: &[f64], threshold: f64) -> Option<f64> {
    match err.iter().rposition(|&e| e.is_nan() || e >= threshold) {
        None => Some(t.first().copied().unwrap_or(0.0)),
        Some(k) if k + 1 < t.len() => Some(t[k + 1]),
        Some(_) => None,
    }
}

fn integrals(t: &[f64], e: &[f64]) -> ErrorIntegrals {
    let (mut iae, mut ise, mut itae) = (0.0, 0.0, 0.0);
    for k in 1..t.len() {
        let h = t[k] - t[k - 1];
        let (a, b) = (e[k - 1].abs(), e[k].abs());
        iae += 0.5 * h * (a + b);
        ise += 0.5 * h * (a * a + b * b);
        itae += 0.5 * h * (t[k - 1] * a + t[k] * b);
    }
    let duration = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    ErrorIntegrals {
        iae,
        ise,
        itae,
        rms: if duration > 0.0 {
            (ise / duration).sqrt()
        } else {
            e.first().map_or(0.0, |x| x.abs())
        },
        last: e.last().map_or(0.0, |x| x.abs()),
        max: e.iter().fold(0.0, |m, x| m.max(x.abs())),
    }
}

impl Metrics {
    /// From columns: t (N), q and q_ref (N x 3, row-major), tau and tau_applied (N x 2).
    ///
    /// # Errors
    ///
    /// As [`Metrics::compute_dim`].
    pub fn compute(
        t: &[f64],
        q: &[f64],
        q_ref: &[f64],
        tau: &[f64],
        tau_applied: &[f64],
        thresholds: &[f64],
    ) -> Result<Self> {
        Self::compute_dim(3, t, q, q_ref, tau, tau_applied, thresholds)
    }

    /// [`Metrics::compute`] for a configuration of `dim` coordinates that starts with x, y,
    /// heading (N x `dim` q and q_ref; the car's has 4).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] for an empty trajectory, [`Error::Length`] naming the column of the
    /// wrong length, a threshold that is not > 0.
    pub fn compute_dim(
        dim: usize,
        t: &[f64],
        q: &[f64],
        q_ref: &[f64],
        tau: &[f64],
        tau_applied: &[f64],
        thresholds: &[f64],
    ) -> Result<Self> {
        let n = t.len();
        if n == 0 {
            return Err(Error::Invalid {
                field: "trajectory".into(),
                reason: "is empty".into(),
            });
        }
        crate::validate::length("q", q.len(), dim * n)?;
        crate::validate::length("q_ref", q_ref.len(), dim * n)?;
        crate::validate::length("tau", tau.len(), 2 * n)?;
        crate::validate::length("tau_applied", tau_applied.len(), 2 * n)?;
        for (i, th) in thresholds.iter().enumerate() {
            crate::validate::positive(&format!("thresholds[{i}]"), *th)?;
        }
        let mut pos = Vec::with_capacity(n);
        let mut head = Vec::with_capacity(n);
        let mut norm = Vec::with_capacity(n);
        for k in 0..n {
            let ex = q[dim * k] - q_ref[dim * k];
            let ey = q[dim * k + 1] - q_ref[dim * k + 1];
            let eth = wrap_angle(q[dim * k + 2] - q_ref[dim * k + 2]);
            let p = (ex * ex + ey * ey).sqrt();
            pos.push(p);
            head.push(eth);
            norm.push((p * p + eth * eth).sqrt());
        }
        let mut energy = 0.0;
        for k in 0..n - 1 {
            let h = t[k + 1] - t[k];
            energy += h * (tau_applied[2 * k].powi(2) + tau_applied[2 * k + 1].powi(2));
        }
        let tail_start = t[0] + 2.0 / 3.0 * (t[n - 1] - t[0]);
        let k0 = t.partition_point(|&x| x < tail_start).min(n - 1);
        // every record's torque but the final one is the torque applied over its step; the
        // final one is the law at the final state, so the step into it is left out
        let variation = |from: usize| {
            (from + 1..n.saturating_sub(1)).fold(0.0, |acc, k| {
                acc + torque_step(
                    &tau_applied[2 * k - 2..2 * k],
                    &tau_applied[2 * k..2 * k + 2],
                )
            })
        };
        Ok(Self {
            duration: t[n - 1] - t[0],
            position: integrals(t, &pos),
            heading: integrals(t, &head),
            settling: thresholds
                .iter()
                .map(|&th| (th, settling_time(t, &norm, th)))
                .collect(),
            peak_torque: tau.iter().fold(0.0, |m, x| m.max(x.abs())),
            control_energy: energy,
            max_activation: 0.0,
            max_abs_weight: 0.0,
            tail: integrals(&t[k0..], &pos[k0..]),
            tail_heading: integrals(&t[k0..], &head[k0..]),
            torque_variation: variation(0),
            tail_torque_variation: variation(k0),
            traction: None,
        })
    }

    /// The metrics of a run that recorded nothing (it failed in its first step): every number
    /// NaN, no settling time.
    pub fn unknown(thresholds: &[f64]) -> Self {
        let nan = ErrorIntegrals::unknown();
        Self {
            duration: 0.0,
            position: nan,
            heading: nan,
            settling: thresholds.iter().map(|&th| (th, None)).collect(),
            peak_torque: f64::NAN,
            control_energy: f64::NAN,
            max_activation: f64::NAN,
            max_abs_weight: f64::NAN,
            tail: nan,
            tail_heading: nan,
            torque_variation: f64::NAN,
            tail_torque_variation: f64::NAN,
            traction: None,
        }
    }

    /// The metrics of a run that diverged: the last third of a run that did not reach its end
    /// is unknown (NaN), not the last third of what it recorded.
    pub fn without_tail(mut self) -> Self {
        self.tail = ErrorIntegrals::unknown();
        self.tail_heading = ErrorIntegrals::unknown();
        self.tail_torque_variation = f64::NAN;
        self
    }

    /// From a log.
    pub fn from_log(log: &crate::sim::log::Log, thresholds: &[f64]) -> Result<Self> {
        let mut m = Self::compute_dim(
            log.dim(),
            &log.t,
            &log.q,
            &log.q_ref,
            &log.tau,
            &log.tau_applied,
            thresholds,
        )?;
        m.max_activation = log
            .psi_max
            .iter()
            .fold(0.0, |a, &b| if b > a { b } else { a });
        m.max_abs_weight = largest_abs(&log.weights);
        Ok(m)
    }
}

/// The largest |w| of `values`, 0 for none; NaN entries are passed over (a NaN loses every
/// comparison), as every maximum of the metrics takes them.
pub(crate) fn largest_abs(values: &[f64]) -> f64 {
    values
        .iter()
        .fold(0.0, |a, &b| if b.abs() > a { b.abs() } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrals_of_known_signals() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let n = t.len();
        // position error e(t) = t along x, heading 0
        let mut q = vec![0.0; 3 * n];
        for k in 0..n {
            q[3 * k] = t[k];
        }
        let zeros3 = vec![0.0; 3 * n];
        let tau = vec![1.0; 2 * n];
        let m = Metrics::compute(&t, &q, &zeros3, &tau, &tau, &[0.5]).unwrap();
        assert!((m.position.iae - 0.5).abs() < 1e-9);
        assert!((m.position.ise - 1.0 / 3.0).abs() < 1e-6);
        assert!((m.position.itae - 1.0 / 3.0).abs() < 1e-6);
        assert!((m.position.rms - (1.0f64 / 3.0).sqrt()).abs() < 1e-6);
        assert_eq!(m.settling, vec![(0.5, None)]);
        assert!((m.control_energy - 2.0).abs() < 1e-9);
        assert_eq!(m.peak_torque, 1.0);
        assert!((wrap_angle(2.0 * std::f64::consts::TAU + 0.1) - 0.1).abs() < 1e-12);
        assert_eq!(wrap_angle(-std::f64::consts::PI), std::f64::consts::PI);
        assert_eq!(
            settling_time(&[0.0, 1.0, 2.0], &[1.0, 0.1, 0.01], 0.5),
            Some(1.0)
        );
        assert_eq!(settling_time(&[0.0, 1.0], &[0.1, 0.1], 0.5), Some(0.0));
        assert!(Metrics::compute(&[], &[], &[], &[], &[], &[]).is_err());
    }

    #[test]
    fn torque_variation_and_the_tail_heading() {
        // 31 records over 3 s; wheel 1 alternates +-1 (chatters), wheel 2 ramps by 0.1
        let n = 31;
        let t: Vec<f64> = (0..n).map(|k| 0.1 * k as f64).collect();
        let mut tau = vec![0.0; 2 * n];
        let mut q = vec![0.0; 3 * n];
        for k in 0..n {
            tau[2 * k] = if k % 2 == 0 { 1.0 } else { -1.0 };
            tau[2 * k + 1] = 0.1 * k as f64;
            q[3 * k + 2] = if t[k] >= 2.0 { 0.5 } else { 3.0 }; // heading error
        }
        let zeros3 = vec![0.0; 3 * n];
        let m = Metrics::compute(&t, &q, &zeros3, &tau, &tau, &[]).unwrap();
        // 29 steps of 2 + 0.1 (the step into the final record is left out)
        assert!(
            (m.torque_variation - 29.0 * 2.1).abs() < 1e-9,
            "{}",
            m.torque_variation
        );
        // the last third starts at t = 2 (record 20): 9 steps within it
        assert!((m.tail_torque_variation - 9.0 * 2.1).abs() < 1e-9);
        assert_eq!(m.tail_heading.max, 0.5);
        assert!((m.tail_heading.rms - 0.5).abs() < 1e-12);
        assert_eq!(m.heading.max, 3.0);
    }
}

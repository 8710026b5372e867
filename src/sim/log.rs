//! A preallocated trajectory log: one flat, row-major column per signal, so it can be handed to
//! numpy (or any consumer) without an element-wise copy.

use nalgebra::{Vector2, Vector3};

use crate::control::tracker::Evaluation;
use crate::error::{Error, Result};
use crate::sim::pool;

/// Recorded trajectory. Column `k` of a field with width `w` lives in `field[k * w..(k + 1) * w]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Log {
    n_weights: usize,
    /// Time \[s\], one per record.
    pub t: Vec<f64>,
    /// q = [x, y, theta], 3 per record.
    pub q: Vec<f64>,
    /// q_d, 3 per record.
    pub q_ref: Vec<f64>,
    /// v = [v1, v2], 2 per record.
    pub v: Vec<f64>,
    /// Chained inputs u = T2^-1 v, 2 per record.
    pub u: Vec<f64>,
    /// Planner output u*, 2 per record.
    pub u_star: Vec<f64>,
    /// Torques tau of (22) at the recorded state, 2 per record.
    pub tau: Vec<f64>,
    /// Torque the wheels applied over the step that starts at the record: the integrator's
    /// stage-weighted mean of the plant's applied torque (after its torque limit, if any). For
    /// Euler, and at the final record (no step follows it), it is the torque applied at the
    /// record's state: `tau` clipped to the limit. 2 per record.
    pub tau_applied: Vec<f64>,
    /// Weights W (l x m row-major), `n_weights` per record.
    pub weights: Vec<f64>,
    /// Largest RBF activation at the record, 1 per record.
    pub psi_max: Vec<f64>,
}

impl Log {
    /// Bytes a log of `records` records of `n_weights` weights holds.
    pub fn bytes_for(records: u64, n_weights: usize) -> f64 {
        records as f64 * (16 + n_weights) as f64 * 8.0
    }

    /// A log for a run of `records` records, refused (naming `log_every`) when it would take
    /// more than the memory budget ([`crate::sim::memory`]) or the allocator refuses it.
    pub(crate) fn for_run(records: u64, n_weights: usize) -> Result<Self> {
        crate::sim::memory::check(
            "log_every",
            Self::bytes_for(records, n_weights),
            &format!("the log of {records} records"),
        )?;
        Self::try_with_capacity(records as usize, n_weights)
    }

    /// [`Log::with_capacity`], with an error instead of an abort when memory runs out.
    ///
    /// # Errors
    ///
    /// [`Error::Memory`] naming `log_every`.
    pub fn try_with_capacity(records: usize, n_weights: usize) -> Result<Self> {
        let col = |width: usize| pool::try_take(width.saturating_mul(records));
        Ok(Self {
            n_weights,
            t: col(1)?,
            q: col(3)?,
            q_ref: col(3)?,
            v: col(2)?,
            u: col(2)?,
            u_star: col(2)?,
            tau: col(2)?,
            tau_applied: col(2)?,
            weights: col(n_weights)?,
            psi_max: col(1)?,
        })
    }

    /// An empty log with room for `records` records of `n_weights` weights each. Large
    /// columns come from [`crate::sim::pool`] and go back to it when the log is dropped.
    pub fn with_capacity(records: usize, n_weights: usize) -> Self {
        let col = |width: usize| pool::take(width.saturating_mul(records));
        Self {
            n_weights,
            t: col(1),
            q: col(3),
            q_ref: col(3),
            v: col(2),
            u: col(2),
            u_star: col(2),
            tau: col(2),
            tau_applied: col(2),
            weights: col(n_weights),
            psi_max: col(1),
        }
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Weights per record.
    pub fn n_weights(&self) -> usize {
        self.n_weights
    }

    /// Records that fit without reallocating.
    pub fn capacity(&self) -> usize {
        let w = self.n_weights;
        [
            self.t.capacity(),
            self.q.capacity() / 3,
            self.q_ref.capacity() / 3,
            self.v.capacity() / 2,
            self.u.capacity() / 2,
            self.u_star.capacity() / 2,
            self.tau.capacity() / 2,
            self.tau_applied.capacity() / 2,
            self.weights.capacity().checked_div(w).unwrap_or(usize::MAX),
            self.psi_max.capacity(),
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    }

    /// Empty the log (keeping its capacity) and set the weight count.
    pub fn clear(&mut self, n_weights: usize) {
        self.n_weights = n_weights;
        for column in self.columns_mut() {
            column.clear();
        }
    }

    /// Every column, in field order: t, q, q_ref, v, u, u_star, tau, tau_applied, weights,
    /// psi_max.
    pub(crate) fn columns_mut(&mut self) -> [&mut Vec<f64>; 10] {
        [
            &mut self.t,
            &mut self.q,
            &mut self.q_ref,
            &mut self.v,
            &mut self.u,
            &mut self.u_star,
            &mut self.tau,
            &mut self.tau_applied,
            &mut self.weights,
            &mut self.psi_max,
        ]
    }

    /// Make room for `additional` more records (allocates only if the capacity is short).
    pub fn reserve(&mut self, additional: usize) {
        let w = self.n_weights;
        self.t.reserve(additional);
        self.q.reserve(3 * additional);
        self.q_ref.reserve(3 * additional);
        self.v.reserve(2 * additional);
        self.u.reserve(2 * additional);
        self.u_star.reserve(2 * additional);
        self.tau.reserve(2 * additional);
        self.tau_applied.reserve(2 * additional);
        self.weights.reserve(w * additional);
        self.psi_max.reserve(additional);
    }

    /// Append one record: time, joint state y = [q, v, W], the reference q_d(t), the
    /// evaluation at (t, y) and the torque applied over the following step. `y` must hold at
    /// least 5 + `n_weights` numbers.
    pub fn push(
        &mut self,
        t: f64,
        y: &[f64],
        q_ref: &Vector3<f64>,
        e: &Evaluation,
        applied: &Vector2<f64>,
    ) -> Result<()> {
        if y.len() < 5 + self.n_weights {
            return Err(Error::Length {
                field: "state".into(),
                expected: 5 + self.n_weights,
                got: y.len(),
            });
        }
        self.t.push(t);
        self.q.extend_from_slice(&y[..3]);
        self.v.extend_from_slice(&y[3..5]);
        self.weights.extend_from_slice(&y[5..5 + self.n_weights]);
        self.q_ref.extend_from_slice(q_ref.as_slice());
        self.u.extend_from_slice(e.signals.u.as_slice());
        self.u_star
            .extend_from_slice(e.signals.plan.u_star.as_slice());
        self.tau.extend_from_slice(e.output.tau.as_slice());
        self.tau_applied.extend_from_slice(applied.as_slice());
        self.psi_max.push(e.output.psi_max);
        Ok(())
    }
}

impl Drop for Log {
    fn drop(&mut self) {
        for column in self.columns_mut() {
            pool::give(std::mem::take(column));
        }
    }
}

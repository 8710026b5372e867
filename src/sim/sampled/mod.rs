//! Sampled-data control: the controller as it runs on a real robot, and a simulator that holds
//! its torque between ticks.
//!
//! The continuous mode ([`crate::Simulator`]) integrates [q, v, W] jointly and evaluates the
//! control law in every integration stage, as the paper's continuous-time closed loop does. A
//! robot cannot do that: it reads its sensors once per control period T, computes one torque
//! and holds it until the next tick (a zero-order hold). [`SampledController`] is that loop
//! body, measurement in and torque out, and it calls the very same
//! [`crate::Tracker::evaluate`] as the continuous mode. [`PlantSimulator`] is a plant on its
//! own, stepped under held torques from outside (a user's policy, or the controller), and
//! [`SampledSimulator`] closes the loop: it calls [`SampledController::update`] at every tick
//! and [`PlantSimulator`]'s integration in between, so a user's loop of the two agrees with it
//! bit for bit.
//!
//! As T -> 0 the sampled-data closed loop approaches the continuous one (the difference is
//! O(T): both the hold and the weight update are first order). The period must be short
//! compared with the fastest mode of the loop: near u_e = 0 the gain on u_e is about
//! (k1 + k2 / eps) / lambda_min(M2), which for the paper's robot with a boundary layer
//! eps = 0.05 is about 2.4e3 1/s, so u_e settles only for T below about 8e-4 s and
//! limit-cycles (with q still tracking) above. With sgn as written u_e always chatters, in a
//! band that grows with T.

mod controller;
mod heading;
mod plant;

pub use controller::{SampledController, Update};
pub use heading::HeadingLift;
pub use plant::PlantSimulator;

use crate::control::AdaptiveController;
use crate::error::{Error, Result};
use crate::planner::KinematicPlanner;
use crate::plant::{Plant, PlantState};
use crate::reference::ChainedReference;
use crate::sim::continuous::{
    divergence, divides, grid_time, out_of_bounds, records_for, steps_between, within_horizon,
    Simulator,
};
use crate::sim::integrate::Method;
use crate::sim::log::Log;
use crate::validate;

/// A plant controlled by a [`SampledController`] through a zero-order hold.
///
/// At every tick t_k = t0 + k T it measures the plant ([`Plant::measure`]), calls
/// [`SampledController::update`] (which first advances the weights over the time since the
/// previous tick), holds the command (after the plant's torque limit) and integrates only the
/// plant state [q, v] from t_k to t_k + T with `substeps` steps of size T / `substeps` of the
/// chosen [`Method`] ([`PlantSimulator`]).
///
/// After construction, [`SampledSimulator::step`] and [`SampledSimulator::run_into`] (with a
/// log from [`SampledSimulator::new_log`]) never allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledSimulator<P, R, K, C, const N: usize = 3> {
    plant: PlantSimulator<P, N>,
    controller: SampledController<R, K, C, N>,
    period: f64,
    substeps: usize,
    /// [q, v, W] at the current tick (log record, divergence report)
    joint: Vec<f64>,
}

impl<
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
        const N: usize,
    > SampledSimulator<P, R, K, C, N>
{
    /// Compose a sampled-data simulator starting at `t0` from the plant state `initial`, with
    /// the controller as it is (weights, last update). The controller runs every `period` \[s\];
    /// `substeps` >= 1 plant integration steps per period.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] or [`Error::NonPositive`] naming `control_period`, `q0`, `v0` or
    /// `t0`; [`Error::Invalid`] naming `substeps` when it is 0.
    pub fn new(
        plant: P,
        controller: SampledController<R, K, C, N>,
        initial: PlantState<N>,
        t0: f64,
        method: Method,
        period: f64,
        substeps: usize,
    ) -> Result<Self> {
        validate::positive("control_period", period)?;
        if substeps == 0 {
            return Err(Error::Invalid {
                field: "substeps".into(),
                reason: "must be >= 1, got 0".into(),
            });
        }
        let joint = vec![0.0; PlantState::<N>::DIM + controller.weight_len()];
        Ok(Self {
            plant: PlantSimulator::new(plant, initial, t0, method)?,
            controller,
            period,
            substeps,
            joint,
        })
    }

    /// The same plant, tracker, method, state, weights and time as the continuous simulator
    /// `sim`, run sampled with control period `period` and `substeps` plant steps per period.
    /// [`SampledSimulator::reset`] returns to `sim`'s current state and time, but to the
    /// controller's initial weights.
    ///
    /// # Errors
    ///
    /// As [`SampledSimulator::new`].
    pub fn from_simulator(
        sim: &Simulator<P, R, K, C, N>,
        period: f64,
        substeps: usize,
    ) -> Result<Self>
    where
        P: Clone,
        R: Clone,
        K: Clone,
        C: Clone,
    {
        let mut controller = SampledController::new(sim.system().tracker.clone())?;
        controller.set_weights(sim.weights())?;
        Self::new(
            sim.system().plant.clone(),
            controller,
            sim.state(),
            sim.time(),
            sim.method(),
            period,
            substeps,
        )
    }

    /// Set the bound on |state entries| beyond which a tick reports [`Error::Divergence`].
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `divergence_bound`.
    pub fn set_divergence_bound(&mut self, bound: f64) -> Result<()> {
        self.plant.set_divergence_bound(bound)
    }

    /// Set the tolerances of the plant's adaptive integrator ([`Method::Rk45`]).
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `rtol` or `atol`.
    pub fn set_tolerance(&mut self, tolerance: crate::sim::integrate::Tolerance) -> Result<()> {
        self.plant.set_tolerance(tolerance)
    }

    /// The divergence bound.
    pub fn divergence_bound(&self) -> f64 {
        self.plant.bound
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// Current plant state q, v.
    pub fn state(&self) -> PlantState<N> {
        self.plant.state()
    }

    /// Current weights W: those of the last tick (the next tick advances them first).
    pub fn weights(&self) -> &[f64] {
        self.controller.weights()
    }

    /// The torque the wheels held over the last tick: the command after the plant's torque
    /// limit (zeros before the first).
    pub fn held_torque(&self) -> nalgebra::Vector2<f64> {
        self.plant.held_torque()
    }

    /// The control period T \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Plant integration steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The plant integration method.
    pub fn method(&self) -> Method {
        self.plant.method()
    }

    /// The true plant.
    pub fn plant(&self) -> &P {
        self.plant.plant()
    }

    /// The controller, read-only.
    pub fn controller(&self) -> &SampledController<R, K, C, N> {
        &self.controller
    }

    /// The controller (e.g. to overwrite its weights).
    pub fn controller_mut(&mut self) -> &mut SampledController<R, K, C, N> {
        &mut self.controller
    }

    /// Back to the initial plant state and time, the controller's initial weights and a zero
    /// held torque.
    pub fn reset(&mut self) {
        self.plant.reset();
        self.controller.reset();
    }

    fn check_horizon(&self, field: &str, t_end: f64) -> Result<()> {
        within_horizon(field, t_end, self.controller.tracker().reference.horizon())
    }

    /// Write [q, v, W] into the joint scratch.
    #[inline]
    fn save_joint(&mut self) {
        self.plant.state().write_to(&mut self.joint);
        self.joint[PlantState::<N>::DIM..].copy_from_slice(self.controller.weights());
    }

    /// One tick at `t` held for `h`: measure, update the controller, save [q, v, W] into
    /// `joint`, integrate the plant under the held torque, check for divergence (leaving the
    /// plant at its state at `t` and reporting `Divergence` at (t, step) on failure). Returns
    /// the tick's update.
    #[inline]
    fn advance(&mut self, t: f64, h: f64, step: u64) -> Result<Update<N>> {
        // the tick's time, not the previous tick's t + h (which may differ in the last bit)
        self.plant.set_time(t);
        let m = self.plant.measure();
        let u = self.tick(t, &m, step)?;
        self.save_joint();
        if let Some((i, value)) = out_of_bounds(self.controller.weights(), self.plant.bound) {
            return Err(divergence(
                t,
                step,
                PlantState::<N>::DIM + i,
                value,
                self.plant.bound,
                self.joint.clone(),
            ));
        }
        match self.plant.advance_from(t, &u.tau, h, self.substeps) {
            Ok(()) => Ok(u),
            Err(Error::Divergence { t, reason, .. }) => {
                self.plant.set_time(t);
                Err(Error::Divergence {
                    t,
                    step,
                    reason,
                    last_state: self.joint.clone(),
                })
            }
            Err(e) => {
                self.plant.set_time(t);
                Err(e.runtime_failure_as_divergence(t, step, &self.joint))
            }
        }
    }

    /// The controller's update at `t`; a non-finite torque or weight rate is a divergence.
    #[inline]
    fn tick(&mut self, t: f64, m: &crate::plant::Measurement<N>, step: u64) -> Result<Update<N>> {
        match self.controller.update(t, m) {
            Ok(u) => Ok(u),
            Err(Error::NonFinite { field, value }) => {
                self.save_joint();
                Err(Error::Divergence {
                    t,
                    step,
                    reason: format!("the controller's {field} became {value}"),
                    last_state: self.joint.clone(),
                })
            }
            Err(err) => {
                self.save_joint();
                Err(err.runtime_failure_as_divergence(t, step, &self.joint))
            }
        }
    }

    /// One control tick from the current time: measure, compute and hold the torque for one
    /// period. Returns the tick's update.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `t_end` past the reference's horizon; [`Error::Divergence`].
    pub fn step(&mut self) -> Result<Update<N>> {
        let (t, h) = (self.time(), self.period);
        let next = grid_time(t, 1, h);
        self.check_horizon("control_period", next)?;
        let u = self.advance(t, h, 0).map_err(Error::with_sampled_hint)?;
        self.plant.set_time(next);
        Ok(u)
    }

    /// Records that `run_into(t_end, log_every, ..)` writes: one at every tick k with
    /// k % log_every == 0, and the final state.
    fn records(&self, t_end: f64, log_every: u64) -> Result<u64> {
        records_for(steps_between(self.time(), t_end, self.period)?, log_every)
    }

    /// A log with exactly the capacity that `run_into(t_end, log_every_ticks, ..)` needs from
    /// the current time.
    ///
    /// # Errors
    ///
    /// As [`SampledSimulator::run_into`] for its arguments.
    pub fn new_log(&self, t_end: f64, log_every_ticks: u64) -> Result<Log> {
        Log::for_run(
            self.records(t_end, log_every_ticks)?,
            N,
            self.controller.weight_len(),
        )
    }

    /// Run from the current time to `t_end` in ticks of one control period (the last tick is
    /// shortened when the period does not divide the span), recording into `log` (cleared
    /// first) at every `log_every_ticks`-th tick - the state [q, v, W] at the tick, q_d, the
    /// tick's evaluation and the held torque - and the final state with an update at `t_end`
    /// (the weights advanced to `t_end`, the law evaluated there; its applied torque is that
    /// law's torque after the limit). A later run from `t_end` repeats that update, which
    /// changes nothing, so split runs agree with one run. Allocation-free when `log` has the
    /// capacity (see [`SampledSimulator::new_log`]).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `t_end` (before the current time, past the reference's
    /// horizon) or `log_every`; [`Error::Divergence`]; [`Error::Interrupted`] when
    /// `interrupt` (polled every `check_every` ticks) returns true.
    pub fn run_into(&mut self, t_end: f64, log_every_ticks: u64, log: &mut Log) -> Result<()> {
        self.run_into_with(t_end, log_every_ticks, log, u64::MAX, || false)
    }

    /// As [`SampledSimulator::run_into`], polling `interrupt` every `check_every` ticks.
    ///
    /// # Errors
    ///
    /// As [`SampledSimulator::run_into`].
    pub fn run_into_with(
        &mut self,
        t_end: f64,
        log_every_ticks: u64,
        log: &mut Log,
        check_every: u64,
        interrupt: impl FnMut() -> bool,
    ) -> Result<()> {
        self.run_unhinted(t_end, log_every_ticks, log, check_every, interrupt)
            .map_err(Error::with_sampled_hint)
    }

    fn run_unhinted(
        &mut self,
        t_end: f64,
        log_every_ticks: u64,
        log: &mut Log,
        check_every: u64,
        mut interrupt: impl FnMut() -> bool,
    ) -> Result<()> {
        let records = self.records(t_end, log_every_ticks)?;
        let period = self.period;
        let t_start = self.time();
        let n = steps_between(t_start, t_end, period)?;
        let whole = divides(t_start, t_end, period, n);
        self.check_horizon("t_end", t_end)?;
        log.clear(self.controller.weight_len());
        if log.capacity() < records as usize {
            log.reserve(records as usize);
        }
        let check_every = check_every.max(1);
        for k in 0..n {
            let t = grid_time(t_start, k, period);
            if k > 0 && k % check_every == 0 && interrupt() {
                self.plant.set_time(t);
                return Err(Error::Interrupted { t });
            }
            // the last tick is shortened only when the period does not divide the span (to
            // the tolerance of `steps_between`): a full period otherwise, as a user's loop of
            // the same ticks would hold it
            let h = if k + 1 == n && !whole {
                t_end - t
            } else {
                period
            };
            let held = self.advance(t, h, k)?;
            if k % log_every_ticks == 0 {
                let q_ref = self.controller.tracker().reference.sample(t).q;
                log.push(
                    t,
                    &self.joint,
                    &q_ref,
                    &held.evaluation,
                    &self.plant.held_torque(),
                )?;
            }
        }
        let t = if n > 0 { t_end } else { t_start };
        self.plant.set_time(t);
        let m = self.plant.measure();
        // the final update leaves the chart's memory as it was, so a run continued from t_end
        // repeats it exactly as an uncut run makes it
        let projection = self.controller.tracker().reference.projection();
        let u = self.tick(t, &m, n);
        self.controller
            .tracker()
            .reference
            .set_projection(projection);
        let u = u?;
        self.save_joint();
        let q_ref = self.controller.tracker().reference.sample(t).q;
        let applied = self.plant.applied_torque(&u.tau);
        log.push(t, &self.joint, &q_ref, &u.evaluation, &applied)
    }
}

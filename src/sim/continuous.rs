//! The closed-loop simulator: plant (29) + reference + planner (17)-(18) + controller
//! (22)-(23), integrated jointly over the state [q, v, W] (continuous mode, as in the paper).

use nalgebra::{SVector, Vector2};

use crate::chained::unicycle::HeadingTrig;
use crate::control::tracker::{Evaluation, Tracker};
use crate::control::AdaptiveController;
use crate::error::{Error, Result, Short};
use crate::planner::KinematicPlanner;
use crate::plant::{Plant, PlantState};
use crate::reference::ChainedReference;
use crate::sim::integrate::{Integrator, Method, OdeSystem};
use crate::sim::log::Log;
use crate::validate;

/// The plant and the control pipeline as one ODE over y = [x, y, theta, v1, v2, W...].
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop<P, R, K, C, const N: usize = 3> {
    /// The true system.
    pub plant: P,
    /// Reference, planner and controller.
    pub tracker: Tracker<R, K, C, N>,
    /// The torque applied over the last step: sum_i b_i tau_i over the integrator's stages of
    /// what the plant applied ([`Plant::applied_torque`]: after its torque limit, if any). For
    /// RK4 with sgn switching this differs from the torque at the step's start.
    pub applied_tau: Vector2<f64>,
    /// The full evaluation of the last `first_stage` call (the first stage of a step); the
    /// other stages hand only their torque to the integrator, which saves copying the signals.
    captured: Option<Evaluation<N>>,
}

impl<P, R, K, C, const N: usize> ClosedLoop<P, R, K, C, N> {
    /// Compose a plant and a tracker.
    pub fn new(plant: P, tracker: Tracker<R, K, C, N>) -> Self {
        Self {
            plant,
            tracker,
            applied_tau: Vector2::zeros(),
            captured: None,
        }
    }

    /// The evaluation kept by the last `evaluate` or step (borrowed: the run loop logs it
    /// without copying it).
    fn captured(&self) -> Result<&Evaluation<N>> {
        self.captured.as_ref().ok_or_else(|| Error::Invalid {
            field: "state".into(),
            reason: "the evaluation was not recorded".into(),
        })
    }

    /// A closed loop over other (typically borrowed) parts that carries on from another loop's
    /// by-products (applied torque, kept evaluation; see [`ClosedLoop::carried`]).
    pub(crate) fn resume(
        plant: P,
        tracker: Tracker<R, K, C, N>,
        carried: (Vector2<f64>, Option<Evaluation<N>>),
    ) -> Self {
        Self {
            plant,
            tracker,
            applied_tau: carried.0,
            captured: carried.1,
        }
    }

    /// The by-products a loop carries from step to step.
    pub(crate) fn carried(&self) -> (Vector2<f64>, Option<Evaluation<N>>) {
        (self.applied_tau, self.captured)
    }

    /// Take back what a loop over borrowed parts carried out.
    pub(crate) fn restore(&mut self, carried: (Vector2<f64>, Option<Evaluation<N>>)) {
        (self.applied_tau, self.captured) = carried;
    }
}

impl<
        const N: usize,
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
    > ClosedLoop<P, R, K, C, N>
{
    /// One evaluation of the closed loop at (t, y); with `KEEP`, the evaluation is kept (a
    /// compile-time switch: the other stages carry no such code).
    #[inline(always)]
    fn stage<const KEEP: bool>(
        &mut self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<Vector2<f64>> {
        let x = PlantState::<N>::from_slice(y).ok_or_else(|| Error::Length {
            field: "state".into(),
            expected: PlantState::<N>::DIM,
            got: y.len(),
        })?;
        let trig = HeadingTrig::of(x.q[2]);
        let m = self.plant.measure(t, &x);
        let mtrig = if m.q[2] == x.q[2] {
            trig
        } else {
            HeadingTrig::of(m.q[2])
        };
        let (dx_slot, w_dot) = dy.split_at_mut(PlantState::<N>::DIM);
        let e = self
            .tracker
            .evaluate(t, &m, mtrig, &y[PlantState::<N>::DIM..], w_dot)?;
        let mut dx = x;
        let applied = self.plant.applied_torque(&e.output.tau);
        self.plant.derivative(t, &x, trig, &applied, &mut dx);
        dx.write_to(dx_slot);
        if KEEP {
            self.captured = Some(e);
        }
        Ok(applied)
    }
}

impl<
        const N: usize,
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
    > OdeSystem for ClosedLoop<P, R, K, C, N>
{
    type Output = Vector2<f64>;

    #[inline(always)]
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Vector2<f64>> {
        self.stage::<false>(t, y, dy)
    }

    /// The first stage keeps its whole evaluation when asked to (for the log and `evaluate`).
    #[inline(always)]
    fn first_stage(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Vector2<f64>> {
        self.stage::<true>(t, y, dy)
    }

    #[inline(always)]
    fn on_stage(&mut self, stage: usize, b: f64, tau: &Vector2<f64>) {
        if stage == 0 {
            self.applied_tau = tau * b;
        } else {
            self.applied_tau += tau * b;
        }
    }
}

/// The first entry of `values` that is NaN or beyond `bound` in magnitude, with its index.
/// A branch-free scan first (it vectorises); the culprit is searched only when there is one.
#[inline]
pub(crate) fn out_of_bounds(values: &[f64], bound: f64) -> Option<(usize, f64)> {
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let bad = values.iter().fold(false, |b, v| b | !(v.abs() <= bound));
    if !bad {
        return None;
    }
    values
        .iter()
        .position(|v| v.is_nan() || v.abs() > bound)
        .map(|i| (i, values[i]))
}

/// The [`Error::Divergence`] for entry `index` of the state having become `value`.
pub(crate) fn divergence(
    t: f64,
    step: u64,
    index: usize,
    value: f64,
    bound: f64,
    last_state: Vec<f64>,
) -> Error {
    Error::Divergence {
        t,
        step,
        reason: if value.is_finite() {
            format!("state[{index}] = {value:e} exceeds the bound {bound:e}")
        } else {
            format!("state[{index}] became {value}")
        },
        last_state,
    }
}

/// How far past the horizon a time may be and still be the horizon: the rounding of a sum of
/// steps (k * dt lands an ulp or two beyond a horizon of 1.4 s).
fn past_horizon(t: f64, horizon: f64) -> bool {
    t > horizon && t - horizon > 8.0 * f64::EPSILON * horizon.abs().max(1.0)
}

/// Two numbers as a message shows them: short, unless that would make them look equal.
fn both(a: f64, b: f64) -> (String, String) {
    let (sa, sb) = (Short(a).to_string(), Short(b).to_string());
    if sa == sb && a != b {
        (format!("{a:?}"), format!("{b:?}"))
    } else {
        (sa, sb)
    }
}

/// `t_end` must not be beyond the reference's horizon (within rounding); `field` names the
/// argument that set it.
pub(crate) fn within_horizon(field: &str, t_end: f64, horizon: f64) -> Result<()> {
    if past_horizon(t_end, horizon) {
        let (t, h) = both(t_end, horizon);
        return Err(Error::Invalid {
            field: field.into(),
            reason: format!("{t} is beyond the reference's horizon t = {h}"),
        });
    }
    Ok(())
}

/// `t` inside the reference's time range [0, horizon], a time within rounding past the horizon
/// being the horizon itself (returned); else an error naming `field`, `note` appended.
pub(crate) fn in_time_range(field: &str, t: f64, horizon: f64, note: &str) -> Result<f64> {
    validate::finite(field, t)?;
    if t >= 0.0 && !past_horizon(t, horizon) {
        return Ok(t.min(horizon));
    }
    let (t, h) = both(t, horizon);
    Err(Error::Invalid {
        field: field.into(),
        reason: format!("{t} is outside the reference's time range [0, {h}]{note}"),
    })
}

/// Default bound on |state entries| beyond which a run is declared divergent.
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e8;

/// Number of steps of size `dt` from `t_start` to `t_end`: the nearest integer when `dt` divides
/// the span (to 1e-9 relative), else the ceiling, with a shortened last step.
pub fn steps_between(t_start: f64, t_end: f64, dt: f64) -> Result<u64> {
    validate::finite("t_start", t_start)?;
    validate::positive("dt", dt)?;
    validate::finite("t_end", t_end)?;
    if t_end < t_start {
        return Err(Error::Invalid {
            field: "t_end".into(),
            reason: format!(
                "must be >= the current time {}, got {}",
                Short(t_start),
                Short(t_end)
            ),
        });
    }
    // a span shorter than dt by rounding only (0.0009999999999999992 for 1e-3) is one step
    if t_end > t_start && dt > (t_end - t_start) * (1.0 + 1e-9) {
        return Err(Error::Invalid {
            field: "dt".into(),
            reason: format!(
                "{dt:?} is longer than the run ({} s from t = {} to t_end = {})",
                Short(t_end - t_start),
                Short(t_start),
                Short(t_end)
            ),
        });
    }
    let r = (t_end - t_start) / dt;
    if r > 1e13 {
        return Err(Error::Invalid {
            field: "dt".into(),
            reason: format!(
                "{r:e} steps from t = {} to t_end = {} is too many",
                Short(t_start),
                Short(t_end)
            ),
        });
    }
    let n = if (r - r.round()).abs() <= 1e-9 * r.max(1.0) {
        r.round()
    } else {
        r.ceil()
    };
    Ok(n as u64)
}

/// The time of step `k` of a run that starts at `t_start` with step `dt`, on the global grid
/// j dt when `t_start` lies on it (to 1e-9 of a step): (j0 + k) dt, not t_start + k dt, so a run
/// cut into pieces (or stepped one step at a time) sees exactly the times of one run.
#[inline]
pub fn grid_time(t_start: f64, k: u64, dt: f64) -> f64 {
    let j0 = (t_start / dt).round();
    if (t_start - j0 * dt).abs() <= 1e-9 * dt && j0.abs() < 9.0e15 {
        (j0 + k as f64) * dt
    } else {
        t_start + k as f64 * dt
    }
}

/// Whether `dt` divides the span from `t_start` to `t_end` into `n` steps (to the tolerance of
/// [`steps_between`]): the last step is then a whole `dt`, not the remainder t_end - t.
#[inline]
pub fn divides(t_start: f64, t_end: f64, dt: f64, n: u64) -> bool {
    let span = (t_end - t_start) / dt;
    (span - n as f64).abs() <= 1e-9 * span.max(1.0)
}

/// Number of records a run of `steps` steps writes with `log_every`: one before every step k
/// with k % log_every == 0, and one of the final state (so a run's log always ends at its
/// t_end, whether or not `log_every` divides `steps`).
pub fn records_for(steps: u64, log_every: u64) -> Result<u64> {
    if log_every == 0 {
        return Err(Error::Invalid {
            field: "log_every".into(),
            reason: "must be >= 1, got 0".into(),
        });
    }
    Ok(steps.div_ceil(log_every) + 1)
}

/// The closed-loop simulator.
///
/// After construction, [`Simulator::step`] and [`Simulator::run_into`] (with a log whose
/// capacity suffices, see [`Simulator::new_log`]) never allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulator<P, R, K, C, const N: usize = 3> {
    system: ClosedLoop<P, R, K, C, N>,
    integrator: Integrator,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y0: Vec<f64>,
    t: f64,
    t0: f64,
    bound: f64,
}

impl<
        const N: usize,
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
    > Simulator<P, R, K, C, N>
{
    /// Compose a simulator starting at `t0` from the plant state `initial` with the controller's
    /// initial weights.
    pub fn new(
        plant: P,
        tracker: Tracker<R, K, C, N>,
        initial: PlantState<N>,
        t0: f64,
        method: Method,
    ) -> Result<Self> {
        validate::all_finite("q0", initial.q.as_slice())?;
        validate::all_finite("v0", initial.v.as_slice())?;
        validate::finite("t0", t0)?;
        let nw = tracker.controller.weight_len();
        let mut y0 = vec![0.0; PlantState::<N>::DIM + nw];
        initial.write_to(&mut y0);
        tracker
            .controller
            .initial_weights(&mut y0[PlantState::<N>::DIM..]);
        validate::all_finite("initial_weights", &y0[PlantState::<N>::DIM..])?;
        let integrator = Integrator::new(method, y0.len());
        Ok(Self {
            system: ClosedLoop::new(plant, tracker),
            integrator,
            y: y0.clone(),
            y_prev: y0.clone(),
            y0,
            t: t0,
            t0,
            bound: DEFAULT_DIVERGENCE_BOUND,
        })
    }

    /// Set the bound on |state entries| beyond which a step reports [`Error::Divergence`].
    pub fn set_divergence_bound(&mut self, bound: f64) -> Result<()> {
        self.bound = validate::positive("divergence_bound", bound)?;
        Ok(())
    }

    /// The divergence bound.
    pub fn divergence_bound(&self) -> f64 {
        self.bound
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current plant state q, v.
    pub fn state(&self) -> PlantState<N> {
        PlantState::<N>::from_slice(&self.y)
            .unwrap_or_else(|| PlantState::new(SVector::zeros(), Vector2::zeros()))
    }

    /// Current weights W, l x m row-major.
    pub fn weights(&self) -> &[f64] {
        &self.y[PlantState::<N>::DIM..]
    }

    /// The joint state [q, v, W].
    pub fn joint_state(&self) -> &[f64] {
        &self.y
    }

    /// Number of weights.
    pub fn weight_len(&self) -> usize {
        self.y.len() - PlantState::<N>::DIM
    }

    /// The integration method.
    pub fn method(&self) -> Method {
        self.integrator.method()
    }

    /// The closed loop (plant and tracker), read-only.
    pub fn system(&self) -> &ClosedLoop<P, R, K, C, N> {
        &self.system
    }

    /// Overwrite the plant state, the weights and the time (e.g. to evaluate the control law at a
    /// chosen point). `weights` must have [`Simulator::weight_len`] entries.
    pub fn set_state(&mut self, state: PlantState<N>, weights: &[f64], t: f64) -> Result<()> {
        validate::all_finite("q", state.q.as_slice())?;
        validate::all_finite("v", state.v.as_slice())?;
        validate::length("weights", weights.len(), self.weight_len())?;
        validate::all_finite("weights", weights)?;
        let horizon = self.system.tracker.reference.horizon();
        let t = in_time_range("time", t, horizon, " (runs start at t = 0)")?;
        state.write_to(&mut self.y);
        self.y[PlantState::<N>::DIM..].copy_from_slice(weights);
        self.t = t;
        Ok(())
    }

    /// Back to the initial state, weights and time.
    pub fn reset(&mut self) {
        self.y.copy_from_slice(&self.y0);
        self.t = self.t0;
        self.integrator.reset();
        self.system.tracker.reference.set_projection(None);
    }

    /// Set the tolerances of the adaptive integrator ([`Method::Rk45`]; no effect otherwise).
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `rtol` or `atol`.
    pub fn set_tolerance(&mut self, tolerance: crate::sim::integrate::Tolerance) -> Result<()> {
        self.integrator.set_tolerance(tolerance)
    }

    /// Evaluate the control law at the current state without stepping. A non-finite torque
    /// (from a state far outside where the law is meaningful) is an error naming `tau[i]`.
    pub fn evaluate(&mut self) -> Result<Evaluation<N>> {
        let e = self.evaluation()?;
        validate::all_finite("tau", e.output.tau.as_slice())?;
        Ok(e)
    }

    /// The evaluation at the current state, as it is (a run's final record logs it so). It
    /// leaves the chart's memory as it was, so the next step is the one an uncut run takes.
    fn evaluation(&mut self) -> Result<Evaluation<N>> {
        let projection = self.system.tracker.reference.projection();
        self.system.captured = None;
        let result = self.integrator.evaluate(&mut self.system, self.t, &self.y);
        self.system.tracker.reference.set_projection(projection);
        result?;
        self.system.captured().copied()
    }

    /// The derivative of the joint state at the last evaluation or step start.
    pub fn last_derivative(&self) -> &[f64] {
        self.integrator.last_derivative()
    }

    /// The simulator split into its closed loop and the stepping state around it.
    #[inline(always)]
    fn split(&mut self) -> (&mut ClosedLoop<P, R, K, C, N>, Stepper<'_>) {
        (
            &mut self.system,
            Stepper {
                integrator: &mut self.integrator,
                y: &mut self.y,
                y_prev: &mut self.y_prev,
                t: &mut self.t,
                bound: self.bound,
            },
        )
    }

    fn check_horizon(&self, field: &str, t_end: f64) -> Result<()> {
        within_horizon(field, t_end, self.system.tracker.reference.horizon())
    }

    /// One step of size `dt`; returns the evaluation at the state before the step.
    pub fn step(&mut self, dt: f64) -> Result<Evaluation<N>> {
        let method = self.method();
        self.step_unhinted(dt).map_err(|e| e.with_hint(method))
    }

    fn step_unhinted(&mut self, dt: f64) -> Result<Evaluation<N>> {
        validate::positive("dt", dt)?;
        let t = self.t;
        let next = grid_time(t, 1, dt);
        self.check_horizon("dt", next)?;
        let (system, mut stepper) = self.split();
        if let Err(e) = stepper.advance(system, t, dt) {
            return Err(stepper.failed(e, t, 0));
        }
        let e = *system.captured()?;
        stepper.check_divergence(t, 0)?;
        self.t = next;
        Ok(e)
    }

    /// A log with (at least) the capacity that `run_into(t_end, dt, log_every, ..)` needs from
    /// the current time; its columns may be recycled memory (see [`crate::sim::pool`]).
    pub fn new_log(&self, t_end: f64, dt: f64, log_every: u64) -> Result<Log> {
        let n = steps_between(self.t, t_end, dt)?;
        Log::for_run(records_for(n, log_every)?, N, self.weight_len())
    }

    /// Simulate from the current time to `t_end` with step `dt`, recording the state before
    /// every `log_every`-th step (starting with the initial state) and the final state at
    /// `t_end` into `log`, which is cleared first. Allocation-free when
    /// `log` already has the capacity (see [`Simulator::new_log`]).
    pub fn run_into(&mut self, t_end: f64, dt: f64, log_every: u64, log: &mut Log) -> Result<()> {
        self.run_into_with(t_end, dt, log_every, log, u64::MAX, || false)
    }

    /// As [`Simulator::run_into`], calling `interrupt` every `check_every` steps; when it returns
    /// true the run stops with [`Error::Interrupted`] (the log keeps what was recorded).
    pub fn run_into_with(
        &mut self,
        t_end: f64,
        dt: f64,
        log_every: u64,
        log: &mut Log,
        check_every: u64,
        interrupt: impl FnMut() -> bool,
    ) -> Result<()> {
        self.run_into_via(
            t_end,
            dt,
            log_every,
            log,
            check_every,
            interrupt,
            |system, run| run.over(system),
        )
    }

    /// [`Simulator::run_into_with`] with the stepping loop handed to `steps`, which runs `Run`
    /// over the closed loop or over a view of its parts (see
    /// [`crate::sim::dispatch::run_into_dispatched`]); checks and the final record are shared.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_into_via<I: FnMut() -> bool>(
        &mut self,
        t_end: f64,
        dt: f64,
        log_every: u64,
        log: &mut Log,
        check_every: u64,
        interrupt: I,
        steps: impl FnOnce(&mut ClosedLoop<P, R, K, C, N>, Run<'_, I>) -> Result<()>,
    ) -> Result<()> {
        let method = self.method();
        let body = || -> Result<()> {
            let n = steps_between(self.t, t_end, dt)?;
            let records = records_for(n, log_every)?;
            self.check_horizon("t_end", t_end)?;
            log.clear(self.weight_len());
            if log.capacity() < records as usize {
                log.reserve(records as usize);
            }
            let t_start = self.t;
            let (system, stepper) = self.split();
            let run = Run {
                stepper,
                log,
                t_start,
                t_end,
                dt,
                n,
                log_every,
                check_every: check_every.max(1),
                interrupt,
            };
            steps(system, run)?;
            // the final state, whether or not log_every divides the step count
            self.t = if n == 0 { t_start } else { t_end };
            let e = self.evaluation()?;
            let q_ref = self.system.tracker.reference.sample(self.t).q;
            let applied = self.system.plant.applied_torque(&e.output.tau);
            log.push(self.t, &self.y, &q_ref, &e, &applied)
        };
        body().map_err(|e| e.with_hint(method))
    }
}

/// Everything of a simulator but its closed loop, borrowed: steps any closed loop over the
/// simulator's state, so a run can go over a borrowed, monomorphic view of the loop's parts.
pub(crate) struct Stepper<'a> {
    integrator: &'a mut Integrator,
    y: &'a mut [f64],
    y_prev: &'a mut [f64],
    t: &'a mut f64,
    bound: f64,
}

impl Stepper<'_> {
    /// One integrator step from (t, y); the evaluation at (t, y) is kept in the closed loop.
    #[inline(always)]
    fn advance<
        const N: usize,
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
    >(
        &mut self,
        system: &mut ClosedLoop<P, R, K, C, N>,
        t: f64,
        h: f64,
    ) -> Result<()> {
        self.y_prev.copy_from_slice(self.y);
        system.captured = None;
        self.integrator.step(system, t, self.y, h)?;
        Ok(())
    }

    /// A step that failed: the state as it was at `t`, and a chart exit reported as a
    /// divergence there.
    fn failed(&mut self, e: Error, t: f64, step: u64) -> Error {
        self.y.copy_from_slice(self.y_prev);
        *self.t = t;
        e.runtime_failure_as_divergence(t, step, self.y_prev)
    }

    /// Reject a state with a non-finite entry or one beyond the bound, restoring the last
    /// finite state (taken at time `t`, before step `step`).
    fn check_divergence(&mut self, t: f64, step: u64) -> Result<()> {
        let Some((i, value)) = out_of_bounds(self.y, self.bound) else {
            return Ok(());
        };
        self.y.copy_from_slice(self.y_prev);
        *self.t = t;
        Err(divergence(
            t,
            step,
            i,
            value,
            self.bound,
            self.y_prev.to_vec(),
        ))
    }
}

/// The stepping loop of one run: from `t_start` to `t_end` in `n` steps, a record every
/// `log_every` steps, `interrupt` polled every `check_every` steps.
pub(crate) struct Run<'a, I> {
    stepper: Stepper<'a>,
    log: &'a mut Log,
    t_start: f64,
    t_end: f64,
    dt: f64,
    n: u64,
    log_every: u64,
    check_every: u64,
    interrupt: I,
}

impl<I: FnMut() -> bool> Run<'_, I> {
    /// Step `system` through the whole run.
    pub(crate) fn over<
        const N: usize,
        P: Plant<N>,
        R: ChainedReference<N>,
        K: KinematicPlanner<N>,
        C: AdaptiveController<N>,
    >(
        mut self,
        system: &mut ClosedLoop<P, R, K, C, N>,
    ) -> Result<()> {
        let (n, dt) = (self.n, self.dt);
        let whole = divides(self.t_start, self.t_end, dt, n);
        for k in 0..n {
            let t = grid_time(self.t_start, k, dt);
            let h = if k + 1 == n && !whole {
                self.t_end - t
            } else {
                dt
            };
            if let Err(e) = self.stepper.advance(system, t, h) {
                return Err(self.stepper.failed(e, t, k));
            }
            if k % self.log_every == 0 {
                let q_ref = system.tracker.reference.sample(t).q;
                self.log.push(
                    t,
                    self.stepper.y_prev,
                    &q_ref,
                    system.captured()?,
                    &system.applied_tau,
                )?;
            }
            self.stepper.check_divergence(t, k)?;
            *self.stepper.t = t + h;
            if (k + 1) % self.check_every == 0 && (self.interrupt)() {
                return Err(Error::Interrupted { t: *self.stepper.t });
            }
        }
        Ok(())
    }
}

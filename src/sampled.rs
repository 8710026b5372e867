//! Sampled-data control: the controller as it runs on a real robot, and a simulator that holds
//! its torque between ticks.
//!
//! The continuous mode ([`crate::Simulator`]) integrates [q, v, W] jointly and evaluates the
//! control law in every integration stage, as the paper's continuous-time closed loop does. A
//! robot cannot do that: it reads its sensors once per control period T, computes one torque
//! and holds it until the next tick (a zero-order hold). [`SampledController`] is that loop
//! body, measurement in and torque out, and it calls the very same
//! [`Tracker::evaluate`] as the continuous mode. [`SampledSimulator`] closes the loop around a
//! [`Plant`] with the hold, integrating only the plant's [q, v] between ticks.
//!
//! As T -> 0 the sampled-data closed loop approaches the continuous one (the difference is
//! O(T): both the hold and the weight update are first order). The period must be short
//! compared with the fastest mode of the loop: near u_e = 0 the gain on u_e is about
//! (k1 + k2 / eps) / lambda_min(M2), which for the paper's robot with a boundary layer
//! eps = 0.05 is about 2.4e3 1/s, so u_e settles only for T below about 8e-4 s and
//! limit-cycles (with q still tracking) above. With sgn as written u_e always chatters, in a
//! band that grows with T.

use nalgebra::Vector2;

use crate::chained::HeadingTrig;
use crate::controller::AdaptiveController;
use crate::error::{Error, Result};
use crate::integrate::{Integrator, Method, OdeSystem};
use crate::log::Log;
use crate::planner::KinematicPlanner;
use crate::plant::{Measurement, Plant, PlantState};
use crate::reference::Reference;
use crate::sim::{
    divergence, out_of_bounds, records_for, steps_between, within_horizon, Simulator,
    DEFAULT_DIVERGENCE_BOUND,
};
use crate::tracker::{Evaluation, Tracker};
use crate::validate;

/// The control law (17), (22)-(23) run once per control period, as on a robot.
///
/// Owns the [`Tracker`] (reference, planner, controller), the adaptive weights W and the
/// control period T. Each [`SampledController::tick`] takes the measurement at the tick time
/// t_k, evaluates [`Tracker::evaluate`] at (t_k, q, v, W_k) - the same code the continuous
/// simulator runs in every RK4 stage - and returns the [`Evaluation`]; its torque
/// `e.output.tau` is to be applied and held until the next tick.
///
/// **Weight update.** After the evaluation the weights are advanced by one explicit Euler
/// step, W_{k+1} = W_k + T W'_k, with W'_k = (23) at the tick's signals. This is the causal
/// choice: a higher-order update would need the signals (the measurement) at times inside the
/// period, which a robot does not have at t_k. It is first order in T, the same order as the
/// zero-order hold of the torque, so it costs nothing in accuracy. The torque at t_k uses W_k
/// (the weights before the update).
///
/// After construction `tick` never allocates.
///
/// # Robot-side use
///
/// No simulator is involved: the robot's own code reads its sensors, calls `tick` and sends
/// the torque to the motor drivers.
///
/// ```
/// use nalgebra::{Vector2, Vector3};
/// use nhtrack::{
///     Circle, Geometry, Measurement, NeuralAdaptiveController, RiccatiPlanner,
///     SampledController, Tracker,
/// };
///
/// # struct Robot { q: Vector3<f64>, v: Vector2<f64> }
/// # impl Robot {
/// #     fn read_sensors(&self) -> Measurement { Measurement { q: self.q, v: self.v } }
/// #     fn send_torques(&mut self, _tau: [f64; 2]) {}
/// #     fn wait_for_next_tick(&mut self) {}
/// # }
/// # let mut robot = Robot { q: Vector3::new(3.0, 0.0, 0.5), v: Vector2::zeros() };
/// let tracker = Tracker::new(
///     Circle::paper(),                                        // q_d(t)
///     RiccatiPlanner::<3>::paper()?,                          // (17)-(18)
///     NeuralAdaptiveController::paper(Geometry::new(0.1, 1.0)?)?, // (22)-(23), knows R and L
/// );
/// let mut controller = SampledController::new(tracker, 1e-3)?; // 1 kHz
///
/// for k in 0..1000 {
///     let t = k as f64 * controller.period();
///     let m = robot.read_sensors(); // measured q = [x, y, theta], v = [v1, v2]
///     let e = controller.tick(t, &m)?;
///     robot.send_torques([e.output.tau[0], e.output.tau[1]]); // held until the next tick
///     robot.wait_for_next_tick();
/// }
/// # Ok::<(), nhtrack::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SampledController<R, K, C> {
    tracker: Tracker<R, K, C>,
    w: Vec<f64>,
    w_dot: Vec<f64>,
    w0: Vec<f64>,
    period: f64,
}

impl<R: Reference, K: KinematicPlanner<3>, C: AdaptiveController> SampledController<R, K, C> {
    /// A controller with the tracker's initial weights
    /// ([`AdaptiveController::initial_weights`]) and control period `period` \[s\] (finite and
    /// > 0, else an error naming `control_period`).
    pub fn new(tracker: Tracker<R, K, C>, period: f64) -> Result<Self> {
        validate::positive("control_period", period)?;
        let n = tracker.controller.weight_len();
        let mut w0 = vec![0.0; n];
        tracker.controller.initial_weights(&mut w0);
        validate::all_finite("initial_weights", &w0)?;
        Ok(Self {
            tracker,
            w: w0.clone(),
            w_dot: vec![0.0; n],
            w0,
            period,
        })
    }

    /// One control tick at time `t` \[s\] for measurement `m`: evaluate the law at the current
    /// weights W_k, then advance them, W_{k+1} = W_k + T W'_k (explicit Euler, see the type's
    /// documentation). Returns the evaluation at (t, m, W_k); apply `e.output.tau` until the
    /// next tick.
    ///
    /// A non-finite `t` or measurement is rejected (naming `t`, `measurement.q[i]` or
    /// `measurement.v[i]`), and so is a non-finite torque or weight rate (naming `tau[i]` or
    /// `weight_rate[i]`); on any error the weights are left unchanged.
    #[inline]
    pub fn tick(&mut self, t: f64, m: &Measurement) -> Result<Evaluation> {
        self.tick_over(t, m, self.period)
    }

    /// As [`SampledController::tick`], advancing the weights over `h` instead of the period (for
    /// the shortened last tick of a simulation).
    #[inline]
    pub(crate) fn tick_over(&mut self, t: f64, m: &Measurement, h: f64) -> Result<Evaluation> {
        let e = self.evaluate(t, m)?;
        for (w, d) in self.w.iter_mut().zip(&self.w_dot) {
            *w += h * d;
        }
        Ok(e)
    }

    /// Evaluate the law at (t, m) and the current weights without advancing them; W' is
    /// available from [`SampledController::weight_rate`] afterwards. Same checks as
    /// [`SampledController::tick`].
    #[inline]
    pub fn evaluate(&mut self, t: f64, m: &Measurement) -> Result<Evaluation> {
        check_finite("t", None, t)?;
        for (i, &v) in m.q.iter().enumerate() {
            check_finite("measurement.q", Some(i), v)?;
        }
        for (i, &v) in m.v.iter().enumerate() {
            check_finite("measurement.v", Some(i), v)?;
        }
        let trig = HeadingTrig::of(m.q[2]);
        let e = self
            .tracker
            .evaluate(t, m, trig, &self.w, &mut self.w_dot)?;
        for (i, &v) in e.output.tau.iter().enumerate() {
            check_finite("tau", Some(i), v)?;
        }
        for (i, &v) in self.w_dot.iter().enumerate() {
            check_finite("weight_rate", Some(i), v)?;
        }
        Ok(e)
    }

    /// The control period T \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The current weights W (l x m row-major), i.e. those the next tick will use.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// The weight rate W' of the last tick or evaluation (zeros before the first).
    pub fn weight_rate(&self) -> &[f64] {
        &self.w_dot
    }

    /// Number of weights.
    pub fn weight_len(&self) -> usize {
        self.w.len()
    }

    /// Overwrite the weights; `w` must have [`SampledController::weight_len`] finite entries.
    pub fn set_weights(&mut self, w: &[f64]) -> Result<()> {
        validate::length("weights", w.len(), self.w.len())?;
        validate::all_finite("weights", w)?;
        self.w.copy_from_slice(w);
        Ok(())
    }

    /// Back to the controller's initial weights.
    pub fn reset(&mut self) {
        self.w.copy_from_slice(&self.w0);
        self.w_dot.fill(0.0);
    }

    /// Reference, planner and controller, read-only.
    pub fn tracker(&self) -> &Tracker<R, K, C> {
        &self.tracker
    }
}

/// `Err(NonFinite)` naming `field` or `field[i]`; formats only on the error path.
#[inline]
fn check_finite(field: &str, index: Option<usize>, value: f64) -> Result<()> {
    if value.is_finite() {
        return Ok(());
    }
    Err(Error::NonFinite {
        field: match index {
            Some(i) => format!("{field}[{i}]"),
            None => field.to_owned(),
        },
        value,
    })
}

/// The plant under a torque held constant over the control period: y = [x, y, theta, v1, v2];
/// `tau` is what the wheels apply (the command after the plant's torque limit).
#[derive(Debug, Clone, PartialEq)]
struct HeldTorque<P> {
    plant: P,
    tau: Vector2<f64>,
}

impl<P: Plant> OdeSystem for HeldTorque<P> {
    type Output = ();

    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        let x = PlantState::from_slice(y).ok_or_else(|| Error::Length {
            field: "state".into(),
            expected: PlantState::DIM,
            got: y.len(),
        })?;
        let mut dx = x;
        self.plant
            .derivative(t, &x, HeadingTrig::of(x.q[2]), &self.tau, &mut dx);
        dx.write_to(dy);
        Ok(())
    }
}

/// A plant controlled by a [`SampledController`] through a zero-order hold.
///
/// At every tick t_k = t0 + k T it measures the plant ([`Plant::measure`]), calls
/// [`SampledController::tick`] (which also advances the weights by explicit Euler), and then
/// integrates only the plant state [q, v] from t_k to t_k + T under the held torque, with
/// `substeps` steps of size T / `substeps` of the chosen [`Method`].
///
/// After construction, [`SampledSimulator::step`] and [`SampledSimulator::run_into`] (with a
/// log from [`SampledSimulator::new_log`]) never allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledSimulator<P, R, K, C> {
    system: HeldTorque<P>,
    controller: SampledController<R, K, C>,
    integrator: Integrator,
    substeps: usize,
    x: [f64; PlantState::DIM],
    x0: [f64; PlantState::DIM],
    /// [q, v, W] at the start of the current tick (log record, divergence restore)
    joint: Vec<f64>,
    t: f64,
    t0: f64,
    bound: f64,
}

impl<P: Plant, R: Reference, K: KinematicPlanner<3>, C: AdaptiveController>
    SampledSimulator<P, R, K, C>
{
    /// Compose a sampled-data simulator starting at `t0` from the plant state `initial`, with
    /// the controller's current weights. `substeps` >= 1 plant integration steps per control
    /// period.
    pub fn new(
        plant: P,
        controller: SampledController<R, K, C>,
        initial: PlantState,
        t0: f64,
        method: Method,
        substeps: usize,
    ) -> Result<Self> {
        validate::all_finite("q0", initial.q.as_slice())?;
        validate::all_finite("v0", initial.v.as_slice())?;
        validate::finite("t0", t0)?;
        if substeps == 0 {
            return Err(Error::Invalid {
                field: "substeps".into(),
                reason: "must be >= 1, got 0".into(),
            });
        }
        let mut x0 = [0.0; PlantState::DIM];
        initial.write_to(&mut x0);
        let joint = vec![0.0; PlantState::DIM + controller.weight_len()];
        Ok(Self {
            system: HeldTorque {
                plant,
                tau: Vector2::zeros(),
            },
            controller,
            integrator: Integrator::new(method, PlantState::DIM),
            substeps,
            x: x0,
            x0,
            joint,
            t: t0,
            t0,
            bound: DEFAULT_DIVERGENCE_BOUND,
        })
    }

    /// The same plant, tracker, method, state, weights and time as the continuous simulator
    /// `sim`, run sampled with control period `period` and `substeps` plant steps per period.
    /// [`SampledSimulator::reset`] returns to `sim`'s current state and time, but to the
    /// controller's initial weights.
    pub fn from_simulator(sim: &Simulator<P, R, K, C>, period: f64, substeps: usize) -> Result<Self>
    where
        P: Clone,
        R: Clone,
        K: Clone,
        C: Clone,
    {
        let mut controller = SampledController::new(sim.system().tracker.clone(), period)?;
        controller.set_weights(sim.weights())?;
        Self::new(
            sim.system().plant.clone(),
            controller,
            sim.state(),
            sim.time(),
            sim.method(),
            substeps,
        )
    }

    /// Set the bound on |state entries| beyond which a tick reports [`Error::Divergence`].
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
    pub fn state(&self) -> PlantState {
        state_of(&self.x)
    }

    /// Current weights W (those the next tick uses).
    pub fn weights(&self) -> &[f64] {
        self.controller.weights()
    }

    /// The torque the wheels held over the last tick: the command after the plant's torque
    /// limit (zeros before the first).
    pub fn held_torque(&self) -> Vector2<f64> {
        self.system.tau
    }

    /// The control period T \[s\].
    pub fn period(&self) -> f64 {
        self.controller.period()
    }

    /// Plant integration steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The plant integration method.
    pub fn method(&self) -> Method {
        self.integrator.method()
    }

    /// The true plant.
    pub fn plant(&self) -> &P {
        &self.system.plant
    }

    /// The controller, read-only.
    pub fn controller(&self) -> &SampledController<R, K, C> {
        &self.controller
    }

    /// The controller (e.g. to overwrite its weights).
    pub fn controller_mut(&mut self) -> &mut SampledController<R, K, C> {
        &mut self.controller
    }

    /// Back to the initial plant state and time, the controller's initial weights and a zero
    /// held torque.
    pub fn reset(&mut self) {
        self.x = self.x0;
        self.t = self.t0;
        self.controller.reset();
        self.system.tau = Vector2::zeros();
    }

    fn check_horizon(&self, t_end: f64) -> Result<()> {
        within_horizon(t_end, self.controller.tracker().reference.horizon())
    }

    /// Write [q, v, W] into the joint scratch.
    #[inline]
    fn save_joint(&mut self) {
        self.joint[..PlantState::DIM].copy_from_slice(&self.x);
        self.joint[PlantState::DIM..].copy_from_slice(self.controller.weights());
    }

    /// One tick at `t` held for `h`: save [q, v, W] into `joint`, measure, tick the controller,
    /// integrate the plant under the held torque, check for divergence (restoring the saved
    /// state and reporting `Divergence` at (t, step) on failure). Returns the tick's evaluation.
    #[inline]
    fn advance(&mut self, t: f64, h: f64, step: u64) -> Result<Evaluation> {
        self.save_joint();
        let m = self.system.plant.measure(t, &state_of(&self.x));
        let e = match self.controller.tick_over(t, &m, h) {
            Ok(e) => e,
            Err(Error::NonFinite { field, value }) => {
                return Err(Error::Divergence {
                    t,
                    step,
                    reason: format!("the controller's {field} became {value}"),
                    last_state: self.joint.clone(),
                });
            }
            Err(err) => return Err(err),
        };
        self.system.tau = self.system.plant.applied_torque(&e.output.tau);
        let hs = h / self.substeps as f64;
        for j in 0..self.substeps {
            self.integrator
                .step(&mut self.system, t + j as f64 * hs, &mut self.x, hs)?;
        }
        self.check_divergence(t, step)?;
        Ok(e)
    }

    /// Reject a non-finite entry or one beyond the bound in [q, v, W], restoring the state saved
    /// at the start of the tick.
    fn check_divergence(&mut self, t: f64, step: u64) -> Result<()> {
        let found = out_of_bounds(&self.x, self.bound).or_else(|| {
            out_of_bounds(self.controller.weights(), self.bound)
                .map(|(i, v)| (PlantState::DIM + i, v))
        });
        let Some((i, value)) = found else {
            return Ok(());
        };
        self.x.copy_from_slice(&self.joint[..PlantState::DIM]);
        self.controller
            .w
            .copy_from_slice(&self.joint[PlantState::DIM..]);
        self.t = t;
        Err(divergence(
            t,
            step,
            i,
            value,
            self.bound,
            self.joint.clone(),
        ))
    }

    /// One control tick from the current time: measure, compute and hold the torque for one
    /// period. Returns the tick's evaluation.
    pub fn step(&mut self) -> Result<Evaluation> {
        let (t, h) = (self.t, self.period());
        self.check_horizon(t + h)?;
        let e = self.advance(t, h, 0)?;
        self.t = t + h;
        Ok(e)
    }

    /// Records that `run_into(t_end, log_every, ..)` writes: one at every tick k with
    /// k % log_every == 0, and the final state.
    fn records(&self, t_end: f64, log_every: u64) -> Result<u64> {
        records_for(steps_between(self.t, t_end, self.period())?, log_every)
    }

    /// A log with exactly the capacity that `run_into(t_end, log_every_ticks, ..)` needs from
    /// the current time.
    pub fn new_log(&self, t_end: f64, log_every_ticks: u64) -> Result<Log> {
        Log::for_run(
            self.records(t_end, log_every_ticks)?,
            self.controller.weight_len(),
        )
    }

    /// Run from the current time to `t_end` in ticks of one control period (the last tick is
    /// shortened when the period does not divide the span), recording into `log` (cleared
    /// first) at every `log_every_ticks`-th tick - the state [q, v, W] at the tick, q_d, the
    /// tick's evaluation and the held torque - and the final state with the law evaluated
    /// there (weights not advanced; its applied torque is that law's torque). Allocation-free
    /// when `log` has the capacity (see [`SampledSimulator::new_log`]).
    pub fn run_into(&mut self, t_end: f64, log_every_ticks: u64, log: &mut Log) -> Result<()> {
        let records = self.records(t_end, log_every_ticks)?;
        let period = self.period();
        let n = steps_between(self.t, t_end, period)?;
        self.check_horizon(t_end)?;
        log.clear(self.controller.weight_len());
        if log.capacity() < records as usize {
            log.reserve(records as usize);
        }
        let t_start = self.t;
        for k in 0..n {
            let t = t_start + k as f64 * period;
            let h = if k + 1 == n { t_end - t } else { period };
            let e = self.advance(t, h, k)?;
            if k % log_every_ticks == 0 {
                let q_ref = self.controller.tracker().reference.sample(t).q;
                log.push(t, &self.joint, &q_ref, &e, &self.system.tau)?;
            }
            self.t = t + h;
        }
        if n > 0 {
            self.t = t_end;
        }
        let t = self.t;
        let m = self.system.plant.measure(t, &state_of(&self.x));
        let e = self.controller.evaluate(t, &m)?;
        self.save_joint();
        let q_ref = self.controller.tracker().reference.sample(t).q;
        let applied = self.system.plant.applied_torque(&e.output.tau);
        log.push(t, &self.joint, &q_ref, &e, &applied)
    }
}

#[inline]
fn state_of(x: &[f64; PlantState::DIM]) -> PlantState {
    PlantState::new(
        nalgebra::Vector3::new(x[0], x[1], x[2]),
        Vector2::new(x[3], x[4]),
    )
}

//! A plant on its own: its state [q, v] advanced by a fixed-step integrator under a torque held
//! over each step, with whatever drives it (a [`crate::SampledController`], a user's policy)
//! outside.

use nalgebra::{Vector2, Vector3};

use crate::chained::HeadingTrig;
use crate::error::{Error, Result};
use crate::integrate::{Integrator, Method, OdeSystem};
use crate::plant::{Measurement, Plant, PlantState};
use crate::sim::{divergence, out_of_bounds, DEFAULT_DIVERGENCE_BOUND};
use crate::validate;

/// The plant under a torque held constant over a step: y = [x, y, theta, v1, v2]; `tau` is what
/// the wheels apply (the command after the plant's torque limit).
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

/// A [`Plant`] with its own state, clock and integrator, stepped under held torques.
///
/// [`PlantSimulator::step`] applies the plant's torque limit to the command, holds it and
/// integrates one step of the chosen [`Method`] (or `substeps` equal ones). The clock keeps
/// to a grid: n steps of the same `dt` from time t0 end at exactly t0 + n dt (not at a sum of
/// n rounded increments), so a loop that computes its own tick times as t0 + k dt, as
/// [`crate::SampledSimulator`] does, sees the same times bit for bit.
///
/// After construction `step` never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSimulator<P> {
    system: HeldTorque<P>,
    integrator: Integrator,
    x: [f64; PlantState::DIM],
    x0: [f64; PlantState::DIM],
    t: f64,
    t0: f64,
    /// the clock's grid: t = grid_start + grid_steps * grid_dt while steps of grid_dt continue
    grid_start: f64,
    grid_steps: u64,
    grid_dt: f64,
    pub(super) bound: f64,
}

impl<P: Plant> PlantSimulator<P> {
    /// A plant starting at time `t0` in state `initial`, integrated with `method`.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `q0`, `v0` or `t0`.
    pub fn new(plant: P, initial: PlantState, t0: f64, method: Method) -> Result<Self> {
        validate::all_finite("q0", initial.q.as_slice())?;
        validate::all_finite("v0", initial.v.as_slice())?;
        validate::finite("t0", t0)?;
        let mut x0 = [0.0; PlantState::DIM];
        initial.write_to(&mut x0);
        Ok(Self {
            system: HeldTorque {
                plant,
                tau: Vector2::zeros(),
            },
            integrator: Integrator::new(method, PlantState::DIM),
            x: x0,
            x0,
            t: t0,
            t0,
            grid_start: t0,
            grid_steps: 0,
            grid_dt: 0.0,
            bound: DEFAULT_DIVERGENCE_BOUND,
        })
    }

    /// The true plant.
    pub fn plant(&self) -> &P {
        &self.system.plant
    }

    /// The integration method.
    pub fn method(&self) -> Method {
        self.integrator.method()
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current true state q, v.
    pub fn state(&self) -> PlantState {
        state_of(&self.x)
    }

    /// The torque the wheels held over the last step: the command after the torque limit
    /// (zeros before the first step).
    pub fn held_torque(&self) -> Vector2<f64> {
        self.system.tau
    }

    /// What the plant's sensors report now ([`Plant::measure`] at the current time and state).
    pub fn measure(&self) -> Measurement {
        self.system.plant.measure(self.t, &self.state())
    }

    /// The torque the wheels apply for the command `tau` ([`Plant::applied_torque`]).
    pub fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        self.system.plant.applied_torque(tau)
    }

    /// q', v' at state `x` and time `t` under the command `tau` (the torque limit applied).
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `q`, `v`, `tau` or `t`.
    pub fn derivative(&self, t: f64, x: &PlantState, tau: &Vector2<f64>) -> Result<PlantState> {
        validate::all_finite("q", x.q.as_slice())?;
        validate::all_finite("v", x.v.as_slice())?;
        validate::all_finite("tau", tau.as_slice())?;
        validate::finite("t", t)?;
        let applied = self.applied_torque(tau);
        let mut dx = *x;
        self.system
            .plant
            .derivative(t, x, HeadingTrig::of(x.q[2]), &applied, &mut dx);
        Ok(dx)
    }

    /// Set the bound on |state entries| beyond which a step reports [`Error::Divergence`].
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `divergence_bound`.
    pub fn set_divergence_bound(&mut self, bound: f64) -> Result<()> {
        self.bound = validate::positive("divergence_bound", bound)?;
        Ok(())
    }

    /// Overwrite the state and the time; the clock's grid restarts there.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `q`, `v` or `time`.
    pub fn set_state(&mut self, state: PlantState, t: f64) -> Result<()> {
        validate::all_finite("q", state.q.as_slice())?;
        validate::all_finite("v", state.v.as_slice())?;
        validate::finite("time", t)?;
        state.write_to(&mut self.x);
        self.set_clock(t);
        Ok(())
    }

    /// Restore the torque held over the last step (for a restored plant; the next step holds
    /// its own).
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `held_torque`.
    pub fn set_held_torque(&mut self, tau: &Vector2<f64>) -> Result<()> {
        validate::all_finite("held_torque", tau.as_slice())?;
        self.system.tau = *tau;
        Ok(())
    }

    /// Back to the initial state and time, and a zero held torque.
    pub fn reset(&mut self) {
        self.x = self.x0;
        self.set_clock(self.t0);
        self.system.tau = Vector2::zeros();
    }

    /// The clock's grid: (start, steps, dt) with the current time start + steps dt while steps
    /// of the same dt continue (steps = 0 right after a reset, `set_state` or a change of dt).
    pub fn clock_grid(&self) -> (f64, u64, f64) {
        (self.grid_start, self.grid_steps, self.grid_dt)
    }

    /// Restore a clock grid read by [`PlantSimulator::clock_grid`] (with the state, through
    /// [`PlantSimulator::set_state`] first), so a restored plant continues bit for bit.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `clock` when the grid does not give the current time.
    pub fn set_clock_grid(&mut self, start: f64, steps: u64, dt: f64) -> Result<()> {
        let t = start + steps as f64 * dt;
        if !(t == self.t && dt.is_finite() && dt >= 0.0) || (steps > 0 && dt == 0.0) {
            return Err(Error::Invalid {
                field: "clock".into(),
                reason: format!(
                    "start {start:?} + {steps} x {dt:?} is not the current time {:?}",
                    self.t
                ),
            });
        }
        self.grid_start = start;
        self.grid_steps = steps;
        self.grid_dt = dt;
        Ok(())
    }

    /// Set the clock to `t` (off any grid), keeping the state.
    pub(super) fn set_time(&mut self, t: f64) {
        self.set_clock(t);
    }

    fn set_clock(&mut self, t: f64) {
        self.t = t;
        self.grid_start = t;
        self.grid_steps = 0;
        self.grid_dt = 0.0;
    }

    /// Hold the command `tau` (after the torque limit) for `dt` \[s\], integrated in `substeps`
    /// equal steps, from the current time; the clock advances on its grid (see the type).
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `dt` or `tau`; [`Error::Invalid`]
    /// naming `substeps` when it is 0; [`Error::Divergence`] when the state becomes non-finite
    /// or exceeds the divergence bound (the plant is then left at the state before the step).
    pub fn step(&mut self, tau: &Vector2<f64>, dt: f64, substeps: usize) -> Result<()> {
        validate::positive("dt", dt)?;
        validate::all_finite("tau", tau.as_slice())?;
        let continues = dt == self.grid_dt && self.grid_steps < u64::MAX;
        let (start, steps) = if continues {
            (self.grid_start, self.grid_steps + 1)
        } else {
            (self.t, 1)
        };
        let t_next = start + steps as f64 * dt;
        self.advance_from(self.t, tau, dt, substeps)?;
        self.t = t_next;
        self.grid_start = start;
        self.grid_steps = steps;
        self.grid_dt = dt;
        Ok(())
    }

    /// Hold `tau` (after the torque limit) from time `t` for `h` in `substeps` equal steps, and
    /// set the clock to `t + h` (off any grid). The sampled-data simulator calls this with its
    /// own tick times.
    pub(crate) fn advance_from(
        &mut self,
        t: f64,
        tau: &Vector2<f64>,
        h: f64,
        substeps: usize,
    ) -> Result<()> {
        if substeps == 0 {
            return Err(Error::Invalid {
                field: "substeps".into(),
                reason: "must be >= 1, got 0".into(),
            });
        }
        let before = self.x;
        self.system.tau = self.system.plant.applied_torque(tau);
        let hs = h / substeps as f64;
        for j in 0..substeps {
            self.integrator
                .step(&mut self.system, t + j as f64 * hs, &mut self.x, hs)?;
        }
        if let Some((i, value)) = out_of_bounds(&self.x, self.bound) {
            self.x = before;
            return Err(divergence(t, 0, i, value, self.bound, before.to_vec()));
        }
        self.set_clock(t + h);
        Ok(())
    }
}

#[inline]
pub(crate) fn state_of(x: &[f64; PlantState::DIM]) -> PlantState {
    PlantState::new(Vector3::new(x[0], x[1], x[2]), Vector2::new(x[3], x[4]))
}

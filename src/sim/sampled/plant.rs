//! A plant on its own: its state [q, v] advanced by a fixed-step integrator under a torque held
//! over each step, with whatever drives it (a [`crate::SampledController`], a user's policy)
//! outside.

use nalgebra::{SVector, Vector2};

use crate::chained::unicycle::HeadingTrig;
use crate::error::{Error, Result};
use crate::plant::{Measurement, Plant, PlantState};
use crate::sim::continuous::{divergence, grid_time, out_of_bounds, DEFAULT_DIVERGENCE_BOUND};
use crate::sim::integrate::{Integrator, Method, OdeSystem};
use crate::validate;

/// The plant under a torque held constant over a step: y = [q, v] (the unicycle's [x, y,
/// theta, v1, v2]); `tau` is what the wheels apply (the command after the plant's torque
/// limit).
#[derive(Debug, Clone, PartialEq)]
struct HeldTorque<P, const N: usize> {
    plant: P,
    tau: Vector2<f64>,
}

impl<P: Plant<N>, const N: usize> OdeSystem for HeldTorque<P, N> {
    type Output = ();

    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        let x = PlantState::<N>::from_slice(y).ok_or_else(|| Error::Length {
            field: "state".into(),
            expected: PlantState::<N>::DIM,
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
/// to the grid of its step ([`crate::sim::continuous::grid_time`]): from a time j dt a step of `dt` ends at
/// exactly (j + 1) dt, not at a sum of rounded increments, so a loop that computes its tick
/// times as k dt, as the simulators do, sees the same times bit for bit.
///
/// After construction `step` never allocates. `N` is the length of q (3 for the unicycle, 4
/// for the car).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSimulator<P, const N: usize = 3> {
    system: HeldTorque<P, N>,
    integrator: Integrator,
    /// [q, v] now, at the start and before the current step (N + 2 each, allocated once)
    x: Vec<f64>,
    x0: Vec<f64>,
    before: Vec<f64>,
    t: f64,
    t0: f64,
    pub(super) bound: f64,
}

impl<P: Plant<N>, const N: usize> PlantSimulator<P, N> {
    /// A plant starting at time `t0` in state `initial`, integrated with `method`.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `q0`, `v0` or `t0`.
    pub fn new(plant: P, initial: PlantState<N>, t0: f64, method: Method) -> Result<Self> {
        validate::all_finite("q0", initial.q.as_slice())?;
        validate::all_finite("v0", initial.v.as_slice())?;
        validate::finite("t0", t0)?;
        let mut x0 = vec![0.0; PlantState::<N>::DIM];
        initial.write_to(&mut x0);
        Ok(Self {
            system: HeldTorque {
                plant,
                tau: Vector2::zeros(),
            },
            integrator: Integrator::new(method, PlantState::<N>::DIM),
            x: x0.clone(),
            before: x0.clone(),
            x0,
            t: t0,
            t0,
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
    #[inline]
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current true state q, v.
    #[inline]
    pub fn state(&self) -> PlantState<N> {
        state_of(&self.x)
    }

    /// The torque the wheels held over the last step: the command after the torque limit
    /// (zeros before the first step).
    pub fn held_torque(&self) -> Vector2<f64> {
        self.system.tau
    }

    /// What the plant's sensors report now ([`Plant::measure`] at the current time and state).
    #[inline]
    pub fn measure(&self) -> Measurement<N> {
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
    pub fn derivative(
        &self,
        t: f64,
        x: &PlantState<N>,
        tau: &Vector2<f64>,
    ) -> Result<PlantState<N>> {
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

    /// Overwrite the state and the time.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] naming `q`, `v` or `time`.
    pub fn set_state(&mut self, state: PlantState<N>, t: f64) -> Result<()> {
        validate::all_finite("q", state.q.as_slice())?;
        validate::all_finite("v", state.v.as_slice())?;
        validate::finite("time", t)?;
        state.write_to(&mut self.x);
        self.t = t;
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

    /// Set the tolerances of the adaptive integrator ([`Method::Rk45`]; no effect otherwise).
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `rtol` or `atol`.
    pub fn set_tolerance(&mut self, tolerance: crate::sim::integrate::Tolerance) -> Result<()> {
        self.integrator.set_tolerance(tolerance)
    }

    /// Back to the initial state and time, and a zero held torque.
    pub fn reset(&mut self) {
        self.integrator.reset();
        self.x.copy_from_slice(&self.x0);
        self.t = self.t0;
        self.system.tau = Vector2::zeros();
    }

    /// What a step taken elsewhere (the vector environment's lanes) reads: the plant, the
    /// state [q, v] and the time.
    pub(crate) fn step_inputs(&self) -> (&P, &[f64], f64) {
        (&self.system.plant, &self.x, self.t)
    }

    /// Take a step computed elsewhere as [`PlantSimulator::step`] would end it: the torque
    /// `applied` held, `k1` the last substep's first stage, and the state `x` and the clock
    /// `next` kept unless `x` is out of bounds (then the plant stays where it was). Returns
    /// whether it diverged.
    pub(crate) fn finish_step(
        &mut self,
        applied: Vector2<f64>,
        x: &[f64],
        k1: &[f64],
        next: f64,
    ) -> bool {
        // `before` takes the state the step started from (a swap, not a copy)
        std::mem::swap(&mut self.before, &mut self.x);
        self.system.tau = applied;
        self.integrator.set_last_derivative(k1);
        if out_of_bounds(x, self.bound).is_some() {
            self.x.copy_from_slice(&self.before);
            return true;
        }
        self.x.copy_from_slice(x);
        self.t = next;
        false
    }

    /// Set the clock to `t`, keeping the state.
    pub(super) fn set_time(&mut self, t: f64) {
        self.t = t;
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
        let next = grid_time(self.t, 1, dt);
        self.advance_from(self.t, tau, dt, substeps)
            .map_err(|e| e.with_hint(self.integrator.method()))?;
        self.t = next;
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
        self.before.copy_from_slice(&self.x);
        self.system.tau = self.system.plant.applied_torque(tau);
        let hs = h / substeps as f64;
        for j in 0..substeps {
            let tj = t + j as f64 * hs;
            if let Err(e) = self.integrator.step(&mut self.system, tj, &mut self.x, hs) {
                self.x.copy_from_slice(&self.before);
                return Err(e.runtime_failure_as_divergence(t, 0, &self.before));
            }
        }
        if let Some((i, value)) = out_of_bounds(&self.x, self.bound) {
            self.x.copy_from_slice(&self.before);
            return Err(divergence(t, 0, i, value, self.bound, self.before.clone()));
        }
        self.t = t + h;
        Ok(())
    }
}

#[inline]
pub(crate) fn state_of<const N: usize>(x: &[f64]) -> PlantState<N> {
    PlantState::new(
        SVector::<f64, N>::from_fn(|i, _| x[i]),
        Vector2::new(x[N], x[N + 1]),
    )
}

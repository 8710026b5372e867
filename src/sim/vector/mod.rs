//! Many copies of one robot stepped together under a batch of held torques: the engine of a
//! vector environment (one call advances every copy; nothing is allocated per step).
//!
//! Each copy is a [`PlantSimulator`] of its own (its own noise seed, state and clock), stepped
//! exactly as alone: copy i of a batch and the same plant stepped by itself with the same
//! torques are equal bit for bit (tested). A copy that diverges is flagged and left at its last
//! finite state; the others go on.
//!
//! The unicycle's batch also steps on the lanes ([`PlantBatch::step_with`],
//! [`PlantBatch::step_task_with`]): four copies per AVX2 instruction, the same numbers.

use nalgebra::Vector2;

use crate::error::{Error, Result};
use crate::fastmath;
use crate::plant::Plant;
use crate::reference::RefSample;
use crate::sim::sampled::PlantSimulator;

mod lanes;
mod observation;

use observation::observe;
pub use observation::tracking_observation;

/// `len` copies of one robot, each with its own state and clock.
#[derive(Debug, Clone)]
pub struct PlantBatch<P, const N: usize = 3> {
    plants: Vec<PlantSimulator<P, N>>,
    diverged: Vec<bool>,
}

impl<P: Plant<N>, const N: usize> PlantBatch<P, N> {
    /// A batch of the given plants (at least one).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `num_envs` when `plants` is empty.
    pub fn new(plants: Vec<PlantSimulator<P, N>>) -> Result<Self> {
        if plants.is_empty() {
            return Err(Error::Invalid {
                field: "num_envs".into(),
                reason: "a batch needs at least one robot".into(),
            });
        }
        let diverged = vec![false; plants.len()];
        Ok(PlantBatch { plants, diverged })
    }

    /// Refuse a batch of `n` copies that would not fit in the memory budget
    /// ([`crate::sim::memory::budget`]), before any is built: each copy holds its state
    /// buffers and its integrator's stages on the heap (16 (N + 2) numbers, an upper bound).
    ///
    /// # Errors
    ///
    /// [`Error::Memory`] naming `num_envs`.
    pub fn check_memory(n: usize) -> Result<()> {
        let per_copy = std::mem::size_of::<PlantSimulator<P, N>>() + 16 * (N + 2) * 8 + 1;
        crate::sim::memory::check(
            "num_envs",
            n as f64 * per_copy as f64,
            &format!("{n} robots"),
        )
    }

    /// The number of copies.
    pub fn len(&self) -> usize {
        self.plants.len()
    }

    /// Always false: a batch holds at least one copy.
    pub fn is_empty(&self) -> bool {
        self.plants.is_empty()
    }

    /// Copy `i`.
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn plant(&self, i: usize) -> &PlantSimulator<P, N> {
        &self.plants[i]
    }

    /// Copy `i`, to set its state or reset it; its divergence flag is cleared.
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn plant_mut(&mut self, i: usize) -> &mut PlantSimulator<P, N> {
        self.diverged[i] = false;
        &mut self.plants[i]
    }

    /// Put `plant` in place of copy `i` (a new episode with a new seed, say); its divergence
    /// flag is cleared.
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn replace(&mut self, i: usize, plant: PlantSimulator<P, N>) {
        self.plants[i] = plant;
        self.diverged[i] = false;
    }

    /// Set copy `i`'s divergence flag (a restored batch; a flagged copy is not stepped).
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn set_diverged(&mut self, i: usize, diverged: bool) {
        self.diverged[i] = diverged;
    }

    /// Which copies have diverged (flagged by [`PlantBatch::step`], cleared by
    /// [`PlantBatch::replace`] and [`PlantBatch::plant_mut`]).
    pub fn diverged(&self) -> &[bool] {
        &self.diverged
    }

    /// Hold torque i (`tau[2 i]`, `tau[2 i + 1]`, after the torque limit) on copy i for `dt`
    /// \[s\] in `substeps` equal steps, for every copy where `active` is true (None: all). A
    /// copy that diverges is flagged and left at the state before the step; a copy flagged
    /// before is not stepped.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] naming `tau` when it is not 2 len() long (or `active` when it is not
    /// len() long), [`Error::NonFinite`] naming `tau[i, j]` of a copy to be stepped (nothing
    /// is stepped then; the rows of copies left out are not read), and the step's own errors
    /// naming `dt` or `substeps`.
    pub fn step(
        &mut self,
        tau: &[f64],
        dt: f64,
        substeps: usize,
        active: Option<&[bool]>,
    ) -> Result<()> {
        self.step_by(tau, dt, substeps, active, |b, c, dt, n| {
            b.step_scalar(c, dt, n)
        })
    }

    /// [`PlantBatch::step`] with the copies held under their commands by `step`.
    fn step_by(
        &mut self,
        tau: &[f64],
        dt: f64,
        substeps: usize,
        active: Option<&[bool]>,
        step: impl FnOnce(&mut Self, &Command<'_>, f64, usize) -> Result<()>,
    ) -> Result<()> {
        self.check_step(tau, active)?;
        step(self, &step_command(tau, active), dt, substeps)
    }

    /// [`PlantBatch::step`]'s checks of its arguments.
    fn check_step(&self, tau: &[f64], active: Option<&[bool]>) -> Result<()> {
        if let Some(a) = active {
            if a.len() != self.plants.len() {
                return Err(Error::Length {
                    field: "active".into(),
                    expected: self.plants.len(),
                    got: a.len(),
                });
            }
        }
        if tau.len() != 2 * self.plants.len() {
            return Err(Error::Length {
                field: "tau".into(),
                expected: 2 * self.plants.len(),
                got: tau.len(),
            });
        }
        // the rows of copies left out of the step are not read
        let stepped = |i: usize| active.is_none_or(|a| a[i / 2]);
        if let Some(i) = (0..tau.len()).find(|&i| stepped(i) && !tau[i].is_finite()) {
            return Err(Error::NonFinite {
                field: format!("tau[{}, {}]", i / 2, i % 2),
                value: tau[i],
            });
        }
        Ok(())
    }

    /// Hold `command(i)` on copy i for `dt` in `substeps` steps, one copy after the other, for
    /// every copy with a command that has not diverged.
    fn step_scalar(&mut self, command: &Command<'_>, dt: f64, substeps: usize) -> Result<()> {
        for i in 0..self.plants.len() {
            if self.diverged[i] {
                continue;
            }
            if let Some(tau) = command(i) {
                self.step_copy(i, &tau, dt, substeps)?;
            }
        }
        Ok(())
    }

    /// Step copy `i`; a divergence flags it (left at its last finite state) and is no error.
    fn step_copy(&mut self, i: usize, tau: &Vector2<f64>, dt: f64, substeps: usize) -> Result<()> {
        match self.plants[i].step(tau, dt, substeps) {
            Err(Error::Divergence { .. }) => {
                self.diverged[i] = true;
                Ok(())
            }
            other => other,
        }
    }

    /// Each copy's measurement (its sensor model) and the reference sampled at its time,
    /// written as one tracking observation (see [`tracking_observation`]) per row of `out`
    /// (len() rows of N + 4), and each copy's time into `times`.
    ///
    /// # Panics
    ///
    /// When `out` is not len() (N + 4) long or `times` not len() long.
    pub fn observe(
        &self,
        reference: impl Fn(f64) -> RefSample<N>,
        out: &mut [f64],
        times: &mut [f64],
    ) {
        assert_eq!(
            out.len(),
            self.plants.len() * (N + 4),
            "one observation per copy"
        );
        assert_eq!(times.len(), self.plants.len(), "one time per copy");
        for ((plant, row), t) in self
            .plants
            .iter()
            .zip(out.chunks_exact_mut(N + 4))
            .zip(times)
        {
            let m = plant.measure();
            *t = plant.time();
            tracking_observation(m.q.as_slice(), m.v.as_slice(), &reference(*t), row);
        }
    }
}

/// What a tracking task asks of each step of a vector environment (Gymnasium's
/// `TrackingEnv`, one control period per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingTask {
    /// The action box: each torque is clipped to +-this \[N m\].
    pub torque_limit: f64,
    /// One step's duration (the control period) \[s\].
    pub period: f64,
    /// Integrator steps per env step.
    pub substeps: usize,
    /// Reward weights (position, heading, torque): reward = -(w0 p^2 + w1 e_theta^2 + w2
    /// |tau|^2), p the position error.
    pub weights: [f64; 3],
    /// An episode terminates when the position error exceeds this \[m\].
    pub max_error: f64,
    /// An episode is truncated after this many steps.
    pub steps_per_episode: u64,
}

/// Where [`PlantBatch::step_task`] writes, one entry (or row) per copy.
#[derive(Debug)]
pub struct TaskOutputs<'a> {
    /// Observations, len() rows of N + 4 ([`tracking_observation`]).
    pub obs: &'a mut [f64],
    /// Rewards.
    pub reward: &'a mut [f64],
    /// Terminated: diverged, past `max_error`, or a non-finite observation.
    pub terminated: &'a mut [bool],
    /// Truncated: `steps_per_episode` steps reached.
    pub truncated: &'a mut [bool],
    /// Each copy's time \[s\].
    pub times: &'a mut [f64],
    /// Each copy's position error \[m\] (the observation's first two entries' norm).
    pub position: &'a mut [f64],
    /// Whether the copy diverged in this step.
    pub diverged: &'a mut [bool],
    /// The true configurations, len() rows of N.
    pub q: &'a mut [f64],
    /// Steps since each copy's reset (read and advanced).
    pub steps: &'a mut [u64],
}

impl<P: Plant<N>, const N: usize> PlantBatch<P, N> {
    /// One step of a tracking task on every copy: the action of copy i (`actions[2 i..]`)
    /// clipped to the action box and held for one period, then its observation, reward,
    /// termination and truncation. A copy with `fresh[i]` (just reset) is not stepped and its
    /// action is ignored: its reward is 0, it is neither terminated nor truncated, its step
    /// count is 0, and its observation is its first. A copy that has diverged stays
    /// terminated (not stepped) until it is replaced.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] naming `actions` or `fresh`, [`Error::NonFinite`] naming
    /// `actions[i, j]` of a copy that is stepped (nothing is stepped then).
    ///
    /// # Panics
    ///
    /// When an output is not of the batch's size.
    pub fn step_task(
        &mut self,
        task: &TrackingTask,
        actions: &[f64],
        fresh: &[bool],
        reference: impl Fn(f64) -> RefSample<N>,
        out: TaskOutputs<'_>,
    ) -> Result<()> {
        self.step_task_by(task, actions, fresh, reference, out, |b, c, dt, n| {
            b.step_scalar(c, dt, n)
        })
    }

    /// [`PlantBatch::step_task`] with the copies held under their commands by `step`.
    fn step_task_by(
        &mut self,
        task: &TrackingTask,
        actions: &[f64],
        fresh: &[bool],
        reference: impl Fn(f64) -> RefSample<N>,
        mut out: TaskOutputs<'_>,
        step: impl FnOnce(&mut Self, &Command<'_>, f64, usize) -> Result<()>,
    ) -> Result<()> {
        self.check_task(actions, fresh)?;
        self.count_steps(fresh, out.steps);
        let command = task_command(task, actions, fresh);
        step(self, &command, task.period, task.substeps)?;
        self.score(task, &command, fresh, reference, &mut out);
        Ok(())
    }

    /// [`PlantBatch::step_task`]'s checks of its arguments.
    fn check_task(&self, actions: &[f64], fresh: &[bool]) -> Result<()> {
        let n = self.plants.len();
        for (field, len, want) in [("actions", actions.len(), 2 * n), ("fresh", fresh.len(), n)] {
            if len != want {
                return Err(Error::Length {
                    field: field.into(),
                    expected: want,
                    got: len,
                });
            }
        }
        if let Some(i) = (0..2 * n).find(|&i| !fresh[i / 2] && !actions[i].is_finite()) {
            return Err(Error::NonFinite {
                field: format!("actions[{}, {}]", i / 2, i % 2),
                value: actions[i],
            });
        }
        Ok(())
    }

    /// The step counts: 0 for a fresh copy, one more for a copy about to be stepped.
    fn count_steps(&self, fresh: &[bool], steps: &mut [u64]) {
        for ((s, &f), &d) in steps.iter_mut().zip(fresh).zip(&self.diverged) {
            if f {
                *s = 0;
            } else if !d {
                *s += 1;
            }
        }
    }

    /// Each copy's observation, reward, termination and truncation after a step of the task
    /// (see [`PlantBatch::step_task`]) under the torques of `command`.
    fn score(
        &self,
        task: &TrackingTask,
        command: &Command<'_>,
        fresh: &[bool],
        reference: impl Fn(f64) -> RefSample<N>,
        out: &mut TaskOutputs<'_>,
    ) {
        let [wp, wh, wt] = task.weights;
        self.observe_rows(
            |_| true,
            fresh,
            reference,
            out,
            |i, p, out| {
                let row = &out.obs[i * (N + 4)..(i + 1) * (N + 4)];
                if fresh[i] {
                    out.reward[i] = 0.0;
                    out.terminated[i] = false;
                    out.truncated[i] = false;
                } else {
                    let tau = command(i).unwrap_or_else(Vector2::zeros);
                    let torque = tau[0] * tau[0] + tau[1] * tau[1];
                    out.reward[i] = -(wp * (p * p) + wh * (row[2] * row[2]) + wt * torque);
                    out.terminated[i] =
                        out.diverged[i] || p > task.max_error || !row.iter().all(|x| x.is_finite());
                    out.truncated[i] = out.steps[i] >= task.steps_per_episode;
                }
            },
        );
    }

    /// Write the rows of the copies where `which` is true as [`PlantBatch::step_task`] writes
    /// a fresh copy's (one just reset): its first observation, time, position error and
    /// configuration, not diverged, step count 0. Their rewards, terminations and truncations,
    /// and every row of the other copies, are left as they are; nothing is stepped.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] naming `which` when it is not len() long.
    ///
    /// # Panics
    ///
    /// When an output is not of the batch's size.
    pub fn observe_restarted(
        &self,
        which: &[bool],
        reference: impl Fn(f64) -> RefSample<N>,
        mut out: TaskOutputs<'_>,
    ) -> Result<()> {
        if which.len() != self.plants.len() {
            return Err(Error::Length {
                field: "which".into(),
                expected: self.plants.len(),
                got: which.len(),
            });
        }
        self.observe_rows(
            |i| which[i],
            which,
            reference,
            &mut out,
            |i, _, out| {
                out.steps[i] = 0;
            },
        );
        Ok(())
    }

    /// The observation, time, position error, divergence flag (false for a `fresh` copy) and
    /// configuration of each copy `rows` takes, into its rows of `out`; then `then(i, p, out)`
    /// for it, p its position error.
    fn observe_rows(
        &self,
        rows: impl Fn(usize) -> bool,
        fresh: &[bool],
        reference: impl Fn(f64) -> RefSample<N>,
        out: &mut TaskOutputs<'_>,
        mut then: impl FnMut(usize, f64, &mut TaskOutputs<'_>),
    ) {
        let sampled = |t: f64| {
            let r = reference(t);
            let trig = fastmath::sin_cos(r.q[2]);
            (t, r, trig)
        };
        // the reference at the last copy's time: copies that share a time (a batch reset
        // together) sample it once
        let mut last: Option<(f64, RefSample<N>, (f64, f64))> = None;
        for (i, plant) in self.plants.iter().enumerate() {
            if !rows(i) {
                continue;
            }
            let m = plant.measure();
            let t = plant.time();
            let (_, sample, trig) = match last {
                Some(ref l) if l.0.to_bits() == t.to_bits() => l,
                _ => last.insert(sampled(t)),
            };
            let row = &mut out.obs[i * (N + 4)..(i + 1) * (N + 4)];
            let p = observe(m.q.as_slice(), m.v.as_slice(), sample, *trig, row);
            out.times[i] = t;
            out.position[i] = p;
            out.diverged[i] = !fresh[i] && self.diverged[i];
            out.q[i * N..(i + 1) * N].copy_from_slice(plant.state().q.as_slice());
            then(i, p, out);
        }
    }
}

/// The torque a step holds on copy i, None for a copy it leaves alone.
type Command<'a> = dyn Fn(usize) -> Option<Vector2<f64>> + 'a;

/// The torque [`PlantBatch::step`] holds on copy i: row i of `tau` where `active` (None: all).
fn step_command<'a>(
    tau: &'a [f64],
    active: Option<&'a [bool]>,
) -> impl Fn(usize) -> Option<Vector2<f64>> + 'a {
    move |i| {
        active
            .is_none_or(|a| a[i])
            .then(|| Vector2::new(tau[2 * i], tau[2 * i + 1]))
    }
}

/// The torque a step of the task holds on copy i: its action clipped to the action box, none
/// for a fresh copy.
fn task_command<'a>(
    task: &TrackingTask,
    actions: &'a [f64],
    fresh: &'a [bool],
) -> impl Fn(usize) -> Option<Vector2<f64>> + 'a {
    let limit = task.torque_limit;
    move |i| {
        (!fresh[i]).then(|| {
            Vector2::new(
                actions[2 * i].clamp(-limit, limit),
                actions[2 * i + 1].clamp(-limit, limit),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Vector2, Vector3};

    use super::*;
    use crate::chained::model::{Geometry, Inertia};
    use crate::plant::{PlantState, SinusoidalDisturbance, UnicycleDynamics};
    use crate::reference::Circle;
    use crate::reference::Reference;
    use crate::sim::integrate::Method;

    fn plant(x0: f64) -> PlantSimulator<UnicycleDynamics> {
        let d = SinusoidalDisturbance::new([0.3, 0.1], [1.0, 2.0], [0.0, 0.5]).unwrap();
        let dynamics = UnicycleDynamics::new(
            Inertia::new(0.5, 1.0).unwrap(),
            Geometry::new(0.1, 0.5).unwrap(),
            d,
        )
        .with_torque_limit(5.0)
        .unwrap();
        let start = PlantState::new(Vector3::new(x0, 0.0, 0.5), Vector2::zeros());
        PlantSimulator::new(dynamics, start, 0.0, Method::Rk4).unwrap()
    }

    /// A task of the given action box, substeps and episode length (period 1 ms, the
    /// default reward weights, max_error 10 m).
    pub(super) fn task(torque_limit: f64, substeps: usize, steps_per_episode: u64) -> TrackingTask {
        TrackingTask {
            torque_limit,
            period: 1e-3,
            substeps,
            weights: [1.0, 0.1, 1e-4],
            max_error: 10.0,
            steps_per_episode,
        }
    }

    /// The arrays a task step of `n` unicycles writes into.
    #[derive(Debug)]
    pub(super) struct Outputs {
        pub obs: Vec<f64>,
        pub reward: Vec<f64>,
        pub terminated: Vec<bool>,
        pub truncated: Vec<bool>,
        pub times: Vec<f64>,
        pub position: Vec<f64>,
        pub diverged: Vec<bool>,
        pub q: Vec<f64>,
        pub steps: Vec<u64>,
    }

    impl Outputs {
        pub(super) fn new(n: usize) -> Self {
            Self {
                obs: vec![0.0; 7 * n],
                reward: vec![0.0; n],
                terminated: vec![true; n],
                truncated: vec![true; n],
                times: vec![0.0; n],
                position: vec![0.0; n],
                diverged: vec![true; n],
                q: vec![0.0; 3 * n],
                steps: vec![0; n],
            }
        }

        pub(super) fn view(&mut self) -> TaskOutputs<'_> {
            TaskOutputs {
                obs: &mut self.obs,
                reward: &mut self.reward,
                terminated: &mut self.terminated,
                truncated: &mut self.truncated,
                times: &mut self.times,
                position: &mut self.position,
                diverged: &mut self.diverged,
                q: &mut self.q,
                steps: &mut self.steps,
            }
        }
    }

    /// The tracking observation of a plant stepped alone, and its measurement.
    fn observed(
        p: &PlantSimulator<UnicycleDynamics>,
        circle: &Circle,
    ) -> ([f64; 7], crate::plant::Measurement) {
        let mut one = [0.0; 7];
        let m = p.measure();
        tracking_observation(
            m.q.as_slice(),
            m.v.as_slice(),
            &circle.sample(p.time()),
            &mut one,
        );
        (one, m)
    }

    /// Copy i of a batch is the same plant stepped alone, bit for bit; a diverging copy is
    /// flagged and the others go on.
    #[test]
    fn a_copy_in_a_batch_is_the_plant_alone() {
        let mut batch = PlantBatch::new((0..5).map(|i| plant(i as f64)).collect()).unwrap();
        let mut alone = plant(3.0);
        let circle = Circle::new(2.0, 1.0).unwrap();
        let (mut obs, mut times) = (vec![0.0; 5 * 7], vec![0.0; 5]);
        for k in 0..200 {
            let tau: Vec<f64> = (0..10)
                .map(|j| ((k * 10 + j) as f64 * 0.37).sin() * 4.0)
                .collect();
            batch.step(&tau, 1e-3, 2, None).unwrap();
            alone.step(&Vector2::new(tau[6], tau[7]), 1e-3, 2).unwrap();
        }
        assert_eq!(batch.plant(3).state(), alone.state());
        assert_eq!(batch.plant(3).time(), alone.time());
        batch.observe(|t| circle.sample(t), &mut obs, &mut times);
        let (one, m) = observed(&alone, &circle);
        assert_eq!(&obs[21..28], &one);
        assert_eq!(times[3], alone.time());
        // the observation against an independent computation
        let (q, qd) = (m.q, circle.sample(alone.time()).q);
        let along = qd[2].cos() * (qd[0] - q[0]) + qd[2].sin() * (qd[1] - q[1]);
        assert!((one[0] - along).abs() < 1e-12, "{} vs {along}", one[0]);
        let pi = std::f64::consts::PI;
        let wrapped = (qd[2] - q[2] + pi).rem_euclid(2.0 * pi) - pi;
        assert!((one[2] - wrapped).abs() < 1e-12, "{} vs {wrapped}", one[2]);
        assert_eq!(&one[3..5], m.v.as_slice());

        // copy 1 blows up; the others step on, copy 1 stays where it was
        let now = batch.plant(1).time();
        batch
            .plant_mut(1)
            .set_state(
                PlantState::new(Vector3::new(1.0, 0.0, 0.5), Vector2::new(1e300, 0.0)),
                now,
            )
            .unwrap();
        let before = batch.plant(1).state();
        let tau = vec![1.0; 10];
        batch.step(&tau, 1e-3, 1, None).unwrap();
        assert_eq!(batch.diverged(), &[false, true, false, false, false]);
        assert_eq!(batch.plant(1).state(), before);
        alone.step(&Vector2::new(1.0, 1.0), 1e-3, 1).unwrap();
        assert_eq!(batch.plant(3).state(), alone.state());
        batch.replace(1, plant(1.0));
        assert_eq!(batch.diverged(), &[false; 5]);
        // a copy left out of a step keeps its state and clock
        let (t0, t3) = (batch.plant(0).time(), batch.plant(3).time());
        let active = [false, true, true, true, true];
        batch.step(&tau, 1e-3, 1, Some(&active)).unwrap();
        assert_eq!((batch.plant(0).time(), batch.plant(1).time()), (t0, 1e-3));
        assert!(batch.plant(3).time() > t3);
        assert!(batch.step(&tau, 1e-3, 1, Some(&active[..4])).is_err());
    }

    /// The task's step: a fresh copy is observed, not stepped, and its action (even NaN) is
    /// ignored; the others are clipped, stepped and scored as written out here.
    #[test]
    fn a_task_step_scores_as_written_and_ignores_fresh_copies() {
        let mut batch = PlantBatch::new(vec![plant(3.0), plant(3.0)]).unwrap();
        let circle = Circle::new(2.0, 1.0).unwrap();
        let task = task(2.0, 1, 2);
        let mut o = Outputs::new(2);
        let mut alone = plant(3.0);
        for k in 0..2 {
            let actions = [5.0, -0.5, f64::NAN, 0.0];
            batch
                .step_task(
                    &task,
                    &actions,
                    &[false, true],
                    |t| circle.sample(t),
                    o.view(),
                )
                .unwrap();
            alone.step(&Vector2::new(2.0, -0.5), 1e-3, 1).unwrap(); // clipped to the box
            assert_eq!(batch.plant(0).state(), alone.state());
            assert_eq!(batch.plant(1).time(), 0.0);
            let (one, _) = observed(&alone, &circle);
            assert_eq!(&o.obs[..7], &one);
            let p = (one[0] * one[0] + one[1] * one[1]).sqrt();
            assert_eq!(o.position[0], p);
            assert!((p - one[0].hypot(one[1])).abs() < 1e-15);
            assert_eq!(
                o.reward[0],
                -(p * p + 0.1 * (one[2] * one[2]) + 1e-4 * (4.0 + 0.25))
            );
            assert_eq!(
                (o.reward[1], o.terminated[1], o.truncated[1], o.steps[1]),
                (0.0, false, false, 0)
            );
            assert_eq!((o.steps[0], o.truncated[0]), (k + 1, k == 1));
            assert!(!o.terminated[0] && !o.diverged[0]);
        }
    }

    /// Copies that share a time share one sample of the reference, and every row is what the
    /// copy's own time gives.
    #[test]
    fn copies_at_one_time_sample_the_reference_once() {
        let mut batch = PlantBatch::new((0..6).map(|i| plant(i as f64)).collect()).unwrap();
        // times 0.5, 0.5, 1.25, 1.25, 0.5, 2.0 after the step below
        for (i, t) in [(2, 1.249), (3, 1.249), (5, 1.999)] {
            let s = batch.plant(i).state();
            batch.plant_mut(i).set_state(s, t).unwrap();
        }
        for i in [0, 1, 4] {
            let s = batch.plant(i).state();
            batch.plant_mut(i).set_state(s, 0.499).unwrap();
        }
        let circle = Circle::new(2.0, 1.0).unwrap();
        let calls = std::cell::Cell::new(0);
        let reference = |t| {
            calls.set(calls.get() + 1);
            circle.sample(t)
        };
        let mut o = Outputs::new(6);
        let actions = [0.5; 12];
        batch
            .step_task(
                &task(2.0, 1, 100),
                &actions,
                &[false; 6],
                reference,
                o.view(),
            )
            .unwrap();
        assert_eq!(calls.get(), 4, "one sample per run of equal times");
        for i in 0..6 {
            let (one, _) = observed(batch.plant(i), &circle);
            assert_eq!(&o.obs[7 * i..7 * (i + 1)], &one, "copy {i}");
            assert_eq!(o.times[i], batch.plant(i).time());
        }
        assert_eq!(o.times[0], o.times[4]);
        assert_ne!(o.times[0], o.times[2]);
    }

    /// Restarted copies get a fresh copy's rows; the others, and every score, stay.
    #[test]
    fn restarted_copies_are_observed_alone() {
        let mut batch = PlantBatch::new((0..4).map(|i| plant(i as f64)).collect()).unwrap();
        let circle = Circle::new(2.0, 1.0).unwrap();
        let task = task(2.0, 1, 100);
        let mut o = Outputs::new(4);
        for _ in 0..3 {
            batch
                .step_task(
                    &task,
                    &[0.7; 8],
                    &[false; 4],
                    |t| circle.sample(t),
                    o.view(),
                )
                .unwrap();
        }
        let before = (
            o.obs.clone(),
            o.reward.clone(),
            o.terminated.clone(),
            o.steps.clone(),
        );
        batch.replace(1, plant(-1.0));
        batch.replace(3, plant(5.0));
        let which = [false, true, false, true];
        batch
            .observe_restarted(&which, |t| circle.sample(t), o.view())
            .unwrap();
        for (i, &restarted) in which.iter().enumerate() {
            let rows = 7 * i..7 * (i + 1);
            if restarted {
                let (one, _) = observed(batch.plant(i), &circle);
                assert_eq!(&o.obs[rows], &one, "copy {i}");
                assert_eq!((o.steps[i], o.times[i], o.diverged[i]), (0, 0.0, false));
            } else {
                assert_eq!(&o.obs[rows.clone()], &before.0[rows], "copy {i}");
                assert_eq!(o.steps[i], before.3[i]);
            }
        }
        assert_eq!((o.reward, o.terminated), (before.1, before.2));
        assert!(batch
            .observe_restarted(&which[..3], |t| circle.sample(t), Outputs::new(4).view())
            .is_err());
    }

    #[test]
    fn bad_torques_are_named_and_step_nothing() {
        let mut batch = PlantBatch::new(vec![plant(0.0), plant(1.0)]).unwrap();
        let err = batch
            .step(&[0.0, 1.0, f64::NAN, 0.0], 1e-3, 1, None)
            .unwrap_err();
        assert!(err.to_string().starts_with("tau[1, 0]"), "{err}");
        assert_eq!(batch.plant(0).time(), 0.0);
        // a row left out of the step is not read
        batch
            .step(&[0.5, 1.0, f64::NAN, 0.0], 1e-3, 1, Some(&[true, false]))
            .unwrap();
        assert_eq!((batch.plant(0).time(), batch.plant(1).time()), (1e-3, 0.0));
        let err = batch.step(&[0.0; 3], 1e-3, 1, None).unwrap_err();
        assert!(err.to_string().contains("tau"), "{err}");
        assert!(PlantBatch::<UnicycleDynamics>::new(vec![])
            .unwrap_err()
            .to_string()
            .starts_with("num_envs"));
    }
}

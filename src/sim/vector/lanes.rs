//! The unicycle's copies stepped four (or eight) per pass on the lanes
//! ([`crate::sim::lanes`]): the same RK4 steps, the same numbers, bit for bit.
//!
//! Copies that integrate with RK4 go into lanes of the engine's width in index order; the few
//! left over, and copies of another method, are stepped one at a time. Each lane takes
//! [`PlantSimulator::step`]'s operations in the same order (the torque limit, the substeps'
//! times, RK4's stages, the clock on its grid, the divergence check), so a copy's state, clock,
//! held torque and last derivative are what stepping it alone gives.

use nalgebra::Vector2;

use super::{Command, PlantBatch, TaskOutputs, TrackingTask};
use crate::error::Result;
use crate::fastmath::lanes::Lanes;
use crate::plant::UnicycleDynamics;
use crate::reference::RefSample;
use crate::sim::continuous::grid_time;
use crate::sim::integrate::Method;
use crate::sim::lanes::plant::LanePlant;
use crate::sim::lanes::rk4::{stage_input, update};
use crate::sim::lanes::{Engine, Kernel};
use crate::sim::sampled::PlantSimulator;
use crate::validate;

type Copies = [PlantSimulator<UnicycleDynamics>];

impl PlantBatch<UnicycleDynamics> {
    /// [`PlantBatch::step`] on `engine`'s lanes (see the module's documentation): the same
    /// states and errors as [`PlantBatch::step`], bit for bit, for every engine.
    ///
    /// # Errors
    ///
    /// As [`PlantBatch::step`], and [`crate::Error::Invalid`] naming `width` for lanes of a
    /// width other than 1, 4 or 8.
    pub fn step_with(
        &mut self,
        engine: Engine,
        tau: &[f64],
        dt: f64,
        substeps: usize,
        active: Option<&[bool]>,
    ) -> Result<()> {
        self.step_by(tau, dt, substeps, active, |b, c, dt, n| {
            b.step_lanes(engine, c, dt, n)
        })
    }

    /// [`PlantBatch::step_task`] with the copies stepped on `engine`'s lanes: the same
    /// outputs, bit for bit, for every engine.
    ///
    /// # Errors
    ///
    /// As [`PlantBatch::step_task`], and [`crate::Error::Invalid`] naming `width` for lanes of
    /// a width other than 1, 4 or 8.
    pub fn step_task_with(
        &mut self,
        engine: Engine,
        task: &TrackingTask,
        actions: &[f64],
        fresh: &[bool],
        reference: impl Fn(f64) -> RefSample,
        out: TaskOutputs<'_>,
    ) -> Result<()> {
        // the scoring stays scalar: on lanes it measured no faster (gathering each copy's
        // measurement and reference sample into lanes costs what the shared sin/cos saves)
        self.step_task_by(task, actions, fresh, reference, out, |b, c, dt, n| {
            b.step_lanes(engine, c, dt, n)
        })
    }

    /// Hold `command(i)` on copy i as [`PlantBatch::step_scalar`] does, the copies that
    /// integrate with RK4 in lanes.
    fn step_lanes(
        &mut self,
        engine: Engine,
        command: &Command<'_>,
        dt: f64,
        substeps: usize,
    ) -> Result<()> {
        let kernel = match engine.width() {
            Some(w) => Kernel::for_width(w)?,
            None => return self.step_scalar(command, dt, substeps),
        };
        // the kernel's own width: without AVX2, lanes of 4 are one robot per pass
        let width = kernel.width();
        // arguments a step refuses: the copies give their own errors
        if substeps == 0 || validate::positive("dt", dt).is_err() {
            return self.step_scalar(command, dt, substeps);
        }
        let mut group = [0usize; 8];
        let mut filled = 0;
        let mut commands = [[0.0; 2]; 8];
        for i in 0..self.plants.len() {
            if self.diverged[i] {
                continue;
            }
            let Some(tau) = command(i) else { continue };
            if self.plants[i].method() != Method::Rk4 {
                self.step_copy(i, &tau, dt, substeps)?;
                continue;
            }
            (group[filled], commands[filled]) = (i, [tau[0], tau[1]]);
            filled += 1;
            if filled == width {
                let g = Group {
                    copies: &group[..width],
                    commands: &commands[..width],
                    dt,
                    substeps,
                };
                kernel.step_plants(&mut self.plants, &g, &mut self.diverged);
                filled = 0;
            }
        }
        for (&i, c) in group[..filled].iter().zip(&commands) {
            self.step_copy(i, &Vector2::new(c[0], c[1]), dt, substeps)?;
        }
        Ok(())
    }
}

/// One pass of the lanes: which copies, their commands (before the torque limit), the step and
/// its substeps.
struct Group<'a> {
    copies: &'a [usize],
    commands: &'a [[f64; 2]],
    dt: f64,
    substeps: usize,
}

impl Kernel {
    /// Step the copies of `group`, one per lane (`group` is as wide as the kernel), and flag
    /// those that diverge.
    fn step_plants(self, plants: &mut Copies, group: &Group<'_>, diverged: &mut [bool]) {
        match self {
            Kernel::Portable => step_portable::<1>(plants, group, diverged),
            // SAFETY: `Kernel::for_width` picks an AVX2 copy only where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2x4 => unsafe { step_avx2::<4>(plants, group, diverged) },
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2x8 => unsafe { step_avx2::<8>(plants, group, diverged) },
            #[cfg(not(target_arch = "x86_64"))]
            _ => unreachable!("only the portable copy is chosen off x86-64"),
        }
    }
}

/// [`step_group`] compiled for AVX2.
///
/// # Safety
///
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_avx2<const L: usize>(plants: &mut Copies, group: &Group<'_>, diverged: &mut [bool]) {
    step_group::<L>(plants, group, diverged)
}

/// [`step_group`] for any CPU.
fn step_portable<const L: usize>(plants: &mut Copies, group: &Group<'_>, diverged: &mut [bool]) {
    step_group::<L>(plants, group, diverged)
}

/// The state [q, v] of a unicycle.
const DIM: usize = 5;

/// [q', v'] of the lanes at state `y`, at times `t` (plus `offset`, as RK4's later stages
/// take them), under the torque `applied`.
#[inline(always)]
fn rhs<const L: usize>(
    plant: &LanePlant<'_, L>,
    t: &[f64; L],
    offset: Option<f64>,
    applied: [Lanes<L>; 2],
    y: &[Lanes<L>],
    dy: &mut [Lanes<L>],
) {
    let times = |i: usize| offset.map_or(t[i], |o| t[i] + o);
    plant.derivative(times, [y[3], y[4]], y[2].sin_cos(), applied, dy);
}

/// Step the `L` copies of `group` as [`PlantSimulator::step`] steps each.
#[inline(always)]
fn step_group<const L: usize>(plants: &mut Copies, group: &Group<'_>, diverged: &mut [bool]) {
    let idx: [usize; L] = std::array::from_fn(|i| group.copies[i]);
    let (y, applied, k1, next) = {
        let inputs: [_; L] = std::array::from_fn(|i| plants[idx[i]].step_inputs());
        let plant = LanePlant::new(std::array::from_fn(|i| inputs[i].0));
        let command = [0, 1].map(|j| Lanes::from_fn(|i| group.commands[i][j]));
        let applied = plant.applied(command);
        let mut y: [Lanes<L>; DIM] = std::array::from_fn(|j| Lanes::from_fn(|i| inputs[i].1[j]));
        let t0: [f64; L] = std::array::from_fn(|i| inputs[i].2);
        let h = group.dt / group.substeps as f64;
        let zero = [Lanes::splat(0.0); DIM];
        let (mut k, mut tmp) = ([zero; 4], zero);
        for j in 0..group.substeps {
            let t: [f64; L] = std::array::from_fn(|i| t0[i] + j as f64 * h);
            let half = 0.5 * h;
            let [k1, k2, k3, k4] = &mut k;
            rhs(&plant, &t, None, applied, &y, k1);
            stage_input(&mut tmp, &y, half, k1);
            rhs(&plant, &t, Some(half), applied, &tmp, k2);
            stage_input(&mut tmp, &y, half, k2);
            rhs(&plant, &t, Some(half), applied, &tmp, k3);
            stage_input(&mut tmp, &y, h, k3);
            rhs(&plant, &t, Some(h), applied, &tmp, k4);
            update(&mut y, h, [k1, k2, k3, k4]);
        }
        let next: [f64; L] = std::array::from_fn(|i| grid_time(t0[i], 1, group.dt));
        (y, applied, k[0], next)
    };
    for (i, &c) in idx.iter().enumerate() {
        let x: [f64; DIM] = std::array::from_fn(|j| y[j].0[i]);
        let k1: [f64; DIM] = std::array::from_fn(|j| k1[j].0[i]);
        let tau = Vector2::new(applied[0].0[i], applied[1].0[i]);
        diverged[c] |= plants[c].finish_step(tau, &x, &k1, next[i]);
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Vector2, Vector3};

    use super::super::tests::{task, Outputs};
    use super::*;
    use crate::chained::model::{Geometry, Inertia};
    use crate::plant::{BandLimitedNoise, PlantState, SensorNoise, SinusoidalDisturbance};
    use crate::reference::{Circle, Reference};

    /// Copy i: every number the lanes read differs (mass, inertia, geometry, disturbance and
    /// its noise, torque limit, friction, start, time); copy 5 integrates with Euler, copy 7
    /// has sensor noise.
    fn copy(i: usize) -> PlantSimulator<UnicycleDynamics> {
        let f = i as f64;
        let amplitude = if i.is_multiple_of(3) {
            [0.0, 0.0]
        } else {
            [0.3, 0.1 * f]
        };
        let d = SinusoidalDisturbance::new(amplitude, [1.0 + f, 2.0], [0.1 * f, 0.5]).unwrap();
        let mut dynamics = UnicycleDynamics::new(
            Inertia::new(0.3 + 0.05 * f, 0.8 + 0.1 * f).unwrap(),
            Geometry::new(0.1 + 0.01 * f, 0.5 + 0.02 * f).unwrap(),
            d,
        )
        .with_friction([0.01 * f, 0.02])
        .unwrap();
        if i.is_multiple_of(2) {
            dynamics = dynamics.with_torque_limit(2.0 + f).unwrap();
        }
        if i == 4 {
            dynamics =
                dynamics.with_noise_disturbance(BandLimitedNoise::new([0.2, 0.1], 5.0, 9).unwrap());
        }
        if i == 7 {
            let sensor = SensorNoise::new([1e-3; 3], [1e-3; 2], 100.0, 3).unwrap();
            dynamics = dynamics.with_sensor_noise(sensor);
        }
        let start = PlantState::new(Vector3::new(f, -0.5 * f, 0.3 * f), Vector2::new(0.1, -0.2));
        let method = if i == 5 { Method::Euler } else { Method::Rk4 };
        PlantSimulator::new(dynamics, start, 0.01 * f, method).unwrap()
    }

    fn batch(n: usize) -> PlantBatch<UnicycleDynamics> {
        PlantBatch::new((0..n).map(copy).collect()).unwrap()
    }

    fn engines() -> Vec<Engine> {
        let mut e = vec![
            Engine::Auto,
            Engine::Lanes(1),
            Engine::Lanes(4),
            Engine::Lanes(8),
        ];
        if Kernel::available().len() == 1 {
            e.truncate(2);
        }
        e
    }

    /// Everything a copy holds, -0.0 and NaN included.
    fn held(b: &PlantBatch<UnicycleDynamics>) -> Vec<String> {
        (0..b.len()).map(|i| format!("{:?}", b.plant(i))).collect()
    }

    #[test]
    fn every_engine_steps_each_copy_as_it_steps_alone() {
        for engine in engines() {
            let (mut alone, mut lanes) = (batch(11), batch(11));
            for k in 0..240u32 {
                let tau: Vec<f64> = (0..22)
                    .map(|j| (f64::from(k * 22 + j) * 0.37).sin() * 6.0)
                    .collect();
                let active: Vec<bool> = (0..11)
                    .map(|i| !(i + k as usize).is_multiple_of(7))
                    .collect();
                let substeps = 1 + k as usize % 3;
                if k == 100 {
                    // copy 2 blows up in both; the others go on
                    for b in [&mut alone, &mut lanes] {
                        let now = b.plant(2).time();
                        let x =
                            PlantState::new(Vector3::new(1.0, 0.0, 0.5), Vector2::new(1e300, 0.0));
                        b.plant_mut(2).set_state(x, now).unwrap();
                    }
                }
                let a = (!k.is_multiple_of(5)).then_some(&active[..]);
                alone.step(&tau, 1e-3, substeps, a).unwrap();
                lanes.step_with(engine, &tau, 1e-3, substeps, a).unwrap();
                assert_eq!(alone.diverged(), lanes.diverged(), "{engine:?} step {k}");
                assert_eq!(held(&alone), held(&lanes), "{engine:?} step {k}");
            }
            assert!(lanes.diverged()[2] && lanes.diverged().iter().filter(|&&d| d).count() == 1);
            // the copies moved, each its own way
            assert!(lanes.plant(9).time() > 0.2 && lanes.plant(9).state() != copy(9).state());
        }
    }

    #[test]
    fn bad_arguments_give_the_errors_of_the_scalar_step() {
        let mut b = batch(5);
        for (dt, substeps) in [(0.0, 1), (f64::NAN, 1), (1e-3, 0)] {
            let want = batch(5).step(&[1.0; 10], dt, substeps, None).unwrap_err();
            let got = b
                .step_with(Engine::Lanes(4), &[1.0; 10], dt, substeps, None)
                .unwrap_err();
            assert_eq!(want.to_string(), got.to_string());
        }
        let err = b
            .step_with(Engine::Lanes(3), &[1.0; 10], 1e-3, 1, None)
            .unwrap_err();
        assert!(err.to_string().starts_with("width"), "{err}");
        let err = b
            .step_with(Engine::Auto, &[1.0; 9], 1e-3, 1, None)
            .unwrap_err();
        assert!(err.to_string().contains("tau"), "{err}");
        assert_eq!(held(&b), held(&batch(5)), "nothing was stepped");
    }

    #[test]
    fn every_engine_gives_the_task_outputs_of_the_scalar_step() {
        let circle = Circle::new(2.0, 1.0).unwrap();
        let task = task(3.0, 2, 50);
        let n = 9;
        for engine in engines() {
            let (mut alone, mut lanes) = (batch(n), batch(n));
            let (mut oa, mut ol) = (Outputs::new(n), Outputs::new(n));
            for k in 0..120u32 {
                let actions: Vec<f64> = (0..2 * n as u32)
                    .map(|j| (f64::from(k * 18 + j) * 0.71).cos() * 5.0)
                    .collect();
                let fresh: Vec<bool> = (0..n).map(|i| (i as u32 + k).is_multiple_of(11)).collect();
                let sample = |t: f64| circle.sample(t);
                alone
                    .step_task(&task, &actions, &fresh, sample, oa.view())
                    .unwrap();
                lanes
                    .step_task_with(engine, &task, &actions, &fresh, sample, ol.view())
                    .unwrap();
                assert_eq!(format!("{oa:?}"), format!("{ol:?}"), "{engine:?} step {k}");
                assert_eq!(held(&alone), held(&lanes));
            }
            // copy i restarts whenever (i + k) % 11 == 0: its count and reward say when
            for i in 0..n {
                let since = (119 + i as u64) % 11;
                assert_eq!(ol.steps[i], since, "copy {i}");
                assert_eq!(ol.reward[i] == 0.0, since == 0, "copy {i}");
            }
        }
    }
}

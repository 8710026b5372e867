//! The lane-parallel engine: many independent runs of the paper's kind of closed loop advanced
//! in lockstep, one robot per SIMD lane: 4 (or 8) per pass compiled for AVX2 ([`Kernel`]; an
//! AVX-512 copy measured slower and is not built); on a CPU without AVX2 the batch uses the
//! scalar loop.
//!
//! A batch's runs are independent, so where one run is a chain of dependent operations that
//! wider registers cannot shorten, L runs are L chains side by side. The kernel
//! (`kernel.rs`) takes every operation of the scalar loop in the same order on [`Lanes`], so
//! each lane's metrics (and divergence, if it diverges) are those of the same scenario run
//! alone, bit for bit, whatever the width and whichever lanes it shares (tested).
//!
//! Which runs go into lanes ([`lane_key`]): a continuous-time RK4 run of the unicycle with
//! exact sensors (friction, torque limit and disturbances allowed), a circle in the world chart,
//! the Riccati planner and the neural controller with the diagonal network and the full,
//! unscaled input (the paper's or the error map). Runs that share the step, the horizon, the
//! logging stride and the network's size group together; any other run takes the scalar path.
//! [`crate::sim::batch::run_batch`] chooses by itself, so users change nothing.

#[cfg(feature = "scenario")]
mod kernel;
pub(crate) mod plant;
pub(crate) mod rk4;
#[cfg(feature = "scenario")]
mod run;

#[cfg(feature = "scenario")]
use std::sync::atomic::{AtomicBool, Ordering};

#[cfg(feature = "scenario")]
use crate::chained::model::Geometry;
#[cfg(feature = "scenario")]
use crate::control::neural::NeuralAdaptiveController;
use crate::error::{Error, Result};
#[cfg(feature = "scenario")]
use crate::metrics::Metrics;
#[cfg(feature = "scenario")]
use crate::planner::RiccatiPlanner;
#[cfg(feature = "scenario")]
use crate::plant::UnicycleDynamics;
#[cfg(feature = "scenario")]
use crate::reference::Circle;
#[cfg(feature = "scenario")]
use crate::scenario::Scenario;
#[cfg(feature = "scenario")]
use crate::sim::dispatch::{AnyChart, AnyController, AnyPlanner, AnyReference, ScenarioSimulator};
#[cfg(feature = "scenario")]
use crate::sim::integrate::Method;

pub use crate::fastmath::lanes::Lanes;

/// How a batch's runs are stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// Lanes of 4 robots where the runs group into them and the CPU has AVX2 (8 lanes measured
    /// no faster); the scalar loop otherwise, and on a CPU without AVX2.
    #[default]
    Auto,
    /// Every run by the scalar loop, one at a time.
    Scalar,
    /// Lanes of this many robots (1, 4 or 8), compiled for AVX2 ([`Kernel::for_width`]);
    /// without AVX2 the runs go through the lanes one robot per pass. One robot per pass is
    /// slower than the scalar loop: it is there to check the lanes. Results are the same for
    /// every width.
    Lanes(usize),
}

impl Engine {
    /// Parse "auto", "off" (the scalar loop), "1", "4" or "8" (as Python's `lanes`).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `engine`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(Engine::Auto),
            "off" => Ok(Engine::Scalar),
            "1" => Ok(Engine::Lanes(1)),
            "4" => Ok(Engine::Lanes(4)),
            "8" => Ok(Engine::Lanes(8)),
            other => Err(Error::Invalid {
                field: "lanes".into(),
                reason: format!(
                    "unknown value {other:?}; expected \"auto\", \"off\", 1, 4 or 8 (robots \
                     per pass)"
                ),
            }),
        }
    }

    /// The lane width this engine uses on this CPU (None: the scalar loop, which `Auto` is on
    /// a CPU without AVX2).
    pub fn width(self) -> Option<usize> {
        match self {
            Engine::Scalar => None,
            Engine::Lanes(l) => Some(l),
            // 8 lanes measured no faster (`cargo bench --bench lanes`) and spill more
            Engine::Auto => match isa() {
                Isa::Avx2 => Some(4),
                Isa::Portable => None,
            },
        }
    }
}

/// The instructions the kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Portable,
    Avx2,
}

fn isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
    }
    Isa::Portable
}

#[cfg(feature = "scenario")]
/// One robot's parts, borrowed from its scenario's simulator: the kinds the lanes take.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneParts<'a> {
    pub plant: &'a UnicycleDynamics,
    pub reference: &'a Circle,
    pub planner: &'a RiccatiPlanner<3>,
    pub controller: &'a NeuralAdaptiveController,
    centers: &'a [f64],
    inv_dim: f64,
}

#[cfg(feature = "scenario")]
impl<'a> LaneParts<'a> {
    /// The parts of `sim` when the lanes take its kinds (see the module's documentation).
    pub(crate) fn of(sim: &'a ScenarioSimulator) -> Option<Self> {
        if sim.method() != Method::Rk4 {
            return None;
        }
        let system = sim.system();
        let tracker = &system.tracker;
        let (
            AnyReference::Circle(reference),
            AnyChart::World(None),
            AnyPlanner::Riccati(planner),
            AnyController::Neural(controller),
        ) = (
            &tracker.reference.reference,
            &tracker.reference.chart,
            &tracker.planner,
            &tracker.controller,
        )
        else {
            return None;
        };
        let network = controller.network();
        let (centers, inv_dim) = network.diagonal_values()?;
        let full = controller.input().is_identity() && network.dim() == 10;
        (full && network.outputs() == 2 && system.plant.measures_exactly()).then_some(Self {
            plant: &system.plant,
            reference,
            planner,
            controller,
            centers,
            inv_dim,
        })
    }

    fn centers(&self) -> &[f64] {
        self.centers
    }

    fn inv_dim(&self) -> f64 {
        self.inv_dim
    }

    fn geometry(&self) -> &Geometry {
        self.controller.actuation()
    }
}

#[cfg(feature = "scenario")]
/// What runs must share to go into the same lanes: the step, the horizon, the logging stride,
/// the network's size (the bits of the two times).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LaneKey {
    dt: u64,
    t_end: u64,
    log_every: u64,
    nodes: usize,
}

#[cfg(feature = "scenario")]
/// The key of a scenario whose run the lanes take, None for one they do not (it builds the
/// scenario's simulator to see its parts).
pub fn lane_key(s: &Scenario) -> Option<LaneKey> {
    keyed(s, &s.build().ok()?).map(|(_, k)| k)
}

#[cfg(feature = "scenario")]
/// The parts and key of a scenario and its simulator, when the lanes take the run.
fn keyed<'a>(s: &Scenario, sim: &'a ScenarioSimulator) -> Option<(LaneParts<'a>, LaneKey)> {
    use crate::scenario::ModeSpec;
    if s.is_car() || s.simulation.mode != ModeSpec::Continuous {
        return None;
    }
    let parts = LaneParts::of(sim)?;
    let key = LaneKey {
        dt: s.simulation.dt.to_bits(),
        t_end: s.simulation.t_end.to_bits(),
        log_every: s.simulation.log_every,
        nodes: parts.controller.network().nodes(),
    };
    Some((parts, key))
}

#[cfg(feature = "scenario")]
/// A run's metrics and how it ended, as [`Scenario::run_metrics`] returns them.
pub type LaneOutcome = (Metrics, Result<()>);

#[cfg(feature = "scenario")]
/// Run `scenarios` (which share a [`LaneKey`]) in the lanes of `kernel`, metrics only, as
/// [`Scenario::run_metrics`] runs each with the same `thresholds`, `chunk_steps` and
/// `check_every`: the same numbers, bit for bit. `cancel` is polled every `check_every` steps.
///
/// # Errors
///
/// [`Error::Invalid`] naming `scenarios` when one is not for the lanes or they do not share a
/// key, `kernel` for a copy this CPU cannot run; [`Error::Interrupted`] when cancelled.
pub fn run_metrics(
    scenarios: &[&Scenario],
    kernel: Kernel,
    thresholds: &[f64],
    chunk_steps: u64,
    check_every: u64,
    cancel: &AtomicBool,
) -> Result<Vec<LaneOutcome>> {
    let sims = scenarios
        .iter()
        .map(|s| s.build())
        .collect::<Result<Vec<_>>>()?;
    let mut parts = Vec::with_capacity(sims.len());
    let mut key = None;
    for (i, (s, sim)) in scenarios.iter().zip(&sims).enumerate() {
        match keyed(s, sim) {
            Some((p, k)) if *key.get_or_insert(k) == k => parts.push(p),
            _ => {
                return Err(Error::Invalid {
                    field: format!("scenarios[{i}]"),
                    reason: "is not a run the lanes take, or does not share the first's step, \
                             horizon, log_every and network size"
                        .into(),
                })
            }
        }
    }
    let Some(first) = scenarios.first() else {
        return Ok(Vec::new());
    };
    let spec = run::Spec {
        t_end: first.simulation.t_end,
        step: first.simulation.dt,
        log_every: first.simulation.log_every,
        chunk_steps,
        check_every: check_every.max(1),
        thresholds,
        mass: scenarios.iter().map(|s| s.robot.mass).collect(),
        wheel_radius: scenarios.iter().map(|s| s.robot.wheel_radius).collect(),
        bound: sims.iter().map(|s| s.divergence_bound()).collect(),
        y0: sims.iter().map(|s| s.joint_state().to_vec()).collect(),
    };
    let interrupt = || cancel.load(Ordering::Relaxed);
    if !Kernel::available().contains(&kernel) {
        return Err(Error::Invalid {
            field: "kernel".into(),
            reason: format!("{kernel:?} needs instructions this CPU does not have"),
        });
    }
    let width = kernel.width();
    let mut out: Vec<LaneOutcome> = Vec::with_capacity(parts.len());
    for (group, offset) in parts.chunks(width).zip((0..).step_by(width)) {
        out.extend(kernel.run(group, &spec, offset, interrupt)?);
    }
    Ok(out)
}

/// A compiled copy of the lanes' loop: its width and the instructions it is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One robot at a time, for any CPU.
    Portable,
    /// 4 robots, AVX2.
    Avx2x4,
    /// 8 robots, AVX2 (two registers per number).
    Avx2x8,
}

impl Kernel {
    /// The copies this CPU can run.
    pub fn available() -> Vec<Kernel> {
        match isa() {
            Isa::Avx2 => vec![Kernel::Portable, Kernel::Avx2x4, Kernel::Avx2x8],
            Isa::Portable => vec![Kernel::Portable],
        }
    }

    /// The copy lanes of `width` robots use on this CPU: the AVX2 copies wherever the CPU has
    /// AVX2, the portable one elsewhere.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `width` unless it is 1, 4 or 8.
    pub fn for_width(width: usize) -> Result<Kernel> {
        Ok(match (isa(), width) {
            (Isa::Avx2, 8) => Kernel::Avx2x8,
            (Isa::Avx2, 4) => Kernel::Avx2x4,
            (_, 1 | 4 | 8) => Kernel::Portable,
            (_, w) => {
                return Err(Error::Invalid {
                    field: "width".into(),
                    reason: format!("must be 1, 4 or 8, got {w}"),
                })
            }
        })
    }

    /// Robots per pass.
    pub fn width(self) -> usize {
        match self {
            Kernel::Portable => 1,
            Kernel::Avx2x4 => 4,
            Kernel::Avx2x8 => 8,
        }
    }

    #[cfg(feature = "scenario")]
    /// One group of at most `width` runs (runs `offset..` of `spec`).
    fn run(
        self,
        group: &[LaneParts<'_>],
        spec: &run::Spec<'_>,
        offset: usize,
        interrupt: impl FnMut() -> bool,
    ) -> Result<Vec<LaneOutcome>> {
        match self {
            Kernel::Portable => {
                run::run_portable::<1>(fill(group), spec, lanes(group, offset), interrupt)
            }
            // SAFETY: `isa` reported the features each copy is compiled for.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2x4 => unsafe {
                run::run_avx2::<4>(fill(group), spec, lanes(group, offset), interrupt)
            },
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2x8 => unsafe {
                run::run_avx2::<8>(fill(group), spec, lanes(group, offset), interrupt)
            },
            #[cfg(not(target_arch = "x86_64"))]
            _ => unreachable!("only the portable copy is chosen off x86-64"),
        }
        .map(|mut o| {
            o.truncate(group.len());
            o
        })
    }
}

#[cfg(feature = "scenario")]
/// `L` lanes from a group of at most `L` runs, padded with copies of its last run.
fn fill<'a, const L: usize>(group: &[LaneParts<'a>]) -> [LaneParts<'a>; L] {
    let last = group.len() - 1;
    std::array::from_fn(|i| group[i.min(last)])
}

#[cfg(feature = "scenario")]
/// Which run of the batch each lane is (the padding repeats the last).
fn lanes<const L: usize>(group: &[LaneParts<'_>], offset: usize) -> [usize; L] {
    let last = group.len() - 1;
    std::array::from_fn(|i| offset + i.min(last))
}

//! The batch's side of the lanes: which scenarios' runs they take ([`lane_key`]), and running a
//! group of them metrics only ([`run_metrics`]).

use std::sync::atomic::{AtomicBool, Ordering};

use super::{run, Kernel};
use crate::chained::model::Geometry;
use crate::control::neural::NeuralAdaptiveController;
use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::planner::RiccatiPlanner;
use crate::plant::UnicycleDynamics;
use crate::reference::Circle;
use crate::scenario::Scenario;
use crate::sim::dispatch::{AnyChart, AnyController, AnyPlanner, AnyReference, ScenarioSimulator};
use crate::sim::integrate::Method;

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

    pub(crate) fn centers(&self) -> &[f64] {
        self.centers
    }

    pub(crate) fn inv_dim(&self) -> f64 {
        self.inv_dim
    }

    pub(crate) fn geometry(&self) -> &Geometry {
        self.controller.actuation()
    }
}

/// What runs must share to go into the same lanes: the step, the horizon, the logging stride,
/// the network's size (the bits of the two times).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LaneKey {
    dt: u64,
    t_end: u64,
    log_every: u64,
    nodes: usize,
}

/// The key of a scenario whose run the lanes take, None for one they do not (it builds the
/// scenario's simulator to see its parts).
pub fn lane_key(s: &Scenario) -> Option<LaneKey> {
    keyed(s, &s.build().ok()?).map(|(_, k)| k)
}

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

/// A run's metrics and how it ended, as [`Scenario::run_metrics`] returns them.
pub type LaneOutcome = (Metrics, Result<()>);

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

impl Kernel {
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

/// `L` lanes from a group of at most `L` runs, padded with copies of its last run.
fn fill<'a, const L: usize>(group: &[LaneParts<'a>]) -> [LaneParts<'a>; L] {
    let last = group.len() - 1;
    std::array::from_fn(|i| group[i.min(last)])
}

/// Which run of the batch each lane is (the padding repeats the last).
fn lanes<const L: usize>(group: &[LaneParts<'_>], offset: usize) -> [usize; L] {
    let last = group.len() - 1;
    std::array::from_fn(|i| offset + i.min(last))
}

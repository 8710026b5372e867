//! The simulator a scenario describes, whichever robot and mode: one value that the whole-run
//! entry points ([`Scenario::run`], [`Scenario::run_metrics`]) build once and run in pieces.

use crate::error::Result;
use crate::scenario::{ModeSpec, SampledScenarioSimulator, Scenario};
use crate::sim::dispatch::car::{CarSampledSimulator, CarScenarioSimulator};
use crate::sim::dispatch::ScenarioSimulator;
use crate::sim::log::Log;

/// The built simulator of a scenario.
#[allow(clippy::large_enum_variant)] // one per run
pub(crate) enum Built {
    /// The unicycle's continuous loop (run with the paper's parts chosen once per run).
    Continuous(ScenarioSimulator),
    /// The unicycle's sampled-data loop.
    Sampled(SampledScenarioSimulator),
    /// The car's continuous loop.
    Car(Box<CarScenarioSimulator>),
    /// The car's sampled-data loop.
    CarSampled(Box<CarSampledSimulator>),
}

impl Built {
    /// Validate `s` and build the simulator of its robot and mode.
    pub(crate) fn of(s: &Scenario) -> Result<Self> {
        Ok(match (s.is_car(), s.simulation.mode) {
            (false, ModeSpec::Continuous) => Built::Continuous(s.build()?),
            (false, ModeSpec::Sampled) => Built::Sampled(s.build_sampled()?),
            (true, ModeSpec::Continuous) => Built::Car(Box::new(s.build_car()?)),
            (true, ModeSpec::Sampled) => Built::CarSampled(Box::new(s.build_car_sampled()?)),
        })
    }

    /// Number of adaptive weights.
    pub(crate) fn weight_len(&self) -> usize {
        match self {
            Built::Continuous(sim) => sim.weight_len(),
            Built::Sampled(sim) => sim.weights().len(),
            Built::Car(sim) => sim.weight_len(),
            Built::CarSampled(sim) => sim.weights().len(),
        }
    }

    /// A log for the run to `t_end` with steps `dt` (a sampled loop's are its ticks).
    pub(crate) fn new_log(&self, t_end: f64, dt: f64, log_every: u64) -> Result<Log> {
        match self {
            Built::Continuous(sim) => sim.new_log(t_end, dt, log_every),
            Built::Sampled(sim) => sim.new_log(t_end, log_every),
            Built::Car(sim) => sim.new_log(t_end, dt, log_every),
            Built::CarSampled(sim) => sim.new_log(t_end, log_every),
        }
    }

    /// Run to `t_end` with steps `dt` (a sampled loop's are its ticks) into `log`.
    pub(crate) fn run_into(
        &mut self,
        t_end: f64,
        dt: f64,
        log_every: u64,
        log: &mut Log,
        check_every: u64,
        interrupt: impl FnMut() -> bool,
    ) -> Result<()> {
        match self {
            Built::Continuous(sim) => crate::sim::dispatch::run_into_dispatched(
                sim,
                t_end,
                dt,
                log_every,
                log,
                check_every,
                interrupt,
            ),
            Built::Sampled(sim) => sim.run_into_with(t_end, log_every, log, check_every, interrupt),
            Built::Car(sim) => sim.run_into_with(t_end, dt, log_every, log, check_every, interrupt),
            Built::CarSampled(sim) => {
                sim.run_into_with(t_end, log_every, log, check_every, interrupt)
            }
        }
    }
}

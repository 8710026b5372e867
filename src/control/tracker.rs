//! The control pipeline from a measurement to a torque: reference -> chained transform ->
//! planner (17) -> controller (22)-(23). The simulator calls it inside every integration stage;
//! a sampled-data controller calls it once per tick. Same code in both modes.

use std::marker::PhantomData;

use crate::chained::unicycle::HeadingTrig;
use crate::control::signals::Signals;
use crate::control::{AdaptiveController, ControlOutput};
use crate::error::Result;
use crate::planner::KinematicPlanner;
use crate::plant::Measurement;
use crate::reference::ChainedReference;

/// One evaluation of the control law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<const N: usize = 3> {
    /// The signals the controller saw.
    pub signals: Signals<N>,
    /// What it returned.
    pub output: ControlOutput,
}

/// Reference, planner and controller composed into one measurement-to-torque map, for a chain of
/// length `N` (3 for the unicycle).
#[derive(Debug, Clone, PartialEq)]
pub struct Tracker<R, K, C, const N: usize = 3> {
    /// The desired trajectory.
    pub reference: R,
    /// The kinematic planner (17)-(18).
    pub planner: K,
    /// The dynamic controller (22)-(23).
    pub controller: C,
    chain: PhantomData<[(); N]>,
}

impl<const N: usize, R, K, C> Tracker<R, K, C, N>
where
    R: ChainedReference<N>,
    K: KinematicPlanner<N>,
    C: AdaptiveController<N>,
{
    /// Compose the three parts.
    pub fn new(reference: R, planner: K, controller: C) -> Self {
        Self {
            reference,
            planner,
            controller,
            chain: PhantomData,
        }
    }

    /// Evaluate the control law at time `t` for measurement `m` (with `trig` = sin/cos of the
    /// measured heading) and weights `w`; the weight rate goes into `w_dot`.
    #[inline(always)]
    pub fn evaluate(
        &mut self,
        t: f64,
        m: &Measurement<N>,
        trig: HeadingTrig,
        w: &[f64],
        w_dot: &mut [f64],
    ) -> Result<Evaluation<N>> {
        let point = self.reference.chart_point(t, m, trig)?;
        let reference = self.reference.chained(t);
        let signals = Signals::compute(m, point, reference, &self.planner);
        let output = self.controller.control(&signals, w, w_dot)?;
        Ok(Evaluation { signals, output })
    }
}

//! The control pipeline from a measurement to a torque: reference -> chained transform ->
//! planner (17) -> controller (22)-(23). The simulator calls it inside every integration stage;
//! a sampled-data controller calls it once per tick. Same code in both modes.

use crate::control::signals::Signals;
use crate::control::{AdaptiveController, ControlOutput};
use crate::error::Result;
use crate::planner::KinematicPlanner;
use crate::plant::Measurement;
use crate::reference::Reference;
use crate::system::unicycle::HeadingTrig;

/// One evaluation of the control law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The signals the controller saw.
    pub signals: Signals,
    /// What it returned.
    pub output: ControlOutput,
}

/// Reference, planner and controller composed into one measurement-to-torque map.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracker<R, K, C> {
    /// The desired trajectory.
    pub reference: R,
    /// The kinematic planner (17)-(18).
    pub planner: K,
    /// The dynamic controller (22)-(23).
    pub controller: C,
}

impl<R: Reference, K: KinematicPlanner<3>, C: AdaptiveController> Tracker<R, K, C> {
    /// Compose the three parts.
    pub fn new(reference: R, planner: K, controller: C) -> Self {
        Self {
            reference,
            planner,
            controller,
        }
    }

    /// Evaluate the control law at time `t` for measurement `m` (with `trig` = sin/cos of the
    /// measured heading) and weights `w`; the weight rate goes into `w_dot`.
    #[inline(always)]
    pub fn evaluate(
        &mut self,
        t: f64,
        m: &Measurement,
        trig: HeadingTrig,
        w: &[f64],
        w_dot: &mut [f64],
    ) -> Result<Evaluation> {
        let point = self.reference.chart_point(t, m, trig)?;
        let reference = self.reference.chained(t);
        let signals = Signals::compute(m, point, reference, &self.planner);
        let output = self.controller.control(&signals, w, w_dot)?;
        Ok(Evaluation { signals, output })
    }
}

//! The unicycle's dynamics (29) for `L` robots, one per lane: what the closed loop's kernel and
//! the vector environment's plant batch both step.
//!
//! Every operation is [`UnicycleDynamics`]'s own (its torque limit, then its derivative) in the
//! same order on [`Lanes`], so lane i is that robot's plant bit for bit. The disturbance d(t) is
//! the plant's own code, called lane by lane at each lane's time.

use crate::fastmath::lanes::{Lanes, Mask};
use crate::plant::UnicycleDynamics;

type V<const L: usize> = Lanes<L>;

/// The numbers of `L` unicycles' dynamics, one robot per lane.
#[derive(Debug, Clone)]
pub(crate) struct LanePlant<'a, const L: usize> {
    plants: [&'a UnicycleDynamics; L],
    inv_m: V<L>,
    inv_i: V<L>,
    inv_r: V<L>,
    half_axle: V<L>,
    friction: [V<L>; 2],
    limit: V<L>,
    limited: Mask<L>,
    any_limit: bool,
    /// some lane's plant has a disturbance d(t)
    disturbed: bool,
}

impl<'a, const L: usize> LanePlant<'a, L> {
    /// The dynamics of these plants, lane i the i-th.
    pub(crate) fn new(plants: [&'a UnicycleDynamics; L]) -> Self {
        #[inline(always)]
        fn lanes<const L: usize>(
            plants: &[&UnicycleDynamics; L],
            f: impl Fn(&UnicycleDynamics) -> f64,
        ) -> Lanes<L> {
            Lanes::from_fn(|i| f(plants[i]))
        }
        let gather = |f: fn(&UnicycleDynamics) -> f64| lanes(&plants, f);
        let limited: Mask<L> = std::array::from_fn(|i| plants[i].torque_limit().is_some());
        Self {
            inv_m: gather(|p| p.inverses()[0]),
            inv_i: gather(|p| p.inverses()[1]),
            inv_r: gather(|p| p.inverses()[2]),
            half_axle: gather(|p| p.geometry().half_axle),
            friction: [gather(|p| p.friction()[0]), gather(|p| p.friction()[1])],
            limit: gather(|p| p.torque_limit().unwrap_or(f64::INFINITY)),
            limited,
            any_limit: limited.iter().any(|&b| b),
            disturbed: plants.iter().any(|p| p.is_disturbed()),
            plants,
        }
    }

    /// The torque the wheels apply for the command `tau`: each lane's torque limit, if any
    /// ([`UnicycleDynamics::saturate`]).
    #[inline(always)]
    pub(crate) fn applied(&self, tau: [V<L>; 2]) -> [V<L>; 2] {
        if !self.any_limit {
            return tau;
        }
        tau.map(|tj| {
            let clamped = tj.zip(self.limit, |x, m| x.clamp(-m, m));
            Lanes::select(self.limited, clamped, tj)
        })
    }

    /// [q', v'] into `dy[..5]` at the velocities `v`, the heading's `sin` and `cos` and lane
    /// i's time `t(i)`, under the wheels' torque `applied` (after the limit).
    #[inline(always)]
    pub(crate) fn derivative(
        &self,
        t: impl Fn(usize) -> f64,
        v: [V<L>; 2],
        (sin, cos): (V<L>, V<L>),
        applied: [V<L>; 2],
        dy: &mut [V<L>],
    ) {
        let zero = Lanes::splat(0.0);
        // d(t) = 0 exactly for an undisturbed plant (subtracting it changes no bit)
        let mut d = [zero; 2];
        if self.disturbed {
            for (i, plant) in self.plants.iter().enumerate() {
                let di = plant.total_disturbance(t(i));
                (d[0].0[i], d[1].0[i]) = (di[0], di[1]);
            }
        }
        dy[0] = v[0] * cos;
        dy[1] = v[0] * sin;
        dy[2] = v[1];
        let force = (applied[0] + applied[1]) * self.inv_r - d[0] - self.friction[0] * v[0];
        let torque = self.half_axle * (applied[0] - applied[1]) * self.inv_r
            - d[1]
            - self.friction[1] * v[1];
        dy[3] = force * self.inv_m;
        dy[4] = torque * self.inv_i;
    }
}

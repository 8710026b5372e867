//! The closed loop of `L` robots in lockstep, one per lane: plant (29), the world chart, the
//! Riccati planner (17)-(18) and the neural law (22)-(23), integrated by RK4.
//!
//! This is [`crate::sim::continuous::ClosedLoop`] of the scenario kinds the lanes take (see
//! [`super::LaneParts`]) with every operation of its evaluation and of the RK4 step taken in the
//! same order on [`Lanes`], so lane i is the robot run alone, bit for bit (tested against the
//! scalar loop in `tests/lanes.rs`). The few parts that are cheap and differ in kind per lane (the
//! reference's samples, the disturbance d(t), a boundary layer's tanh) are the scalar components'
//! own code, called lane by lane.

use crate::fastmath::lanes::{Lanes, Mask};

use super::circle::{LaneChained, LaneCircle};
use super::plant::LanePlant;
use super::rk4::{stage_input, update};
use super::LaneParts;
use crate::control::input_map::InputMap;
use crate::control::Switching;

type V<const L: usize> = Lanes<L>;

/// What the first stage of a step keeps for the step's record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Capture<const L: usize> {
    /// The commanded torque.
    pub tau: [V<L>; 2],
    /// The largest activation.
    pub psi_max: V<L>,
}

/// The network's input as every node reads it: the mean and spread of z, and the weight law's
/// gain times u_e.
struct NodeInput<const L: usize> {
    mean: V<L>,
    spread: V<L>,
    e: [V<L>; 2],
}

/// W^T psi in four accumulators per output, and the largest activation.
struct Sums<const L: usize> {
    nn: [[V<L>; 4]; 2],
    psi_max: V<L>,
}

/// Lane i of `f(parts[i])`.
#[inline(always)]
fn gather<const L: usize>(parts: &[LaneParts<'_>; L], f: impl Fn(&LaneParts<'_>) -> f64) -> V<L> {
    Lanes::from_fn(|i| f(&parts[i]))
}

/// A 3 x 3 matrix of lanes from one per lane.
fn gather_matrix<const L: usize>(
    parts: &[LaneParts<'_>; L],
    f: impl Fn(&LaneParts<'_>) -> nalgebra::Matrix3<f64>,
) -> [[V<L>; 3]; 3] {
    let m: [nalgebra::Matrix3<f64>; L] = std::array::from_fn(|i| f(&parts[i]));
    std::array::from_fn(|r| std::array::from_fn(|c| Lanes::from_fn(|i| m[i][(r, c)])))
}

/// P x for a 3 x 3 P, from the first product as the planner's `mat_vec`.
#[inline(always)]
fn mat_vec<const L: usize>(p: &[[V<L>; 3]; 3], x: &[V<L>; 3]) -> [V<L>; 3] {
    let row = |i: usize| {
        let mut acc = p[i][0] * x[0];
        acc += p[i][1] * x[1];
        acc += p[i][2] * x[2];
        acc
    };
    [row(0), row(1), row(2)]
}

/// The closed loop of `L` robots (see the module's documentation).
pub(crate) struct LaneLoop<'a, const L: usize> {
    parts: [LaneParts<'a>; L],
    /// the plant (29)
    plant: LanePlant<'a, L>,
    /// the reference
    circle: LaneCircle<L>,
    // the planner (17)-(18)
    gain_x1: V<L>,
    inv_r2: V<L>,
    p_pos: [[V<L>; 3]; 3],
    p_neg: [[V<L>; 3]; 3],
    // the law (22)-(23)
    k1: [V<L>; 2],
    k2: [V<L>; 2],
    adapt: V<L>,
    leakage: V<L>,
    leaky: Mask<L>,
    any_leak: bool,
    /// every lane switches with sgn (else each lane's own `Switching::apply`)
    sign: bool,
    c_half_axle: V<L>,
    c_scale: V<L>,
    error_input: Mask<L>,
    centers: Vec<V<L>>,
    inv_width_sq: Vec<V<L>>,
    dim: V<L>,
    inv_dim: V<L>,
    // the RK4 step's buffers
    k: [Vec<V<L>>; 4],
    tmp: Vec<V<L>>,
}

impl<'a, const L: usize> LaneLoop<'a, L> {
    /// The loop of these robots, which [`super::LaneParts::of`] has checked share the network's
    /// size.
    pub(crate) fn new(parts: [LaneParts<'a>; L]) -> Self {
        let nodes = parts[0].controller.network().nodes();
        let dim = 5 + 2 * nodes;
        let node = |f: &dyn Fn(&LaneParts<'_>, usize) -> f64| -> Vec<V<L>> {
            (0..nodes)
                .map(|j| Lanes::from_fn(|i| f(&parts[i], j)))
                .collect()
        };
        let centers = node(&|p, j| p.centers()[j]);
        let inv_width_sq = node(&|p, j| p.controller.network().inv_width_sq()[j]);
        let leakage = gather(&parts, |p| p.controller.gains().leakage);
        let leaky = std::array::from_fn(|i| leakage.0[i] != 0.0);
        let zeros = || vec![Lanes::splat(0.0); dim];
        Self {
            plant: LanePlant::new(std::array::from_fn(|i| parts[i].plant)),
            circle: LaneCircle::new(std::array::from_fn(|i| parts[i].reference)),
            gain_x1: gather(&parts, |p| p.planner.gains().0),
            inv_r2: gather(&parts, |p| p.planner.gains().1),
            p_pos: gather_matrix(&parts, |p| *p.planner.p(1.0)),
            p_neg: gather_matrix(&parts, |p| *p.planner.p(-1.0)),
            k1: [
                gather(&parts, |p| p.controller.gains().k1[0]),
                gather(&parts, |p| p.controller.gains().k1[1]),
            ],
            k2: [
                gather(&parts, |p| p.controller.gains().k2[0]),
                gather(&parts, |p| p.controller.gains().k2[1]),
            ],
            adapt: gather(&parts, |p| p.controller.adapt_gain()),
            leakage,
            leaky,
            any_leak: leaky.iter().any(|&b| b),
            sign: parts
                .iter()
                .all(|p| p.controller.gains().switching == Switching::Sign),
            c_half_axle: gather(&parts, |p| p.geometry().half_axle),
            // as the input map's B2^+ computes it
            c_scale: gather(&parts, |p| {
                p.geometry().wheel_radius / (2.0 * p.geometry().half_axle)
            }),
            error_input: std::array::from_fn(|i| {
                parts[i].controller.input().map() == InputMap::Error
            }),
            centers,
            inv_width_sq,
            dim: gather(&parts, |p| p.controller.network().dim() as f64),
            inv_dim: gather(&parts, |p| p.inv_dim()),
            k: [zeros(), zeros(), zeros(), zeros()],
            tmp: zeros(),
            parts,
        }
    }

    /// The robots' references.
    pub(crate) fn circle(&self) -> &LaneCircle<L> {
        &self.circle
    }

    /// Length of each robot's joint state [q, v, W].
    pub(crate) fn state_len(&self) -> usize {
        self.tmp.len()
    }

    /// One evaluation of the closed loop at (t, y): the derivative into `dy`, the torque the
    /// plants apply returned, and with `KEEP` what the step's record needs.
    #[inline(always)]
    fn stage<const KEEP: bool>(
        &self,
        t: f64,
        y: &[V<L>],
        dy: &mut [V<L>],
    ) -> ([V<L>; 2], Option<Capture<L>>) {
        let parts = &self.parts;
        let (q, v) = ([y[0], y[1], y[2]], [y[3], y[4]]);
        let (sin, cos) = q[2].sin_cos();
        // the world chart (the measurement is the state: no sensor noise in the lanes)
        let x = [q[2], q[0] * sin - q[1] * cos, q[0] * cos + q[1] * sin];
        let u = [v[1], v[0] - v[1] * x[1]];
        let zero = Lanes::splat(0.0);
        let LaneChained {
            x: rx,
            x_dot: rx_dot,
            u: ru,
            u_dot: ru_dot,
        } = self.circle.chained(t);
        // the chained kinematics (11)
        let x_dot = [u[0], x[2] * u[0], u[1]];
        // the planner (17)
        let x_e = [x[0] - rx[0], x[1] - rx[1], x[2] - rx[2]];
        let x_e_dot = [
            x_dot[0] - rx_dot[0],
            x_dot[1] - rx_dot[1],
            x_dot[2] - rx_dot[2],
        ];
        let (u1d, u1d_dot) = (ru[0], ru_dot[0]);
        let negative = u1d.lt(Lanes::splat(0.0));
        let p: [[V<L>; 3]; 3] = std::array::from_fn(|r| {
            std::array::from_fn(|c| Lanes::select(negative, self.p_neg[r][c], self.p_pos[r][c]))
        });
        let (p_xe, p_xe_dot) = (mat_vec(&p, &x_e), mat_vec(&p, &x_e_dot));
        let k1 = self.gain_x1;
        let g = u1d.abs() * self.inv_r2;
        let g_dot = u1d.sgn() * u1d_dot * self.inv_r2;
        let u_star = [-k1 * x_e[0] + ru[0], -g * p_xe[2] + ru[1]];
        let u_star_dot = [
            -k1 * x_e_dot[0] + ru_dot[0],
            -g_dot * p_xe[2] - g * p_xe_dot[2] + ru_dot[1],
        ];
        let cross = [p_xe[0] + x[2] * p_xe[1], p_xe[2]];
        // the network input (20): [X, X', u*, u*'] or [x_e, x_e', u*, u*']
        let pick = |e: V<L>, paper: V<L>| Lanes::select(self.error_input, e, paper);
        let a = [pick(x_e[0], x[0]), pick(x_e[1], x[1]), pick(x_e[2], x[2])];
        let b = [
            pick(x_e_dot[0], x_dot[0]),
            pick(x_e_dot[1], x_dot[1]),
            pick(x_e_dot[2], x_dot[2]),
        ];
        let z = [
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            u_star[0],
            u_star[1],
            u_star_dot[0],
            u_star_dot[1],
        ];
        // its mean and spread about the mean, as the network's diagonal layout takes them
        let shift = z[0];
        let (mut s, mut s2) = ([zero; 4], [zero; 4]);
        for (j, &zj) in z.iter().enumerate() {
            let e = zj - shift;
            s[j % 4] += e;
            s2[j % 4] += e * e;
        }
        let sum = (s[0] + s[1]) + (s[2] + s[3]);
        let sum2 = (s2[0] + s2[1]) + (s2[2] + s2[3]);
        let offset = sum * self.inv_dim;
        let spread = sum2 - sum * offset;
        let (mean, spread) = (shift + offset, Lanes::select(spread.gt(zero), spread, zero));
        // the activations (10), W^T psi and the weight law (23), node by node
        let (w, w_dot) = (&y[5..], &mut dy[5..]);
        let e = [
            self.adapt * (u[0] - u_star[0]),
            self.adapt * (u[1] - u_star[1]),
        ];
        let mut sums = Sums {
            nn: [[zero; 4]; 2],
            psi_max: zero,
        };
        let input = NodeInput { mean, spread, e };
        // blocks of four nodes, node j into accumulator j % 4, with the last block partial
        let blocks = self
            .centers
            .chunks(4)
            .zip(self.inv_width_sq.chunks(4))
            .zip(w.chunks(8).zip(w_dot.chunks_mut(8)));
        for ((c, iw), (wb, wdb)) in blocks {
            self.block(&mut sums, &input, c, iw, wb, wdb);
        }
        let Sums {
            nn: [nn0, nn1],
            psi_max,
        } = sums;
        let nn = [
            (nn0[0] + nn0[1]) + (nn0[2] + nn0[3]),
            (nn1[0] + nn1[1]) + (nn1[2] + nn1[3]),
        ];
        // the robust part of (22) and B2^+
        let u_e = [u[0] - u_star[0], u[1] - u_star[1]];
        let sw = if self.sign {
            [u_e[0].sgn(), u_e[1].sgn()]
        } else {
            u_e.map(|e| Lanes::from_fn(|i| parts[i].controller.gains().switching.apply(e.0[i])))
        };
        let force = |j: usize| nn[j] + (-u_e[j] * self.k1[j] - sw[j] * self.k2[j] - cross[j] * 2.0);
        let f = [force(0), force(1)];
        let (l, sc) = (self.c_half_axle, self.c_scale);
        let tau = [
            sc * (f[0] - (x[1] - l) * f[1]),
            sc * (-f[0] + (x[1] + l) * f[1]),
        ];
        // the plant (29), after its torque limit
        let applied = self.plant.applied(tau);
        self.plant.derivative(|_| t, v, (sin, cos), applied, dy);
        let capture = KEEP.then_some(Capture { tau, psi_max });
        (applied, capture)
    }

    /// Up to four nodes (`c`, `iw` their centers and widths, `w`, `w_dot` their rows), node k
    /// of the block into accumulator k. Each node is its own call with a constant k, so the
    /// accumulators are values the compiler keeps in registers (a loop over k indexed them in
    /// memory, and the largest activation became a masked store).
    #[inline(always)]
    fn block(
        &self,
        sums: &mut Sums<L>,
        input: &NodeInput<L>,
        c: &[V<L>],
        iw: &[V<L>],
        w: &[V<L>],
        w_dot: &mut [V<L>],
    ) {
        let n = c.len();
        self.node(sums, input, 0, (c[0], iw[0]), &w[..2], &mut w_dot[..2]);
        if n > 1 {
            self.node(sums, input, 1, (c[1], iw[1]), &w[2..4], &mut w_dot[2..4]);
        }
        if n > 2 {
            self.node(sums, input, 2, (c[2], iw[2]), &w[4..6], &mut w_dot[4..6]);
        }
        if n > 3 {
            self.node(sums, input, 3, (c[3], iw[3]), &w[6..8], &mut w_dot[6..8]);
        }
    }

    /// Node j's activation (10) with its center and width `cw`, its share of W^T psi (into
    /// accumulator `k` = j % 4, as the scalar network's four accumulators) and its rows of the
    /// weight law (23): `w` and `w_dot` start at the node's row.
    #[inline(always)]
    fn node(
        &self,
        sums: &mut Sums<L>,
        input: &NodeInput<L>,
        k: usize,
        cw: (V<L>, V<L>),
        w: &[V<L>],
        w_dot: &mut [V<L>],
    ) {
        let (c, iw) = cw;
        let off = input.mean - c;
        let dist = input.spread + self.dim * off * off;
        let psi = (-dist * iw).exp();
        sums.psi_max = Lanes::select(psi.gt(sums.psi_max), psi, sums.psi_max);
        let (w0, w1) = (w[0], w[1]);
        sums.nn[0][k] += w0 * psi;
        sums.nn[1][k] += w1 * psi;
        let (r0, r1) = (-psi * input.e[0], -psi * input.e[1]);
        if self.any_leak {
            let (l0, l1) = (r0 - self.leakage * w0, r1 - self.leakage * w1);
            w_dot[0] = Lanes::select(self.leaky, l0, r0);
            w_dot[1] = Lanes::select(self.leaky, l1, r1);
        } else {
            w_dot[0] = r0;
            w_dot[1] = r1;
        }
    }

    /// The evaluation at (t, y) without stepping (a run's final record): what the record
    /// needs, and the torque the plants apply for it.
    #[inline(always)]
    pub(crate) fn evaluate(&mut self, t: f64, y: &[V<L>]) -> (Capture<L>, [V<L>; 2]) {
        let mut dy = std::mem::take(&mut self.tmp);
        let (applied, capture) = self.stage::<true>(t, y, &mut dy);
        self.tmp = dy;
        (capture.expect("the first stage keeps its capture"), applied)
    }

    /// One classical RK4 step of `y` in place from time `t` with step `h`, as the scalar
    /// integrator takes it; returns the first stage's capture and the torque applied over the
    /// step (the stages' weighted sum).
    #[inline(always)]
    pub(crate) fn step(&mut self, t: f64, y: &mut [V<L>], h: f64) -> (Capture<L>, [V<L>; 2]) {
        let [mut k1, mut k2, mut k3, mut k4] = std::mem::take(&mut self.k);
        let mut tmp = std::mem::take(&mut self.tmp);
        let half = 0.5 * h;
        let (a, capture) = self.stage::<true>(t, y, &mut k1);
        let mut applied = [a[0] * (1.0 / 6.0), a[1] * (1.0 / 6.0)];
        stage_input(&mut tmp, y, half, &k1);
        let (a, _) = self.stage::<false>(t + half, &tmp, &mut k2);
        applied = [
            applied[0] + a[0] * (1.0 / 3.0),
            applied[1] + a[1] * (1.0 / 3.0),
        ];
        stage_input(&mut tmp, y, half, &k2);
        let (a, _) = self.stage::<false>(t + half, &tmp, &mut k3);
        applied = [
            applied[0] + a[0] * (1.0 / 3.0),
            applied[1] + a[1] * (1.0 / 3.0),
        ];
        stage_input(&mut tmp, y, h, &k3);
        let (a, _) = self.stage::<false>(t + h, &tmp, &mut k4);
        applied = [
            applied[0] + a[0] * (1.0 / 6.0),
            applied[1] + a[1] * (1.0 / 6.0),
        ];
        update(y, h, [&k1, &k2, &k3, &k4]);
        self.k = [k1, k2, k3, k4];
        self.tmp = tmp;
        (capture.expect("the first stage keeps its capture"), applied)
    }
}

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
mod batch;
#[cfg(feature = "scenario")]
mod circle;
#[cfg(feature = "scenario")]
mod kernel;
pub(crate) mod plant;
pub(crate) mod rk4;
#[cfg(feature = "scenario")]
mod run;

#[cfg(feature = "scenario")]
pub(crate) use batch::LaneParts;
#[cfg(feature = "scenario")]
pub use batch::{lane_key, run_metrics, LaneKey, LaneOutcome};

use crate::error::{Error, Result};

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
}

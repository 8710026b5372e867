//! The robot as a chained system: its physical parameters ([`model`]) and its chained form
//! (the unicycle's transform T1, T2, the chained kinematics and the transformed dynamics M2,
//! C2, B2 of (7), in [`unicycle`]).

pub mod model;
pub mod unicycle;

//! What the host measures itself, as functions and statistics over what they are given (never
//! over the `Simulation`): rows against their unit and scale, the URDF's joint limits, the
//! clearance to obstacles, how fast the command changes, timings, what the loop idealises, and
//! the paper's figures beside a run's. The tick phases that feed them are in `sim/`.

pub(crate) mod clearance;
pub(crate) mod command;
pub(crate) mod fidelity;
pub(crate) mod histogram;
pub(crate) mod joints;
pub(crate) mod paper;
pub(crate) mod rows;
pub(crate) mod scale;
pub(crate) mod unit;

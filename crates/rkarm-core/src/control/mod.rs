//! Closing the loop: controllers for any arm ([`crate::models::ArmModel`]; the
//! planar chain by default) and whole closed-loop runs.
//!
//! Layout: [`reference`](mod@reference) set points and quintic paths; [`law`] the control
//! laws (the 2024 paper's PID, a torque PID, PD with gravity compensation,
//! computed torque), torque limits, sampling and the controller's own model;
//! [`closed_loop`] the arm under a controller as an `OdeSystem` with state
//! `[x, theta, theta']`, with an [`external`] torque of the user's own on the
//! plant if given; [`simulate`](mod@simulate) whole runs, continuous or
//! sampled-and-held, with the torques recorded; [`metrics`] per-joint
//! step-response figures; [`batch`] many runs in parallel (rayon), packs of
//! them in SIMD lanes by [`packs`].

pub mod batch;
pub mod closed_loop;
pub mod external;
pub mod law;
pub mod metrics;
pub mod packs;
pub mod reference;
pub mod simulate;

#[cfg(test)]
mod tests;

pub use batch::{simulate_batch, BatchOptions, BatchRun};
pub use closed_loop::{ClosedLoop, StepOutputs};
pub use external::ExternalTorque;
pub use law::{CompiledLaw, Controller, Law};
pub use reference::Reference;
pub use simulate::{simulate, simulate_limited, Stepping, Trajectory};

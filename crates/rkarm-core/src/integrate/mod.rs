//! Integration: [`system`] right-hand sides (the `OdeSystem` trait and the
//! built-in systems); [`steppers`] one step of any method family; [`driver`]
//! the fixed-step driver and the solution type both drivers fill;
//! [`adaptive`] the adaptive driver; [`dense`] the steps' interpolants;
//! [`compiled`] a right-hand side behind a C function pointer; [`ensemble`]
//! many runs of one method in parallel.

pub mod adaptive;
pub mod compiled;
pub mod dense;
pub mod driver;
pub mod ensemble;
pub mod steppers;
pub mod system;

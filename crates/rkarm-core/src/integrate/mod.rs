//! Integration: [`system`] right-hand sides (the `OdeSystem` trait and the
//! built-in systems); [`steppers`] one step of any method family; [`driver`]
//! the fixed-step driver and the solution type both drivers fill;
//! [`adaptive`] the adaptive driver; [`dense`] the steps' interpolants.

pub mod adaptive;
pub mod dense;
pub mod driver;
pub mod steppers;
pub mod system;

//! rkarm-core: explicit Runge-Kutta methods kept as exact data, one generic
//! stepper, a fixed-step driver and built-in systems. Pure Rust: the Python
//! binding lives in the `rkarm-py` crate.
//!
//! Layout, by layer (each uses only those above it): [`methods`] the methods
//! as exact data (coefficients, method files, the registry, their f64 form);
//! [`analysis`] order conditions on rooted trees; [`integrate`] right-hand
//! sides, the steppers of every method family and the fixed-step and adaptive
//! drivers; [`models`] arm dynamics; [`control`] control laws, closed loops,
//! batches and their packs. [`error`] is shared by all.

pub mod analysis;
pub mod control;
pub mod error;
pub mod integrate;
pub mod methods;
pub mod models;

pub use error::{CoreError, Result};
pub use num_rational::BigRational;

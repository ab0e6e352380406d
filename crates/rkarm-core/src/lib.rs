//! rkarm-core: explicit Runge-Kutta methods kept as exact data, one generic
//! stepper, a fixed-step driver and built-in systems. Pure Rust: the Python
//! binding lives in the `rkarm-py` crate.
//!
//! Layout: [`number`] exact coefficients; [`method`] method files, validation
//! and computed order; [`trees`] and [`order`] the order conditions;
//! [`registry`] the built-in methods; [`tableau`] the f64 form; [`system`]
//! right-hand sides; [`steppers`] one step of any method family; [`driver`]
//! fixed-step and [`adaptive`] adaptive integrations; [`models`] arm
//! dynamics; [`control`] closed loops, batches and their packs.

pub mod adaptive;
pub mod control;
pub mod dense;
pub mod driver;
pub mod error;
pub mod method;
pub mod models;
pub mod number;
pub mod order;
pub mod registry;
pub mod special;
pub mod steppers;
pub mod system;
pub mod tableau;
pub mod trees;

pub use error::{CoreError, Result};
pub use num_rational::BigRational;

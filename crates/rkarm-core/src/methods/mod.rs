//! The methods as data: [`number`] exact coefficients; [`spec`] method files,
//! their validation and computed order; [`registry`] the built-in methods;
//! [`tableau`] the f64 form a stepper runs; [`special`] the papers' special
//! families (nonlinear means, limiting formulas) and their files.

pub mod number;
pub mod registry;
pub mod spec;
pub mod special;
pub mod tableau;

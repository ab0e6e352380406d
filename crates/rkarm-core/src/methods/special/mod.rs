//! The papers' special methods, which are not Butcher tableaux:
//! RK4 on nonlinear means of the slopes ([`means`]) and limiting formulas that
//! use the second derivative y'' = f_t + f_y f ([`limiting`]).

pub mod files;
pub mod limiting;
pub mod means;

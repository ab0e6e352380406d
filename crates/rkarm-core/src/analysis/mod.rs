//! Analysis of methods: [`trees`] the rooted trees and their elementary
//! weights, [`order`] the order conditions checked in exact arithmetic.

pub mod order;
pub mod trees;

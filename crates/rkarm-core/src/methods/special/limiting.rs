//! Limiting formulas (Senthilkumar 2008, sec. 4; H. Ono): explicit formulas
//! that use f1 = f(t, x) and the second derivative f2 = x'' = f_t + f_x f at
//! the start of the step,
//!   x_i = x + h (a_i1 f1 + sum_{j} a_ij f_j + h alpha_i f2),  f_i = f(t + c_i h, x_i),
//!   x+  = x + h (b_1 f1 + sum_j b_j f_j + h beta2 f2).
//! The f-stages are numbered here 0..m (stage 0 is f1); the paper numbers them
//! 1, 3, 4, ... because it counts f2 as stage 2.

/// A limiting formula in floating point.
#[derive(Debug, Clone)]
pub struct LimitingScheme {
    pub name: String,
    /// Abscissae of the f-stages (`c[0] = 0`).
    pub c: Vec<f64>,
    /// Row i holds a_ij for j < i (over the f-stages).
    pub a: Vec<Vec<f64>>,
    pub alpha: Vec<f64>,
    pub b: Vec<f64>,
    pub beta2: f64,
    pub order: usize,
}

impl LimitingScheme {
    pub fn stages(&self) -> usize {
        self.c.len()
    }
}

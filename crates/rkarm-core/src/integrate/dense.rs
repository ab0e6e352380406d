//! Dense output: one polynomial per accepted step,
//! y(t_n + theta h) = y_n + sum_{k=1..deg} theta^k Q_k, with Q_k = h sum_i P_ik K_i
//! for a method's own continuous extension, or the cubic Hermite polynomial
//! through (y_n, f_n) and (y_n+1, f_n+1) otherwise.

use crate::methods::tableau::DenseTableau;

/// All the step polynomials of a run (or just the current step's).
#[derive(Debug, Clone, Default)]
pub struct DenseSegments {
    pub n: usize,
    pub degree: usize,
    /// Start time, signed step and state at the start of each segment.
    pub t0: Vec<f64>,
    pub h: Vec<f64>,
    pub y0: Vec<f64>,
    /// degree * n coefficients per segment: q[(seg*degree + k-1)*n + i].
    pub q: Vec<f64>,
}

impl DenseSegments {
    pub fn new(n: usize, degree: usize) -> Self {
        DenseSegments { n, degree, ..Default::default() }
    }

    pub fn len(&self) -> usize {
        self.t0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t0.is_empty()
    }

    pub fn clear(&mut self) {
        self.t0.clear();
        self.h.clear();
        self.y0.clear();
        self.q.clear();
    }

    /// Append the segment of a step from its stages (own continuous extension).
    pub fn push_own(&mut self, d: &DenseTableau, t: f64, h: f64, y: &[f64], stages: &[f64]) {
        let n = self.n;
        self.t0.push(t);
        self.h.push(h);
        self.y0.extend_from_slice(y);
        let start = self.q.len();
        self.q.resize(start + self.degree * n, 0.0);
        for (i, row) in d.p.iter().enumerate() {
            let ki = &stages[i * n..(i + 1) * n];
            for (k, &pik) in row.iter().enumerate() {
                if pik != 0.0 {
                    let w = h * pik;
                    let qk = &mut self.q[start + k * n..start + (k + 1) * n];
                    for (x, kv) in qk.iter_mut().zip(ki) {
                        *x += w * kv;
                    }
                }
            }
        }
    }

    /// Append the cubic Hermite segment through (y0, f0) and (y1, f1).
    pub fn push_hermite(&mut self, t: f64, h: f64, y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64]) {
        let n = self.n;
        self.t0.push(t);
        self.h.push(h);
        self.y0.extend_from_slice(y0);
        let start = self.q.len();
        self.q.resize(start + self.degree * n, 0.0);
        for i in 0..n {
            let d = y1[i] - y0[i];
            self.q[start + i] = h * f0[i];
            self.q[start + n + i] = 3.0 * d - h * (2.0 * f0[i] + f1[i]);
            self.q[start + 2 * n + i] = h * (f0[i] + f1[i]) - 2.0 * d;
        }
    }

    /// Evaluate segment `seg` at time t into `out`.
    pub fn eval_segment(&self, seg: usize, t: f64, out: &mut [f64]) {
        let n = self.n;
        let theta = (t - self.t0[seg]) / self.h[seg];
        let base = seg * self.degree * n;
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = 0.0;
            for k in (0..self.degree).rev() {
                acc = (acc + self.q[base + k * n + i]) * theta;
            }
            *o = self.y0[seg * n + i] + acc;
        }
    }

    /// The segment containing t (the first or last one outside the span).
    pub fn find(&self, t: f64) -> usize {
        let forward = self.h.first().is_none_or(|h| *h > 0.0);
        // segments are ordered in the direction of integration
        let idx = if forward { self.t0.partition_point(|&s| s <= t) } else { self.t0.partition_point(|&s| s >= t) };
        idx.saturating_sub(1).min(self.len().saturating_sub(1))
    }

    /// Evaluate at any t of the integrated span.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        self.eval_segment(self.find(t), t, out);
    }
}

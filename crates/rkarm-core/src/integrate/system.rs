//! Right-hand sides y' = f(t, y). A system writes f into a caller-owned slice,
//! so stepping allocates nothing.

use crate::error::{CoreError, Result};

pub trait OdeSystem {
    /// Dimension of the state.
    fn dim(&self) -> usize;
    /// Write f(t, y) into `dydt` (both of length `dim()`).
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()>;

    /// Write the exact second derivative y'' = f_t + f_y f at (t, y), given
    /// f = f(t, y), and return true; return false when the system cannot
    /// (the limiting formulas then fall back to a difference quotient if asked).
    fn second_derivative(&mut self, _t: f64, _y: &[f64], _f: &[f64], _out: &mut [f64]) -> Result<bool> {
        Ok(false)
    }
}

/// y' = A y + b, with A dense n x n (row-major). The papers' reduced arm model
/// is one such system.
#[derive(Debug, Clone)]
pub struct LinearSystem {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl LinearSystem {
    pub fn new(a: Vec<f64>, b: Vec<f64>) -> Result<LinearSystem> {
        let n = b.len();
        if a.len() != n * n {
            return Err(CoreError::invalid(
                "A",
                format!("expected an {n} x {n} matrix to match b of length {n}, found {} entries", a.len()),
            ));
        }
        if a.iter().chain(&b).any(|x| !x.is_finite()) {
            return Err(CoreError::invalid("A, b", "entries must be finite"));
        }
        Ok(LinearSystem { n, a, b })
    }
}

impl OdeSystem for LinearSystem {
    fn dim(&self) -> usize {
        self.n
    }
    #[inline]
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let n = self.n;
        for (i, out) in dydt.iter_mut().enumerate() {
            let row = &self.a[i * n..(i + 1) * n];
            *out = row.iter().zip(y).fold(self.b[i], |acc, (a, y)| acc + a * y);
        }
        Ok(())
    }
    /// y'' = A f exactly (b is constant).
    fn second_derivative(&mut self, _t: f64, _y: &[f64], f: &[f64], out: &mut [f64]) -> Result<bool> {
        let n = self.n;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.a[i * n..(i + 1) * n].iter().zip(f).map(|(a, x)| a * x).sum();
        }
        Ok(true)
    }
}

/// The restricted three-body problem (Arenstorf's orbits): a satellite under
/// the Earth (mass 1 - mu, at -mu) and the Moon (mass mu, at 1 - mu) in the
/// rotating frame; state (x, y, x', y'). Hairer, Norsett, Wanner, Solving
/// ODEs I, sec. II.0, eq. (0.1); mu = 0.012277471 for the Earth-Moon system.
#[derive(Debug, Clone, Copy)]
pub struct ThreeBody {
    pub mu: f64,
}

impl OdeSystem for ThreeBody {
    fn dim(&self) -> usize {
        4
    }
    #[inline]
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<()> {
        let (mu, mu1) = (self.mu, 1.0 - self.mu);
        let r1 = (y[0] + mu).powi(2) + y[1] * y[1];
        let r2 = (y[0] - mu1).powi(2) + y[1] * y[1];
        let (d1, d2) = (r1 * r1.sqrt(), r2 * r2.sqrt());
        f[0] = y[2];
        f[1] = y[3];
        f[2] = y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2;
        f[3] = y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2;
        Ok(())
    }
}

/// The Kepler two-body problem q'' = -q / |q|^3 in the plane; state
/// (q1, q2, p1, p2). From q = (1 - e, 0), p = (0, sqrt((1 + e)/(1 - e))) the
/// orbit is an ellipse of eccentricity e and period 2 pi (Hairer, Norsett,
/// Wanner, Solving ODEs I, sec. II.10, problem "Kepler").
#[derive(Debug, Clone, Copy)]
pub struct Kepler;

impl OdeSystem for Kepler {
    fn dim(&self) -> usize {
        4
    }
    #[inline]
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<()> {
        let r2 = y[0] * y[0] + y[1] * y[1];
        let r3 = r2 * r2.sqrt();
        f[0] = y[2];
        f[1] = y[3];
        f[2] = -y[0] / r3;
        f[3] = -y[1] / r3;
        Ok(())
    }
}

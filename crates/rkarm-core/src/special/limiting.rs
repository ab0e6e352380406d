//! Limiting formulas (Senthilkumar 2008, sec. 4; H. Ono): explicit formulas
//! that use f1 = f(t, x) and the second derivative f2 = x'' = f_t + f_x f at
//! the start of the step,
//!   x_i = x + h (a_i1 f1 + sum_{j} a_ij f_j + h alpha_i f2),  f_i = f(t + c_i h, x_i),
//!   x+  = x + h (b_1 f1 + sum_j b_j f_j + h beta2 f2).
//! The f-stages are numbered here 0..m (stage 0 is f1); the paper numbers them
//! 1, 3, 4, ... because it counts f2 as stage 2.

use crate::error::{CoreError, Result};
use crate::system::OdeSystem;

/// How x'' = f_t + f_x f is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SecondDerivative {
    /// From the system itself (exact: dual numbers or a Jacobian); an error if
    /// the system cannot provide it.
    Exact,
    /// Forward difference (f(t + d, x + d f) - f(t, x)) / d, d = delta (1 + |t| + |x|)/(1 + |f|):
    /// one extra evaluation of f, an error of order d in x'' (H. Ono's numerical variants).
    Forward { delta: f64 },
    /// Central difference, two extra evaluations, an error of order d^2.
    Central { delta: f64 },
}

impl SecondDerivative {
    /// The default increment of the forward difference: sqrt(eps), balancing
    /// truncation (d) against round-off (eps / d).
    pub const FORWARD_DELTA: f64 = 1.490_116_119_384_765_6e-8;
    /// eps^(1/3) for the central difference.
    pub const CENTRAL_DELTA: f64 = 6.055_454_452_393_343e-6;
}

/// "exact", "forward", "central", or "forward:DELTA" / "central:DELTA" with an increment DELTA > 0.
impl std::str::FromStr for SecondDerivative {
    type Err = CoreError;

    fn from_str(spec: &str) -> Result<SecondDerivative> {
        let (kind, delta) = match spec.split_once(':') {
            Some((k, d)) => (k, Some(d.parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0))),
            None => (spec, None),
        };
        let bad = || {
            CoreError::invalid(
                "second_derivative",
                format!("'{spec}' is not 'exact', 'forward', 'central' (or 'forward:DELTA' with DELTA > 0)"),
            )
        };
        match (kind, delta) {
            (_, Some(None)) => Err(bad()),
            ("exact", None) => Ok(SecondDerivative::Exact),
            ("forward", d) => {
                Ok(SecondDerivative::Forward { delta: d.flatten().unwrap_or(SecondDerivative::FORWARD_DELTA) })
            }
            ("central", d) => {
                Ok(SecondDerivative::Central { delta: d.flatten().unwrap_or(SecondDerivative::CENTRAL_DELTA) })
            }
            _ => Err(bad()),
        }
    }
}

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

/// x'' at (t, y) given f = f(t, y), by the chosen route.
pub fn second_derivative<S: OdeSystem + ?Sized>(
    sys: &mut S,
    mode: SecondDerivative,
    (t, y, f): (f64, &[f64], &[f64]),
    probe: &mut [f64],
    work: &mut [f64],
    out: &mut [f64],
) -> Result<u64> {
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    match mode {
        SecondDerivative::Exact => {
            if sys.second_derivative(t, y, f, out)? {
                Ok(0)
            } else {
                Err(CoreError::invalid(
                    "second_derivative",
                    "this right-hand side provides no exact y'' (give jac= or jvp=, or use a difference quotient)",
                ))
            }
        }
        SecondDerivative::Forward { delta } => {
            let d = delta * (1.0 + t.abs() + norm(y)) / (1.0 + norm(f));
            for ((p, yi), fi) in probe.iter_mut().zip(y).zip(f) {
                *p = yi + d * fi;
            }
            sys.rhs(t + d, probe, work)?;
            for ((o, w), fi) in out.iter_mut().zip(work.iter()).zip(f) {
                *o = (w - fi) / d;
            }
            Ok(1)
        }
        SecondDerivative::Central { delta } => {
            let d = delta * (1.0 + t.abs() + norm(y)) / (1.0 + norm(f));
            for ((p, yi), fi) in probe.iter_mut().zip(y).zip(f) {
                *p = yi + d * fi;
            }
            sys.rhs(t + d, probe, out)?;
            for ((p, yi), fi) in probe.iter_mut().zip(y).zip(f) {
                *p = yi - d * fi;
            }
            sys.rhs(t - d, probe, work)?;
            for (o, w) in out.iter_mut().zip(work.iter()) {
                *o = (*o - w) / (2.0 * d);
            }
            Ok(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_derivative_sources_parse() {
        let parse = |s: &str| s.parse::<SecondDerivative>();
        assert_eq!(parse("exact").unwrap(), SecondDerivative::Exact);
        assert_eq!(parse("forward:1e-7").unwrap(), SecondDerivative::Forward { delta: 1e-7 });
        assert_eq!(parse("central").unwrap(), SecondDerivative::Central { delta: SecondDerivative::CENTRAL_DELTA });
        for bad in ["sideways", "exact:1e-7", "forward:-1", "forward:nan", "central:"] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("second_derivative: '{bad}' is not 'exact'")), "{e}");
        }
    }
}

//! Fourth-order Runge-Kutta on nonlinear means (Evans; Sanugi & Evans 1994;
//! Evans & Yaakub; the 2012 paper's RKCeM):
//! y+ = y + (h/3) sum_{i=1..3} M(k_i, k_{i+1}), component by component, with
//! k1 = f(t, y), k2 = f(t + a1 h, y + h a1 k1),
//! k3 = f(t + (a2 + a3) h, y + h (a2 k1 + a3 k2)),
//! k4 = f(t + (a4 + a5 + a6) h, y + h (a4 k1 + a5 k2 + a6 k3)).
//!
//! Every mean is made odd-symmetric, M(-a, -b) = -M(a, b): the roots are
//! taken of |ab| (or of the sum of squares) and given the common sign of a and
//! b. The guard ("sign" rule, docs/nonlinear-means.md): for every mean but the
//! arithmetic one, a pair of slopes of opposite signs (a b < 0) uses (a + b)/2
//! instead, and the replacement is counted (`crate::integrate::steppers::MeanStepper`'s `mean_fallbacks`); a = b = 0
//! gives 0. Every value is then between a and b. (A rule that fell back only
//! where a + b = 0 would let the harmonic-type means return values far outside
//! [a, b] for slopes of opposite signs, e.g. HM(-0.0124, 0.0126) = -1.41.)

use crate::error::{CoreError, Result};

/// The mean applied to neighbouring slopes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mean {
    Arithmetic,
    Geometric,
    Harmonic,
    Centroidal,
    Heronian,
    Contraharmonic,
    RootMeanSquare,
}

/// A mean's name or short name (case and surrounding blanks ignored).
impl std::str::FromStr for Mean {
    type Err = CoreError;

    fn from_str(name: &str) -> Result<Mean> {
        Ok(match name.trim().to_lowercase().as_str() {
            "arithmetic" | "am" => Mean::Arithmetic,
            "geometric" | "gm" => Mean::Geometric,
            "harmonic" | "hm" => Mean::Harmonic,
            "centroidal" | "cem" => Mean::Centroidal,
            "heronian" | "hem" => Mean::Heronian,
            "contraharmonic" | "com" => Mean::Contraharmonic,
            "rms" | "root-mean-square" => Mean::RootMeanSquare,
            _ => return Err(CoreError::invalid("mean", format!("'{name}' is not one of {}", Mean::NAMES))),
        })
    }
}

impl Mean {
    /// The names [`Mean`]'s `from_str` takes (each also by its short name: am, gm, hm, cem, hem, com).
    pub const NAMES: &'static str = "arithmetic, geometric, harmonic, centroidal, heronian, contraharmonic, rms";

    pub fn name(&self) -> &'static str {
        match self {
            Mean::Arithmetic => "arithmetic",
            Mean::Geometric => "geometric",
            Mean::Harmonic => "harmonic",
            Mean::Centroidal => "centroidal",
            Mean::Heronian => "heronian",
            Mean::Contraharmonic => "contraharmonic",
            Mean::RootMeanSquare => "rms",
        }
    }

    /// M(a, b), and whether the guard replaced it by (a + b)/2.
    #[inline]
    pub fn apply(&self, a: f64, b: f64) -> (f64, bool) {
        let am = 0.5 * (a + b);
        if *self == Mean::Arithmetic {
            return (am, false);
        }
        if a * b < 0.0 {
            return (am, true);
        }
        if a == 0.0 && b == 0.0 {
            return (0.0, false);
        }
        let sum = a + b;
        // the common sign of a and b (one of them may be 0)
        let sign = sum.signum();
        let value = match self {
            Mean::Arithmetic => am,
            Mean::Harmonic => 2.0 * a * b / sum,
            Mean::Centroidal => 2.0 * (a * a + a * b + b * b) / (3.0 * sum),
            Mean::Contraharmonic => (a * a + b * b) / sum,
            Mean::Geometric => sign * (a * b).sqrt(),
            Mean::Heronian => (sum + sign * (a * b).sqrt()) / 3.0,
            Mean::RootMeanSquare => sign * (0.5 * (a * a + b * b)).sqrt(),
        };
        (value, false)
    }
}

/// A nonlinear-mean RK4 method: the mean and a1..a6.
#[derive(Debug, Clone)]
pub struct MeanScheme {
    pub name: String,
    pub mean: Mean,
    pub a: [f64; 6],
    /// The order used by error control (step doubling) and reports.
    pub order: usize,
}

impl MeanScheme {
    pub fn new(name: &str, mean: Mean, a: [f64; 6], order: usize) -> Result<MeanScheme> {
        if a.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::invalid("a", "coefficients must be finite"));
        }
        Ok(MeanScheme { name: name.to_string(), mean, a, order })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn means_are_odd_symmetric_and_means() {
        let all = [
            Mean::Arithmetic,
            Mean::Geometric,
            Mean::Harmonic,
            Mean::Centroidal,
            Mean::Heronian,
            Mean::Contraharmonic,
            Mean::RootMeanSquare,
        ];
        for m in all {
            for (a, b) in [(1.0, 2.0), (0.3, 0.7), (5.0, 5.0)] {
                let (v, g) = m.apply(a, b);
                let (w, _) = m.apply(-a, -b);
                assert!(!g && (v + w).abs() < 1e-15, "{m:?}");
                assert!(v >= a.min(b) - 1e-15 && v <= a.max(b) + 1e-15, "{m:?} {v}");
                assert!((m.apply(a, a).0 - a).abs() < 1e-15);
            }
        }
        assert_eq!(Mean::Geometric.apply(4.0, 9.0).0, 6.0);
        assert_eq!(Mean::Geometric.apply(-4.0, -9.0).0, -6.0);
        assert_eq!(Mean::Harmonic.apply(1.0, 3.0).0, 1.5);
        assert!((Mean::Centroidal.apply(1.0, 2.0).0 - 14.0 / 9.0).abs() < 1e-15);
    }

    #[test]
    fn guards_replace_undefined_means_and_count() {
        assert_eq!(Mean::Harmonic.apply(1.0, -1.0), (0.0, true));
        assert_eq!(Mean::Geometric.apply(2.0, -1.0), (0.5, true));
        assert_eq!(Mean::Heronian.apply(-3.0, 1.0), (-1.0, true));
        assert_eq!(Mean::Centroidal.apply(0.0, 0.0), (0.0, false));
        // opposite signs near cancellation: the arithmetic mean, inside [a, b]
        let (v, g) = Mean::Harmonic.apply(-0.0124, 0.0126);
        assert!(g && (v - 0.0001).abs() < 1e-15);
        assert_eq!(Mean::Arithmetic.apply(-1.0, 3.0), (1.0, false));
        // one slope zero: defined, no fallback
        assert_eq!(Mean::Geometric.apply(0.0, 4.0), (0.0, false));
    }

    #[test]
    fn means_parse_by_name_and_short_name() {
        assert_eq!(" CeM ".parse::<Mean>().unwrap(), Mean::Centroidal);
        assert_eq!("root-mean-square".parse::<Mean>().unwrap(), Mean::RootMeanSquare);
        let e = "median".parse::<Mean>().unwrap_err().to_string();
        assert_eq!(e, format!("mean: 'median' is not one of {}", Mean::NAMES));
    }
}

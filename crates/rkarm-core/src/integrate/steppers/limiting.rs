//! The stepper of the limiting formulas ([`LimitingScheme`]; the formulas are
//! described in [`crate::methods::special::limiting`]) and the ways it obtains y''.

use super::sums::{add_scaled, linear_combination};
use super::{Counters, Stages, Stepper};
use crate::error::{CoreError, Result};
use crate::integrate::system::OdeSystem;
use crate::methods::special::limiting::LimitingScheme;
use std::ops::Deref;

#[derive(Debug, Clone)]
pub struct LimitingStepper<S> {
    /// The scheme, borrowed or owned (see [`super::TableauStepper`]).
    scheme: S,
    /// How y'' is obtained: the family's option, fixed at construction.
    mode: SecondDerivative,
    /// The f-stages (stage 0 is f(t, y)).
    f: Stages,
    /// y'' at the start of the step, and the difference quotients' scratch.
    f2: Vec<f64>,
    probe: Vec<f64>,
    work: Vec<f64>,
    /// Evaluations of y'' (exact, or one difference quotient each).
    n_second: u64,
}

impl<S: Deref<Target = LimitingScheme>> LimitingStepper<S> {
    pub fn new(scheme: S, n: usize, mode: SecondDerivative) -> Self {
        LimitingStepper {
            f: Stages::new(n, scheme.stages()),
            scheme,
            mode,
            f2: vec![0.0; n],
            probe: vec![0.0; n],
            work: vec![0.0; n],
            n_second: 0,
        }
    }
}

impl<Sc: Deref<Target = LimitingScheme>> Stepper for LimitingStepper<Sc> {
    fn order(&self) -> usize {
        self.scheme.order
    }

    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        let sc = &*self.scheme;
        self.f.first(sys, t, y)?;
        let f1 = self.f.stage(0);
        let extra = second_derivative(sys, self.mode, (t, y, f1), &mut self.probe, &mut self.work, &mut self.f2)?;
        self.f.count_evaluations(extra);
        self.n_second += 1;
        let (h2, f2) = (h * h, &self.f2);
        for i in 1..sc.stages() {
            self.f.eval_with(sys, i, t + sc.c[i] * h, |state, done| {
                // entries on and above the diagonal are zero (checked at load)
                linear_combination(state, Some(y), h, &sc.a[i][..i], done);
                add_scaled(state, h2, sc.alpha[i], f2);
            })?;
        }
        self.f.combine(y_new, y, h, &sc.b);
        add_scaled(y_new, h2, sc.beta2, &self.f2);
        Ok(())
    }

    fn stages(&self) -> &Stages {
        &self.f
    }

    fn stages_mut(&mut self) -> &mut Stages {
        &mut self.f
    }

    fn counters(&self) -> Counters {
        Counters { second_derivatives: self.n_second, mean_fallbacks: 0 }
    }
}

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

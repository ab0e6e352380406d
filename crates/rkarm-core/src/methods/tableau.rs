//! The floating-point form of a method that the stepper runs.

use crate::methods::number::{is_decimal, to_f64};
use crate::methods::spec::ExactTableau;
use num_rational::BigRational;
use num_traits::{One, Zero};

/// A continuous extension in f64: b_i(theta) = `sum_k p[i][k] theta^(k+1)`.
#[derive(Debug, Clone)]
pub struct DenseTableau {
    pub order: usize,
    pub degree: usize,
    /// Rows per stage (method stages, then extra stages), `degree` entries each.
    pub p: Vec<Vec<f64>>,
    pub c_extra: Vec<f64>,
    /// Row j holds stages + j entries.
    pub a_extra: Vec<Vec<f64>>,
    /// Extra stage j is f(t + h, y_new) itself (row = b, c = 1): reused, not evaluated.
    pub is_step_end: Vec<bool>,
}

/// An explicit Butcher tableau in f64, ready for stepping.
#[derive(Debug, Clone)]
pub struct Tableau {
    pub name: String,
    pub stages: usize,
    /// Row-major s x s, zero on and above the diagonal.
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    /// (order, weights) of each embedded solution.
    pub embedded: Vec<(usize, Vec<f64>)>,
    pub dense: Option<DenseTableau>,
    pub fsal: bool,
    pub order: usize,
}

fn value(text: &str, exact: &BigRational) -> f64 {
    // a decimal string parses to the correctly rounded double directly
    if is_decimal(text) {
        text.trim().parse::<f64>().unwrap_or_else(|_| to_f64(exact))
    } else {
        to_f64(exact)
    }
}

impl Tableau {
    pub fn from_spec(m: &ExactTableau) -> Tableau {
        let s = m.stages;
        let mut a = vec![0.0; s * s];
        for i in 0..s {
            for j in 0..i {
                a[i * s + j] = value(&m.a_text[i][j], &m.a[i][j]);
            }
        }
        let vec =
            |texts: &[String], xs: &[BigRational]| texts.iter().zip(xs).map(|(t, x)| value(t, x)).collect::<Vec<f64>>();
        let dense = m.dense.as_ref().map(|d| {
            let tol = m.tolerance.clone().unwrap_or_else(BigRational::zero);
            let close = |x: &BigRational, y: &BigRational| crate::methods::number::abs(&(x - y)) <= tol;
            DenseTableau {
                order: d.order,
                degree: d.p.first().map_or(0, Vec::len),
                p: d.p.iter().map(|r| r.iter().map(to_f64).collect()).collect(),
                c_extra: d.c_extra.iter().map(to_f64).collect(),
                a_extra: d.a_extra.iter().enumerate().map(|(j, r)| r[..s + j].iter().map(to_f64).collect()).collect(),
                is_step_end: d
                    .a_extra
                    .iter()
                    .zip(&d.c_extra)
                    .map(|(row, c)| {
                        close(c, &BigRational::one())
                            && row.iter().zip(&m.b).all(|(x, y)| close(x, y))
                            && row[s..].iter().all(Zero::is_zero)
                    })
                    .collect(),
            }
        });
        Tableau {
            name: m.name.clone(),
            stages: s,
            a,
            b: vec(&m.b_text, &m.b),
            c: vec(&m.c_text, &m.c),
            embedded: m.embedded.iter().map(|e| (e.order, vec(&e.b_text, &e.b))).collect(),
            dense,
            fsal: m.fsal,
            order: m.order,
        }
    }

    #[inline]
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.stages + j]
    }
}

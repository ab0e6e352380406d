//! Order conditions for Python: rooted trees and the residual of every tree,
//! exactly (integer-scaled big rationals) or in floating point.

use crate::errors::{guarded, rkarm_error, SignalPoll};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rkarm_core::analysis::order::exact::{Checker, ScaledTableau};
use rkarm_core::analysis::order::residuals;
use rkarm_core::analysis::trees::TreeSet;
use rkarm_core::methods::number::{parse_checked, to_string};
use rkarm_core::BigRational;

/// The largest order for which trees are generated on request (43 012 trees
/// up to order 13; order 14 alone has 32 973).
const MAX_TREE_ORDER: usize = 15;

fn check_order(py: Python<'_>, max_order: usize) -> PyResult<()> {
    if max_order == 0 || max_order > MAX_TREE_ORDER {
        return Err(rkarm_error(
            py,
            "InvalidArgumentError",
            format!("max_order: must be between 1 and {MAX_TREE_ORDER}, got {max_order}"),
        ));
    }
    Ok(())
}

/// Every rooted tree up to `max_order`: (order, children, sigma, gamma, name),
/// children as indices into the returned list.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn rooted_trees(py: Python<'_>, max_order: usize) -> PyResult<Vec<(usize, Vec<usize>, u128, u128, String)>> {
    check_order(py, max_order)?;
    guarded(py, || {
        let set = tree_set(py, max_order)?;
        let poll = SignalPoll::new();
        let trees = py.detach(|| {
            let mut out = Vec::with_capacity(set.trees.len());
            for (i, t) in set.trees.iter().enumerate() {
                if i % 1024 == 0 && poll.stop() {
                    break;
                }
                out.push((t.order, t.children.clone(), t.sigma, t.gamma, set.name(i)));
            }
            out
        });
        match poll.take_error(py, "generating the rooted trees") {
            Some(e) => Err(e),
            None => Ok(trees),
        }
    })
}

fn parse_matrix(py: Python<'_>, a: &[Vec<String>], s: usize) -> PyResult<Vec<Vec<BigRational>>> {
    if a.len() != s {
        return Err(rkarm_error(py, "ShapeError", format!("A has {} rows but b has {s} entries", a.len())));
    }
    a.iter()
        .map(|row| {
            if row.len() != s {
                return Err(rkarm_error(py, "ShapeError", format!("each row of A must have {s} entries")));
            }
            row.iter().map(|x| parse_number(py, x)).collect()
        })
        .collect()
}

fn parse_number(py: Python<'_>, x: &str) -> PyResult<BigRational> {
    parse_checked(x).map_err(|why| rkarm_error(py, "InvalidArgumentError", format!("coefficient: {why}")))
}

/// The trees up to `max_order`, generated without the GIL; Ctrl-C stops it.
fn tree_set(py: Python<'_>, max_order: usize) -> PyResult<TreeSet> {
    let poll = SignalPoll::new();
    let set = py.detach(|| TreeSet::up_to_cancellable(max_order, &|| poll.stop()));
    match poll.take_error(py, "generating the rooted trees") {
        Some(e) => Err(e),
        None => Ok(set.expect("not cancelled without an error")),
    }
}

/// The second-derivative part of a limiting formula: the column alpha (one
/// entry per f-stage) and the update's weight beta2 of h^2 y''.
struct SecondDerivativePart {
    alpha: Vec<BigRational>,
    beta2: BigRational,
}

fn second_derivative_part(
    py: Python<'_>,
    s: usize,
    alpha: Option<Vec<String>>,
    beta2: Option<String>,
) -> PyResult<Option<SecondDerivativePart>> {
    match (alpha, beta2) {
        (None, None) => Ok(None),
        (Some(alpha), Some(beta2)) => {
            if alpha.len() != s {
                return Err(rkarm_error(
                    py,
                    "InvalidArgumentError",
                    format!("alpha has {} entries; b has {s}: give one per f-stage", alpha.len()),
                ));
            }
            let alpha = alpha.iter().map(|x| parse_number(py, x)).collect::<PyResult<_>>()?;
            Ok(Some(SecondDerivativePart { alpha, beta2: parse_number(py, &beta2)? }))
        }
        _ => Err(rkarm_error(
            py,
            "InvalidArgumentError",
            "alpha and beta2 (a limiting formula's y'' weights) come together: give both or neither".to_string(),
        )),
    }
}

fn scaled_tableau(a: &[Vec<BigRational>], second: &Option<SecondDerivativePart>) -> ScaledTableau {
    match second {
        Some(part) => ScaledTableau::with_alpha(a, &part.alpha),
        None => ScaledTableau::new(a),
    }
}

/// Exact residuals b . Phi(t) - 1/gamma(t) ("p/q") of every tree up to
/// `max_order`, for the full matrix `a` (zero on and above the diagonal);
/// with `alpha` and `beta2`, those of a limiting formula (stage i gets
/// h^2 alpha_i y'', the update h^2 beta2 y'').
#[pyfunction]
#[pyo3(signature = (a, b, max_order, alpha = None, beta2 = None))]
pub fn exact_residuals(
    py: Python<'_>,
    a: Vec<Vec<String>>,
    b: Vec<String>,
    max_order: usize,
    alpha: Option<Vec<String>>,
    beta2: Option<String>,
) -> PyResult<Vec<String>> {
    check_order(py, max_order)?;
    let s = b.len();
    let a = parse_matrix(py, &a, s)?;
    let b: Vec<BigRational> = b.iter().map(|x| parse_number(py, x)).collect::<PyResult<_>>()?;
    let second = second_derivative_part(py, s, alpha, beta2)?;
    guarded(py, || {
        let set = tree_set(py, max_order)?;
        let poll = SignalPoll::new();
        let residuals: Vec<String> = py.detach(|| {
            let scaled = scaled_tableau(&a, &second);
            let cancel = || poll.stop();
            let mut checker = Checker::new(&scaled, &set).with_cancel(&cancel);
            let mut out = Vec::with_capacity(set.trees.len());
            for i in 0..set.trees.len() {
                if checker.should_stop() {
                    break;
                }
                let r = match &second {
                    Some(part) => checker.residual_limiting(&b, &part.beta2, i),
                    None => checker.residual(&b, i),
                };
                out.push(to_string(&r));
            }
            out
        });
        match poll.take_error(py, "the order conditions") {
            Some(e) => Err(e),
            None => Ok(residuals),
        }
    })
}

/// The exact order of (A, b) within `tol` ("0" for equality): the largest
/// p <= max_order with every condition of order <= p satisfied; with `alpha`
/// and `beta2`, of a limiting formula.
#[pyfunction]
#[pyo3(signature = (a, b, max_order, tol, alpha = None, beta2 = None))]
pub fn exact_order(
    py: Python<'_>,
    a: Vec<Vec<String>>,
    b: Vec<String>,
    max_order: usize,
    tol: &str,
    alpha: Option<Vec<String>>,
    beta2: Option<String>,
) -> PyResult<usize> {
    check_order(py, max_order)?;
    let s = b.len();
    let a = parse_matrix(py, &a, s)?;
    let b: Vec<BigRational> = b.iter().map(|x| parse_number(py, x)).collect::<PyResult<_>>()?;
    let tol = parse_number(py, tol)?;
    let second = second_derivative_part(py, s, alpha, beta2)?;
    guarded(py, || {
        let set = tree_set(py, max_order)?;
        let poll = SignalPoll::new();
        let order = py.detach(|| {
            let scaled = scaled_tableau(&a, &second);
            let cancel = || poll.stop();
            let mut checker = Checker::new(&scaled, &set).with_cancel(&cancel);
            match &second {
                Some(part) => checker.order_limiting(&b, &part.beta2, &tol),
                None => checker.order(&b, &tol),
            }
        });
        match poll.take_error(py, "the order computation") {
            Some(e) => Err(e),
            None => Ok(order),
        }
    })
}

/// Residuals in floating point (fast, approximate).
#[pyfunction]
pub fn float_residuals<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray1<'py, f64>,
    max_order: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    check_order(py, max_order)?;
    let s = b.len();
    if a.shape() != [s, s] {
        return Err(rkarm_error(py, "ShapeError", format!("A must be {s} x {s} to match b")));
    }
    let a_rows: Vec<Vec<f64>> = a.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
    let b = b.as_array().to_vec();
    let set = tree_set(py, max_order)?;
    Ok(PyArray1::from_vec(py, residuals(&set, &a_rows, &b)))
}

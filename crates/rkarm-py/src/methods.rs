//! Methods for Python: the registry, method files and arrays, as `CoreMethod`.

use crate::errors::{guarded, to_py, SignalPoll};
use pyo3::prelude::*;
use rkarm_core::integrate::steppers::Scheme;
use rkarm_core::methods::number;
use rkarm_core::methods::registry;
use rkarm_core::methods::registry::BuiltinMethod;
use rkarm_core::methods::spec::{parse_table, ExactTableau, TableauText};
use rkarm_core::methods::special::files::{checked_family, parse_limiting, parse_mean, LimitingSpec, MeanSpec};
use rkarm_core::methods::tableau::Tableau;
use rkarm_core::BigRational;
use rkarm_core::CoreError;
use std::sync::Arc;

/// (claimed_order, P rows, c_extra, A_extra rows, source) of a dense output.
type DenseTexts = (usize, Vec<Vec<String>>, Vec<String>, Vec<Vec<String>>, String);

/// A validated method: its exact data (as strings) and its f64 tableau.
#[pyclass(frozen, module = "rkarm._core")]
pub struct CoreMethod {
    pub family: Family,
    /// What the drivers run.
    pub scheme: Arc<Scheme>,
}

/// The exact data of a method, by family.
pub enum Family {
    Tableau(Arc<ExactTableau>),
    Mean(Arc<MeanSpec>),
    Limiting(Arc<LimitingSpec>),
}

impl CoreMethod {
    fn new(spec: ExactTableau) -> Self {
        let scheme = Arc::new(Scheme::Tableau(Tableau::from_spec(&spec)));
        CoreMethod { family: Family::Tableau(Arc::new(spec)), scheme }
    }

    fn from_any(m: BuiltinMethod<'_>) -> Self {
        match m {
            BuiltinMethod::Tableau(spec) => CoreMethod::new(spec.clone()),
            BuiltinMethod::Mean(spec) => CoreMethod {
                scheme: Arc::new(Scheme::Mean(spec.scheme.clone())),
                family: Family::Mean(Arc::new(spec.clone())),
            },
            BuiltinMethod::Limiting(spec) => CoreMethod {
                scheme: Arc::new(Scheme::Limiting(spec.scheme.clone())),
                family: Family::Limiting(Arc::new(spec.clone())),
            },
        }
    }

    fn tableau_spec(&self) -> Option<&ExactTableau> {
        match &self.family {
            Family::Tableau(s) => Some(s),
            _ => None,
        }
    }
}

fn q(s: &str) -> BigRational {
    rkarm_core::methods::number::parse_exact(s).expect("a valid constant")
}

/// The arithmetic-mean (classical) tableau of a nonlinear-mean method's a1..a6.
fn mean_tableau(a: &[BigRational]) -> Vec<Vec<BigRational>> {
    let z = BigRational::from_integer(0.into());
    vec![
        vec![z.clone(), z.clone(), z.clone(), z.clone()],
        vec![a[0].clone(), z.clone(), z.clone(), z.clone()],
        vec![a[1].clone(), a[2].clone(), z.clone(), z.clone()],
        vec![a[3].clone(), a[4].clone(), a[5].clone(), z],
    ]
}

fn texts(xs: &[rkarm_core::BigRational]) -> Vec<String> {
    xs.iter().map(number::to_string).collect()
}

#[pymethods]
impl CoreMethod {
    #[getter]
    fn family(&self) -> &'static str {
        match &self.family {
            Family::Tableau(_) => "explicit",
            Family::Mean(_) => "nonlinear-mean",
            Family::Limiting(_) => "limiting",
        }
    }
    #[getter]
    fn name(&self) -> String {
        self.scheme.name().to_string()
    }
    #[getter]
    fn aliases(&self) -> Vec<String> {
        match &self.family {
            Family::Tableau(s) => s.aliases.clone(),
            Family::Mean(s) => s.aliases.clone(),
            Family::Limiting(s) => s.aliases.clone(),
        }
    }
    #[getter]
    fn title(&self) -> String {
        match &self.family {
            Family::Tableau(s) => s.title.clone(),
            Family::Mean(s) => s.title.clone(),
            Family::Limiting(s) => s.title.clone(),
        }
    }
    #[getter]
    fn source(&self) -> String {
        match &self.family {
            Family::Tableau(s) => s.source.clone(),
            Family::Mean(s) => s.source.clone(),
            Family::Limiting(s) => s.source.clone(),
        }
    }
    #[getter]
    fn origin(&self) -> String {
        match &self.family {
            Family::Tableau(s) => s.origin.clone(),
            Family::Mean(s) => s.origin.clone(),
            Family::Limiting(s) => s.origin.clone(),
        }
    }
    /// Stages as the papers count them (a limiting formula's y'' is one).
    #[getter]
    fn stages(&self) -> usize {
        match &self.family {
            Family::Tableau(s) => s.stages,
            Family::Mean(_) => 4,
            Family::Limiting(s) => s.c.len() + 1,
        }
    }
    #[getter]
    fn claimed_order(&self) -> usize {
        match &self.family {
            Family::Tableau(s) => s.claimed_order,
            Family::Mean(s) => s.claimed_order,
            Family::Limiting(s) => s.claimed_order,
        }
    }
    /// The computed order (rooted trees); for a nonlinear mean, the measured one.
    #[getter]
    fn order(&self) -> usize {
        self.scheme.order()
    }
    #[getter]
    fn fsal(&self) -> bool {
        self.tableau_spec().is_some_and(|s| s.fsal)
    }
    #[getter]
    fn exact_coefficients(&self) -> bool {
        match &self.family {
            Family::Tableau(s) => s.exact_coefficients,
            Family::Mean(s) => s.a_text.iter().all(|t| !rkarm_core::methods::number::is_decimal(t)),
            Family::Limiting(s) => s.tolerance.is_none(),
        }
    }
    #[getter]
    fn tolerance(&self) -> Option<String> {
        match &self.family {
            Family::Tableau(s) => s.tolerance.as_ref().map(number::to_string),
            Family::Mean(_) => None,
            Family::Limiting(s) => s.tolerance.as_ref().map(number::to_string),
        }
    }
    /// Full matrix as exact rationals "p/q" (a nonlinear mean: its arithmetic-mean
    /// tableau; a limiting formula: over its f-stages).
    #[getter]
    fn a(&self) -> Vec<Vec<String>> {
        match &self.family {
            Family::Tableau(s) => s.a.iter().map(|r| texts(r)).collect(),
            Family::Mean(s) => mean_tableau(&s.a).iter().map(|r| texts(r)).collect(),
            Family::Limiting(s) => s.a.iter().map(|r| texts(r)).collect(),
        }
    }
    #[getter]
    fn b(&self) -> Vec<String> {
        match &self.family {
            Family::Tableau(s) => texts(&s.b),
            Family::Mean(_) => texts(&[q("1/6"), q("1/3"), q("1/3"), q("1/6")]),
            Family::Limiting(s) => texts(&s.b),
        }
    }
    #[getter]
    fn c(&self) -> Vec<String> {
        match &self.family {
            Family::Tableau(s) => texts(&s.c),
            Family::Mean(s) => mean_tableau(&s.a).iter().map(|r| number::to_string(&r.iter().sum())).collect(),
            Family::Limiting(s) => texts(&s.c),
        }
    }
    /// The nonlinear mean (None for other families).
    #[getter]
    fn mean(&self) -> Option<&'static str> {
        match &self.family {
            Family::Mean(s) => Some(s.mean.name()),
            _ => None,
        }
    }
    /// a1..a6 of a nonlinear-mean method.
    #[getter]
    fn mean_coefficients(&self) -> Vec<String> {
        match &self.family {
            Family::Mean(s) => texts(&s.a),
            _ => vec![],
        }
    }
    /// The y'' column of a limiting formula and its weight beta2.
    #[getter]
    fn alpha(&self) -> Vec<String> {
        match &self.family {
            Family::Limiting(s) => texts(&s.alpha),
            _ => vec![],
        }
    }
    #[getter]
    fn beta2(&self) -> Option<String> {
        match &self.family {
            Family::Limiting(s) => Some(number::to_string(&s.beta2)),
            _ => None,
        }
    }
    /// [(claimed_order, computed_order, weights "p/q")]
    #[getter]
    fn embedded(&self) -> Vec<(usize, usize, Vec<String>)> {
        self.tableau_spec()
            .map(|s| s.embedded.iter().map(|e| (e.claimed_order, e.order, texts(&e.b))).collect())
            .unwrap_or_default()
    }
    /// (claimed_order, P rows, c_extra, A_extra rows, source) or None.
    #[getter]
    fn dense(&self) -> Option<DenseTexts> {
        self.tableau_spec().and_then(|s| s.dense.as_ref()).map(|d| {
            (
                d.claimed_order,
                d.p.iter().map(|r| texts(r)).collect(),
                texts(&d.c_extra),
                d.a_extra.iter().map(|r| texts(r)).collect(),
                d.source.clone(),
            )
        })
    }
    #[getter]
    fn defects(&self) -> Vec<String> {
        self.tableau_spec().map(|s| s.defects.clone()).unwrap_or_default()
    }
    fn __repr__(&self) -> String {
        format!("CoreMethod({:?}, family={})", self.scheme.name(), self.family())
    }
}

/// Canonical names of the built-in methods, in file order.
#[pyfunction]
pub fn builtin_method_names(py: Python<'_>) -> PyResult<Vec<String>> {
    guarded(py, || Ok(registry::all().map_err(|e| to_py(py, e))?.iter().map(|m| m.name().to_string()).collect()))
}

/// (file name, text) of every built-in method file, as embedded at build time.
#[pyfunction]
pub fn builtin_method_files() -> Vec<(String, String)> {
    registry::BUILTIN_METHOD_FILES.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect()
}

/// (file name, text) of the papers' printed variants (methods/printed/), shipped for analysis.
#[pyfunction]
pub fn printed_method_files() -> Vec<(String, String)> {
    registry::PRINTED_METHOD_FILES.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect()
}

/// A built-in method by name or alias.
#[pyfunction]
pub fn builtin_method(py: Python<'_>, name: &str) -> PyResult<CoreMethod> {
    guarded(py, || Ok(CoreMethod::from_any(registry::find_any(name).map_err(|e| to_py(py, e))?)))
}

/// Parse and check a method file's text; `origin` names it in errors.
/// Ctrl-C during the order computation raises `rkarm.errors.Interrupted`.
#[pyfunction]
#[pyo3(signature = (text, origin, strict = true))]
pub fn method_from_toml(py: Python<'_>, text: &str, origin: &str, strict: bool) -> PyResult<CoreMethod> {
    guarded(py, || {
        let table = parse_table(text, origin).map_err(|e| to_py(py, e))?;
        match checked_family(&table, origin).map_err(|e| to_py(py, e))? {
            "nonlinear-mean" => {
                let spec = parse_mean(&table, origin).map_err(|e| to_py(py, e))?;
                Ok(CoreMethod::from_any(BuiltinMethod::Mean(&spec)))
            }
            "limiting" => {
                let spec = parse_limiting(&table, origin).map_err(|e| to_py(py, e))?;
                Ok(CoreMethod::from_any(BuiltinMethod::Limiting(&spec)))
            }
            _ => {
                let raw = TableauText::from_table(&table, origin).map_err(|e| to_py(py, e))?;
                build_interruptible(py, raw, strict)
            }
        }
    })
}

/// Build a method without the GIL, polling Ctrl-C once per rooted tree.
fn build_interruptible(py: Python<'_>, raw: TableauText, strict: bool) -> PyResult<CoreMethod> {
    let origin = raw.origin.clone();
    let poll = SignalPoll::new();
    let built = py.detach(|| raw.build_cancellable(strict, &|| poll.stop()));
    if let Some(e) = poll.take_error(py, &format!("{origin}: the order computation")) {
        return Err(e);
    }
    Ok(CoreMethod::new(built.map_err(|e| to_py(py, e))?))
}

/// Build a method from coefficient strings (rows of A may be full or lower).
#[pyfunction]
#[pyo3(signature = (name, a, b, c, claimed_order, *, aliases = vec![], title = String::new(), source = String::new(), tolerance = None, embedded = vec![], strict = true))]
#[allow(clippy::too_many_arguments)]
pub fn method_from_parts(
    py: Python<'_>,
    name: String,
    a: Vec<Vec<String>>,
    b: Vec<String>,
    c: Option<Vec<String>>,
    claimed_order: usize,
    aliases: Vec<String>,
    title: String,
    source: String,
    tolerance: Option<String>,
    embedded: Vec<(usize, Vec<String>)>,
    strict: bool,
) -> PyResult<CoreMethod> {
    guarded(py, || {
        let c = match c {
            Some(c) => c,
            None => row_sums(&a).map_err(|e| to_py(py, e))?,
        };
        let raw = TableauText {
            origin: "<arrays>".to_string(),
            name,
            aliases,
            title,
            source,
            stages: b.len(),
            claimed_order,
            tolerance,
            a,
            b,
            c,
            embedded,
            dense: None,
        };
        build_interruptible(py, raw, strict)
    })
}

/// c as the row sums of A (the default of `Method.from_arrays`), exactly.
fn row_sums(a: &[Vec<String>]) -> Result<Vec<String>, CoreError> {
    a.iter()
        .enumerate()
        .map(|(i, row)| {
            let mut sum = BigRational::from_integer(0.into());
            for (j, t) in row.iter().enumerate() {
                sum += number::parse_checked(t)
                    .map_err(|why| CoreError::file("<arrays>", &format!("A[{i}][{j}]"), why))?;
            }
            Ok(number::to_string(&sum))
        })
        .collect()
}

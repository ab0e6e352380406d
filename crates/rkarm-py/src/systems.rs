//! Right-hand sides for the core: the built-in systems (integrated with the
//! GIL released) and a Python callable fun(t, y, *args).

use crate::errors::{rkarm_error, to_py};
use numpy::{PyArray1, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rkarm_core::integrate::system::{self, OdeSystem};
use rkarm_core::CoreError;

/// The built-in systems, one enum so that the driver is monomorphic.
#[derive(Debug, Clone)]
pub enum Builtin {
    Linear(system::LinearSystem),
    ThreeBody(system::ThreeBody),
    Kepler(system::Kepler),
    /// The planar chain under constant torque (`rkarm.models`).
    PlanarArm(Box<crate::models::ArmSystem>),
    /// A rigid-body tree under constant joint forces, state [q, q'].
    FreeTree(Box<rkarm_core::models::FreeModel<rkarm_core::models::RigidBodyTree>>),
    /// An arm under a controller, state [x, theta, theta'] (`rkarm.control`).
    ClosedLoop(Box<crate::arms::ArmLoop>),
    /// A user's right-hand side behind a C function pointer (`rkarm.CompiledSystem`).
    Compiled(rkarm_core::integrate::compiled::CompiledSystem),
}

impl OdeSystem for Builtin {
    fn dim(&self) -> usize {
        match self {
            Builtin::Linear(s) => s.dim(),
            Builtin::ThreeBody(s) => s.dim(),
            Builtin::Kepler(s) => s.dim(),
            Builtin::PlanarArm(s) => s.dim(),
            Builtin::FreeTree(s) => s.dim(),
            Builtin::ClosedLoop(s) => s.dim(),
            Builtin::Compiled(s) => s.dim(),
        }
    }
    fn second_derivative(&mut self, t: f64, y: &[f64], f: &[f64], out: &mut [f64]) -> rkarm_core::Result<bool> {
        match self {
            Builtin::Linear(s) => s.second_derivative(t, y, f, out),
            Builtin::PlanarArm(s) => s.second_derivative(t, y, f, out),
            Builtin::FreeTree(s) => s.second_derivative(t, y, f, out),
            Builtin::Compiled(s) => s.second_derivative(t, y, f, out),
            _ => Ok(false),
        }
    }
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> rkarm_core::Result<()> {
        match self {
            Builtin::Linear(s) => s.rhs(t, y, f),
            Builtin::ThreeBody(s) => s.rhs(t, y, f),
            Builtin::Kepler(s) => s.rhs(t, y, f),
            Builtin::PlanarArm(s) => s.rhs(t, y, f),
            Builtin::FreeTree(s) => s.rhs(t, y, f),
            Builtin::ClosedLoop(s) => s.rhs(t, y, f),
            Builtin::Compiled(s) => s.rhs(t, y, f),
        }
    }
}

/// `$run` with `$s` bound to the system inside the built-in `$sys` (a
/// `&mut Builtin`): the concrete system for the cheap ones, whose right-hand
/// side then inlines into the stepper's stages (a few ns per evaluation
/// that a dispatch on the enum per evaluation costs, a noticeable part of a
/// short run), the enum itself for the costly ones (where it does not show,
/// and another copy of the driver would only add code).
macro_rules! with_concrete_system {
    ($sys:expr, $s:ident => $run:expr) => {
        match $sys {
            $crate::systems::Builtin::Kepler($s) => $run,
            $crate::systems::Builtin::ThreeBody($s) => $run,
            $crate::systems::Builtin::Linear($s) => $run,
            $crate::systems::Builtin::Compiled($s) => $run,
            $s => $run,
        }
    };
}
pub(crate) use with_concrete_system;

/// A built-in system: no Python call per step.
#[pyclass(frozen, module = "rkarm._core")]
pub struct CoreSystem {
    pub inner: Builtin,
}

#[pymethods]
impl CoreSystem {
    /// y' = A y + b.
    #[staticmethod]
    fn linear(py: Python<'_>, a: PyReadonlyArray2<'_, f64>, b: PyReadonlyArray1<'_, f64>) -> PyResult<Self> {
        let shape = a.shape().to_vec();
        let n = b.len();
        if shape != [n, n] {
            return Err(rkarm_error(
                py,
                "ShapeError",
                format!("A has shape {shape:?} but b has length {n}; A must be {n} x {n}"),
            ));
        }
        let a_vec: Vec<f64> = a.as_array().iter().copied().collect();
        let inner = system::LinearSystem::new(a_vec, b.as_array().to_vec()).map_err(|e| to_py(py, e))?;
        Ok(CoreSystem { inner: Builtin::Linear(inner) })
    }
    /// The restricted three-body problem with mass ratio mu.
    #[staticmethod]
    fn three_body(mu: f64) -> Self {
        CoreSystem { inner: Builtin::ThreeBody(system::ThreeBody { mu }) }
    }
    /// The Kepler two-body problem.
    #[staticmethod]
    fn kepler() -> Self {
        CoreSystem { inner: Builtin::Kepler(system::Kepler) }
    }
    /// The planar chain `chain` under constant `tau` (zeros if None), state
    /// [theta, theta'] (absolute angles, tau generalized forces), or with
    /// `relative` [q, q'] (theta_k = base_angle + q_1 + ... + q_k, tau joint torques).
    #[staticmethod]
    #[pyo3(signature = (chain, tau = None, algorithm = "auto", relative = false, base_angle = 0.0))]
    fn planar_arm(
        py: Python<'_>,
        chain: PyRef<'_, crate::models::CorePlanarChain>,
        tau: Option<PyReadonlyArray1<'_, f64>>,
        algorithm: &str,
        relative: bool,
        base_angle: f64,
    ) -> PyResult<Self> {
        crate::errors::guarded(py, || {
            let inner = crate::models::arm_system(py, &chain, tau, algorithm, relative, base_angle)?;
            Ok(CoreSystem { inner: Builtin::PlanarArm(Box::new(inner)) })
        })
    }
    /// The tree `tree` under constant joint forces `tau` (zeros if None),
    /// state [q, q'] in the joints' own coordinates.
    #[staticmethod]
    #[pyo3(signature = (tree, tau = None))]
    fn tree_arm(
        py: Python<'_>,
        tree: PyRef<'_, crate::tree::CoreRigidBodyTree>,
        tau: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        crate::errors::guarded(py, || {
            let n = tree.tree.dof();
            let tau = tau.map_or_else(|| vec![0.0; n], |t| t.as_array().to_vec());
            let inner = rkarm_core::models::FreeModel::new(tree.tree.clone(), tau).map_err(|e| to_py(py, e))?;
            Ok(CoreSystem { inner: Builtin::FreeTree(Box::new(inner)) })
        })
    }
    /// y' = fun(t, y; p) through the C function at address `fun` (and its
    /// Jacobian at `jac`), of the signatures `rkarm_core::integrate::compiled`
    /// documents. Not safe on its own: `rkarm.CompiledSystem` checks the
    /// signature of what it takes the addresses from, and keeps it alive.
    #[staticmethod]
    #[pyo3(signature = (fun, n, params, jac = None))]
    fn compiled(py: Python<'_>, fun: usize, n: usize, params: Vec<f64>, jac: Option<usize>) -> PyResult<Self> {
        use rkarm_core::integrate::compiled::{CompiledSystem, JacobianFn, RhsFn};
        if fun == 0 || jac == Some(0) {
            return Err(rkarm_error(py, "InvalidArgumentError", "a compiled function's address is 0 (NULL)".into()));
        }
        // SAFETY: the caller (rkarm.CompiledSystem) took both addresses from function
        // objects whose C signatures it checked, and keeps them alive with this system
        let inner = unsafe {
            let fun: RhsFn = std::mem::transmute::<usize, RhsFn>(fun);
            let jac: Option<JacobianFn> = jac.map(|j| std::mem::transmute::<usize, JacobianFn>(j));
            CompiledSystem::new(fun, n, params, jac)
        }
        .map_err(|e| to_py(py, e))?;
        Ok(CoreSystem { inner: Builtin::Compiled(inner) })
    }
    /// The same compiled functions with the parameters `params`.
    fn with_params(&self, py: Python<'_>, params: Vec<f64>) -> PyResult<Self> {
        match &self.inner {
            Builtin::Compiled(c) => {
                Ok(CoreSystem { inner: Builtin::Compiled(c.with_params(params).map_err(|e| to_py(py, e))?) })
            }
            _ => Err(rkarm_error(py, "InvalidArgumentError", "only a compiled system takes parameters".into())),
        }
    }
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    /// f(t, y), evaluated in Rust.
    fn rhs<'py>(&self, py: Python<'py>, t: f64, y: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let y = y.as_slice()?;
        if y.len() != self.inner.dim() {
            return Err(rkarm_error(
                py,
                "ShapeError",
                format!("y has {} components, the system {}", y.len(), self.inner.dim()),
            ));
        }
        let mut out = vec![0.0; y.len()];
        self.inner.clone().rhs(t, y, &mut out).map_err(|e| to_py(py, e))?;
        Ok(PyArray1::from_vec(py, out))
    }
}

/// A Python callable fun(t, y, *args) -> array of shape (n,).
pub struct PyCallable<'py> {
    pub py: Python<'py>,
    pub fun: Bound<'py, PyAny>,
    pub args: Bound<'py, PyTuple>,
    pub n: usize,
    pub calls: u64,
    /// Calls of the user's jac or jvp (SciPy's njev).
    pub jacobian_calls: u64,
    pub error: Option<PyErr>,
    /// numpy.asarray, looked up once (the slow path for non-array returns).
    asarray: Option<Bound<'py, PyAny>>,
    /// The array last handed to fun as y, kept for reuse (see `input_array`).
    y_buf: Option<Bound<'py, PyArray1<f64>>>,
    /// jvp(t, y, v) -> J v, or jac(t, y) -> J, and dfdt(t, y) -> f_t, for y''.
    pub derivatives: Derivatives<'py>,
}

/// What a Python user supplied for the exact second derivative y'' = f_t + J f.
#[derive(Default)]
pub struct Derivatives<'py> {
    pub jvp: Option<Bound<'py, PyAny>>,
    pub jac: Option<Bound<'py, PyAny>>,
    pub dfdt: Option<Bound<'py, PyAny>>,
}

impl<'py> PyCallable<'py> {
    pub fn new(py: Python<'py>, fun: &Bound<'py, PyAny>, args: Option<Bound<'py, PyTuple>>, n: usize) -> Self {
        PyCallable {
            py,
            fun: fun.clone(),
            args: args.unwrap_or_else(|| PyTuple::empty(py)),
            n,
            calls: 0,
            jacobian_calls: 0,
            error: None,
            asarray: None,
            y_buf: None,
            derivatives: Derivatives::default(),
        }
    }

    /// f_t + J f from the user's jvp or jac (and dfdt; else a forward
    /// difference in t alone, one extra call of fun).
    fn user_second_derivative(&mut self, t: f64, y: &[f64], f: &[f64], out: &mut [f64]) -> PyResult<bool> {
        let py = self.py;
        let y_arr = PyArray1::from_slice(py, y);
        let jf: Bound<'py, PyAny> = if let Some(jvp) = &self.derivatives.jvp {
            self.jacobian_calls += 1;
            jvp.call1((t, y_arr.clone(), PyArray1::from_slice(py, f)))?
        } else if let Some(jac) = &self.derivatives.jac {
            self.jacobian_calls += 1;
            let j = jac.call1((t, y_arr.clone()))?;
            let np = py.import("numpy")?;
            np.call_method1("dot", (np.call_method1("asarray", (j, "float64"))?, PyArray1::from_slice(py, f)))?
        } else {
            return Ok(false);
        };
        self.read_result(jf, out)?;
        let mut ft = vec![0.0; self.n];
        if let Some(dfdt) = &self.derivatives.dfdt {
            let v = dfdt.call1((t, y_arr))?;
            self.read_result(v, &mut ft)?;
        } else {
            let d = 1.490_116_119_384_765_6e-8 * (1.0 + t.abs());
            let mut shifted = vec![0.0; self.n];
            self.call(t + d, y, &mut shifted)?;
            for ((o, s), fi) in ft.iter_mut().zip(&shifted).zip(f) {
                *o = (s - fi) / d;
            }
        }
        for (o, x) in out.iter_mut().zip(&ft) {
            *o += x;
        }
        Ok(true)
    }

    fn shape_error(&self, shape: &[usize]) -> PyErr {
        rkarm_error(
            self.py,
            "ShapeError",
            format!(
                "fun(t, y) returned an array of shape {shape:?}; it must return shape ({},), one derivative per component of y0",
                self.n
            ),
        )
    }

    /// What fun returned as a float64 array: numbers (real: bool, int or
    /// float), refused with a message otherwise. numpy would drop the
    /// imaginary part of a complex value with only a warning, and fail on a
    /// string with an error that names neither fun nor the value.
    fn real_array(&self, out: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let asarray = match &self.asarray {
            Some(a) => a.clone(),
            None => self.py.import("numpy")?.getattr("asarray")?,
        };
        let what = |e: &PyErr| -> String {
            let repr = out.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".to_string());
            let repr: String =
                if repr.chars().count() > 80 { repr.chars().take(77).chain("...".chars()).collect() } else { repr };
            format!("fun(t, y) returned {repr}, which is not an array of numbers ({e}); it must return an array of shape ({},) of real numbers, one derivative per component of y0", self.n)
        };
        if out.is_none() {
            return Err(rkarm_error(
                self.py,
                "InvalidArgumentError",
                format!(
                    "fun(t, y) returned None; it must return an array of shape ({},) (is a `return` missing?)",
                    self.n
                ),
            ));
        }
        let invalid = |e: &PyErr| rkarm_error(self.py, "InvalidArgumentError", what(e));
        let raw = asarray.call1((&out,)).map_err(|e| invalid(&e))?;
        if raw.cast::<numpy::PyArrayDyn<f64>>().is_ok() {
            return Ok(raw); // a list of floats: already float64
        }
        let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
        match kind.as_str() {
            "b" | "i" | "u" | "f" | "O" => raw.call_method1("astype", ("float64",)).map_err(|e| invalid(&e)),
            "c" => Err(rkarm_error(
                self.py,
                "InvalidArgumentError",
                "fun(t, y) returned complex values; rkarm integrates real systems: split the state into real and \
                 imaginary parts (y = [Re z, Im z], with z' = f(z) as [Re f, Im f]) and give a real y0"
                    .to_string(),
            )),
            _ => Err(invalid(&pyo3::exceptions::PyTypeError::new_err(format!("numpy dtype kind '{kind}'")))),
        }
    }

    /// Copy the returned value into dydt: a float64 vector directly, anything
    /// else through numpy.asarray.
    fn read_result(&mut self, out: Bound<'py, PyAny>, dydt: &mut [f64]) -> PyResult<()> {
        if let Ok(arr) = out.cast::<PyArray1<f64>>() {
            if arr.len() != self.n {
                return Err(self.shape_error(&[arr.len()]));
            }
            // Read without rust-numpy's dynamic borrow tracking, which costs
            // more than the copy of a few values on every evaluation. Sound:
            // we hold the GIL and take no mutable Rust view of this array
            // (even when fun returns our own `y`, the copy goes into `dydt`,
            // a buffer of the core).
            if let Ok(slice) = unsafe { arr.as_slice() } {
                dydt.copy_from_slice(slice);
                return Ok(());
            }
        }
        if self.asarray.is_none() {
            self.asarray = Some(self.py.import("numpy")?.getattr("asarray")?);
        }
        let arr = self.real_array(out)?;
        let arr = arr.cast_into::<numpy::PyArrayDyn<f64>>().map_err(PyErr::from)?;
        let shape = arr.shape().to_vec();
        if shape != [self.n] {
            return Err(self.shape_error(&shape));
        }
        let ro = arr.readonly();
        let view = ro.as_array();
        for (d, v) in dydt.iter_mut().zip(view.iter()) {
            *d = *v;
        }
        Ok(())
    }

    /// The array to pass as y, holding a copy of `y`. A fresh array per call
    /// is an allocation and a deallocation on every evaluation, so the
    /// previous one is refilled instead, but only when nothing but this
    /// struct refers to it any more (fun kept neither y nor a view of it,
    /// which would hold a reference) and fun left it as it was made: one
    /// dimension, n float64 values, contiguous, aligned and writeable.
    /// Otherwise fun gets a new array, exactly as before.
    fn input_array(&mut self, y: &[f64]) -> Bound<'py, PyArray1<f64>> {
        if let Some(arr) = self.y_buf.take() {
            // SAFETY: `arr` is a live object and the GIL is held.
            let sole_owner = unsafe { pyo3::ffi::Py_REFCNT(arr.as_ptr()) } == 1;
            if sole_owner && reusable(&arr, self.n) {
                // SAFETY: the GIL is held and this struct holds the only
                // reference, so no other view of the data exists.
                if let Ok(data) = unsafe { arr.as_slice_mut() } {
                    data.copy_from_slice(y);
                    return arr;
                }
            }
        }
        PyArray1::from_slice(self.py, y)
    }

    fn call(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> PyResult<()> {
        let y_arr = self.input_array(y);
        let out = if self.args.is_empty() {
            self.fun.call1((t, &y_arr))?
        } else {
            let mut call_args = vec![t.into_pyobject(self.py)?.into_any(), y_arr.clone().into_any()];
            call_args.extend(self.args.iter());
            self.fun.call1(PyTuple::new(self.py, call_args)?)?
        };
        self.read_result(out, dydt)?;
        self.y_buf = Some(y_arr);
        if self.calls == 0 {
            if let Some(i) = dydt.iter().position(|x| !x.is_finite()) {
                return Err(rkarm_error(
                    self.py,
                    "InvalidArgumentError",
                    format!(
                        "fun(t0, y0) returned a non-finite value ({}) in component {i}; the right-hand side must be finite at the initial point",
                        dydt[i]
                    ),
                ));
            }
        }
        self.calls += 1;
        Ok(())
    }
}

/// Whether an array made by `input_array` still is a writeable, aligned,
/// contiguous float64 vector of length n (fun may have reshaped it in place,
/// changed its dtype or made it read-only).
fn reusable(arr: &Bound<'_, PyArray1<f64>>, n: usize) -> bool {
    use numpy::npyffi::{NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_WRITEABLE};
    const NEEDED: std::ffi::c_int = NPY_ARRAY_ALIGNED | NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_WRITEABLE;
    // SAFETY: `arr` is a live ndarray and the GIL is held.
    let flags = unsafe { (*numpy::npyffi::_PyArray_GET_ITEM_DATA(arr.as_array_ptr())).flags };
    flags & NEEDED == NEEDED
        && arr.ndim() == 1
        && arr.shape() == [n]
        && arr.dtype().is_equiv_to(&numpy::dtype::<f64>(arr.py()))
}

impl OdeSystem for PyCallable<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    fn second_derivative(&mut self, t: f64, y: &[f64], f: &[f64], out: &mut [f64]) -> rkarm_core::Result<bool> {
        self.user_second_derivative(t, y, f, out).map_err(|e| {
            let message = e.to_string();
            self.error = Some(e);
            CoreError::Callback { t, message }
        })
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> rkarm_core::Result<()> {
        self.call(t, y, dydt).map_err(|e| {
            let message = e.to_string();
            self.error = Some(e);
            CoreError::Callback { t, message }
        })
    }
}

//! The `rkarm._core` extension: a thin PyO3 layer over rkarm-core. It converts
//! arguments, maps core errors to rkarm's Python exceptions and catches every
//! panic, so that no Rust panic reaches Python.

mod analysis;
mod arms;
mod control;
mod ensemble;
mod errors;
mod methods;
mod models;
mod polling;
mod solve;
mod solver;
mod systems;
mod tree;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<methods::CoreMethod>()?;
    m.add_class::<systems::CoreSystem>()?;
    m.add_class::<solve::DenseSolution>()?;
    m.add_class::<solver::CoreSolver>()?;
    m.add_class::<models::CorePlanarChain>()?;
    m.add_class::<tree::CoreRigidBodyTree>()?;
    m.add_class::<control::CoreClosedLoop>()?;
    m.add_class::<control::CoreTrajectory>()?;
    m.add_class::<control::CoreBatch>()?;
    m.add_function(wrap_pyfunction!(control::control_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(control::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(models::chain_convert, m)?)?;
    m.add_function(wrap_pyfunction!(methods::builtin_method_names, m)?)?;
    m.add_function(wrap_pyfunction!(methods::builtin_method_files, m)?)?;
    m.add_function(wrap_pyfunction!(methods::printed_method_files, m)?)?;
    m.add_function(wrap_pyfunction!(methods::builtin_method, m)?)?;
    m.add_function(wrap_pyfunction!(methods::method_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(methods::method_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_fixed, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_adaptive, m)?)?;
    m.add_function(wrap_pyfunction!(ensemble::solve_ivp_batch, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::rooted_trees, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::exact_residuals, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::exact_order, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::float_residuals, m)?)?;
    m.add_function(wrap_pyfunction!(panic_for_testing, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // the core's limits, read by the Python side rather than copied
    m.add("MAX_DIGITS", rkarm_core::methods::number::MAX_DIGITS)?;
    m.add("DEFAULT_MAX_OUTPUT_BYTES", rkarm_core::integrate::driver::DEFAULT_MAX_OUTPUT_BYTES)?;
    let presets = pyo3::types::PyDict::new(m.py());
    for (name, c) in rkarm_core::integrate::adaptive::PiController::PRESETS {
        presets.set_item(name, (c.safety, c.beta, c.fac_min, c.fac_max))?;
    }
    m.add("STEP_SIZE_CONTROLLERS", presets)?;
    m.add("CONTROL_LAWS", control::law_table(m.py())?)?;
    Ok(())
}

/// Panics inside the guard: lets the tests check that a Rust panic reaches
/// Python as `rkarm.errors.InternalError`, never as a panic.
#[pyfunction]
fn panic_for_testing(py: Python<'_>) -> PyResult<()> {
    errors::guarded(py, || panic!("deliberate panic for the test of the guard"))
}

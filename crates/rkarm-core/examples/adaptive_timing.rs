//! Where a short adaptive run goes: DOP853 on the Kepler problem (e = 0.6,
//! one period), the built-in case of benches/bench_adaptive.py, timed in Rust
//! alone (no Python): whole runs at several tolerances, the stages of one
//! step, and a run of a single step (the driver's fixed cost per call, plus
//! that step). The figures in docs/adaptive.md come from this program:
//!
//!     cargo run --release -p rkarm-core --example adaptive_timing
#[path = "common/mod.rs"]
mod common;
use rkarm_core::integrate::adaptive::{integrate_adaptive, AdaptiveOptions, AdaptiveSolution, NoEvents, PiController};
use rkarm_core::integrate::steppers::{Stepper, TableauStepper};
use rkarm_core::integrate::system::{Kepler, OdeSystem};
use rkarm_core::methods::registry::find;
use rkarm_core::methods::tableau::Tableau;
use std::hint::black_box;

/// Best of seven rounds of `calls` runs of `f`, in ns per run.
fn ns_per_run(calls: u32, f: impl FnMut()) -> f64 {
    common::ns_per_call(calls, 7, f)
}

fn main() {
    let tab = Tableau::from_spec(find("DOP853").unwrap());
    let e = 0.6f64;
    let y0 = [1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt()];
    let period = 2.0 * std::f64::consts::PI;
    // rtol = atol = tol and dop853.f's controller, as rkarm.solve_ivp(method="DOP853") runs it
    let run = |t1: f64, tol: f64| -> AdaptiveSolution {
        let opts = AdaptiveOptions {
            rtol: tol,
            atol: vec![tol],
            controller: PiController::HAIRER_DOP853,
            ..Default::default()
        };
        integrate_adaptive(
            TableauStepper::new(&tab, 4),
            &mut Kepler,
            (0.0, black_box(t1)),
            &y0,
            &opts,
            &mut NoEvents,
            &mut |_| true,
        )
        .unwrap()
    };
    for tol in [1e-5, 1e-6, 1e-7, 1e-9] {
        let s = run(period, tol);
        let ns = ns_per_run(20_000, || {
            black_box(run(period, tol));
        });
        println!(
            "one period, tol {tol:.0e}: {:4} evaluations, {:2} steps, {ns:6.0} ns per run, {:4.0} ns per step",
            s.sol.nfev,
            s.sol.nsteps,
            ns / s.sol.nsteps as f64
        );
    }
    let s = run(1e-3, 1e-3);
    let ns = ns_per_run(200_000, || {
        black_box(run(1e-3, 1e-3));
    });
    println!("a run of one step (t1 = 1e-3): {:2} evaluations, {ns:4.0} ns per run", s.sol.nfev);

    let mut stepper = TableauStepper::new(&tab, 4);
    let (mut f0, mut y_new) = ([0.0; 4], [0.0; 4]);
    Kepler.rhs(0.0, &y0, &mut f0).unwrap();
    let ns = ns_per_run(1_000_000, || {
        stepper.set_first_stage(&f0);
        stepper.trial(&mut Kepler, 0.0, black_box(0.1), &y0, &mut y_new).unwrap();
        black_box(&y_new);
    });
    println!("the 12 stages of one DOP853 step and y_new: {ns:.0} ns");
}

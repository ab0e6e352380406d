//! The worked example of docs/architecture.md, "How to add a method family":
//! a family is one type implementing `Stepper`. Here Heun's method is
//! written as its own family (not as a tableau) and run by both drivers.
//! What it must give is known independently: the registry's Heun tableau
//! stepped by `TableauStepper`, which does the same additions in the same
//! order, so the two agree to the bit, with fixed steps and adaptively
//! (step doubling, since the new family brings no error estimate).

use rkarm_core::error::Result;
use rkarm_core::integrate::adaptive::{integrate_adaptive, AdaptiveOptions, NoEvents};
use rkarm_core::integrate::driver::{integrate_fixed, FixedOptions, Output};
use rkarm_core::integrate::steppers::{Stages, Stepper, TableauStepper};
use rkarm_core::integrate::system::{Kepler, OdeSystem};
use rkarm_core::methods::registry::find;
use rkarm_core::methods::tableau::Tableau;

/// Heun's method: k1 = f(t, y), k2 = f(t + h, y + h k1), y+ = y + h (k1 + k2)/2.
#[derive(Clone)]
struct Heun {
    /// The two stage derivatives, the first-stage bookkeeping and the count of f.
    k: Stages,
}

impl Heun {
    fn new(n: usize) -> Heun {
        Heun { k: Stages::new(n, 2) }
    }
}

impl Stepper for Heun {
    fn order(&self) -> usize {
        2
    }

    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        self.k.first(sys, t, y)?;
        self.k.eval(sys, 1, t + h, (y, h, &[1.0]))?;
        self.k.combine(y_new, y, h, &[0.5, 0.5]);
        Ok(())
    }

    fn stages(&self) -> &Stages {
        &self.k
    }

    fn stages_mut(&mut self) -> &mut Stages {
        &mut self.k
    }
}

const Y0: [f64; 4] = [0.4, 0.0, 0.0, 2.0];

#[test]
fn a_new_family_runs_under_the_fixed_step_driver() {
    let tab = Tableau::from_spec(find("Heun").unwrap());
    let opts = FixedOptions::new(0.01, Output::EveryStep);
    let ours = integrate_fixed(Heun::new(4), &mut Kepler, (0.0, 3.0), &Y0, &opts, &mut |_| true).unwrap();
    let registry = integrate_fixed(TableauStepper::new(&tab, 4), &mut Kepler, (0.0, 3.0), &Y0, &opts, &mut |_| true);
    let registry = registry.unwrap();
    assert_eq!(ours.y, registry.y);
    assert_eq!((ours.nsteps, ours.nfev), (300, 600));
    assert_eq!(ours.nfev, registry.nfev);
}

#[test]
fn a_new_family_is_adaptive_by_step_doubling() {
    let tab = Tableau::from_spec(find("Heun").unwrap());
    let opts = AdaptiveOptions { rtol: 1e-6, atol: vec![1e-9], dense_output: true, ..Default::default() };
    let run = |out: Result<rkarm_core::integrate::adaptive::AdaptiveSolution>| out.unwrap();
    let ours = run(integrate_adaptive(Heun::new(4), &mut Kepler, (0.0, 3.0), &Y0, &opts, &mut NoEvents, &mut |_| true));
    let registry = run(integrate_adaptive(
        TableauStepper::new(&tab, 4),
        &mut Kepler,
        (0.0, 3.0),
        &Y0,
        &opts,
        &mut NoEvents,
        &mut |_| true,
    ));
    assert!(ours.step_doubling && registry.step_doubling);
    assert_eq!((ours.sol.t, ours.sol.y), (registry.sol.t, registry.sol.y));
    assert_eq!((ours.naccept, ours.nreject, ours.sol.nfev), (registry.naccept, registry.nreject, registry.sol.nfev));
    assert!(ours.naccept > 100, "a real adaptive run: {} steps", ours.naccept);
}

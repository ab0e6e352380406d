//! The free arm as an `OdeSystem`, through the crate's own fixed-step driver.

use super::super::{ChainWorkspace, FreeArm};
use super::{random_chain, random_state, rk4, Rng, ALGORITHMS};
use crate::integrate::driver::{integrate_fixed, Output};
use crate::integrate::system::OdeSystem;
use crate::methods::registry::find;
use crate::methods::tableau::Tableau;

#[test]
fn rhs_is_rates_then_forward_dynamics() {
    let mut rng = Rng::new(61);
    let n = 5;
    let chain = random_chain(&mut rng, n);
    let (theta, dtheta, tau) = random_state(&mut rng, n);
    let y = [theta.clone(), dtheta.clone()].concat();
    for alg in ALGORITHMS {
        let mut arm = FreeArm::new(chain.clone(), tau.clone()).unwrap().with_algorithm(alg);
        assert_eq!(arm.dim(), 2 * n);
        assert_eq!(arm.tau(), &tau[..]);
        let mut dydt = vec![0.0; 2 * n];
        arm.rhs(0.0, &y, &mut dydt).unwrap();
        let mut dd = vec![0.0; n];
        chain.forward_dynamics(&theta, &dtheta, &tau, &mut dd, alg, &mut ChainWorkspace::new(n)).unwrap();
        assert_eq!(&dydt[..n], &dtheta[..]);
        assert_eq!(&dydt[n..], &dd[..]);
    }
}

#[test]
fn crate_driver_with_rk4_matches_a_hand_written_rk4() {
    let mut rng = Rng::new(62);
    let n = 3;
    let chain = random_chain(&mut rng, n);
    let (theta, dtheta, tau) = random_state(&mut rng, n);
    let y0 = [theta, dtheta].concat();
    let (h, steps) = (0.01, 100);
    let tab = Tableau::from_spec(find("RK4").unwrap());
    let mut arm = FreeArm::new(chain.clone(), tau.clone()).unwrap();
    let sol = integrate_fixed(
        crate::integrate::steppers::TableauStepper::new(&tab, 2 * n),
        &mut arm,
        (0.0, h * steps as f64),
        &y0,
        &crate::integrate::driver::FixedOptions::new(h, Output::EveryStep),
        &mut |_| true,
    )
    .unwrap();
    let mut y = y0.clone();
    rk4(&mut FreeArm::new(chain, tau).unwrap(), &mut y, h, steps, |_| {});
    let last = &sol.y[sol.y.len() - 2 * n..];
    for (a, b) in last.iter().zip(&y) {
        assert!((a - b).abs() < 1e-11 * (1.0 + b.abs()), "{last:?} vs {y:?}");
    }
}

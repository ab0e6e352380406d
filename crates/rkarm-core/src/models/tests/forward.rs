//! Forward dynamics: the O(n) recursion against the O(n^3) Cholesky route,
//! against the inverse dynamics, and in dual arithmetic.

use num_dual::Dual64;

use super::super::{Algorithm, ChainWorkspace, PlanarChain};
use super::{random_chain, random_state, rel_err, Rng, ALGORITHMS};

fn forward(chain: &PlanarChain, theta: &[f64], dtheta: &[f64], tau: &[f64], alg: Algorithm) -> Vec<f64> {
    let n = chain.n();
    let mut dd = vec![0.0; n];
    chain.forward_dynamics(theta, dtheta, tau, &mut dd, alg, &mut ChainWorkspace::new(n)).unwrap();
    dd
}

#[test]
fn inverse_dynamics_undoes_forward_dynamics() {
    let mut rng = Rng::new(11);
    for alg in ALGORITHMS {
        for n in [1, 2, 3, 6, 50, 200] {
            for _ in 0..3 {
                let chain = random_chain(&mut rng, n);
                let (theta, dtheta, tau) = random_state(&mut rng, n);
                let dd = forward(&chain, &theta, &dtheta, &tau, alg);
                let mut back = vec![0.0; n];
                chain.inverse_dynamics(&theta, &dtheta, &dd, &mut back, &mut ChainWorkspace::new(n)).unwrap();
                // compare with the size of the terms that cancel: tau - c - G
                let err = rel_err(&back, &tau, 1.0);
                eprintln!("{alg:?}, n = {n}: |tau - ID(FD(tau))| / max(1, |tau|) = {err:e}");
                assert!(err < 1e-10, "{alg:?}, n = {n}: relative residual {err:e}");
            }
        }
    }
}

#[test]
fn articulated_body_agrees_with_cholesky_up_to_n_500() {
    let mut rng = Rng::new(12);
    for n in [1, 2, 3, 6, 50, 500] {
        let mut worst = 0.0f64;
        for _ in 0..if n > 50 { 3 } else { 10 } {
            let chain = random_chain(&mut rng, n);
            let (theta, dtheta, tau) = random_state(&mut rng, n);
            let fast = forward(&chain, &theta, &dtheta, &tau, Algorithm::ArticulatedBody);
            let dense = forward(&chain, &theta, &dtheta, &tau, Algorithm::MassMatrix);
            let err = rel_err(&fast, &dense, 0.0);
            worst = worst.max(err);
            assert!(err < 1e-10, "n = {n}: max |O(n) - O(n^3)| / max |theta''| = {err:e}");
        }
        eprintln!("n = {n}: worst relative difference O(n) vs O(n^3) {worst:e}");
    }
}

/// The two-link closed forms (`Auto` at n = 2) against the recursions and
/// Cholesky. Every fourth case is the pose the closed form's det M was
/// chosen for: a light inner mass (m_1 = 1e-6 m_2) with the links nearly
/// aligned, where M_11 M_22 - M_12^2 cancels to about 1e-6 of its terms and
/// the solution is ill-conditioned, so the routes agree only to about 1e-10
/// (tests/test_models.py compares all three with 60-digit arithmetic there:
/// the closed form is the accurate one).
#[test]
fn two_link_closed_forms_agree_with_the_recursions() {
    let mut rng = Rng::new(15);
    for case in 0..400 {
        let (mut chain, (mut theta, dtheta, tau)) = (random_chain(&mut rng, 2), random_state(&mut rng, 2));
        let ill = case % 4 == 0;
        if ill {
            chain = PlanarChain::new(vec![1e-6, 1.0], chain.lengths().to_vec()).unwrap();
            theta[1] = theta[0] + rng.uniform(-1e-3, 1e-3);
        }
        let closed = forward(&chain, &theta, &dtheta, &tau, Algorithm::Auto);
        let recursion = forward(&chain, &theta, &dtheta, &tau, Algorithm::ArticulatedBody);
        let dense = forward(&chain, &theta, &dtheta, &tau, Algorithm::MassMatrix);
        let tol = if ill { 1e-8 } else { 1e-12 };
        for (other, name) in [(&recursion, "articulated body"), (&dense, "Cholesky")] {
            let err = rel_err(&closed, other, 0.0);
            assert!(err < tol, "case {case}: closed form vs {name} {err:e}");
        }

        // inverse dynamics (well conditioned at any pose) at moderate accelerations
        let mut ws = ChainWorkspace::new(2);
        ws.load_trig(&theta);
        let ddtheta = rng.vec(2, -3.0, 3.0);
        let (mut by_form, mut by_recursion, mut acc) = ([0.0; 2], [0.0; 2], [[0.0; 2]; 2]);
        chain.two_link_inverse(&ws.trig, &dtheta, &ddtheta, &mut by_form);
        chain.newton_euler_loaded(&ws.trig, &dtheta, &ddtheta, &mut by_recursion, &mut acc);
        let err = rel_err(&by_form, &by_recursion, 1.0);
        assert!(err < 1e-13, "case {case}: inverse closed form vs Newton-Euler {err:e}");
        if !ill {
            // the round trip ID(FD(tau)) = tau
            chain.two_link_inverse(&ws.trig, &dtheta, &closed, &mut by_form);
            assert!(rel_err(&by_form, &tau, 1.0) < 1e-12, "case {case}: {by_form:?} vs {tau:?}");
        }
    }
}

#[test]
fn dual_numbers_carry_the_same_values() {
    let mut rng = Rng::new(13);
    for alg in ALGORITHMS {
        let n = 7;
        let chain = random_chain(&mut rng, n);
        let (theta, dtheta, tau) = random_state(&mut rng, n);
        let dd = forward(&chain, &theta, &dtheta, &tau, alg);
        let d = |x: &[f64]| x.iter().map(|&v| Dual64::from_re(v)).collect::<Vec<_>>();
        let mut out = vec![Dual64::from_re(0.0); n];
        chain.forward_dynamics(&d(&theta), &d(&dtheta), &d(&tau), &mut out, alg, &mut ChainWorkspace::new(n)).unwrap();
        let re: Vec<f64> = out.iter().map(|x| x.re).collect();
        assert!(rel_err(&re, &dd, 1.0) < 1e-14, "{alg:?}");
        assert!(out.iter().all(|x| x.eps == 0.0));
    }
}

#[test]
fn workspace_is_reusable_and_resizes() {
    let mut rng = Rng::new(14);
    let mut ws = ChainWorkspace::new(3);
    for alg in ALGORITHMS {
        for n in [5, 2, 5] {
            let chain = random_chain(&mut rng, n);
            let (theta, dtheta, tau) = random_state(&mut rng, n);
            let fresh = forward(&chain, &theta, &dtheta, &tau, alg);
            for _ in 0..2 {
                let mut dd = vec![0.0; n];
                chain.forward_dynamics(&theta, &dtheta, &tau, &mut dd, alg, &mut ws).unwrap();
                assert_eq!(dd, fresh, "{alg:?}, n = {n}");
                assert_eq!(ws.n(), n);
            }
        }
    }
}

#[test]
fn gravity_torque_holds_any_pose_and_hanging_chain_rests() {
    let mut rng = Rng::new(15);
    for alg in ALGORITHMS {
        let n = 6;
        let chain = random_chain(&mut rng, n);
        let (theta, _, _) = random_state(&mut rng, n);
        let zero = vec![0.0; n];
        let mut g = vec![0.0; n];
        chain.gravity(&theta, &mut g).unwrap();
        let dd = forward(&chain, &theta, &zero, &g, alg);
        assert!(dd.iter().all(|a| a.abs() < 1e-12), "{alg:?}: tau = G should hold the pose, theta'' = {dd:?}");
        let down = vec![-std::f64::consts::FRAC_PI_2; n];
        let dd = forward(&chain, &down, &zero, &zero, alg);
        assert!(dd.iter().all(|a| a.abs() < 1e-12), "{alg:?}: hanging chain accelerates: {dd:?}");
    }
}

//! Dual-number derivatives of f(y, tau) = [theta', theta''] against central
//! finite differences of the f64 dynamics.

use super::super::{Algorithm, ChainWorkspace, Linearizer, PlanarChain};
use super::{random_chain, random_state, rel_err, Rng, ALGORITHMS};

/// f(y, tau) in f64.
fn f(chain: &PlanarChain, y: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = chain.n();
    let mut out = y[n..].to_vec();
    out.resize(2 * n, 0.0);
    let (theta, dtheta) = y.split_at(n);
    chain
        .forward_dynamics(theta, dtheta, tau, &mut out[n..], Algorithm::MassMatrix, &mut ChainWorkspace::new(n))
        .unwrap();
    out
}

/// (f(y + h dy, tau + h dtau) - f(y - h dy, tau - h dtau)) / 2h.
fn central_difference(chain: &PlanarChain, y: &[f64], tau: &[f64], dy: &[f64], dtau: &[f64], h: f64) -> Vec<f64> {
    let shift = |x: &[f64], d: &[f64], s: f64| x.iter().zip(d).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    let plus = f(chain, &shift(y, dy, h), &shift(tau, dtau, h));
    let minus = f(chain, &shift(y, dy, -h), &shift(tau, dtau, -h));
    plus.iter().zip(&minus).map(|(p, m)| (p - m) / (2.0 * h)).collect()
}

fn random_point(rng: &mut Rng, n: usize) -> (PlanarChain, Vec<f64>, Vec<f64>) {
    let chain = random_chain(rng, n);
    let (theta, dtheta, tau) = random_state(rng, n);
    (chain, [theta, dtheta].concat(), tau)
}

#[test]
fn jvp_matches_central_differences() {
    let mut rng = Rng::new(51);
    for alg in ALGORITHMS {
        for n in [1, 2, 3, 6, 20] {
            let (chain, y, tau) = random_point(&mut rng, n);
            let (dy, dtau) = (rng.vec(2 * n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
            let mut lin = Linearizer::with_algorithm(chain.clone(), alg);
            let (mut fy, mut jv) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
            lin.jvp(&y, &tau, &dy, Some(&dtau), &mut fy, &mut jv).unwrap();
            assert!(rel_err(&fy, &f(&chain, &y, &tau), 1.0) < 1e-12, "{alg:?}, n = {n}: f");
            let fd = central_difference(&chain, &y, &tau, &dy, &dtau, 1e-6);
            let err = rel_err(&jv, &fd, 1.0);
            assert!(err < 1e-7, "{alg:?}, n = {n}: JVP vs central differences {err:e}");
            // the difference quotient converges to the JVP: a bigger step is worse, like h^2
            let coarse = rel_err(&jv, &central_difference(&chain, &y, &tau, &dy, &dtau, 1e-3), 1.0);
            assert!(coarse > err, "{alg:?}, n = {n}: {coarse:e} vs {err:e}");
            // tau held fixed
            lin.jvp(&y, &tau, &dy, None, &mut fy, &mut jv).unwrap();
            let fd = central_difference(&chain, &y, &tau, &dy, &vec![0.0; n], 1e-6);
            assert!(rel_err(&jv, &fd, 1.0) < 1e-7, "{alg:?}, n = {n}: JVP without dtau");
        }
    }
}

#[test]
fn state_jacobian_matches_central_differences() {
    let mut rng = Rng::new(52);
    for n in [1, 2, 4, 9] {
        let (chain, y, tau) = random_point(&mut rng, n);
        let mut lin = Linearizer::new(chain.clone());
        let mut jac = vec![0.0; 4 * n * n];
        lin.state_jacobian(&y, &tau, &mut jac).unwrap();
        for j in 0..2 * n {
            let mut e = vec![0.0; 2 * n];
            e[j] = 1.0;
            let fd = central_difference(&chain, &y, &tau, &e, &vec![0.0; n], 1e-6);
            let col: Vec<f64> = (0..2 * n).map(|i| jac[i * 2 * n + j]).collect();
            assert!(rel_err(&col, &fd, 1.0) < 1e-7, "n = {n}, column {j}: {col:?} vs {fd:?}");
        }
        // the kinematic block is [0 I]
        for i in 0..n {
            for j in 0..2 * n {
                assert_eq!(jac[i * 2 * n + j], if j == n + i { 1.0 } else { 0.0 });
            }
        }
    }
}

#[test]
fn input_jacobian_is_the_inverse_mass_matrix() {
    let mut rng = Rng::new(53);
    for n in [1, 3, 8] {
        let (chain, y, tau) = random_point(&mut rng, n);
        let mut b = vec![0.0; 2 * n * n];
        Linearizer::new(chain.clone()).input_jacobian(&y, &tau, &mut b).unwrap();
        let mut m = vec![0.0; n * n];
        chain.mass_matrix(&y[..n], &mut m, &mut ChainWorkspace::new(n)).unwrap();
        assert!(b[..n * n].iter().all(|&x| x == 0.0));
        for i in 0..n {
            for j in 0..n {
                let mb: f64 = (0..n).map(|k| m[i * n + k] * b[(n + k) * n + j]).sum();
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((mb - id).abs() < 1e-10, "n = {n}: (M B)[{i},{j}] = {mb}");
            }
        }
    }
}

#[test]
fn both_algorithms_give_the_same_derivatives() {
    let mut rng = Rng::new(54);
    let n = 40;
    let (chain, y, tau) = random_point(&mut rng, n);
    let dy = rng.vec(2 * n, -1.0, 1.0);
    let mut out = Vec::new();
    for alg in ALGORITHMS {
        let (mut fy, mut jv) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        Linearizer::with_algorithm(chain.clone(), alg).jvp(&y, &tau, &dy, None, &mut fy, &mut jv).unwrap();
        out.push(jv);
    }
    assert!(rel_err(&out[0], &out[1], 0.0) < 1e-10);
}

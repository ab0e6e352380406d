//! M, c, G and the inverse dynamics checked against what they are derived
//! from: the kinetic energy sum m_i |v_i|^2 / 2 of the mass velocities, the
//! Christoffel symbols of M, the potential g sum m_i y_i, and Lagrange's
//! equations. Derivatives are exact (dual numbers), not finite differences.

use num_dual::Dual64;

use super::super::ChainWorkspace;
use super::{matvec, random_chain, random_state, rel_err, Rng, ALGORITHMS};

/// Cholesky pivots of a symmetric matrix (written here, independent of the crate's).
fn cholesky_pivots(a: &[f64], n: usize) -> Vec<f64> {
    let mut l = vec![0.0; n * n];
    let mut piv = Vec::with_capacity(n);
    for j in 0..n {
        let d = a[j * n + j] - (0..j).map(|k| l[j * n + k] * l[j * n + k]).sum::<f64>();
        piv.push(d);
        l[j * n + j] = d.max(0.0).sqrt();
        for i in j + 1..n {
            let s: f64 = (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum();
            l[i * n + j] = (a[i * n + j] - s) / l[j * n + j];
        }
    }
    piv
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng::new(1);
    for n in 1..=10 {
        for _ in 0..20 {
            let chain = random_chain(&mut rng, n);
            let (theta, _, _) = random_state(&mut rng, n);
            let mut ws = ChainWorkspace::new(n);
            let mut m = vec![0.0; n * n];
            chain.mass_matrix(&theta, &mut m, &mut ws).unwrap();
            for k in 0..n {
                for q in 0..n {
                    assert_eq!(m[k * n + q], m[q * n + k], "n = {n}: M not symmetric at ({k}, {q})");
                }
            }
            let piv = cholesky_pivots(&m, n);
            assert!(piv.iter().all(|&p| p > 0.0), "n = {n}: M not positive definite, pivots {piv:?}");
        }
    }
}

#[test]
fn mass_matrix_is_the_hessian_of_the_kinetic_energy() {
    // T is quadratic in theta', so M_kq = (T(e_k + e_q) - T(e_k - e_q)) / 2
    // exactly; T comes from the mass velocities, not from M.
    let mut rng = Rng::new(2);
    for n in [1, 2, 3, 5, 9] {
        let chain = random_chain(&mut rng, n);
        let (theta, _, _) = random_state(&mut rng, n);
        let mut m = vec![0.0; n * n];
        chain.mass_matrix(&theta, &mut m, &mut ChainWorkspace::new(n)).unwrap();
        for k in 0..n {
            for q in 0..n {
                let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
                plus[k] += 1.0;
                plus[q] += 1.0;
                minus[k] += 1.0;
                minus[q] -= 1.0;
                let t = |w: &[f64]| chain.kinetic_energy(&theta, w).unwrap();
                let expect = (t(&plus) - t(&minus)) / 2.0;
                assert!((m[k * n + q] - expect).abs() < 1e-12 * (1.0 + expect.abs()), "M[{k},{q}]");
            }
        }
    }
}

#[test]
fn bias_is_the_christoffel_contraction_of_the_mass_matrix() {
    // c_k = sum_{q,r} Gamma_kqr theta'_q theta'_r with
    // Gamma_kqr = (d_r M_kq + d_q M_kr - d_k M_qr) / 2, dM/dtheta_r exact by dual numbers.
    let mut rng = Rng::new(3);
    for n in [1, 2, 3, 4, 7] {
        let chain = random_chain(&mut rng, n);
        let (theta, dtheta, _) = random_state(&mut rng, n);
        let mut wsd = ChainWorkspace::<Dual64>::new(n);
        let mut dm = vec![vec![0.0; n * n]; n]; // dm[r][k*n+q] = d M_kq / d theta_r
        for (r, dmr) in dm.iter_mut().enumerate() {
            let th: Vec<Dual64> =
                theta.iter().enumerate().map(|(i, &t)| Dual64::new(t, if i == r { 1.0 } else { 0.0 })).collect();
            let mut md = vec![Dual64::from_re(0.0); n * n];
            chain.mass_matrix(&th, &mut md, &mut wsd).unwrap();
            for (o, x) in dmr.iter_mut().zip(&md) {
                *o = x.eps;
            }
        }
        let mut expect = vec![0.0; n];
        for (k, e) in expect.iter_mut().enumerate() {
            for q in 0..n {
                for r in 0..n {
                    let gamma = 0.5 * (dm[r][k * n + q] + dm[q][k * n + r] - dm[k][q * n + r]);
                    *e += gamma * dtheta[q] * dtheta[r];
                }
            }
        }
        let mut c = vec![0.0; n];
        chain.bias(&theta, &dtheta, &mut c, &mut ChainWorkspace::new(n)).unwrap();
        assert!(rel_err(&c, &expect, 1.0) < 1e-13, "n = {n}: c = {c:?}, Christoffel {expect:?}");
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let mut rng = Rng::new(4);
    for n in [1, 2, 5, 12] {
        let chain = random_chain(&mut rng, n);
        let (theta, _, _) = random_state(&mut rng, n);
        let mut g = vec![0.0; n];
        chain.gravity(&theta, &mut g).unwrap();
        for (k, gk) in g.iter().enumerate() {
            let th: Vec<Dual64> =
                theta.iter().enumerate().map(|(i, &t)| Dual64::new(t, if i == k { 1.0 } else { 0.0 })).collect();
            let dv = chain.potential_energy(&th).unwrap().eps;
            assert!((gk - dv).abs() < 1e-12 * (1.0 + dv.abs()), "n = {n}, G[{k}] = {gk}, dV = {dv}");
        }
    }
}

#[test]
fn velocities_are_time_derivatives_of_positions() {
    let mut rng = Rng::new(5);
    let n = 6;
    let chain = random_chain(&mut rng, n);
    let (theta, dtheta, _) = random_state(&mut rng, n);
    let th: Vec<Dual64> = theta.iter().zip(&dtheta).map(|(&t, &w)| Dual64::new(t, w)).collect();
    let mut p = vec![[Dual64::from_re(0.0); 2]; n];
    chain.positions(&th, &mut p).unwrap();
    let mut v = vec![[0.0; 2]; n];
    chain.velocities(&theta, &dtheta, &mut v).unwrap();
    for i in 0..n {
        assert!((p[i][0].eps - v[i][0]).abs() < 1e-13 && (p[i][1].eps - v[i][1]).abs() < 1e-13, "mass {i}");
    }
    let tip = chain.end_effector(&theta).unwrap();
    assert_eq!([tip[0], tip[1]], [p[n - 1][0].re, p[n - 1][1].re]);
    // the end effector's distance from the base never exceeds the reach
    let reach: f64 = chain.lengths().iter().sum();
    assert!(tip[0].hypot(tip[1]) <= reach + 1e-12);
}

#[test]
fn energy_is_the_quadratic_form_plus_potential() {
    let mut rng = Rng::new(6);
    for n in [1, 3, 8] {
        let chain = random_chain(&mut rng, n);
        let (theta, dtheta, _) = random_state(&mut rng, n);
        let mut m = vec![0.0; n * n];
        chain.mass_matrix(&theta, &mut m, &mut ChainWorkspace::new(n)).unwrap();
        let t: f64 = 0.5 * dtheta.iter().zip(matvec(&m, &dtheta)).map(|(a, b)| a * b).sum::<f64>();
        let mut p = vec![[0.0; 2]; n];
        chain.positions(&theta, &mut p).unwrap();
        let v: f64 = (0..n).map(|i| chain.masses()[i] * chain.g() * p[i][1]).sum();
        let e = chain.energy(&theta, &dtheta).unwrap();
        assert!((e - (t + v)).abs() < 1e-12 * (1.0 + e.abs()), "n = {n}: {e} vs {}", t + v);
    }
}

#[test]
fn inverse_dynamics_is_m_ddtheta_plus_c_plus_g() {
    let mut rng = Rng::new(7);
    for n in [1, 2, 3, 6, 20, 50] {
        let chain = random_chain(&mut rng, n);
        let (theta, dtheta, _) = random_state(&mut rng, n);
        let ddtheta = rng.vec(n, -3.0, 3.0);
        let mut ws = ChainWorkspace::new(n);
        let (mut m, mut c, mut g, mut tau) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        chain.mass_matrix(&theta, &mut m, &mut ws).unwrap();
        chain.bias(&theta, &dtheta, &mut c, &mut ws).unwrap();
        chain.gravity(&theta, &mut g).unwrap();
        chain.inverse_dynamics(&theta, &dtheta, &ddtheta, &mut tau, &mut ws).unwrap();
        let expect: Vec<f64> = matvec(&m, &ddtheta).iter().zip(&c).zip(&g).map(|((a, b), c)| a + b + c).collect();
        assert!(rel_err(&tau, &expect, 1.0) < 1e-12, "n = {n}");
    }
}

#[test]
fn power_balance_de_dt_equals_tau_dot_dtheta() {
    // Along the dynamics, dE/dt = tau . theta' exactly: E evaluated on
    // (theta + eps theta', theta' + eps theta'') gives dE/dt as its eps part.
    let mut rng = Rng::new(8);
    for alg in ALGORITHMS {
        for n in [1, 2, 4, 9] {
            let chain = random_chain(&mut rng, n);
            let (theta, dtheta, tau) = random_state(&mut rng, n);
            let mut dd = vec![0.0; n];
            chain.forward_dynamics(&theta, &dtheta, &tau, &mut dd, alg, &mut ChainWorkspace::new(n)).unwrap();
            let th: Vec<Dual64> = theta.iter().zip(&dtheta).map(|(&t, &w)| Dual64::new(t, w)).collect();
            let w: Vec<Dual64> = dtheta.iter().zip(&dd).map(|(&w, &a)| Dual64::new(w, a)).collect();
            let de = chain.energy(&th, &w).unwrap().eps;
            let power: f64 = tau.iter().zip(&dtheta).map(|(t, w)| t * w).sum();
            assert!((de - power).abs() < 1e-10 * (1.0 + power.abs()), "{alg:?}, n = {n}: dE/dt {de} vs {power}");
        }
    }
}

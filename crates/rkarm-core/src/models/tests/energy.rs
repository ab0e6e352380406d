//! Energy: the free arm conserves E up to the integrator's O(h^4); the
//! paper's printed inertia matrix (S_min(k,q) instead of S_max(k,q)) does not.

use super::super::{FreeArm, PlanarChain};
use super::{rk4, Rng, ALGORITHMS};
use crate::error::Result;
use crate::integrate::system::OdeSystem;

/// max_t |E(t) - E(0)| of an RK4 run of `sys` with step h up to t_end,
/// measuring E with `energy(theta, theta')`.
fn drift<S: OdeSystem>(sys: &mut S, y0: &[f64], h: f64, t_end: f64, energy: impl Fn(&[f64], &[f64]) -> f64) -> f64 {
    let n = y0.len() / 2;
    let e0 = energy(&y0[..n], &y0[n..]);
    let mut worst = 0.0f64;
    let mut y = y0.to_vec();
    let steps = (t_end / h).round() as usize;
    rk4(sys, &mut y, h, steps, |y| worst = worst.max((energy(&y[..n], &y[n..]) - e0).abs()));
    worst
}

fn test_chain() -> (PlanarChain, Vec<f64>) {
    let mut rng = Rng::new(31);
    let n = 4;
    let chain = PlanarChain::new(rng.vec(n, 0.5, 2.0), rng.vec(n, 0.5, 1.5)).unwrap();
    let mut y0 = rng.vec(n, -1.0, 1.0);
    y0.extend(rng.vec(n, -1.0, 1.0));
    (chain, y0)
}

#[test]
fn free_arm_conserves_energy_to_fourth_order() {
    let (chain, y0) = test_chain();
    let hs = [0.01, 0.005, 0.0025, 0.00125];
    for alg in ALGORITHMS {
        let mut arm = FreeArm::unactuated(chain.clone()).with_algorithm(alg);
        let d: Vec<f64> =
            hs.iter().map(|&h| drift(&mut arm, &y0, h, 2.0, |t, w| chain.energy(t, w).unwrap())).collect();
        eprintln!("{alg:?}: energy drift at h = {hs:?}: {d:?}");
        for i in 1..d.len() {
            let ratio = d[i - 1] / d[i];
            assert!((11.0..23.0).contains(&ratio), "{alg:?}: drift ratio {ratio} at h = {} (drifts {d:?})", hs[i]);
        }
        assert!(d[d.len() - 1] > 1e-12, "drift at round-off level, the test measures nothing: {d:?}");
    }
}

/// The dynamics as the paper prints them: S_min(k,q) in M and in c (the
/// printed c is the Christoffel contraction of the printed M, so this model is
/// Lagrangian with kinetic energy theta'^T M_min theta' / 2). Test-only.
struct PrintedMinArm {
    chain: PlanarChain,
}

impl PrintedMinArm {
    /// M_min and c_min at (theta, theta').
    fn terms(&self, theta: &[f64], dtheta: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.chain.n();
        let (l, s) = (self.chain.lengths(), self.chain.tail_masses());
        let mut m = vec![0.0; n * n];
        let mut c = vec![0.0; n];
        for k in 0..n {
            for q in 0..n {
                let a = l[k] * l[q] * s[k.min(q)];
                m[k * n + q] = a * (theta[k] - theta[q]).cos();
                c[k] += a * (theta[k] - theta[q]).sin() * dtheta[q] * dtheta[q];
            }
        }
        (m, c)
    }

    /// The printed model's own conserved energy theta'^T M_min theta' / 2 + V.
    fn printed_energy(&self, theta: &[f64], dtheta: &[f64]) -> f64 {
        let n = self.chain.n();
        let (m, _) = self.terms(theta, dtheta);
        let t: f64 = (0..n).map(|k| (0..n).map(|q| dtheta[k] * m[k * n + q] * dtheta[q]).sum::<f64>()).sum();
        0.5 * t + self.chain.potential_energy(theta).unwrap()
    }
}

impl OdeSystem for PrintedMinArm {
    fn dim(&self) -> usize {
        2 * self.chain.n()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let n = self.chain.n();
        let (theta, dtheta) = y.split_at(n);
        let (mut m, c) = self.terms(theta, dtheta);
        let mut g = vec![0.0; n];
        self.chain.gravity(theta, &mut g)?;
        let mut b: Vec<f64> = (0..n).map(|k| -c[k] - g[k]).collect();
        solve_partial_pivoting(&mut m, &mut b, n);
        dydt[..n].copy_from_slice(dtheta);
        dydt[n..].copy_from_slice(&b);
        Ok(())
    }
}

/// Gaussian elimination with partial pivoting (works for indefinite matrices).
fn solve_partial_pivoting(a: &mut [f64], b: &mut [f64], n: usize) {
    for j in 0..n {
        let p = (j..n).max_by(|&x, &y| a[x * n + j].abs().total_cmp(&a[y * n + j].abs())).unwrap();
        for col in 0..n {
            a.swap(j * n + col, p * n + col);
        }
        b.swap(j, p);
        for i in j + 1..n {
            let f = a[i * n + j] / a[j * n + j];
            for col in j..n {
                a[i * n + col] -= f * a[j * n + col];
            }
            b[i] -= f * b[j];
        }
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| a[i * n + k] * b[k]).sum();
        b[i] = (b[i] - s) / a[i * n + i];
    }
}

#[test]
fn printed_min_form_does_not_conserve_energy() {
    // Three links at right angles to each other (the printed M is singular
    // when links align, see the next test), moving slowly for 0.5 s.
    let chain = PlanarChain::new(vec![0.3, 0.3, 1.0], vec![1.0, 0.8, 0.6]).unwrap();
    let y0 = [0.0, 1.5, 3.0, 0.3, -0.2, 0.4];
    let mut printed = PrintedMinArm { chain: chain.clone() };
    let mut arm = FreeArm::unactuated(chain.clone());
    let hs = [0.01, 0.005, 0.0025];
    let (t_end, e) = (0.5, |t: &[f64], w: &[f64]| chain.energy(t, w).unwrap());
    let physical: Vec<f64> = hs.iter().map(|&h| drift(&mut printed, &y0, h, t_end, e)).collect();
    let judge = PrintedMinArm { chain: chain.clone() };
    let own: Vec<f64> =
        hs.iter().map(|&h| drift(&mut printed, &y0, h, t_end, |t, w| judge.printed_energy(t, w))).collect();
    let correct: Vec<f64> = hs.iter().map(|&h| drift(&mut arm, &y0, h, t_end, e)).collect();
    eprintln!("h = {hs:?}\n  printed form, physical E drift {physical:?}\n  printed form, its own E_min drift {own:?}\n  correct form, E drift {correct:?}");
    let scale = chain.energy(&y0[..3], &y0[3..]).unwrap().abs().max(1.0);
    for i in 1..hs.len() {
        // O(1): halving h leaves the drift essentially unchanged ...
        let ratio = physical[i - 1] / physical[i];
        assert!((0.9..1.1).contains(&ratio), "printed-form drift ratio {ratio} ({physical:?})");
        // ... while the correct model's drift falls like h^4
        assert!(correct[i - 1] / correct[i] > 11.0, "correct-form drift {correct:?}");
    }
    assert!(physical[2] > 1e-2 * scale, "printed-form drift {physical:?} is not O(1)");
    assert!(physical[2] > 1e6 * correct[2], "printed {physical:?} vs correct {correct:?}");
    // the printed model is self-consistent: it conserves its own (wrong) energy to O(h^4)
    assert!(own[2] < 1e-6 * scale && own[1] / own[2] > 11.0, "printed model's own energy drift {own:?}");
}

#[test]
fn printed_min_matrix_is_indefinite_when_links_align() {
    // n = 2, aligned links: det M_min = l1^2 l2^2 (m1 + m2) (m2 - (m1 + m2)) < 0,
    // while the correct M has det = l1^2 l2^2 (m1 + m2) m2 - (l1 l2 m2)^2 > 0.
    let chain = PlanarChain::new(vec![1.0, 1.0], vec![1.0, 1.0]).unwrap();
    let printed = PrintedMinArm { chain: chain.clone() };
    let (m, _) = printed.terms(&[0.4, 0.4], &[0.0, 0.0]);
    assert!(m[0] * m[3] - m[1] * m[2] < 0.0, "printed M = {m:?}");
    let mut mm = [0.0; 4];
    chain.mass_matrix(&[0.4, 0.4], &mut mm, &mut super::super::ChainWorkspace::new(2)).unwrap();
    assert!(mm[0] * mm[3] - mm[1] * mm[2] > 0.0, "M = {mm:?}");
}

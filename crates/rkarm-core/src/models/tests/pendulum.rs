//! n = 2 against the textbook double pendulum, written here in its usual form:
//! angles phi_i from the downward vertical (theta_i = phi_i - pi/2), e.g.
//! Goldstein's Lagrangian and the explicit accelerations of myphysicslab.com.

use super::super::{Algorithm, ChainWorkspace, PlanarChain};
use super::Rng;
use super::ALGORITHMS;
use std::f64::consts::FRAC_PI_2;

struct Textbook {
    m1: f64,
    m2: f64,
    l1: f64,
    l2: f64,
    g: f64,
}

impl Textbook {
    /// M, c, G in the phi variables.
    #[allow(clippy::type_complexity)]
    fn terms(&self, p1: f64, p2: f64, w1: f64, w2: f64) -> ([f64; 4], [f64; 2], [f64; 2]) {
        let Textbook { m1, m2, l1, l2, g } = *self;
        let (s12, c12) = (p1 - p2).sin_cos();
        let m = [(m1 + m2) * l1 * l1, m2 * l1 * l2 * c12, m2 * l1 * l2 * c12, m2 * l2 * l2];
        let c = [m2 * l1 * l2 * s12 * w2 * w2, -m2 * l1 * l2 * s12 * w1 * w1];
        let gr = [(m1 + m2) * g * l1 * p1.sin(), m2 * g * l2 * p2.sin()];
        (m, c, gr)
    }

    /// The unforced accelerations (phi1'', phi2'').
    fn accelerations(&self, p1: f64, p2: f64, w1: f64, w2: f64) -> [f64; 2] {
        let Textbook { m1, m2, l1, l2, g } = *self;
        let den = 2.0 * m1 + m2 - m2 * (2.0 * p1 - 2.0 * p2).cos();
        let a1 = (-g * (2.0 * m1 + m2) * p1.sin()
            - m2 * g * (p1 - 2.0 * p2).sin()
            - 2.0 * (p1 - p2).sin() * m2 * (w2 * w2 * l2 + w1 * w1 * l1 * (p1 - p2).cos()))
            / (l1 * den);
        let a2 = 2.0
            * (p1 - p2).sin()
            * (w1 * w1 * l1 * (m1 + m2) + g * (m1 + m2) * p1.cos() + w2 * w2 * l2 * m2 * (p1 - p2).cos())
            / (l2 * den);
        [a1, a2]
    }
}

#[test]
fn two_links_match_the_textbook_double_pendulum() {
    let mut rng = Rng::new(21);
    for _ in 0..50 {
        let tb = Textbook {
            m1: rng.uniform(0.3, 3.0),
            m2: rng.uniform(0.3, 3.0),
            l1: rng.uniform(0.3, 2.0),
            l2: rng.uniform(0.3, 2.0),
            g: 9.81,
        };
        let chain = PlanarChain::new(vec![tb.m1, tb.m2], vec![tb.l1, tb.l2]).unwrap();
        let pi = std::f64::consts::PI;
        let (p1, p2, w1, w2) =
            (rng.uniform(-pi, pi), rng.uniform(-pi, pi), rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let theta = [p1 - FRAC_PI_2, p2 - FRAC_PI_2];
        let dtheta = [w1, w2];
        let (m_tb, c_tb, g_tb) = tb.terms(p1, p2, w1, w2);

        let mut ws = ChainWorkspace::new(2);
        let (mut m, mut c, mut g) = ([0.0; 4], [0.0; 2], [0.0; 2]);
        chain.mass_matrix(&theta, &mut m, &mut ws).unwrap();
        chain.bias(&theta, &dtheta, &mut c, &mut ws).unwrap();
        chain.gravity(&theta, &mut g).unwrap();
        for i in 0..4 {
            assert!((m[i] - m_tb[i]).abs() < 1e-12, "M[{i}]: {} vs {}", m[i], m_tb[i]);
        }
        for i in 0..2 {
            assert!((c[i] - c_tb[i]).abs() < 1e-11, "c[{i}]: {} vs {}", c[i], c_tb[i]);
            assert!((g[i] - g_tb[i]).abs() < 1e-11, "G[{i}]: {} vs {}", g[i], g_tb[i]);
        }
        let expect = tb.accelerations(p1, p2, w1, w2);
        for alg in ALGORITHMS {
            let mut dd = [0.0; 2];
            chain.forward_dynamics(&theta, &dtheta, &[0.0, 0.0], &mut dd, alg, &mut ws).unwrap();
            for i in 0..2 {
                assert!((dd[i] - expect[i]).abs() < 1e-10 * (1.0 + expect[i].abs()), "{alg:?} theta''[{i}]");
            }
        }
    }
}

#[test]
fn one_link_is_the_simple_pendulum() {
    // m l^2 theta'' = -m g l cos(theta) + tau
    let chain = PlanarChain::with_gravity(vec![2.0], vec![0.5], 3.0).unwrap();
    let mut dd = [0.0];
    chain.forward_dynamics(&[0.3], &[1.7], &[0.2], &mut dd, Algorithm::default(), &mut ChainWorkspace::new(1)).unwrap();
    let expect = (-2.0 * 3.0 * 0.5 * 0.3f64.cos() + 0.2) / (2.0 * 0.25);
    assert!((dd[0] - expect).abs() < 1e-14);
}

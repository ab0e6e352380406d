//! Cost per forward-dynamics call of each algorithm. Not a correctness test:
//! `#[ignore]`d, run it in release with
//! `cargo test --release -p rkarm-core models::tests::timing -- --ignored --nocapture`.

use std::hint::black_box;
use std::time::Instant;

use super::super::{Algorithm, ChainWorkspace};
use super::{random_chain, random_state, Rng};

/// Mean nanoseconds per call, over repeats filling about `budget_ms`.
fn ns_per_call(mut call: impl FnMut(), budget_ms: f64) -> f64 {
    let start = Instant::now();
    let mut reps = 0u64;
    while reps < 3 || start.elapsed().as_secs_f64() * 1e3 < budget_ms / 4.0 {
        call();
        reps += 1;
    }
    // measure again with the calibrated count (warm caches)
    let start = Instant::now();
    for _ in 0..reps * 3 {
        call();
    }
    start.elapsed().as_nanos() as f64 / (reps * 3) as f64
}

#[test]
#[ignore = "timing, not a test: run in release with --ignored --nocapture"]
fn timing_forward_dynamics() {
    let mut rng = Rng::new(71);
    println!("{:>6} {:>16} {:>16} {:>16}", "n", "Auto", "ArticulatedBody", "MassMatrix");
    for n in [1, 2, 3, 4, 6, 10, 50, 200, 1000] {
        let chain = random_chain(&mut rng, n);
        let (theta, dtheta, tau) = random_state(&mut rng, n);
        let mut ws = ChainWorkspace::new(n);
        let mut dd = vec![0.0; n];
        let mut t = [0.0; 3];
        for (i, alg) in [Algorithm::Auto, Algorithm::ArticulatedBody, Algorithm::MassMatrix].into_iter().enumerate() {
            t[i] = ns_per_call(
                || {
                    chain
                        .forward_dynamics(black_box(&theta), black_box(&dtheta), black_box(&tau), &mut dd, alg, &mut ws)
                        .unwrap();
                    black_box(&dd);
                },
                400.0,
            );
        }
        println!("{n:>6} {:>13.1} ns {:>13.1} ns {:>13.1} ns", t[0], t[1], t[2]);
    }
}

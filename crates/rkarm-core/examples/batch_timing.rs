//! The batch benchmark's first case in Rust alone: 2-link computed torque
//! along a quintic, 10 s at h = 1 ms with RK4, many gain sets; ns per run
//! and step on one thread, packs (SIMD lanes) against runs one by one.
//!
//!     cargo run --release -p rkarm-core --example batch_timing
use rkarm_core::control::{simulate_batch, BatchOptions, ClosedLoop, Controller, Law, Reference, Stepping};
use rkarm_core::integrate::steppers::Scheme;
use rkarm_core::methods::registry::find;
use rkarm_core::methods::tableau::Tableau;
use rkarm_core::models::PlanarChain;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Instant;

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let chain = PlanarChain::new(vec![1.0, 1.0], vec![1.0, 1.0]).unwrap();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let reference =
        Reference::Quintic { from: vec![-half_pi; 2], to: vec![half_pi / 2.0, half_pi], t0: 0.0, duration: 2.0 };
    let loops: Vec<ClosedLoop> = (0..runs)
        .map(|r| {
            let (kp, kd) = (50.0 + r as f64, 10.0 + 0.1 * r as f64);
            let law = Law::ComputedTorque { kp: vec![kp; 2], kd: vec![kd; 2], ki: vec![0.0; 2] };
            ClosedLoop::new(chain.clone(), Controller::new(law, reference.clone())).unwrap()
        })
        .collect();
    let u0 = vec![vec![0.0, 0.0, -half_pi, -half_pi, 0.0, 0.0]; runs];
    let scheme = Scheme::Tableau(Tableau::from_spec(find("RK4").unwrap()));
    let stepping = Stepping::Fixed { h: 0.001 };
    let opts = BatchOptions { span: (0.0, 10.0), stepping: &stepping, t_eval: None, threads: 1 };
    let (abort, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    let best = (0..3)
        .map(|_| {
            let start = Instant::now();
            simulate_batch(&scheme, &loops, &u0, &opts, &abort, &done).unwrap();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    println!("{runs} runs x 10 000 steps, 1 thread: {:.1} ns per run and step", best * 1e9 / (runs as f64 * 1e4));
}

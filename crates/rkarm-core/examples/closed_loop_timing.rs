//! Where a step of the closed loop goes: the 2024 paper's 6-link example under
//! its PID, timed piece by piece (forward dynamics, one sin/cos, the
//! closed-loop right-hand side, a whole RK4 step). The figures in
//! docs/control.md come from this program:
//!
//!     cargo run --release -p rkarm-core --example closed_loop_timing
#[path = "common/mod.rs"]
mod common;
use rkarm_core::control::{simulate, ClosedLoop, Controller, Law, Reference, Stepping};
use rkarm_core::integrate::steppers::Scheme;
use rkarm_core::integrate::system::OdeSystem;
use rkarm_core::methods::registry::find;
use rkarm_core::methods::tableau::Tableau;
use rkarm_core::models::{Algorithm, ChainWorkspace, PlanarChain};
use std::hint::black_box;
use std::time::Instant;

const CALLS: u32 = 2_000_000;

/// Best of three of `f` run CALLS times, in ns per call.
fn ns_per_call(f: impl FnMut()) -> f64 {
    common::ns_per_call(CALLS, 3, f)
}

/// Not inlined, so that the loop cannot hoist any of its work.
#[inline(never)]
fn forward(chain: &PlanarChain, theta: &[f64], zero: &[f64], dd: &mut [f64], ws: &mut ChainWorkspace<f64>) {
    chain.forward_dynamics(theta, zero, zero, dd, Algorithm::ArticulatedBody, ws).unwrap();
}

fn main() {
    let links = vec![6.0, 5.0, 4.0, 3.0, 2.0, 1.0];
    let chain = PlanarChain::new(links.clone(), links).unwrap();
    let (mut ws, zero, mut dd) = (ChainWorkspace::new(6), [0.0; 6], [0.0; 6]);
    let theta = [std::f64::consts::FRAC_PI_2; 6];
    let fd = ns_per_call(|| forward(&chain, black_box(&theta), &zero, &mut dd, &mut ws));
    let sc = ns_per_call(|| {
        black_box(black_box(1.2f64).sin_cos());
    });
    let mut cs = [[0.0; 2]; 6];
    let sc6 = ns_per_call(|| {
        rkarm_core::models::trig::load_cos_sin(black_box(&theta), &mut cs);
        black_box(&cs);
    });
    let law = Law::PaperPid {
        kp: vec![30.0; 6],
        kd: vec![15.0, 10.0, 10.0, 10.0, 10.0, 10.0],
        ki: vec![20.0, 20.0, 10.0, 10.0, 10.0, 10.0],
    };
    let target: Vec<f64> = (2..8).map(|k| std::f64::consts::PI / f64::from(k)).collect();
    let mut sys = ClosedLoop::new(chain, Controller::new(law, Reference::SetPoint(target))).unwrap();
    let mut u = vec![0.0; 18];
    u[6..12].fill(std::f64::consts::FRAC_PI_2);
    let mut du = vec![0.0; 18];
    let rhs = ns_per_call(|| sys.rhs(0.0, black_box(&u), &mut du).unwrap());
    let scheme = Scheme::Tableau(Tableau::from_spec(find("RK4").unwrap()));
    let step = (0..3)
        .map(|_| {
            let start = Instant::now();
            let tr = simulate(
                &scheme,
                &mut sys,
                (0.0, 300.0),
                &u,
                &Stepping::Fixed { h: 0.001 },
                Some(&[300.0]),
                &mut |_| true,
            )
            .unwrap();
            start.elapsed().as_nanos() as f64 / tr.nsteps as f64
        })
        .fold(f64::INFINITY, f64::min);
    println!("forward dynamics (6 links): {fd:.1} ns per call");
    println!("one sin_cos:                {sc:.1} ns");
    println!("six (sin, cos), vectorised: {sc6:.1} ns");
    // the public forward dynamics (libm sin/cos, checked slices) is not the rhs's own: no share is printed
    println!("closed-loop right-hand side: {rhs:.1} ns");
    println!("RK4 step (4 right-hand sides): {step:.1} ns");
}

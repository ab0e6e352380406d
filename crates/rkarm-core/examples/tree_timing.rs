//! Where a closed-loop step of a 3-D arm goes: the tree's forward dynamics
//! (ABA), its gravity torques, the load and ABA of one state against a pack
//! of 4 SIMD lanes (what a batch's packs gain per state), and the closed
//! loop's right-hand side and RK4 step under PD + gravity, timed in the
//! core, on a URDF (default: the shipped PUMA 560):
//!
//!     cargo run --release -p rkarm-core --example tree_timing [-- path/to/arm.urdf]
//!
//! (from the repository root). Python-side figures and the peers:
//! `benches/bench_tree.py`.

#[path = "common/mod.rs"]
mod common;
use rkarm_core::control::{simulate, simulate_batch, BatchOptions, ClosedLoop, Controller, Law, Reference, Stepping};
use rkarm_core::integrate::steppers::Scheme;
use rkarm_core::integrate::system::OdeSystem;
use rkarm_core::methods::registry::find;
use rkarm_core::methods::tableau::Tableau;
use rkarm_core::models::lanes::Lanes;
use rkarm_core::models::tree::TreeWorkspace;
use rkarm_core::models::urdf::{from_urdf_file, UrdfOptions};
use rkarm_core::models::{ArmModel, RigidBodyTree};
use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Instant;

const CALLS: u32 = 300_000;

/// Best of five of `f` run CALLS times, in ns per call.
fn ns_per_call(f: impl FnMut()) -> f64 {
    common::ns_per_call(CALLS, 5, f)
}

/// Not inlined, so that the loop cannot hoist any of its work.
#[inline(never)]
fn aba(t: &RigidBodyTree, q: &[f64], qd: &[f64], tau: &[f64], dd: &mut [f64], ws: &mut TreeWorkspace<f64>) {
    t.forward_dynamics(q, qd, tau, dd, ws).unwrap();
}

#[inline(never)]
fn gravity(t: &RigidBodyTree, q: &[f64], g: &mut [f64], ws: &mut TreeWorkspace<f64>) {
    t.gravity(q, g, ws).unwrap();
}

/// The closed loop's load and ABA, as a pack of N lanes calls them (N = 1: one state).
#[inline(never)]
fn aba_loaded<const N: usize>(
    t: &RigidBodyTree,
    q: &[Lanes<N>],
    qd: &[Lanes<N>],
    dd: &mut [Lanes<N>],
    ws: &mut TreeWorkspace<Lanes<N>>,
) {
    t.load(q, ws);
    t.forward_dynamics_loaded(qd, qd, dd, ws);
}

fn main() {
    let packed_only = std::env::args().any(|a| a == "--packed");
    let path = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .unwrap_or_else(|| "python/rkarm/robots/puma560.urdf".into());
    let tree = from_urdf_file(std::path::Path::new(&path), &UrdfOptions::default()).unwrap().tree;
    let n = tree.dof();
    let mut ws = tree.workspace::<f64>();
    let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.17 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.21 * i as f64).collect();
    let (mut dd, mut g) = (vec![0.0; n], vec![0.0; n]);
    let fd = ns_per_call(|| aba(&tree, black_box(&q), &qd, &qd, &mut dd, &mut ws));
    let gv = ns_per_call(|| gravity(&tree, black_box(&q), &mut g, &mut ws));
    let lanes = |x: &[f64]| -> Vec<Lanes<4>> { x.iter().map(|&v| Lanes([v, v + 0.01, v - 0.02, v + 0.03])).collect() };
    let (q4, qd4, mut dd4, mut ws4) = (lanes(&q), lanes(&qd), vec![Lanes([0.0; 4]); n], tree.workspace::<Lanes<4>>());
    let fd4 = ns_per_call(|| aba_loaded(&tree, black_box(&q4), &qd4, &mut dd4, &mut ws4));
    let one = |x: &[f64]| -> Vec<Lanes<1>> { x.iter().map(|&v| Lanes([v])).collect() };
    let (q1, qd1, mut dd1, mut ws1) = (one(&q), one(&qd), vec![Lanes([0.0]); n], tree.workspace::<Lanes<1>>());
    let fd1 = ns_per_call(|| aba_loaded(&tree, black_box(&q1), &qd1, &mut dd1, &mut ws1));
    let law = Law::PdGravity { kp: vec![100.0; n], kd: vec![20.0; n] };
    let mut sys = ClosedLoop::new(tree, Controller::new(law, Reference::SetPoint(vec![0.2; n]))).unwrap();
    let mut u = vec![0.0; 3 * n];
    u[n..2 * n].copy_from_slice(&q);
    u[2 * n..].copy_from_slice(&qd);
    let mut du = vec![0.0; 3 * n];
    let rhs = ns_per_call(|| sys.rhs(0.0, black_box(&u), &mut du).unwrap());
    let scheme = Scheme::Tableau(Tableau::from_spec(find("RK4").unwrap()));
    let step = (0..5)
        .map(|_| {
            let start = Instant::now();
            let fixed = Stepping::Fixed { h: 0.001 };
            let tr = simulate(&scheme, &mut sys, (0.0, 10.0), &u, &fixed, Some(&[10.0]), &mut |_| true).unwrap();
            start.elapsed().as_nanos() as f64 / tr.nsteps as f64
        })
        .fold(f64::INFINITY, f64::min);
    // a batch of 1 runs one by one (recording every step for its metrics), one of 48 in packs of SIMD lanes
    let batch = |runs: usize| {
        let loops = vec![sys.clone(); runs];
        let u0 = vec![u.clone(); runs];
        let fixed = Stepping::Fixed { h: 0.001 };
        let opts = BatchOptions { span: (0.0, 2.0), stepping: &fixed, t_eval: None, threads: 1 };
        let (abort, done) = (AtomicBool::new(false), AtomicUsize::new(0));
        let start = Instant::now();
        simulate_batch(&scheme, &loops, &u0, &opts, &abort, &done).unwrap();
        start.elapsed().as_nanos() as f64 / (runs as f64 * 2000.0)
    };
    if packed_only {
        // for a profiler: the packed batch alone
        println!("packed: {:.1} ns per run and step", batch(480));
        return;
    }
    let (one, packed) = (batch(1), batch(48));
    println!("{path} ({n} joints)");
    println!("forward dynamics (ABA, checked entry): {fd:.1} ns per call");
    println!("gravity torques (checked entry):       {gv:.1} ns per call");
    println!("load + ABA, one state (1 lane):        {fd1:.1} ns per call");
    println!("load + ABA, a pack of 4 lanes:         {fd4:.1} ns per call ({:.1} per state)", fd4 / 4.0);
    println!("closed-loop rhs, PD + gravity:         {rhs:.1} ns per call");
    println!("closed-loop RK4 step, PD + gravity:    {step:.1} ns per step");
    println!("  in a batch, one by one (1 thread):   {one:.1} ns per run and step");
    println!("  in a batch of 48, packed (1 thread): {packed:.1} ns per run and step");
}

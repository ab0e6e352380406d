//! Time per call of the tree's forward dynamics (ABA) in the core, on the
//! shipped PUMA 560: `cargo run --release -p rkarm-core --example tree_timing`
//! (from the repository root). Python-side figures: `benches/bench_tree.py`.

use rkarm_core::models::urdf::{from_urdf_file, UrdfOptions};
use rkarm_core::models::ArmModel;
use std::time::Instant;
fn main() {
    let arm =
        from_urdf_file(std::path::Path::new("python/rkarm/robots/puma560.urdf"), &UrdfOptions::default()).unwrap();
    let t = arm.tree;
    let mut ws = t.workspace::<f64>();
    let q = [0.3, -0.2, 0.5, 0.1, 0.7, -0.4];
    let mut qdd = [0.0; 6];
    let n = 200_000;
    for _ in 0..3 {
        let s = Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            let mut qq = q;
            qq[0] += k as f64 * 1e-9;
            t.forward_dynamics(&qq, &q, &q, &mut qdd, &mut ws).unwrap();
            acc += qdd[0];
        }
        println!("aba {:.1} ns per call ({acc})", s.elapsed().as_nanos() as f64 / n as f64);
    }
}

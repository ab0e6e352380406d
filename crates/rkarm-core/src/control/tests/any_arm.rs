//! The closed loop, every law, torque limits, a mismatched model and the
//! packs on an arm that is not the planar chain: the control code sees only
//! [`ArmModel`].
//!
//! The arm is n independent pendula (joint i: a point mass m_i on a
//! massless rod of length l_i about its own pivot, angle from the x-axis,
//! gravity along -y), written here from its closed form
//! m_i l_i^2 theta_i'' + m_i g l_i cos(theta_i) = tau_i. Every law acts joint
//! by joint on such an arm, so its closed loop is n one-link closed loops,
//! and a one-link [`PlanarChain`] is that same pendulum computed by the
//! chain's own recursions: the reference is n one-link runs.

// the pendula index their parameters and the state together: plain index loops read best
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::integrate::driver::Status;
use crate::integrate::steppers::Scheme;
use crate::methods::registry::find;
use crate::methods::tableau::Tableau;
use crate::models::{ArmModel, Lanes, PlanarChain, Real, Scalar};
use crate::Result;
use std::sync::atomic::{AtomicBool, AtomicUsize};

const G: f64 = 9.81;
const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

#[derive(Debug, Clone, PartialEq)]
struct Pendula {
    masses: Vec<f64>,
    lengths: Vec<f64>,
}

/// cos theta_i, loaded once per evaluation.
#[derive(Debug, Clone)]
struct Cosines<T>(Vec<T>);

impl Pendula {
    fn inertia(&self, i: usize) -> f64 {
        self.masses[i] * self.lengths[i] * self.lengths[i]
    }
    fn weight_arm(&self, i: usize) -> f64 {
        self.masses[i] * G * self.lengths[i]
    }
}

impl ArmModel for Pendula {
    type Workspace<T: Real> = Cosines<T>;

    fn dof(&self) -> usize {
        self.masses.len()
    }
    fn workspace<T: Real>(&self) -> Cosines<T> {
        Cosines(vec![T::splat(0.0); self.dof()])
    }
    fn load<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut Cosines<Lanes<N>>) {
        for (c, th) in ws.0.iter_mut().zip(theta) {
            *c = th.map(f64::cos);
        }
    }
    fn forward_dynamics_loaded<T: Real>(&self, _: &[T], tau: &[T], ddtheta: &mut [T], ws: &mut Cosines<T>) {
        for i in 0..self.dof() {
            ddtheta[i] = (tau[i] - ws.0[i] * self.weight_arm(i)) * (1.0 / self.inertia(i));
        }
    }
    fn inverse_dynamics_loaded<T: Real>(&self, _: &[T], ddtheta: &[T], tau: &mut [T], ws: &mut Cosines<T>) {
        for i in 0..self.dof() {
            tau[i] = ddtheta[i] * self.inertia(i) + ws.0[i] * self.weight_arm(i);
        }
    }
    fn gravity_loaded<T: Real>(&self, out: &mut [T], ws: &mut Cosines<T>) {
        for i in 0..self.dof() {
            out[i] = ws.0[i] * self.weight_arm(i);
        }
    }
    fn mass_matrix<T: Scalar>(&self, _: &[T], out: &mut [T], _: &mut Cosines<T>) -> Result<()> {
        let n = self.dof();
        for (k, o) in out.iter_mut().enumerate() {
            *o = T::from(if k / n == k % n { self.inertia(k / n) } else { 0.0 });
        }
        Ok(())
    }
    fn bias<T: Scalar>(&self, _: &[T], _: &[T], out: &mut [T], _: &mut Cosines<T>) -> Result<()> {
        out.iter_mut().for_each(|o| *o = T::from(0.0));
        Ok(())
    }
    fn gravity<T: Scalar>(&self, theta: &[T], out: &mut [T], _: &mut Cosines<T>) -> Result<()> {
        for i in 0..self.dof() {
            out[i] = theta[i].cos() * self.weight_arm(i);
        }
        Ok(())
    }
    fn inverse_dynamics<T: Scalar>(
        &self,
        th: &[T],
        _: &[T],
        dd: &[T],
        tau: &mut [T],
        _: &mut Cosines<T>,
    ) -> Result<()> {
        for i in 0..self.dof() {
            tau[i] = dd[i] * self.inertia(i) + th[i].cos() * self.weight_arm(i);
        }
        Ok(())
    }
    fn forward_dynamics<T: Scalar>(
        &self,
        th: &[T],
        _: &[T],
        tau: &[T],
        dd: &mut [T],
        _: &mut Cosines<T>,
    ) -> Result<()> {
        for i in 0..self.dof() {
            dd[i] = (tau[i] - th[i].cos() * self.weight_arm(i)) / self.inertia(i);
        }
        Ok(())
    }
    fn frame_origins(&self, theta: &[f64]) -> Result<Vec<[f64; 3]>> {
        let ends = theta.iter().zip(&self.lengths).map(|(th, l)| [l * th.cos(), l * th.sin(), 0.0]);
        Ok(std::iter::once([0.0; 3]).chain(ends).collect())
    }
}

fn pendula() -> Pendula {
    Pendula { masses: vec![1.0, 0.5, 2.0], lengths: vec![2.0, 1.0, 0.7] }
}

/// Law `kind` (the five of the registry) with joint i's gains `gains(i)`.
fn law(kind: usize, joints: &[usize]) -> Law {
    let v = |base: f64| joints.iter().map(|&i| base * (1.0 + 0.2 * i as f64)).collect::<Vec<_>>();
    match kind {
        0 => Law::PaperPid { kp: v(30.0), kd: v(10.0), ki: v(5.0) },
        1 => Law::Pid { kp: v(60.0), kd: v(20.0), ki: v(1.0) },
        2 => Law::PdGravity { kp: v(60.0), kd: v(20.0) },
        3 => Law::ComputedTorque { kp: v(100.0), kd: v(20.0), ki: v(2.0) },
        _ => Law::SlidingMode { lambda: v(5.0), k: v(4.0), phi: v(0.05) },
    }
}

fn controller<M: ArmModel>(kind: usize, joints: &[usize], limited: bool, model: Option<M>) -> Controller<M> {
    let pick = |v: [f64; 3]| joints.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let reference =
        Reference::Quintic { from: pick([-HALF_PI; 3]), to: pick([HALF_PI, 0.2, -0.4]), t0: 0.0, duration: 1.0 };
    let mut c = Controller::new(law(kind, joints), reference);
    c.torque_limit = limited.then(|| pick([40.0, 4.0, 15.0]));
    c.model = model;
    c
}

fn one_link(arm: &Pendula, i: usize) -> PlanarChain {
    PlanarChain::new(vec![arm.masses[i]], vec![arm.lengths[i]]).unwrap()
}

fn u0(joints: &[usize]) -> Vec<f64> {
    let pick = |v: [f64; 3]| joints.iter().map(|&i| v[i]).collect::<Vec<_>>();
    [pick([0.0; 3]), pick([-HALF_PI, -1.2, 0.3]), pick([0.0, 0.5, 0.0])].concat()
}

fn rk4() -> Scheme {
    Scheme::Tableau(Tableau::from_spec(find("RK4").unwrap()))
}

/// Every law, with and without limits, on the nominal model and on a
/// mismatched one (the model's own workspace): the 3-joint run's states and
/// torques at every step are the three one-link chains' to rounding.
#[test]
fn every_law_on_another_arm_is_its_one_link_runs() {
    let (arm, stepping) = (pendula(), Stepping::Fixed { h: 0.01 });
    let believed = Pendula { masses: vec![1.2, 0.4, 2.5], ..pendula() };
    for kind in 0..5 {
        for (limited, mismatched) in [(false, false), (true, false), (false, true)] {
            let what = format!("law {kind}, limited {limited}, mismatched {mismatched}");
            let c = controller(kind, &[0, 1, 2], limited, mismatched.then(|| believed.clone()));
            let mut sys = ClosedLoop::new(arm.clone(), c).unwrap();
            assert_eq!(sys.model() == sys.plant(), !mismatched);
            let all = simulate(&rk4(), &mut sys, (0.0, 1.5), &u0(&[0, 1, 2]), &stepping, None, &mut |_| true).unwrap();
            assert_eq!(all.status, Some(Status::Finished), "{what}: {}", all.message);
            for i in 0..3 {
                let model = mismatched.then(|| one_link(&believed, i));
                let mut one = ClosedLoop::new(one_link(&arm, i), controller(kind, &[i], limited, model)).unwrap();
                let alone = simulate(&rk4(), &mut one, (0.0, 1.5), &u0(&[i]), &stepping, None, &mut |_| true).unwrap();
                assert_eq!(alone.t, all.t, "{what}");
                for k in 0..all.t.len() {
                    for (part, scale) in [(0, 1.0), (1, 1.0), (2, 10.0)] {
                        let (a, b) = (all.u[9 * k + 3 * part + i], alone.u[3 * k + part]);
                        assert!(
                            (a - b).abs() <= 1e-11 * scale * (1.0 + b.abs()),
                            "{what}: joint {i} step {k}: {a} vs {b}"
                        );
                    }
                    let (a, b) = (all.tau[3 * k + i], alone.tau[k]);
                    assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{what}: tau {i} step {k}: {a} vs {b}");
                }
            }
        }
    }
}

/// The packs take the other arm too: a batch of pendula runs in SIMD lanes
/// equals its runs one by one, bit for bit.
#[test]
fn packs_of_another_arm_equal_their_runs() {
    if packs::lane_width::<Pendula>() == 0 {
        eprintln!("no SIMD pack kernel on this processor: packs are not used, nothing to compare");
        return;
    }
    // every pack width this processor has (AVX-512's and AVX2's kernels on an AVX-512 machine)
    for width in packs::supported_widths::<Pendula>() {
        packs_of_pendula_equal_their_runs(width);
    }
}

fn packs_of_pendula_equal_their_runs(width: usize) {
    let stepping = Stepping::Fixed { h: 0.01 };
    let opts = BatchOptions { span: (0.0, 1.0), stepping: &stepping, t_eval: None, threads: 1 };
    let scheme = rk4();
    let plan = packs::PackPlan::new(&scheme, &opts).unwrap();
    for kind in 0..5 {
        let loops: Vec<ClosedLoop<Pendula>> = (0..width)
            .map(|r| {
                // (the paper's PID or PD + gravity limited on some runs only mixes its shortcut with the
                // general path: no pack; PD + gravity is limited on every run instead)
                let limited = match kind {
                    0 => false,
                    2 => true,
                    _ => r % 2 == 0,
                };
                let mut c = controller(kind, &[0, 1, 2], limited, None);
                c.law = law(kind, &[r % 3, (r + 1) % 3, 2]);
                ClosedLoop::new(pendula(), c).unwrap()
            })
            .collect();
        let u0s = vec![u0(&[0, 1, 2]); width];
        let abort = AtomicBool::new(false);
        let packed = packs::run_pack_at(width, &plan, &loops, &u0s, &abort);
        let packed = packed.unwrap_or_else(|| panic!("law {kind}: no pack of {width}"));
        let batch = simulate_batch(&rk4(), &loops, &u0s, &opts, &abort, &AtomicUsize::new(0)).unwrap();
        for (r, sys) in loops.iter().enumerate() {
            let mut one = sys.clone();
            let alone = simulate(&rk4(), &mut one, (0.0, 1.0), &u0s[r], &stepping, None, &mut |_| true).unwrap();
            for run in [&packed[r], &batch[r]] {
                assert_eq!(run.status, Status::Finished, "law {kind} run {r}: {}", run.message);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&run.u_end), bits(&alone.u_end), "law {kind} run {r}");
                assert_eq!((run.nsteps, run.nfev), (alone.nsteps, alone.nfev), "law {kind} run {r}");
            }
        }
    }
}

/// A mismatched model with as many joints but other masses: the planar
/// chain shares its loaded trig, the pendula keep their own workspace.
#[test]
fn a_model_shares_the_plants_loaded_work_only_where_it_can() {
    let chain = PlanarChain::new(vec![1.0, 2.0], vec![1.0, 1.0]).unwrap();
    let other = PlanarChain::new(vec![3.0, 2.0], vec![1.0, 0.5]).unwrap();
    assert!(chain.shares_loaded(&other));
    assert!(!pendula().shares_loaded(&Pendula { masses: vec![1.0; 3], ..pendula() }));
    let origins = ArmModel::frame_origins(&chain, &[0.0, HALF_PI]).unwrap();
    assert_eq!(origins.len(), 3);
    assert!((origins[2][0] - 1.0).abs() < 1e-15 && (origins[2][1] - 1.0).abs() < 1e-15);
}

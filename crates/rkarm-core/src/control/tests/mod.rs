//! Closed-loop tests against independent facts: tau = M tau_hat, the fast
//! path of the paper's PID against the general one, computed torque's exact
//! error dynamics, torque limits, sampling, divergence.

use super::*;

mod any_arm;
use crate::integrate::driver::Status;
use crate::integrate::steppers::Scheme;
use crate::methods::registry::find;
use crate::methods::tableau::Tableau;
use crate::models::{ChainWorkspace, PlanarChain};

fn rk4() -> Scheme {
    Scheme::Tableau(Tableau::from_spec(find("RK4").unwrap()))
}

fn three_link() -> PlanarChain {
    PlanarChain::new(vec![1.0, 1.0, 1.0], vec![2.0, 1.0, 1.0]).unwrap()
}

fn paper_pid(target: Vec<f64>) -> Controller {
    let law = Law::PaperPid { kp: vec![30.0; 3], kd: vec![15.0, 10.0, 10.0], ki: vec![20.0; 3] };
    Controller::new(law, Reference::SetPoint(target))
}

fn run(ctrl: Controller, u0: &[f64], t1: f64, h: f64) -> Trajectory {
    let mut sys = ClosedLoop::new(three_link(), ctrl).unwrap();
    simulate(&rk4(), &mut sys, (0.0, t1), u0, &Stepping::Fixed { h }, None, &mut |_| true).unwrap()
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

fn u0() -> Vec<f64> {
    vec![0.0, 0.0, 0.0, -HALF_PI, -HALF_PI, -HALF_PI, 0.0, 0.0, 0.0]
}

#[test]
fn applied_torque_is_m_times_tau_hat() {
    let traj = run(paper_pid(vec![HALF_PI, 0.0, 0.0]), &u0(), 2.0, 0.01);
    let chain = three_link();
    let mut ws = ChainWorkspace::new(3);
    let mut m = vec![0.0; 9];
    for k in (0..traj.t.len()).step_by(17) {
        let theta = &traj.u[9 * k + 3..9 * k + 6];
        chain.mass_matrix(theta, &mut m, &mut ws).unwrap();
        for i in 0..3 {
            let mt: f64 = (0..3).map(|j| m[3 * i + j] * traj.tau_hat[3 * k + j]).sum();
            assert!((mt - traj.tau[3 * k + i]).abs() < 1e-10 * (1.0 + mt.abs()));
        }
    }
}

#[test]
fn paper_pid_fast_path_equals_the_general_path() {
    let fast = run(paper_pid(vec![HALF_PI, 0.0, 0.0]), &u0(), 3.0, 0.01);
    let mut general = paper_pid(vec![HALF_PI, 0.0, 0.0]);
    general.torque_limit = Some(vec![f64::INFINITY; 3]); // forces tau = M tau_hat, then forward dynamics
    let slow = run(general, &u0(), 3.0, 0.01);
    let diff = fast.u.iter().zip(&slow.u).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-10, "{diff}");
}

#[test]
fn computed_torque_tracks_a_quintic_on_the_nominal_model() {
    let from = vec![-HALF_PI, -HALF_PI, -HALF_PI];
    let to = vec![0.3, 0.2, -0.1];
    let reference = Reference::Quintic { from: from.clone(), to, t0: 0.0, duration: 2.0 };
    let law = Law::ComputedTorque { kp: vec![100.0; 3], kd: vec![20.0; 3], ki: vec![0.0; 3] };
    let mut u = vec![0.0; 9];
    u[3..6].copy_from_slice(&from);
    let traj = run(Controller::new(law, reference.clone()), &u, 3.0, 0.001);
    // starting on the path, e'' + Kd e' + Kp e = 0 keeps e = 0: the error is round-off and truncation
    let (mut q, mut dq, mut ddq) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
    let mut worst: f64 = 0.0;
    for (k, &t) in traj.t.iter().enumerate() {
        reference.eval(t, &mut q, &mut dq, &mut ddq);
        for (i, qi) in q.iter().enumerate() {
            worst = worst.max((traj.u[9 * k + 3 + i] - qi).abs());
        }
    }
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn torque_limits_hold_and_bind() {
    let mut ctrl = paper_pid(vec![HALF_PI, 0.0, 0.0]);
    ctrl.torque_limit = Some(vec![40.0, 25.0, 10.0]);
    let traj = run(ctrl, &u0(), 5.0, 0.01);
    let lim = [40.0, 25.0, 10.0];
    let mut touched = [false; 3];
    for k in 0..traj.t.len() {
        for i in 0..3 {
            let tau = traj.tau[3 * k + i].abs();
            assert!(tau <= lim[i]);
            touched[i] |= tau == lim[i];
        }
    }
    assert!(touched.iter().any(|&b| b), "the limits never bound: the test would prove nothing");
}

#[test]
fn sampled_control_holds_the_torque_and_approaches_continuous() {
    let cont = run(paper_pid(vec![HALF_PI, 0.0, 0.0]), &u0(), 2.0, 0.001);
    let end = |tr: &Trajectory| tr.u[tr.u.len() - 9..].to_vec();
    let mut errs = vec![];
    for period in [0.02, 0.01, 0.005] {
        let mut ctrl = paper_pid(vec![HALF_PI, 0.0, 0.0]);
        ctrl.period = Some(period);
        let tr = run(ctrl, &u0(), 2.0, 0.001);
        assert_eq!(tr.samples, (2.0 / period).round() as u64);
        // within one period the applied torque is constant
        let steps = (period / 0.001).round() as usize;
        for i in 0..3 {
            assert_eq!(tr.tau[3 + i], tr.tau[3 * (steps - 1) + i]);
        }
        let e = end(&tr).iter().zip(end(&cont)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        errs.push(e);
    }
    // zero-order hold is first order in the period
    assert!(errs[0] > 1.6 * errs[1] && errs[1] > 1.6 * errs[2], "{errs:?}");
    assert!(errs[2] > 1e-6, "sampling made no difference: {errs:?}");
}

#[test]
fn a_destabilising_controller_stops_with_a_message_and_keeps_the_run() {
    let law = Law::Pid { kp: vec![-20.0; 3], kd: vec![-5.0; 3], ki: vec![0.0; 3] };
    let traj = run(Controller::new(law, Reference::SetPoint(vec![0.0; 3])), &u0(), 30.0, 0.01);
    assert_eq!(traj.status, Some(Status::Failed));
    assert!(traj.message.contains("diverged"), "{}", traj.message);
    assert!(traj.t.len() > 10 && *traj.t.last().unwrap() < 30.0, "{} {:?}", traj.t.len(), traj.t.last());
    assert!(traj.u.iter().all(|x| x.is_finite()));
}

/// The registry and the enum describe the same laws: each entry builds its variant from its gains by
/// name, in its order, and every gain is checked by its rule.
#[test]
fn every_registered_law_builds_from_its_gains_and_checks_them() {
    use super::law::{GainRule, LawSpec, LAWS};
    assert_eq!(LAWS.iter().map(|l| l.name).collect::<std::collections::HashSet<_>>().len(), LAWS.len());
    for spec in &LAWS {
        let given = spec.gains.iter().enumerate().map(|(j, g)| (g.name.to_string(), vec![j as f64 + 1.0; 3]));
        let law = Law::from_gains(spec.name, given, 3).unwrap();
        assert_eq!(law.spec(), spec);
        assert_eq!(LawSpec::find(spec.name).unwrap(), spec);
        for (j, g) in law.gains().iter().enumerate() {
            assert_eq!(*g, &[j as f64 + 1.0; 3][..], "{} gain {j}", spec.name);
        }
        Controller::<PlanarChain>::new(law.clone(), Reference::SetPoint(vec![0.0; 3])).validate(3).unwrap();
        for (j, g) in spec.gains.iter().enumerate() {
            // left out: zeros or an error naming it
            let others = spec.gains.iter().filter(|o| o.name != g.name).map(|o| (o.name.to_string(), vec![1.0; 3]));
            match Law::from_gains(spec.name, others, 3) {
                Ok(l) => assert!(g.zero_if_absent && l.gains()[j] == [0.0; 3], "{} {}", spec.name, g.name),
                Err(e) => {
                    assert!(!g.zero_if_absent);
                    assert!(e.to_string().starts_with(&format!("controller.{}: missing", g.name)), "{e}");
                }
            }
            // a value its rule refuses
            let bad = if g.rule == GainRule::NonNegative { -1.0 } else { f64::NAN };
            let mut l = law.clone();
            l.set_gain(g.name, vec![1.0, bad, 1.0]).unwrap();
            let e = Controller::<PlanarChain>::new(l, Reference::SetPoint(vec![0.0; 3]))
                .validate(3)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("controller.{}: entry 1 is", g.name)), "{e}");
        }
        let e = Law::from_gains(spec.name, [("kq".to_string(), vec![1.0; 3])], 3).unwrap_err().to_string();
        assert_eq!(e, format!("controller.kq: the law '{}' takes only {}", spec.name, spec.gain_names()));
    }
    let e = Law::from_gains("fuzzy", [], 3).unwrap_err().to_string();
    assert!(e.starts_with("controller.law: 'fuzzy' is not one of 'paper-pid', 'pid'"), "{e}");
}

#[test]
fn bad_controllers_are_rejected_with_the_key() {
    let mut c = paper_pid(vec![0.0; 3]);
    c.law = Law::Pid { kp: vec![1.0; 2], kd: vec![1.0; 3], ki: vec![1.0; 3] };
    let e = ClosedLoop::new(three_link(), c).unwrap_err().to_string();
    assert!(e.contains("controller.kp") && e.contains("expected 3"), "{e}");
    let mut c = paper_pid(vec![0.0; 3]);
    c.period = Some(0.0);
    assert!(ClosedLoop::new(three_link(), c).unwrap_err().to_string().contains("controller.period"));
    let mut c = paper_pid(vec![0.0; 3]);
    c.torque_limit = Some(vec![1.0, -1.0, 1.0]);
    assert!(ClosedLoop::new(three_link(), c).unwrap_err().to_string().contains("torque_limit"));
}

#[test]
fn a_batch_equals_its_runs_one_by_one() {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let gains = [20.0, 30.0, 45.0, 60.0, 80.0];
    let loops: Vec<ClosedLoop> = gains
        .iter()
        .map(|&kp| {
            let law = Law::PaperPid { kp: vec![kp; 3], kd: vec![10.0; 3], ki: vec![20.0; 3] };
            ClosedLoop::new(three_link(), Controller::new(law, Reference::SetPoint(vec![HALF_PI, 0.0, 0.0]))).unwrap()
        })
        .collect();
    let u0s = vec![u0(); loops.len()];
    let stepping = Stepping::Fixed { h: 0.01 };
    let ts = [0.5, 1.0, 2.0];
    let opts = BatchOptions { span: (0.0, 2.0), stepping: &stepping, t_eval: Some(&ts), threads: 2 };
    let (abort, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    let runs = simulate_batch(&rk4(), &loops, &u0s, &opts, &abort, &done).unwrap();
    assert_eq!(done.into_inner(), loops.len());
    for (sys, run) in loops.iter().zip(&runs) {
        let mut one = sys.clone();
        let every = simulate(&rk4(), &mut one, (0.0, 2.0), &u0(), &stepping, None, &mut |_| true).unwrap();
        let sampled = simulate(&rk4(), &mut one, (0.0, 2.0), &u0(), &stepping, Some(&ts), &mut |_| true).unwrap();
        assert_eq!(run.u_end, every.u_end);
        // bit for bit, NaN included (a settling time that is not reached)
        let bits = |m: &[metrics::JointMetrics]| -> Vec<u64> {
            m.iter()
                .flat_map(|j| [j.rise_time, j.settling_time, j.overshoot_percent, j.iae].map(f64::to_bits))
                .collect()
        };
        assert_eq!(bits(&run.metrics), bits(&batch::metrics_of(&every, &[HALF_PI, 0.0, 0.0])));
        let (t, u, tau) = run.records.as_ref().unwrap();
        assert_eq!((t, u, tau), (&sampled.t, &sampled.u, &sampled.tau));
    }
    // an abort before the start reports every run as interrupted
    let stop = AtomicBool::new(true);
    let runs = simulate_batch(&rk4(), &loops, &u0s, &opts, &stop, &AtomicUsize::new(0)).unwrap();
    assert!(runs.iter().all(|r| r.status == Status::Interrupted));
}

/// Every law kind, limits on some runs only, per-run quintic paths, an FSAL
/// tableau, records on the grid, on a three-link arm and on a two-link one (a
/// kernel of its own, with the closed-form dynamics): a pack (runs in SIMD
/// lanes) gives each run's one-by-one result bit for bit. The reference is
/// the single-run path.
#[test]
fn packs_equal_their_runs_one_by_one_for_every_law() {
    let width = packs::lane_width::<PlanarChain>();
    if width == 0 {
        eprintln!("no SIMD pack kernel on this processor: packs are not used, nothing to compare");
        return;
    }
    // one short of a full pack: the pack is padded, the padding dropped
    let runs = width - 1;
    for links in [3, 2] {
        packs_equal_their_runs(links, runs);
    }
}

fn packs_equal_their_runs(links: usize, runs: usize) {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let first = |v: Vec<f64>| v[..links].to_vec();
    let arm = PlanarChain::new(vec![1.0; links], first(vec![2.0, 1.0, 1.0])).unwrap();
    let start = first(u0());
    let u0 = || [vec![0.0; links], start.clone(), vec![0.0; links]].concat();
    let gain = |r: usize, base: f64| first(vec![base * (1.0 + 0.15 * r as f64), base, base * 0.5]);
    let law = |kind: usize, r: usize| match kind {
        0 => Law::PaperPid { kp: gain(r, 30.0), kd: gain(r, 10.0), ki: gain(r, 5.0) },
        1 => Law::Pid { kp: gain(r, 60.0), kd: gain(r, 20.0), ki: gain(r, 1.0) },
        2 => Law::PdGravity { kp: gain(r, 60.0), kd: gain(r, 20.0) },
        3 => Law::ComputedTorque { kp: gain(r, 100.0), kd: gain(r, 20.0), ki: gain(r, 0.0) },
        _ => Law::SlidingMode { lambda: gain(r, 5.0), k: gain(r, 4.0), phi: first(vec![0.1, 0.0, 0.05]) },
    };
    let dopri = Scheme::Tableau(Tableau::from_spec(find("DOPRI5").unwrap()));
    for kind in 0..5 {
        for (scheme, limited) in [(rk4(), false), (rk4(), true), (dopri.clone(), kind == 3)] {
            let loops: Vec<ClosedLoop> = (0..runs)
                .map(|r| {
                    let to = first(vec![HALF_PI - 0.1 * r as f64, 0.2, 0.0]);
                    let reference = Reference::Quintic { from: vec![-HALF_PI; links], to, t0: 0.0, duration: 1.0 };
                    let mut c = Controller::new(law(kind, r), reference);
                    if limited && r % 2 == 0 {
                        c.torque_limit = Some(first(vec![40.0, 15.0, 5.0]));
                    }
                    ClosedLoop::new(arm.clone(), c).unwrap()
                })
                .collect();
            let u0s = vec![u0(); runs];
            let stepping = Stepping::Fixed { h: 0.01 };
            let ts = [0.0, 0.5, 0.5, 1.5];
            let opts = BatchOptions { span: (0.0, 1.5), stepping: &stepping, t_eval: Some(&ts), threads: 1 };
            let abort = AtomicBool::new(false);
            let plan = packs::PackPlan::new(&scheme, &opts).expect("a fixed-step tableau packs");
            let mut results = vec![simulate_batch(&scheme, &loops, &u0s, &opts, &abort, &AtomicUsize::new(0)).unwrap()];
            // every pack width this processor has (AVX-512's and AVX2's kernels on an AVX-512 machine)
            for w in packs::supported_widths::<PlanarChain>() {
                let runs = runs.min(w);
                let packed = packs::run_pack_at(w, &plan, &loops[..runs], &u0s[..runs], &abort);
                if !((kind == 0 || kind == 2) && limited) {
                    // (the paper's PID or PD + gravity with limits on some runs only mixes its shortcut with
                    // the general path)
                    let what = format!("{links} links, law {kind}, limited {limited}: no pack of {w}");
                    results.push(packed.unwrap_or_else(|| panic!("{what}")));
                }
            }
            for (r, (sys, run)) in results.iter().flat_map(|b| loops.iter().zip(b)).enumerate() {
                let mut one = sys.clone();
                let every = simulate(&scheme, &mut one, (0.0, 1.5), &u0(), &stepping, None, &mut |_| true).unwrap();
                let what = format!("{links} links, law {kind}, limited {limited}, run {r}");
                assert_eq!(run.status, Status::Finished, "{what}: {}", run.message);
                assert_eq!(
                    run.u_end.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    every.u_end.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "{what}"
                );
                assert_eq!((run.nsteps, run.nfev), (every.nsteps, every.nfev), "{what}");
                let target = sys.controller().reference.final_value();
                assert_eq!(format!("{:?}", run.metrics), format!("{:?}", batch::metrics_of(&every, target)), "{what}");
                let (t, u, tau) = run.records.as_ref().unwrap();
                let picked: Vec<usize> = [0, 50, 50, 150].into();
                assert_eq!(t, &picked.iter().map(|&k| every.t[k]).collect::<Vec<_>>(), "{what}");
                let rows = |v: &[f64], w: usize| {
                    picked.iter().flat_map(|&k| v[w * k..w * (k + 1)].to_vec()).collect::<Vec<_>>()
                };
                assert_eq!(u, &rows(&every.u, 3 * links), "{what}");
                assert_eq!(tau, &rows(&every.tau, links), "{what}");
            }
        }
    }
}

/// A run of a pack that diverges makes the pack give up: every run of it is
/// then the one-by-one run (the diverging one with its status and message).
#[test]
fn a_pack_with_a_diverging_run_falls_back_to_one_by_one() {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let runs = packs::lane_width::<PlanarChain>();
    if runs == 0 {
        eprintln!("no SIMD pack kernel on this processor: packs are not used, nothing to compare");
        return;
    }
    let loops: Vec<ClosedLoop> = (0..runs)
        .map(|r| {
            let k = if r == 1 { -20.0 } else { 20.0 + r as f64 };
            let law = Law::Pid { kp: vec![k; 3], kd: vec![k / 4.0; 3], ki: vec![0.0; 3] };
            ClosedLoop::new(three_link(), Controller::new(law, Reference::SetPoint(vec![0.0; 3]))).unwrap()
        })
        .collect();
    let u0s = vec![u0(); runs];
    let stepping = Stepping::Fixed { h: 0.01 };
    let opts = BatchOptions { span: (0.0, 30.0), stepping: &stepping, t_eval: None, threads: 1 };
    let abort = AtomicBool::new(false);
    let scheme = rk4();
    let plan = packs::PackPlan::new(&scheme, &opts).unwrap();
    assert!(packs::run_pack(&plan, &loops, &u0s, &abort).is_none());
    let batch = simulate_batch(&rk4(), &loops, &u0s, &opts, &abort, &AtomicUsize::new(0)).unwrap();
    assert_eq!(batch[1].status, Status::Failed);
    assert!(batch[1].message.contains("diverged"), "{}", batch[1].message);
    for (sys, run) in loops.iter().zip(&batch) {
        let mut one = sys.clone();
        let every = simulate(&rk4(), &mut one, (0.0, 30.0), &u0(), &stepping, None, &mut |_| true).unwrap();
        assert_eq!((&run.u_end, run.t_stop, &run.message), (&every.u_end, every.t_stop, &every.message));
    }
}

/// The portable code (a processor without FMA: software mul_add, no AVX2
/// twins) gives the same bits as the twins compiled for AVX2 and FMA.
#[test]
fn the_portable_path_gives_the_bits_of_the_fma_twins() {
    let run_on = |portable: bool| {
        crate::models::lanes::PORTABLE_ONLY.with(|p| p.set(portable));
        let law = Law::ComputedTorque { kp: vec![80.0; 3], kd: vec![20.0; 3], ki: vec![1.0; 3] };
        let mut c = Controller::new(law, Reference::SetPoint(vec![HALF_PI, 0.2, 0.0]));
        c.torque_limit = Some(vec![60.0, 30.0, 10.0]);
        let tr = run(c, &u0(), 1.0, 0.01);
        crate::models::lanes::PORTABLE_ONLY.with(|p| p.set(false));
        tr
    };
    let (portable, twins) = (run_on(true), run_on(false));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&portable.u), bits(&twins.u));
    assert_eq!(bits(&portable.tau), bits(&twins.tau));
    assert_eq!(bits(&portable.ddtheta), bits(&twins.ddtheta));
}

/// The batch checks t_eval once for every path: unsorted times are an error,
/// as for a single run (a pack would otherwise keep only the sorted prefix).
#[test]
fn a_batch_rejects_unsorted_output_times() {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let loops = vec![ClosedLoop::new(three_link(), paper_pid(vec![HALF_PI, 0.0, 0.0])).unwrap(); 3];
    let stepping = Stepping::Fixed { h: 0.01 };
    let ts = [1.0, 0.5];
    let opts = BatchOptions { span: (0.0, 2.0), stepping: &stepping, t_eval: Some(&ts), threads: 1 };
    let err = simulate_batch(&rk4(), &loops, &vec![u0(); 3], &opts, &AtomicBool::new(false), &AtomicUsize::new(0))
        .unwrap_err()
        .to_string();
    assert!(err.contains("sorted"), "{err}");
    let mut one = loops[0].clone();
    let single = simulate(&rk4(), &mut one, (0.0, 2.0), &u0(), &stepping, Some(&ts), &mut |_| true).unwrap_err();
    assert_eq!(single.to_string(), err);
}

/// tau = Ki x + Kp e + Kd e' with p = [kp, kd, ki] for every joint, written as
/// the built-in PID's arithmetic (the same fused multiply-adds), behind the C signature.
unsafe extern "C" fn compiled_pid(_t: f64, s: *const f64, tau: *mut f64, p: *const f64) {
    let n = 3;
    let (s, tau, p) = unsafe {
        (std::slice::from_raw_parts(s, 6 * n), std::slice::from_raw_parts_mut(tau, n), std::slice::from_raw_parts(p, 3))
    };
    let (theta, dtheta, qd, dqd, x) = (&s[..n], &s[n..2 * n], &s[2 * n..3 * n], &s[3 * n..4 * n], &s[5 * n..]);
    for i in 0..n {
        tau[i] = p[2].mul_add(x[i], p[0].mul_add(qd[i] - theta[i], p[1] * (dqd[i] - dtheta[i])));
    }
}

/// A law that writes NaN once t passes 0.5.
unsafe extern "C" fn compiled_nan_late(t: f64, _s: *const f64, tau: *mut f64, _p: *const f64) {
    for i in 0..3 {
        unsafe { *tau.add(i) = if t > 0.5 { f64::NAN } else { 0.0 } };
    }
}

fn compiled(kp: f64, kd: f64, ki: f64) -> Law {
    Law::Compiled(unsafe { CompiledLaw::new(compiled_pid, vec![kp, kd, ki]) }.unwrap())
}

#[test]
fn a_compiled_law_runs_as_the_builtin_law_it_writes_bit_for_bit() {
    let target = Reference::SetPoint(vec![HALF_PI, 0.0, 0.0]);
    let builtin = Law::Pid { kp: vec![60.0; 3], kd: vec![20.0; 3], ki: vec![5.0; 3] };
    let ours = run(Controller::new(compiled(60.0, 20.0, 5.0), target.clone()), &u0(), 2.0, 0.01);
    let theirs = run(Controller::new(builtin, target.clone()), &u0(), 2.0, 0.01);
    assert_eq!((&ours.u, &ours.tau), (&theirs.u, &theirs.tau));
    // a batch of compiled laws with their own parameters, packed or not, equals the runs alone
    let loops: Vec<ClosedLoop> = (0..13)
        .map(|r| {
            let law = compiled(30.0 + 5.0 * r as f64, 15.0, 2.0);
            ClosedLoop::new(three_link(), Controller::new(law, target.clone())).unwrap()
        })
        .collect();
    assert_batch_is_its_runs_alone(&loops);
}

/// A batch of `loops` (from u0 over 1 s; 13 runs make a full pack and a remainder) gives
/// each run's final state bit for bit as the run alone, and the runs differ.
fn assert_batch_is_its_runs_alone(loops: &[ClosedLoop]) {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let stepping = Stepping::Fixed { h: 0.01 };
    let opts = BatchOptions { span: (0.0, 1.0), stepping: &stepping, t_eval: None, threads: 2 };
    let u0s = vec![u0(); loops.len()];
    let runs = simulate_batch(&rk4(), loops, &u0s, &opts, &AtomicBool::new(false), &AtomicUsize::new(0)).unwrap();
    for (sys, batch) in loops.iter().zip(&runs) {
        let alone = simulate(&rk4(), &mut sys.clone(), (0.0, 1.0), &u0(), &stepping, None, &mut |_| true).unwrap();
        assert_eq!(batch.u_end, alone.u_end);
    }
    assert_ne!(runs[0].u_end, runs[loops.len() - 1].u_end);
}

#[test]
fn a_compiled_law_writing_nan_stops_the_run_with_a_message_and_keeps_it() {
    let law = Law::Compiled(unsafe { CompiledLaw::new(compiled_nan_late, vec![]) }.unwrap());
    let traj = run(Controller::new(law, Reference::SetPoint(vec![0.0; 3])), &u0(), 2.0, 0.01);
    assert_eq!(traj.status, Some(Status::Failed));
    assert!(traj.message.contains("compiled law wrote NaN into tau[0]"), "{}", traj.message);
    assert!(traj.t.last().is_some_and(|&t| (0.49..=0.5 + 1e-12).contains(&t)), "{:?}", traj.t.last());
}

/// tau_ext = -(k theta + b theta') with p = [k, b] for every joint: a spring and a damper on each
/// joint, written as the built-in PID's arithmetic toward 0 (so the two agree bit for bit).
unsafe extern "C" fn spring_damper(_t: f64, s: *const f64, tau: *mut f64, p: *const f64) {
    let n = 3;
    let (s, tau, p) = unsafe {
        (std::slice::from_raw_parts(s, 2 * n), std::slice::from_raw_parts_mut(tau, n), std::slice::from_raw_parts(p, 2))
    };
    for i in 0..n {
        tau[i] = p[0].mul_add(-s[i], p[1] * -s[n + i]);
    }
}

/// An external torque that writes NaN into joint 2 once t passes 0.5.
unsafe extern "C" fn external_nan_late(t: f64, _s: *const f64, tau: *mut f64, _p: *const f64) {
    for i in 0..3 {
        unsafe { *tau.add(i) = if t > 0.5 && i == 1 { f64::NAN } else { 0.0 } };
    }
}

fn spring(k: f64, b: f64) -> ExternalTorque {
    unsafe { ExternalTorque::new(spring_damper, vec![k, b]) }.unwrap()
}

fn zero_pid() -> Law {
    Law::Pid { kp: vec![0.0; 3], kd: vec![0.0; 3], ki: vec![0.0; 3] }
}

fn run_loop(sys: &ClosedLoop, t1: f64) -> Trajectory {
    simulate(&rk4(), &mut sys.clone(), (0.0, t1), &u0(), &Stepping::Fixed { h: 0.01 }, None, &mut |_| true).unwrap()
}

/// The independent fact: a spring-damper on the plant is the PD law toward 0 that commands the
/// same torque, so an external spring under a zero law moves the arm as that law does, bit for
/// bit; the recorded (applied) torque is the controller's alone, zero.
#[test]
fn an_external_torque_acts_as_the_law_that_commands_it() {
    let target = Reference::SetPoint(vec![0.0; 3]);
    let pd = Law::Pid { kp: vec![40.0; 3], kd: vec![6.0; 3], ki: vec![0.0; 3] };
    let by_law = run_loop(&ClosedLoop::new(three_link(), Controller::new(pd, target.clone())).unwrap(), 2.0);
    let plain = ClosedLoop::new(three_link(), Controller::new(zero_pid(), target.clone())).unwrap();
    let by_plant = run_loop(&plain.clone().with_external_torque(spring(40.0, 6.0)), 2.0);
    assert_eq!((&by_plant.u, &by_plant.ddtheta), (&by_law.u, &by_law.ddtheta));
    assert!(by_plant.tau.iter().all(|&t| t == 0.0));
    assert!(by_law.tau.iter().any(|&t| t.abs() > 1.0));
    // without it the arm falls freely: the term did act
    assert_ne!(run_loop(&plain, 2.0).u_end, by_plant.u_end);
    // a sampled controller holds its torque while the external one acts at every stage
    let mut sampled = Controller::new(zero_pid(), target);
    sampled.period = Some(0.05);
    let held = run_loop(&ClosedLoop::new(three_link(), sampled).unwrap().with_external_torque(spring(40.0, 6.0)), 2.0);
    let last = &by_law.u_end;
    let diff = held.u_end.iter().zip(last).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-12, "{diff}");
}

/// The paper's PID skips the mass matrix only without an external torque: with one that writes
/// zero it follows its general path, and agrees with the fast path to rounding.
#[test]
fn the_paper_pid_under_a_zero_external_torque_takes_the_general_path() {
    let fast = ClosedLoop::new(three_link(), paper_pid(vec![HALF_PI, 0.0, 0.0])).unwrap();
    let general = fast.clone().with_external_torque(spring(0.0, 0.0));
    assert_eq!(general.shortcut(), super::closed_loop::Shortcut::None);
    let (a, b) = (run_loop(&fast, 3.0), run_loop(&general, 3.0));
    let diff = a.u.iter().zip(&b.u).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-9, "{diff}");
    let stiff = run_loop(&fast.with_external_torque(spring(50.0, 0.0)), 3.0);
    assert!((stiff.u_end[3] - a.u_end[3]).abs() > 1e-3);
}

/// Runs with their own external parameters share SIMD packs and equal the runs alone, bit for bit;
/// a batch's other law keeps the external torque.
#[test]
fn a_batch_under_external_torques_equals_its_runs_alone() {
    let target = Reference::SetPoint(vec![HALF_PI, 0.0, 0.0]);
    let loops: Vec<ClosedLoop> = (0..13)
        .map(|r| {
            let c = Controller::new(compiled(60.0, 20.0, 5.0), target.clone());
            ClosedLoop::new(three_link(), c).unwrap().with_external_torque(spring(5.0 * r as f64, 1.0))
        })
        .collect();
    assert_batch_is_its_runs_alone(&loops);
    let other = loops[12].with_law(zero_pid()).unwrap();
    assert_eq!(other.external(), loops[12].external());
}

#[test]
fn an_external_torque_writing_nan_stops_the_run_with_a_message_and_keeps_it() {
    let plain = ClosedLoop::new(three_link(), Controller::new(zero_pid(), Reference::SetPoint(vec![0.0; 3]))).unwrap();
    let nan = unsafe { ExternalTorque::new(external_nan_late, vec![]) }.unwrap();
    let traj = run_loop(&plain.with_external_torque(nan), 2.0);
    assert_eq!(traj.status, Some(Status::Failed));
    assert!(traj.message.contains("external torque wrote NaN into tau_ext[1]"), "{}", traj.message);
    assert!(traj.t.last().is_some_and(|&t| (0.49..=0.5 + 1e-12).contains(&t)), "{:?}", traj.t.last());
    assert!(unsafe { ExternalTorque::new(external_nan_late, vec![f64::NAN]) }.is_err());
}

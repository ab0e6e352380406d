//! Packs of runs integrated side by side, one run per SIMD lane.
//!
//! A batch of gain sets or initial states is many runs of one arm under one
//! kind of law with one fixed-step method. Such runs share every branch, so
//! N of them step together: each number of a run becomes a [`Lanes<N>`]
//! and the closed loop's arithmetic (`LoopCore`, the same code the single
//! run uses) works on N runs per instruction. Each lane computes exactly what
//! its run computes alone (the same IEEE operations in the same order, the
//! same vectorised sin/cos), so a batch equals its runs one by one, bit for
//! bit; the tests check it. A pack is stepped as a single run is, by
//! [`FixedRun`] and [`TableauStepper`]: it is an [`OdeSystem`] of N x 3n
//! values laid out as lanes (`PackSystem`).
//!
//! A pack is used when every run of it is continuous (no sampling), on the
//! same plant and controller model (and external torque function, if any;
//! each lane keeps its run's parameters), under the same law kind with the same
//! limits' presence and divergence threshold, stepped by an explicit tableau
//! at a fixed h, with records (if any) on the step grid. Anything a pack
//! cannot reproduce exactly is left to the one-by-one path: a run that
//! diverges or becomes non-finite makes its pack give up, and the pack's runs
//! are then run one by one (so their status, message and partial records are
//! the single run's).
//!
//! The lane width is chosen at run time: 8 with AVX-512, 4 with AVX2 (both
//! with FMA, which the sin/cos uses), none otherwise.

use super::batch::{BatchOptions, BatchRun};
use super::closed_loop::{ClosedLoop, LoopCore, Shortcut};
use super::external::ExternalTorque;
use super::law::Law;
use super::metrics::MetricsAccumulator;
use super::reference::Reference;
use super::simulate::{Stepping, RUN_FINISHED};
use crate::error::{CoreError, Result};
use crate::integrate::driver::{
    interrupted_message, validate, Ended, FixedGrid, FixedRun, Output, Status, StepWatch, SAME_POINT,
};
use crate::integrate::steppers::{Scheme, Stepper, TableauStepper};
use crate::integrate::system::OdeSystem;
use crate::methods::tableau::Tableau;
use crate::models::lanes::{as_lanes, as_lanes_mut};
use crate::models::{ArmModel, Lanes, Real};
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs per pack: one SIMD vector per number (8 lanes with AVX-512, 4 with
/// AVX2) times the model's [`ArmModel::PACK_VECTORS`]. Several vectors per
/// number let independent instructions hide each other's latency (the
/// dynamics are chains of dependent operations) while a pack's workspace
/// stays in registers and the first-level cache; the planar chain's is
/// small and takes three, the tree's spatial inertias take one. Chosen by
/// timing the candidate widths with `cargo run --release -p rkarm-core
/// --example batch_timing` (the chain) and `--example tree_timing -- --packed`
/// (the tree); docs/sweeps.md gives the batch's figures.
pub(crate) const AVX512_LANES: usize = 8;
pub(crate) const AVX2_LANES: usize = 4;
/// The pack widths of the two [`ArmModel::PACK_VECTORS`] the kernels are compiled for.
pub(crate) const AVX512_PACK: usize = 3 * AVX512_LANES;
pub(crate) const AVX2_PACK: usize = 3 * AVX2_LANES;

/// How many runs of model `M` this processor steps together (0: packs are not used).
pub(crate) fn lane_width<M: ArmModel>() -> usize {
    supported_widths::<M>().next().unwrap_or(0)
}

/// The pack widths this processor runs for model `M`, widest first.
pub(crate) fn supported_widths<M: ArmModel>() -> impl Iterator<Item = usize> {
    const { assert!(M::PACK_VECTORS == 1 || M::PACK_VECTORS == 3, "the pack kernels take 1 or 3 vectors per number") };
    [AVX512_LANES * M::PACK_VECTORS, AVX2_LANES * M::PACK_VECTORS].into_iter().filter(|&w| supported(w))
}

/// Whether this processor runs packs of `width` (the instructions its kernel is compiled for).
pub(crate) fn supported(width: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::arch::is_x86_feature_detected!("fma");
        let avx512 = std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl");
        match width {
            AVX512_PACK | AVX512_LANES => fma && avx512,
            AVX2_PACK | AVX2_LANES => fma && std::arch::is_x86_feature_detected!("avx2"),
            _ => false,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = width;
        false
    }
}

/// What every pack of a batch shares: the tableau, the span and step, the record picks.
pub(crate) struct PackPlan<'a> {
    tab: &'a Tableau,
    span: (f64, f64),
    h: f64,
    /// Step indices whose records were asked for (t_eval on the grid), in order.
    picks: Option<Vec<u64>>,
}

impl<'a> PackPlan<'a> {
    /// The plan for a batch, if its stepping allows packs: an explicit
    /// tableau at a fixed h over a valid span, t_eval (if any) on the grid.
    pub fn new(scheme: &'a Scheme, opts: &BatchOptions<'_>) -> Option<PackPlan<'a>> {
        let (Scheme::Tableau(tab), Stepping::Fixed { h }) = (scheme, opts.stepping) else { return None };
        let (t0, t1) = opts.span;
        if t1 <= t0 || validate(t0, t1, *h, &[], &Output::EveryStep).is_err() {
            return None;
        }
        let grid = FixedGrid::new(t0, t1, *h);
        let picks = match opts.t_eval {
            None => None,
            Some(ts) => Some(grid_picks(ts, &grid, *h)?),
        };
        Some(PackPlan { tab, span: opts.span, h: *h, picks })
    }
}

/// The step index of each requested time, if every one is a point of the
/// grid (to [`SAME_POINT`] steps): the records at those times are then among
/// the every-step records, and are picked instead of re-run. Shared by the
/// packs and the one-by-one path of a batch.
pub(crate) fn grid_picks(ts: &[f64], grid: &FixedGrid, h: f64) -> Option<Vec<u64>> {
    let t0 = grid.at(0);
    ts.iter()
        .map(|&te| {
            let k = ((te - t0) / h).round();
            let ok = k >= 0.0 && k as u64 <= grid.steps && (grid.at(k as u64) - te).abs() <= SAME_POINT * h;
            ok.then_some(k as u64)
        })
        .collect()
}

/// Run `loops` (one pack: at most [`lane_width`] runs; a shorter one is
/// padded with copies of its last run, whose results are dropped) from
/// `u0`. None when the runs cannot share a pack or one of them left the path
/// a pack can follow exactly (divergence, a non-finite state): run them one
/// by one.
pub(crate) fn run_pack<M: ArmModel>(
    plan: &PackPlan<'_>,
    loops: &[ClosedLoop<M>],
    u0: &[Vec<f64>],
    abort: &AtomicBool,
) -> Option<Vec<BatchRun>> {
    run_pack_at(pack_width::<M>(loops.len()), plan, loops, u0, abort)
}

/// The narrowest pack this processor runs that holds `runs` runs (0: none):
/// a batch's last, partial pack pays for its empty lanes.
pub(crate) fn pack_width<M: ArmModel>(runs: usize) -> usize {
    supported_widths::<M>().filter(|&w| w >= runs).last().unwrap_or(0)
}

/// [`run_pack`] with packs of `width` (None unless [`supported`]); the
/// tests run every width the processor has.
pub(crate) fn run_pack_at<M: ArmModel>(
    width: usize,
    plan: &PackPlan<'_>,
    loops: &[ClosedLoop<M>],
    u0: &[Vec<f64>],
    abort: &AtomicBool,
) -> Option<Vec<BatchRun>> {
    let runs = loops.len();
    if !supported(width) || runs == 0 || runs > width || u0.len() != runs {
        return None;
    }
    let (mut loops, mut u0) = (loops.to_vec(), u0.to_vec());
    loops.resize(width, loops[runs - 1].clone());
    u0.resize(width, u0[runs - 1].clone());
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: supported(width) was checked above
        let mut done = unsafe { kernel(width, plan, &loops, &u0, abort) }?;
        done.truncate(runs);
        Some(done)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (plan, abort);
        None
    }
}

/// The kernels, one per instruction set and number of links: fixed at compile
/// time for the papers' two-link arm, so that the per-joint loops unroll and
/// lose their bounds checks, a run-time count otherwise. (Each fixed count
/// is another copy of the kernel to compile, which the release build pays
/// for: hence only the papers' arm.)
///
/// # Safety
/// The processor must run packs of `width` ([`supported`]).
#[cfg(target_arch = "x86_64")]
unsafe fn kernel<M: ArmModel>(
    width: usize,
    plan: &PackPlan<'_>,
    loops: &[ClosedLoop<M>],
    u0: &[Vec<f64>],
    abort: &AtomicBool,
) -> Option<Vec<BatchRun>> {
    let n = loops[0].n();
    // SAFETY (all): the caller checked supported(width): AVX-512F/DQ/VL and FMA, or AVX2 and FMA
    if M::PACK_VECTORS == 1 {
        // a run-time count of links only
        return match width {
            AVX512_LANES => unsafe {
                run_pack_avx512::<AVX512_LANES, _, _>(plan, loops.try_into().ok()?, u0, abort, AnyLinks(n))
            },
            _ => unsafe { run_pack_avx2::<AVX2_LANES, _, _>(plan, loops.try_into().ok()?, u0, abort, AnyLinks(n)) },
        };
    }
    match (width, n) {
        (AVX512_PACK, 2) => unsafe {
            run_pack_avx512::<AVX512_PACK, _, _>(plan, loops.try_into().ok()?, u0, abort, Links::<2>)
        },
        (AVX512_PACK, _) => unsafe {
            run_pack_avx512::<AVX512_PACK, _, _>(plan, loops.try_into().ok()?, u0, abort, AnyLinks(n))
        },
        (_, 2) => unsafe { run_pack_avx2::<AVX2_PACK, _, _>(plan, loops.try_into().ok()?, u0, abort, Links::<2>) },
        _ => unsafe { run_pack_avx2::<AVX2_PACK, _, _>(plan, loops.try_into().ok()?, u0, abort, AnyLinks(n)) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_pack_avx512<const N: usize, L: LinkCount, M: ArmModel>(
    plan: &PackPlan<'_>,
    loops: &[ClosedLoop<M>; N],
    u0: &[Vec<f64>],
    abort: &AtomicBool,
    links: L,
) -> Option<Vec<BatchRun>> {
    step_pack(plan, Pack::new(loops, links)?, u0, abort)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_pack_avx2<const N: usize, L: LinkCount, M: ArmModel>(
    plan: &PackPlan<'_>,
    loops: &[ClosedLoop<M>; N],
    u0: &[Vec<f64>],
    abort: &AtomicBool,
    links: L,
) -> Option<Vec<BatchRun>> {
    step_pack(plan, Pack::new(loops, links)?, u0, abort)
}

/// A pack's number of links: a constant ([`Links`]) or a run-time value ([`AnyLinks`]).
trait LinkCount: Copy {
    fn get(self) -> usize;
}

#[derive(Clone, Copy)]
struct Links<const L: usize>;

impl<const L: usize> LinkCount for Links<L> {
    #[inline(always)]
    fn get(self) -> usize {
        L
    }
}

#[derive(Clone, Copy)]
struct AnyLinks(usize);

impl LinkCount for AnyLinks {
    #[inline(always)]
    fn get(self) -> usize {
        self.0
    }
}

/// N closed loops as one: shared plant and model, the laws in lanes.
struct Pack<'a, const N: usize, L, M: ArmModel> {
    loops: &'a [ClosedLoop<M>; N],
    /// The number of links, every run's.
    links: L,
    core: LoopCore<Lanes<N>, M>,
    /// Every run follows the same reference (evaluated once per stage).
    shared_reference: bool,
    /// One run's reference at t (n each).
    q: [Vec<f64>; 3],
    /// The time the scratch holds the references at (stages share times).
    loaded_at: f64,
}

impl<'a, const N: usize, L: LinkCount, M: ArmModel> Pack<'a, N, L, M> {
    /// None unless the runs can share a pack (see the module docs).
    fn new(loops: &'a [ClosedLoop<M>; N], links: L) -> Option<Pack<'a, N, L, M>> {
        let first = &loops[0];
        let fits = |l: &ClosedLoop<M>| {
            l.n() == links.get()
                && l.plant() == first.plant()
                && l.model() == first.model()
                && l.max_rate() == first.max_rate()
                && l.shortcut() == first.shortcut()
                && l.controller().period.is_none()
                && !l.is_held()
                && match (l.external(), first.external()) {
                    (None, None) => true,
                    (Some(e), Some(f)) => e.same_function(f),
                    _ => false,
                }
        };
        if !loops.iter().all(fits) {
            return None;
        }
        let n = first.n();
        let law = Law::pack::<N>(&std::array::from_fn(|r| &loops[r].controller().law))?;
        let limits: [Option<&Vec<f64>>; N] = std::array::from_fn(|r| loops[r].controller().torque_limit.as_ref());
        let limit = limits.iter().any(Option::is_some).then(|| {
            // a run without a limit clamps at infinity: the same numbers
            (0..n).map(|i| Lanes(std::array::from_fn(|r| limits[r].map_or(f64::INFINITY, |l| l[i])))).collect()
        });
        let externals: Option<Vec<&ExternalTorque>> = loops.iter().map(|l| l.external()).collect();
        let external = externals.and_then(|e| ExternalTorque::pack(&e));
        let core = LoopCore::new((first.plant(), first.model()), law, limit, first.shortcut(), external);
        let reference = |r: usize| &loops[r].controller().reference;
        let shared_reference = (1..N).all(|r| reference(r) == reference(0));
        let q = std::array::from_fn(|_| vec![0.0; n]);
        Some(Pack { loops, links, core, shared_reference, q, loaded_at: f64::NAN })
    }

    #[inline(always)]
    fn n(&self) -> usize {
        self.links.get()
    }

    fn reference(&self, r: usize) -> &Reference {
        &self.loops[r].controller().reference
    }

    /// The references at t into the law's scratch, the models' position-dependent work at
    /// theta into their workspaces.
    #[inline(always)]
    fn load(&mut self, t: f64, theta: &[Lanes<N>]) {
        let n = self.n();
        let [q, dq, ddq] = &mut self.q;
        let s = &mut self.core.scratch;
        s.t = t;
        if t == self.loaded_at {
            // the scratch holds the references at t (the law does not write them)
        } else if self.shared_reference {
            self.loops[0].controller().reference.eval(t, q, dq, ddq);
            for i in 0..n {
                (s.qd[i], s.dqd[i], s.ddqd[i]) = (Lanes::splat(q[i]), Lanes::splat(dq[i]), Lanes::splat(ddq[i]));
            }
        } else {
            for r in 0..N {
                self.loops[r].controller().reference.eval(t, q, dq, ddq);
                for i in 0..n {
                    (s.qd[i].0[r], s.dqd[i].0[r], s.ddqd[i].0[r]) = (q[i], dq[i], ddq[i]);
                }
            }
        }
        self.loaded_at = t;
        let first = &self.loops[0];
        first.plant().load(theta, &mut self.core.ws);
        if let Some(ws) = &mut self.core.model_ws {
            first.model().load(theta, ws);
        }
    }

    /// The closed loop's right-hand side for every lane ([`ClosedLoop`]'s,
    /// lane by lane); false when a lane's rates cross the divergence limit.
    #[inline(always)]
    fn rhs(&mut self, t: f64, u: &[Lanes<N>], du: &mut [Lanes<N>]) -> bool {
        let n = self.n();
        let (x, rest) = u.split_at(n);
        let (theta, dtheta) = rest.split_at(n);
        let max_rate = self.loops[0].max_rate();
        if !all_within(dtheta, max_rate) {
            return false;
        }
        let (dx, drest) = du.split_at_mut(n);
        let (dtheta_out, ddtheta) = drest.split_at_mut(n);
        dtheta_out.copy_from_slice(dtheta);
        self.load(t, theta);
        let (plant, model) = (self.loops[0].plant(), self.loops[0].model());
        self.core.accelerations((plant, model), x, theta, dtheta, ddtheta);
        for i in 0..n {
            dx[i] = self.core.scratch.qd[i] - theta[i];
        }
        true
    }

    /// The applied torque at (t, u) into `self.core.tau` (what a record shows).
    #[inline(always)]
    fn command(&mut self, t: f64, u: &[Lanes<N>]) {
        let n = self.n();
        self.load(t, &u[n..2 * n]);
        let model: &M = self.loops[0].model();
        self.core.command(model, &u[..n], &u[n..2 * n], &u[2 * n..]);
    }
}

/// What a pack keeps of its runs: per joint the metrics of every lane, and the picked records.
struct PackRecords<const N: usize> {
    metrics: Vec<MetricsAccumulator<N>>,
    picks: Option<Vec<u64>>,
    next_pick: usize,
    /// Per lane: times, states (3n per time), torques (n per time).
    picked: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

impl<const N: usize> PackRecords<N> {
    fn new<L: LinkCount, M: ArmModel>(pack: &Pack<'_, N, L, M>, picks: Option<Vec<u64>>) -> PackRecords<N> {
        let targets: [&[f64]; N] = std::array::from_fn(|r| pack.reference(r).final_value());
        let metrics = (0..pack.n()).map(|i| MetricsAccumulator::new(std::array::from_fn(|r| targets[r][i]))).collect();
        PackRecords { metrics, picks, next_pick: 0, picked: vec![(vec![], vec![], vec![]); N] }
    }

    /// Record step k at t: the state u and the applied torque tau.
    #[inline(always)]
    fn push(&mut self, k: u64, t: f64, u: &[Lanes<N>], tau: &[Lanes<N>]) {
        let n = self.metrics.len();
        for (i, m) in self.metrics.iter_mut().enumerate() {
            m.push(t, u[n + i].0, tau[i].0);
        }
        let Some(picks) = &self.picks else { return };
        while picks.get(self.next_pick) == Some(&k) {
            for (r, (ts, us, taus)) in self.picked.iter_mut().enumerate() {
                ts.push(t);
                us.extend(u.iter().map(|v| v.0[r]));
                taus.extend(tau.iter().map(|v| v.0[r]));
            }
            self.next_pick += 1;
        }
    }
}

/// A pack as one system of N * 3n values, number j of run r at j N + r (so
/// that the state is [`Lanes<N>`] in memory): the fixed-step run and the
/// tableau stepper of single runs step it, and their f64 sums, value by
/// value, are each lane's sums. It records every step into the metrics.
struct PackSystem<'a, const N: usize, L, M: ArmModel> {
    pack: Pack<'a, N, L, M>,
    records: PackRecords<N>,
    /// Record the next evaluation (the first stage of step k, at the step's
    /// start) as step k: its torque is the one applied there.
    record_next: Option<u64>,
}

impl<const N: usize, L: LinkCount, M: ArmModel> PackSystem<'_, N, L, M> {
    /// Record step k at (t, y), the torque computed for it.
    #[inline(always)]
    fn record(&mut self, k: u64, t: f64, y: &[f64]) {
        let u = as_lanes::<N>(y);
        self.pack.command(t, u);
        self.records.push(k, t, u, &self.pack.core.tau);
    }
}

impl<const N: usize, L: LinkCount, M: ArmModel> OdeSystem for PackSystem<'_, N, L, M> {
    fn dim(&self) -> usize {
        N * 3 * self.pack.n()
    }

    /// An error when a lane's rates cross the divergence limit (the pack then
    /// gives up; its runs are run one by one, and say where).
    #[inline(always)]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let u = as_lanes::<N>(y);
        if !self.pack.rhs(t, u, as_lanes_mut::<N>(dydt)) {
            return Err(CoreError::invalid("pack", "a run crossed the divergence limit"));
        }
        if let Some(k) = self.record_next.take() {
            self.records.push(k, t, u, &self.pack.core.tau);
        }
        Ok(())
    }
}

/// What a pack records before each step k (no requested times: step k
/// starts on grid point k): the torque of its first-stage evaluation, or a
/// command at its start.
struct RecordAtStart {
    tau_from_first_stage: bool,
}

impl<const N: usize, L: LinkCount, M: ArmModel> StepWatch<PackSystem<'_, N, L, M>> for RecordAtStart {
    #[inline(always)]
    fn before(&mut self, sys: &mut PackSystem<'_, N, L, M>, k: u64, t: f64, y: &[f64]) {
        if self.tau_from_first_stage {
            sys.record_next = Some(k);
        } else {
            sys.record(k, t, y);
        }
    }
}

/// The fixed-step run of single runs ([`FixedRun`] with the
/// [`TableauStepper`]: the same grid, stage sums and counts) over a pack,
/// recording every step into the metrics.
#[inline(always)]
fn step_pack<const N: usize, L: LinkCount, M: ArmModel>(
    plan: &PackPlan<'_>,
    pack: Pack<'_, N, L, M>,
    u0: &[Vec<f64>],
    abort: &AtomicBool,
) -> Option<Vec<BatchRun>> {
    let tab = plan.tab;
    let dim = 3 * pack.n();
    if u0.len() != N || u0.iter().any(|u| u.len() != dim || u.iter().any(|v| !v.is_finite())) {
        return None;
    }
    let y0: Vec<f64> = (0..dim * N).map(|i| u0[i % N][i / N]).collect();
    // the torque at the start of a step comes with its first stage (unless that stage is handed on or never forms it)
    let tau_from_first_stage = !tab.fsal && pack.core.shortcut == Shortcut::None;
    let records = PackRecords::new(&pack, plan.picks.clone());
    let mut sys = PackSystem { pack, records, record_next: None };
    let mut run = FixedRun::new(TableauStepper::new(tab, N * dim), plan.span, &y0, plan.h, vec![]).ok()?;
    let mut watch = RecordAtStart { tau_from_first_stage };
    let interrupted = match run.run(&mut sys, &mut |_| !abort.load(Ordering::Relaxed), &mut watch) {
        Ended::Finished => false,
        Ended::Interrupted => true,
        Ended::Failed(_) => return None,
    };
    let (t, nsteps) = (run.t(), run.nsteps());
    sys.record(nsteps, t, run.y());
    let (status, message) = if interrupted {
        (Status::Interrupted, interrupted_message(t))
    } else {
        (Status::Finished, RUN_FINISHED.to_string())
    };
    let (y, nfev, records) = (as_lanes::<N>(run.y()), run.stepper().nfev(), &mut sys.records);
    let runs = (0..N)
        .map(|r| BatchRun {
            metrics: records.metrics.iter().map(|m| m.finish(r)).collect(),
            u_end: y.iter().map(|v| v.0[r]).collect(),
            status,
            message: message.clone(),
            t_stop: t,
            nsteps,
            nfev,
            records: records.picks.as_ref().map(|_| std::mem::take(&mut records.picked[r])),
        })
        .collect();
    Some(runs)
}

/// Whether every lane of every number has |x| <= bound (NaN is not).
#[inline(always)]
fn all_within<const N: usize>(v: &[Lanes<N>], bound: f64) -> bool {
    let mut ok = true;
    for x in v {
        for a in x.0 {
            ok &= a.abs() <= bound;
        }
    }
    ok
}

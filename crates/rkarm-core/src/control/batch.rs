//! Many closed-loop runs at once, on all cores (rayon): per run the metrics
//! (from every step), the final state and, on request only, the records at
//! given times. A pack keeps only those; a run one by one records its whole
//! trajectory while it runs (the metrics are taken from it, then it is
//! dropped), so its memory is that of one run. Runs that
//! can share a pack are stepped together in SIMD lanes ([`super::packs`]);
//! the others, and any pack that gives up, run one by one.

use super::closed_loop::ClosedLoop;
use super::metrics::{JointMetrics, MetricsAccumulator};
use super::packs::{grid_picks, lane_width, pack_width, run_pack, PackPlan};
use super::simulate::{simulate, Stepping, Trajectory};
use crate::error::{CoreError, Result};
use crate::integrate::driver::FixedGrid;
use crate::integrate::driver::Status;
use crate::integrate::steppers::Scheme;
use crate::models::ArmModel;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// One run of a batch.
#[derive(Debug, Clone)]
pub struct BatchRun {
    /// Per joint, from the records of every step.
    pub metrics: Vec<JointMetrics>,
    /// [x, theta, theta'] where the run ended (t1, or where it stopped).
    pub u_end: Vec<f64>,
    pub status: Status,
    pub message: String,
    pub t_stop: f64,
    pub nsteps: u64,
    pub nfev: u64,
    /// The records at the requested times (only when asked for): time-major
    /// [x, theta, theta'] (3n per time) and tau (n per time).
    pub records: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

/// What every run of a batch shares.
pub struct BatchOptions<'a> {
    pub span: (f64, f64),
    pub stepping: &'a Stepping,
    /// Record these times for every run (None: no trajectories kept).
    pub t_eval: Option<&'a [f64]>,
    /// Worker threads (0: rayon's default, all cores).
    pub threads: usize,
}

/// Run `loops[i]` from `u0[i]` for every i, in parallel. `abort` stops the
/// batch (runs not started are reported as interrupted; a run in progress
/// stops at its next poll); `done` counts finished runs (for progress bars).
pub fn simulate_batch<M: ArmModel>(
    scheme: &Scheme,
    loops: &[ClosedLoop<M>],
    u0: &[Vec<f64>],
    opts: &BatchOptions<'_>,
    abort: &AtomicBool,
    done: &AtomicUsize,
) -> Result<Vec<BatchRun>> {
    if loops.len() != u0.len() {
        return Err(CoreError::invalid(
            "y0",
            format!("{} initial states for {} runs; give one per run", u0.len(), loops.len()),
        ));
    }
    if let Some(ts) = opts.t_eval {
        // once for every run and path (a single run checks the same in simulate)
        crate::integrate::driver::validate_t_eval(ts, opts.span, 1e-12)?;
    }
    let plan = PackPlan::new(scheme, opts);
    let width = if plan.is_some() { lane_width::<M>() } else { 0 };
    // packs of `width` runs stepped together, the rest one by one
    let jobs: Vec<(usize, usize)> = match width {
        0 => (0..loops.len()).map(|i| (i, 1)).collect(),
        w => (0..loops.len()).step_by(w).map(|i| (i, w.min(loops.len() - i))).collect(),
    };
    let work = || -> Vec<Result<BatchRun>> {
        let chunks: Vec<Vec<Result<BatchRun>>> = jobs
            .par_iter()
            .map(|&(start, len)| {
                let range = start..start + len;
                // a pack costs all its lanes, and a tree's run alone about three of its four
                // (tree_timing): a quarter of a pack or less runs one by one
                let fills = len * 4 > pack_width::<M>(len);
                let packed = match (&plan, width > 0 && fills && !abort.load(Ordering::Relaxed)) {
                    (Some(plan), true) => run_pack(plan, &loops[range.clone()], &u0[range.clone()], abort),
                    _ => None,
                };
                let runs = match packed {
                    Some(runs) => runs.into_iter().map(Ok).collect(),
                    None => range.map(|i| one_run(scheme, &loops[i], &u0[i], opts, abort)).collect(),
                };
                done.fetch_add(len, Ordering::Relaxed);
                runs
            })
            .collect();
        chunks.into_iter().flatten().collect()
    };
    crate::integrate::ensemble::in_pool(opts.threads, work)?.into_iter().collect()
}

fn one_run<M: ArmModel>(
    scheme: &Scheme,
    sys: &ClosedLoop<M>,
    u0: &[f64],
    opts: &BatchOptions<'_>,
    abort: &AtomicBool,
) -> Result<BatchRun> {
    let mut sys = sys.clone();
    let n = sys.n();
    if abort.load(Ordering::Relaxed) {
        return Ok(BatchRun {
            metrics: vec![],
            u_end: u0.to_vec(),
            status: Status::Interrupted,
            message: "interrupted before this run started".to_string(),
            t_stop: opts.span.0,
            nsteps: 0,
            nfev: 0,
            records: None,
        });
    }
    let mut keep_going = |_| !abort.load(Ordering::Relaxed);
    // every step, for the metrics
    let traj = simulate(scheme, &mut sys, opts.span, u0, opts.stepping, None, &mut keep_going)?;
    let metrics = metrics_of(&traj, sys.controller().reference.final_value());
    let records = match opts.t_eval {
        Some(ts) => match on_grid(&traj, ts, opts, n) {
            Some(picked) => Some(picked),
            None => {
                // times between the steps: a second run that steps to them (the driver's rule)
                let sampled = simulate(scheme, &mut sys, opts.span, u0, opts.stepping, Some(ts), &mut keep_going)?;
                Some((sampled.t, sampled.u, sampled.tau))
            }
        },
        None => None,
    };
    Ok(BatchRun {
        metrics,
        u_end: traj.u_end.clone(),
        status: traj.status.unwrap_or(Status::Finished),
        message: traj.message.clone(),
        t_stop: traj.t_stop,
        nsteps: traj.nsteps,
        nfev: traj.nfev,
        records,
    })
}

/// With fixed steps and every requested time on the step grid, the records at
/// those times are among the every-step records: pick them (no second run).
fn on_grid(traj: &Trajectory, ts: &[f64], opts: &BatchOptions<'_>, n: usize) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let Stepping::Fixed { h } = opts.stepping else { return None };
    let grid = FixedGrid::new(opts.span.0, opts.span.1, *h);
    let picks = grid_picks(ts, &grid, *h)?;
    let (mut t, mut u, mut tau) = (vec![], vec![], vec![]);
    for k in picks {
        let k = usize::try_from(k).ok().filter(|&k| k < traj.t.len())?;
        t.push(traj.t[k]);
        u.extend_from_slice(&traj.u[3 * n * k..3 * n * (k + 1)]);
        tau.extend_from_slice(&traj.tau[n * k..n * (k + 1)]);
    }
    Some((t, u, tau))
}

/// Per-joint metrics of a recorded run against the final reference values.
pub fn metrics_of(traj: &Trajectory, target: &[f64]) -> Vec<JointMetrics> {
    let n = traj.n;
    (0..n)
        .map(|i| {
            let mut acc = MetricsAccumulator::new([target[i]]);
            for ((t, u), tau) in traj.t.iter().zip(traj.u.chunks_exact(3 * n)).zip(traj.tau.chunks_exact(n)) {
                acc.push(*t, [u[n + i]], [tau[i]]);
            }
            acc.finish(0)
        })
        .collect()
}

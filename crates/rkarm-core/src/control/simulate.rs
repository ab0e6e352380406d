//! Whole closed-loop runs: continuous control in one integration, or
//! sampled-and-held control as one integration per control period with the
//! torque fixed over it; with the applied torque, tau_hat and theta'' at
//! every recorded time.

use super::closed_loop::{ClosedLoop, StepOutputs};
use crate::error::{CoreError, Result};
use crate::integrate::adaptive::{integrate_adaptive, NoEvents};
use crate::integrate::driver::{
    integrate_fixed, interrupted_message, output_too_large, FixedGrid, FixedOptions, Output, Status,
    DEFAULT_MAX_OUTPUT_BYTES,
};
use crate::integrate::steppers::Scheme;
use crate::integrate::steppers::SecondDerivative;
use crate::integrate::system::OdeSystem;
use crate::models::ArmModel;
use crate::with_stepper;

pub use crate::integrate::ensemble::Stepping;

/// A recorded closed-loop run. Time-major: `u[k*3n..(k+1)*3n]` is
/// [x, theta, theta'] at `t[k]`; `tau`, `tau_hat`, `ddtheta`, `reference` have n per time.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub n: usize,
    pub t: Vec<f64>,
    pub u: Vec<f64>,
    pub tau: Vec<f64>,
    pub tau_hat: Vec<f64>,
    pub ddtheta: Vec<f64>,
    /// theta_d at each recorded time (n per time).
    pub reference: Vec<f64>,
    pub nfev: u64,
    pub nsteps: u64,
    pub naccept: u64,
    pub nreject: u64,
    /// Control updates of a sampled controller (0 when continuous).
    pub samples: u64,
    pub status: Option<Status>,
    pub message: String,
    pub t_stop: f64,
    /// The state at the end of the run (t1, or where it stopped), recorded or not.
    pub u_end: Vec<f64>,
}

/// The message of a closed-loop run that reached t1 (one by one or in a pack).
pub const RUN_FINISHED: &str = "The simulation reached the end of the time span.";

/// Run the closed loop `sys` from `u0` over `(t0, t1)` (t1 > t0), recording at
/// every step or at `t_eval`. A failure (divergence, non-finite state) or an
/// interrupt keeps what was computed, with the status and message. The
/// output is limited to [`DEFAULT_MAX_OUTPUT_BYTES`] (see [`simulate_limited`]).
pub fn simulate<M: ArmModel>(
    scheme: &Scheme,
    sys: &mut ClosedLoop<M>,
    span: (f64, f64),
    u0: &[f64],
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    keep_going: &mut dyn FnMut(f64) -> bool,
) -> Result<Trajectory> {
    simulate_limited(scheme, sys, span, u0, stepping, t_eval, DEFAULT_MAX_OUTPUT_BYTES, keep_going)
}

/// Values kept per record: t, the state [x, theta, theta'] (3n), tau,
/// tau_hat, theta'' and the reference (n each), and the integration's own
/// record of t and the state, alive while the torques are computed.
fn values_per_record(n: usize) -> f64 {
    (7 * n + 1 + 3 * n + 1) as f64
}

/// The ways to record less in a closed-loop run.
const SIMULATE_REMEDIES: &str =
    "record fewer points with t_eval (only the end: t_eval=[t1]), take a larger step h, or shorten t_span";

/// [`simulate`] with an output limit: a run whose records are known to need
/// more than `max_output_bytes` (fixed steps; t_eval; max_step) is refused
/// before its first step; an adaptive run that reaches the limit stops there
/// with status -1 and keeps its records.
#[allow(clippy::too_many_arguments)]
pub fn simulate_limited<M: ArmModel>(
    scheme: &Scheme,
    sys: &mut ClosedLoop<M>,
    (t0, t1): (f64, f64),
    u0: &[f64],
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    max_output_bytes: u64,
    keep_going: &mut dyn FnMut(f64) -> bool,
) -> Result<Trajectory> {
    if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
        return Err(CoreError::invalid("t_span", format!("needs finite t0 < t1, got ({t0}, {t1})")));
    }
    if u0.len() != sys.dim() {
        return Err(CoreError::invalid(
            "y0",
            format!("has {} entries; the closed loop's state [x, theta, theta'] has {}", u0.len(), sys.dim()),
        ));
    }
    if let Some(ts) = t_eval {
        crate::integrate::driver::validate_t_eval(ts, (t0, t1), 1e-12)?;
    }
    if let Stepping::Fixed { h } = stepping {
        if !(h.is_finite() && *h > 0.0) {
            return Err(CoreError::invalid("h", format!("must be a positive finite step, got {h}")));
        }
    }
    check_output_size(sys, (t0, t1), stepping, t_eval, max_output_bytes)?;
    let mut traj = Trajectory { n: sys.n(), t_stop: t0, ..Default::default() };
    let mut limits = Limits { keep_going, max_output_bytes, since_poll: 0 };
    match sys.controller().period {
        None => {
            sys.hold(None);
            let outputs = t_eval.map(<[f64]>::to_vec);
            if let Some(end) = segment(scheme, sys, (t0, t1), u0, stepping, outputs, true, &mut limits, &mut traj)? {
                traj.u_end = end;
            }
        }
        Some(period) => sampled(scheme, sys, (t0, t1), u0, stepping, t_eval, period, &mut limits, &mut traj)?,
    }
    if traj.status.is_none() {
        traj.status = Some(Status::Finished);
        traj.message = RUN_FINISHED.to_string();
        traj.t_stop = t1;
    }
    Ok(traj)
}

#[allow(clippy::too_many_arguments)]
fn sampled<M: ArmModel>(
    scheme: &Scheme,
    sys: &mut ClosedLoop<M>,
    (t0, t1): (f64, f64),
    u0: &[f64],
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    period: f64,
    limits: &mut Limits<'_>,
    traj: &mut Trajectory,
) -> Result<()> {
    let n = sys.n();
    // the sample instants are the fixed-step driver's grid with h = period (t1 snapped when on it)
    let grid = FixedGrid::new(t0, t1, period);
    let segments = grid.steps.max(1);
    let (mut tau, mut tau_hat) = (vec![0.0; n], vec![0.0; n]);
    let mut u = u0.to_vec();
    let mut next = 0usize;
    for k in 0..segments {
        let last = k + 1 == segments;
        let (a, b) = (grid.at(k), if last { t1 } else { grid.at(k + 1) });
        // the driver polls every few thousand steps of one segment, which a
        // short control period never reaches: poll here too
        if k > 0 && k % SEGMENTS_PER_POLL == 0 && !(limits.keep_going)(a) {
            traj.status = Some(Status::Interrupted);
            traj.message = interrupted_message(a);
            traj.t_stop = a;
            traj.u_end = u;
            sys.hold(None);
            return Ok(());
        }
        // the law sees the state at the sample instant (command ignores the held torque);
        // its torque acts until the next one
        sys.command(a, &u, &mut tau, &mut tau_hat)?;
        sys.hold(Some(&tau));
        traj.samples += 1;
        let outputs = t_eval.map(|ts| {
            let start = next;
            while next < ts.len() && (ts[next] < b || last) {
                next += 1;
            }
            ts[start..next].to_vec()
        });
        let end = segment(scheme, sys, (a, b), &u, stepping, outputs, last, limits, traj)?;
        match end {
            Some(end) => u = end,
            None => break,
        }
    }
    traj.u_end = u;
    sys.hold(None);
    Ok(())
}

/// One integration over `(a, b)`, recorded into `traj`: at every step, or at
/// `outputs` (times in [a, b]). Returns the state at b, or None when the run
/// stopped early (the status and message are then in `traj`).
///
/// The state at b is always computed (b is added to the output times when it
/// was not asked for, and dropped from the records); with every-step output
/// the end of a segment that is not the `last` is left to the next segment,
/// whose first record carries the new sample's torque.
#[allow(clippy::too_many_arguments)]
fn segment<M: ArmModel>(
    scheme: &Scheme,
    sys: &mut ClosedLoop<M>,
    (a, b): (f64, f64),
    u: &[f64],
    stepping: &Stepping,
    outputs: Option<Vec<f64>>,
    last: bool,
    limits: &mut Limits<'_>,
    traj: &mut Trajectory,
) -> Result<Option<Vec<f64>>> {
    let keep_going = &mut *limits.keep_going;
    let (output, drop_end) = match outputs {
        Some(mut ts) => {
            let asked = ts.last().is_some_and(|&t| (t - b).abs() <= 1e-12 * (b - a).abs().max(1.0));
            if !asked {
                ts.push(b);
            }
            (Output::At(ts), !asked)
        }
        None => (Output::EveryStep, !last),
    };
    let (sol, naccept, nreject) = match stepping {
        Stepping::Fixed { h } => {
            let opts = FixedOptions { h: *h, output, max_output_bytes: limits.max_output_bytes };
            let n = sys.dim();
            let sol = with_stepper!(scheme, n, SecondDerivative::Exact, |k| integrate_fixed(
                k,
                sys,
                (a, b),
                u,
                &opts,
                keep_going
            ))?;
            let steps = sol.nsteps;
            (sol, steps, 0)
        }
        Stepping::Adaptive(opts) => {
            let mut o = (**opts).clone();
            o.max_output_bytes = limits.max_output_bytes;
            o.t_eval = match output {
                Output::At(ts) => Some(ts),
                Output::EveryStep => None,
            };
            let n = sys.dim();
            let out = with_stepper!(scheme, n, SecondDerivative::Exact, |k| integrate_adaptive(
                k,
                sys,
                (a, b),
                u,
                &o,
                &mut NoEvents,
                keep_going
            ))?;
            (out.sol, out.naccept, out.nreject)
        }
    };
    traj.nfev += sol.nfev;
    traj.nsteps += sol.nsteps;
    traj.naccept += naccept;
    traj.nreject += nreject;
    let n3 = 3 * sys.n();
    let finished = sol.status == Status::Finished;
    let records = sol.t.len() - usize::from(finished && drop_end && !sol.t.is_empty());
    if !record(sys, traj, &sol.t[..records], &sol.y[..records * n3], limits)? {
        return Ok(None);
    }
    if !finished {
        traj.status = Some(sol.status);
        traj.message = sol.message;
        traj.t_stop = sol.t_stop;
        if let Some(last) = sol.y.chunks_exact(n3).last() {
            traj.u_end = last.to_vec();
        }
        return Ok(None);
    }
    Ok(sol.y.chunks_exact(n3).last().map(<[f64]>::to_vec))
}

/// What bounds a run besides its span: the interrupt poll and the output limit.
struct Limits<'a> {
    keep_going: &'a mut dyn FnMut(f64) -> bool,
    max_output_bytes: u64,
    /// Records made since the torque pass last polled (counted across the
    /// segments of a sampled run, whose segments are often short).
    since_poll: usize,
}

/// The up-front output check of [`simulate_limited`]: the records a run makes
/// at least (`known_records`) must fit in `max_output_bytes`.
fn check_output_size<M: ArmModel>(
    sys: &ClosedLoop<M>,
    span: (f64, f64),
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    max_output_bytes: u64,
) -> Result<()> {
    let points = known_records(sys, span, stepping, t_eval);
    let bytes = points * values_per_record(sys.n()) * 8.0;
    if bytes > max_output_bytes as f64 {
        let what = format!("at least {points:.4e} records of a {}-link arm", sys.n());
        return Err(output_too_large(bytes, max_output_bytes, &what, SIMULATE_REMEDIES));
    }
    Ok(())
}

/// The records a run makes at least, known before it starts: the t_eval
/// times, or with every step recorded the fixed grid's steps (per control
/// period when sampled), or |t1 - t0| / max_step adaptive steps.
fn known_records<M: ArmModel>(
    sys: &ClosedLoop<M>,
    (t0, t1): (f64, f64),
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
) -> f64 {
    if let Some(ts) = t_eval {
        return ts.len() as f64;
    }
    let span = t1 - t0;
    let steps_over = |length: f64| match stepping {
        Stepping::Fixed { h } => (length / h).ceil().max(1.0),
        Stepping::Adaptive(o) => (length / o.max_step).ceil().max(1.0),
    };
    match sys.controller().period {
        Some(period) if period.is_finite() && period > 0.0 => {
            let segments = (span / period).ceil().max(1.0);
            segments * steps_over(period.min(span)) + 1.0
        }
        _ => steps_over(span) + 1.0,
    }
}

/// How often the torque pass over the records polls for an interrupt.
const RECORDS_PER_POLL: usize = 4096;
/// How often a sampled run polls for an interrupt between its control periods.
const SEGMENTS_PER_POLL: u64 = 256;

/// Append states with what acts at them: the applied torque, tau_hat, theta''.
/// Returns false when the run stopped here (an interrupt, or the output
/// limit), with the status, message and the records so far in `traj`.
fn record<M: ArmModel>(
    sys: &mut ClosedLoop<M>,
    traj: &mut Trajectory,
    ts: &[f64],
    us: &[f64],
    limits: &mut Limits<'_>,
) -> Result<bool> {
    let n = sys.n();
    let mut out = StepOutputs::new(n);
    let record_bytes = values_per_record(n) as u64 * 8;
    for (k, (&t, u)) in ts.iter().zip(us.chunks_exact(3 * n)).enumerate() {
        limits.since_poll += 1;
        if k > 0 && limits.since_poll >= RECORDS_PER_POLL {
            limits.since_poll = 0;
            let stop = if !(limits.keep_going)(ts[k - 1]) {
                Some((Status::Interrupted, interrupted_message(ts[k - 1])))
            } else if traj.t.len() as u64 * record_bytes > limits.max_output_bytes {
                let bytes = (traj.t.len() as u64 * record_bytes) as f64;
                let what = format!("the {} records up to t = {}", traj.t.len(), ts[k - 1]);
                let e = output_too_large(bytes, limits.max_output_bytes, &what, SIMULATE_REMEDIES);
                Some((Status::Failed, format!("the run stopped at the output limit: {e}; the records so far are kept")))
            } else {
                None
            };
            if let Some((status, message)) = stop {
                traj.status = Some(status);
                traj.message = message;
                traj.t_stop = ts[k - 1];
                traj.u_end = us[(k - 1) * 3 * n..k * 3 * n].to_vec();
                return Ok(false);
            }
        }
        sys.outputs(t, u, &mut out)?;
        traj.t.push(t);
        traj.u.extend_from_slice(u);
        traj.tau.extend_from_slice(&out.tau);
        traj.tau_hat.extend_from_slice(&out.tau_hat);
        traj.ddtheta.extend_from_slice(&out.ddtheta);
        traj.reference.extend_from_slice(&out.reference);
    }
    Ok(true)
}

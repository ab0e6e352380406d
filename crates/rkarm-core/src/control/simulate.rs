//! Whole closed-loop runs: continuous control in one integration, or
//! sampled-and-held control as one integration per control period with the
//! torque fixed over it; with the applied torque, tau_hat and theta'' at
//! every recorded time.

use super::closed_loop::{ClosedLoop, StepOutputs};
use crate::adaptive::{integrate_adaptive, AdaptiveOptions, NoEvents};
use crate::driver::{integrate_fixed, FixedGrid, FixedOptions, Output, Status};
use crate::error::{CoreError, Result};
use crate::kernel::Scheme;
use crate::special::limiting::SecondDerivative;
use crate::system::OdeSystem;

/// Fixed steps of h, or error control.
#[derive(Debug, Clone)]
pub enum Stepping {
    Fixed { h: f64 },
    Adaptive(Box<AdaptiveOptions>),
}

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
/// interrupt keeps what was computed, with the status and message.
pub fn simulate(
    scheme: &Scheme,
    sys: &mut ClosedLoop,
    (t0, t1): (f64, f64),
    u0: &[f64],
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    keep_going: &mut dyn FnMut() -> bool,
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
        crate::driver::validate_t_eval(ts, (t0, t1), 1e-12)?;
    }
    let mut traj = Trajectory { n: sys.n(), t_stop: t0, ..Default::default() };
    match sys.controller().period {
        None => {
            sys.hold(None);
            let outputs = t_eval.map(<[f64]>::to_vec);
            if let Some(end) = segment(scheme, sys, (t0, t1), u0, stepping, outputs, true, keep_going, &mut traj)? {
                traj.u_end = end;
            }
        }
        Some(period) => sampled(scheme, sys, (t0, t1), u0, stepping, t_eval, period, keep_going, &mut traj)?,
    }
    if traj.status.is_none() {
        traj.status = Some(Status::Finished);
        traj.message = RUN_FINISHED.to_string();
        traj.t_stop = t1;
    }
    Ok(traj)
}

#[allow(clippy::too_many_arguments)]
fn sampled(
    scheme: &Scheme,
    sys: &mut ClosedLoop,
    (t0, t1): (f64, f64),
    u0: &[f64],
    stepping: &Stepping,
    t_eval: Option<&[f64]>,
    period: f64,
    keep_going: &mut dyn FnMut() -> bool,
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
        let end = segment(scheme, sys, (a, b), &u, stepping, outputs, last, keep_going, traj)?;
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
fn segment(
    scheme: &Scheme,
    sys: &mut ClosedLoop,
    (a, b): (f64, f64),
    u: &[f64],
    stepping: &Stepping,
    outputs: Option<Vec<f64>>,
    last: bool,
    keep_going: &mut dyn FnMut() -> bool,
    traj: &mut Trajectory,
) -> Result<Option<Vec<f64>>> {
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
            let opts = FixedOptions { h: *h, output, second_derivative: SecondDerivative::Exact };
            let sol = integrate_fixed(scheme, sys, (a, b), u, &opts, keep_going)?;
            let steps = sol.nsteps;
            (sol, steps, 0)
        }
        Stepping::Adaptive(opts) => {
            let mut o = (**opts).clone();
            o.t_eval = match output {
                Output::At(ts) => Some(ts),
                Output::EveryStep => None,
            };
            let out = integrate_adaptive(scheme, sys, (a, b), u, &o, &mut NoEvents, keep_going)?;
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
    record(sys, traj, &sol.t[..records], &sol.y[..records * n3])?;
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

/// Append states with what acts at them: the applied torque, tau_hat, theta''.
fn record(sys: &mut ClosedLoop, traj: &mut Trajectory, ts: &[f64], us: &[f64]) -> Result<()> {
    let n = sys.n();
    let mut out = StepOutputs::new(n);
    for (&t, u) in ts.iter().zip(us.chunks_exact(3 * n)) {
        sys.outputs(t, u, &mut out)?;
        traj.t.push(t);
        traj.u.extend_from_slice(u);
        traj.tau.extend_from_slice(&out.tau);
        traj.tau_hat.extend_from_slice(&out.tau_hat);
        traj.ddtheta.extend_from_slice(&out.ddtheta);
        traj.reference.extend_from_slice(&out.reference);
    }
    Ok(())
}

//! Ensembles: one method over many initial states and/or many systems (one
//! compiled function with many parameter sets), in parallel on all cores
//! (rayon). Each run keeps its status, its counts, its final state and, on
//! request, its states at given times; a failed or interrupted run does not
//! stop the others.

use super::adaptive::{integrate_adaptive, AdaptiveOptions, NoEvents};
use super::driver::{integrate_fixed, validate_t_eval, FixedOptions, Output, Solution, Status};
use super::steppers::{Scheme, SecondDerivative};
use super::system::OdeSystem;
use crate::error::{CoreError, Result};
use crate::with_stepper;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Fixed steps of h, or error control.
#[derive(Debug, Clone)]
pub enum Stepping {
    Fixed { h: f64 },
    Adaptive(Box<AdaptiveOptions>),
}

/// What every run of an ensemble shares.
pub struct EnsembleOptions<'a> {
    pub span: (f64, f64),
    pub stepping: &'a Stepping,
    /// Record these times for every run (None: only where each run ended).
    pub t_eval: Option<&'a [f64]>,
    pub second_derivative: SecondDerivative,
    /// Worker threads (0: rayon's default, all cores).
    pub threads: usize,
}

/// One run of an ensemble.
#[derive(Debug, Clone)]
pub struct EnsembleRun {
    /// The state where the run ended (t1, or where it stopped).
    pub y_end: Vec<f64>,
    pub t_end: f64,
    pub status: Status,
    pub message: String,
    pub nfev: u64,
    pub nsteps: u64,
    pub naccept: u64,
    pub nreject: u64,
    /// With `t_eval`: the times reached and the states there (time-major).
    pub records: Option<(Vec<f64>, Vec<f64>)>,
}

impl EnsembleRun {
    fn not_started(y0: &[f64], t0: f64) -> EnsembleRun {
        EnsembleRun::failed(y0, t0, "interrupted before this run started".to_string()).with_status(Status::Interrupted)
    }

    fn with_status(mut self, status: Status) -> EnsembleRun {
        self.status = status;
        self
    }

    fn failed(y0: &[f64], t0: f64, message: String) -> EnsembleRun {
        EnsembleRun {
            y_end: y0.to_vec(),
            t_end: t0,
            status: Status::Failed,
            message,
            nfev: 0,
            nsteps: 0,
            naccept: 0,
            nreject: 0,
            records: None,
        }
    }
}

/// Run `systems[i]` (or `systems[0]` for every run, if there is one) from
/// `y0[i]` for every i, in parallel. `abort` stops the ensemble (runs not
/// started are reported as interrupted; a run in progress stops at its next
/// poll); `done` counts finished runs (for progress bars). Mismatched
/// counts and invalid output times fail the whole ensemble before any run;
/// a run that fails (refused by its driver, a non-finite state, a step size
/// too small, an error of its system) has status Failed and its message,
/// and the others go on.
pub fn solve_ensemble<S: OdeSystem + Clone + Send + Sync>(
    scheme: &Scheme,
    systems: &[S],
    y0: &[Vec<f64>],
    opts: &EnsembleOptions<'_>,
    abort: &AtomicBool,
    done: &AtomicUsize,
) -> Result<Vec<EnsembleRun>> {
    let count = y0.len().max(systems.len());
    let pick = |items: usize, what: &str| -> Result<()> {
        if items == count || items == 1 {
            return Ok(());
        }
        Err(CoreError::invalid(what, format!("{items} given for {count} runs; give one per run, or one for all")))
    };
    pick(systems.len(), "systems")?;
    pick(y0.len(), "y0")?;
    if let Some(ts) = opts.t_eval {
        validate_t_eval(ts, opts.span, 1e-12)?;
    }
    let work = || -> Vec<EnsembleRun> {
        (0..count)
            .into_par_iter()
            .map(|i| {
                let sys = &systems[if systems.len() == 1 { 0 } else { i }];
                let y0 = &y0[if y0.len() == 1 { 0 } else { i }];
                let run = if abort.load(Ordering::Relaxed) {
                    EnsembleRun::not_started(y0, opts.span.0)
                } else {
                    // a run its options refuse (a non-finite y0, say) fails alone
                    one_run(scheme, sys.clone(), y0, opts, abort)
                        .unwrap_or_else(|e| EnsembleRun::failed(y0, opts.span.0, e.to_string()))
                };
                done.fetch_add(1, Ordering::Relaxed);
                run
            })
            .collect()
    };
    in_pool(opts.threads, work)
}

/// `work` on a pool of `threads` workers (0: rayon's global pool, all cores).
pub fn in_pool<R: Send>(threads: usize, work: impl FnOnce() -> R + Send) -> Result<R> {
    if threads == 0 {
        return Ok(work());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CoreError::invalid("threads", e.to_string()))?;
    Ok(pool.install(work))
}

fn one_run<S: OdeSystem>(
    scheme: &Scheme,
    mut sys: S,
    y0: &[f64],
    opts: &EnsembleOptions<'_>,
    abort: &AtomicBool,
) -> Result<EnsembleRun> {
    let n = sys.dim();
    let mut keep_going = |_: f64| !abort.load(Ordering::Relaxed);
    // the end of the span is always recorded, after the requested times (and dropped from them)
    let t1 = opts.span.1;
    let asked = opts.t_eval.unwrap_or(&[]);
    let appended = asked.last() != Some(&t1);
    let times: Vec<f64> = asked.iter().copied().chain(appended.then_some(t1)).collect();
    let (sol, naccept, nreject) = match opts.stepping {
        Stepping::Fixed { h } => {
            let fixed = FixedOptions { h: *h, output: Output::At(times), max_output_bytes: u64::MAX };
            let sol = with_stepper!(scheme, n, opts.second_derivative, |k| {
                integrate_fixed(k, &mut sys, opts.span, y0, &fixed, &mut keep_going)
            })?;
            let steps = sol.nsteps;
            (sol, steps, 0)
        }
        Stepping::Adaptive(adaptive) => {
            let mut adaptive = (**adaptive).clone();
            // no t_eval: every accepted step is recorded, the last one read (a stopped run's
            // last finite state), cheaper than the dense output t_eval = [t1] would build
            adaptive.t_eval = opts.t_eval.map(|_| times);
            let out = with_stepper!(scheme, n, opts.second_derivative, |k| {
                integrate_adaptive(k, &mut sys, opts.span, y0, &adaptive, &mut NoEvents, &mut keep_going)
            })?;
            (out.sol, out.naccept, out.nreject)
        }
    };
    Ok(finished_run(sol, (naccept, nreject), y0, opts, appended))
}

/// The run's last record as its end (y0 at t0 if it recorded nothing) and,
/// with t_eval, the records at the requested times.
fn finished_run(
    sol: Solution,
    (naccept, nreject): (u64, u64),
    y0: &[f64],
    opts: &EnsembleOptions<'_>,
    appended: bool,
) -> EnsembleRun {
    let n = sol.n;
    let (y_end, t_end) = match sol.t.last() {
        Some(&t) => (sol.y[sol.y.len() - n..].to_vec(), t),
        None => (y0.to_vec(), opts.span.0),
    };
    let message = sol.error.as_ref().map_or_else(|| sol.message.clone(), |e| e.to_string());
    let records = opts.t_eval.map(|ts| {
        let (mut t, mut y) = (sol.t, sol.y);
        // the appended t1 is the last record only when the run reached it
        let kept = t.iter().filter(|&&x| x != opts.span.1 || !appended).count().min(ts.len());
        t.truncate(kept);
        y.truncate(kept * n);
        (t, y)
    });
    EnsembleRun {
        y_end,
        t_end,
        status: sol.status,
        message,
        nfev: sol.nfev,
        nsteps: sol.nsteps,
        naccept,
        nreject,
        records,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::system::{Kepler, ThreeBody};
    use crate::methods::registry::find;
    use crate::methods::tableau::Tableau;

    fn scheme(name: &str) -> Scheme {
        Scheme::Tableau(Tableau::from_spec(find(name).unwrap()))
    }

    fn adaptive(rtol: f64) -> Stepping {
        Stepping::Adaptive(Box::new(AdaptiveOptions { rtol, atol: vec![rtol], ..AdaptiveOptions::default() }))
    }

    fn opts<'a>(stepping: &'a Stepping, t_eval: Option<&'a [f64]>) -> EnsembleOptions<'a> {
        EnsembleOptions { span: (0.0, 2.0), stepping, t_eval, second_derivative: SecondDerivative::Exact, threads: 2 }
    }

    fn starts(count: usize) -> Vec<Vec<f64>> {
        (0..count).map(|i| vec![0.994 + 1e-3 * i as f64, 0.0, 0.0, -2.0015851063790825]).collect()
    }

    #[test]
    fn every_run_equals_the_same_run_alone_bit_for_bit() {
        let (sys, m) = (ThreeBody { mu: 0.012277471 }, scheme("DOP853"));
        for stepping in [adaptive(1e-9), Stepping::Fixed { h: 1e-3 }] {
            let ts = [0.5, 1.0, 1.5];
            let y0 = starts(9);
            let runs = solve_ensemble(
                &m,
                &[sys],
                &y0,
                &opts(&stepping, Some(&ts)),
                &AtomicBool::new(false),
                &AtomicUsize::new(0),
            )
            .unwrap();
            assert_eq!(runs.len(), 9);
            for (run, y0) in runs.iter().zip(&y0) {
                let alone = one_run(&m, sys, y0, &opts(&stepping, Some(&ts)), &AtomicBool::new(false)).unwrap();
                assert_eq!(run.y_end, alone.y_end);
                assert_eq!(run.records.as_ref().unwrap().1, alone.records.as_ref().unwrap().1);
                assert_eq!(run.records.as_ref().unwrap().0, ts.to_vec());
                assert_eq!((run.status, run.t_end), (Status::Finished, 2.0));
                // the end state is the run's own, not the last requested time's
                let end_only = one_run(&m, sys, y0, &opts(&stepping, None), &AtomicBool::new(false)).unwrap();
                assert_eq!(run.y_end, end_only.y_end);
                assert!(end_only.records.is_none() && end_only.nfev > 0);
            }
        }
    }

    #[test]
    fn one_system_per_run_and_a_failed_run_does_not_stop_the_others() {
        let m = scheme("RK4");
        let stepping = Stepping::Fixed { h: 0.01 };
        let y0 = vec![vec![0.5, 0.0, 0.0, 1.0], vec![f64::NAN, 0.0, 0.0, 1.0], vec![0.9, 0.0, 0.0, 1.1]];
        let runs =
            solve_ensemble(&m, &[Kepler], &y0, &opts(&stepping, None), &AtomicBool::new(false), &AtomicUsize::new(0))
                .unwrap();
        assert_eq!(
            runs.iter().map(|r| r.status).collect::<Vec<_>>(),
            [Status::Finished, Status::Failed, Status::Finished]
        );
        assert!(runs[1].message.contains("y0"), "{}", runs[1].message);
        // several systems, one start: one parameter set per run
        let systems: Vec<ThreeBody> = [0.01, 0.02].iter().map(|&mu| ThreeBody { mu }).collect();
        let y0 = starts(1);
        let runs =
            solve_ensemble(&m, &systems, &y0, &opts(&stepping, None), &AtomicBool::new(false), &AtomicUsize::new(0))
                .unwrap();
        assert_ne!(runs[0].y_end, runs[1].y_end);
        let second = one_run(&m, systems[1], &y0[0], &opts(&stepping, None), &AtomicBool::new(false)).unwrap();
        assert_eq!(runs[1].y_end, second.y_end);
        let refused = solve_ensemble(
            &m,
            &systems,
            &starts(3),
            &opts(&stepping, None),
            &AtomicBool::new(false),
            &AtomicUsize::new(0),
        );
        assert!(refused.is_err());
    }

    #[test]
    fn an_abort_keeps_the_runs_as_interrupted() {
        let (done, abort) = (AtomicUsize::new(0), AtomicBool::new(true));
        let stepping = adaptive(1e-6);
        let runs =
            solve_ensemble(&scheme("DOPRI5"), &[Kepler], &starts(4), &opts(&stepping, None), &abort, &done).unwrap();
        assert!(runs.iter().all(|r| r.status == Status::Interrupted && r.nfev == 0));
        assert_eq!(done.load(Ordering::Relaxed), 4);
    }
}

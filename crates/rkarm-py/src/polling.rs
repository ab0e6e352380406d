//! Work of many runs on rayon's threads with the GIL released, while the
//! calling thread polls Ctrl-C and reports progress: shared by the batches
//! of closed loops and the ensembles of `solve_ivp_batch`.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// What the polling saw: a Ctrl-C (the finished runs are kept) or an
/// exception of the progress callback (raised after the work stopped).
#[derive(Default)]
pub(crate) struct Polled {
    pub interrupt: Option<PyErr>,
    pub callback_error: Option<PyErr>,
}

/// Run `work` on a worker thread with the GIL released; every 50 ms the
/// calling thread checks signals and calls `progress(done)`. A signal or a
/// failing callback sets `abort`, which the work is expected to poll.
pub(crate) fn run_polled<R: Send>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    abort: &AtomicBool,
    done: &AtomicUsize,
    work: impl FnOnce() -> rkarm_core::Result<R> + Send,
) -> (rkarm_core::Result<R>, Polled) {
    let mut polled = Polled::default();
    let result = py.detach(|| {
        std::thread::scope(|s| {
            // the worker says when it is done, so a short batch returns at once (not at the next poll)
            let (finished, wait) = std::sync::mpsc::channel::<()>();
            let worker = s.spawn(move || {
                let out = work();
                let _ = finished.send(());
                out
            });
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                wait.recv_timeout(std::time::Duration::from_millis(50))
            {
                Python::attach(|py| poll(py, &progress, &mut polled, abort, done));
            }
            worker.join().unwrap_or_else(|_| Err(rkarm_core::CoreError::invalid("batch", "a worker panicked")))
        })
    });
    (result, polled)
}

fn poll(py: Python<'_>, progress: &Option<Py<PyAny>>, polled: &mut Polled, abort: &AtomicBool, done: &AtomicUsize) {
    if polled.interrupt.is_none() {
        if let Err(e) = py.check_signals() {
            polled.interrupt = Some(e);
            abort.store(true, Ordering::Relaxed);
        }
    }
    if let (Some(cb), None, None) = (progress, &polled.callback_error, &polled.interrupt) {
        if let Err(e) = cb.bind(py).call1((done.load(Ordering::Relaxed),)) {
            // Ctrl-C while the callback ran is an interrupt like any other (the
            // finished runs are kept); another exception stops the batch and is raised
            if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                polled.interrupt = Some(e);
            } else {
                polled.callback_error = Some(e);
            }
            abort.store(true, Ordering::Relaxed);
        }
    }
}

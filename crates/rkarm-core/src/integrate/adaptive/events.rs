//! Events: functions g_i(t, y) whose sign changes are located on each
//! accepted step's polynomial, and may stop the run.

use crate::error::Result;
use crate::integrate::dense::DenseSegments;

/// Event functions g_i(t, y), located where they change sign.
pub trait Events {
    fn count(&self) -> usize;
    fn eval(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<()>;
    /// 0: not terminal; k > 0: stop at the k-th occurrence.
    fn terminal(&self, i: usize) -> u64;
    /// +1: only rising, -1: only falling, 0: both.
    fn direction(&self, i: usize) -> f64;
}

/// No events.
pub struct NoEvents;

impl Events for NoEvents {
    fn count(&self) -> usize {
        0
    }
    fn eval(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn terminal(&self, _: usize) -> u64 {
        0
    }
    fn direction(&self, _: usize) -> f64 {
        0.0
    }
}

/// Built-in event functions g(t, y) = c . y - d, evaluated in Rust (for
/// example a component crossing a value), so that a built-in system with
/// these events runs without any Python call per step.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearEvent {
    pub c: Vec<f64>,
    pub d: f64,
    pub terminal: u64,
    pub direction: f64,
}

/// A set of built-in linear events.
#[derive(Debug, Clone, Default)]
pub struct LinearEvents(pub Vec<LinearEvent>);

impl Events for LinearEvents {
    fn count(&self) -> usize {
        self.0.len()
    }
    fn eval(&mut self, _t: f64, y: &[f64], out: &mut [f64]) -> Result<()> {
        for (o, e) in out.iter_mut().zip(&self.0) {
            *o = e.c.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() - e.d;
        }
        Ok(())
    }
    fn terminal(&self, i: usize) -> u64 {
        self.0[i].terminal
    }
    fn direction(&self, i: usize) -> f64 {
        self.0[i].direction
    }
}

/// Find the root of g on [a, b] (g(a), g(b) of opposite sign or zero) by the
/// Illinois variant of regula falsi, safeguarded by bisection.
fn locate(mut g: impl FnMut(f64) -> Result<f64>, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64) -> Result<f64> {
    if ga == 0.0 {
        return Ok(a);
    }
    if gb == 0.0 {
        return Ok(b);
    }
    let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()) + 1e-300;
    let mut side = 0i8;
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c.is_finite() && (c - a) * (c - b) < 0.0) {
            c = 0.5 * (a + b);
        }
        let gc = g(c)?;
        if gc == 0.0 {
            return Ok(c);
        }
        if (gc > 0.0) == (gb > 0.0) {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(if ga.abs() < gb.abs() { a } else { b })
}

/// What a run found of its events, and what it remembers between steps.
pub(crate) struct EventTracker {
    /// g at the start of the current step, and at its end.
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    /// How often each event occurred (a terminal event stops at its count).
    counts: Vec<u64>,
    /// Per event: the times found, and the states there (time-major).
    pub t_events: Vec<Vec<f64>>,
    pub y_events: Vec<Vec<f64>>,
}

impl EventTracker {
    pub fn new(count: usize) -> EventTracker {
        EventTracker {
            g_old: vec![0.0; count],
            g_new: vec![0.0; count],
            counts: vec![0; count],
            t_events: vec![vec![]; count],
            y_events: vec![vec![]; count],
        }
    }

    /// The number of event functions.
    pub fn count(&self) -> usize {
        self.counts.len()
    }

    /// The values recorded so far (times and states).
    pub fn recorded_values(&self) -> usize {
        self.t_events.iter().chain(&self.y_events).map(Vec::len).sum()
    }

    /// g at the initial point.
    pub fn start<E: Events + ?Sized>(&mut self, events: &mut E, t0: f64, y0: &[f64]) -> Result<()> {
        if events.count() > 0 {
            events.eval(t0, y0, &mut self.g_old)?;
        }
        Ok(())
    }

    /// Sign changes of the event functions over the accepted step (t, t_new]
    /// (`segment` is its polynomial, `dir` the direction of integration):
    /// roots located on the polynomial; returns the stop time of a terminal event.
    pub fn step<E: Events + ?Sized>(
        &mut self,
        events: &mut E,
        segment: &DenseSegments,
        (t, t_new, dir): (f64, f64, f64),
        y_new: &[f64],
    ) -> Result<Option<f64>> {
        events.eval(t_new, y_new, &mut self.g_new)?;
        let mut found: Vec<(f64, usize)> = Vec::new();
        let mut buf = vec![0.0; y_new.len()];
        let mut gbuf = vec![0.0; events.count()];
        for i in 0..events.count() {
            let (a, b) = (self.g_old[i], self.g_new[i]);
            let up = a <= 0.0 && b >= 0.0;
            let down = a >= 0.0 && b <= 0.0;
            let direction = events.direction(i);
            let active = (up && direction > 0.0) || (down && direction < 0.0) || ((up || down) && direction == 0.0);
            if !active || (a == 0.0 && b == 0.0) {
                continue;
            }
            let root = locate(
                |tc| {
                    segment.eval_segment(0, tc, &mut buf);
                    events.eval(tc, &buf, &mut gbuf)?;
                    Ok(gbuf[i])
                },
                t,
                a,
                t_new,
                b,
            )?;
            found.push((root, i));
        }
        found.sort_by(|x, y| ((x.0 - y.0) * dir).total_cmp(&0.0));
        self.g_old.copy_from_slice(&self.g_new);
        let mut stop = None;
        for (root, i) in found {
            if let Some(ts) = stop {
                if (root - ts) * dir > 0.0 {
                    break;
                }
            }
            segment.eval_segment(0, root, &mut buf);
            self.t_events[i].push(root);
            self.y_events[i].extend_from_slice(&buf);
            self.counts[i] += 1;
            let term = events.terminal(i);
            if term > 0 && self.counts[i] >= term && stop.is_none() {
                stop = Some(root);
            }
        }
        Ok(stop)
    }
}

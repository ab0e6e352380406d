//! What the timing examples share (included with `#[path]`; not an example itself).

use std::time::Instant;

/// Best of `repeats` of `f` run `calls` times, in ns per call.
pub fn ns_per_call(calls: u32, repeats: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..calls {
                f();
            }
            start.elapsed().as_nanos() as f64 / f64::from(calls)
        })
        .fold(f64::INFINITY, f64::min)
}

//! Per-joint step-response figures of a recorded run, for a response that
//! should go from theta_i(t0) to the final target theta_f,i.
//!
//! With the step d = theta_f - theta(t0):
//! - rise time: from the first crossing of theta(t0) + 0.1 d to the first of
//!   theta(t0) + 0.9 d (linear interpolation between records); NaN if never;
//! - settling time (2 %): the time after which |theta - theta_f| stays within
//!   0.02 |d|, measured from t0; NaN if the last record is outside the band;
//! - overshoot: max over the run of (theta - theta_f) sign(d) / |d|, in
//!   percent, at least 0;
//! - steady-state error: |theta_f - theta| at the last record;
//! - peak torque: max |tau|; IAE: the integral of |e| (trapezoids).
//!
//! For d = 0 (a joint that starts on its target) rise and settling time are
//! NaN and the overshoot is 0. So for a step below [`STEP_RESOLUTION`]: the
//! figures are ratios to d, and a step within rounding of zero (a joint that
//! starts on its target up to the last bits) would turn round-off into an
//! overshoot of 1e14 %.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMetrics {
    pub rise_time: f64,
    pub settling_time: f64,
    pub overshoot_percent: f64,
    pub steady_state_error: f64,
    pub peak_torque: f64,
    pub iae: f64,
}

impl JointMetrics {
    /// Every figure NaN: a joint with no records (a run that never started).
    pub const NAN: JointMetrics = JointMetrics {
        rise_time: f64::NAN,
        settling_time: f64::NAN,
        overshoot_percent: f64::NAN,
        steady_state_error: f64::NAN,
        peak_torque: f64::NAN,
        iae: f64::NAN,
    };
}

/// Settling band, as a fraction of the step.
pub const SETTLING_BAND: f64 = 0.02;

/// A step |d| at most this fraction of max(1, |theta_f|) is no step (d = 0):
/// a nanoradian is far below any step response worth measuring, and far above
/// the rounding of the start or the target.
pub const STEP_RESOLUTION: f64 = 1e-9;

/// Metrics of joint `i` of an n-joint record: `t` (m), `theta` and `tau`
/// time-major (m x n), `target` the final reference value of the joint.
pub fn joint_metrics(t: &[f64], theta: &[f64], tau: &[f64], n: usize, i: usize, target: f64) -> JointMetrics {
    let mut acc = MetricsAccumulator::new([target]);
    for (k, &tk) in t.iter().enumerate() {
        acc.push(tk, [theta[k * n + i]], [tau[k * n + i]]);
    }
    acc.finish(0)
}

/// The figures of [`joint_metrics`] built record by record, for N runs
/// recorded at the same times (a pack of a batch; N = 1 for one run), so
/// that a run needs no stored trajectory for them. Every update is the same
/// for each lane and branch-free, so a pack's lanes update together.
#[derive(Debug, Clone, Copy)]
pub struct MetricsAccumulator<const N: usize = 1> {
    target: [f64; N],
    records: u64,
    t0: f64,
    q0: [f64; N],
    /// 1 / d, d = target - q0 (the step).
    inv_step: [f64; N],
    /// The previous record's time, |target - q| and progress p = (q - q0) / d.
    prev_t: f64,
    prev_err: [f64; N],
    prev_p: [f64; N],
    peak_torque: [f64; N],
    iae: [f64; N],
    overshoot: [f64; N],
    /// Where p first reached 0.1 and 0.9 (NaN until it does).
    crossings: [[f64; N]; 2],
    /// The last record outside the settling band (t, |p - 1|; t NaN: none
    /// yet), and the record after it (t NaN: none yet).
    outside: [[f64; N]; 2],
    after_outside: [[f64; N]; 2],
}

const RISE_LEVELS: [f64; 2] = [0.1, 0.9];

impl<const N: usize> MetricsAccumulator<N> {
    pub fn new(target: [f64; N]) -> MetricsAccumulator<N> {
        let nan = [f64::NAN; N];
        MetricsAccumulator {
            target,
            records: 0,
            t0: f64::NAN,
            q0: nan,
            inv_step: nan,
            prev_t: f64::NAN,
            prev_err: nan,
            prev_p: nan,
            peak_torque: [0.0; N],
            iae: [0.0; N],
            overshoot: [0.0; N],
            crossings: [nan; 2],
            outside: [nan; 2],
            after_outside: [nan; 2],
        }
    }

    /// Add the record at t (times increase): each lane's angle q and applied torque tau.
    // the lanes of several arrays are updated together: index loops read best (and vectorise)
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub fn push(&mut self, t: f64, q: [f64; N], tau: [f64; N]) {
        if self.records == 0 {
            (self.t0, self.q0) = (t, q);
            for r in 0..N {
                let d = self.target[r] - q[r];
                let no_step = d.abs() <= STEP_RESOLUTION * self.target[r].abs().max(1.0);
                self.inv_step[r] = if no_step { f64::INFINITY } else { 1.0 / d };
            }
        }
        let (mut err, mut p) = ([0.0; N], [0.0; N]);
        for r in 0..N {
            err[r] = (self.target[r] - q[r]).abs();
            p[r] = (q[r] - self.q0[r]) * self.inv_step[r];
            self.peak_torque[r] = self.peak_torque[r].max(tau[r].abs());
            self.overshoot[r] = self.overshoot[r].max(p[r] - 1.0);
        }
        if self.records > 0 {
            let tp = self.prev_t;
            for r in 0..N {
                self.iae[r] += 0.5 * (t - tp) * (err[r] + self.prev_err[r]);
            }
            for (crossing, level) in self.crossings.iter_mut().zip(RISE_LEVELS) {
                // rare (once per lane and level): test all lanes, then interpolate
                let mut crossed = [false; N];
                for r in 0..N {
                    crossed[r] = crossing[r].is_nan() && p[r] >= level;
                }
                if crossed.contains(&true) {
                    for r in 0..N {
                        let pp = self.prev_p[r];
                        if crossing[r].is_nan() && p[r] >= level {
                            // linear interpolation between the records around the crossing
                            let w = if p[r] > pp { (level - pp) / (p[r] - pp) } else { 1.0 };
                            crossing[r] = tp + w * (t - tp);
                        }
                    }
                }
            }
        }
        for r in 0..N {
            let off = (p[r] - 1.0).abs();
            let out = off > SETTLING_BAND;
            let first_after = !out && !self.outside[0][r].is_nan() && self.after_outside[0][r].is_nan();
            self.outside[0][r] = if out { t } else { self.outside[0][r] };
            self.outside[1][r] = if out { off } else { self.outside[1][r] };
            self.after_outside[0][r] = if out {
                f64::NAN
            } else if first_after {
                t
            } else {
                self.after_outside[0][r]
            };
            self.after_outside[1][r] = if first_after { off } else { self.after_outside[1][r] };
        }
        (self.prev_t, self.prev_err, self.prev_p) = (t, err, p);
        self.records += 1;
    }

    /// The figures of lane `r` from the records so far.
    pub fn finish(&self, r: usize) -> JointMetrics {
        if self.records == 0 {
            return JointMetrics::NAN;
        }
        let (steady_state_error, peak_torque, iae) = (self.prev_err[r], self.peak_torque[r], self.iae[r]);
        let nan = f64::NAN;
        if self.inv_step[r].is_infinite() {
            // d = 0: the joint starts on its target
            let overshoot_percent = 0.0;
            return JointMetrics {
                rise_time: nan,
                settling_time: nan,
                overshoot_percent,
                steady_state_error,
                peak_torque,
                iae,
            };
        }
        let [ta, a] = [self.outside[0][r], self.outside[1][r]];
        let [tb, b] = [self.after_outside[0][r], self.after_outside[1][r]];
        let settling_time = if ta.is_nan() {
            0.0
        } else if tb.is_nan() {
            // the last record is outside the band
            nan
        } else {
            // interpolate where the response enters the band for the last time
            let w = if a > b { (a - SETTLING_BAND) / (a - b) } else { 1.0 };
            ta + w * (tb - ta) - self.t0
        };
        JointMetrics {
            rise_time: self.crossings[1][r] - self.crossings[0][r],
            settling_time,
            overshoot_percent: 100.0 * self.overshoot[r],
            steady_state_error,
            peak_torque,
            iae,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order step 1 - e^{-t}: rise time ln 9, 2 % settling time ln 50, no overshoot.
    #[test]
    fn first_order_step_has_its_closed_form_figures() {
        let t: Vec<f64> = (0..=20000).map(|k| k as f64 * 1e-3).collect();
        let theta: Vec<f64> = t.iter().map(|&s| 1.0 - (-s).exp()).collect();
        let tau = vec![0.5; t.len()];
        let m = joint_metrics(&t, &theta, &tau, 1, 0, 1.0);
        assert!((m.rise_time - 9f64.ln()).abs() < 1e-6, "{m:?}");
        assert!((m.settling_time - 50f64.ln()).abs() < 1e-6, "{m:?}");
        assert_eq!(m.overshoot_percent, 0.0);
        assert!((m.steady_state_error - (-20f64).exp()).abs() < 1e-12);
        assert!((m.iae - (1.0 - (-20f64).exp())).abs() < 1e-6);
        assert_eq!(m.peak_torque, 0.5);
    }

    /// An underdamped step 1 - e^{-zeta w t}(cos + ...) overshoots by exp(-pi zeta / sqrt(1 - zeta^2)).
    #[test]
    fn underdamped_overshoot_matches_the_closed_form() {
        let (zeta, w): (f64, f64) = (0.3, 2.0);
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=30000).map(|k| k as f64 * 1e-3).collect();
        let theta: Vec<f64> = t
            .iter()
            .map(|&s| 1.0 - (-zeta * w * s).exp() * ((wd * s).cos() + zeta * w / wd * (wd * s).sin()))
            .collect();
        let m = joint_metrics(&t, &theta, &vec![0.0; t.len()], 1, 0, 1.0);
        let expected = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((m.overshoot_percent - expected).abs() < 1e-3, "{m:?} vs {expected}");
    }

    /// A joint that starts on its target up to rounding has no step response: the same
    /// figures as one that starts on it exactly, not round-off divided by round-off.
    #[test]
    fn a_step_within_rounding_of_zero_is_no_step() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 1e-2).collect();
        let target = 0.7;
        let wobble = |s: f64| 1e-9 * (10.0 * s).sin();
        for start in [target, target * (1.0 + 1e-14), target - 4e-16] {
            let theta: Vec<f64> = t.iter().map(|&s| if s == 0.0 { start } else { target + wobble(s) }).collect();
            let m = joint_metrics(&t, &theta, &vec![0.0; t.len()], 1, 0, target);
            assert_eq!(m.overshoot_percent, 0.0, "start {start}: {m:?}");
            assert!(m.rise_time.is_nan() && m.settling_time.is_nan(), "start {start}: {m:?}");
        }
        // a step just above the resolution is measured as a step
        let start = target - 1e-8;
        let theta: Vec<f64> = t.iter().map(|&s| if s == 0.0 { start } else { target }).collect();
        let m = joint_metrics(&t, &theta, &vec![0.0; t.len()], 1, 0, target);
        // (the interpolated crossings of 10 %, 90 % and the 2 % band within the first record interval)
        assert!((m.rise_time - 0.008).abs() < 1e-12 && (m.settling_time - 0.0098).abs() < 1e-12, "{m:?}");
        assert_eq!(m.overshoot_percent, 0.0);
    }

    #[test]
    fn a_run_ending_outside_the_band_has_no_settling_time() {
        let t = [0.0, 1.0, 2.0];
        let m = joint_metrics(&t, &[0.0, 0.5, 0.7], &[0.0; 3], 1, 0, 1.0);
        assert!(m.settling_time.is_nan());
        assert!((m.steady_state_error - 0.3).abs() < 1e-15);
    }
}

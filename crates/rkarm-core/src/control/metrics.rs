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
//! NaN and the overshoot is 0.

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

/// Metrics of joint `i` of an n-joint record: `t` (m), `theta` and `tau`
/// time-major (m x n), `target` the final reference value of the joint.
pub fn joint_metrics(t: &[f64], theta: &[f64], tau: &[f64], n: usize, i: usize, target: f64) -> JointMetrics {
    let mut acc = MetricsAccumulator::new(target);
    for (k, &tk) in t.iter().enumerate() {
        acc.push(tk, theta[k * n + i], tau[k * n + i]);
    }
    acc.finish()
}

/// The figures of [`joint_metrics`] built record by record, so that a run
/// needs no stored trajectory for them (a batch keeps only this).
#[derive(Debug, Clone, Copy)]
pub struct MetricsAccumulator {
    target: f64,
    records: u64,
    t0: f64,
    q0: f64,
    /// 1 / d, d = target - q0 (the step).
    inv_step: f64,
    /// The previous record: t, |target - q|, progress p = (q - q0) / d.
    prev: (f64, f64, f64),
    peak_torque: f64,
    iae: f64,
    overshoot: f64,
    /// Where p first reached 0.1 and 0.9 (NaN until it does).
    crossings: [f64; 2],
    /// The last record outside the settling band (t, |p - 1|), and the one after it.
    last_outside: Option<(f64, f64)>,
    after_outside: Option<(f64, f64)>,
}

const RISE_LEVELS: [f64; 2] = [0.1, 0.9];

impl MetricsAccumulator {
    pub fn new(target: f64) -> MetricsAccumulator {
        MetricsAccumulator {
            target,
            records: 0,
            t0: f64::NAN,
            q0: f64::NAN,
            inv_step: f64::NAN,
            prev: (f64::NAN, f64::NAN, f64::NAN),
            peak_torque: 0.0,
            iae: 0.0,
            overshoot: 0.0,
            crossings: [f64::NAN; 2],
            last_outside: None,
            after_outside: None,
        }
    }

    /// Add the record (t, theta, tau) of the joint; times increase.
    #[inline]
    pub fn push(&mut self, t: f64, q: f64, tau: f64) {
        if self.records == 0 {
            (self.t0, self.q0) = (t, q);
            self.inv_step = 1.0 / (self.target - q);
        }
        let err = (self.target - q).abs();
        let p = (q - self.q0) * self.inv_step;
        self.peak_torque = self.peak_torque.max(tau.abs());
        self.overshoot = self.overshoot.max(p - 1.0);
        if self.records > 0 {
            let (tp, errp, pp) = self.prev;
            self.iae += 0.5 * (t - tp) * (err + errp);
            for (crossing, level) in self.crossings.iter_mut().zip(RISE_LEVELS) {
                if crossing.is_nan() && p >= level {
                    // linear interpolation between the records around the crossing
                    let w = if p > pp { (level - pp) / (p - pp) } else { 1.0 };
                    *crossing = tp + w * (t - tp);
                }
            }
        }
        let off = (p - 1.0).abs();
        if off > SETTLING_BAND {
            (self.last_outside, self.after_outside) = (Some((t, off)), None);
        } else if self.last_outside.is_some() && self.after_outside.is_none() {
            self.after_outside = Some((t, off));
        }
        self.prev = (t, err, p);
        self.records += 1;
    }

    /// The figures of the records so far.
    pub fn finish(&self) -> JointMetrics {
        if self.records == 0 {
            return JointMetrics::NAN;
        }
        let (_, steady_state_error, _) = self.prev;
        let (peak_torque, iae) = (self.peak_torque, self.iae);
        if self.inv_step.is_infinite() {
            // d = 0: the joint starts on its target
            let nan = f64::NAN;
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
        let settling_time = match (self.last_outside, self.after_outside) {
            (None, _) => 0.0,
            // the last record is outside the band
            (Some(_), None) => f64::NAN,
            (Some((ta, a)), Some((tb, b))) => {
                // interpolate where the response enters the band for the last time
                let w = if a > b { (a - SETTLING_BAND) / (a - b) } else { 1.0 };
                ta + w * (tb - ta) - self.t0
            }
        };
        JointMetrics {
            rise_time: self.crossings[1] - self.crossings[0],
            settling_time,
            overshoot_percent: 100.0 * self.overshoot,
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

    #[test]
    fn a_run_ending_outside_the_band_has_no_settling_time() {
        let t = [0.0, 1.0, 2.0];
        let m = joint_metrics(&t, &[0.0, 0.5, 0.7], &[0.0; 3], 1, 0, 1.0);
        assert!(m.settling_time.is_nan());
        assert!((m.steady_state_error - 0.3).abs() < 1e-15);
    }
}

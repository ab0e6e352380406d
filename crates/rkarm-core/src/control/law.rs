//! The control laws, each a documented map from (t, x, theta, theta') to the
//! applied generalized forces tau (conjugate to the absolute angles, the
//! chain's convention). e = theta_d - theta, e' = theta_d' - theta', and x is
//! the integral of e (the closed loop's first n states).

use super::reference::Reference;
use crate::error::{CoreError, Result};
use crate::models::{Lanes, PlanarChain, Real};

/// Per-joint gain vectors (length n each), in `f64`, or in [`Lanes`] for a
/// pack of runs evaluated together (see [`Law::pack`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Law<T = f64> {
    /// Baccouch & Sun (2024), section 5: tau_hat = Kp e + Kd e' + Ki x is the
    /// commanded joint acceleration correction, theta'' = -M^-1 (c + G) + tau_hat,
    /// so the applied torque is tau = M(theta) tau_hat. (The paper writes
    /// -Kd theta' for a constant target; e' = -theta' there.)
    PaperPid { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// A conventional PID on torque: tau = Kp e + Kd e' + Ki x.
    Pid { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// PD with gravity compensation: tau = Kp e + Kd e' + G(theta).
    PdGravity { kp: Vec<T>, kd: Vec<T> },
    /// Computed torque: tau = M(theta) (theta_d'' + Kd e' + Kp e + Ki x) + c + G,
    /// by the O(n) inverse dynamics of the controller's model.
    ComputedTorque { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// Sliding mode (variable structure) with a boundary layer: per joint the
    /// surface s = e' + lambda e, and theta''_cmd = theta_d'' + lambda e' +
    /// k sat(s / phi), applied through the controller's model:
    /// tau = M(theta) theta''_cmd + c + G (the equivalent control plus the
    /// switching part). sat is the saturation; phi = 0 is the sign function
    /// (chattering). On the nominal model s' = -k sat(s/phi); with model
    /// error k must dominate the error's acceleration.
    SlidingMode { lambda: Vec<T>, k: Vec<T>, phi: Vec<T> },
}

impl<T> Law<T> {
    pub fn name(&self) -> &'static str {
        match self {
            Law::PaperPid { .. } => "paper-pid",
            Law::Pid { .. } => "pid",
            Law::PdGravity { .. } => "pd-gravity",
            Law::ComputedTorque { .. } => "computed-torque",
            Law::SlidingMode { .. } => "sliding-mode",
        }
    }

    /// Replace the gain vector `name` (`kp`, `kd`, `ki`; `lambda`, `k`, `phi`
    /// for sliding mode); an error names the law's gains if it has no such
    /// one. The values are checked where every law is: [`Controller::validate`].
    pub fn set_gain(&mut self, name: &str, values: Vec<T>) -> Result<()> {
        let kind = self.name();
        let slot = match (self, name) {
            (Law::PaperPid { kp, .. } | Law::Pid { kp, .. } | Law::ComputedTorque { kp, .. }, "kp") => kp,
            (Law::PaperPid { kd, .. } | Law::Pid { kd, .. } | Law::ComputedTorque { kd, .. }, "kd") => kd,
            (Law::PaperPid { ki, .. } | Law::Pid { ki, .. } | Law::ComputedTorque { ki, .. }, "ki") => ki,
            (Law::PdGravity { kp, .. }, "kp") => kp,
            (Law::PdGravity { kd, .. }, "kd") => kd,
            (Law::SlidingMode { lambda, .. }, "lambda") => lambda,
            (Law::SlidingMode { k, .. }, "k") => k,
            (Law::SlidingMode { phi, .. }, "phi") => phi,
            (law, _) => {
                let names: Vec<&str> = law.gains().iter().map(|(full, _)| &full["controller.".len()..]).collect();
                return Err(CoreError::invalid(
                    &format!("controller.{name}"),
                    format!("the law '{kind}' has no such gain; its gains are {}", names.join(", ")),
                ));
            }
        };
        *slot = values;
        Ok(())
    }

    fn gains(&self) -> Vec<(&'static str, &[T])> {
        match self {
            Law::PaperPid { kp, kd, ki } | Law::Pid { kp, kd, ki } | Law::ComputedTorque { kp, kd, ki } => {
                vec![("controller.kp", kp), ("controller.kd", kd), ("controller.ki", ki)]
            }
            Law::PdGravity { kp, kd } => vec![("controller.kp", kp), ("controller.kd", kd)],
            Law::SlidingMode { lambda, k, phi } => {
                vec![("controller.lambda", lambda), ("controller.k", k), ("controller.phi", phi)]
            }
        }
    }
}

/// A law, its reference, and the options every law shares.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    pub law: Law,
    pub reference: Reference,
    /// |tau_i| <= limit_i (applied torque, after the law); None: unlimited.
    pub torque_limit: Option<Vec<f64>>,
    /// Sampled-and-held control at this period; None: continuous (the law
    /// evaluated at every stage of every step).
    pub period: Option<f64>,
    /// The model the controller believes in (M, c, G); None: the plant itself.
    pub model: Option<PlanarChain>,
}

impl Controller {
    /// A continuous, unlimited controller on the nominal model.
    pub fn new(law: Law, reference: Reference) -> Controller {
        Controller { law, reference, torque_limit: None, period: None, model: None }
    }

    /// Every vector of length n and finite; limits > 0; period > 0.
    pub fn validate(&self, n: usize) -> Result<()> {
        for (name, g) in self.law.gains() {
            check(name, g, n, |x| x.is_finite(), "finite")?;
        }
        if let Law::SlidingMode { phi, .. } = &self.law {
            check("controller.phi", phi, n, |x| x >= 0.0, ">= 0 (0 is the sign function)")?;
        }
        self.reference.validate(n)?;
        if let Some(lim) = &self.torque_limit {
            check("controller.torque_limit", lim, n, |x| x > 0.0 && !x.is_nan(), "> 0 (inf for no limit)")?;
        }
        if let Some(p) = self.period {
            if !(p.is_finite() && p > 0.0) {
                return Err(CoreError::invalid("controller.period", format!("must be a finite time > 0, got {p}")));
            }
        }
        if let Some(m) = &self.model {
            if m.n() != n {
                return Err(CoreError::invalid("controller.model", format!("has {} links but the arm has {n}", m.n())));
            }
        }
        Ok(())
    }
}

fn check(name: &str, v: &[f64], n: usize, ok: impl Fn(f64) -> bool, what: &str) -> Result<()> {
    if v.len() != n {
        return Err(CoreError::invalid(name, format!("expected {n} entries (one per joint), found {}", v.len())));
    }
    match v.iter().position(|&x| !ok(x)) {
        Some(i) => Err(CoreError::invalid(name, format!("entry {i} is {}; entries must be {what}", v[i]))),
        None => Ok(()),
    }
}

/// Scratch space of one law evaluation (no allocation per call): the
/// reference at t and the law's work vectors.
#[derive(Debug, Clone)]
pub(crate) struct LawScratch<T = f64> {
    pub qd: Vec<T>,
    pub dqd: Vec<T>,
    pub ddqd: Vec<T>,
    pub v: Vec<T>,
    pub zeros: Vec<T>,
    pub g: Vec<T>,
    /// The inverse dynamics' joint accelerations.
    pub acc: Vec<[T; 2]>,
}

impl<T: Real> LawScratch<T> {
    pub fn new(n: usize) -> LawScratch<T> {
        let z = vec![T::splat(0.0); n];
        LawScratch {
            qd: z.clone(),
            dqd: z.clone(),
            ddqd: z.clone(),
            v: z.clone(),
            zeros: z.clone(),
            g: z,
            acc: vec![[T::splat(0.0); 2]; n],
        }
    }
}

impl Law {
    /// The laws of N runs of the same kind as one law over [`Lanes`] (None
    /// if the kinds or the numbers of joints differ).
    pub fn pack<const N: usize>(laws: &[&Law; N]) -> Option<Law<Lanes<N>>> {
        let first = laws[0];
        let n = first.gains().first().map_or(0, |(_, g)| g.len());
        let same = laws.iter().all(|l| {
            std::mem::discriminant(*l) == std::mem::discriminant(first) && l.gains().iter().all(|(_, g)| g.len() == n)
        });
        if !same {
            return None;
        }
        // gain vector j of every run, joint by joint, into lanes
        let gains: [Vec<(&str, &[f64])>; N] = std::array::from_fn(|r| laws[r].gains());
        let column =
            |j: usize| -> Vec<Lanes<N>> { (0..n).map(|i| Lanes(std::array::from_fn(|r| gains[r][j].1[i]))).collect() };
        Some(match first {
            Law::PaperPid { .. } => Law::PaperPid { kp: column(0), kd: column(1), ki: column(2) },
            Law::Pid { .. } => Law::Pid { kp: column(0), kd: column(1), ki: column(2) },
            Law::PdGravity { .. } => Law::PdGravity { kp: column(0), kd: column(1) },
            Law::ComputedTorque { .. } => Law::ComputedTorque { kp: column(0), kd: column(1), ki: column(2) },
            Law::SlidingMode { .. } => Law::SlidingMode { lambda: column(0), k: column(1), phi: column(2) },
        })
    }
}

impl<T: Real> Law<T> {
    /// The law's torque tau (before limits) and, for the paper's PID,
    /// tau_hat (left as it is by the other laws), at (x, theta, theta') with the
    /// reference at t in `s` and `trig[k] = [cos, sin] theta_k`, using the
    /// controller's `model`. Every slice has length n.
    // the laws index gains, reference and state together: plain index loops read best
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    #[inline(always)]
    pub(crate) fn torque(
        &self,
        model: &PlanarChain,
        trig: &[[T; 2]],
        x: &[T],
        theta: &[T],
        dtheta: &[T],
        tau: &mut [T],
        tau_hat: &mut [T],
        s: &mut LawScratch<T>,
    ) {
        let n = theta.len();
        match self {
            Law::PaperPid { .. } => {
                self.torque_hat(x, theta, dtheta, tau_hat, s);
                // M tau_hat = ID(theta, 0, tau_hat) - G(theta)
                model.inverse_dynamics_loaded(trig, &s.zeros, tau_hat, tau, &mut s.acc);
                model.gravity_loaded(trig, &mut s.g);
                for (t, g) in tau.iter_mut().zip(&s.g) {
                    *t -= *g;
                }
            }
            Law::Pid { kp, kd, ki } => {
                for i in 0..n {
                    tau[i] = ki[i].mul_add(x[i], pd(kp[i], kd[i], i, s, theta, dtheta));
                }
            }
            Law::PdGravity { kp, kd } => {
                model.gravity_loaded(trig, &mut s.g);
                for i in 0..n {
                    tau[i] = pd(kp[i], kd[i], i, s, theta, dtheta) + s.g[i];
                }
            }
            Law::ComputedTorque { kp, kd, ki } => {
                for i in 0..n {
                    let v = s.ddqd[i] + ki[i].mul_add(x[i], pd(kp[i], kd[i], i, s, theta, dtheta));
                    s.v[i] = v;
                }
                model.inverse_dynamics_loaded(trig, dtheta, &s.v, tau, &mut s.acc);
            }
            Law::SlidingMode { lambda, k, phi } => {
                for i in 0..n {
                    let (e, de) = (s.qd[i] - theta[i], s.dqd[i] - dtheta[i]);
                    let surface = lambda[i].mul_add(e, de);
                    s.v[i] = k[i].mul_add(surface.saturate(phi[i]), lambda[i].mul_add(de, s.ddqd[i]));
                }
                model.inverse_dynamics_loaded(trig, dtheta, &s.v, tau, &mut s.acc);
            }
        }
    }

    /// The paper's PID only: tau_hat = Kp e + Kd e' + Ki x (the reference in `s`).
    #[inline(always)]
    pub(crate) fn torque_hat(&self, x: &[T], theta: &[T], dtheta: &[T], tau_hat: &mut [T], s: &LawScratch<T>) {
        if let Law::PaperPid { kp, kd, ki } = self {
            for i in 0..theta.len() {
                tau_hat[i] = ki[i].mul_add(x[i], pd(kp[i], kd[i], i, s, theta, dtheta));
            }
        }
    }
}

/// Kp e + Kd e' of joint i (a function, not a closure, so that it inlines
/// into the SIMD kernels and takes their instruction set).
#[inline(always)]
fn pd<T: Real>(kp: T, kd: T, i: usize, s: &LawScratch<T>, theta: &[T], dtheta: &[T]) -> T {
    kp.mul_add(s.qd[i] - theta[i], kd * (s.dqd[i] - dtheta[i]))
}

/// |tau_i| <= limit_i, in place.
#[inline(always)]
pub(crate) fn apply_limit<T: Real>(tau: &mut [T], limit: &[T]) {
    for (t, l) in tau.iter_mut().zip(limit) {
        *t = t.clamp_abs(*l);
    }
}

//! The control laws, each a documented map from (t, x, theta, theta') to the
//! applied generalized forces tau (conjugate to the absolute angles, the
//! chain's convention). e = theta_d - theta, e' = theta_d' - theta', and x is
//! the integral of e (the closed loop's first n states).

use super::reference::Reference;
use crate::error::{CoreError, Result};
use crate::models::{ArmModel, Lanes, PlanarChain, Real};

/// How the entries of a gain vector are checked ([`Controller::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainRule {
    Finite,
    /// Finite and >= 0.
    NonNegative,
}

impl GainRule {
    pub fn holds(self, x: f64) -> bool {
        match self {
            GainRule::Finite => x.is_finite(),
            GainRule::NonNegative => x.is_finite() && x >= 0.0,
        }
    }

    /// What an entry must be, for error messages.
    pub fn describe(self) -> &'static str {
        match self {
            GainRule::Finite => "finite",
            GainRule::NonNegative => "finite and >= 0",
        }
    }
}

/// One gain vector of a law: its name (the scenario key `controller.<name>`),
/// its rule, whether leaving it out means zeros, and what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GainSpec {
    pub name: &'static str,
    pub rule: GainRule,
    /// Left out, it is zero on every joint (an integral gain); otherwise it is required.
    pub zero_if_absent: bool,
    pub doc: &'static str,
}

/// A control law as users name it: the one description of its gains that the
/// binding, the Python controllers, the scenario schema and the batches read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LawSpec {
    pub name: &'static str,
    /// In the order of the [`Law`] variant's fields.
    pub gains: &'static [GainSpec],
    /// The law's formula, with its source.
    pub doc: &'static str,
}

const KP: GainSpec =
    GainSpec { name: "kp", rule: GainRule::Finite, zero_if_absent: false, doc: "proportional gain (on e)" };
const KD: GainSpec =
    GainSpec { name: "kd", rule: GainRule::Finite, zero_if_absent: false, doc: "derivative gain (on e')" };
const KI: GainSpec = GainSpec {
    name: "ki",
    rule: GainRule::Finite,
    zero_if_absent: true,
    doc: "integral gain (on x, the integral of e); zeros if left out",
};
const PID_GAINS: &[GainSpec] = &[KP, KD, KI];

/// Every law, in the order of [`Law`]'s variants.
pub const LAWS: [LawSpec; 5] = [
    LawSpec {
        name: "paper-pid",
        gains: PID_GAINS,
        doc: "Baccouch & Sun (2024), section 5: tau_hat = Kp e + Kd e' + Ki x is the commanded joint \
              acceleration correction, theta'' = -M^-1 (c + G) + tau_hat, so the applied torque is \
              tau = M(theta) tau_hat. (The paper writes -Kd theta' for a constant target; e' = -theta' there.)",
    },
    LawSpec { name: "pid", gains: PID_GAINS, doc: "A conventional PID on torque: tau = Kp e + Kd e' + Ki x." },
    LawSpec {
        name: "pd-gravity",
        gains: &[KP, KD],
        doc: "PD with gravity compensation: tau = Kp e + Kd e' + G(theta).",
    },
    LawSpec {
        name: "computed-torque",
        gains: PID_GAINS,
        doc: "Computed torque: tau = M(theta) (theta_d'' + Kd e' + Kp e + Ki x) + c + G, by the O(n) \
              inverse dynamics of the controller's model.",
    },
    LawSpec {
        name: "sliding-mode",
        gains: &[
            GainSpec {
                name: "lambda",
                rule: GainRule::Finite,
                zero_if_absent: false,
                doc: "slope of the sliding surface s = e' + lambda e (1/s)",
            },
            GainSpec {
                name: "k",
                rule: GainRule::Finite,
                zero_if_absent: false,
                doc: "switching gain (rad/s^2): on the nominal model s' = -k sat(s/phi)",
            },
            GainSpec {
                name: "phi",
                rule: GainRule::NonNegative,
                zero_if_absent: false,
                doc: "boundary-layer width (rad/s); 0 is the sign function (chattering)",
            },
        ],
        doc: "Sliding mode (variable structure) with a boundary layer, after Slotine & Li, Applied Nonlinear \
              Control, ch. 7: per joint the surface s = e' + lambda e, and theta''_cmd = theta_d'' + lambda e' + \
              k sat(s / phi), applied through the controller's model: tau = M(theta) theta''_cmd + c + G (the \
              equivalent control plus the switching part). sat is the saturation; phi = 0 is the sign function \
              (chattering). On the nominal model s' = -k sat(s/phi); with model error k must dominate the \
              error's acceleration.",
    },
];

impl LawSpec {
    /// The law named `name`; an error lists the laws.
    pub fn find(name: &str) -> Result<&'static LawSpec> {
        LAWS.iter().find(|l| l.name == name).ok_or_else(|| {
            let names: Vec<String> = LAWS.iter().map(|l| format!("'{}'", l.name)).collect();
            CoreError::invalid("controller.law", format!("'{name}' is not one of {}", names.join(", ")))
        })
    }

    /// "kp, kd, ki"
    pub fn gain_names(&self) -> String {
        self.gains.iter().map(|g| g.name).collect::<Vec<_>>().join(", ")
    }

    fn position(&self, gain: &str) -> Result<usize> {
        self.gains.iter().position(|g| g.name == gain).ok_or_else(|| {
            CoreError::invalid(
                &format!("controller.{gain}"),
                format!("the law '{}' has no such gain; its gains are {}", self.name, self.gain_names()),
            )
        })
    }
}

/// Per-joint gain vectors (length n each), in `f64`, or in [`Lanes`] for a
/// pack of runs evaluated together (see [`Law::pack`]). Each variant's
/// formula, gains and rules are its entry in [`LAWS`]; e = theta_d - theta.
#[derive(Debug, Clone, PartialEq)]
pub enum Law<T = f64> {
    /// [`LAWS`]`[0]`, the 2024 paper's PID: tau = M(theta) (Kp e + Kd e' + Ki x).
    PaperPid { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// [`LAWS`]`[1]`: tau = Kp e + Kd e' + Ki x.
    Pid { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// [`LAWS`]`[2]`: tau = Kp e + Kd e' + G(theta).
    PdGravity { kp: Vec<T>, kd: Vec<T> },
    /// [`LAWS`]`[3]`: tau = M(theta) (theta_d'' + Kd e' + Kp e + Ki x) + c + G.
    ComputedTorque { kp: Vec<T>, kd: Vec<T>, ki: Vec<T> },
    /// [`LAWS`]`[4]`: tau = M(theta) (theta_d'' + lambda e' + k sat(s / phi)) + c + G, s = e' + lambda e.
    SlidingMode { lambda: Vec<T>, k: Vec<T>, phi: Vec<T> },
    /// A user's law behind a C function pointer ([`CompiledLaw`], [`COMPILED_LAW`]).
    Compiled(CompiledLaw),
}

/// The registry entry of a compiled law: no gains (its parameters are its
/// own), and not in [`LAWS`], since no scenario file can name one.
pub static COMPILED_LAW: LawSpec = LawSpec {
    name: "compiled",
    gains: &[],
    doc: "a user's law(t, s, tau, p) behind a C function pointer, s = [theta, theta', theta_d, theta_d', \
          theta_d'', x] (6n values), tau the n generalized forces, p its parameters",
};

/// `law(t, s, tau, p)`: the C signature of a compiled right-hand side
/// ([`crate::integrate::compiled::RhsFn`]), with s = [theta, theta',
/// theta_d, theta_d', theta_d'', x] (6n values) and tau the n generalized
/// forces, in the arm's coordinates as the other laws give them.
#[derive(Debug, Clone)]
pub struct CompiledLaw {
    fun: crate::integrate::compiled::RhsFn,
    /// One parameter vector per lane (a single run has one; a pack one per run).
    params: Vec<Vec<f64>>,
}

impl PartialEq for CompiledLaw {
    fn eq(&self, other: &CompiledLaw) -> bool {
        // the same function (by address) with the same parameters
        self.fun as usize == other.fun as usize && self.params == other.params
    }
}

impl CompiledLaw {
    /// The law `fun` with parameters `params`.
    ///
    /// # Safety
    /// As [`crate::integrate::compiled::CompiledSystem::new`]: `fun` has the
    /// C signature, reads 6n values of s and `params.len()` of p, writes n of
    /// tau, and may be called from any thread.
    pub unsafe fn new(fun: crate::integrate::compiled::RhsFn, params: Vec<f64>) -> Result<CompiledLaw> {
        if let Some(i) = params.iter().position(|p| !p.is_finite()) {
            return Err(CoreError::invalid(
                "params",
                format!("p[{i}] is {}; every parameter must be finite", params[i]),
            ));
        }
        Ok(CompiledLaw { fun, params: vec![params] })
    }

    /// Lane r's torque from the inputs at the front of `flat` (`k` vectors of n values, then n
    /// for tau).
    #[inline]
    pub(crate) fn call(&self, t: f64, r: usize, flat: &mut [f64], k: usize, n: usize) {
        let (inputs, tau) = flat.split_at_mut(k * n);
        // SAFETY: `new`'s contract; inputs hold kn values, tau n, params its own
        unsafe { (self.fun)(t, inputs.as_ptr(), tau.as_mut_ptr(), self.params[r].as_ptr()) }
    }

    /// The same function's calls of N runs as one, each lane with its run's parameters (None if
    /// the functions differ).
    pub(crate) fn pack(calls: &[&CompiledLaw]) -> Option<CompiledLaw> {
        let fun = calls.first()?.fun;
        let mut params = Vec::with_capacity(calls.len());
        for c in calls {
            if c.fun as usize != fun as usize {
                return None;
            }
            params.extend(c.params.iter().cloned());
        }
        Some(CompiledLaw { fun, params })
    }

    /// Whether `other` calls the same function (whatever its parameters).
    pub(crate) fn same_function(&self, other: &CompiledLaw) -> bool {
        self.fun as usize == other.fun as usize
    }
}

impl<T> Law<T> {
    /// The law's entry in [`LAWS`].
    pub fn spec(&self) -> &'static LawSpec {
        &LAWS[match self {
            Law::PaperPid { .. } => 0,
            Law::Pid { .. } => 1,
            Law::PdGravity { .. } => 2,
            Law::ComputedTorque { .. } => 3,
            Law::SlidingMode { .. } => 4,
            Law::Compiled(_) => return &COMPILED_LAW,
        }]
    }

    pub fn name(&self) -> &'static str {
        self.spec().name
    }

    /// The law `spec` with its gain vectors in the spec's order (as many as it has gains).
    fn from_spec(spec: &LawSpec, gains: Vec<Vec<T>>) -> Law<T> {
        let mut g = gains.into_iter();
        let mut next = || g.next().expect("one vector per gain of the law");
        match spec.name {
            "paper-pid" => Law::PaperPid { kp: next(), kd: next(), ki: next() },
            "pid" => Law::Pid { kp: next(), kd: next(), ki: next() },
            "pd-gravity" => Law::PdGravity { kp: next(), kd: next() },
            "computed-torque" => Law::ComputedTorque { kp: next(), kd: next(), ki: next() },
            "sliding-mode" => Law::SlidingMode { lambda: next(), k: next(), phi: next() },
            other => unreachable!("the law '{other}' is in LAWS but not in Law"),
        }
    }

    /// The gain vectors in the order of [`Law::spec`]'s gains.
    pub fn gains(&self) -> Vec<&[T]> {
        match self {
            Law::PaperPid { kp, kd, ki } | Law::Pid { kp, kd, ki } | Law::ComputedTorque { kp, kd, ki } => {
                vec![kp, kd, ki]
            }
            Law::PdGravity { kp, kd } => vec![kp, kd],
            Law::SlidingMode { lambda, k, phi } => vec![lambda, k, phi],
            Law::Compiled(_) => vec![],
        }
    }

    fn gains_mut(&mut self) -> Vec<&mut Vec<T>> {
        match self {
            Law::PaperPid { kp, kd, ki } | Law::Pid { kp, kd, ki } | Law::ComputedTorque { kp, kd, ki } => {
                vec![kp, kd, ki]
            }
            Law::PdGravity { kp, kd } => vec![kp, kd],
            Law::SlidingMode { lambda, k, phi } => vec![lambda, k, phi],
            Law::Compiled(_) => vec![],
        }
    }

    /// Replace the gain vector `name` (one of the spec's gains); an error
    /// names the law's gains if it has no such one. The values are checked
    /// where every law is: [`Controller::validate`].
    pub fn set_gain(&mut self, name: &str, values: Vec<T>) -> Result<()> {
        let i = self.spec().position(name)?;
        *self.gains_mut().swap_remove(i) = values;
        Ok(())
    }
}

impl Law {
    /// The law named `law` of n joints from its gains by name: every gain the
    /// law requires, no other (one left out that may be is zero on every
    /// joint). The lengths and values are checked by [`Controller::validate`].
    pub fn from_gains(law: &str, gains: impl IntoIterator<Item = (String, Vec<f64>)>, n: usize) -> Result<Law> {
        let spec = LawSpec::find(law)?;
        let mut given: Vec<Option<Vec<f64>>> = vec![None; spec.gains.len()];
        for (name, values) in gains {
            let i = spec.position(&name).map_err(|_| {
                CoreError::invalid(
                    &format!("controller.{name}"),
                    format!("the law '{law}' takes only {}", spec.gain_names()),
                )
            })?;
            given[i] = Some(values);
        }
        let vectors = spec
            .gains
            .iter()
            .zip(given)
            .map(|(g, v)| match v {
                Some(v) => Ok(v),
                None if g.zero_if_absent => Ok(vec![0.0; n]),
                None => Err(CoreError::invalid(
                    &format!("controller.{}", g.name),
                    format!("missing; the law '{law}' needs {}", spec.gain_names()),
                )),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Law::from_spec(spec, vectors))
    }
}

/// A law, its reference, and the options every law shares.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller<M = PlanarChain> {
    pub law: Law,
    pub reference: Reference,
    /// |tau_i| <= limit_i (applied torque, after the law); None: unlimited.
    pub torque_limit: Option<Vec<f64>>,
    /// Sampled-and-held control at this period; None: continuous (the law
    /// evaluated at every stage of every step).
    pub period: Option<f64>,
    /// The model the controller believes in (M, c, G); None: the plant itself.
    pub model: Option<M>,
}

impl<M: ArmModel> Controller<M> {
    /// A continuous, unlimited controller on the nominal model.
    pub fn new(law: Law, reference: Reference) -> Controller<M> {
        Controller { law, reference, torque_limit: None, period: None, model: None }
    }

    /// Every vector of length n and finite; limits > 0; period > 0.
    pub fn validate(&self, n: usize) -> Result<()> {
        for (spec, g) in self.law.spec().gains.iter().zip(self.law.gains()) {
            check(&format!("controller.{}", spec.name), g, n, |x| spec.rule.holds(x), spec.rule.describe())?;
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
            if m.dof() != n {
                return Err(CoreError::invalid(
                    "controller.model",
                    format!("has {} joints but the arm has {n}", m.dof()),
                ));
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
    /// The time of the reference (which a compiled law is given).
    pub t: f64,
    /// A compiled law's inputs and output, one lane at a time.
    pub flat: Vec<f64>,
    pub qd: Vec<T>,
    pub dqd: Vec<T>,
    pub ddqd: Vec<T>,
    pub v: Vec<T>,
    pub zeros: Vec<T>,
    pub g: Vec<T>,
}

impl<T: Real> LawScratch<T> {
    pub fn new(n: usize) -> LawScratch<T> {
        let z = vec![T::splat(0.0); n];
        LawScratch {
            t: 0.0,
            flat: vec![],
            qd: z.clone(),
            dqd: z.clone(),
            ddqd: z.clone(),
            v: z.clone(),
            zeros: z.clone(),
            g: z,
        }
    }
}

impl Law {
    /// The laws of N runs of the same kind as one law over [`Lanes`] (None
    /// if the kinds or the numbers of joints differ).
    pub fn pack<const N: usize>(laws: &[&Law; N]) -> Option<Law<Lanes<N>>> {
        let first = laws[0];
        if let Law::Compiled(_) = first {
            // one function, each lane with its run's parameters
            let calls: Option<Vec<&CompiledLaw>> =
                laws.iter().map(|l| if let Law::Compiled(c) = l { Some(c) } else { None }).collect();
            return CompiledLaw::pack(&calls?).map(Law::Compiled);
        }
        let n = first.gains().first().map_or(0, |g| g.len());
        let same = laws.iter().all(|l| l.spec() == first.spec() && l.gains().iter().all(|g| g.len() == n));
        if !same {
            return None;
        }
        // gain vector j of every run, joint by joint, into lanes
        let gains: [Vec<&[f64]>; N] = std::array::from_fn(|r| laws[r].gains());
        let column =
            |j: usize| -> Vec<Lanes<N>> { (0..n).map(|i| Lanes(std::array::from_fn(|r| gains[r][j][i]))).collect() };
        Some(Law::from_spec(first.spec(), (0..first.spec().gains.len()).map(column).collect()))
    }
}

impl<T: Real> Law<T> {
    /// The law's torque tau (before limits) and, for the paper's PID,
    /// tau_hat (left as it is by the other laws), at (x, theta, theta') with the
    /// reference at t in `s`, using the controller's `model` with its
    /// workspace `ws` loaded at theta. Every slice has length n.
    // the laws index gains, reference and state together: plain index loops read best
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    #[inline(always)]
    pub(crate) fn torque<M: ArmModel>(
        &self,
        model: &M,
        ws: &mut M::Workspace<T>,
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
                model.inverse_dynamics_loaded(&s.zeros, tau_hat, tau, ws);
                model.gravity_loaded(&mut s.g, ws);
                for (t, g) in tau.iter_mut().zip(&s.g) {
                    *t -= *g;
                }
            }
            Law::Pid { kp, kd, ki } => {
                for i in 0..n {
                    tau[i] = ki[i].mul_add(x[i], pd(kp[i], kd[i], i, s, theta, dtheta));
                }
            }
            Law::PdGravity { .. } => {
                model.gravity_loaded(&mut s.g, ws);
                self.pd_torque(theta, dtheta, tau, s);
                for (t, g) in tau.iter_mut().zip(&s.g) {
                    *t += *g;
                }
            }
            Law::ComputedTorque { kp, kd, ki } => {
                for i in 0..n {
                    let v = s.ddqd[i] + ki[i].mul_add(x[i], pd(kp[i], kd[i], i, s, theta, dtheta));
                    s.v[i] = v;
                }
                model.inverse_dynamics_loaded(dtheta, &s.v, tau, ws);
            }
            Law::SlidingMode { lambda, k, phi } => {
                for i in 0..n {
                    let (e, de) = (s.qd[i] - theta[i], s.dqd[i] - dtheta[i]);
                    let surface = lambda[i].mul_add(e, de);
                    s.v[i] = k[i].mul_add(surface.saturate(phi[i]), lambda[i].mul_add(de, s.ddqd[i]));
                }
                model.inverse_dynamics_loaded(dtheta, &s.v, tau, ws);
            }
            Law::Compiled(c) => {
                let flat = &mut s.flat;
                flat.resize(7 * n, 0.0);
                for r in 0..T::LANES {
                    let inputs = [theta, dtheta, &s.qd, &s.dqd, &s.ddqd, x];
                    for (k, v) in inputs.iter().enumerate() {
                        for i in 0..n {
                            flat[k * n + i] = v[i].lane(r);
                        }
                    }
                    c.call(s.t, r, flat, 6, n);
                    for i in 0..n {
                        tau[i].set_lane(r, flat[6 * n + i]);
                    }
                }
            }
        }
    }

    /// PD + gravity only: its torque without G(q), Kp e + Kd e', into `out`
    /// (the reference in `s`).
    #[inline(always)]
    pub(crate) fn pd_torque(&self, theta: &[T], dtheta: &[T], out: &mut [T], s: &LawScratch<T>) {
        if let Law::PdGravity { kp, kd } = self {
            for i in 0..theta.len() {
                out[i] = pd(kp[i], kd[i], i, s, theta, dtheta);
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

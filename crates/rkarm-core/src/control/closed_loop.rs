//! The arm under a controller as an [`OdeSystem`].
//!
//! State u = [x, theta, theta'] (length 3n), the 2024 paper's layout (its
//! u_i = x_i, u_{n+i} = theta_i, u_{2n+i} = theta'_i): x' = theta_d(t) - theta,
//! theta' = theta', theta'' = M^-1 (tau - c - G) of the plant with tau from
//! the controller (or the torque held by a sampled controller).
//!
//! The arm is any [`ArmModel`] (the planar chain by default). The arithmetic
//! of one evaluation lives in `LoopCore`, generic over [`Real`]:
//! [`Lanes<1>`] here, `Lanes<N>` for a pack of N runs in [`super::packs`],
//! so that a pack's lanes compute what the runs compute alone, fused
//! multiply-adds included (each hot method has a twin compiled for AVX2 and
//! FMA, used where the processor has them: [`has_fma`]). The model's
//! position-dependent work ([`ArmModel::load`]: the planar chain's sin and
//! cos) is done once per evaluation and shared by the law's model and the
//! plant where [`ArmModel::shares_loaded`] allows. An [`ExternalTorque`] of the
//! user's own, when given, acts on the plant besides the controller's torque.

use super::external::ExternalTorque;
use super::law::{apply_limit, Controller, Law, LawScratch};
use crate::error::{CoreError, Result};
use crate::integrate::system::OdeSystem;
use crate::models::lanes::{as_f64, as_f64_mut, as_lanes, as_lanes_mut, has_fma};
use crate::models::{ArmModel, Lanes, PlanarChain, Real};

/// Joint rates beyond this (rad/s) count as divergence: the run stops there
/// with a message and keeps what it computed.
pub const DEFAULT_MAX_RATE: f64 = 1e6;

/// One closed-loop evaluation's law, limits and scratch, for one run
/// (`T = f64`) or a pack of runs side by side.
#[derive(Debug, Clone)]
pub(crate) struct LoopCore<T: Real, M: ArmModel> {
    pub law: Law<T>,
    /// |tau_i| <= limit_i (None: unlimited).
    pub limit: Option<Vec<T>>,
    /// A law on the nominal model without limits that skips part of the work.
    pub shortcut: Shortcut,
    /// The reference at t (the caller loads it) and the law's work vectors.
    pub scratch: LawScratch<T>,
    /// The plant's workspace (the caller loads it); it serves the law's model too unless
    /// that has its own.
    pub ws: M::Workspace<T>,
    /// The law's model's own workspace, when the plant's does not serve it.
    pub model_ws: Option<M::Workspace<T>>,
    pub tau: Vec<T>,
    pub tau_hat: Vec<T>,
    /// A torque of the user's own on the plant (None: the plant's dynamics alone).
    pub external: Option<ExternalTorque>,
    /// The external torque at the last evaluation, and the plant's whole torque (applied + external).
    pub tau_ext: Vec<T>,
    total: Vec<T>,
    /// The external torque's inputs and output, one lane at a time.
    ext_flat: Vec<f64>,
}

impl<T: Real, M: ArmModel> LoopCore<T, M> {
    pub fn new(
        (plant, model): (&M, &M),
        law: Law<T>,
        limit: Option<Vec<T>>,
        shortcut: Shortcut,
        external: Option<ExternalTorque>,
    ) -> LoopCore<T, M> {
        let n = plant.dof();
        LoopCore {
            law,
            limit,
            shortcut,
            scratch: LawScratch::new(n),
            ws: plant.workspace(),
            model_ws: (!plant.shares_loaded(model)).then(|| model.workspace()),
            tau: vec![T::splat(0.0); n],
            // NaN unless the paper's PID, the only law that writes it
            tau_hat: vec![T::splat(f64::NAN); n],
            external,
            tau_ext: vec![T::splat(0.0); n],
            total: vec![T::splat(0.0); n],
            ext_flat: vec![],
        }
    }

    /// theta'' of the plant under the applied torque (`held`, else `self.tau`) and the external
    /// torque, if any (the caller has loaded the plant's workspace and the time).
    #[inline(always)]
    pub fn plant_accelerations(&mut self, plant: &M, theta: &[T], dtheta: &[T], held: Option<&[T]>, ddtheta: &mut [T]) {
        // Without an external torque, the forward dynamics reads the torque buffer itself: a
        // torque chosen between buffers, or copied into one, slows the packed kernels
        // (`examples/batch_timing.rs`, A/B). `held` is a constant at each call site, so one
        // forward dynamics is left in each kernel.
        match (&self.external, held) {
            (None, Some(h)) => plant.forward_dynamics_loaded(dtheta, h, ddtheta, &mut self.ws),
            (None, None) => plant.forward_dynamics_loaded(dtheta, &self.tau, ddtheta, &mut self.ws),
            (Some(_), _) => self.external_accelerations(plant, theta, dtheta, held, ddtheta),
        }
    }

    /// [`Self::plant_accelerations`] under an external torque (into `self.tau_ext`). Out of line,
    /// so that the kernels of runs without one stay as they are, with a twin compiled for AVX2
    /// and FMA as the kernels have (an out-of-line function does not inherit their instruction
    /// set); the arithmetic gives the same bits in either.
    #[inline(never)]
    fn external_accelerations(&mut self, plant: &M, theta: &[T], dtheta: &[T], held: Option<&[T]>, ddtheta: &mut [T]) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            unsafe { self.external_accelerations_fma(plant, theta, dtheta, held, ddtheta) };
            return;
        }
        self.external_accelerations_checked(plant, theta, dtheta, held, ddtheta);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn external_accelerations_fma(
        &mut self,
        plant: &M,
        theta: &[T],
        dtheta: &[T],
        held: Option<&[T]>,
        ddtheta: &mut [T],
    ) {
        self.external_accelerations_checked(plant, theta, dtheta, held, ddtheta);
    }

    #[inline(always)]
    fn external_accelerations_checked(
        &mut self,
        plant: &M,
        theta: &[T],
        dtheta: &[T],
        held: Option<&[T]>,
        ddtheta: &mut [T],
    ) {
        let Some(e) = &self.external else { return };
        e.torque(self.scratch.t, theta, dtheta, &mut self.tau_ext, &mut self.ext_flat);
        let applied = held.unwrap_or(&self.tau);
        for ((total, a), e) in self.total.iter_mut().zip(applied).zip(&self.tau_ext) {
            *total = *a + *e;
        }
        plant.forward_dynamics_loaded(dtheta, &self.total, ddtheta, &mut self.ws);
    }

    /// The applied torque (limited) into `self.tau`, tau_hat into `self.tau_hat`.
    #[inline(always)]
    pub fn command(&mut self, model: &M, x: &[T], theta: &[T], dtheta: &[T]) {
        let (tau, tau_hat) = (&mut self.tau, &mut self.tau_hat);
        let ws = self.model_ws.as_mut().unwrap_or(&mut self.ws);
        self.law.torque(model, ws, x, theta, dtheta, tau, tau_hat, &mut self.scratch);
        if let Some(lim) = &self.limit {
            apply_limit(&mut self.tau, lim);
        }
    }

    /// theta'' of the plant under continuous control, and the applied torque
    /// in `self.tau` (except on a [`Shortcut`], which never forms it).
    #[inline(always)]
    pub fn accelerations(&mut self, (plant, model): (&M, &M), x: &[T], theta: &[T], dtheta: &[T], ddtheta: &mut [T]) {
        match self.shortcut {
            Shortcut::PaperPid => {
                // theta'' = -M^-1 (c + G) + tau_hat: one O(n) pass, no M
                self.law.torque_hat(x, theta, dtheta, &mut self.tau_hat, &self.scratch);
                plant.forward_dynamics_loaded(dtheta, &self.scratch.zeros, ddtheta, &mut self.ws);
                for (a, th) in ddtheta.iter_mut().zip(&self.tau_hat) {
                    *a += *th;
                }
            }
            Shortcut::GravityCancelled => {
                // theta'' = M^-1 (Kp e + Kd e' - c): the law's G(q) and the plant's cancel
                let mut pd = std::mem::take(&mut self.scratch.v);
                self.law.pd_torque(theta, dtheta, &mut pd, &self.scratch);
                plant.forward_dynamics_gravity_cancelled_loaded(
                    dtheta,
                    &pd,
                    ddtheta,
                    &mut self.ws,
                    &mut self.scratch.g,
                );
                self.scratch.v = pd;
            }
            Shortcut::None => {
                self.command(model, x, theta, dtheta);
                self.plant_accelerations(plant, theta, dtheta, None, ddtheta);
            }
        }
    }
}

/// Work a law on the controller's nominal model (the plant itself) without
/// torque limits can skip, the same dynamics in exact arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shortcut {
    /// Every law: the applied torque, then the plant's forward dynamics.
    None,
    /// The paper's PID: theta'' = FD(tau = 0) + tau_hat (no mass matrix).
    PaperPid,
    /// PD + gravity: the forward dynamics of Kp e + Kd e' with gravity left
    /// out ([`ArmModel::forward_dynamics_gravity_cancelled_loaded`]).
    GravityCancelled,
}

impl Shortcut {
    /// The shortcut of `controller` on `plant`, if any (none under an external torque, which the
    /// shortcuts' algebra leaves out).
    fn of<M: ArmModel>(controller: &Controller<M>, plant: &M, external: bool) -> Shortcut {
        let nominal =
            !external && controller.torque_limit.is_none() && controller.model.as_ref().is_none_or(|m| m == plant);
        match controller.law {
            Law::PaperPid { .. } if nominal => Shortcut::PaperPid,
            Law::PdGravity { .. } if nominal => Shortcut::GravityCancelled,
            _ => Shortcut::None,
        }
    }
}

/// An arm (any [`ArmModel`], the planar chain by default) under a
/// [`Controller`], as an [`OdeSystem`] with state `[x, theta, theta']`.
#[derive(Debug, Clone)]
pub struct ClosedLoop<M: ArmModel = PlanarChain> {
    plant: M,
    controller: Controller<M>,
    /// The controller's model: `controller.model` or a copy of the plant.
    model: M,
    /// The applied torque, held by a sampled controller (None: continuous).
    held: Option<Vec<f64>>,
    max_rate: f64,
    core: LoopCore<Lanes<1>, M>,
    /// The processor has AVX2 and FMA: the hot methods run their twins compiled for them
    /// (decided once, here, not per evaluation).
    fma: bool,
}

impl<M: ArmModel> ClosedLoop<M> {
    pub fn new(plant: M, controller: Controller<M>) -> Result<ClosedLoop<M>> {
        controller.validate(plant.dof())?;
        let model = controller.model.clone().unwrap_or_else(|| plant.clone());
        let core = Self::core((&plant, &model), &controller, None);
        Ok(ClosedLoop { plant, controller, model, held: None, max_rate: DEFAULT_MAX_RATE, core, fma: has_fma() })
    }

    fn core(
        (plant, model): (&M, &M),
        controller: &Controller<M>,
        external: Option<ExternalTorque>,
    ) -> LoopCore<Lanes<1>, M> {
        let shortcut = Shortcut::of(controller, plant, external.is_some());
        let law = Law::pack::<1>(&[&controller.law]).expect("one law packs with itself");
        let limit = controller.torque_limit.as_ref().map(|l| as_lanes(l).to_vec());
        LoopCore::new((plant, model), law, limit, shortcut, external)
    }

    /// This loop with another law of the same plant, reference, limits,
    /// model and external torque (a batch's gain sets: one loop built, the
    /// others copied from it).
    pub fn with_law(&self, law: Law) -> Result<ClosedLoop<M>> {
        let controller = Controller { law, ..self.controller.clone() };
        let mut other = ClosedLoop::new(self.plant.clone(), controller)?.with_max_rate(self.max_rate);
        if let Some(e) = self.external() {
            other = other.with_external_torque(e.clone());
        }
        Ok(other)
    }

    /// This loop with `external` acting on the plant besides the controller's torque.
    pub fn with_external_torque(mut self, external: ExternalTorque) -> ClosedLoop<M> {
        self.core = Self::core((&self.plant, &self.model), &self.controller, Some(external));
        self
    }

    /// The torque of the user's own on the plant, if any.
    pub fn external(&self) -> Option<&ExternalTorque> {
        self.core.external.as_ref()
    }

    /// Joint rates above `max_rate` stop the run as diverged.
    pub fn with_max_rate(mut self, max_rate: f64) -> ClosedLoop<M> {
        self.max_rate = max_rate;
        self
    }

    pub fn n(&self) -> usize {
        self.plant.dof()
    }

    pub fn plant(&self) -> &M {
        &self.plant
    }

    /// The arm the controller's law believes in (the plant unless a model was given).
    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn controller(&self) -> &Controller<M> {
        &self.controller
    }

    pub fn max_rate(&self) -> f64 {
        self.max_rate
    }

    /// Whether the torque is held (a sampled controller between samples).
    pub fn is_held(&self) -> bool {
        self.held.is_some()
    }

    /// The work the law skips on the nominal model without limits.
    pub(crate) fn shortcut(&self) -> Shortcut {
        self.core.shortcut
    }

    /// Hold `tau` (sampled control) or release it (None: continuous).
    pub fn hold(&mut self, tau: Option<&[f64]>) {
        match (tau, &mut self.held) {
            // once per sample: reuse the buffer
            (Some(t), Some(h)) => h.copy_from_slice(t),
            (Some(t), None) => self.held = Some(t.to_vec()),
            (None, _) => self.held = None,
        }
    }

    /// The reference at t into the scratch and the models' position-dependent work at theta
    /// into their workspaces.
    #[inline(always)]
    fn load(&mut self, t: f64, theta: &[f64]) {
        let s = &mut self.core.scratch;
        s.t = t;
        let (qd, dqd, ddqd) = (as_f64_mut(&mut s.qd), as_f64_mut(&mut s.dqd), as_f64_mut(&mut s.ddqd));
        self.controller.reference.eval(t, qd, dqd, ddqd);
        self.plant.load(as_lanes(theta), &mut self.core.ws);
        if let Some(ws) = &mut self.core.model_ws {
            self.model.load(as_lanes(theta), ws);
        }
    }

    /// The controller's applied torque and tau_hat (NaN unless the paper's
    /// PID) at (t, u), ignoring any held torque.
    pub fn command(&mut self, t: f64, u: &[f64], tau: &mut [f64], tau_hat: &mut [f64]) -> Result<()> {
        check_state(u, self.n())?;
        #[cfg(target_arch = "x86_64")]
        if self.fma {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            unsafe { self.command_fma(t, u) };
        } else {
            self.command_checked(t, u);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.command_checked(t, u);
        tau.copy_from_slice(as_f64(&self.core.tau));
        tau_hat.copy_from_slice(as_f64(&self.core.tau_hat));
        Ok(())
    }

    #[inline(always)]
    fn command_checked(&mut self, t: f64, u: &[f64]) {
        let n = self.n();
        let (x, rest) = as_lanes(u).split_at(n);
        let (theta, dtheta) = rest.split_at(n);
        self.load(t, as_f64(theta));
        self.core.command(&self.model, x, theta, dtheta);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn command_fma(&mut self, t: f64, u: &[f64]) {
        self.command_checked(t, u);
    }

    /// What acts at (t, u), into `out`: the applied torque, tau_hat, theta''
    /// and the reference theta_d(t). With a held torque, tau is the held one
    /// and tau_hat what the law would command.
    pub fn outputs(&mut self, t: f64, u: &[f64], out: &mut StepOutputs) -> Result<()> {
        self.command(t, u, &mut out.tau, &mut out.tau_hat)?;
        if let Some(h) = &self.held {
            out.tau.copy_from_slice(h);
        }
        // the law has just evaluated the reference at t
        out.reference.copy_from_slice(as_f64(&self.core.scratch.qd));
        let state = &u[self.n()..];
        #[cfg(target_arch = "x86_64")]
        if self.fma {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            unsafe { self.plant_fma(state, &out.tau, &mut out.ddtheta) };
            return self.check_external_torque(t, u);
        }
        self.plant_checked(state, &out.tau, &mut out.ddtheta);
        self.check_external_torque(t, u)
    }

    /// The plant's theta'' under tau and any external torque at `state` = [theta, theta']
    /// (trig and time loaded).
    #[inline(always)]
    fn plant_checked(&mut self, state: &[f64], tau: &[f64], ddtheta: &mut [f64]) {
        let (theta, dtheta) = as_lanes(state).split_at(self.n());
        self.core.plant_accelerations(&self.plant, theta, dtheta, Some(as_lanes(tau)), as_lanes_mut(ddtheta));
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn plant_fma(&mut self, state: &[f64], tau: &[f64], ddtheta: &mut [f64]) {
        self.plant_checked(state, tau, ddtheta);
    }

    /// The right-hand side once the state is checked (every slice of its length).
    #[inline(always)]
    fn rhs_checked(&mut self, t: f64, u: &[f64], du: &mut [f64]) {
        let n = self.n();
        let (x, rest) = u.split_at(n);
        let (theta, dtheta) = rest.split_at(n);
        let (dx, drest) = du.split_at_mut(n);
        let (dtheta_out, ddtheta) = drest.split_at_mut(n);
        dtheta_out.copy_from_slice(dtheta);
        self.load(t, theta);
        let (x, theta, dtheta, ddtheta) = (as_lanes(x), as_lanes(theta), as_lanes(dtheta), as_lanes_mut(ddtheta));
        match &self.held {
            Some(h) => self.core.plant_accelerations(&self.plant, theta, dtheta, Some(as_lanes(h)), ddtheta),
            None => self.core.accelerations((&self.plant, &self.model), x, theta, dtheta, ddtheta),
        }
        for i in 0..n {
            dx[i] = (self.core.scratch.qd[i] - theta[i]).0[0];
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rhs_fma(&mut self, t: f64, u: &[f64], du: &mut [f64]) {
        self.rhs_checked(t, u, du);
    }

    fn check_rates(&self, t: f64, dtheta: &[f64]) -> Result<()> {
        match dtheta.iter().position(|w| !w.is_finite() || w.abs() > self.max_rate) {
            None => Ok(()),
            Some(i) => Err(divergence(t, i, dtheta[i], self.max_rate)),
        }
    }
}

/// The error of a run whose joint `joint` (0-based) turns at `rate` at t.
fn divergence(t: f64, joint: usize, rate: f64, max_rate: f64) -> CoreError {
    CoreError::invalid(
        "simulation",
        format!(
            "the arm diverged: joint {} turns at {rate:.3e} rad/s at t = {t} (limit {max_rate:.1e}); \
             the controller does not stabilise this arm (check the gains and the torque limits)",
            joint + 1,
        ),
    )
}

fn check_state(u: &[f64], n: usize) -> Result<()> {
    if u.len() == 3 * n {
        Ok(())
    } else {
        Err(CoreError::invalid("u", format!("expected {} entries [x, theta, theta'], found {}", 3 * n, u.len())))
    }
}

/// What acts at one state ([`ClosedLoop::outputs`]), each of length n.
#[derive(Debug, Clone)]
pub struct StepOutputs {
    pub tau: Vec<f64>,
    pub tau_hat: Vec<f64>,
    pub ddtheta: Vec<f64>,
    pub reference: Vec<f64>,
}

impl StepOutputs {
    pub fn new(n: usize) -> StepOutputs {
        StepOutputs { tau: vec![0.0; n], tau_hat: vec![0.0; n], ddtheta: vec![0.0; n], reference: vec![0.0; n] }
    }
}

impl<M: ArmModel> OdeSystem for ClosedLoop<M> {
    fn dim(&self) -> usize {
        3 * self.plant.dof()
    }

    fn rhs(&mut self, t: f64, u: &[f64], du: &mut [f64]) -> Result<()> {
        let n = self.n();
        check_state(u, n)?;
        check_state(du, n)?;
        self.check_rates(t, &u[2 * n..])?;
        #[cfg(target_arch = "x86_64")]
        if self.fma {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            unsafe { self.rhs_fma(t, u, du) };
        } else {
            self.rhs_checked(t, u, du);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.rhs_checked(t, u, du);
        self.check_compiled_torque(t, u)?;
        self.check_external_torque(t, u)
    }
}

impl<M: ArmModel> ClosedLoop<M> {
    /// The external torque must be finite, as a compiled law's torque.
    fn check_external_torque(&self, t: f64, u: &[f64]) -> Result<()> {
        match self.core.external {
            None => Ok(()),
            Some(_) => check_user_torque(t, u, as_f64(&self.core.tau_ext), "external torque", "tau_ext"),
        }
    }

    fn check_compiled_torque(&self, t: f64, u: &[f64]) -> Result<()> {
        if !matches!(self.core.law, Law::Compiled(_)) || self.held.is_some() {
            return Ok(());
        }
        check_user_torque(t, u, as_f64(&self.core.tau), "compiled law", "tau")
    }
}

/// A torque the user's compiled code (`who`) wrote into `name` must be finite: a NaN or an
/// infinity from a finite state is an error of that code, named as such (the drivers would
/// report only its consequence, a non-finite state).
fn check_user_torque(t: f64, u: &[f64], torque: &[f64], who: &str, name: &str) -> Result<()> {
    match torque.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(CoreError::Callback {
            t,
            message: format!(
                "the {who} wrote {} into {name}[{i}] at t = {t} from the finite state [x, theta, theta'] = {:?}; \
                 check its formula there",
                torque[i],
                &u[..u.len().min(9)]
            ),
        }),
    }
}

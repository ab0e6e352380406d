//! The tree's workspace and its three recursions (Featherstone 2008: RNEA
//! table 5.1, CRBA table 6.2, ABA table 7.1), in the bodies' turned frames
//! (joint axis z, see [`TurnedOrigin`](super::TurnedOrigin)) over [`Real`],
//! and its [`ArmModel`] implementation.

use super::spatial::{
    add, add_sv, cross_force, dot, force_to_parent, motion_to_child, scale, scale_sv, skew, splat_m, splat_v, zero,
    zero_m, zero_sv, zero_v, ArtInertia, RigidInertia, Sv, M3, V3,
};
use super::{JointKind, RigidBodyTree};
use crate::error::{CoreError, Result};
use crate::models::lanes::{has_fma, Lanes, Real};
use crate::models::{trig, ArmModel, Scalar};

/// What [`ArmModel::load`] computes for a [`RigidBodyTree`] at q (each
/// body's pose in its parent's frame), and the
/// recursions' per-body scratch, so that no call allocates.
#[derive(Debug, Clone)]
pub struct TreeWorkspace<T> {
    /// Rotation of body i's turned frame in its parent's (child to parent coordinates).
    rot: Vec<M3<T>>,
    /// Origin of body i in its parent's turned frame.
    trans: Vec<V3<T>>,
    s: Scratch<T>,
}

/// Per-body spatial vectors and inertias of the recursions.
#[derive(Debug, Clone)]
struct Scratch<T> {
    /// Velocities v_i.
    vel: Vec<Sv<T>>,
    /// Accelerations a_i (ABA: first the velocity-product terms c_i).
    acc: Vec<Sv<T>>,
    /// Forces f_i (ABA: the articulated bias forces p^A_i).
    force: Vec<Sv<T>>,
    /// ABA's articulated inertias I^A_i.
    art: Vec<ArtInertia<T>>,
    /// ABA's U_i = I^A_i S_i.
    u6: Vec<Sv<T>>,
    /// ABA's 1 / D_i = 1 / (S_i^T U_i).
    dinv: Vec<T>,
    /// ABA's u_i = tau_i - S_i^T p^A_i.
    u: Vec<T>,
    /// CRBA's composite inertias I^c_i.
    comp: Vec<RigidInertia<T>>,
}

impl<T: Real> TreeWorkspace<T> {
    /// A workspace for a tree of `n` bodies.
    pub fn new(n: usize) -> TreeWorkspace<T> {
        let art = ArtInertia { a: zero_m(), b: zero_m(), c: zero_m() };
        TreeWorkspace {
            rot: vec![zero_m(); n],
            trans: vec![zero_v(); n],
            s: Scratch {
                vel: vec![zero_sv(); n],
                acc: vec![zero_sv(); n],
                force: vec![zero_sv(); n],
                art: vec![art; n],
                u6: vec![zero_sv(); n],
                dinv: vec![zero(); n],
                u: vec![zero(); n],
                comp: vec![RigidInertia::zero(); n],
            },
        }
    }

    /// The number of bodies this workspace is sized for.
    pub fn n(&self) -> usize {
        self.rot.len()
    }

    /// Resize for n bodies if needed (allocates only on a size change).
    fn fit(&mut self, n: usize) {
        if self.n() != n {
            *self = TreeWorkspace::new(n);
        }
    }
}

fn check_len<T>(arg: &str, x: &[T], n: usize) -> Result<()> {
    if x.len() == n {
        Ok(())
    } else {
        Err(CoreError::invalid(arg, format!("expected {n} entries (one per joint of the tree), found {}", x.len())))
    }
}

impl RigidBodyTree {
    /// The kinetic energy `qd^T M(q) qd / 2`, as its definition sums it:
    /// `v_i . (I_i v_i) / 2` over the bodies' spatial velocities (the
    /// velocity pass of the recursions; no mass matrix is formed).
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64], ws: &mut TreeWorkspace<f64>) -> Result<f64> {
        check_len("dtheta", qd, self.dof())?;
        self.checked_load(q, ws)?;
        let mut twice = 0.0;
        for (i, body) in self.bodies.iter().enumerate() {
            let vp = body.parent.map_or(zero_sv(), |p| ws.s.vel[p]);
            let v = self.add_s(i, motion_to_child(&ws.rot[i], ws.trans[i], vp), qd[i]);
            let f = RigidInertia::splat(&self.spatial[i]).apply(v);
            twice += dot(v[0], f[0]) + dot(v[1], f[1]);
            ws.s.vel[i] = v;
        }
        Ok(0.5 * twice)
    }

    /// Body i's pose in its parent's frame at `q`: the joint origin `(R0,
    /// p0)` then the joint's motion, `(R0 Rot(axis, q), p0)` (Rodrigues,
    /// `Rot = c 1 + s [a]x + (1 - c) a a^T` with `(s, c) = sin_cos()`) or
    /// `(R0, p0 + q R0 axis)`.
    #[inline(always)]
    pub(super) fn joint_pose<T: Real>(&self, i: usize, q: T, sin_cos: impl FnOnce() -> (T, T)) -> (M3<T>, V3<T>) {
        let joint = &self.bodies[i].joint;
        let (r0, p0) = (splat_m(&joint.rotation), splat_v(&joint.translation));
        match joint.kind {
            JointKind::Revolute => {
                let (s, c) = sin_cos();
                let a: V3<T> = splat_v(&joint.axis);
                let k = skew(a);
                let one_c = T::splat(1.0) - c;
                let rot: M3<T> = std::array::from_fn(|r| {
                    std::array::from_fn(|col| {
                        let diag = if r == col { c } else { zero() };
                        diag + k[r][col] * s + a[r] * a[col] * one_c
                    })
                });
                (super::spatial::mm(&r0, &rot), p0)
            }
            JointKind::Prismatic => (r0, add(p0, scale(splat_v(&self.axis_in_parent[i]), q))),
        }
    }

    /// The one computation of the poses at `q`, sin and cos by [`SinCos`].
    #[inline(always)]
    fn load_poses<T: SinCos>(&self, q: &[T], ws: &mut TreeWorkspace<T>) {
        for (i, &qi) in q.iter().enumerate() {
            let sc = match self.bodies[i].joint.kind {
                JointKind::Revolute => qi.sin_cos_of(),
                JointKind::Prismatic => (zero(), zero()),
            };
            (ws.rot[i], ws.trans[i]) = self.turned_pose(i, qi, sc);
        }
    }

    /// Body i's turned frame in its parent's turned frame at `q` (the
    /// recursions' frames, see [`TurnedOrigin`](super::TurnedOrigin)): `(T Rz(q), t)`
    /// or `(T, t + q T e_z)`, `(T, t)` the fixed turned origin, `(s, c)` = `(sin q, cos q)`
    /// (unused for a prismatic joint).
    #[inline(always)]
    fn turned_pose<T: Real>(&self, i: usize, q: T, (s, c): (T, T)) -> (M3<T>, V3<T>) {
        let origin = &self.turned[i];
        let (r0, p0): (M3<T>, V3<T>) = (splat_m(&origin.rotation), splat_v(&origin.translation));
        match self.bodies[i].joint.kind {
            JointKind::Revolute => {
                let rot = r0.map(|[x, y, z]| [x * c + y * s, y * c - x * s, z]);
                (rot, p0)
            }
            JointKind::Prismatic => (r0, add(p0, scale([r0[0][2], r0[1][2], r0[2][2]], q))),
        }
    }

    /// Which half of a spatial vector joint i's coordinate is the z entry of
    /// (angular for a revolute joint, linear for a prismatic one).
    #[inline(always)]
    fn s_half(&self, i: usize) -> usize {
        match self.bodies[i].joint.kind {
            JointKind::Revolute => 0,
            JointKind::Prismatic => 1,
        }
    }

    /// `S_i x`: the joint's motion subspace, `x e_z` in the angular or the linear half.
    #[inline(always)]
    fn s_motion<T: Real>(&self, i: usize, x: T) -> Sv<T> {
        let mut m = zero_sv();
        m[self.s_half(i)][2] = x;
        m
    }

    /// `m + S_i x`.
    #[inline(always)]
    fn add_s<T: Real>(&self, i: usize, mut m: Sv<T>, x: T) -> Sv<T> {
        m[self.s_half(i)][2] += x;
        m
    }

    /// `S_i^T f`: the part of a force the joint transmits (the moment about, or force along, its axis).
    #[inline(always)]
    fn s_dot<T: Real>(&self, i: usize, f: Sv<T>) -> T {
        f[self.s_half(i)][2]
    }

    /// `v x S_i x` (`w x e_z = [w_y, -w_x, 0]`): the velocity-product term of the joint's motion.
    #[inline(always)]
    fn cross_s<T: Real>(&self, i: usize, v: Sv<T>, x: T) -> Sv<T> {
        let zx = |w: V3<T>| [w[1] * x, -(w[0] * x), zero()];
        match self.bodies[i].joint.kind {
            JointKind::Revolute => [zx(v[0]), zx(v[1])],
            JointKind::Prismatic => [zero_v(), zx(v[0])],
        }
    }

    /// `I S_i`, a column of the articulated inertia `[a b; b^T c]`.
    #[inline(always)]
    fn s_column<T: Real>(&self, i: usize, art: &ArtInertia<T>) -> Sv<T> {
        let col = |m: &M3<T>| [m[0][2], m[1][2], m[2][2]];
        match self.bodies[i].joint.kind {
            JointKind::Revolute => [col(&art.a), art.b[2]],
            JointKind::Prismatic => [col(&art.b), col(&art.c)],
        }
    }

    /// The base's spatial acceleration `-a_g = [0, -g]`: gravity as a fictitious
    /// upward acceleration of the base (Featherstone section 5.3).
    #[inline(always)]
    fn base_acceleration<T: Real>(&self) -> Sv<T> {
        [zero_v(), splat_v(&self.gravity.map(|g| -g))]
    }

    /// RNEA: `tau = M q'' + c + G` for the given rates, accelerations and base acceleration `a0`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rnea<T: Real>(
        &self,
        (rot, trans): (&[M3<T>], &[V3<T>]),
        qd: impl Fn(usize) -> T,
        qdd: impl Fn(usize) -> T,
        a0: Sv<T>,
        s: &mut Scratch<T>,
        tau: &mut [T],
    ) {
        for (i, body) in self.bodies.iter().enumerate() {
            let (vp, ap) = body.parent.map_or((zero_sv(), a0), |p| (s.vel[p], s.acc[p]));
            let v = self.add_s(i, motion_to_child(&rot[i], trans[i], vp), qd(i));
            let a = self.add_s(i, motion_to_child(&rot[i], trans[i], ap), qdd(i));
            let a = add_sv(a, self.cross_s(i, v, qd(i)));
            let inertia = RigidInertia::splat(&self.spatial[i]);
            s.force[i] = add_sv(inertia.apply(a), cross_force(v, inertia.apply(v)));
            (s.vel[i], s.acc[i]) = (v, a);
        }
        self.accumulate_forces(rot, trans, s, tau);
        for (i, &d) in self.damping.iter().enumerate() {
            tau[i] += T::splat(d) * qd(i);
        }
    }

    /// RNEA's inward pass: `tau_i = S_i^T f_i`, `f_parent += X^T f_i`.
    #[inline(always)]
    fn accumulate_forces<T: Real>(&self, rot: &[M3<T>], trans: &[V3<T>], s: &mut Scratch<T>, tau: &mut [T]) {
        for i in (0..self.dof()).rev() {
            tau[i] = self.s_dot(i, s.force[i]);
            if let Some(p) = self.bodies[i].parent {
                s.force[p] = add_sv(s.force[p], force_to_parent(&rot[i], trans[i], s.force[i]));
            }
        }
    }

    /// G(q): the RNEA at q' = q'' = 0, where only the base acceleration
    /// `-a_g` propagates (`a_i = X_i a_parent`, `f_i = I_i a_i`).
    #[inline(always)]
    fn gravity_pass<T: Real>(&self, rot: &[M3<T>], trans: &[V3<T>], s: &mut Scratch<T>, out: &mut [T]) {
        let a0 = self.base_acceleration();
        for (i, body) in self.bodies.iter().enumerate() {
            let ap = body.parent.map_or(a0, |p| s.acc[p]);
            s.acc[i] = motion_to_child(&rot[i], trans[i], ap);
            s.force[i] = RigidInertia::splat(&self.spatial[i]).apply(s.acc[i]);
        }
        self.accumulate_forces(rot, trans, s, out);
    }

    /// CRBA: composite inertias inward (`I^c_parent += X^T I^c_i X`), then
    /// `M_ii = S_i^T I^c_i S_i` and `M_ij = S_j^T (X^T ... X^T) I^c_i S_i` for
    /// every ancestor j of i; all other entries are zero (`out` dof x dof, row-major).
    #[inline(always)]
    fn crba<T: Real>(&self, rot: &[M3<T>], trans: &[V3<T>], s: &mut Scratch<T>, out: &mut [T]) {
        let n = self.dof();
        out.iter_mut().for_each(|x| *x = zero());
        for (c, x) in s.comp.iter_mut().zip(&self.spatial) {
            *c = RigidInertia::splat(x);
        }
        for i in (0..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                s.comp[p] = s.comp[p].add(&s.comp[i].in_parent(&rot[i], trans[i]));
            }
        }
        for i in 0..n {
            let mut f = s.comp[i].apply(self.s_motion(i, T::splat(1.0)));
            out[i * n + i] = self.s_dot(i, f);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                f = force_to_parent(&rot[j], trans[j], f);
                j = p;
                let h = self.s_dot(j, f);
                (out[i * n + j], out[j * n + i]) = (h, h);
            }
        }
    }

    /// ABA: q'' = M^-1 (tau - c - G) in O(n), gravity as the base acceleration `a0`.
    #[inline(always)]
    fn aba<T: Real>(
        &self,
        (rot, trans): (&[M3<T>], &[V3<T>]),
        qd: &[T],
        tau: &[T],
        a0: Sv<T>,
        s: &mut Scratch<T>,
        qdd: &mut [T],
    ) {
        self.aba_outward(rot, trans, qd, s);
        self.aba_inward(rot, trans, qd, tau, s);
        for (i, body) in self.bodies.iter().enumerate() {
            let ap = body.parent.map_or(a0, |p| s.acc[p]);
            let a = add_sv(motion_to_child(&rot[i], trans[i], ap), s.acc[i]);
            let x = (s.u[i] - dot(s.u6[i][0], a[0]) - dot(s.u6[i][1], a[1])) * s.dinv[i];
            qdd[i] = x;
            s.acc[i] = self.add_s(i, a, x);
        }
    }

    /// ABA's first pass: velocities, `c_i = v_i x S_i q'_i` (in `acc`),
    /// `I^A_i = I_i` and `p^A_i = v_i x* I_i v_i` (in `force`).
    #[inline(always)]
    fn aba_outward<T: Real>(&self, rot: &[M3<T>], trans: &[V3<T>], qd: &[T], s: &mut Scratch<T>) {
        for (i, body) in self.bodies.iter().enumerate() {
            let vp = body.parent.map_or(zero_sv(), |p| s.vel[p]);
            let v = self.add_s(i, motion_to_child(&rot[i], trans[i], vp), qd[i]);
            let inertia = RigidInertia::splat(&self.spatial[i]);
            s.vel[i] = v;
            s.acc[i] = self.cross_s(i, v, qd[i]);
            s.art[i] = ArtInertia::from_rigid(&inertia);
            s.force[i] = cross_force(v, inertia.apply(v));
        }
    }

    /// ABA's second pass: `U_i`, `D_i`, `u_i`, and the articulated inertia
    /// and bias force each body passes to its parent,
    /// `I^a = I^A - U D^-1 U^T`, `p^a = p^A + I^a c + U D^-1 u`.
    #[inline(always)]
    fn aba_inward<T: Real>(&self, rot: &[M3<T>], trans: &[V3<T>], qd: &[T], tau: &[T], s: &mut Scratch<T>) {
        for i in (0..self.dof()).rev() {
            let u6 = self.s_column(i, &s.art[i]);
            let dinv = self.s_dot(i, u6).recip();
            let mut u = tau[i] - self.s_dot(i, s.force[i]);
            if let Some(&d) = self.damping.get(i) {
                u -= T::splat(d) * qd[i];
            }
            (s.u6[i], s.dinv[i], s.u[i]) = (u6, dinv, u);
            if let Some(p) = self.bodies[i].parent {
                let ia = s.art[i].sub_outer(u6, dinv);
                let pa = add_sv(add_sv(s.force[i], ia.apply(s.acc[i])), scale_sv(u6, u * dinv));
                s.art[p] = s.art[p].add(&ia.in_parent(&rot[i], trans[i]));
                s.force[p] = add_sv(s.force[p], force_to_parent(&rot[i], trans[i], pa));
            }
        }
    }

    /// Check `theta` and load `ws` by `Scalar::sin_cos`.
    fn checked_load<T: Scalar>(&self, theta: &[T], ws: &mut TreeWorkspace<T>) -> Result<()> {
        check_len("theta", theta, self.dof())?;
        ws.fit(self.dof());
        self.load_poses(theta, ws);
        Ok(())
    }
}

/// The closed loop's entries (load, forward and inverse dynamics, G), each
/// with a twin compiled for AVX2 and FMA that the [`ArmModel`] methods call
/// where the processor has them, so that a pack's lanes are AVX2 vectors.
/// The tree's recursions are too large to be inlined into the packs'
/// kernels as the planar chain's are; compiled apart from them, without the
/// twins they would be plain x86-64 (two lanes per instruction, FMA in
/// software). Both give the same bits ([`Real::mul_add`] rounds once either way).
impl RigidBodyTree {
    #[inline(always)]
    fn load_lanes<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut TreeWorkspace<Lanes<N>>) {
        self.load_poses(theta, ws);
    }

    /// The ABA with base acceleration `a0` (gravity, or none).
    #[inline(always)]
    fn forward_dynamics_any<T: Real>(
        &self,
        (dtheta, tau, ddtheta): (&[T], &[T], &mut [T]),
        a0: Sv<T>,
        ws: &mut TreeWorkspace<T>,
    ) {
        self.aba((&ws.rot, &ws.trans), dtheta, tau, a0, &mut ws.s, ddtheta);
    }

    #[inline(always)]
    fn inverse_dynamics_any<T: Real>(&self, dtheta: &[T], ddtheta: &[T], tau: &mut [T], ws: &mut TreeWorkspace<T>) {
        let a0 = self.base_acceleration();
        self.rnea((&ws.rot, &ws.trans), |i| dtheta[i], |i| ddtheta[i], a0, &mut ws.s, tau);
    }

    #[inline(always)]
    fn gravity_any<T: Real>(&self, out: &mut [T], ws: &mut TreeWorkspace<T>) {
        self.gravity_pass(&ws.rot, &ws.trans, &mut ws.s, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn load_fma<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut TreeWorkspace<Lanes<N>>) {
        self.load_lanes(theta, ws);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn forward_dynamics_fma<T: Real>(&self, args: (&[T], &[T], &mut [T]), a0: Sv<T>, ws: &mut TreeWorkspace<T>) {
        self.forward_dynamics_any(args, a0, ws);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn inverse_dynamics_fma<T: Real>(
        &self,
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        ws: &mut TreeWorkspace<T>,
    ) {
        self.inverse_dynamics_any(dtheta, ddtheta, tau, ws);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn gravity_fma<T: Real>(&self, out: &mut [T], ws: &mut TreeWorkspace<T>) {
        self.gravity_any(out, ws);
    }

    /// The ABA with base acceleration `a0`, by its twin where the processor has AVX2 and FMA.
    #[inline(always)]
    fn forward_dynamics_with<T: Real>(&self, args: (&[T], &[T], &mut [T]), a0: Sv<T>, ws: &mut TreeWorkspace<T>) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            return unsafe { self.forward_dynamics_fma(args, a0, ws) };
        }
        self.forward_dynamics_any(args, a0, ws);
    }
}

/// (sin, cos) as a load takes them: a pack's lane by lane, as the planar
/// chain's packs load theirs ([`trig::sin_cos_lanes`]), `Scalar::sin_cos`
/// for the checked entries. A trait method, not a function handed on: a
/// closure or a function item called through `Fn` is compiled apart from the
/// AVX2 and FMA twin that calls it, and its fused multiply-adds then call a
/// library function.
trait SinCos: Real {
    fn sin_cos_of(self) -> (Self, Self);
}

impl<T: Scalar> SinCos for T {
    #[inline(always)]
    fn sin_cos_of(self) -> (T, T) {
        self.sin_cos()
    }
}

impl<const N: usize> SinCos for Lanes<N> {
    #[inline(always)]
    fn sin_cos_of(self) -> (Lanes<N>, Lanes<N>) {
        let (s, c) = trig::sin_cos_lanes(&self.0);
        (Lanes(s), Lanes(c))
    }
}

impl ArmModel for RigidBodyTree {
    type Workspace<T: Real> = TreeWorkspace<T>;

    /// Measured with `cargo run --release -p rkarm-core --example tree_timing -- benches/data/arm7.urdf --packed`
    /// and the pack width changed: a pack of 12 spills its 6x6 inertias to memory.
    const PACK_VECTORS: usize = 1;

    fn dof(&self) -> usize {
        RigidBodyTree::dof(self)
    }

    fn workspace<T: Real>(&self) -> TreeWorkspace<T> {
        TreeWorkspace::new(self.dof())
    }

    /// Each body's pose in its parent (sin and cos lane-wise by
    /// [`trig::sin_cos_lanes`]).
    fn load<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut TreeWorkspace<Lanes<N>>) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            return unsafe { self.load_fma(theta, ws) };
        }
        self.load_lanes(theta, ws);
    }

    fn forward_dynamics_loaded<T: Real>(&self, dtheta: &[T], tau: &[T], ddtheta: &mut [T], ws: &mut TreeWorkspace<T>) {
        self.forward_dynamics_with((dtheta, tau, ddtheta), self.base_acceleration(), ws);
    }

    /// The ABA without the base acceleration: no G(q) pass at all.
    fn forward_dynamics_gravity_cancelled_loaded<T: Real>(
        &self,
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut TreeWorkspace<T>,
        _g: &mut [T],
    ) {
        self.forward_dynamics_with((dtheta, tau, ddtheta), zero_sv(), ws);
    }

    fn inverse_dynamics_loaded<T: Real>(&self, dtheta: &[T], ddtheta: &[T], tau: &mut [T], ws: &mut TreeWorkspace<T>) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            return unsafe { self.inverse_dynamics_fma(dtheta, ddtheta, tau, ws) };
        }
        self.inverse_dynamics_any(dtheta, ddtheta, tau, ws);
    }

    /// The RNEA's gravity pass (computed when a law asks, not by the load).
    fn gravity_loaded<T: Real>(&self, out: &mut [T], ws: &mut TreeWorkspace<T>) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the processor has AVX2 and FMA (checked just above)
            return unsafe { self.gravity_fma(out, ws) };
        }
        self.gravity_any(out, ws);
    }

    /// By the CRBA.
    fn mass_matrix<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut TreeWorkspace<T>) -> Result<()> {
        check_len("mass matrix", out, self.dof() * self.dof()).map_err(|_| {
            CoreError::invalid(
                "mass matrix",
                format!("expected {} entries (dof x dof), found {}", self.dof() * self.dof(), out.len()),
            )
        })?;
        self.checked_load(theta, ws)?;
        self.crba(&ws.rot, &ws.trans, &mut ws.s, out);
        Ok(())
    }

    /// The RNEA at q'' = 0 without gravity.
    fn bias<T: Scalar>(&self, theta: &[T], dtheta: &[T], out: &mut [T], ws: &mut TreeWorkspace<T>) -> Result<()> {
        check_len("dtheta", dtheta, self.dof())?;
        check_len("bias", out, self.dof())?;
        self.checked_load(theta, ws)?;
        let z = |_| T::zero();
        self.rnea((&ws.rot, &ws.trans), |i| dtheta[i], z, zero_sv(), &mut ws.s, out);
        Ok(())
    }

    fn gravity<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut TreeWorkspace<T>) -> Result<()> {
        check_len("gravity", out, self.dof())?;
        self.checked_load(theta, ws)?;
        self.gravity_pass(&ws.rot, &ws.trans, &mut ws.s, out);
        Ok(())
    }

    /// By the RNEA.
    fn inverse_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        ws: &mut TreeWorkspace<T>,
    ) -> Result<()> {
        check_len("dtheta", dtheta, self.dof())?;
        check_len("ddtheta", ddtheta, self.dof())?;
        check_len("tau", tau, self.dof())?;
        self.checked_load(theta, ws)?;
        self.inverse_dynamics_loaded(dtheta, ddtheta, tau, ws);
        Ok(())
    }

    /// By the ABA.
    fn forward_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut TreeWorkspace<T>,
    ) -> Result<()> {
        check_len("dtheta", dtheta, self.dof())?;
        check_len("tau", tau, self.dof())?;
        check_len("ddtheta", ddtheta, self.dof())?;
        self.checked_load(theta, ws)?;
        self.forward_dynamics_loaded(dtheta, tau, ddtheta, ws);
        Ok(())
    }

    /// The base origin, then every body frame's origin in the base frame.
    fn frame_origins(&self, theta: &[f64]) -> Result<Vec<[f64; 3]>> {
        let poses = self.forward_kinematics(theta)?;
        Ok(std::iter::once([0.0; 3]).chain(poses.iter().map(|p| p.translation)).collect())
    }
}

//! A kinematic tree of rigid bodies with revolute and prismatic joints, and
//! its joint-space dynamics `M(q) q'' + c(q, q') + G(q) = tau` by spatial
//! vector algebra in body coordinates (Featherstone, Rigid Body Dynamics
//! Algorithms, Springer 2008): the recursive Newton-Euler algorithm for the
//! inverse dynamics (ch. 5, table 5.1), the composite-rigid-body algorithm for
//! M (ch. 6, table 6.2) and the articulated-body algorithm for the forward
//! dynamics (ch. 7, table 7.1).
//!
//! Body i hangs from body `parent` (or from the fixed base) by joint i. The
//! joint's fixed origin is the pose of the joint frame in the parent's frame,
//! URDF's `<origin xyz rpy>` ([`rotation_from_rpy`]); the joint then moves the
//! child frame relative to the joint frame: a rotation by `q_i` about the
//! unit `axis` (revolute) or a translation `q_i axis` (prismatic), the axis in
//! the joint (= child) frame. The angles are RELATIVE (what an encoder reads),
//! unlike [`PlanarChain`](crate::models::PlanarChain)'s absolute ones.
//! Fixed joints are not bodies of the tree: merge a rigidly attached body into
//! its parent with [`Inertial::merged`].
//!
//! Shapes: `q`, `q'`, `q''` and `tau` have length [`RigidBodyTree::dof`], one
//! entry per body; M is dof x dof, row-major.

mod dynamics;
pub(crate) mod spatial;
#[cfg(test)]
mod tests;

pub use dynamics::TreeWorkspace;

use super::{Scalar, STANDARD_GRAVITY};
use crate::error::{CoreError, Result};
use spatial::{RigidInertia, M3};

/// Gravity `[0, 0, -9.81]` (z up), the usual value for [`RigidBodyTree::new`].
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -STANDARD_GRAVITY];

/// How a joint moves its child.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// A rotation by q (radians) about the axis.
    Revolute,
    /// A translation by q (metres) along the axis.
    Prismatic,
}

/// A joint: its kind and axis, and its fixed origin in the parent's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name (URDF's `<joint name>`).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The axis in the joint (child) frame; any nonzero length, normalised by [`RigidBodyTree::new`].
    pub axis: [f64; 3],
    /// The rotation of the joint frame in the parent's frame (child
    /// coordinates to parent coordinates, rows of a 3x3 matrix).
    pub rotation: [[f64; 3]; 3],
    /// The joint frame's origin in the parent's frame.
    pub translation: [f64; 3],
}

/// A body's mass properties in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// Mass (>= 0).
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: [f64; 3],
    /// Rotational inertia about the centre of mass, body-frame axes
    /// (symmetric positive semidefinite 3x3).
    pub inertia: [[f64; 3]; 3],
}

/// One body of the tree: its parent, the joint it hangs from and its mass properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The parent body's index (smaller than this body's), `None` for the fixed base.
    pub parent: Option<usize>,
    /// The joint between the parent and this body.
    pub joint: Joint,
    /// This body's mass properties.
    pub inertial: Inertial,
}

/// A body frame's pose in the base frame: `x_base = rotation x_body + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose<T> {
    /// Body coordinates to base coordinates (3x3, row-major).
    pub rotation: [[T; 3]; 3],
    /// The body origin in base coordinates.
    pub translation: [T; 3],
}

/// A kinematic tree of rigid bodies in topological order (see the module
/// docs). Immutable once built; construct with [`RigidBodyTree::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyTree {
    bodies: Vec<Body>,
    gravity: [f64; 3],
    /// Each body's spatial inertia about its own origin, in its turned frame (see [`TurnedOrigin`]).
    spatial: Vec<RigidInertia<f64>>,
    /// Each joint's fixed origin between turned frames.
    turned: Vec<TurnedOrigin>,
    /// Each prismatic axis in the parent frame (`rotation axis`), the direction its child moves.
    axis_in_parent: Vec<[f64; 3]>,
    /// Viscous joint damping: joint i feels `-damping[i] q'_i` (empty: none, the rigid bodies alone).
    damping: Vec<f64>,
}

/// The recursions' frames: body i's frame turned about its origin so that
/// its joint axis is z (`x_body = A_i x_turned`, `A_i e_z = axis`, from
/// [`z_to`]). The joint's motion subspace is then a unit vector, `S q' =
/// [0, 0, q', 0, 0, 0]` (revolute) or `[0, 0, 0, 0, 0, q']` (prismatic):
/// `S^T f` reads one entry, `I S` one column, and the joint's rotation is
/// `Rz(q)`, whatever the axis. The results in joint space (M, c, G, tau,
/// q'') do not depend on the body frames; [`RigidBodyTree::forward_kinematics`]
/// still reports the URDF frames.
#[derive(Debug, Clone, PartialEq)]
struct TurnedOrigin {
    /// `A_parent^T R0 A_i` (`A_parent` = 1 for the base): the turned child frame's
    /// rotation in the turned parent frame at q = 0.
    rotation: M3<f64>,
    /// `A_parent^T p0`: the child origin in the turned parent frame.
    translation: [f64; 3],
}

/// A rotation `A` with `A e_z = axis` (`axis` a unit vector): the rotation
/// about `e_z x axis` taking e_z to the axis, `A = 1 + [k]x + [k]x^2 / (1 +
/// z)`, `k = e_z x axis`; for `z < 0` that of `-axis` with its x and y columns
/// negated (`A diag(1, -1, -1)`, still a rotation), so that no step divides by
/// a small `1 + z`. Exact (entries 0 and +-1) for the axes +-x, +-y, +-z.
fn z_to(axis: [f64; 3]) -> M3<f64> {
    let flip = axis[2] < 0.0;
    let [x, y, z] = if flip { axis.map(|v| -v) } else { axis };
    let w = 1.0 / (1.0 + z);
    let a = [[1.0 - x * x * w, -x * y * w, x], [-x * y * w, 1.0 - y * y * w, y], [-x, -y, z]];
    if flip {
        a.map(|r| [r[0], -r[1], -r[2]])
    } else {
        a
    }
}

/// URDF's rotation from roll, pitch, yaw (radians): `R = Rz(yaw) Ry(pitch)
/// Rx(roll)` (rotations about the fixed x, y, z axes in that order), mapping
/// child coordinates to parent coordinates.
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

impl Inertial {
    /// The inertial of this body with `other` rigidly attached, `other`'s
    /// frame at `(rotation, translation)` in this body's frame (how a URDF
    /// fixed joint is merged into its parent): masses add, the centre of
    /// mass is the mass-weighted mean, and both inertias move to it by the
    /// parallel-axis theorem, `I = sum_k R_k I_k R_k^T + m_k (|d_k|^2 1 - d_k d_k^T)`.
    /// Two massless bodies merge to a massless one at this body's centre of mass.
    pub fn merged(&self, other: &Inertial, rotation: [[f64; 3]; 3], translation: [f64; 3]) -> Inertial {
        let c2 = spatial::add(spatial::mv(&rotation, other.com), translation);
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 {
            spatial::scale(
                spatial::add(spatial::scale(self.com, self.mass), spatial::scale(c2, other.mass)),
                1.0 / mass,
            )
        } else {
            self.com
        };
        let shift = |c: [f64; 3], m: f64| spatial::point_inertia(spatial::sub(c, com), m);
        let own = spatial::madd(&self.inertia, &shift(self.com, self.mass));
        let theirs = spatial::madd(&spatial::rotate(&rotation, &other.inertia), &shift(c2, other.mass));
        Inertial { mass, com, inertia: spatial::madd(&own, &theirs) }
    }

    /// `(m, m c, I_O)` about the body origin.
    fn spatial(&self) -> RigidInertia<f64> {
        let h = spatial::scale(self.com, self.mass);
        RigidInertia { m: self.mass, h, i: spatial::madd(&self.inertia, &spatial::point_inertia(self.com, self.mass)) }
    }
}

fn check_finite(arg: &str, x: &[f64]) -> Result<()> {
    match x.iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(v) => Err(CoreError::invalid(arg, format!("found {v}; every entry must be finite"))),
    }
}

/// Tolerance of the matrix checks, relative to the largest entry.
const MATRIX_TOL: f64 = 1e-9;

fn check_rotation(arg: &str, r: &M3<f64>) -> Result<()> {
    check_finite(arg, r.as_flattened())?;
    let rtr = spatial::mm(&spatial::transpose(r), r);
    let off = (0..9).map(|k| (rtr[k / 3][k % 3] - if k / 3 == k % 3 { 1.0 } else { 0.0 }).abs()).fold(0.0, f64::max);
    let det = spatial::dot(r[0], spatial::cross(r[1], r[2]));
    if off > MATRIX_TOL || det < 0.0 {
        return Err(CoreError::invalid(
            arg,
            format!("is not a rotation (|R^T R - 1| = {off:e}, det = {det}); give an orthonormal matrix of determinant +1, e.g. from rotation_from_rpy"),
        ));
    }
    Ok(())
}

/// Symmetric and positive semidefinite (every principal minor >= -tol).
fn check_inertia(arg: &str, i: &M3<f64>) -> Result<()> {
    check_finite(arg, i.as_flattened())?;
    let scale = i.as_flattened().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let tol = MATRIX_TOL * scale;
    if (0..3).any(|a| (0..3).any(|b| (i[a][b] - i[b][a]).abs() > tol)) {
        return Err(CoreError::invalid(arg, "is not symmetric; give I[a][b] = I[b][a] (ixy, ixz, iyz once each)"));
    }
    let minor2 = |a: usize, b: usize| i[a][a] * i[b][b] - i[a][b] * i[b][a];
    let det = spatial::dot(i[0], spatial::cross(i[1], i[2]));
    let minors = [i[0][0], i[1][1], i[2][2]];
    if minors.iter().any(|&d| d < -tol)
        || [minor2(0, 1), minor2(0, 2), minor2(1, 2)].iter().any(|&d| d < -tol * scale)
        || det < -tol * scale * scale
    {
        return Err(CoreError::invalid(
            arg,
            "is not positive semidefinite; a rotational inertia about the centre of mass has no negative principal moment",
        ));
    }
    Ok(())
}

fn check_body(i: usize, b: &Body) -> Result<[f64; 3]> {
    let at = |field: &str| format!("bodies[{i}].{field}");
    if let Some(p) = b.parent.filter(|&p| p >= i) {
        return Err(CoreError::invalid(
            &at("parent"),
            format!(
                "is {p}; a parent must come before its child (index < {i}): order the bodies from the base outward"
            ),
        ));
    }
    check_finite(&at("joint.axis"), &b.joint.axis)?;
    let norm = spatial::dot(b.joint.axis, b.joint.axis).sqrt();
    if norm < 1e-12 {
        return Err(CoreError::invalid(
            &at("joint.axis"),
            "is zero; give the direction the joint moves along (any nonzero length)",
        ));
    }
    check_rotation(&at("joint.rotation"), &b.joint.rotation)?;
    check_finite(&at("joint.translation"), &b.joint.translation)?;
    let m = b.inertial.mass;
    if !(m.is_finite() && m >= 0.0) {
        return Err(CoreError::invalid(&at("inertial.mass"), format!("is {m}; a mass must be finite and >= 0")));
    }
    check_finite(&at("inertial.com"), &b.inertial.com)?;
    check_inertia(&at("inertial.inertia"), &b.inertial.inertia)?;
    Ok(spatial::scale(b.joint.axis, 1.0 / norm))
}

impl RigidBodyTree {
    /// A tree of `bodies` (parents before children) under `gravity` (an
    /// acceleration in the base frame, e.g. [`DEFAULT_GRAVITY`]).
    ///
    /// Checks: at least one body; every number finite; a parent index below
    /// the body's own; a nonzero axis (then normalised); a proper rotation as
    /// joint origin; mass >= 0; inertia symmetric positive semidefinite; and
    /// positive mass beyond every joint (else the joint moves nothing and M
    /// is singular). Not checked: a revolute joint whose subtree has mass but
    /// no inertia about its axis (e.g. a lone point mass on the axis), which
    /// also makes M singular.
    pub fn new(mut bodies: Vec<Body>, gravity: [f64; 3]) -> Result<RigidBodyTree> {
        if bodies.is_empty() {
            return Err(CoreError::invalid("bodies", "the tree needs at least one body"));
        }
        check_finite("gravity", &gravity)?;
        for (i, body) in bodies.iter_mut().enumerate() {
            body.joint.axis = check_body(i, body)?;
        }
        let mut subtree: Vec<f64> = bodies.iter().map(|b| b.inertial.mass).collect();
        for i in (0..bodies.len()).rev() {
            if subtree[i] <= 0.0 {
                return Err(CoreError::invalid(
                    &format!("bodies[{i}].inertial.mass"),
                    format!("joint '{}' carries no mass (its body and all beyond it are massless); give one of them a positive mass or merge the massless bodies into their parent", bodies[i].joint.name),
                ));
            }
            if let Some(p) = bodies[i].parent {
                subtree[p] += subtree[i];
            }
        }
        let turn: Vec<M3<f64>> = bodies.iter().map(|b| z_to(b.joint.axis)).collect();
        let spatial = bodies.iter().zip(&turn).map(|(b, a)| b.inertial.spatial().turned(a)).collect();
        let turned = bodies
            .iter()
            .zip(&turn)
            .map(|(b, a)| {
                let up = b.parent.map_or(spatial::identity(), |p| spatial::transpose(&turn[p]));
                TurnedOrigin {
                    rotation: spatial::mm(&spatial::mm(&up, &b.joint.rotation), a),
                    translation: spatial::mv(&up, b.joint.translation),
                }
            })
            .collect();
        let axis_in_parent = bodies.iter().map(|b| spatial::mv(&b.joint.rotation, b.joint.axis)).collect();
        Ok(RigidBodyTree { bodies, gravity, spatial, turned, axis_in_parent, damping: vec![] })
    }

    /// The same tree with viscous joint damping: joint i then feels the force
    /// `-damping[i] q'_i`, in every routine that sees the rates (the forward
    /// and inverse dynamics and the bias `c(q, q')`, which then holds it);
    /// `M` and `G` are unchanged. Entries finite and >= 0, one per joint
    /// (N m s/rad for a revolute joint, N s/m for a prismatic one); all
    /// zeros is the undamped tree.
    pub fn with_damping(mut self, damping: Vec<f64>) -> Result<RigidBodyTree> {
        if damping.len() != self.dof() {
            return Err(CoreError::invalid(
                "damping",
                format!("expected {} entries (one per joint), found {}", self.dof(), damping.len()),
            ));
        }
        if let Some(i) = damping.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(CoreError::invalid(
                "damping",
                format!("entry {i} ({}) is {}; damping must be finite and >= 0", self.bodies[i].joint.name, damping[i]),
            ));
        }
        self.damping = if damping.iter().all(|&d| d == 0.0) { vec![] } else { damping };
        Ok(self)
    }

    /// Each joint's viscous damping (zeros when the tree has none).
    pub fn damping(&self) -> Vec<f64> {
        if self.damping.is_empty() {
            vec![0.0; self.dof()]
        } else {
            self.damping.clone()
        }
    }

    /// Degrees of freedom: one per body.
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// The bodies, axes normalised.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The gravity acceleration in the base frame.
    pub fn gravity_vector(&self) -> [f64; 3] {
        self.gravity
    }

    /// The joint names, in body order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.bodies.iter().map(|b| b.joint.name.as_str())
    }

    /// Every body frame's pose in the base frame at `q` (length dof), by
    /// composing the parent's pose with the joint's: `R_i = R_parent R_rel`,
    /// `p_i = p_parent + R_parent p_rel`.
    pub fn forward_kinematics<T: Scalar>(&self, q: &[T]) -> Result<Vec<Pose<T>>> {
        super::chain::check_len("q", q, self.dof())?;
        let mut out: Vec<Pose<T>> = Vec::with_capacity(self.dof());
        for (i, &qi) in q.iter().enumerate() {
            let (r, p) = self.joint_pose(i, qi, || qi.sin_cos());
            let pose = match self.bodies[i].parent {
                None => Pose { rotation: r, translation: p },
                Some(j) => {
                    let up = &out[j];
                    let translation = spatial::add(up.translation, spatial::mv(&up.rotation, p));
                    Pose { rotation: spatial::mm(&up.rotation, &r), translation }
                }
            };
            out.push(pose);
        }
        Ok(out)
    }
    /// The potential energy `-sum_i m_i g . c_i(q)` (c_i each body's centre
    /// of mass in the base frame), zero at the base origin.
    pub fn potential_energy(&self, q: &[f64]) -> Result<f64> {
        let poses = self.forward_kinematics(q)?;
        Ok(self
            .bodies
            .iter()
            .zip(&poses)
            .map(|(b, pose)| {
                let c = spatial::add(pose.translation, spatial::mv(&pose.rotation, b.inertial.com));
                -b.inertial.mass * spatial::dot(self.gravity, c)
            })
            .sum())
    }
}

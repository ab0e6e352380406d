//! Tests of the rigid-body tree. References: the planar chain's own dynamics
//! (`PlanarChain`, derived in its module from Lagrange's equations), the
//! kinetic and potential energy of the bodies computed here from an
//! independent forward kinematics with dual numbers, the identities that tie
//! the three recursions together, and direct point-mass sums.

use super::spatial::{self, M3};
use super::*;
use crate::models::lanes::{Lanes, Real};
use crate::models::tests::Rng;
use crate::models::{
    absolute_to_relative, relative_to_absolute, torque_absolute_to_relative, torque_relative_to_absolute, Algorithm,
    ArmModel, ChainWorkspace, PlanarChain,
};
use num_dual::{Dual64, DualNum};

const I3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn close(a: &[f64], b: &[f64], rel: f64) -> bool {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= rel * scale)
}

fn assert_close(what: &str, a: &[f64], b: &[f64], rel: f64) {
    assert!(close(a, b, rel), "{what}:\n  got      {a:?}\n  expected {b:?}");
}

fn body(
    parent: Option<usize>,
    kind: JointKind,
    axis: [f64; 3],
    origin: ([[f64; 3]; 3], [f64; 3]),
    inertial: Inertial,
) -> Body {
    let name = format!("joint{}", parent.map_or(0, |p| p + 1));
    Body { parent, joint: Joint { name, kind, axis, rotation: origin.0, translation: origin.1 }, inertial }
}

fn point_mass(mass: f64, com: [f64; 3]) -> Inertial {
    Inertial { mass, com, inertia: [[0.0; 3]; 3] }
}

/// The planar chain as a tree: joint i about z at the end of link i-1, the
/// point mass m_i at (l_i, 0, 0) in body i's frame, gravity along -y.
fn planar_tree(masses: &[f64], lengths: &[f64], g: f64) -> RigidBodyTree {
    let bodies = (0..masses.len())
        .map(|i| {
            let x = if i == 0 { 0.0 } else { lengths[i - 1] };
            let parent = i.checked_sub(1);
            body(
                parent,
                JointKind::Revolute,
                [0.0, 0.0, 1.0],
                (I3, [x, 0.0, 0.0]),
                point_mass(masses[i], [lengths[i], 0.0, 0.0]),
            )
        })
        .collect();
    RigidBodyTree::new(bodies, [0.0, -g, 0.0]).unwrap()
}

fn random_vec(rng: &mut Rng, lo: f64, hi: f64) -> [f64; 3] {
    [rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)]
}

fn random_rotation(rng: &mut Rng) -> [[f64; 3]; 3] {
    let [r, p, y] = random_vec(rng, -3.0, 3.0);
    rotation_from_rpy(r, p, y)
}

/// A branching tree of 7 bodies (0 <- 1 <- 2 <- 6, 1 <- 3, 0 <- 4 <- 5)
/// with random axes and origins, offset centres of mass, full inertia
/// tensors, and body 3 on a prismatic joint.
fn random_tree(seed: u64, gravity: [f64; 3]) -> RigidBodyTree {
    let mut rng = Rng::new(seed);
    let parents = [None, Some(0), Some(1), Some(1), Some(0), Some(4), Some(2)];
    let bodies = parents
        .iter()
        .enumerate()
        .map(|(i, &parent)| {
            let kind = if i == 3 { JointKind::Prismatic } else { JointKind::Revolute };
            let axis = random_vec(&mut rng, -1.0, 1.0);
            let origin = (random_rotation(&mut rng), random_vec(&mut rng, -0.6, 0.6));
            let principal = random_vec(&mut rng, 0.02, 0.3);
            let r = random_rotation(&mut rng);
            let diag = [[principal[0], 0.0, 0.0], [0.0, principal[1], 0.0], [0.0, 0.0, principal[2]]];
            let inertia = spatial::rotate(&r, &diag);
            let inertia = std::array::from_fn(|a| std::array::from_fn(|b| 0.5 * (inertia[a][b] + inertia[b][a])));
            let inertial = Inertial { mass: rng.uniform(0.5, 2.0), com: random_vec(&mut rng, -0.3, 0.3), inertia };
            body(parent, kind, axis, origin, inertial)
        })
        .collect();
    RigidBodyTree::new(bodies, gravity).unwrap()
}

fn random_state(rng: &mut Rng, n: usize) -> [Vec<f64>; 3] {
    std::array::from_fn(|_| (0..n).map(|_| rng.uniform(-1.5, 1.5)).collect())
}

fn terms(tree: &RigidBodyTree, q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = tree.dof();
    let mut ws = tree.workspace::<f64>();
    let (mut m, mut c, mut g) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
    tree.mass_matrix(q, &mut m, &mut ws).unwrap();
    tree.bias(q, qd, &mut c, &mut ws).unwrap();
    tree.gravity(q, &mut g, &mut ws).unwrap();
    (m, c, g)
}

fn mat_vec(m: &[f64], v: &[f64]) -> Vec<f64> {
    let n = v.len();
    (0..n).map(|i| (0..n).map(|j| m[i * n + j] * v[j]).sum()).collect()
}

/// Reference: `PlanarChain` (absolute angles); with theta = T q (T lower
/// triangular ones), M_rel = T^T M_abs T and forces map by T^T
/// (`torque_absolute_to_relative`).
#[test]
fn planar_tree_reproduces_planar_chain() {
    let mut rng = Rng::new(18);
    for n in 1..=6 {
        let masses: Vec<f64> = (0..n).map(|_| rng.uniform(0.3, 2.0)).collect();
        let lengths: Vec<f64> = (0..n).map(|_| rng.uniform(0.3, 1.2)).collect();
        let chain = PlanarChain::with_gravity(masses.clone(), lengths.clone(), 9.81).unwrap();
        let tree = planar_tree(&masses, &lengths, 9.81);
        let [q, qd, qdd] = random_state(&mut rng, n);
        let abs = |rel: &[f64]| {
            let mut out = vec![0.0; n];
            relative_to_absolute(rel, &mut out).unwrap();
            out
        };
        let to_rel = |f_abs: &[f64]| {
            let mut out = vec![0.0; n];
            torque_absolute_to_relative(f_abs, &mut out).unwrap();
            out
        };
        let (th, thd, thdd) = (abs(&q), abs(&qd), abs(&qdd));
        let mut cws = ChainWorkspace::new(n);
        let (mut m_abs, mut c_abs, mut g_abs, mut tau_abs) =
            (vec![0.0; n * n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        chain.mass_matrix(&th, &mut m_abs, &mut cws).unwrap();
        chain.bias(&th, &thd, &mut c_abs, &mut cws).unwrap();
        chain.gravity(&th, &mut g_abs).unwrap();
        chain.inverse_dynamics(&th, &thd, &thdd, &mut tau_abs, &mut cws).unwrap();
        let m_rel: Vec<f64> = (0..n * n)
            .map(|ab| (ab / n..n).flat_map(|k| (ab % n..n).map(move |j| (k, j))).map(|(k, j)| m_abs[k * n + j]).sum())
            .collect();

        let (m, c, g) = terms(&tree, &q, &qd);
        assert_close("M", &m, &m_rel, 1e-12);
        assert_close("c", &c, &to_rel(&c_abs), 1e-12);
        assert_close("G", &g, &to_rel(&g_abs), 1e-12);
        let mut ws = tree.workspace::<f64>();
        let mut tau = vec![0.0; n];
        tree.inverse_dynamics(&q, &qd, &qdd, &mut tau, &mut ws).unwrap();
        assert_close("inverse dynamics", &tau, &to_rel(&tau_abs), 1e-12);

        let tau_rel: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let mut tau_a = vec![0.0; n];
        torque_relative_to_absolute(&tau_rel, &mut tau_a).unwrap();
        let mut thdd_chain = vec![0.0; n];
        chain.forward_dynamics(&th, &thd, &tau_a, &mut thdd_chain, Algorithm::default(), &mut cws).unwrap();
        let mut qdd_chain = vec![0.0; n];
        absolute_to_relative(&thdd_chain, &mut qdd_chain).unwrap();
        let mut qdd_tree = vec![0.0; n];
        tree.forward_dynamics(&q, &qd, &tau_rel, &mut qdd_tree, &mut ws).unwrap();
        assert_close("forward dynamics", &qdd_tree, &qdd_chain, 1e-12);

        // frame i's origin is joint i, the outer end of link i-1
        let origins = tree.frame_origins(&q).unwrap();
        let mut ends = vec![[0.0; 2]; n];
        chain.positions(&th, &mut ends).unwrap();
        assert_eq!(origins.len(), n + 1);
        assert_eq!(origins[0], [0.0; 3]);
        for i in 1..n {
            assert_close("frame origin", &origins[i + 1], &[ends[i - 1][0], ends[i - 1][1], 0.0], 1e-14);
        }
    }
}

/// Reference: the Cholesky factorisation exists exactly for SPD matrices.
#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng::new(7);
    for seed in 0..5 {
        let tree = random_tree(seed, DEFAULT_GRAVITY);
        let n = tree.dof();
        let [q, qd, _] = random_state(&mut rng, n);
        let (m, _, _) = terms(&tree, &q, &qd);
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                assert!((m[i * n + j] - m[j * n + i]).abs() < 1e-13, "M not symmetric at ({i}, {j})");
            }
            for j in 0..=i {
                let s = m[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
                if i == j {
                    assert!(s > 0.0, "M not positive definite (pivot {i}: {s})");
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + j] = s / l[j * n + j];
                }
            }
        }
    }
}

/// Identities between the recursions: RNEA(ABA(tau)) = tau; M q'' + c + G =
/// RNEA; the RNEA at q' = 0, g = 0, q'' = e_j is column j of the CRBA's M.
#[test]
fn recursions_agree_on_a_random_tree() {
    let mut rng = Rng::new(11);
    for seed in 0..5 {
        let tree = random_tree(seed, DEFAULT_GRAVITY);
        let free = RigidBodyTree::new(tree.bodies().to_vec(), [0.0; 3]).unwrap();
        let n = tree.dof();
        let [q, qd, qdd] = random_state(&mut rng, n);
        let mut ws = tree.workspace::<f64>();
        let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-10.0, 10.0)).collect();
        let (mut acc, mut back) = (vec![0.0; n], vec![0.0; n]);
        tree.forward_dynamics(&q, &qd, &tau, &mut acc, &mut ws).unwrap();
        tree.inverse_dynamics(&q, &qd, &acc, &mut back, &mut ws).unwrap();
        assert_close("inverse(forward(tau))", &back, &tau, 1e-10);

        let (m, c, g) = terms(&tree, &q, &qd);
        let mut rnea = vec![0.0; n];
        tree.inverse_dynamics(&q, &qd, &qdd, &mut rnea, &mut ws).unwrap();
        let sum: Vec<f64> = mat_vec(&m, &qdd).iter().zip(&c).zip(&g).map(|((a, b), c)| a + b + c).collect();
        assert_close("M q'' + c + G", &sum, &rnea, 1e-12);

        let zero = vec![0.0; n];
        for j in 0..n {
            let e: Vec<f64> = (0..n).map(|k| if k == j { 1.0 } else { 0.0 }).collect();
            let mut col = vec![0.0; n];
            free.inverse_dynamics(&q, &zero, &e, &mut col, &mut ws).unwrap();
            let m_col: Vec<f64> = (0..n).map(|i| m[i * n + j]).collect();
            assert_close("RNEA column of M", &col, &m_col, 1e-12);
        }
    }
}

/// An independent forward kinematics over dual numbers: the joint rotation
/// from the unit quaternion (cos q/2, sin q/2 axis), composed from the base.
fn fk_dual(tree: &RigidBodyTree, q: &[Dual64]) -> Vec<(M3<Dual64>, [Dual64; 3])> {
    let d = |x: f64| Dual64::from_re(x);
    let mut out: Vec<(M3<Dual64>, [Dual64; 3])> = Vec::new();
    for (b, &qi) in tree.bodies().iter().zip(q) {
        let r0 = b.joint.rotation.map(|r| r.map(d));
        let p0 = b.joint.translation.map(d);
        let a = b.joint.axis.map(d);
        let (r_rel, p_rel) = match b.joint.kind {
            JointKind::Revolute => {
                let (s, w) = (qi * 0.5).sin_cos();
                let [x, y, z] = a.map(|ai| ai * s);
                let quat: M3<Dual64> = [
                    [w * w + x * x - y * y - z * z, (x * y - w * z) * 2.0, (x * z + w * y) * 2.0],
                    [(x * y + w * z) * 2.0, w * w - x * x + y * y - z * z, (y * z - w * x) * 2.0],
                    [(x * z - w * y) * 2.0, (y * z + w * x) * 2.0, w * w - x * x - y * y + z * z],
                ];
                (spatial::mm(&r0, &quat), p0)
            }
            JointKind::Prismatic => (r0, spatial::add(p0, spatial::mv(&r0, a.map(|ai| ai * qi)))),
        };
        out.push(match b.parent {
            None => (r_rel, p_rel),
            Some(p) => {
                let (rp, pp) = out[p];
                (spatial::mm(&rp, &r_rel), spatial::add(pp, spatial::mv(&rp, p_rel)))
            }
        });
    }
    out
}

/// Reference: the kinetic energy of the bodies, sum 0.5 m |v_com|^2 + 0.5
/// w^T I_com w (w in body axes), the velocities as the dual parts of the
/// independent forward kinematics along q + t q'.
#[test]
fn mass_matrix_gives_the_kinetic_energy() {
    let mut rng = Rng::new(5);
    for seed in 0..5 {
        let tree = random_tree(seed + 100, DEFAULT_GRAVITY);
        let n = tree.dof();
        let [q, qd, _] = random_state(&mut rng, n);
        let qdual: Vec<Dual64> = q.iter().zip(&qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
        let mut energy = 0.0;
        for ((r, p), b) in fk_dual(&tree, &qdual).iter().zip(tree.bodies()) {
            let com = spatial::add(*p, spatial::mv(r, b.inertial.com.map(Dual64::from_re)));
            let v = com.map(|x| x.eps);
            let (rv, rdot) = (r.map(|row| row.map(|x| x.re)), r.map(|row| row.map(|x| x.eps)));
            let wx = spatial::mm(&spatial::transpose(&rv), &rdot); // [w]x in body axes
            let w = [wx[2][1], wx[0][2], wx[1][0]];
            energy +=
                0.5 * b.inertial.mass * spatial::dot(v, v) + 0.5 * spatial::dot(w, spatial::mv(&b.inertial.inertia, w));
        }
        let (m, _, _) = terms(&tree, &q, &qd);
        let quad = 0.5 * qd.iter().zip(mat_vec(&m, &qd)).map(|(a, b)| a * b).sum::<f64>();
        assert!((quad - energy).abs() <= 1e-12 * energy.abs().max(1.0), "0.5 q'^T M q' = {quad}, body energy {energy}");
        let direct = tree.kinetic_energy(&q, &qd, &mut tree.workspace()).unwrap();
        assert!(
            (direct - energy).abs() <= 1e-12 * energy.abs().max(1.0),
            "kinetic_energy = {direct}, body energy {energy}"
        );
    }
}

/// Reference: G = dV/dq with V = -sum m g . p_com, the gradient by dual
/// numbers through the independent forward kinematics.
#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let mut rng = Rng::new(6);
    let g = [0.3, -1.1, -9.81];
    for seed in 0..5 {
        let tree = random_tree(seed + 200, g);
        let n = tree.dof();
        let [q, qd, _] = random_state(&mut rng, n);
        let grad: Vec<f64> = (0..n)
            .map(|j| {
                let qdual: Vec<Dual64> =
                    q.iter().enumerate().map(|(k, &x)| Dual64::new(x, if k == j { 1.0 } else { 0.0 })).collect();
                let mut v = Dual64::from_re(0.0);
                for ((r, p), b) in fk_dual(&tree, &qdual).iter().zip(tree.bodies()) {
                    let com = spatial::add(*p, spatial::mv(r, b.inertial.com.map(Dual64::from_re)));
                    v -= spatial::dot(com, g.map(Dual64::from_re)) * b.inertial.mass;
                }
                v.eps
            })
            .collect();
        let (_, _, gq) = terms(&tree, &q, &qd);
        assert_close("G", &gq, &grad, 1e-12);
    }
}

/// Reference: the same routines run on one lane (`Lanes<1>`) per state, bit
/// for bit, and the `f64` checked entries (libm's sin/cos there) to 1e-12;
/// the gravity-cancelled forward dynamics against the forward dynamics of
/// tau + G(q) (1e-12).
#[test]
fn lanes_equal_single_runs() {
    let tree = random_tree(3, DEFAULT_GRAVITY);
    let n = tree.dof();
    let mut rng = Rng::new(9);
    let states: Vec<[Vec<f64>; 4]> = (0..4)
        .map(|_| {
            let [q, qd, qdd] = random_state(&mut rng, n);
            [q, qd, qdd, (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect()]
        })
        .collect();
    let pack =
        |k: usize| -> Vec<Lanes<4>> { (0..n).map(|j| Lanes(std::array::from_fn(|r| states[r][k][j]))).collect() };
    let (q4, qd4, qdd4, tau4) = (pack(0), pack(1), pack(2), pack(3));
    let mut ws4 = tree.workspace::<Lanes<4>>();
    tree.load(&q4, &mut ws4);
    let z4 = Lanes::<4>::splat(0.0);
    let (mut id4, mut fd4, mut g4) = (vec![z4; n], vec![z4; n], vec![z4; n]);
    tree.inverse_dynamics_loaded(&qd4, &qdd4, &mut id4, &mut ws4);
    tree.forward_dynamics_loaded(&qd4, &tau4, &mut fd4, &mut ws4);
    tree.gravity_loaded(&mut g4, &mut ws4);
    for (r, [q, qd, qdd, tau]) in states.iter().enumerate() {
        let one = |x: &[f64]| -> Vec<Lanes<1>> { x.iter().map(|&v| Lanes([v])).collect() };
        let mut ws1 = tree.workspace::<Lanes<1>>();
        tree.load(&one(q), &mut ws1);
        let z1 = Lanes::<1>::splat(0.0);
        let (mut id1, mut fd1, mut g1) = (vec![z1; n], vec![z1; n], vec![z1; n]);
        tree.inverse_dynamics_loaded(&one(qd), &one(qdd), &mut id1, &mut ws1);
        tree.forward_dynamics_loaded(&one(qd), &one(tau), &mut fd1, &mut ws1);
        tree.gravity_loaded(&mut g1, &mut ws1);
        let lane = |x: &[Lanes<4>]| -> Vec<f64> { x.iter().map(|v| v.0[r]).collect() };
        let single = |x: &[Lanes<1>]| -> Vec<f64> { x.iter().map(|v| v.0[0]).collect() };
        assert_eq!(lane(&id4), single(&id1));
        assert_eq!(lane(&fd4), single(&fd1));
        assert_eq!(lane(&g4), single(&g1));

        let mut ws = tree.workspace::<f64>();
        let (mut id, mut fd, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        tree.inverse_dynamics(q, qd, qdd, &mut id, &mut ws).unwrap();
        tree.forward_dynamics(q, qd, tau, &mut fd, &mut ws).unwrap();
        tree.gravity(q, &mut g, &mut ws).unwrap();
        assert_close("lanes inverse", &lane(&id4), &id, 1e-12);
        assert_close("lanes forward", &lane(&fd4), &fd, 1e-12);
        assert_close("lanes gravity", &lane(&g4), &g, 1e-12);

        // the ABA with gravity cancelled (no base acceleration) against the
        // forward dynamics of tau + G(q), which cancels G inside the ABA
        let mut cancelled = vec![z4; n];
        tree.forward_dynamics_gravity_cancelled_loaded(&qd4, &tau4, &mut cancelled, &mut ws4, &mut vec![z4; n]);
        let tau_g: Vec<f64> = tau.iter().zip(&g).map(|(t, g)| t + g).collect();
        tree.forward_dynamics(q, qd, &tau_g, &mut fd, &mut ws).unwrap();
        assert_close("gravity cancelled", &lane(&cancelled), &fd, 1e-12);
    }
}

/// Reference: point masses summed directly, m = sum m_k, c = sum m_k x_k / m,
/// I = sum m_k (|x_k - c|^2 1 - (x_k - c)(x_k - c)^T); the attached body is
/// itself two point masses, so its own inertia is rotated in as well.
#[test]
fn merged_inertial_equals_the_point_mass_sum() {
    let point_sum = |pts: &[(f64, [f64; 3])]| {
        let mass: f64 = pts.iter().map(|p| p.0).sum();
        let com = pts.iter().fold([0.0; 3], |c, &(m, x)| spatial::add(c, spatial::scale(x, m / mass)));
        let inertia = pts
            .iter()
            .fold([[0.0; 3]; 3], |i, &(m, x)| spatial::madd(&i, &spatial::point_inertia(spatial::sub(x, com), m)));
        Inertial { mass, com, inertia }
    };
    let (rot, t) = (rotation_from_rpy(0.4, -1.1, 2.3), [0.2, -0.5, 0.9]);
    let a = point_mass(1.5, [0.1, 0.2, -0.3]);
    // two point masses: a 1.5 kg mass and a 0.7 kg one at (0.3, 0.1, 0.2) in the attached frame
    let b = point_mass(0.7, [0.3, 0.1, 0.2]);
    let direct = point_sum(&[(1.5, a.com), (0.7, spatial::add(spatial::mv(&rot, b.com), t))]);
    let merged = a.merged(&b, rot, t);
    assert!((merged.mass - direct.mass).abs() < 1e-15);
    assert_close("com", &merged.com, &direct.com, 1e-14);
    assert_close("inertia", merged.inertia.as_flattened(), direct.inertia.as_flattened(), 1e-14);

    // the attached body as 0.4 kg at c +- d: inertia 0.4 (|d|^2 1 - d d^T) about c
    let (c, dv) = ([0.3, 0.1, 0.2], [0.05, -0.2, 0.1]);
    let pair = point_sum(&[(0.2, spatial::add(c, dv)), (0.2, spatial::sub(c, dv))]);
    let world = |x: [f64; 3]| spatial::add(spatial::mv(&rot, x), t);
    let direct = point_sum(&[(1.5, a.com), (0.2, world(spatial::add(c, dv))), (0.2, world(spatial::sub(c, dv)))]);
    let merged = a.merged(&pair, rot, t);
    assert_close("com (extended)", &merged.com, &direct.com, 1e-14);
    assert_close("inertia (extended)", merged.inertia.as_flattened(), direct.inertia.as_flattened(), 1e-14);
}

/// Reference: URDF's convention written out as the product Rz(y) Ry(p) Rx(r).
#[test]
fn rpy_is_urdf_convention() {
    let (r, p, y): (f64, f64, f64) = (0.3, -0.7, 1.9);
    let rx = [[1.0, 0.0, 0.0], [0.0, r.cos(), -r.sin()], [0.0, r.sin(), r.cos()]];
    let ry = [[p.cos(), 0.0, p.sin()], [0.0, 1.0, 0.0], [-p.sin(), 0.0, p.cos()]];
    let rz = [[y.cos(), -y.sin(), 0.0], [y.sin(), y.cos(), 0.0], [0.0, 0.0, 1.0]];
    let expected = spatial::mm(&rz, &spatial::mm(&ry, &rx));
    assert_close("rpy", rotation_from_rpy(r, p, y).as_flattened(), expected.as_flattened(), 1e-15);
}

fn arg_of(err: crate::error::CoreError) -> String {
    match err {
        crate::error::CoreError::InvalidArgument { arg, message } => {
            assert!(!message.is_empty());
            arg
        }
        other => panic!("expected InvalidArgument, got {other:?}"),
    }
}

/// Invalid trees and slices give errors naming the culprit, not panics.
#[test]
fn invalid_input_is_an_error() {
    let good = random_tree(1, DEFAULT_GRAVITY);
    let bad = |f: &dyn Fn(&mut Vec<Body>)| {
        let mut bodies = good.bodies().to_vec();
        f(&mut bodies);
        arg_of(RigidBodyTree::new(bodies, DEFAULT_GRAVITY).unwrap_err())
    };
    assert_eq!(bad(&|b| b[2].inertial.mass = f64::NAN), "bodies[2].inertial.mass");
    assert_eq!(bad(&|b| b[2].inertial.mass = -1.0), "bodies[2].inertial.mass");
    assert_eq!(bad(&|b| b[4].joint.axis = [0.0; 3]), "bodies[4].joint.axis");
    assert_eq!(bad(&|b| b[4].joint.axis[1] = f64::INFINITY), "bodies[4].joint.axis");
    assert_eq!(bad(&|b| b[3].parent = Some(3)), "bodies[3].parent");
    assert_eq!(bad(&|b| b[3].parent = Some(5)), "bodies[3].parent");
    assert_eq!(bad(&|b| b[1].joint.translation[0] = f64::NAN), "bodies[1].joint.translation");
    assert_eq!(bad(&|b| b[1].joint.rotation[0][0] = 2.0), "bodies[1].joint.rotation");
    assert_eq!(
        bad(&|b| b[1].joint.rotation = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        "bodies[1].joint.rotation"
    );
    assert_eq!(bad(&|b| b[0].inertial.com[2] = f64::NEG_INFINITY), "bodies[0].inertial.com");
    assert_eq!(bad(&|b| b[5].inertial.inertia[0][1] += 0.1), "bodies[5].inertial.inertia");
    assert_eq!(
        bad(&|b| b[5].inertial.inertia = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
        "bodies[5].inertial.inertia"
    );
    assert_eq!(bad(&|b| b[6].inertial.mass = 0.0), "bodies[6].inertial.mass");
    assert_eq!(arg_of(RigidBodyTree::new(vec![], DEFAULT_GRAVITY).unwrap_err()), "bodies");
    assert_eq!(arg_of(RigidBodyTree::new(good.bodies().to_vec(), [0.0, f64::NAN, 0.0]).unwrap_err()), "gravity");

    let n = good.dof();
    let mut ws = good.workspace::<f64>();
    let (short, ok) = (vec![0.0; n - 1], vec![0.0; n]);
    let mut out = vec![0.0; n];
    let mut m = vec![0.0; n * n];
    assert_eq!(arg_of(good.mass_matrix(&short, &mut m, &mut ws).unwrap_err()), "theta");
    assert_eq!(arg_of(good.mass_matrix(&ok, &mut out, &mut ws).unwrap_err()), "mass matrix");
    assert_eq!(arg_of(good.bias(&ok, &short, &mut out, &mut ws).unwrap_err()), "dtheta");
    assert_eq!(arg_of(good.gravity(&ok, &mut m, &mut ws).unwrap_err()), "gravity");
    assert_eq!(arg_of(good.inverse_dynamics(&ok, &ok, &short, &mut out, &mut ws).unwrap_err()), "ddtheta");
    assert_eq!(arg_of(good.forward_dynamics(&ok, &ok, &short, &mut out, &mut ws).unwrap_err()), "tau");
    assert_eq!(arg_of(good.frame_origins(&short).unwrap_err()), "q");
    // a workspace of the wrong size is resized, not an error
    let mut small = TreeWorkspace::<f64>::new(2);
    good.gravity(&ok, &mut out, &mut small).unwrap();
}

/// Reference: Lagrange's equations give c = M' q' - 0.5 d/dq (q'^T M q'),
/// with M' = dM/dt along q' and the gradient both by dual numbers through
/// the tree's own M (the CRBA over `Dual64`): an independent check of the
/// RNEA's velocity terms on a 3-D tree.
#[test]
fn bias_is_the_christoffel_form_of_the_mass_matrix() {
    let mut rng = Rng::new(13);
    for seed in 0..3 {
        let tree = random_tree(seed + 300, DEFAULT_GRAVITY);
        let n = tree.dof();
        let [q, qd, _] = random_state(&mut rng, n);
        let mut wsd = tree.workspace::<Dual64>();
        let dual_m = |dir: &[f64], wsd: &mut TreeWorkspace<Dual64>| {
            let qq: Vec<Dual64> = q.iter().zip(dir).map(|(&x, &d)| Dual64::new(x, d)).collect();
            let mut m = vec![Dual64::from_re(0.0); n * n];
            tree.mass_matrix(&qq, &mut m, wsd).unwrap();
            m.iter().map(|x| x.eps).collect::<Vec<f64>>()
        };
        let mdot = dual_m(&qd, &mut wsd);
        let mut c = mat_vec(&mdot, &qd);
        for (k, ck) in c.iter_mut().enumerate() {
            let e: Vec<f64> = (0..n).map(|j| if j == k { 1.0 } else { 0.0 }).collect();
            let dm = dual_m(&e, &mut wsd);
            *ck -= 0.5 * qd.iter().zip(mat_vec(&dm, &qd)).map(|(a, b)| a * b).sum::<f64>();
        }
        let (_, bias, _) = terms(&tree, &q, &qd);
        assert_close("c", &bias, &c, 1e-12);
    }
}

#[test]
fn free_motion_as_an_ode_has_the_exact_second_derivative() {
    use crate::integrate::system::OdeSystem;
    use crate::models::{FreeArm, FreeModel};
    // the tree: y'' against a central difference of f along f (step 1e-6: error ~1e-12 relative)
    let tree = random_tree(11, DEFAULT_GRAVITY);
    let n = tree.dof();
    let mut rng = Rng::new(5);
    let [q, qd, tau] = random_state(&mut rng, n);
    let mut sys = FreeModel::new(tree, tau).unwrap();
    let y: Vec<f64> = q.iter().chain(&qd).copied().collect();
    let (mut f, mut ydd) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    sys.rhs(0.0, &y, &mut f).unwrap();
    assert!(sys.second_derivative(0.0, &y, &f, &mut ydd).unwrap());
    let h = 1e-6;
    let (mut fp, mut fm) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    let yp: Vec<f64> = y.iter().zip(&f).map(|(a, b)| a + h * b).collect();
    let ym: Vec<f64> = y.iter().zip(&f).map(|(a, b)| a - h * b).collect();
    sys.rhs(0.0, &yp, &mut fp).unwrap();
    sys.rhs(0.0, &ym, &mut fm).unwrap();
    let diff: Vec<f64> = fp.iter().zip(&fm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
    assert_close("y'' by dual numbers against differences", &ydd, &diff, 1e-7);
    // the planar chain through the generic system against its own FreeArm (its Linearizer's y'')
    let chain = PlanarChain::new(vec![1.0, 0.7, 1.3], vec![0.8, 0.5, 0.6]).unwrap();
    let tau = vec![0.3, -0.2, 0.1];
    let mut generic = FreeModel::new(chain.clone(), tau.clone()).unwrap();
    let mut own = FreeArm::new(chain, tau).unwrap();
    let y = [0.4, -0.3, 1.1, 0.5, -0.7, 0.2];
    let (mut f1, mut f2, mut d1, mut d2) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    generic.rhs(0.0, &y, &mut f1).unwrap();
    own.rhs(0.0, &y, &mut f2).unwrap();
    assert_close("rhs", &f1, &f2, 1e-13);
    generic.second_derivative(0.0, &y, &f1, &mut d1).unwrap();
    own.second_derivative(0.0, &y, &f2, &mut d2).unwrap();
    assert_close("y''", &d1, &d2, 1e-12);
    assert!(FreeModel::new(random_tree(1, DEFAULT_GRAVITY), vec![0.0; 3]).is_err());
}

#[test]
fn viscous_damping_is_a_force_against_the_rates() {
    let tree = random_tree(3, DEFAULT_GRAVITY);
    let n = tree.dof();
    let d: Vec<f64> = (0..n).map(|i| 0.1 * (i + 1) as f64).collect();
    let damped = tree.clone().with_damping(d.clone()).unwrap();
    let mut rng = Rng::new(9);
    let [q, qd, tau] = random_state(&mut rng, n);
    let (mut ws, mut wd) = (tree.workspace(), damped.workspace());
    // bias gains D q' and nothing else; M and G are the undamped tree's
    let (mut b, mut bd) = (vec![0.0; n], vec![0.0; n]);
    tree.bias(&q, &qd, &mut b, &mut ws).unwrap();
    damped.bias(&q, &qd, &mut bd, &mut wd).unwrap();
    let expected: Vec<f64> = (0..n).map(|i| b[i] + d[i] * qd[i]).collect();
    assert_close("bias + D q'", &bd, &expected, 1e-13);
    // forward dynamics of the damped tree = undamped forward dynamics under tau - D q'
    let (mut a, mut ad) = (vec![0.0; n], vec![0.0; n]);
    let reduced: Vec<f64> = (0..n).map(|i| tau[i] - d[i] * qd[i]).collect();
    tree.forward_dynamics(&q, &qd, &reduced, &mut a, &mut ws).unwrap();
    damped.forward_dynamics(&q, &qd, &tau, &mut ad, &mut wd).unwrap();
    assert_close("ABA with damping", &ad, &a, 1e-12);
    let mut back = vec![0.0; n];
    damped.inverse_dynamics(&q, &qd, &ad, &mut back, &mut wd).unwrap();
    assert_close("inverse(forward(tau))", &back, &tau, 1e-11);
    assert!(tree.clone().with_damping(vec![-1.0; n]).is_err());
    assert!(tree.clone().with_damping(vec![0.0; 2]).is_err());
    assert_eq!(tree.with_damping(vec![0.0; n]).unwrap().damping(), vec![0.0; n]);
}

/// The skew products leave out the skew matrix's zeros and nothing else: the
/// same bits as the full 3x3 products (a product with an exact zero adds nothing).
#[test]
fn skew_products_are_the_full_products_bit_for_bit() {
    let mut rng = Rng::new(29);
    for _ in 0..200 {
        let p = random_vec(&mut rng, -2.0, 2.0);
        let m: M3<f64> = std::array::from_fn(|_| random_vec(&mut rng, -3.0, 3.0));
        let sp = spatial::skew(p);
        assert_eq!(spatial::skew_mul(p, &m), spatial::mm(&sp, &m));
        assert_eq!(spatial::mul_skew(&m, p), spatial::mm(&m, &sp));
    }
}

/// `z_to(axis)` is a rotation taking e_z to the axis, on random axes of either
/// sign of z and near -z (where the unflipped formula divides by 1 + z ~ 0),
/// and exact for the coordinate axes (entries 0 and +-1, checked against the
/// rotations written out by hand).
#[test]
fn z_to_is_a_rotation_onto_the_axis() {
    let mut rng = Rng::new(31);
    let mut axes: Vec<[f64; 3]> = (0..200).map(|_| random_vec(&mut rng, -1.0, 1.0)).collect();
    axes.push([1e-9, -2e-9, -1.0]);
    for a in axes {
        let n = spatial::dot(a, a).sqrt();
        let a = spatial::scale(a, 1.0 / n);
        let r = z_to(a);
        assert_close("A e_z", &[r[0][2], r[1][2], r[2][2]], &a, 1e-15);
        let rtr = spatial::mm(&spatial::transpose(&r), &r);
        assert_close("A^T A", rtr.as_flattened(), I3.as_flattened(), 1e-15);
        assert!((spatial::dot(r[0], spatial::cross(r[1], r[2])) - 1.0).abs() < 1e-14);
    }
    assert_eq!(z_to([0.0, 0.0, 1.0]), I3);
    assert_eq!(z_to([0.0, 0.0, -1.0]), [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(z_to([1.0, 0.0, 0.0]), [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
    assert_eq!(z_to([0.0, 1.0, 0.0]), [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]);
    assert_eq!(z_to([-1.0, 0.0, 0.0]), [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]);
    assert_eq!(z_to([0.0, -1.0, 0.0]), [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]);
}

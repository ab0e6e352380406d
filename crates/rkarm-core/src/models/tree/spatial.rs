//! The small linear algebra of the tree's dynamics, over [`Real`]: 3-vectors,
//! 3x3 matrices, spatial (6-D) motion and force vectors in body coordinates,
//! and the two forms of a spatial inertia.
//!
//! Conventions (Featherstone, Rigid Body Dynamics Algorithms, 2008, ch. 2):
//! a motion vector is `[angular velocity, linear velocity of the point at the
//! frame origin]`, a force vector `[moment about the frame origin, force]`,
//! both in the frame's coordinates. A frame's pose in its parent is
//! `(r, p)`: `r` maps child coordinates to parent coordinates and `p` is the
//! child origin in parent coordinates.

use crate::models::Real;

/// A 3-vector.
pub(crate) type V3<T> = [T; 3];
/// A 3x3 matrix, row-major.
pub(crate) type M3<T> = [[T; 3]; 3];
/// A spatial motion or force vector: `[angular part, linear part]`.
pub(crate) type Sv<T> = [V3<T>; 2];

#[inline(always)]
pub(crate) fn zero<T: Real>() -> T {
    T::splat(0.0)
}

#[inline(always)]
pub(crate) fn zero_v<T: Real>() -> V3<T> {
    [zero(); 3]
}

#[inline(always)]
pub(crate) fn zero_m<T: Real>() -> M3<T> {
    [[zero(); 3]; 3]
}

#[inline(always)]
pub(crate) fn zero_sv<T: Real>() -> Sv<T> {
    [zero_v(); 2]
}

#[inline(always)]
pub(crate) fn splat_v<T: Real>(x: &[f64; 3]) -> V3<T> {
    x.map(T::splat)
}

#[inline(always)]
pub(crate) fn splat_m<T: Real>(x: &[[f64; 3]; 3]) -> M3<T> {
    x.map(|r| r.map(T::splat))
}

#[inline(always)]
pub(crate) fn add<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
pub(crate) fn sub<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn scale<T: Real>(a: V3<T>, s: T) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
pub(crate) fn dot<T: Real>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn cross<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `m v`.
#[inline(always)]
pub(crate) fn mv<T: Real>(m: &M3<T>, v: V3<T>) -> V3<T> {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// `m^T v`.
#[inline(always)]
pub(crate) fn mtv<T: Real>(m: &M3<T>, v: V3<T>) -> V3<T> {
    let mut out = zero_v();
    for (row, &vi) in m.iter().zip(&v) {
        out = add(out, scale(*row, vi));
    }
    out
}

#[inline(always)]
pub(crate) fn transpose<T: Real>(m: &M3<T>) -> M3<T> {
    std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]))
}

/// `a b`.
#[inline(always)]
pub(crate) fn mm<T: Real>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let bt = transpose(b);
    std::array::from_fn(|i| std::array::from_fn(|j| dot(a[i], bt[j])))
}

#[inline(always)]
pub(crate) fn madd<T: Real>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    std::array::from_fn(|i| add(a[i], b[i]))
}

#[inline(always)]
pub(crate) fn msub<T: Real>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    std::array::from_fn(|i| sub(a[i], b[i]))
}

/// `a b^T s`.
#[inline(always)]
pub(crate) fn outer<T: Real>(a: V3<T>, b: V3<T>, s: T) -> M3<T> {
    std::array::from_fn(|i| scale(b, a[i] * s))
}

/// The 3x3 identity.
pub(crate) fn identity() -> M3<f64> {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }))
}

/// `[a]x`, the matrix of `v -> a x v`.
#[inline(always)]
pub(crate) fn skew<T: Real>(a: V3<T>) -> M3<T> {
    let z = zero();
    [[z, -a[2], a[1]], [a[2], z, -a[0]], [-a[1], a[0], z]]
}

/// `[p]x m`, with the skew matrix's zeros left out (the same bits as
/// `mm(&skew(p), m)`: a product with an exact zero adds nothing).
#[inline(always)]
pub(crate) fn skew_mul<T: Real>(p: V3<T>, m: &M3<T>) -> M3<T> {
    std::array::from_fn(|j| {
        let (k, l) = ((j + 1) % 3, (j + 2) % 3);
        std::array::from_fn(|c| p[k] * m[l][c] - p[l] * m[k][c])
    })
}

/// `m [p]x`, with the skew matrix's zeros left out (the same bits as `mm(m, &skew(p))`).
#[inline(always)]
pub(crate) fn mul_skew<T: Real>(m: &M3<T>, p: V3<T>) -> M3<T> {
    std::array::from_fn(|r| {
        std::array::from_fn(|j| {
            let (k, l) = ((j + 1) % 3, (j + 2) % 3);
            m[r][k] * p[l] - m[r][l] * p[k]
        })
    })
}

/// The symmetric matrix with upper triangle `f(i, j)`, `i <= j` (each entry
/// computed once: the compiler merges the mirrored calls, which are the same
/// arithmetic on the same operands).
#[inline(always)]
pub(crate) fn symmetric<T: Real>(f: impl Fn(usize, usize) -> T) -> M3<T> {
    std::array::from_fn(|i| std::array::from_fn(|j| f(i.min(j), i.max(j))))
}

/// `r a r^T` for a symmetric `a`, exactly symmetric (the upper triangle, mirrored).
#[inline(always)]
pub(crate) fn rotate_symmetric<T: Real>(r: &M3<T>, a: &M3<T>) -> M3<T> {
    let ra = mm(r, a);
    symmetric(|i, j| dot(ra[i], r[j]))
}

/// `r a r^T`: a matrix of child coordinates in parent coordinates.
#[inline(always)]
pub(crate) fn rotate<T: Real>(r: &M3<T>, a: &M3<T>) -> M3<T> {
    mm(&mm(r, a), &transpose(r))
}

/// `s (|c|^2 1 - c c^T) = -s [c]x [c]x`: a point mass's inertia about the origin.
#[inline(always)]
pub(crate) fn point_inertia<T: Real>(c: V3<T>, s: T) -> M3<T> {
    let d = dot(c, c) * s;
    let mut out = outer(c, c, -s);
    for (i, row) in out.iter_mut().enumerate() {
        row[i] += d;
    }
    out
}

/// A parent's motion vector in the child's coordinates: `X m` with
/// `X = [r^T 0; -r^T [p]x r^T]` (Featherstone eq. 2.24).
#[inline(always)]
pub(crate) fn motion_to_child<T: Real>(r: &M3<T>, p: V3<T>, m: Sv<T>) -> Sv<T> {
    [mtv(r, m[0]), mtv(r, add(m[1], cross(m[0], p)))]
}

/// A child's force vector in the parent's coordinates: `X^T f`.
#[inline(always)]
pub(crate) fn force_to_parent<T: Real>(r: &M3<T>, p: V3<T>, f: Sv<T>) -> Sv<T> {
    let lin = mv(r, f[1]);
    [add(mv(r, f[0]), cross(p, lin)), lin]
}

/// `v x* f`, the spatial cross product of a motion and a force vector (eq. 2.32).
#[inline(always)]
pub(crate) fn cross_force<T: Real>(v: Sv<T>, f: Sv<T>) -> Sv<T> {
    [add(cross(v[0], f[0]), cross(v[1], f[1])), cross(v[0], f[1])]
}

#[inline(always)]
pub(crate) fn add_sv<T: Real>(a: Sv<T>, b: Sv<T>) -> Sv<T> {
    [add(a[0], b[0]), add(a[1], b[1])]
}

#[inline(always)]
pub(crate) fn scale_sv<T: Real>(a: Sv<T>, s: T) -> Sv<T> {
    [scale(a[0], s), scale(a[1], s)]
}

/// A rigid body's spatial inertia about a frame origin as `(m, h = m c,
/// I_O)`, `c` the centre of mass and `I_O` the rotational inertia about the
/// origin (Featherstone eq. 2.63): composites add field by field, and no
/// operation divides by the mass (a massless body is fine).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigidInertia<T> {
    pub(crate) m: T,
    pub(crate) h: V3<T>,
    pub(crate) i: M3<T>,
}

impl<T: Real> RigidInertia<T> {
    #[inline(always)]
    pub(crate) fn zero() -> RigidInertia<T> {
        RigidInertia { m: zero(), h: zero_v(), i: zero_m() }
    }

    #[inline(always)]
    pub(crate) fn splat(x: &RigidInertia<f64>) -> RigidInertia<T> {
        RigidInertia { m: T::splat(x.m), h: splat_v(&x.h), i: splat_m(&x.i) }
    }

    /// The momentum `I v`: `[I_O w + h x v_O, m v_O - h x w]`.
    #[inline(always)]
    pub(crate) fn apply(&self, v: Sv<T>) -> Sv<T> {
        [add(mv(&self.i, v[0]), cross(self.h, v[1])), sub(scale(v[1], self.m), cross(self.h, v[0]))]
    }

    /// The same inertia in a frame turned by `a` about the same origin
    /// (`x_old = a x_new`): `(m, a^T h, a^T I_O a)`.
    pub(crate) fn turned(&self, a: &M3<T>) -> RigidInertia<T> {
        let at = transpose(a);
        RigidInertia { m: self.m, h: mv(&at, self.h), i: rotate(&at, &self.i) }
    }

    #[inline(always)]
    pub(crate) fn add(&self, o: &RigidInertia<T>) -> RigidInertia<T> {
        RigidInertia { m: self.m + o.m, h: add(self.h, o.h), i: madd(&self.i, &o.i) }
    }

    /// The inertia in the parent frame, the child's pose there `(r, p)`:
    /// `X^T I X` (eq. 2.66), by `h' = r h + m p` and the parallel-axis shift
    /// `I' = r I r^T - [h_r]x [p]x - [p]x [h_r]x - m [p]x [p]x`, `h_r = r h`.
    #[inline(always)]
    pub(crate) fn in_parent(&self, r: &M3<T>, p: V3<T>) -> RigidInertia<T> {
        let hr = mv(r, self.h);
        let (sp, sh) = (skew(p), skew(hr));
        let shift = madd(&mm(&sh, &sp), &mm(&sp, &sh));
        let i = madd(&msub(&rotate(r, &self.i), &shift), &point_inertia(p, self.m));
        RigidInertia { m: self.m, h: add(hr, scale(p, self.m)), i }
    }
}

/// A symmetric 6x6 (articulated-body) inertia as blocks `[a b; b^T c]`
/// acting on `[angular; linear]` motion (Featherstone ch. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArtInertia<T> {
    pub(crate) a: M3<T>,
    pub(crate) b: M3<T>,
    pub(crate) c: M3<T>,
}

impl<T: Real> ArtInertia<T> {
    /// A rigid body's 6x6 inertia: `a = I_O`, `b = [h]x`, `c = m 1`.
    #[inline(always)]
    pub(crate) fn from_rigid(x: &RigidInertia<T>) -> ArtInertia<T> {
        let mut c = zero_m();
        for (k, row) in c.iter_mut().enumerate() {
            row[k] = x.m;
        }
        ArtInertia { a: x.i, b: skew(x.h), c }
    }

    /// `I m = [a w + b v, b^T w + c v]`.
    #[inline(always)]
    pub(crate) fn apply(&self, m: Sv<T>) -> Sv<T> {
        [add(mv(&self.a, m[0]), mv(&self.b, m[1])), add(mtv(&self.b, m[0]), mv(&self.c, m[1]))]
    }

    #[inline(always)]
    pub(crate) fn add(&self, o: &ArtInertia<T>) -> ArtInertia<T> {
        ArtInertia { a: madd(&self.a, &o.a), b: madd(&self.b, &o.b), c: madd(&self.c, &o.c) }
    }

    /// `self - u u^T s` (the rank-one update `I^a = I^A - U D^-1 U^T`),
    /// the diagonal blocks kept exactly symmetric.
    #[inline(always)]
    pub(crate) fn sub_outer(&self, u: Sv<T>, s: T) -> ArtInertia<T> {
        let (w, v) = (scale(u[0], s), scale(u[1], s));
        ArtInertia {
            a: symmetric(|i, j| self.a[i][j] - w[i] * u[0][j]),
            b: msub(&self.b, &outer(u[0], u[1], s)),
            c: symmetric(|i, j| self.c[i][j] - v[i] * u[1][j]),
        }
    }

    /// `X^T I X` in the parent frame, the child's pose there `(r, p)`: rotate
    /// every block, then with `P = [p]x`: `a' = a + P b^T - b P - P c P`,
    /// `b' = b + P c`, `c' = c`. `a` and `c` are symmetric, and so is `a'`
    /// (`-b P = (P b^T)^T`, as `P^T = -P`): only their upper triangles are computed.
    #[inline(always)]
    pub(crate) fn in_parent(&self, r: &M3<T>, p: V3<T>) -> ArtInertia<T> {
        let (a, b, c) = (rotate_symmetric(r, &self.a), rotate(r, &self.b), rotate_symmetric(r, &self.c));
        let pc = skew_mul(p, &c);
        let (pbt, pcp) = (skew_mul(p, &transpose(&b)), mul_skew(&pc, p));
        let a = symmetric(|i, j| a[i][j] + pbt[i][j] + pbt[j][i] - pcp[i][j]);
        ArtInertia { a, b: madd(&b, &pc), c }
    }
}

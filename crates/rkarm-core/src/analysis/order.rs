//! Order conditions of an explicit Runge-Kutta tableau over rooted trees,
//! in any number type (exact `BigRational`, or `f64` for speed).
//!
//! For a tree t, the stage vector Phi(t) (length s) is 1 for the single node
//! and Phi(u) .* (A Phi(v)) for t = u * v; the elementary weight is b . Phi(t),
//! and the order condition is b . Phi(t) = 1 / gamma(t).

use crate::analysis::trees::TreeSet;
use num_traits::{FromPrimitive, Num};

/// Residuals b . Phi(t) - 1/gamma(t) for every tree in `set`, in index order.
/// `a` is the full s x s coefficient matrix (explicit: zero on and above the diagonal).
pub fn residuals<T: Clone + Num + FromPrimitive>(set: &TreeSet, a: &[Vec<T>], b: &[T]) -> Vec<T> {
    let phi = stage_vectors(set, a);
    set.trees.iter().zip(&phi).map(|(tree, v)| dot(b, v) - T::one() / from_u128::<T>(tree.gamma)).collect()
}

/// Phi(t) for every tree of the set.
pub fn stage_vectors<T: Clone + Num>(set: &TreeSet, a: &[Vec<T>]) -> Vec<Vec<T>> {
    let s = a.len();
    let mut phi: Vec<Vec<T>> = Vec::with_capacity(set.trees.len());
    let mut a_phi: Vec<Option<Vec<T>>> = vec![None; set.trees.len()];
    for tree in &set.trees {
        let v = match tree.split {
            None => vec![T::one(); s],
            Some((u, w)) => {
                if a_phi[w].is_none() {
                    a_phi[w] = Some(mat_vec(a, &phi[w]));
                }
                let aw = a_phi[w].as_ref().unwrap();
                phi[u].iter().zip(aw).map(|(x, y)| x.clone() * y.clone()).collect()
            }
        };
        phi.push(v);
    }
    phi
}

fn mat_vec<T: Clone + Num>(a: &[Vec<T>], v: &[T]) -> Vec<T> {
    a.iter()
        .enumerate()
        .map(|(i, row)| {
            // explicit: only j < i contribute
            row.iter().take(i).zip(v).fold(
                T::zero(),
                |acc, (x, y)| {
                    if x.is_zero() {
                        acc
                    } else {
                        acc + x.clone() * y.clone()
                    }
                },
            )
        })
        .collect()
}

fn dot<T: Clone + Num>(b: &[T], v: &[T]) -> T {
    b.iter().zip(v).fold(T::zero(), |acc, (x, y)| if x.is_zero() { acc } else { acc + x.clone() * y.clone() })
}

fn from_u128<T: FromPrimitive>(n: u128) -> T {
    T::from_u128(n).expect("gamma fits the number type")
}

/// The largest p such that every tree of order <= p has |residual| <= tol,
/// capped at the set's maximum order.
pub fn order_from_residuals<T, F>(set: &TreeSet, residuals: &[T], within: F) -> usize
where
    F: Fn(&T) -> bool,
{
    for p in 1..=set.max_order() {
        if set.range(p).any(|i| !within(&residuals[i])) {
            return p - 1;
        }
    }
    set.max_order()
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_rational::BigRational;

    fn q(s: &str) -> BigRational {
        crate::methods::number::parse_exact(s).unwrap()
    }

    fn rk4() -> (Vec<Vec<BigRational>>, Vec<BigRational>) {
        let z = q("0");
        let a = vec![
            vec![z.clone(), z.clone(), z.clone(), z.clone()],
            vec![q("1/2"), z.clone(), z.clone(), z.clone()],
            vec![z.clone(), q("1/2"), z.clone(), z.clone()],
            vec![z.clone(), z.clone(), q("1"), z.clone()],
        ];
        (a, vec![q("1/6"), q("1/3"), q("1/3"), q("1/6")])
    }

    #[test]
    fn classical_rk4_has_order_four_exactly() {
        let set = TreeSet::up_to(5);
        let (a, b) = rk4();
        let r = residuals(&set, &a, &b);
        let p = order_from_residuals(&set, &r, |x: &BigRational| num_traits::Zero::is_zero(x));
        assert_eq!(p, 4);
        // the tall tree [[[[τ]]]] of order 5: b A^3 c = 1/24 * 0 ... known value 0 vs 1/120
        let float_r = residuals(
            &set,
            &a.iter().map(|r| r.iter().map(crate::methods::number::to_f64).collect()).collect::<Vec<Vec<f64>>>(),
            &b.iter().map(crate::methods::number::to_f64).collect::<Vec<f64>>(),
        );
        let pf = order_from_residuals(&set, &float_r, |x: &f64| x.abs() < 1e-14);
        assert_eq!(pf, 4);
    }
}

/// Exact order conditions without fractions: with D the common denominator
/// of A, the integer vectors Psi(t) = D^(|t|-1) Phi(t) satisfy
/// Psi(u * v) = Psi(u) .* (D A) Psi(v), so no gcd is ever taken. This is what
/// makes the exact check of a 16-stage method with 40-digit decimals fast.
pub mod exact {
    use crate::analysis::trees::TreeSet;
    use num_bigint::BigInt;
    use num_integer::Integer;
    use num_rational::BigRational;
    use num_traits::{One, Signed, Zero};

    pub struct ScaledTableau {
        d: BigInt,
        a: Vec<Vec<BigInt>>,
        /// D^2 alpha: the second-derivative column of a limiting formula,
        /// which enters every stage's coefficient of the tree [τ] only.
        alpha: Option<Vec<BigInt>>,
    }

    fn common_denominator<'a>(xs: impl Iterator<Item = &'a BigRational>) -> BigInt {
        xs.fold(BigInt::one(), |acc, x| acc.lcm(x.denom()))
    }

    impl ScaledTableau {
        pub fn new(a: &[Vec<BigRational>]) -> Self {
            let d = common_denominator(a.iter().flatten());
            let a = a.iter().map(|row| row.iter().map(|x| (x * &d).to_integer()).collect()).collect();
            ScaledTableau { d, a, alpha: None }
        }

        /// A limiting formula: stage i is y + h sum_j a_ij f_j + h^2 alpha_i y''.
        /// In the B-series, h^2 y'' = h^2 F(`[τ]`) adds alpha_i to the stage's
        /// coefficient of `[τ]` (and to nothing else), so `Phi_i(u * [τ])` gets
        /// the factor `(A Phi([τ]) + alpha)_i`.
        pub fn with_alpha(a: &[Vec<BigRational>], alpha: &[BigRational]) -> Self {
            let d = common_denominator(a.iter().flatten().chain(alpha));
            let scaled = |x: &BigRational| (x * &d).to_integer();
            let a = a.iter().map(|row| row.iter().map(scaled).collect()).collect();
            let d2 = &d * &d;
            let alpha = Some(alpha.iter().map(|x| (x * &d2).to_integer()).collect());
            ScaledTableau { d, a, alpha }
        }

        /// Psi(t) for every tree of `set` with order <= `max_order`, computed
        /// order by order; `psi` is extended in place (reuse across calls).
        fn extend(&self, set: &TreeSet, psi: &mut Vec<Vec<BigInt>>, a_psi: &mut Vec<Option<Vec<BigInt>>>, upto: usize) {
            let s = self.a.len();
            while psi.len() < upto {
                let tree = &set.trees[psi.len()];
                let v = match tree.split {
                    None => vec![BigInt::one(); s],
                    Some((u, w)) => {
                        if a_psi[w].is_none() {
                            let mut v = self.mat_vec(&psi[w]);
                            // tree index 1 is [τ], the only tree of order 2
                            if let (Some(alpha), 1) = (&self.alpha, w) {
                                for (x, al) in v.iter_mut().zip(alpha) {
                                    *x += al;
                                }
                            }
                            a_psi[w] = Some(v);
                        }
                        let aw = a_psi[w].as_ref().unwrap();
                        psi[u].iter().zip(aw).map(|(x, y)| x * y).collect()
                    }
                };
                psi.push(v);
                a_psi.push(None);
            }
        }

        fn mat_vec(&self, v: &[BigInt]) -> Vec<BigInt> {
            self.a
                .iter()
                .enumerate()
                .map(|(i, row)| {
                    let mut acc = BigInt::zero();
                    for (x, y) in row.iter().take(i).zip(v) {
                        if !x.is_zero() && !y.is_zero() {
                            acc += x * y;
                        }
                    }
                    acc
                })
                .collect()
        }
    }

    /// Order conditions of one weight vector against a scaled tableau.
    pub struct Checker<'a> {
        tab: &'a ScaledTableau,
        set: &'a TreeSet,
        psi: Vec<Vec<BigInt>>,
        a_psi: Vec<Option<Vec<BigInt>>>,
        /// Polled once per tree; `true` stops the computation (Ctrl-C in the binding).
        cancel: Option<&'a dyn Fn() -> bool>,
        cancelled: bool,
    }

    impl<'a> Checker<'a> {
        pub fn new(tab: &'a ScaledTableau, set: &'a TreeSet) -> Self {
            Checker { tab, set, psi: vec![], a_psi: vec![], cancel: None, cancelled: false }
        }

        /// The same checker, asking `cancel` before each tree whether to stop.
        /// Once it says yes, [`Checker::order`] and the other loops return at
        /// once with a meaningless value and [`Checker::cancelled`] is true.
        pub fn with_cancel(mut self, cancel: &'a dyn Fn() -> bool) -> Self {
            self.cancel = Some(cancel);
            self
        }

        /// Whether the cancellation hook stopped a computation.
        pub fn cancelled(&self) -> bool {
            self.cancelled
        }

        /// Ask the hook (if any) whether to stop; remembers a yes.
        pub fn should_stop(&mut self) -> bool {
            if !self.cancelled {
                self.cancelled = self.cancel.is_some_and(|f| f());
            }
            self.cancelled
        }

        /// Residual b . Phi(t) - 1/gamma(t) of tree `i`, exactly.
        pub fn residual(&mut self, b: &[BigRational], i: usize) -> BigRational {
            let (num, den) = self.scaled_residual(b, i);
            BigRational::new(num, den)
        }

        /// (numerator, positive denominator) of the residual, unreduced.
        fn scaled_residual(&mut self, b: &[BigRational], i: usize) -> (BigInt, BigInt) {
            self.scaled_residual_to(b, i, true)
        }

        /// Residual of b . Phi(t) against 1/gamma(t) (`target`) or against 0.
        fn scaled_residual_to(&mut self, b: &[BigRational], i: usize, target: bool) -> (BigInt, BigInt) {
            self.scaled_residual_full(b, None, i, target)
        }

        /// The same with the weight beta2 of h^2 y'' in the update (limiting formulas).
        fn scaled_residual_full(
            &mut self,
            b: &[BigRational],
            beta2: Option<&BigRational>,
            i: usize,
            target: bool,
        ) -> (BigInt, BigInt) {
            self.tab.extend(self.set, &mut self.psi, &mut self.a_psi, i + 1);
            let db = common_denominator(b.iter().chain(beta2));
            let tree = &self.set.trees[i];
            let scale = num_traits::pow(self.tab.d.clone(), tree.order - 1) * &db;
            let mut dot = BigInt::zero();
            for (bk, pk) in b.iter().zip(&self.psi[i]) {
                if !bk.is_zero() {
                    dot += (bk * &db).to_integer() * pk;
                }
            }
            if let (Some(b2), 1) = (beta2, i) {
                // h^2 beta2 F([τ]): scale = D db for the tree [τ]
                dot += (b2 * &db).to_integer() * &self.tab.d;
            }
            let gamma = BigInt::from(tree.gamma);
            let goal = if target { scale.clone() } else { BigInt::zero() };
            (dot * &gamma - goal, scale * gamma)
        }

        /// The residual of tree i for a limiting formula (weights b and beta2).
        pub fn residual_limiting(&mut self, b: &[BigRational], beta2: &BigRational, i: usize) -> BigRational {
            let (num, den) = self.scaled_residual_full(b, Some(beta2), i, true);
            BigRational::new(num, den)
        }

        /// The order of a limiting formula (weights b and beta2).
        pub fn order_limiting(&mut self, b: &[BigRational], beta2: &BigRational, tol: &BigRational) -> usize {
            for p in 1..=self.set.max_order() {
                for i in self.set.range(p) {
                    if self.should_stop() {
                        return p - 1;
                    }
                    let (num, den) = self.scaled_residual_full(b, Some(beta2), i, true);
                    let ok = if tol.is_zero() { num.is_zero() } else { num.abs() * tol.denom() <= tol.numer() * den };
                    if !ok {
                        return p - 1;
                    }
                }
            }
            self.set.max_order()
        }

        /// Order of a continuous extension: column k of `p` (length s) holds
        /// the coefficients of theta^(k+1); the conditions are
        /// `sum_i P[i][k] Phi_i(t) = [|t| = k+1] / gamma(t)`.
        pub fn dense_order(&mut self, p: &[Vec<BigRational>], tol: &BigRational) -> usize {
            let degree = p.first().map_or(0, Vec::len);
            let columns: Vec<Vec<BigRational>> =
                (0..degree).map(|k| p.iter().map(|row| row[k].clone()).collect()).collect();
            for order in 1..=self.set.max_order() {
                for i in self.set.range(order) {
                    if self.should_stop() {
                        return order - 1;
                    }
                    for (k, w) in columns.iter().enumerate() {
                        let (num, den) = self.scaled_residual_to(w, i, k + 1 == order);
                        let ok =
                            if tol.is_zero() { num.is_zero() } else { num.abs() * tol.denom() <= tol.numer() * den };
                        if !ok {
                            return order - 1;
                        }
                    }
                }
            }
            self.set.max_order()
        }

        /// Whether |residual of tree i| <= tol.
        pub fn satisfied(&mut self, b: &[BigRational], i: usize, tol: &BigRational) -> bool {
            let (num, den) = self.scaled_residual(b, i);
            if tol.is_zero() {
                return num.is_zero();
            }
            num.abs() * tol.denom() <= tol.numer() * den
        }

        /// The order of `b`: the largest p with every tree of order <= p
        /// satisfied (stops at the first failing tree).
        pub fn order(&mut self, b: &[BigRational], tol: &BigRational) -> usize {
            for p in 1..=self.set.max_order() {
                for i in self.set.range(p) {
                    if self.should_stop() || !self.satisfied(b, i, tol) {
                        return p - 1;
                    }
                }
            }
            self.set.max_order()
        }
    }
}

#[cfg(test)]
mod exact_tests {
    use super::exact::{Checker, ScaledTableau};
    use super::residuals;
    use crate::analysis::trees::TreeSet;
    use crate::methods::registry::find;

    #[test]
    fn scaled_integers_agree_with_rational_residuals() {
        for name in ["DOPRI5", "RK6", "Gill", "Tsit5"] {
            let m = find(name).unwrap();
            let set = TreeSet::up_to(m.order + 1);
            let direct = residuals(&set, &m.a, &m.b);
            let scaled = ScaledTableau::new(&m.a);
            let mut checker = Checker::new(&scaled, &set);
            for (i, r) in direct.iter().enumerate() {
                assert_eq!(&checker.residual(&m.b, i), r, "{name} tree {i}");
            }
        }
    }
}

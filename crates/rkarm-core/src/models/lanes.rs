//! The arithmetic of the O(n) dynamics and the control laws, for one run
//! (`f64`, or a dual number) or for N runs side by side ([`Lanes`]).
//!
//! [`Lanes<N>`] holds one value of each of N runs and does every operation
//! element-wise, so the dynamics written once over [`Real`] run N
//! simulations per pass in SIMD registers. A single closed-loop run is
//! `Lanes<1>`, so each lane of a pack computes exactly what its run computes
//! alone (the same IEEE operations in the same order, fused multiply-adds
//! included; Rust never fuses on its own). [`Real::mul_add`] fuses only in
//! `Lanes`: the [`Scalar`] path (`f64`, dual numbers) keeps separate
//! rounding, hence its results and its speed on processors without FMA.

use super::Scalar;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// What the O(n) recursions and the laws ask of a number. Every
/// [`Scalar`] is one; so is [`Lanes`].
pub trait Real:
    Copy
    + std::fmt::Debug
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// 1 / self.
    fn recip(self) -> Self;
    /// self * a + b: one fused, exactly rounded operation in [`Lanes`]; for
    /// [`Scalar`] types two rounded ones, so that the public dynamics keep
    /// their results (and dual numbers their speed) on every processor.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// self clamped to [-limit, limit] (limit > 0, may be inf).
    fn clamp_abs(self, limit: Self) -> Self;
    /// sat(self / phi), the sign of self for phi = 0 (a sliding-mode law's switch).
    fn saturate(self, phi: Self) -> Self;
    /// How many runs' values one number holds (1 but for [`Lanes`]).
    const LANES: usize;
    /// Run r's value (for a dual number its real part).
    fn lane(self, r: usize) -> f64;
    /// Set run r's value (a dual number becomes the constant v): how a
    /// value computed outside the arithmetic (a compiled control law) comes back.
    fn set_lane(&mut self, r: usize, v: f64);
}

impl<T: Scalar> Real for T {
    #[inline(always)]
    fn splat(x: f64) -> T {
        T::from(x)
    }
    #[inline(always)]
    fn recip(self) -> T {
        num_dual::DualNum::recip(&self)
    }
    #[inline(always)]
    fn mul_add(self, a: T, b: T) -> T {
        self * a + b
    }
    #[inline(always)]
    fn clamp_abs(self, limit: T) -> T {
        let l = limit.re();
        if self.re() > l {
            limit
        } else if self.re() < -l {
            -limit
        } else {
            self
        }
    }
    #[inline(always)]
    fn saturate(self, phi: T) -> T {
        T::from(saturate(self.re(), phi.re()))
    }
    const LANES: usize = 1;
    #[inline(always)]
    fn lane(self, _r: usize) -> f64 {
        self.re()
    }
    #[inline(always)]
    fn set_lane(&mut self, _r: usize, v: f64) {
        *self = T::from(v);
    }
}

/// sat(s / phi), the sign of s for phi = 0.
#[inline(always)]
pub fn saturate(s: f64, phi: f64) -> f64 {
    if phi > 0.0 {
        (s / phi).clamp(-1.0, 1.0)
    } else if s == 0.0 {
        0.0
    } else {
        s.signum()
    }
}

/// One value of each of N runs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const N: usize>(pub [f64; N]);

impl<const N: usize> Lanes<N> {
    /// Lane-wise map.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Lanes<N> {
        let mut out = self.0;
        for x in &mut out {
            *x = f(*x);
        }
        Lanes(out)
    }

    /// Lane-wise combination of two packs.
    #[inline(always)]
    pub fn zip(self, other: Lanes<N>, f: impl Fn(f64, f64) -> f64) -> Lanes<N> {
        let mut out = self.0;
        for (x, y) in out.iter_mut().zip(other.0) {
            *x = f(*x, y);
        }
        Lanes(out)
    }
}

macro_rules! lane_ops {
    ($($tr:ident $method:ident $op:tt, $tra:ident $method_assign:ident $op_assign:tt;)*) => {$(
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Lanes<N>;
            #[inline(always)]
            fn $method(self, rhs: Lanes<N>) -> Lanes<N> {
                self.zip(rhs, |a, b| a $op b)
            }
        }
        impl<const N: usize> $tr<f64> for Lanes<N> {
            type Output = Lanes<N>;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Lanes<N> {
                self.map(|a| a $op rhs)
            }
        }
        impl<const N: usize> $tra for Lanes<N> {
            #[inline(always)]
            fn $method_assign(&mut self, rhs: Lanes<N>) {
                for (x, y) in self.0.iter_mut().zip(rhs.0) {
                    *x $op_assign y;
                }
            }
        }
    )*};
}

lane_ops! {
    Add add +, AddAssign add_assign +=;
    Sub sub -, SubAssign sub_assign -=;
    Mul mul *, MulAssign mul_assign *=;
    Div div /, DivAssign div_assign /=;
}

impl<const N: usize> Neg for Lanes<N> {
    type Output = Lanes<N>;
    #[inline(always)]
    fn neg(self) -> Lanes<N> {
        self.map(|a| -a)
    }
}

impl<const N: usize> Real for Lanes<N> {
    #[inline(always)]
    fn splat(x: f64) -> Lanes<N> {
        Lanes([x; N])
    }
    #[inline(always)]
    fn recip(self) -> Lanes<N> {
        self.map(|a| 1.0 / a)
    }
    #[inline(always)]
    fn mul_add(self, a: Lanes<N>, b: Lanes<N>) -> Lanes<N> {
        let mut out = self.0;
        for ((x, a), b) in out.iter_mut().zip(a.0).zip(b.0) {
            *x = x.mul_add(a, b);
        }
        Lanes(out)
    }
    #[inline(always)]
    fn clamp_abs(self, limit: Lanes<N>) -> Lanes<N> {
        self.zip(limit, |a, l| {
            if a > l {
                l
            } else if a < -l {
                -l
            } else {
                a
            }
        })
    }
    #[inline(always)]
    fn saturate(self, phi: Lanes<N>) -> Lanes<N> {
        self.zip(phi, saturate)
    }
    const LANES: usize = N;
    #[inline(always)]
    fn lane(self, r: usize) -> f64 {
        self.0[r]
    }
    #[inline(always)]
    fn set_lane(&mut self, r: usize, v: f64) {
        self.0[r] = v;
    }
}

/// N runs' numbers, interleaved (number j of run r at `x[j * N + r]`), as
/// lanes (the same memory); a single run's numbers are lanes of width one.
/// The length must be a multiple of N.
#[inline(always)]
pub fn as_lanes<const N: usize>(x: &[f64]) -> &[Lanes<N>] {
    assert!(x.len().is_multiple_of(N), "{} values do not make lanes of {N}", x.len());
    // SAFETY: Lanes<N> is repr(transparent) over [f64; N], which has the layout of N f64 in a row
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<Lanes<N>>(), x.len() / N) }
}

/// [`as_lanes`], mutable.
#[inline(always)]
pub fn as_lanes_mut<const N: usize>(x: &mut [f64]) -> &mut [Lanes<N>] {
    assert!(x.len().is_multiple_of(N), "{} values do not make lanes of {N}", x.len());
    // SAFETY: as in as_lanes
    unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<Lanes<N>>(), x.len() / N) }
}

/// Lanes of width one as the run's numbers (the same memory).
#[inline(always)]
pub fn as_f64(x: &[Lanes<1>]) -> &[f64] {
    // SAFETY: as in as_lanes
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<f64>(), x.len()) }
}

/// [`as_f64`], mutable.
#[inline(always)]
pub fn as_f64_mut(x: &mut [Lanes<1>]) -> &mut [f64] {
    // SAFETY: as in as_lanes
    unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<f64>(), x.len()) }
}

/// A pack of width one as its run's numbers (None for a wider pack): the
/// code written for any width takes a single run's own path.
#[inline(always)]
pub fn as_run_slice<const N: usize>(x: &[Lanes<N>]) -> Option<&[f64]> {
    // SAFETY: for N = 1, Lanes<N> is repr(transparent) over [f64; 1], which has f64's layout
    (N == 1).then(|| unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<f64>(), x.len()) })
}

/// [`as_run_slice`] for pairs, mutable (the workspace's [cos, sin]).
#[inline(always)]
pub fn as_run_pairs_mut<const N: usize>(x: &mut [[Lanes<N>; 2]]) -> Option<&mut [[f64; 2]]> {
    // SAFETY: as in as_run_slice; arrays of layout-identical elements are layout-identical
    (N == 1).then(|| unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<[f64; 2]>(), x.len()) })
}

/// Whether the processor has AVX2 and FMA (checked once by std, then
/// cached): the closed loop's twins compiled for them are then used, and
/// [`Real::mul_add`] in [`Lanes`] is one instruction. Elsewhere the portable
/// code computes `mul_add` in software: slower, the same bits.
#[inline(always)]
pub fn has_fma() -> bool {
    #[cfg(test)]
    if PORTABLE_ONLY.with(std::cell::Cell::get) {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
thread_local! {
    /// Tests set this to run the portable code on this thread (as on a processor without FMA).
    pub(crate) static PORTABLE_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the two arithmetics differ by design: mul_add is one fused,
    /// exactly rounded operation in Lanes (f64::mul_add's bits) and two
    /// roundings for Scalar types (the formula as written).
    #[test]
    fn mul_add_fuses_in_lanes_only() {
        // 1 + 2^-30 squared minus (1 + 2^-29): exactly 2^-60, lost to rounding when not fused
        let x = 1.0 + 2f64.powi(-30);
        let c = -(1.0 + 2f64.powi(-29));
        let fused = Lanes([x; 4]).mul_add(Lanes([x; 4]), Lanes([c; 4]));
        assert_eq!(fused.0, [2f64.powi(-60); 4]);
        assert_eq!(fused.0[0].to_bits(), x.mul_add(x, c).to_bits());
        assert_eq!(Real::mul_add(x, x, c), 0.0);
        for (a, phi) in [(0.5, 0.25), (-2.0, 0.0), (0.0, 0.0), (0.1, 0.3)] {
            assert_eq!(Lanes([a; 2]).saturate(Lanes([phi; 2])).0, [saturate(a, phi); 2]);
        }
        assert_eq!(saturate(-2.0, 0.0), -1.0);
        assert_eq!(saturate(0.0, 0.0), 0.0);
        assert_eq!(saturate(0.5, 0.25), 1.0);
    }
}

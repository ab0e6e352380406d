//! sin and cos of many angles at once, in code the compiler vectorises.
//!
//! The closed loop needs (sin, cos) of every joint angle at every stage; a
//! batch of runs needs them for many runs side by side. libm's `sin_cos` is
//! one call per angle and cannot be vectorised, so the control paths use this
//! one instead: the same element-wise operations for one angle, for the n
//! angles of one run, or for N runs in lanes, hence bit-identical results in
//! all three (a batch equals its runs one by one, exactly).
//!
//! Method (fdlibm 5.3, Sun Microsystems, `e_rem_pio2.c`, `k_sin.c`,
//! `k_cos.c`; the constants below are fdlibm's): x = k pi/2 + r with k the
//! nearest integer to x 2/pi and r by a three-part Cody-Waite subtraction of
//! pi/2 (pio2_1 and pio2_2 carry 33 bits each, so k pio2_{1,2} are exact for
//! |k| < 2^20); sin r and cos r on |r| <= pi/4 by fdlibm's minimax
//! polynomials; the quadrant k mod 4 swaps and negates them. Angles beyond
//! [`REDUCTION_LIMIT`] (and NaN, inf) go to libm's `sin_cos`, element by
//! element, in every path alike. Accuracy: within 1 ulp of libm over the
//! range (the tests sample it).

// fdlibm's constants keep fdlibm's printed digits, to be checked against the source
#![allow(clippy::excessive_precision)]

/// |x| below this is reduced by the three-part subtraction (|k| < 2^16).
pub const REDUCTION_LIMIT: f64 = 1e5;

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer (ties
/// to even) for |v| < 2^51, and leaves that integer in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// (sin x, cos x) for one angle: the element-wise kernel of [`sin_cos_lanes`].
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < REDUCTION_LIMIT {
        reduced(x)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] for |x| < [`REDUCTION_LIMIT`] (no range test, so it vectorises).
#[inline(always)]
fn reduced(x: f64) -> (f64, f64) {
    // fused multiply-adds: exactly rounded, so the same bits on every processor
    // (the dispatch below picks the hardware instruction where there is one)
    let shifted = x.mul_add(INV_PIO2, ROUNDER);
    let k = shifted - ROUNDER;
    let r = (-k).mul_add(PIO2_1, x);
    let r = (-k).mul_add(PIO2_2, r);
    let r = (-k).mul_add(PIO2_2T, r);
    let (z, z2) = (r * r, r * r * (r * r));
    // fdlibm's polynomials in Estrin's form (three levels, not six: latency is what a pack waits on)
    let estrin = |c: [f64; 6]| {
        let low = z.mul_add(c[1], c[0]);
        let mid = z.mul_add(c[3], c[2]);
        let high = z.mul_add(c[5], c[4]);
        z2.mul_add(z2.mul_add(high, mid), low)
    };
    let sin_r = (z * r).mul_add(estrin([S1, S2, S3, S4, S5, S6]), r);
    // cos r = 1 - z/2 + z^2 C(z), with fdlibm's split of 1 - z/2 for accuracy
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos_r = one_minus + (((1.0 - one_minus) - hz) + z2 * estrin([C1, C2, C3, C4, C5, C6]));
    // x = k pi/2 + r: quadrants 1 and 3 swap sin and cos; 2 and 3 negate sin; 1 and 2 negate cos.
    // Written with integer masks (not `if`) so that it vectorises on every x86-64.
    let q = shifted.to_bits();
    let swap = 0u64.wrapping_sub(q & 1);
    let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
    let s = (cb & swap) | (sb & !swap);
    let c = (sb & swap) | (cb & !swap);
    (f64::from_bits(s ^ ((q & 2) << 62)), f64::from_bits(c ^ (((q + 1) & 2) << 62)))
}

/// (sin, cos) of N angles, element-wise [`sin_cos`] (vectorised: the range
/// test is hoisted out so that the common case has no branch).
#[inline(always)]
pub fn sin_cos_lanes<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let (mut s, mut c) = ([0.0; N], [0.0; N]);
    if x.iter().all(|v| v.abs() < REDUCTION_LIMIT) {
        for i in 0..N {
            (s[i], c[i]) = reduced(x[i]);
        }
    } else {
        for i in 0..N {
            (s[i], c[i]) = sin_cos(x[i]);
        }
    }
    (s, c)
}

/// `out[i] = [cos x_i, sin x_i]`, the chain workspace's layout. The angles
/// go in packs of four (the last one padded) through AVX2 and FMA where the
/// processor has them (checked at run time; the check is cached), else
/// through the portable code, which gives the same bits (the same
/// operations; `mul_add` is exactly rounded everywhere) more slowly.
/// AVX-512 is not used here: on the processors measured, its wider vectors
/// did not pay for the clock they cost a single run (docs/control.md).
pub fn load_cos_sin(x: &[f64], out: &mut [[f64; 2]]) {
    #[cfg(target_arch = "x86_64")]
    {
        if super::lanes::has_fma() {
            // SAFETY: the processor has AVX2 and FMA (has_fma checked them)
            return unsafe { load_cos_sin_avx2(x, out) };
        }
    }
    load_packs::<4>(x, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn load_cos_sin_avx2(x: &[f64], out: &mut [[f64; 2]]) {
    load_packs::<4>(x, out);
}

#[inline(always)]
fn load_packs<const W: usize>(x: &[f64], out: &mut [[f64; 2]]) {
    for (xc, oc) in x.chunks(W).zip(out.chunks_mut(W)) {
        let mut pack = [0.0; W];
        pack[..xc.len()].copy_from_slice(xc);
        let (s, c) = sin_cos_lanes::<W>(&pack);
        for (i, o) in oc.iter_mut().enumerate() {
            *o = [c[i], s[i]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    /// Against libm (itself within 1 ulp, usually correctly rounded): at most
    /// 1 ulp apart over the reduced range, and the same values beyond it.
    #[test]
    fn agrees_with_libm_within_one_ulp() {
        let mut worst = 0.0f64;
        let mut x = 0.1234567f64;
        for i in 0..200_000 {
            // a deterministic sweep over several decades, both signs
            x = (x * 7.318_271 + 0.577_215_664_9).fract();
            let v = (x - 0.5) * 10f64.powi(i % 6 - 1) * 2.0;
            let (s, c) = sin_cos(v);
            let (s_ref, c_ref) = v.sin_cos();
            // near a zero of sin or cos the absolute error is what one can ask
            worst = worst.max(ulps(s, s_ref).min((s - s_ref).abs() / f64::EPSILON));
            worst = worst.max(ulps(c, c_ref).min((c - c_ref).abs() / f64::EPSILON));
        }
        assert!(worst <= 1.0, "worst error {worst} ulp");
        for v in [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_2, 3.0 * std::f64::consts::PI, 99_999.0] {
            let (s, c) = sin_cos(v);
            assert!(ulps(s, v.sin()) <= 1.0 || (s - v.sin()).abs() < 1e-16, "{v}");
            assert!(ulps(c, v.cos()) <= 1.0 || (c - v.cos()).abs() < 1e-16, "{v}");
        }
        for v in [2e5, -1e9, 1e300, f64::INFINITY, f64::NAN] {
            let ((s, c), (s_ref, c_ref)) = (sin_cos(v), v.sin_cos());
            assert!(s.to_bits() == s_ref.to_bits() || (s.is_nan() && s_ref.is_nan()), "{v}");
            assert!(c.to_bits() == c_ref.to_bits() || (c.is_nan() && c_ref.is_nan()), "{v}");
        }
    }

    /// Lanes, slices and single angles give the same bits, in and out of range.
    #[test]
    fn every_path_gives_the_same_bits() {
        let x = [0.3, -2.0, 1e6, 7.5, f64::NAN, -40.0, 3.0, 0.0];
        let (s, c) = sin_cos_lanes(&x);
        let mut cs = [[0.0; 2]; 8];
        load_cos_sin(&x, &mut cs);
        for i in 0..8 {
            let (s1, c1) = sin_cos(x[i]);
            for (a, b) in [(s[i], s1), (c[i], c1), (cs[i][1], s1), (cs[i][0], c1)] {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{i}");
            }
        }
        let in_range = [0.3, -2.0, 7.5, -40.0];
        let (s, _) = sin_cos_lanes(&in_range);
        for i in 0..4 {
            assert_eq!(s[i].to_bits(), sin_cos(in_range[i]).0.to_bits());
        }
    }
}

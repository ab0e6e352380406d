//! The sums y + h sum_j w_j k_j of every stepper, written once.

use std::ops::{Add, AddAssign, Mul};

/// out = base + sum_j (h w_j) k_j over the stages j with w_j != 0 (base zero
/// when None), k stage-major with out.len() values per stage.
///
/// The step of a small system is dominated by these sums, not by f: for the
/// common small dimensions the state is held in a fixed-size array, which
/// the compiler keeps in registers and unrolls, instead of a loop of
/// unknown length that stores `out` after every stage. The additions are
/// the same, in the same order, so the results are identical.
#[inline(always)]
pub(crate) fn linear_combination(out: &mut [f64], base: Option<&[f64]>, h: f64, w: &[f64], k: &[f64]) {
    match out.len() {
        1 => fixed_combination::<1>(out, base, h, w, k),
        2 => fixed_combination::<2>(out, base, h, w, k),
        3 => fixed_combination::<3>(out, base, h, w, k),
        4 => fixed_combination::<4>(out, base, h, w, k),
        6 => fixed_combination::<6>(out, base, h, w, k),
        8 => fixed_combination::<8>(out, base, h, w, k),
        // the closed loop's [x, theta, theta'] of 3, 4 and 6 links
        9 => fixed_combination::<9>(out, base, h, w, k),
        12 => fixed_combination::<12>(out, base, h, w, k),
        18 => fixed_combination::<18>(out, base, h, w, k),
        _ => match base {
            Some(b) => combine(out, b, h, w, k),
            None => {
                out.fill(0.0);
                for (j, &wj) in w.iter().enumerate() {
                    add_scaled(out, h, wj, &k[j * out.len()..(j + 1) * out.len()]);
                }
            }
        },
    }
}

/// out = y + sum_j (h w_j) k_j over the w_j != 0, in order, for any number
/// type that adds and scales element-wise: `f64`, or a pack of runs in SIMD
/// lanes (`models::Lanes`), whose lanes then compute the f64 sums' bits.
/// The first term writes y + (h w_j) k_j directly (no copy of y first): the
/// same additions.
#[inline(always)]
pub(crate) fn combine<T: Copy + Add<Output = T> + AddAssign + Mul<f64, Output = T>>(
    out: &mut [T],
    y: &[T],
    h: f64,
    w: &[f64],
    k: &[T],
) {
    let dim = y.len();
    let mut terms =
        w.iter().enumerate().filter(|(_, &wj)| wj != 0.0).map(|(j, &wj)| (&k[j * dim..(j + 1) * dim], h * wj));
    let Some((k_first, hw)) = terms.next() else {
        out.copy_from_slice(y);
        return;
    };
    for ((o, yi), kji) in out.iter_mut().zip(y).zip(k_first) {
        *o = *yi + *kji * hw;
    }
    for (kj, hw) in terms {
        for (o, kji) in out.iter_mut().zip(kj) {
            *o += *kji * hw;
        }
    }
}

#[inline(always)]
fn fixed_combination<const N: usize>(out: &mut [f64], base: Option<&[f64]>, h: f64, w: &[f64], k: &[f64]) {
    let mut acc = [0.0; N];
    if let Some(b) = base {
        acc.copy_from_slice(&b[..N]);
    }
    for (j, &wj) in w.iter().enumerate() {
        let kj: &[f64; N] = k[j * N..(j + 1) * N].try_into().expect("N values per stage");
        add_scaled(&mut acc, h, wj, kj);
    }
    out[..N].copy_from_slice(&acc);
}

/// y_new = y + sum_j (h b_j) k_j and errors[e] = sum_j (h (b_j - embedded[e]_j)) k_j
/// over the stages j with a nonzero weight, in one pass over k (stage-major,
/// y.len() values per stage); fixed-size arrays for the common small
/// dimensions, as in `linear_combination`, whose additions these are.
pub(crate) fn combination_with_errors<const E: usize>(
    k: &[f64],
    y: &[f64],
    h: f64,
    b: &[f64],
    y_new: &mut [f64],
    embedded: [&[f64]; E],
    errors: [&mut [f64]; E],
) {
    debug_assert!(embedded.iter().all(|bh| bh.len() == b.len()));
    match y.len() {
        1 => fixed_with_errors::<1, E>(k, y, h, b, y_new, embedded, errors),
        2 => fixed_with_errors::<2, E>(k, y, h, b, y_new, embedded, errors),
        3 => fixed_with_errors::<3, E>(k, y, h, b, y_new, embedded, errors),
        4 => fixed_with_errors::<4, E>(k, y, h, b, y_new, embedded, errors),
        6 => fixed_with_errors::<6, E>(k, y, h, b, y_new, embedded, errors),
        8 => fixed_with_errors::<8, E>(k, y, h, b, y_new, embedded, errors),
        n => {
            y_new.copy_from_slice(y);
            let mut errors = errors;
            for err in errors.iter_mut() {
                err.fill(0.0);
            }
            for (j, &bj) in b.iter().enumerate() {
                let kj = &k[j * n..(j + 1) * n];
                add_scaled(y_new, h, bj, kj);
                for (err, bh) in errors.iter_mut().zip(embedded) {
                    add_scaled(err, h, bj - bh[j], kj);
                }
            }
        }
    }
}

/// out += (h w) x, unless w is zero.
#[inline(always)]
pub(crate) fn add_scaled(out: &mut [f64], h: f64, w: f64, x: &[f64]) {
    if w != 0.0 {
        let hw = h * w;
        for (o, xi) in out.iter_mut().zip(x) {
            *o += hw * xi;
        }
    }
}

#[inline(always)]
fn fixed_with_errors<const N: usize, const E: usize>(
    k: &[f64],
    y: &[f64],
    h: f64,
    b: &[f64],
    y_new: &mut [f64],
    embedded: [&[f64]; E],
    errors: [&mut [f64]; E],
) {
    let mut acc = [0.0; N];
    acc.copy_from_slice(&y[..N]);
    let mut acc_err = [[0.0; N]; E];
    for (j, &bj) in b.iter().enumerate() {
        let kj: &[f64; N] = k[j * N..(j + 1) * N].try_into().expect("N values per stage");
        add_scaled(&mut acc, h, bj, kj);
        for (e, bh) in acc_err.iter_mut().zip(embedded) {
            add_scaled(e, h, bj - bh[j], kj);
        }
    }
    y_new[..N].copy_from_slice(&acc);
    for (err, e) in errors.into_iter().zip(&acc_err) {
        err[..N].copy_from_slice(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused sums are `linear_combination`'s, to the bit, for the
    /// fixed-size dimensions and the general loop alike.
    #[test]
    pub(crate) fn combination_with_errors_matches_linear_combination() {
        let b = [0.1, 0.0, 0.45, 0.3, 0.15];
        let (b5, b3) = ([0.12, 0.0, 0.4, 0.33, 0.15], [0.1, 0.05, 0.45, 0.3, 0.1]);
        let h = 0.37;
        for n in 1..=9 {
            let k: Vec<f64> = (0..b.len() * n).map(|i| ((i * 7919 % 113) as f64 - 50.0) / 17.0).collect();
            let y: Vec<f64> = (0..n).map(|i| 1.0 / (i as f64 + 3.0)).collect();
            let (mut y_new, mut e5, mut e3) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            combination_with_errors(&k, &y, h, &b, &mut y_new, [&b5, &b3], [&mut e5, &mut e3]);
            let mut expected = vec![0.0; n];
            linear_combination(&mut expected, Some(&y), h, &b, &k);
            assert_eq!(y_new, expected, "y_new, n = {n}");
            for (err, bh) in [(&e5, &b5), (&e3, &b3)] {
                let w: Vec<f64> = b.iter().zip(bh).map(|(x, y)| x - y).collect();
                linear_combination(&mut expected, None, h, &w, &k);
                assert_eq!(*err, expected, "error estimate, n = {n}");
            }
        }
    }
}

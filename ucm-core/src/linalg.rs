//! Small allocation-free dense linear algebra on caller-owned buffers.
//!
//! nalgebra's `cholesky()` and `try_inverse()` clone their input; the tick needs a factorisation
//! in place. These routines work on column-major `DMatrix` storage (through its slice, to keep
//! the inner loops free of two-dimensional bounds checks) and never allocate.
//!
//! Fixed sizes: every routine is one `#[inline(always)]` body, and the public function calls
//! it through [`fixed_size!`] / [`fixed_size2!`] with the dimension as a literal for the sizes
//! the shipped robots have (1, 2, 3, 6 and 7; the task × joint pairs of the pantograph, the
//! 3- and 6-D tasks of 6- and 7-joint arms). Each such call is compiled for its size: the loops
//! are unrolled and the bounds checks folded away, as with const generics, without changing
//! the runtime-sized API. Any other size runs the same body with the size as a variable. The
//! operations and their order are the same for every size, so the results are bitwise equal.
//! The loops are plain index loops (dot products in a fixed order) without data-dependent
//! branches (no skipping of zero entries), so that the fixed-size ones compile to straight-line
//! multiply-adds.

use nalgebra::DMatrix;

/// `$f(n)` with `n` a literal for the sizes the shipped robots have (module docs).
macro_rules! fixed_size {
    ($n:expr, $f:expr) => {
        match $n {
            1 => $f(1),
            2 => $f(2),
            3 => $f(3),
            6 => $f(6),
            7 => $f(7),
            n => $f(n),
        }
    };
}

/// `$f(r, c)` with `(r, c)` literals for the (task, joint) and square shapes the shipped robots
/// have (module docs).
macro_rules! fixed_size2 {
    ($r:expr, $c:expr, $f:expr) => {
        match ($r, $c) {
            (1, 1) => $f(1, 1),
            (2, 2) => $f(2, 2),
            (3, 3) => $f(3, 3),
            (3, 6) => $f(3, 6),
            (3, 7) => $f(3, 7),
            (6, 6) => $f(6, 6),
            (6, 7) => $f(6, 7),
            (7, 7) => $f(7, 7),
            (r, c) => $f(r, c),
        }
    };
}

pub(crate) use fixed_size2;

/// Cholesky factorisation in place: on success the lower triangle of `a` holds `L` with
/// `A = L Lᵀ` (the strict upper triangle is left untouched). Returns `false` if `a` is not
/// (numerically) positive definite, not finite, or not square; `a` is then partly overwritten.
#[inline]
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    if a.ncols() != n {
        return false;
    }
    let s = a.as_mut_slice();
    fixed_size!(n, |n| cholesky_impl(s, n))
}

#[inline(always)]
pub(crate) fn cholesky_impl(s: &mut [f64], n: usize) -> bool {
    let s = &mut s[..n * n];
    for j in 0..n {
        // d = a_jj − Σ_k l_jk²
        let mut d = s[j * n + j];
        for k in 0..j {
            let l = s[k * n + j];
            d -= l * l;
        }
        // Not positive, NaN or infinite.
        if !(d > 0.0 && d <= f64::MAX) {
            return false;
        }
        let d = libm::sqrt(d);
        s[j * n + j] = d;
        // l_ij = (a_ij − Σ_k l_ik l_jk) / d for i > j (the sums in the order of k).
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut x = s[j * n + i];
            for k in 0..j {
                x -= s[k * n + i] * s[k * n + j];
            }
            s[j * n + i] = x * inv;
        }
    }
    true
}

/// Solves `L Lᵀ y = b` in place (`b` becomes `y`), with `l` from [`cholesky_in_place`].
#[inline]
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    fixed_size!(n, |n| cholesky_solve_impl(s, b, n));
}

#[inline(always)]
pub(crate) fn cholesky_solve_impl(s: &[f64], b: &mut [f64], n: usize) {
    let s = &s[..n * n];
    let b = &mut b[..n];
    // Forward: L z = b.
    for i in 0..n {
        let mut acc = b[i];
        for j in 0..i {
            acc -= s[j * n + i] * b[j];
        }
        b[i] = acc / s[i * n + i];
    }
    // Backward: Lᵀ y = z, row i of Lᵀ is column i of L.
    for i in (0..n).rev() {
        let mut acc = b[i];
        for k in i + 1..n {
            acc -= s[i * n + k] * b[k];
        }
        b[i] = acc / s[i * n + i];
    }
}

/// Solves `L z = b` in place (`b` becomes `z`): the forward half of
/// [`cholesky_solve_in_place`], the same operations in the same order.
#[cfg(test)]
pub fn cholesky_forward_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    fixed_size!(n, |n| cholesky_forward_impl(s, b, n));
}

#[inline(always)]
pub(crate) fn cholesky_forward_impl(s: &[f64], b: &mut [f64], n: usize) {
    let s = &s[..n * n];
    let b = &mut b[..n];
    for i in 0..n {
        let mut acc = b[i];
        for j in 0..i {
            acc -= s[j * n + i] * b[j];
        }
        b[i] = acc / s[i * n + i];
    }
}

/// Solves `Lᵀ y = z` in place (`z` becomes `y`): the backward half of
/// [`cholesky_solve_in_place`], the same operations in the same order.
#[cfg(test)]
pub fn cholesky_backward_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    fixed_size!(n, |n| cholesky_backward_impl(s, b, n));
}

#[inline(always)]
pub(crate) fn cholesky_backward_impl(s: &[f64], b: &mut [f64], n: usize) {
    let s = &s[..n * n];
    let b = &mut b[..n];
    for i in (0..n).rev() {
        let mut acc = b[i];
        for k in i + 1..n {
            acc -= s[i * n + k] * b[k];
        }
        b[i] = acc / s[i * n + i];
    }
}

/// The lower triangle (diagonal included) of `out = Wᵀ W + λ² I` for `W` (`n × m`): entry
/// `(i, c)` is the dot product of columns `i` and `c` of `W` (contiguous in column-major
/// storage), summed in the order of the rows. The strict upper triangle is not written.
#[cfg(test)]
pub fn gram_tr_lower(w: &DMatrix<f64>, lambda2: f64, out: &mut DMatrix<f64>) {
    let (n, m) = w.shape();
    let sw = w.as_slice();
    let so = out.as_mut_slice();
    fixed_size2!(m, n, |m, n| gram_tr_lower_impl(sw, m, n, lambda2, so));
}

#[inline(always)]
pub(crate) fn gram_tr_lower_impl(sw: &[f64], m: usize, n: usize, lambda2: f64, so: &mut [f64]) {
    let (sw, so) = (&sw[..m * n], &mut so[..m * m]);
    for c in 0..m {
        for i in c..m {
            let mut acc = 0.0;
            for k in 0..n {
                acc += sw[i * n + k] * sw[c * n + k];
            }
            so[c * m + i] = acc;
        }
        so[c * m + c] += lambda2;
    }
}

/// `dst.copy_from_slice(src)` with the length a literal for the sizes of [`fixed_size!`], so
/// that a short copy is a few moves instead of a call of `memcpy`. Panics, as
/// `copy_from_slice` does, if the lengths differ.
#[inline(always)]
pub fn copy(dst: &mut [f64], src: &[f64]) {
    let n = dst.len();
    debug_assert_eq!(src.len(), n);
    // Empty is common (the RFOB's filter sections of a first-order filter): no call.
    if n != 0 {
        fixed_size!(n, |n| dst[..n].copy_from_slice(&src[..n]));
    }
}

/// The index of the first non-finite entry of `v`. The common case, every entry finite, is
/// one multiply-add per entry without a branch: `x · 0` is `±0` for a finite `x` and NaN for
/// `±∞` and NaN.
#[inline]
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    let mut acc = 0.0;
    for x in v {
        acc += x * 0.0;
    }
    if acc == 0.0 {
        None
    } else {
        v.iter().position(|x| !x.is_finite())
    }
}

/// `true` if every off-diagonal entry of the square matrix `a` is zero.
#[inline]
pub fn is_diagonal(a: &DMatrix<f64>) -> bool {
    let n = a.nrows();
    a.as_slice()
        .iter()
        .enumerate()
        .all(|(idx, &v)| idx % n == idx / n || v == 0.0)
}

/// `out = M v` on the full matrix, written without temporaries.
#[inline]
pub fn mat_vec(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let (r, c) = m.shape();
    let s = m.as_slice();
    fixed_size2!(r, c, |r, c| mat_vec_impl(s, r, c, v, out));
}

#[inline(always)]
pub(crate) fn mat_vec_impl(s: &[f64], r: usize, c: usize, v: &[f64], out: &mut [f64]) {
    let (s, v, out) = (&s[..r * c], &v[..c], &mut out[..r]);
    for i in 0..r {
        let mut acc = 0.0;
        for j in 0..c {
            acc += s[j * r + i] * v[j];
        }
        out[i] = acc;
    }
}

/// `out = Mᵀ v`.
#[inline]
pub fn mat_tr_vec(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let (r, c) = m.shape();
    let s = m.as_slice();
    fixed_size2!(r, c, |r, c| mat_tr_vec_impl(s, r, c, v, out));
}

#[inline(always)]
pub(crate) fn mat_tr_vec_impl(s: &[f64], r: usize, c: usize, v: &[f64], out: &mut [f64]) {
    let (s, v, out) = (&s[..r * c], &v[..r], &mut out[..c]);
    for j in 0..c {
        let mut acc = 0.0;
        for i in 0..r {
            acc += s[j * r + i] * v[i];
        }
        out[j] = acc;
    }
}

/// The lower triangle (diagonal included) of `out = A B + λ² I` for `A` (`m × n`) and `B`
/// (`n × m`); with `b = None`, `B = Aᵀ`. The strict upper triangle of `out` is not written:
/// this is for a symmetric product that [`cholesky_in_place`] factors next (it reads only the
/// lower triangle), and it is half the work of the full product. Each entry is summed in the
/// same order as the full product would sum it.
#[inline]
pub fn gram_lower(
    a: &DMatrix<f64>,
    b: Option<&DMatrix<f64>>,
    lambda2: f64,
    out: &mut DMatrix<f64>,
) {
    let (m, n) = a.shape();
    let sa = a.as_slice();
    let sb = b.map(|b| b.as_slice());
    let so = out.as_mut_slice();
    fixed_size2!(m, n, |m, n| gram_lower_impl(sa, sb, m, n, lambda2, so));
}

#[inline(always)]
pub(crate) fn gram_lower_impl(
    sa: &[f64],
    sb: Option<&[f64]>,
    m: usize,
    n: usize,
    lambda2: f64,
    so: &mut [f64],
) {
    let (sa, so) = (&sa[..m * n], &mut so[..m * m]);
    match sb {
        Some(sb) => {
            let sb = &sb[..m * n];
            for c in 0..m {
                for i in c..m {
                    let mut acc = 0.0;
                    for k in 0..n {
                        acc += sa[k * m + i] * sb[c * n + k];
                    }
                    so[c * m + i] = acc;
                }
                so[c * m + c] += lambda2;
            }
        }
        None => {
            for c in 0..m {
                for i in c..m {
                    let mut acc = 0.0;
                    for k in 0..n {
                        acc += sa[k * m + i] * sa[k * m + c];
                    }
                    so[c * m + i] = acc;
                }
                so[c * m + c] += lambda2;
            }
        }
    }
}

/// `out = A B + λ² I` for `A` (`m × n`) and `B` (`n × m`); with `b = None`, `B = Aᵀ`.
#[cfg(test)]
pub fn gram(a: &DMatrix<f64>, b: Option<&DMatrix<f64>>, lambda2: f64, out: &mut DMatrix<f64>) {
    let (m, n) = a.shape();
    let sa = a.as_slice();
    let so = out.as_mut_slice();
    so.fill(0.0);
    for c in 0..m {
        let oc = &mut so[c * m..(c + 1) * m];
        for k in 0..n {
            let bkc = match b {
                Some(b) => b.as_slice()[k + c * n],
                None => sa[c + k * m],
            };
            for (o, &ark) in oc.iter_mut().zip(&sa[k * m..(k + 1) * m]) {
                *o += ark * bkc;
            }
        }
        oc[c] += lambda2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        // L matches nalgebra's own factor.
        let reference = a.clone().cholesky().unwrap().l();
        for i in 0..3 {
            for j in 0..=i {
                assert!((l[(i, j)] - reference[(i, j)]).abs() < 1e-14);
            }
        }
        let b = [1.0, -2.0, 0.5];
        let mut y = b;
        cholesky_solve_in_place(&l, &mut y);
        let mut back = [0.0; 3];
        mat_vec(&a, &y, &mut back);
        for (x, b) in back.iter().zip(b) {
            assert!((x - b).abs() < 1e-14);
        }
        // Independent check against nalgebra's own LU solve.
        let reference = a
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        for (x, r) in y.iter().zip(reference.iter()) {
            assert!((x - r).abs() < 1e-14);
        }
    }

    #[test]
    fn forward_then_backward_is_the_solve_and_gram_tr_is_wtw() {
        for n in 1..=9 {
            let mut a = sample(n, n, 0.3);
            a = &a * a.transpose() + DMatrix::identity(n, n);
            let mut l = a.clone();
            assert!(cholesky_in_place(&mut l));
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
            let (mut y1, mut y2) = (b.clone(), b.clone());
            cholesky_solve_in_place(&l, &mut y1);
            cholesky_forward_in_place(&l, &mut y2);
            cholesky_backward_in_place(&l, &mut y2);
            assert_eq!(y1, y2, "n = {n}");
            for m in 1..=n {
                let w = sample(n, m, 1.1);
                let mut out = DMatrix::from_element(m, m, 7.0);
                gram_tr_lower(&w, 0.25, &mut out);
                let reference = w.transpose() * &w + DMatrix::identity(m, m) * 0.25;
                for c in 0..m {
                    for i in 0..m {
                        if i >= c {
                            assert!((out[(i, c)] - reference[(i, c)]).abs() < 1e-12);
                        } else {
                            assert_eq!(out[(i, c)], 7.0, "strict upper triangle untouched");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut a));
        let mut b = DMatrix::from_row_slice(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(!cholesky_in_place(&mut b));
    }

    #[test]
    fn products_match_nalgebra() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, -1.0, 0.5, 4.0]);
        let v = [2.0, -3.0];
        let mut out = [0.0; 3];
        mat_tr_vec(&m, &v, &mut out);
        let r = m.transpose() * nalgebra::DVector::from_column_slice(&v);
        for (a, b) in out.iter().zip(r.iter()) {
            assert!((a - b).abs() < 1e-15);
        }
        let y = DMatrix::from_row_slice(3, 2, &[0.5, 1.0, -2.0, 0.3, 1.5, 2.5]);
        let mut g = DMatrix::zeros(2, 2);
        gram(&m, Some(&y), 0.25, &mut g);
        let reference = &m * &y + DMatrix::identity(2, 2) * 0.25;
        assert!((g - reference).abs().max() < 1e-14);
        let mut g = DMatrix::zeros(2, 2);
        gram(&m, None, 0.0, &mut g);
        assert!((g - &m * m.transpose()).abs().max() < 1e-14);
        assert!(is_diagonal(&DMatrix::from_diagonal_element(3, 3, 2.0)));
        assert!(!is_diagonal(&(m.transpose() * &m)));
    }

    /// A deterministic `r × c` matrix with entries in about [−1, 1].
    fn sample(r: usize, c: usize, seed: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |i, j| {
            libm::sin(seed + 1.7 * i as f64 + 0.9 * j as f64 + 0.3)
        })
    }

    #[test]
    fn every_size_fixed_or_not_matches_nalgebra() {
        // Sizes 1-9 cover the fixed-size arms (1, 2, 3, 6, 7) and the variable-size one
        // (4, 5, 8, 9) of every routine; shapes (m, n) likewise.
        for n in 1..=9 {
            for m in 1..=9 {
                let a = sample(m, n, (m * 10 + n) as f64);
                let v = sample(n, 1, 0.5);
                let w = sample(m, 1, 1.5);
                let mut out = vec![0.0; m];
                mat_vec(&a, v.as_slice(), &mut out);
                let r = &a * &v;
                assert!(out.iter().zip(r.iter()).all(|(x, y)| (x - y).abs() < 1e-13));
                let mut out = vec![0.0; n];
                mat_tr_vec(&a, w.as_slice(), &mut out);
                let r = a.transpose() * &w;
                assert!(out.iter().zip(r.iter()).all(|(x, y)| (x - y).abs() < 1e-13));
                // Lower triangle of A B + λ²I and of A Aᵀ + λ²I, with the full product's sums.
                let b = sample(n, m, 2.5);
                for (bm, reference) in [
                    (Some(&b), &a * &b + DMatrix::identity(m, m) * 0.3),
                    (None, &a * a.transpose() + DMatrix::identity(m, m) * 0.3),
                ] {
                    let mut full = DMatrix::zeros(m, m);
                    gram(&a, bm, 0.3, &mut full);
                    let mut lower = DMatrix::from_element(m, m, 7.0);
                    gram_lower(&a, bm, 0.3, &mut lower);
                    for c in 0..m {
                        for r in 0..m {
                            if r >= c {
                                assert_eq!(lower[(r, c)], full[(r, c)]);
                                assert!((lower[(r, c)] - reference[(r, c)]).abs() < 1e-13);
                            } else {
                                assert_eq!(lower[(r, c)], 7.0, "upper triangle not written");
                            }
                        }
                    }
                }
            }
            // Cholesky and solve of an SPD matrix of size n against nalgebra's.
            let g = sample(n, n + 2, n as f64);
            let spd = &g * g.transpose() + DMatrix::identity(n, n) * 0.1;
            let mut l = spd.clone();
            assert!(cholesky_in_place(&mut l));
            let reference = spd.clone().cholesky().unwrap();
            let lr = reference.l();
            for c in 0..n {
                for r in c..n {
                    assert!((l[(r, c)] - lr[(r, c)]).abs() < 1e-12);
                }
            }
            let b = sample(n, 1, 4.0);
            let mut y = b.as_slice().to_vec();
            cholesky_solve_in_place(&l, &mut y);
            let yr = reference.solve(&b);
            assert!(y.iter().zip(yr.iter()).all(|(x, r)| (x - r).abs() < 1e-10));
            let mut bad = -spd;
            assert!(!cholesky_in_place(&mut bad));
        }
    }
}

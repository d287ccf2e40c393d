//! Small allocation-free dense linear algebra on caller-owned buffers.
//!
//! nalgebra's `cholesky()` and `try_inverse()` clone their input; the tick needs a factorisation
//! in place. These routines work on column-major `DMatrix` storage (through its slice, to keep
//! the inner loops free of two-dimensional bounds checks) and never allocate.

use nalgebra::DMatrix;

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
    for j in 0..n {
        let (left, right) = s.split_at_mut(j * n);
        let col_j = &mut right[..n];
        // d = a_jj − Σ_k l_jk²
        let mut d = col_j[j];
        for k in 0..j {
            let l = left[k * n + j];
            d -= l * l;
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = libm::sqrt(d);
        col_j[j] = d;
        // l_ij = (a_ij − Σ_k l_ik l_jk) / d for i > j, column by column of L.
        for k in 0..j {
            let col_k = &left[k * n..(k + 1) * n];
            let ljk = col_k[j];
            if ljk == 0.0 {
                continue;
            }
            for (x, &lik) in col_j[j + 1..].iter_mut().zip(&col_k[j + 1..]) {
                *x -= lik * ljk;
            }
        }
        let inv = 1.0 / d;
        for x in col_j[j + 1..].iter_mut() {
            *x *= inv;
        }
    }
    true
}

/// Solves `L Lᵀ y = b` in place (`b` becomes `y`), with `l` from [`cholesky_in_place`].
#[inline]
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    let b = &mut b[..n];
    // Forward: L z = b, column-oriented.
    for j in 0..n {
        let col = &s[j * n..(j + 1) * n];
        let zj = b[j] / col[j];
        b[j] = zj;
        if zj != 0.0 {
            for (x, &lij) in b[j + 1..].iter_mut().zip(&col[j + 1..]) {
                *x -= lij * zj;
            }
        }
    }
    // Backward: Lᵀ y = z, row i of Lᵀ is column i of L.
    for i in (0..n).rev() {
        let col = &s[i * n..(i + 1) * n];
        let mut acc = b[i];
        for (&lki, &yk) in col[i + 1..].iter().zip(&b[i + 1..]) {
            acc -= lki * yk;
        }
        b[i] = acc / col[i];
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
    let out = &mut out[..r];
    out.fill(0.0);
    for (j, &vj) in v[..c].iter().enumerate() {
        if vj == 0.0 {
            continue;
        }
        for (o, &mij) in out.iter_mut().zip(&s[j * r..(j + 1) * r]) {
            *o += mij * vj;
        }
    }
}

/// `out = Mᵀ v`.
#[inline]
pub fn mat_tr_vec(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let (r, c) = m.shape();
    let s = m.as_slice();
    let v = &v[..r];
    for (j, o) in out[..c].iter_mut().enumerate() {
        *o = s[j * r..(j + 1) * r]
            .iter()
            .zip(v)
            .map(|(a, b)| a * b)
            .sum();
    }
}

/// `out = A B + λ² I` for `A` (`m × n`) and `B` (`n × m`); with `b = None`, `B = Aᵀ`.
#[inline]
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
            if bkc == 0.0 {
                continue;
            }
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
}

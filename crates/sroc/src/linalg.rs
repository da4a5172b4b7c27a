//! Small dense linear algebra on fixed-capacity matrices with runtime sizes (`m ≤ 6` task rows,
//! `n ≤ MAX_DOF` joints), allocation-free.

#![allow(clippy::needless_range_loop)] // index loops mirror the textbook recurrences

use crate::spatial::{JMat, Jac, Mat6, Vec6, MAX_DOF};
use nalgebra::{SMatrix, SVector};

/// Singular value decomposition `J = U Σ Vᵀ` of an `m × n` matrix held in the top-left block of
/// a [`Jac`], by one-sided (Hestenes) Jacobi rotations on `Jᵀ` (accurate for small singular
/// values, unlike the eigenvalues of `J Jᵀ`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Svd {
    /// Rows `m`.
    pub m: usize,
    /// Columns `n`.
    pub n: usize,
    /// Left singular vectors (columns `0..m` of the top-left `m × m` block), complete and
    /// orthonormal even at a rank loss.
    pub u: Mat6,
    /// Singular values, descending; entries `≥ min(m, n)` are zero.
    pub sigma: Vec6,
    /// Right singular vectors: columns `0..n` (top-left `n × n` block), complete and
    /// orthonormal; columns `≥ min(m, n)` (and those of zero `σ`) span the null space.
    pub v: JMat,
}

/// Computes the SVD of the leading `m × n` block of `j`.
///
/// ```
/// use sroc::{linalg::svd, spatial::Jac};
/// let mut j = Jac::zeros();
/// j[(0, 0)] = 3.0; j[(1, 1)] = -2.0; j[(0, 1)] = 1.0;
/// let s = svd(&j, 2, 2);
/// let u = s.u.fixed_view::<2, 2>(0, 0);
/// let v = s.v.fixed_view::<2, 2>(0, 0);
/// let sig = nalgebra::Matrix2::from_diagonal(&s.sigma.fixed_rows::<2>(0).into_owned());
/// assert!((u * sig * v.transpose() - j.fixed_view::<2, 2>(0, 0)).norm() < 1e-12);
/// ```
pub fn svd(j: &Jac, m: usize, n: usize) -> Svd {
    // B = Jᵀ (n × m); rotate its columns until orthogonal: Jᵀ U = V Σ.
    let mut b: SMatrix<f64, MAX_DOF, 6> = SMatrix::zeros();
    for r in 0..m {
        for c in 0..n {
            b[(c, r)] = j[(r, c)];
        }
    }
    let mut u = Mat6::identity();
    for _sweep in 0..40 {
        let mut rotated = false;
        for p in 0..m {
            for q in p + 1..m {
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for k in 0..n {
                    alpha += b[(k, p)] * b[(k, p)];
                    beta += b[(k, q)] * b[(k, q)];
                    gamma += b[(k, p)] * b[(k, q)];
                }
                if gamma.abs() <= 1e-15 * (alpha * beta).sqrt() || gamma == 0.0 {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for k in 0..n {
                    let (bp, bq) = (b[(k, p)], b[(k, q)]);
                    b[(k, p)] = c * bp - s * bq;
                    b[(k, q)] = s * bp + c * bq;
                }
                for k in 0..m {
                    let (up, uq) = (u[(k, p)], u[(k, q)]);
                    u[(k, p)] = c * up - s * uq;
                    u[(k, q)] = s * up + c * uq;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut sigma = Vec6::zeros();
    for k in 0..m {
        sigma[k] = b.column(k).norm();
    }
    // Sort descending (selection sort on ≤ 6 entries), permuting U and B alike.
    for k in 0..m {
        let mut best = k;
        for l in k + 1..m {
            if sigma[l] > sigma[best] {
                best = l;
            }
        }
        if best != k {
            sigma.swap_rows(k, best);
            u.swap_columns(k, best);
            b.swap_columns(k, best);
        }
    }
    let r = m.min(n);
    let mut v = JMat::zeros();
    let scale = sigma[0].max(f64::MIN_POSITIVE);
    let mut filled = 0;
    for k in 0..r {
        if sigma[k] > 1e-13 * scale {
            v.column_mut(k).copy_from(&(b.column(k) / sigma[k]));
            filled = k + 1;
        } else {
            break;
        }
    }
    complete_basis(&mut v, filled, n);
    for k in n..MAX_DOF {
        v[(k, k)] = 1.0;
    }
    Svd { m, n, u, sigma, v }
}

/// Fills columns `filled..n` of `v` (size `n` used) with an orthonormal completion of the
/// first `filled` orthonormal columns (Gram–Schmidt on the unit vectors, twice for accuracy).
fn complete_basis(v: &mut JMat, mut filled: usize, n: usize) {
    for e in 0..n {
        if filled >= n {
            break;
        }
        let mut x = nalgebra::SVector::<f64, MAX_DOF>::zeros();
        x[e] = 1.0;
        for _ in 0..2 {
            for k in 0..filled {
                let c = v.column(k).dot(&x);
                x -= v.column(k) * c;
            }
        }
        let nx = x.norm();
        if nx > 1e-6 {
            v.column_mut(filled).copy_from(&(x / nx));
            filled += 1;
        }
    }
}

impl Svd {
    /// Smallest singular value of the `min(m, n)` (zero when `n < m`).
    pub fn sigma_min(&self) -> f64 {
        if self.n < self.m {
            0.0
        } else {
            self.sigma[self.m.min(self.n) - 1]
        }
    }
    /// Number of singular values below `tol` among the `m`: the rank loss `d` of the task.
    pub fn rank_loss(&self, tol: f64) -> usize {
        (0..self.m).filter(|k| self.sigma[*k] < tol).count()
    }
}

/// Cholesky factorisation `M = L Lᵀ` of the leading `k × k` block of a fixed-capacity symmetric
/// matrix (runtime size, no allocation), with triangular solves. Stored as plain row arrays so
/// that the loops compile to straight-line code for the small sizes used here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallCholesky<const N: usize> {
    l: [[f64; N]; N],
    inv_diag: [f64; N],
    k: usize,
}

impl<const N: usize> SmallCholesky<N> {
    /// Factorises the leading `k × k` block of `m` (only its lower triangle is read). Returns
    /// `None` if a pivot is not positive (not positive definite, or not finite).
    ///
    /// `L` is computed row by row: `Lᵢⱼ = (Mᵢⱼ − Σ_{p<j} Lᵢₚ Lⱼₚ) / Lⱼⱼ` (as a product with the
    /// stored reciprocal `1 / Lⱼⱼ`), `Lᵢᵢ = √(Mᵢᵢ − Σ_{p<i} Lᵢₚ²)`.
    ///
    /// ```
    /// use sroc::linalg::SmallCholesky;
    /// let m = nalgebra::Matrix3::new(4.0, 2.0, 0.0, 2.0, 3.0, 0.0, 0.0, 0.0, 9.0);
    /// let c = SmallCholesky::factor(&m, 2).unwrap();
    /// let x = c.solve(&nalgebra::Vector3::new(2.0, 1.0, 7.0));
    /// assert!((m.fixed_view::<2, 2>(0, 0) * x.fixed_rows::<2>(0) - nalgebra::Vector2::new(2.0, 1.0)).norm() < 1e-14);
    /// assert_eq!(x[2], 7.0); // entries past k pass through
    /// ```
    #[inline]
    pub fn factor(m: &SMatrix<f64, N, N>, k: usize) -> Option<Self> {
        Self::factor_with(m, k)
    }

    #[inline(always)]
    fn factor_with(m: &SMatrix<f64, N, N>, k: usize) -> Option<Self> {
        let k = k.min(N);
        let mut l = [[0.0; N]; N];
        let mut inv_diag = [0.0; N];
        for i in 0..k {
            for j in 0..=i {
                let mut s = m[(i, j)];
                for p in 0..j {
                    s -= l[i][p] * l[j][p];
                }
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return None;
                    }
                    let d = s.sqrt();
                    l[i][i] = d;
                    inv_diag[i] = 1.0 / d;
                } else {
                    l[i][j] = s * inv_diag[j];
                }
            }
        }
        Some(SmallCholesky { l, inv_diag, k })
    }

    /// Solves `M x = b` on the leading `k` entries (entries past `k` are returned unchanged).
    #[inline]
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let (l, k) = (&self.l, self.k.min(N));
        let mut x = [0.0; N];
        x.copy_from_slice(b.as_slice());
        for i in 0..k {
            let mut s = x[i];
            for p in 0..i {
                s -= l[i][p] * x[p];
            }
            x[i] = s * self.inv_diag[i];
        }
        for i in (0..k).rev() {
            let mut s = x[i];
            for p in i + 1..k {
                s -= l[p][i] * x[p];
            }
            x[i] = s * self.inv_diag[i];
        }
        SVector::<f64, N>::from_column_slice(&x)
    }

    /// `Y = L⁻¹ B` (forward substitution on all columns at once; rows past `k` pass through).
    /// The `c` argument is kept for symmetry with callers that know how many columns matter;
    /// every column is processed (whole rows vectorise better than column-by-column solves).
    #[inline]
    pub fn forward_columns<const C: usize>(&self, b: &SMatrix<f64, N, C>, _c: usize) -> SMatrix<f64, N, C> {
        let (l, k) = (&self.l, self.k.min(N));
        let mut rows = [[0.0; C]; N];
        for i in 0..N {
            for j in 0..C {
                rows[i][j] = b[(i, j)];
            }
        }
        for i in 0..k {
            let mut acc = rows[i];
            for p in 0..i {
                let lip = l[i][p];
                let rp = rows[p];
                for j in 0..C {
                    acc[j] -= lip * rp[j];
                }
            }
            let d = self.inv_diag[i];
            for a in acc.iter_mut() {
                *a *= d;
            }
            rows[i] = acc;
        }
        SMatrix::<f64, N, C>::from_fn(|i, j| rows[i][j])
    }

    /// `X = L⁻ᵀ Y` (backward substitution on all columns at once; rows past `k` pass through).
    #[inline]
    pub fn backward_columns<const C: usize>(&self, y: &SMatrix<f64, N, C>, _c: usize) -> SMatrix<f64, N, C> {
        let (l, k) = (&self.l, self.k.min(N));
        let mut rows = [[0.0; C]; N];
        for i in 0..N {
            for j in 0..C {
                rows[i][j] = y[(i, j)];
            }
        }
        for i in (0..k).rev() {
            let mut acc = rows[i];
            for p in i + 1..k {
                let lpi = l[p][i];
                let rp = rows[p];
                for j in 0..C {
                    acc[j] -= lpi * rp[j];
                }
            }
            let d = self.inv_diag[i];
            for a in acc.iter_mut() {
                *a *= d;
            }
            rows[i] = acc;
        }
        SMatrix::<f64, N, C>::from_fn(|i, j| rows[i][j])
    }

    /// Estimate of the condition number of `M`: `(max Lᵢᵢ / min Lᵢᵢ)²` (a lower bound).
    pub fn condition_estimate(&self) -> f64 {
        if self.k == 0 {
            return 1.0;
        }
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..self.k.min(N) {
            lo = lo.min(self.l[i][i]);
            hi = hi.max(self.l[i][i]);
        }
        (hi / lo).powi(2)
    }

    /// `M⁻¹` on the leading block (identity beyond).
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        let mut out = SMatrix::<f64, N, N>::identity();
        for c in 0..self.k {
            let mut e = SVector::<f64, N>::zeros();
            e[c] = 1.0;
            out.set_column(c, &self.solve(&e));
        }
        out
    }
}

/// Solves `M x = b` once for the leading `k × k` block of a symmetric positive-definite `M` (only
/// its lower triangle is read): the Cholesky factorisation of [`SmallCholesky`], done in place
/// on the matrix (no factor object is kept), then the two triangular solves dividing by the
/// pivots. Entries of `b` past `k` are returned unchanged. `None` if a pivot is not positive.
/// This is the one-shot form forward dynamics uses (one solve per factorisation);
/// [`SmallCholesky`] is for several solves with one factor.
///
/// ```
/// use sroc::linalg::cholesky_solve;
/// let m = nalgebra::Matrix3::new(4.0, 2.0, 0.0, 2.0, 3.0, 0.0, 0.0, 0.0, 9.0);
/// let x = cholesky_solve(m, 2, nalgebra::Vector3::new(2.0, 1.0, 7.0)).unwrap();
/// assert!((x - nalgebra::Vector3::new(0.5, 0.0, 7.0)).norm() < 1e-15);
/// ```
#[inline(always)]
pub fn cholesky_solve<const N: usize>(mut a: SMatrix<f64, N, N>, k: usize, mut b: SVector<f64, N>) -> Option<SVector<f64, N>> {
    let n = k.min(N);
    // The lower triangle of `a` becomes L (the upper one is left as it was).
    for j in 0..n {
        let mut d = a[(j, j)];
        for p in 0..j {
            d -= a[(j, p)] * a[(j, p)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut v = a[(i, j)];
            for p in 0..j {
                v -= a[(i, p)] * a[(j, p)];
            }
            a[(i, j)] = v * inv;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for p in 0..i {
            v -= a[(i, p)] * b[p];
        }
        b[i] = v / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for p in i + 1..n {
            v -= a[(p, i)] * b[p];
        }
        b[i] = v / a[(i, i)];
    }
    Some(b)
}

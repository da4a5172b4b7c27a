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

impl Default for Svd {
    /// The SVD of a `0 × 0` block (identity `U`, `V`; storage for [`svd_from_into`]).
    fn default() -> Self {
        Svd { m: 0, n: 0, u: Mat6::identity(), sigma: Vec6::zeros(), v: JMat::identity() }
    }
}

/// `$f` evaluated with `$k` clamped to `$n` and, for the sizes the arms' tasks have (`$n`; 6
/// and 7 joints; a six-row task with one row removed, 5), bound to a literal: an inlined body
/// with a constant loop bound unrolls its loops. The same operations in the same order whatever
/// the branch, so the result is bit for bit that of the runtime bound. (A macro, not a function
/// taking a closure: through a closure the compiler inlined less, measured +400 instructions on
/// a velocity-level tick.)
macro_rules! with_constant_bound {
    ($k:expr, $n:expr, |$b:ident| $f:expr) => {{
        let k: usize = $k;
        if k >= $n {
            let $b = $n;
            $f
        } else if k == 6 {
            let $b = 6;
            $f
        } else if k == 7 {
            let $b = 7;
            $f
        } else if k == 5 {
            let $b = 5;
            $f
        } else {
            let $b = k;
            $f
        }
    }};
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
    svd_with(j, m, n, None)
}

/// [`svd`] warm-started from the left singular vectors `u0` of a nearby matrix (the last tick's
/// SVD of a Jacobian that moved a little): the rotations start from `B = Jᵀ U₀`, `U = U₀`
/// instead of `B = Jᵀ`, `U = I`, so that the sweeps only remove what changed (at a control tick
/// one or two sweeps, against six or more cold). The stopping test and the result are those of
/// the cold SVD, to rounding (the order of the rotations differs); the columns of `U` keep the
/// orientation (sign) of `u0`'s where the singular values are distinct.
///
/// `u0`'s leading `m × m` block must be orthonormal (e.g. the `u` of an [`Svd`] of the same
/// `m`) to `10⁻⁸`, and is re-orthonormalised (Gram–Schmidt) before the sweeps; where it is not
/// (or has non-finite entries), the cold SVD is computed.
///
/// ```
/// use sroc::{linalg::{svd, svd_from}, spatial::Jac};
/// let mut j = Jac::zeros();
/// for r in 0..6 {
///     for c in 0..6 {
///         j[(r, c)] = if r == c { 1.0 + r as f64 } else { 0.1 * ((r * 7 + c * 3) % 5) as f64 };
///     }
/// }
/// let last = svd(&j, 6, 6);
/// j[(2, 3)] += 1e-3; // one tick later
/// let (warm, cold) = (svd_from(&j, 6, 6, &last.u), svd(&j, 6, 6));
/// assert!((warm.sigma - cold.sigma).amax() < 1e-14);
/// let sig = nalgebra::Matrix6::from_diagonal(&warm.sigma);
/// let v6 = warm.v.fixed_view::<6, 6>(0, 0);
/// assert!((warm.u * sig * v6.transpose() - j.fixed_view::<6, 6>(0, 0)).amax() < 1e-13);
/// ```
pub fn svd_from(j: &Jac, m: usize, n: usize, u0: &Mat6) -> Svd {
    let mut out = Svd::default();
    svd_from_into(j, m, n, u0, &mut out);
    out
}

/// [`svd_from`] written into `out` (no 850-byte value moved through the stack: a tick inside a
/// singular region keeps one as its workspace).
///
/// ```
/// use sroc::{linalg::{svd, svd_from, svd_from_into, Svd}, spatial::Jac};
/// let j = Jac::from_fn(|r, c| if c < 6 { ((r * 5 + c * 3) % 7) as f64 - 2.5 } else { 0.0 });
/// let mut out = Svd::default();
/// svd_from_into(&j, 6, 6, &svd(&j, 6, 6).u, &mut out);
/// assert_eq!(out, svd_from(&j, 6, 6, &svd(&j, 6, 6).u));
/// ```
pub fn svd_from_into(j: &Jac, m: usize, n: usize, u0: &Mat6, out: &mut Svd) {
    // Modified Gram–Schmidt on the leading m × m block: the rotations of one SVD keep U
    // orthonormal only to rounding, and a warm start chained over thousands of ticks would
    // accumulate that (≈ 10⁻¹⁵ per tick); re-orthonormalised, each start is exact to rounding.
    let mm = m.min(6);
    let mut u = Mat6::identity();
    let mut worst = 0.0f64;
    for a in 0..mm {
        let mut c = [0.0; 6];
        for k in 0..mm {
            c[k] = u0[(k, a)];
        }
        let len0 = c[..mm].iter().map(|x| x * x).sum::<f64>().sqrt();
        for b in 0..a {
            let d: f64 = (0..mm).map(|k| u[(k, b)] * c[k]).sum();
            worst = worst.max(d.abs());
            for k in 0..mm {
                c[k] -= d * u[(k, b)];
            }
        }
        let len = c[..mm].iter().map(|x| x * x).sum::<f64>().sqrt();
        worst = worst.max((len0 - 1.0).abs());
        if !(len > 0.5) {
            return svd_with_into(j, m, n, None, out);
        }
        for k in 0..mm {
            u[(k, a)] = c[k] / len;
        }
    }
    if !(worst <= 1e-8) {
        return svd_with_into(j, m, n, None, out);
    }
    svd_with_into(j, m, n, Some(&u), out)
}

/// The Jacobi rotations of [`svd`] and the singular values sorted descending: `(U, σ, B = V Σ)`.
#[inline(always)]
fn rotations_sorted(j: &Jac, m: usize, n: usize, u0: Option<&Mat6>) -> (Mat6, Vec6, SMatrix<f64, MAX_DOF, 6>) {
    // B = Jᵀ (n × m); rotate its columns until orthogonal: Jᵀ U = V Σ. The columns of B and U
    // are kept as fixed-length arrays (3, 6, 7 or MAX_DOF entries) with zeros past `n` (and U's
    // past `m`): the sums and rotations run over all rows, the padding adding exact zeros, so the
    // result is that of `n` rows, bit for bit whatever the length (and straight-line code).
    let mut u = Mat6::identity();
    let mut b: SMatrix<f64, MAX_DOF, 6> = SMatrix::zeros();
    jacobi(j, m, n, u0, &mut u, &mut b);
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
    (u, sigma, b)
}

/// The left singular vectors and the singular values of the leading `m × n` block of `j`: the
/// `u` and `sigma` of [`svd`], bit for bit, without the right singular vectors (what a lost
/// direction needs).
///
/// ```
/// use sroc::{linalg::{left_singular, svd}, spatial::Jac};
/// let j = Jac::from_fn(|r, c| if r < 3 && c < 4 { ((r * 5 + c * 3) % 7) as f64 - 2.5 } else { 0.0 });
/// let (u, sigma) = left_singular(&j, 3, 4);
/// let full = svd(&j, 3, 4);
/// assert_eq!((u, sigma), (full.u, full.sigma));
/// ```
pub fn left_singular(j: &Jac, m: usize, n: usize) -> (Mat6, Vec6) {
    let (u, sigma, _) = rotations_sorted(j, m, n, None);
    (u, sigma)
}

/// The left singular vector of the smallest singular value of a `3 × n` block `B` (the leading
/// `n` columns of `b`), from the eigenvalues of the symmetric `M = B Bᵀ`, without iterating:
///
/// - `λ₃`, the smallest eigenvalue of `M`, in closed form (`q = tr M / 3`,
///   `p = √(‖M − q I‖²_F / 6)`, `r = det((M − q I)/p) / 2`,
///   `λ₃ = q + 2 p cos(acos(r)/3 + 2π/3)`);
/// - `u₃` along the largest cross product of two rows of `M − λ₃ I`: those rows span the plane of
///   `u₁`, `u₂`, and each cross product is a column of `adj(M − λ₃ I) = (λ₁ − λ₃)(λ₂ − λ₃) u₃ u₃ᵀ`.
///
/// The vector's error is about `ε λ₁² / ((λ₁ − λ₃)(λ₂ − λ₃))`: forming `B Bᵀ` loses the
/// smallest singular *value* (`λ₃ = σ₃²` is known only to `ε σ₁²`), not the direction, which
/// depends on the gap to `σ₂`. Where that gap is below `10⁻⁶ λ₁` (the direction is then
/// ill-determined, e.g. a block of rank one) it returns `None`, and the caller falls back to
/// the Jacobi SVD ([`left_singular`]). Sign: the largest-magnitude component is positive.
/// About a tenth of the instructions of [`left_singular`] on the PUMA's elbow block.
///
/// ```
/// use sroc::{linalg::{left_singular, smallest_left_singular_3}, spatial::{Jac, MAX_DOF}};
/// let j = Jac::from_fn(|r, c| if r < 3 && c < 3 { [[0.3, -0.1, 0.2], [0.05, 0.4, 0.1], [0.31, 0.29, 0.3]][r][c] } else { 0.0 });
/// let u = smallest_left_singular_3(&j.fixed_rows::<3>(0).into_owned(), 3).unwrap();
/// let (us, _) = left_singular(&j, 3, 3);
/// let reference = us.fixed_view::<3, 1>(0, 2).into_owned();
/// assert!((u.dot(&reference).abs() - 1.0).abs() < 1e-14);
/// ```
pub fn smallest_left_singular_3(b: &SMatrix<f64, 3, MAX_DOF>, n: usize) -> Option<nalgebra::Vector3<f64>> {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    for c in 0..n.min(MAX_DOF) {
        let col = b.fixed_view::<3, 1>(0, c);
        for i in 0..3 {
            for k in 0..=i {
                m[(i, k)] += col[i] * col[k];
            }
        }
    }
    let (m00, m11, m22, m10, m20, m21) = (m[(0, 0)], m[(1, 1)], m[(2, 2)], m[(1, 0)], m[(2, 0)], m[(2, 1)]);
    let q = (m00 + m11 + m22) / 3.0;
    let (d0, d1, d2) = (m00 - q, m11 - q, m22 - q);
    let off = m10 * m10 + m20 * m20 + m21 * m21;
    let p = ((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * off) / 6.0).sqrt();
    if !(p > 0.0) || !p.is_finite() {
        return None;
    }
    // det((M − q I) / p) / 2
    let det = d0 * (d1 * d2 - m21 * m21) - m10 * (m10 * d2 - m21 * m20) + m20 * (m10 * m21 - d1 * m20);
    let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let rows = [
        nalgebra::Vector3::new(m00 - l3, m10, m20),
        nalgebra::Vector3::new(m10, m11 - l3, m21),
        nalgebra::Vector3::new(m20, m21, m22 - l3),
    ];
    let cands = [rows[0].cross(&rows[1]), rows[0].cross(&rows[2]), rows[1].cross(&rows[2])];
    let mut best = cands[0];
    for c in &cands[1..] {
        if c.norm_squared() > best.norm_squared() {
            best = *c;
        }
    }
    let norm = best.norm();
    if !(norm > 1e-6 * l1 * l1) || !norm.is_finite() {
        return None;
    }
    let u = best / norm;
    let big = if u[0].abs() >= u[1].abs() && u[0].abs() >= u[2].abs() {
        u[0]
    } else if u[1].abs() >= u[2].abs() {
        u[1]
    } else {
        u[2]
    };
    Some(if big < 0.0 { -u } else { u })
}

/// [`svd`] (`u0 = None`) or [`svd_from`].
#[inline(always)]
fn svd_with(j: &Jac, m: usize, n: usize, u0: Option<&Mat6>) -> Svd {
    let mut out = Svd::default();
    svd_with_into(j, m, n, u0, &mut out);
    out
}

/// [`svd_with`] written into `out`.
#[inline(always)]
fn svd_with_into(j: &Jac, m: usize, n: usize, u0: Option<&Mat6>, out: &mut Svd) {
    let (u, sigma, b) = rotations_sorted(j, m, n, u0);
    let r = m.min(n);
    let v = &mut out.v;
    v.fill(0.0);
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
    complete_basis(v, filled, n);
    for k in n..MAX_DOF {
        v[(k, k)] = 1.0;
    }
    (out.m, out.n, out.u, out.sigma) = (m, n, u, sigma);
}

/// [`jacobi_rotations`] on arrays as wide as the block's columns (3, 6, 7 or `MAX_DOF`), with
/// the row count a literal for 6- and 7-column blocks (`with_constant_bound!`): bit for bit the
/// same sweeps whatever the width.
#[inline(always)]
fn jacobi(j: &Jac, m: usize, n: usize, u0: Option<&Mat6>, u: &mut Mat6, b: &mut SMatrix<f64, MAX_DOF, 6>) {
    if n <= 3 {
        jacobi_rotations::<3>(j, m, n, u0, u, b);
    } else if n <= 6 {
        with_constant_bound!(m, 6, |mm| jacobi_rotations::<6>(j, mm, n, u0, u, b));
    } else if n == 7 {
        with_constant_bound!(m, 6, |mm| jacobi_rotations::<7>(j, mm, n, u0, u, b));
    } else {
        jacobi_rotations::<MAX_DOF>(j, m, n, u0, u, b);
    }
}

/// The one-sided Jacobi rotations of [`svd`] on the columns of `B = Jᵀ` (`R ≥ n` rows, zero
/// past `n`), accumulated in `U`; writes the rotated `B` (= `V Σ`) and `U`. With a warm start
/// `u0` ([`svd_from`]) they start from `B = Jᵀ U₀`, `U = U₀` (the leading `m × m` block).
#[inline(always)]
fn jacobi_rotations<const R: usize>(
    j: &Jac,
    m: usize,
    n: usize,
    u0: Option<&Mat6>,
    u_out: &mut Mat6,
    b_out: &mut SMatrix<f64, MAX_DOF, 6>,
) {
    let m = m.min(6);
    let mut cols = [[0.0; R]; 6];
    let mut u = [[0.0; 6]; 6];
    match u0 {
        None => {
            for r in 0..m {
                for c in 0..n.min(R) {
                    cols[r][c] = j[(r, c)];
                }
            }
            for (k, col) in u.iter_mut().enumerate() {
                col[k] = 1.0;
            }
        }
        Some(u0) => {
            // Column a of B = Jᵀ u0_a; U's columns past m stay unit vectors.
            for a in 0..6 {
                if a < m {
                    for k in 0..m {
                        u[a][k] = u0[(k, a)];
                    }
                    for c in 0..n.min(R) {
                        let mut s = 0.0;
                        for r in 0..m {
                            s += j[(r, c)] * u[a][r];
                        }
                        cols[a][c] = s;
                    }
                } else {
                    u[a][a] = 1.0;
                }
            }
        }
    }
    for _sweep in 0..40 {
        let mut rotated = false;
        for p in 0..m {
            for q in p + 1..m {
                let (bp, bq) = (cols[p], cols[q]);
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for k in 0..R {
                    alpha += bp[k] * bp[k];
                    beta += bq[k] * bq[k];
                    gamma += bp[k] * bq[k];
                }
                if gamma.abs() <= 1e-15 * (alpha * beta).sqrt() || gamma == 0.0 {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for k in 0..R {
                    cols[p][k] = c * bp[k] - s * bq[k];
                    cols[q][k] = s * bp[k] + c * bq[k];
                }
                let (up, uq) = (u[p], u[q]);
                for k in 0..6 {
                    u[p][k] = c * up[k] - s * uq[k];
                    u[q][k] = s * up[k] + c * uq[k];
                }
            }
        }
        if !rotated {
            break;
        }
    }
    for c in 0..6 {
        for k in 0..6 {
            u_out[(k, c)] = u[c][k];
        }
        for k in 0..R {
            b_out[(k, c)] = cols[c][k];
        }
    }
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
        Self::factor_with(m, k, 0.0)
    }

    /// [`SmallCholesky::factor`] of `M + δ I` (the leading `k × k` block), without forming it:
    /// `δ` is added to each diagonal entry as it is read, so the result is bit for bit that of
    /// the shifted matrix (damped least squares, `J Jᵀ + λ² I`).
    ///
    /// ```
    /// use sroc::linalg::SmallCholesky;
    /// let m = nalgebra::Matrix3::new(4.0, 2.0, 0.5, 2.0, 3.0, 0.1, 0.5, 0.1, 9.0);
    /// let shifted = m + nalgebra::Matrix3::identity() * 0.25;
    /// assert_eq!(SmallCholesky::factor_shifted(&m, 3, 0.25), SmallCholesky::factor(&shifted, 3));
    /// ```
    #[inline]
    pub fn factor_shifted(m: &SMatrix<f64, N, N>, k: usize, shift: f64) -> Option<Self> {
        Self::factor_with(m, k, shift)
    }

    /// The factorisation, its loop bound a constant for the common sizes
    /// (`with_constant_bound!`).
    #[inline(always)]
    fn factor_with(m: &SMatrix<f64, N, N>, k: usize, shift: f64) -> Option<Self> {
        with_constant_bound!(k, N, |b| Self::factor_k(m, b, shift))
    }

    #[inline(always)]
    fn factor_k(m: &SMatrix<f64, N, N>, k: usize, shift: f64) -> Option<Self> {
        let mut l = [[0.0; N]; N];
        let mut inv_diag = [0.0; N];
        for i in 0..k {
            for j in 0..i {
                let mut s = m[(i, j)];
                for p in 0..j {
                    s -= l[i][p] * l[j][p];
                }
                l[i][j] = s * inv_diag[j];
            }
            let mut s = m[(i, i)] + shift;
            for p in 0..i {
                s -= l[i][p] * l[i][p];
            }
            if !(s > 0.0 && s.is_finite()) {
                return None;
            }
            let d = s.sqrt();
            l[i][i] = d;
            inv_diag[i] = 1.0 / d;
        }
        Some(SmallCholesky { l, inv_diag, k })
    }

    /// Solves `M x = b` on the leading `k` entries (entries past `k` are returned unchanged).
    #[inline]
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        with_constant_bound!(self.k, N, |k| self.solve_k(b, k))
    }

    #[inline(always)]
    fn solve_k(&self, b: &SVector<f64, N>, k: usize) -> SVector<f64, N> {
        let l = &self.l;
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
        let mut rows = [[0.0; C]; N];
        for i in 0..N {
            for j in 0..C {
                rows[i][j] = b[(i, j)];
            }
        }
        self.forward_rows(rows)
    }

    /// Forward substitution `L⁻¹ B` on the rows of `B`.
    #[inline(always)]
    fn forward_rows<const C: usize>(&self, rows: [[f64; C]; N]) -> SMatrix<f64, N, C> {
        with_constant_bound!(self.k, N, |k| self.forward_rows_k(rows, k))
    }

    #[inline(always)]
    fn forward_rows_k<const C: usize>(&self, mut rows: [[f64; C]; N], k: usize) -> SMatrix<f64, N, C> {
        let l = &self.l;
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

    /// [`SmallCholesky::forward_columns`] of `B = Bᵗᵀ`, given `Bᵗ` (e.g. `J` for `L⁻¹ Jᵀ`), bit
    /// for bit `forward_columns(&bt.transpose(), c)`: the rows of `B` are the contiguous columns
    /// of `Bᵗ`, so no transposed copy is formed.
    ///
    /// ```
    /// use sroc::linalg::SmallCholesky;
    /// let m = nalgebra::Matrix3::new(4.0, 2.0, 0.5, 2.0, 3.0, 0.1, 0.5, 0.1, 9.0);
    /// let c = SmallCholesky::factor(&m, 3).unwrap();
    /// let bt = nalgebra::Matrix2x3::new(1.0, -2.0, 0.3, 0.7, 5.0, -1.1);
    /// assert_eq!(c.forward_columns_of_transpose(&bt), c.forward_columns(&bt.transpose(), 2));
    /// ```
    #[inline]
    pub fn forward_columns_of_transpose<const C: usize>(&self, bt: &SMatrix<f64, C, N>) -> SMatrix<f64, N, C> {
        let mut rows = [[0.0; C]; N];
        for (i, row) in rows.iter_mut().enumerate() {
            row.copy_from_slice(bt.column(i).as_slice());
        }
        self.forward_rows(rows)
    }

    /// `X = L⁻ᵀ Y` (backward substitution on all columns at once; rows past `k` pass through).
    #[inline]
    pub fn backward_columns<const C: usize>(&self, y: &SMatrix<f64, N, C>, _c: usize) -> SMatrix<f64, N, C> {
        with_constant_bound!(self.k, N, |k| self.backward_columns_k(y, k))
    }

    #[inline(always)]
    fn backward_columns_k<const C: usize>(&self, y: &SMatrix<f64, N, C>, k: usize) -> SMatrix<f64, N, C> {
        let l = &self.l;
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

/// The Gram matrix `Yᵀ Y`, bit for bit `y.tr_mul(y)`, from its lower triangle (the upper one
/// mirrored): each entry `Σ_p Y_pi Y_pj` is summed in the order nalgebra's dot product sums it
/// (eight partial sums `s₀ … s₇` over each block of eight rows, added to the total as
/// `s₀ + s₄`, `s₁ + s₅`, `s₂ + s₆`, `s₃ + s₇`, then the remaining rows one by one), in a little
/// more than half the products.
///
/// ```
/// let y = nalgebra::SMatrix::<f64, 8, 6>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.7 / (1.0 + j as f64));
/// assert_eq!(sroc::linalg::gram(&y), y.tr_mul(&y));
/// ```
#[inline]
pub fn gram<const R: usize, const C: usize>(y: &SMatrix<f64, R, C>) -> SMatrix<f64, C, C> {
    let mut g = SMatrix::<f64, C, C>::zeros();
    for i in 0..C {
        let ci = y.column(i);
        for j in 0..=i {
            let cj = y.column(j);
            let mut res = 0.0;
            let mut p = 0;
            while R - p >= 8 {
                let mut acc = [0.0f64; 8];
                for (k, a) in acc.iter_mut().enumerate() {
                    *a += ci[p + k] * cj[p + k];
                }
                res += acc[0] + acc[4];
                res += acc[1] + acc[5];
                res += acc[2] + acc[6];
                res += acc[3] + acc[7];
                p += 8;
            }
            for k in p..R {
                res += ci[k] * cj[k];
            }
            g[(i, j)] = res;
            g[(j, i)] = res;
        }
    }
    g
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
    cholesky_solve_in_place(&mut a, k, &mut b).then_some(b)
}

/// [`cholesky_solve`] in place: the lower triangle of the leading `k × k` block of `a` becomes
/// `L` (the upper one is left as it was) and `b` becomes `x`; `false` (with `a`, `b` partly
/// overwritten) if a pivot is not positive or NaN. Inlined, so that a constant `k` (e.g. the
/// forward dynamics' 6- and 7-joint paths) unrolls the loops.
///
/// ```
/// use sroc::linalg::cholesky_solve_in_place;
/// let mut a = nalgebra::Matrix2::new(4.0, 2.0, 2.0, 3.0);
/// let mut b = nalgebra::Vector2::new(2.0, 1.0);
/// assert!(cholesky_solve_in_place(&mut a, 2, &mut b));
/// assert!((b - nalgebra::Vector2::new(0.5, 0.0)).norm() < 1e-15);
/// ```
#[inline(always)]
pub fn cholesky_solve_in_place<const N: usize>(a: &mut SMatrix<f64, N, N>, k: usize, b: &mut SVector<f64, N>) -> bool {
    let n = k.min(N);
    for j in 0..n {
        let mut d = a[(j, j)];
        for p in 0..j {
            d -= a[(j, p)] * a[(j, p)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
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
    true
}

/// Relative shifts `η₁` of the first factorisation of [`SigmaMinTracker::track`], tried in turn:
/// `G − s₁ I` with `s₁ = (1 − η₁) θ₀` is factorised only if the warm start's Rayleigh quotient
/// `θ₀` is within `η₁` of `σ_min²` (otherwise the next, then the full SVD). The closer shift
/// converges faster (rate `η₁ θ₀ / (λ₂ − λ_min)`), the wider one accepts a poorer warm start;
/// the last (`s₁ = 0`, plain inverse iteration, rate `λ_min / λ₂`) is for the fast rotation of
/// `u_min` near a double singularity, where `σ_min ≪ σ₂` makes it converge quickly anyway.
const WARM_SHIFTS: [f64; 3] = [1e-4, 1e-2, 1.0];
/// Relative margin `η₂` of the certificate of [`SigmaMinTracker::track`] (at least: it is widened
/// to stay clear of the rounding of `G`).
const CERTIFY_MARGIN: f64 = 1e-10;
/// Below `σ_min² < WARM_FLOOR · tr(J Jᵀ)` the warm path hands over to the full SVD (the
/// certificate on `J Jᵀ` cannot resolve such small singular values relative to the rest).
const WARM_FLOOR: f64 = 1e-8;
/// Largest number of shifted inverse iterations per tick.
const WARM_ITERATIONS: usize = 4;
/// Largest residual `‖G x − θ x‖ / tr G` of [`SigmaMinTracker::track_isolated`]'s vector.
const ISOLATED_RESIDUAL: f64 = 1e-13;

/// Where [`SigmaMinTracker::track`] took `σ_min` from.
// Returned by value and consumed at once; boxing the SVD would allocate in a control tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SmallestSingular {
    /// The warm-started path: `σ_min` (certified, see [`SigmaMinTracker`]) and its left
    /// singular vector `u` (unit, entries past `m` zero; sign arbitrary).
    Warm {
        /// `σ_min`.
        sigma: f64,
        /// `u_min`.
        u: Vec6,
    },
    /// The full SVD (first tick, or the warm path could not certify its result).
    Full(Svd),
}

impl SmallestSingular {
    /// `σ_min` (zero when `n < m`, as [`Svd::sigma_min`]).
    pub fn sigma(&self) -> f64 {
        match self {
            SmallestSingular::Warm { sigma, .. } => *sigma,
            SmallestSingular::Full(s) => s.sigma_min(),
        }
    }
}

/// The smallest singular value `σ_min` of a task Jacobian, tracked from tick to tick: what the
/// damped-least-squares schedules and the SVD region test need, at a fraction of a full SVD.
///
/// With `G = J Jᵀ` (`m × m`, `m ≤ n`), `σ_min² = λ_min(G)` and `u_min` is its eigenvector. The
/// last tick's `u` (`x`, unit) is the warm start; one tick later (≈ 1 ms) it is nearly right:
///
/// 1. `θ₀ = ‖Jᵀ x‖²` (the Rayleigh quotient, `θ₀ ≥ λ_min`);
/// 2. `G − s₁ I = L₁ L₁ᵀ` (Cholesky) with `s₁ = (1 − η₁) θ₀`, `η₁ = 10⁻⁴` (else `10⁻²`, else 1). By Sylvester's law of
///    inertia it exists iff every eigenvalue of `G` exceeds `s₁`, so `λ_min ∈ (s₁, θ₀]`, and
///    shifted inverse iteration on it converges to `λ_min`: `x ← (G − s₁ I)⁻¹ x / ‖·‖`,
///    `θ = ‖Jᵀ x‖²`, at the rate `(λ_min − s₁)/(λ₂ − s₁) ≤ η₁ θ₀ / (λ₂ − λ_min)` per
///    iteration (at most four, until `θ` stalls);
/// 3. certificate: `G − s₂ I = L₂ L₂ᵀ` exists with `s₂ = (1 − η₂) θ`, `η₂ = max(10⁻¹⁰,
///    64 ε tr G / θ)`, so `λ_min ∈ (s₂, θ]` and `σ_min = √θ` to a relative `η₂/2`.
///
/// The certified relative accuracy of `σ_min` is thus `η₂ / 2 ≤ 7·10⁻⁷` (`5·10⁻¹¹` once
/// `σ_min² ≥ 0.14 tr G`); that bound is approached only for a cluster of nearly equal, small
/// smallest singular values (a double singularity), and otherwise the value is that of the SVD
/// to `≈ 10⁻¹⁴` (`θ` is a Rayleigh quotient of `J`, and the vector converges).
///
/// Any failure (no warm start, `θ₀ < 10⁻⁸ tr G`, either factorisation refused — a warm start
/// off by more than `η₁`, as when the two smallest singular values swap — or non-finite
/// entries) falls back to the full [`svd`], which also reseeds `x`. The first tick is therefore
/// exactly the SVD's, and later ticks agree with it to rounding (`θ` is a Rayleigh quotient of
/// `J` itself, not of `G`): the state changes the cost of a tick, not its result.
/// [`SigmaMinTracker::reset`] forgets the warm start.
///
/// Near and inside a region, [`SigmaMinTracker::track_isolated`] runs the same warm path and
/// also certifies that the other singular values are above a bound (one direction lost: the
/// pair is all a tick needs); where they are not, [`SigmaMinTracker::full_svd`] warm-starts
/// the whole SVD in the same way ([`svd_from`] from the last full SVD's `U`), with the same
/// guarantee: the cold SVD's result to rounding.
///
/// ```
/// use sroc::linalg::{svd, SigmaMinTracker, SmallestSingular};
/// use sroc::spatial::Jac;
/// let mut j = Jac::zeros();
/// for r in 0..6 {
///     for c in 0..6 {
///         j[(r, c)] = if r == c { 1.0 + r as f64 } else { 0.1 * ((r * 7 + c * 3) % 5) as f64 };
///     }
/// }
/// let mut t = SigmaMinTracker::default();
/// assert!(matches!(t.track(&j, 6, 6), SmallestSingular::Full(_))); // cold: the full SVD
/// j[(2, 3)] += 1e-3; // one tick later
/// let s = t.track(&j, 6, 6);
/// assert!(matches!(s, SmallestSingular::Warm { .. }));
/// let exact = svd(&j, 6, 6).sigma_min();
/// assert!((s.sigma() - exact).abs() < 1e-12 * exact);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SigmaMinTracker {
    /// Last tick's `u_min` (unit over the first `m` entries).
    u: Vec6,
    /// The left singular vectors of the last full SVD (the warm start of
    /// [`SigmaMinTracker::full_svd`]; valid with `m > 0`).
    u_full: Mat6,
    /// Last tick's `σ_min` (0 when there is no warm start).
    sigma: f64,
    /// Rows `m` and columns `n` it was computed for; `m = 0`: no warm start.
    m: usize,
    n: usize,
}

impl SigmaMinTracker {
    /// Forgets the warm start: the next [`SigmaMinTracker::track`] is a full SVD.
    pub fn reset(&mut self) {
        *self = SigmaMinTracker::default();
    }

    /// Seeds the warm start from a full SVD of the same `m × n` block (its `u_min`).
    pub fn seed(&mut self, s: &Svd) {
        self.reset();
        let (m, n) = (s.m, s.n);
        if m == 0 || m > n || m > 6 {
            return;
        }
        let u = s.u.column(m - 1).into_owned();
        if u.iter().all(|x| x.is_finite()) && s.sigma_min().is_finite() {
            for k in 0..m {
                self.u[k] = u[k];
            }
            self.u_full = s.u;
            self.m = m;
            self.n = n;
            self.sigma = s.sigma_min();
        }
    }

    /// The last `σ_min` tracked (`None` before the first, after [`SigmaMinTracker::reset`] or a
    /// non-finite input): lets a caller that needs the full SVD below some `σ_min` go straight
    /// to it while the last tick was there.
    pub fn last_sigma(&self) -> Option<f64> {
        (self.m > 0).then_some(self.sigma)
    }

    /// The full SVD of the leading `m × n` block of `j`, warm-started ([`svd_from`]) from the
    /// last full SVD of the same shape when there is one (a cold [`svd`] otherwise), and reseeding
    /// the warm start: what a tick inside a singular region computes every tick.
    pub fn full_svd(&mut self, j: &Jac, m: usize, n: usize) -> Svd {
        let mut s = Svd::default();
        self.full_svd_into(j, m, n, &mut s);
        s
    }

    /// [`SigmaMinTracker::full_svd`] written into `out`.
    pub fn full_svd_into(&mut self, j: &Jac, m: usize, n: usize, out: &mut Svd) {
        if self.m == m && self.n == n {
            svd_from_into(j, m, n, &self.u_full, out);
        } else {
            svd_with_into(j, m, n, None, out);
        }
        self.seed(out);
    }

    /// The smallest singular pair of the leading `m × n` block of `j` by the warm path alone,
    /// where it is certified *isolated*: every other singular value above `bound`
    /// (`G + tr G · x xᵀ − bound² I = L Lᵀ`, Cholesky; its smallest eigenvalue bounds `λ₂(G)`
    /// from below by the interlacing of a rank-one update), and the vector `x` an eigenvector
    /// of `G` to a residual `‖G x − θ x‖ ≤ 10⁻¹³ tr G` (its angle to `u_min` is at most
    /// `‖r‖ / (λ₂ − θ)`). `Some((σ_min, u_min))`; `None` (no warm start, a failed certificate, two
    /// singular values below `bound`) leaves the warm start as it was, and the caller takes
    /// the full SVD ([`SigmaMinTracker::full_svd_into`]). What a tick inside an SVD region with one
    /// direction lost needs, in about a third of the warm-started full SVD's instructions.
    ///
    /// ```
    /// use sroc::linalg::{svd, SigmaMinTracker};
    /// use sroc::spatial::Jac;
    /// let mut j = Jac::from_fn(|r, c| if r < 6 && c < 6 { if r == c { 1.0 + r as f64 } else { 0.1 * ((r * 7 + c * 3) % 5) as f64 } } else { 0.0 });
    /// j[(5, 5)] = 0.3; // σ_min ≈ 0.24; the next, σ₅ ≈ 0.93
    /// let mut t = SigmaMinTracker::default();
    /// t.full_svd(&j, 6, 6);
    /// j[(2, 3)] += 1e-4; // one tick later
    /// let (sigma, u) = t.track_isolated(&j, 6, 6, 0.5).unwrap();
    /// let exact = svd(&j, 6, 6);
    /// assert!((sigma - exact.sigma_min()).abs() < 1e-13);
    /// assert!((u.dot(&exact.u.column(5).into_owned()).abs() - 1.0).abs() < 1e-13);
    /// assert!(t.track_isolated(&j, 6, 6, 1.0).is_none()); // σ₅ is not above 1
    /// ```
    pub fn track_isolated(&mut self, j: &Jac, m: usize, n: usize, bound: f64) -> Option<(f64, Vec6)> {
        if self.m != m || self.n != n {
            return None;
        }
        let (sigma, u) = warm_sigma_min(j, m, n, &self.u, Some(bound))?;
        self.u = u;
        self.sigma = sigma;
        Some((sigma, u))
    }

    /// `σ_min` of the leading `m × n` block of `j` (see the type's docs): the certified warm
    /// path when it can, else the full SVD (returned, and reseeding the warm start).
    pub fn track(&mut self, j: &Jac, m: usize, n: usize) -> SmallestSingular {
        if self.m == m && self.n == n {
            if let Some((sigma, u)) = warm_sigma_min(j, m, n, &self.u, None) {
                self.u = u;
                self.sigma = sigma;
                return SmallestSingular::Warm { sigma, u };
            }
        }
        let s = svd(j, m, n);
        self.seed(&s);
        SmallestSingular::Full(s)
    }
}

/// The warm path of [`SigmaMinTracker::track`]: `Some((σ_min, u_min))` when certified.
///
/// Everything is done at the fixed size `6 × MAX_DOF` (straight-line code): `J` is copied with
/// zeros past `m × n`, and `G − s I` is padded past `m` with a unit diagonal, which leaves the
/// factorisation and the solves of the leading block unchanged.
///
/// With `isolate = Some(b)` it also certifies that every other singular value exceeds `b`
/// ([`SigmaMinTracker::track_isolated`]), and returns `None` where it cannot.
fn warm_sigma_min(j: &Jac, m: usize, n: usize, x0: &Vec6, isolate: Option<f64>) -> Option<(f64, Vec6)> {
    if m == 0 || m > n || m > 6 || n > MAX_DOF {
        return None;
    }
    if n <= 6 {
        warm_sigma_min_fixed::<6>(j, m, n, x0, isolate)
    } else {
        warm_sigma_min_fixed::<MAX_DOF>(j, m, n, x0, isolate)
    }
}

/// [`warm_sigma_min`] with the rows of `J` held as `C ≥ n` entries.
fn warm_sigma_min_fixed<const C: usize>(j: &Jac, m: usize, n: usize, x0: &Vec6, isolate: Option<f64>) -> Option<(f64, Vec6)> {
    let mut b = [[0.0; C]; 6];
    for (r, row) in b.iter_mut().enumerate().take(m) {
        for (c, e) in row.iter_mut().enumerate().take(n) {
            *e = j[(r, c)];
        }
    }
    // G = J Jᵀ (lower triangle).
    let mut g = [[0.0; 6]; 6];
    let mut trace = 0.0;
    for r in 0..6 {
        for c in 0..=r {
            let mut s = 0.0;
            for k in 0..C {
                s += b[r][k] * b[c][k];
            }
            g[r][c] = s;
        }
        trace += g[r][r];
    }
    // Rayleigh quotient ‖Jᵀ x‖² of a unit x (from J itself: as accurate as the SVD).
    let rayleigh = |x: &Vec6| {
        let mut y = [0.0; C];
        for r in 0..6 {
            for k in 0..C {
                y[k] += b[r][k] * x[r];
            }
        }
        y.iter().map(|v| v * v).sum::<f64>()
    };
    // Cholesky of G − s I (padded past m with 1 on the diagonal).
    let shifted = |s: f64| factor_padded(m, |r, c| if r == c { g[r][r] - s } else { g[r][c] });
    let theta0 = rayleigh(x0);
    if !(theta0 >= WARM_FLOOR * trace && trace.is_finite()) {
        return None;
    }
    let c1 = WARM_SHIFTS.iter().find_map(|eta| shifted((1.0 - eta) * theta0))?;
    let (mut x, mut theta) = (*x0, theta0);
    for _ in 0..WARM_ITERATIONS {
        let y = c1.solve(&x);
        let norm = y.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        let next = y / norm;
        let t = rayleigh(&next);
        let stalled = (theta - t).abs() <= 1e-14 * t;
        x = next;
        theta = t;
        if stalled {
            break;
        }
    }
    let eta = CERTIFY_MARGIN.max(64.0 * f64::EPSILON * trace / theta);
    shifted((1.0 - eta) * theta)?;
    if let Some(bound) = isolate {
        // The vector: the residual `‖G x − θ x‖ ≤ ISOLATED_RESIDUAL · tr G` bounds the angle
        // to `u_min` by `‖r‖ / (λ₂ − θ)`.
        let mut r2 = 0.0;
        for r in 0..m {
            let mut gx = 0.0;
            for c in 0..m {
                gx += if c <= r { g[r][c] } else { g[c][r] } * x[c];
            }
            r2 += (gx - theta * x[r]).powi(2);
        }
        if !(r2.sqrt() <= ISOLATED_RESIDUAL * trace) {
            return None;
        }
        // Every other eigenvalue above `b²`: `G + tr G · x xᵀ − b² I` positive definite. (Its
        // smallest eigenvalue is at most `λ₂(G)`, by interlacing of a rank-one update, whatever
        // the accuracy of `x`.)
        let b2 = bound * bound;
        factor_padded(m, |r, c| g[r][c] + trace * x[r] * x[c] - if r == c { b2 } else { 0.0 })?;
    }
    Some((theta.sqrt(), x))
}

/// The Cholesky factor of the symmetric 6 × 6 matrix whose lower triangle over the leading
/// `m × m` block is `entry(r, c)` (`r ≥ c`), padded past `m` with a unit diagonal (which leaves
/// the factorisation of the leading block unchanged); `None` if it is not positive definite.
#[inline(always)]
fn factor_padded(m: usize, entry: impl Fn(usize, usize) -> f64) -> Option<SmallCholesky<6>> {
    let h = Mat6::from_fn(|r, c| {
        if r < c {
            0.0
        } else if r >= m {
            if r == c {
                1.0
            } else {
                0.0
            }
        } else {
            entry(r, c)
        }
    });
    SmallCholesky::factor(&h, 6)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic uniform numbers in `[-1, 1)` (xorshift).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn jac(&mut self, m: usize, n: usize, scale: f64) -> Jac {
            let mut j = Jac::zeros();
            for r in 0..m {
                for c in 0..n {
                    j[(r, c)] = scale * self.next();
                }
            }
            j
        }
    }

    /// `U diag(sigma) Vᵀ` (`m × n`) with random orthogonal `U`, `V`.
    fn with_singular_values(rng: &mut Rng, m: usize, n: usize, sigma: &[f64]) -> Jac {
        let u = svd(&rng.jac(m, m, 1.0), m, m).u;
        let v = svd(&rng.jac(n, n, 1.0), n, n).v;
        let mut j = Jac::zeros();
        for r in 0..m {
            for c in 0..n {
                j[(r, c)] = (0..m).map(|k| u[(r, k)] * sigma[k] * v[(c, k)]).sum();
            }
        }
        j
    }

    /// Tracks `j` through `ticks` small random steps; every warm result must match the SVD.
    /// Returns the number of warm ticks.
    fn follow(rng: &mut Rng, mut j: Jac, m: usize, n: usize, step: f64, ticks: usize) -> usize {
        let mut t = SigmaMinTracker::default();
        let first = t.track(&j, m, n);
        assert!(matches!(first, SmallestSingular::Full(_)), "the first tick is the full SVD");
        assert_eq!(first.sigma(), svd(&j, m, n).sigma_min(), "the first tick is exact");
        let mut warm = 0;
        for _ in 0..ticks {
            j += rng.jac(m, n, step);
            let exact = svd(&j, m, n);
            let got = t.track(&j, m, n);
            let scale = exact.sigma[0];
            match got {
                SmallestSingular::Warm { sigma, u } => {
                    warm += 1;
                    let e = exact.sigma_min();
                    // The certified bound (see `SigmaMinTracker`), plus the SVD's own rounding.
                    let trace: f64 = (0..m).map(|k| exact.sigma[k] * exact.sigma[k]).sum();
                    let tol = 0.5 * CERTIFY_MARGIN.max(64.0 * f64::EPSILON * trace / (e * e)) * 1.01;
                    assert!((sigma - e).abs() <= tol * e + 1e-14 * scale, "σ_min {sigma} vs SVD {e}");
                    // u is a left singular vector of σ_min: ‖Jᵀu‖ = σ.
                    let jtu: f64 = (0..n).map(|c| (0..m).map(|r| j[(r, c)] * u[r]).sum::<f64>().powi(2)).sum::<f64>().sqrt();
                    assert!((jtu - sigma).abs() <= 1e-12 * scale);
                }
                SmallestSingular::Full(s) => assert_eq!(s, exact),
            }
        }
        warm
    }

    /// Every size `with_constant_bound!` binds to a literal (and the runtime ones beside them)
    /// gives, bit for bit, what the loops give with the bound hidden from the compiler: the
    /// factor, a solve, both substitutions. It fails if a branch binds the wrong size.
    #[test]
    fn constant_bound_sizes_are_the_runtime_bound_bit_for_bit() {
        use std::hint::black_box;
        fn check<const N: usize>(rng: &mut Rng) {
            let b = SMatrix::<f64, N, N>::from_fn(|_, _| rng.next());
            let m = b * b.transpose() + SMatrix::<f64, N, N>::identity() * 0.1;
            let rhs = SVector::<f64, N>::from_fn(|_, _| rng.next());
            let cols = SMatrix::<f64, N, 3>::from_fn(|_, _| rng.next());
            for k in 0..=N + 1 {
                let c = SmallCholesky::factor_shifted(&m, k, 0.25).unwrap();
                let r = SmallCholesky::factor_k(&m, black_box(k.min(N)), 0.25).unwrap();
                assert_eq!((c.l, c.inv_diag), (r.l, r.inv_diag), "factor, N = {N}, k = {k}");
                assert_eq!((c.k, r.k), (k.min(N), k.min(N)), "k kept, N = {N}, k = {k}");
                assert_eq!(c.solve(&rhs), c.solve_k(&rhs, black_box(c.k.min(N))), "solve, N = {N}, k = {k}");
                let rows: [[f64; 3]; N] = std::array::from_fn(|i| [cols[(i, 0)], cols[(i, 1)], cols[(i, 2)]]);
                assert_eq!(c.forward_rows(rows), c.forward_rows_k(rows, black_box(c.k.min(N))), "forward, N = {N}, k = {k}");
                assert_eq!(c.backward_columns(&cols, 3), c.backward_columns_k(&cols, black_box(c.k.min(N))), "backward, N = {N}, k = {k}");
            }
        }
        let mut rng = Rng(0x5eed_cafe);
        check::<6>(&mut rng);
        check::<7>(&mut rng);
        check::<8>(&mut rng);
        // The SVD's dispatch of the Jacobi sweeps (`jacobi`) for 6- and 7-column blocks, every row
        // count, cold and warm.
        for n in [6, 7] {
            for m in 1..=6 {
                let j = rng.jac(m, n, 1.0);
                let u0 = svd(&rng.jac(m, n, 1.0), m, n).u;
                for start in [None, Some(&u0)] {
                    let (mut u, mut b) = (Mat6::identity(), SMatrix::<f64, MAX_DOF, 6>::zeros());
                    let (mut ur, mut br) = (Mat6::identity(), SMatrix::<f64, MAX_DOF, 6>::zeros());
                    jacobi(&j, m, n, start, &mut u, &mut b);
                    if n == 6 {
                        jacobi_rotations::<6>(&j, black_box(m), n, start, &mut ur, &mut br);
                    } else {
                        jacobi_rotations::<7>(&j, black_box(m), n, start, &mut ur, &mut br);
                    }
                    assert_eq!((u, b), (ur, br), "Jacobi sweeps, m = {m}, n = {n}, warm = {}", start.is_some());
                }
            }
        }
    }

    #[test]
    fn warm_sigma_min_matches_the_svd_at_random_matrices() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for (m, n) in [(6, 6), (6, 7), (3, 6), (2, 2), (5, 8)] {
            let mut warm = 0;
            for _ in 0..20 {
                let j = rng.jac(m, n, 1.0);
                warm += follow(&mut rng, j, m, n, 1e-3, 20);
            }
            eprintln!("{m}×{n}: {warm} of 400 warm");
            assert!(warm >= 300, "{m}×{n}: only {warm} of 400 ticks warm");
        }
    }

    #[test]
    fn warm_sigma_min_near_singular_and_repeated() {
        let mut rng = Rng(12345);
        let cases: [[f64; 6]; 7] = [
            [1.0, 0.8, 0.5, 0.3, 0.1, 1e-2],
            [1.0, 0.8, 0.5, 0.3, 0.1, 1e-3],
            [1.0, 0.8, 0.5, 0.3, 0.1, 1e-5],
            [1.0, 0.8, 0.5, 0.3, 0.1, 1e-9],
            [1.0, 1.0, 0.5, 0.3, 0.3, 0.3],                // repeated smallest
            [1.0, 0.5, 0.5, 0.2, 0.2, 0.2 * (1.0 + 1e-9)], // nearly repeated
            [2.0, 1.0, 0.5, 0.1, 1e-3, 1e-3],              // repeated, near-singular
        ];
        for sig in &cases {
            let j = with_singular_values(&mut rng, 6, 6, sig);
            let warm = follow(&mut rng, j, 6, 6, 1e-5 * sig[5].max(1e-4), 30);
            eprintln!("{sig:?}: {warm} of 30 warm");
            // Clusters of (nearly) equal smallest values, and σ_min² < 10⁻⁸ tr G, may be left to the SVD.
            if sig[5] >= 1e-2 && sig[4] > 1.1 * sig[5] {
                assert!(warm >= 25, "{sig:?}: only {warm} of 30 ticks warm");
            }
        }
    }

    /// `track_isolated` along random walks (6 × 6): where it answers, `σ_min` and
    /// `u_min` are the SVD's to rounding and the SVD's next singular value is above the bound;
    /// where the two smallest are both below the bound it declines.
    #[test]
    fn isolated_pair_is_the_svd_one_and_declines_a_second_small_value() {
        let mut rng = Rng(4242);
        let mut answered = 0;
        for (n, sig, bound, expect) in [
            (6, [1.0, 0.8, 0.5, 0.3, 0.2, 1e-2], 0.1, true),
            (6, [2.0, 1.5, 0.9, 0.6, 0.4, 3e-2], 0.3, true),
            (6, [1.0, 0.8, 0.5, 0.3, 0.2, 1e-3], 0.19, true),
            (6, [1.0, 0.8, 0.5, 0.3, 0.05, 1e-2], 0.1, false),  // σ₅ below the bound
            (6, [1.0, 0.8, 0.5, 0.3, 0.011, 1e-2], 0.1, false), // a double singularity
        ] {
            let mut j = with_singular_values(&mut rng, 6, n, &sig);
            let mut t = SigmaMinTracker::default();
            t.full_svd(&j, 6, n);
            for tick in 0..30 {
                j += rng.jac(6, n, 1e-6);
                let exact = svd(&j, 6, n);
                match t.track_isolated(&j, 6, n, bound) {
                    Some((sigma, u)) => {
                        answered += 1;
                        assert!(expect, "{sig:?} tick {tick}: answered with σ₅ = {} below {bound}", exact.sigma[4]);
                        assert!(exact.sigma[4] > bound);
                        assert!((sigma - exact.sigma_min()).abs() <= 1e-12 * exact.sigma[0], "{sig:?}: {sigma} vs {}", exact.sigma_min());
                        let dot = u.dot(&exact.u.column(5).into_owned()).abs();
                        assert!(1.0 - dot < 1e-12, "{sig:?} tick {tick}: |u · u_svd| = {dot}");
                    }
                    None => assert!(!expect, "{sig:?} tick {tick}: declined"),
                }
            }
        }
        assert_eq!(answered, 90);
    }

    #[test]
    fn a_warm_start_in_the_wrong_direction_never_gives_a_wrong_sigma() {
        let mut rng = Rng(777);
        for gap in [1e-1, 1e-2, 1e-3, 1e-6] {
            for _ in 0..10 {
                let j = with_singular_values(&mut rng, 6, 6, &[1.0, 0.9, 0.7, 0.5, 0.3 * (1.0 + gap), 0.3]);
                let exact = svd(&j, 6, 6);
                // Start from the second-smallest left singular vector (as after a swap).
                let mut t = SigmaMinTracker { u: exact.u.column(4).into_owned(), sigma: exact.sigma[4], m: 6, n: 6, u_full: exact.u };
                let got = t.track(&j, 6, 6);
                let e = exact.sigma_min();
                assert!((got.sigma() - e).abs() <= 1e-9 * e, "gap {gap}: {} vs {e}", got.sigma());
            }
        }
    }

    #[test]
    fn non_finite_input_falls_back_and_forgets_the_warm_start() {
        let mut rng = Rng(99);
        let mut j = rng.jac(6, 6, 1.0);
        let mut t = SigmaMinTracker::default();
        t.track(&j, 6, 6);
        j[(2, 2)] = f64::NAN;
        assert!(matches!(t.track(&j, 6, 6), SmallestSingular::Full(_)));
        assert_eq!(t, SigmaMinTracker::default());
        j[(2, 2)] = f64::INFINITY;
        assert!(matches!(t.track(&j, 6, 6), SmallestSingular::Full(_)));
        // A change of size is a cold start; m > n has σ_min = 0 from the SVD.
        let j = rng.jac(6, 6, 1.0);
        t.track(&j, 6, 6);
        assert!(matches!(t.track(&j, 5, 6), SmallestSingular::Full(_)));
        assert_eq!(t.track(&j, 6, 4).sigma(), 0.0);
        t.reset();
        assert_eq!(t, SigmaMinTracker::default());
    }

    /// A warm start that is not orthonormal (zero, scaled, non-finite) gives the cold SVD bit for
    /// bit; one from an unrelated orthonormal `U` still converges to it (to rounding); random
    /// shapes up to 6 × 8 agree with the cold SVD from the last step's `U`.
    #[test]
    fn svd_from_falls_back_or_converges_whatever_the_start() {
        let mut rng = Rng(7);
        let j = rng.jac(6, 7, 1.0);
        let cold = svd(&j, 6, 7);
        let mut nan = Mat6::identity();
        nan[(1, 1)] = f64::NAN;
        for bad in [Mat6::zeros(), Mat6::identity() * 2.0, nan] {
            assert_eq!(svd_from(&j, 6, 7, &bad), cold);
        }
        let unrelated = svd(&rng.jac(6, 6, 1.0), 6, 6).u;
        let s = svd_from(&j, 6, 7, &unrelated);
        assert!((s.sigma - cold.sigma).amax() < 1e-13 * cold.sigma[0]);
        for (m, n) in [(3, 3), (3, 6), (5, 6), (6, 6), (6, 7), (6, 8)] {
            let mut j = rng.jac(m, n, 1.0);
            let mut u = svd(&j, m, n).u;
            for _ in 0..50 {
                j += rng.jac(m, n, 1e-3);
                let (warm, cold) = (svd_from(&j, m, n, &u), svd(&j, m, n));
                assert!((warm.sigma - cold.sigma).amax() <= 1e-13 * cold.sigma[0], "{m}×{n}");
                let v = warm.v.fixed_view::<MAX_DOF, 6>(0, 0);
                let back = warm.u * Mat6::from_diagonal(&warm.sigma) * v.transpose();
                assert!((back.fixed_view::<6, MAX_DOF>(0, 0) - j).amax() < 1e-13, "{m}×{n}: U Σ Vᵀ ≠ J");
                // Each column keeps the orientation of the start's (the sweeps only rotate a
                // little), where the singular values are apart.
                for c in 0..m {
                    let apart = (0..m).filter(|&o| o != c).all(|o| (cold.sigma[o] - cold.sigma[c]).abs() > 1e-2 * cold.sigma[0]);
                    if apart {
                        assert!(warm.u.column(c).dot(&u.column(c)) > 0.9, "{m}×{n}: u{} flipped", c + 1);
                    }
                }
                u = warm.u;
            }
        }
    }
}

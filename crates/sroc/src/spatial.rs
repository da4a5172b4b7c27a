//! Spatial algebra: fixed-size types, elementary rotations, twist transforms and the
//! orientation error of the paper's eq. 25.
//!
//! **Ordering convention (stated once, used everywhere in sroc):** every 6-vector is
//! `[linear (3); angular (3)]`: twists are `[v; ω]`, wrenches `[f; n]`, Jacobian rows
//! `[vx, vy, vz, ωx, ωy, ωz]`. Units are SI (m, rad, s, kg, N, N·m).

use nalgebra::{Isometry3, Matrix3, Matrix6, SMatrix, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

/// 3-vector (m, m/s, rad/s, …).
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix (rotations, inertia tensors).
pub type Mat3 = Matrix3<f64>;
/// 6-vector `[linear; angular]`.
pub type Vec6 = Vector6<f64>;
/// 6×6 matrix acting on `[linear; angular]` 6-vectors.
pub type Mat6 = Matrix6<f64>;
/// Rigid transform (rotation + translation), `T = [R p; 0 1]`.
pub type Iso3 = Isometry3<f64>;

/// Largest number of joints a [`crate::model::Model`] may have.
///
/// Joint-space quantities are stored in fixed-capacity, stack-allocated nalgebra types of this
/// size so that no algorithm allocates; entries at index `≥ n` are zero (and the padded part of
/// a joint-space inertia is the identity).
pub const MAX_DOF: usize = 8;
/// Joint-space vector (fixed capacity [`MAX_DOF`]; entries `≥ n` are zero).
pub type JVec = SVector<f64, MAX_DOF>;
/// Joint-space matrix (fixed capacity [`MAX_DOF`]×[`MAX_DOF`]).
pub type JMat = SMatrix<f64, MAX_DOF, MAX_DOF>;
/// Task Jacobian `6 × MAX_DOF` (columns `≥ n` are zero), rows `[v; ω]`.
pub type Jac = SMatrix<f64, 6, MAX_DOF>;

/// Rotation about x by `a` radians: `Rx(a)`.
///
/// ```
/// let r = sroc::spatial::rot_x(std::f64::consts::FRAC_PI_2);
/// assert!((r * sroc::spatial::Vec3::y() - sroc::spatial::Vec3::z()).norm() < 1e-15);
/// ```
pub fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` radians: `Ry(a)`.
///
/// ```
/// let r = sroc::spatial::rot_y(std::f64::consts::FRAC_PI_2);
/// assert!((r * sroc::spatial::Vec3::z() - sroc::spatial::Vec3::x()).norm() < 1e-15);
/// ```
pub fn rot_y(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` radians: `Rz(a)`.
///
/// ```
/// let r = sroc::spatial::rot_z(std::f64::consts::FRAC_PI_2);
/// assert!((r * sroc::spatial::Vec3::x() - sroc::spatial::Vec3::y()).norm() < 1e-15);
/// ```
pub fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `(sin x, cos x)`, inlined: fdlibm's (musl's) medium-size Cody–Waite reduction by π/2 and its
/// minimax kernels on `[−π/4, π/4]`, branch-free in the quadrant. Within 1 ulp of glibc;
/// arguments with `|x| ≥ 10⁶` (or non-finite) fall back to [`f64::sin_cos`]. The libm call
/// (`sincos`, ~19 ns here) was a third of the cost of FK, RNEA and CRBA on a 6-joint arm; this
/// takes a few ns and lets the compiler schedule it with the surrounding arithmetic.
///
/// The per-tick kernels (forward kinematics, the dynamics' joint transforms) use it; the
/// constant rotations [`rot_x`], [`rot_y`], [`rot_z`] a model is built from use
/// [`f64::sin_cos`].
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's published constants, bit-exact as written
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !x.is_finite() || x.abs() >= 1.0e6 {
        return x.sin_cos();
    }
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.57079632673412561417e+00; // first 33 bits of π/2
    const PIO2_1T: f64 = 6.07710050650619224932e-11; // π/2 − PIO2_1
    const PIO2_2: f64 = 6.07710050630396597660e-11; // next 33 bits
    const PIO2_2T: f64 = 2.02226624879595063154e-21; // π/2 − (PIO2_1 + PIO2_2)
    const PIO2_3: f64 = 2.02226624871116645580e-21; // next 33 bits
    const PIO2_3T: f64 = 8.47842766036889956997e-32; // π/2 − (PIO2_1 + PIO2_2 + PIO2_3)
    const TOINT: f64 = 1.5 / f64::EPSILON;
    // Round x·2/π to the nearest integer (exact for |x| < 2⁵¹).
    let k = (x * INV_PIO2 + TOINT) - TOINT;
    let n = k as i64;
    // k·PIO2_1 is exact (33 + 21 bits), so r carries no rounding error.
    let mut r = x - k * PIO2_1;
    let mut w = k * PIO2_1T;
    let mut y0 = r - w;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    if exponent(x) - exponent(y0) > 16 {
        // Heavy cancellation (x close to a multiple of π/2): second round, good to 118 bits.
        let t = r;
        w = k * PIO2_2;
        r = t - w;
        w = k * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if exponent(x) - exponent(y0) > 49 {
            // Even closer: third round, good to 151 bits (fdlibm's medium-size reduction).
            let t = r;
            w = k * PIO2_3;
            r = t - w;
            w = k * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    // Kernels on [−π/4, π/4] (musl's __sin, __cos), with the tail y1 of the reduced argument.
    let z = y0 * y0;
    let zz = z * z;
    let rs = 8.33333333332248946124e-03
        + z * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06)
        + z * zz * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
    let v = z * y0;
    let sin_r = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * -1.66666666666666324348e-01);
    let rc = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * 2.48015872894767294178e-05))
        + zz * zz * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11));
    let hz = 0.5 * z;
    let one_m_hz = 1.0 - hz;
    let cos_r = one_m_hz + (((1.0 - one_m_hz) - hz) + (z * rc - y0 * y1));
    // Quadrant n mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let (s, c) = if n & 1 == 0 { (sin_r, cos_r) } else { (cos_r, sin_r) };
    let s = f64::from_bits(s.to_bits() ^ (((n & 2) as u64) << 62));
    let c = f64::from_bits(c.to_bits() ^ ((((n + 1) & 2) as u64) << 62));
    (s, c)
}

/// `r · Rz(θ)` from `(sin θ, cos θ)`, exploiting the structure of `Rz`: only the first two
/// columns change, `[c r₀ + s r₁, c r₁ − s r₀, r₂]` (12 multiplications instead of 27).
#[inline(always)]
pub(crate) fn mul_rz(r: &Mat3, s: f64, c: f64) -> Mat3 {
    let (c0, c1) = (r.column(0), r.column(1));
    Mat3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, r.column(2).into_owned()])
}

/// Builds an isometry from a rotation matrix (assumed orthonormal) and a translation.
///
/// ```
/// use sroc::spatial::{iso, Mat3, Vec3};
/// let t = iso(&Mat3::identity(), &Vec3::new(1.0, 2.0, 3.0));
/// assert_eq!(t.translation.vector, Vec3::new(1.0, 2.0, 3.0));
/// ```
pub fn iso(r: &Mat3, p: &Vec3) -> Iso3 {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    Iso3::from_parts(Translation3::from(*p), UnitQuaternion::from_rotation_matrix(&rot))
}

/// Rotation matrix of an isometry.
pub fn rotation(t: &Iso3) -> Mat3 {
    t.rotation.to_rotation_matrix().into_inner()
}

/// Skew-symmetric cross-product matrix: `skew(a) b = a × b`.
///
/// ```
/// use sroc::spatial::{skew, Vec3};
/// let (a, b) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.5, 2.0));
/// assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
/// ```
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The 6×6 transform `diag(R, R)` that re-expresses a `[v; ω]` 6-vector given in frame B in
/// frame A, when `R = ᴬR_B` (paper eq. 8). Use `R = ᴮR_Aᵀ`, i.e. `diag(Rᵀ, Rᵀ)`, to go the other way.
///
/// ```
/// use sroc::spatial::{rot_z, twist_rotation, Vec6};
/// let t = twist_rotation(&rot_z(0.3));
/// assert!((t.transpose() * t - sroc::spatial::Mat6::identity()).norm() < 1e-15);
/// ```
pub fn twist_rotation(r: &Mat3) -> Mat6 {
    let mut t = Mat6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
    t
}

/// Orientation error of the paper's eq. 25:
/// `δΦ = ½ (n × n_d + o × o_d + a × a_d)`, where `n, o, a` are the columns of the actual
/// rotation `r` and `n_d, o_d, a_d` those of the desired `r_d`, both in the same frame.
///
/// For a rotation error of angle `θ` about a unit axis `k` (`r_d = Rot(k, θ) r`), `δΦ = k sin θ`:
/// the rotation vector for small errors, saturating past 90°.
///
/// ```
/// use sroc::spatial::{orientation_error, rot_x, Mat3};
/// let e = orientation_error(&Mat3::identity(), &rot_x(0.01));
/// assert!((e.x - 0.01f64.sin()).abs() < 1e-12 && e.y.abs() < 1e-15);
/// ```
pub fn orientation_error(r: &Mat3, r_d: &Mat3) -> Vec3 {
    let mut e = Vec3::zeros();
    for k in 0..3 {
        e += r.column(k).cross(&r_d.column(k));
    }
    0.5 * e
}

/// Angle of the rotation `M = rᵀ r_d` (rad, in `[0, π]`): the geodesic orientation distance,
/// `θ = atan2(‖vee(M − Mᵀ)‖ / 2, (tr M − 1) / 2)` (`sin θ` and `cos θ`). Unlike
/// `acos((tr M − 1) / 2)`, it keeps full relative precision for small angles: `acos` of a
/// cosine one rounding step below 1 is already 1.5·10⁻⁸ rad, so sub-microradian errors would be
/// quantised.
///
/// ```
/// use sroc::spatial::{rotation_angle, rot_x, rot_z, Mat3};
/// assert!((rotation_angle(&Mat3::identity(), &rot_z(2.5)) - 2.5).abs() < 1e-12);
/// assert!((rotation_angle(&rot_x(0.3), &(rot_x(0.3) * rot_z(3e-9))) / 3e-9 - 1.0).abs() < 1e-6);
/// assert_eq!(rotation_angle(&rot_x(0.3), &rot_x(0.3)), 0.0);
/// ```
pub fn rotation_angle(r: &Mat3, r_d: &Mat3) -> f64 {
    let m = r.transpose() * r_d;
    let sin = 0.5 * Vec3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]).norm();
    let cos = 0.5 * (m.trace() - 1.0);
    sin.atan2(cos)
}

/// Inertial parameters of a rigid body in some frame: mass `m` (kg), centre of mass `c` (m) and
/// the rotational inertia `I_c` about the centre of mass in the frame's axes (kg·m²).
///
/// The one implementation of the inertia algebra the model, the dynamics and the URDF import
/// share: re-expression in another frame ([`Inertia::transformed`]), the parallel-axis theorem
/// ([`point_mass_inertia`], [`Inertia::about_origin`], [`Inertia::combined`]) and the check of
/// the tensor ([`Inertia::check_tensor`]).
///
/// ```
/// use sroc::spatial::{Inertia, Mat3, Vec3};
/// // Two unit point masses at x = ±1 form a body with its centre of mass at the origin.
/// let a = Inertia { mass: 1.0, com: Vec3::new(-1.0, 0.0, 0.0), inertia: Mat3::zeros() };
/// let b = Inertia { com: Vec3::new(1.0, 0.0, 0.0), ..a };
/// let c = a.combined(&b);
/// assert_eq!((c.mass, c.com), (2.0, Vec3::zeros()));
/// assert_eq!(c.inertia, Mat3::from_diagonal(&Vec3::new(0.0, 2.0, 2.0)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Centre of mass `c` in the frame (m).
    pub com: Vec3,
    /// Rotational inertia `I_c` about the centre of mass, frame axes (kg·m²); a valid one is
    /// symmetric and positive semi-definite.
    pub inertia: Mat3,
}

impl Default for Inertia {
    /// The massless body: `m = 0`, `c = 0`, `I_c = 0`.
    fn default() -> Self {
        Inertia { mass: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros() }
    }
}

/// Inertia tensor of a point mass `m` at `d` about the origin (the parallel-axis term):
/// `m (|d|² E − d dᵀ)`, computed as `(|d|² E − d dᵀ) · m`.
///
/// ```
/// use sroc::spatial::{point_mass_inertia, Mat3, Vec3};
/// let i = point_mass_inertia(2.0, &Vec3::new(0.0, 0.0, 0.5));
/// assert_eq!(i, Mat3::from_diagonal(&Vec3::new(0.5, 0.5, 0.0)));
/// ```
#[inline(always)]
pub fn point_mass_inertia(m: f64, d: &Vec3) -> Mat3 {
    (Mat3::identity() * d.norm_squared() - d * d.transpose()) * m
}

/// Why an inertia tensor is rejected by [`Inertia::check_tensor`]; its `Display` says what was
/// expected (`a symmetric tensor`, `a positive semi-definite tensor, got principal moments …`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InertiaDefect {
    /// `|I − Iᵀ|` exceeds `10⁻¹² max|Iᵢⱼ|`.
    NotSymmetric,
    /// The smallest eigenvalue is below `−10⁻¹² max|Iᵢⱼ|`.
    NotPositiveSemiDefinite {
        /// The eigenvalues of the tensor (its principal moments), unordered.
        principal_moments: [f64; 3],
    },
}

impl std::fmt::Display for InertiaDefect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InertiaDefect::NotSymmetric => f.write_str("a symmetric tensor"),
            InertiaDefect::NotPositiveSemiDefinite { principal_moments: [a, b, c] } => {
                write!(f, "a positive semi-definite tensor, got principal moments {a:.3e}, {b:.3e}, {c:.3e}")
            }
        }
    }
}

impl Inertia {
    /// Inertia from the six tensor components `[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` (the order of
    /// roboticstoolbox and of Corke's tables).
    ///
    /// ```
    /// let i = sroc::spatial::Inertia::from_components(1.0, [0.0; 3], [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    /// assert_eq!(i.inertia[(0, 1)], 0.1);
    /// assert_eq!(i.inertia[(2, 0)], 0.3);
    /// ```
    pub fn from_components(mass: f64, com: [f64; 3], i: [f64; 6]) -> Self {
        let [xx, yy, zz, xy, yz, xz] = i;
        Inertia { mass, com: Vec3::from(com), inertia: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
    }

    /// The same body expressed in another frame, `t` mapping this frame into it (new ← old,
    /// rotation `R`): `c' = t · c`, `I_c' = R I_c Rᵀ`; the mass is unchanged.
    ///
    /// ```
    /// use sroc::spatial::{iso, rot_z, Inertia, Vec3};
    /// let b = Inertia::from_components(1.0, [1.0, 0.0, 0.0], [1.0, 2.0, 3.0, 0.0, 0.0, 0.0]);
    /// let t = iso(&rot_z(std::f64::consts::FRAC_PI_2), &Vec3::new(0.0, 0.0, 1.0));
    /// let m = b.transformed(&t);
    /// assert!((m.com - Vec3::new(0.0, 1.0, 1.0)).norm() < 1e-15);
    /// assert!((m.inertia[(0, 0)] - 2.0).abs() < 1e-15 && (m.inertia[(1, 1)] - 1.0).abs() < 1e-15);
    /// ```
    pub fn transformed(&self, t: &Iso3) -> Inertia {
        let r = rotation(t);
        Inertia {
            mass: self.mass,
            com: t * nalgebra::Point3::from(self.com) - nalgebra::Point3::origin(),
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// The rotational inertia about the frame's origin (parallel-axis theorem):
    /// `I_O = I_c + m (|c|² E − c cᵀ)`.
    #[inline(always)]
    pub fn about_origin(&self) -> Mat3 {
        self.inertia + point_mass_inertia(self.mass, &self.com)
    }

    /// The rigid union of two bodies given in the same frame: `m = m_a + m_b`,
    /// `c = (m_a c_a + m_b c_b) / m` (`c_a` if `m = 0`), and about the new centre of mass
    /// `I_c = I_a + m_a (|d_a|² E − d_a d_aᵀ) + I_b + m_b (|d_b|² E − d_b d_bᵀ)`, `d = c_x − c`.
    /// A massless body with zero tensor leaves the other unchanged.
    pub fn combined(&self, b: &Inertia) -> Inertia {
        if b.mass == 0.0 && b.inertia == Mat3::zeros() {
            return *self;
        }
        if self.mass == 0.0 && self.inertia == Mat3::zeros() {
            return *b;
        }
        let mass = self.mass + b.mass;
        let com = if mass > 0.0 { (self.mass * self.com + b.mass * b.com) / mass } else { self.com };
        let inertia =
            self.inertia + point_mass_inertia(self.mass, &(self.com - com)) + b.inertia + point_mass_inertia(b.mass, &(b.com - com));
        Inertia { mass, com, inertia }
    }

    /// The same body with the rounding asymmetry of its tensor removed: `I_c ← (I_c + I_cᵀ) / 2`.
    pub fn symmetrized(&self) -> Inertia {
        Inertia { inertia: (self.inertia + self.inertia.transpose()) * 0.5, ..*self }
    }

    /// Checks the tensor `I_c` (assumed finite): symmetric to `10⁻¹² s` and positive
    /// semi-definite, its smallest eigenvalue `≥ −10⁻¹² s`, with `s = max|Iᵢⱼ|`. (Mass and
    /// centre of mass are the caller's to check.)
    ///
    /// ```
    /// use sroc::spatial::{Inertia, InertiaDefect};
    /// assert!(Inertia::from_components(1.0, [0.0; 3], [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]).check_tensor().is_ok());
    /// let e = Inertia::from_components(1.0, [0.0; 3], [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]).check_tensor();
    /// assert!(matches!(e, Err(InertiaDefect::NotPositiveSemiDefinite { .. })));
    /// ```
    pub fn check_tensor(&self) -> Result<(), InertiaDefect> {
        let i = &self.inertia;
        let scale = i.abs().max().max(1e-300);
        if (i - i.transpose()).abs().max() > 1e-12 * scale {
            return Err(InertiaDefect::NotSymmetric);
        }
        let eig = i.symmetric_eigenvalues();
        if eig.min() < -1e-12 * scale {
            return Err(InertiaDefect::NotPositiveSemiDefinite { principal_moments: [eig[0], eig[1], eig[2]] });
        }
        Ok(())
    }
}

/// Splits a 6-vector into its linear and angular parts.
pub fn split(v: &Vec6) -> (Vec3, Vec3) {
    (v.fixed_rows::<3>(0).into_owned(), v.fixed_rows::<3>(3).into_owned())
}

/// Joins linear and angular parts into a `[linear; angular]` 6-vector.
pub fn join(lin: &Vec3, ang: &Vec3) -> Vec6 {
    Vec6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_error_is_rotation_vector_for_small_angles() {
        let axis = Vec3::new(0.3, -0.4, 0.5).normalize();
        let theta = 1e-4;
        let rd = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), theta);
        let e = orientation_error(&Mat3::identity(), rd.matrix());
        assert!((e - axis * theta.sin()).norm() < 1e-10);
        // Zero error at equality.
        let r = rot_z(0.7) * rot_x(-1.1);
        assert!(orientation_error(&r, &r).norm() < 1e-15);
    }

    #[test]
    fn fast_sin_cos_matches_std() {
        let check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Error in units in the last place of the libm result (≤ 1 against glibc; 2 allows
            // for a platform libm that is itself 1 ulp off).
            let ulp = |v: f64| f64::from_bits(v.abs().to_bits() + 1) - v.abs();
            let e = ((s - s0).abs() / ulp(s0)).max((c - c0).abs() / ulp(c0));
            assert!(e <= 2.0, "x = {x:e}: ({s:e}, {c:e}) vs ({s0:e}, {c0:e}): {e} ulp");
        };
        let mut u: u64 = 7;
        for i in 0..200_000 {
            u = u.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let f = (u >> 11) as f64 / (1u64 << 53) as f64;
            let scale = [1.0, 4.0, 10.0, 100.0, 1e4, 9.9e5][i % 6];
            check((2.0 * f - 1.0) * scale);
        }
        // Near multiples of π/2 (the cancellation path), tiny, signed zero and huge arguments.
        for k in -2000..=2000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            for d in [-1e-9, 0.0, 1e-9] {
                check(x + d);
            }
            check(f64::from_bits(x.to_bits() + 1));
        }
        // Large multiples of π/2, where the second and third reduction rounds are needed.
        for k in (1..640_000).step_by(997) {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            for b in [x.to_bits() - 1, x.to_bits(), x.to_bits() + 1] {
                check(f64::from_bits(b));
                check(-f64::from_bits(b));
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-20, 5e-324, 1e6, -3e7, 1e300] {
            check(x);
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn lumping_two_point_masses() {
        let a = Inertia { mass: 1.0, com: Vec3::new(-1.0, 0.0, 0.0), inertia: Mat3::zeros() };
        let b = Inertia { mass: 1.0, com: Vec3::new(1.0, 0.0, 0.0), inertia: Mat3::zeros() };
        let c = a.combined(&b);
        assert_eq!(c.mass, 2.0);
        assert_eq!(c.com, Vec3::zeros());
        assert!((c.inertia - Mat3::from_diagonal(&Vec3::new(0.0, 2.0, 2.0))).norm() < 1e-15);
        // A massless, tensor-free body changes nothing, on either side.
        assert_eq!(a.combined(&Inertia::default()), a);
        assert_eq!(Inertia::default().combined(&b), b);
    }
}

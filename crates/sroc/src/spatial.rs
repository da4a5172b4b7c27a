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

/// Angle of the rotation `rᵀ r_d` (rad, in `[0, π]`): the geodesic orientation distance.
///
/// ```
/// use sroc::spatial::{rotation_angle, rot_z, Mat3};
/// assert!((rotation_angle(&Mat3::identity(), &rot_z(2.5)) - 2.5).abs() < 1e-12);
/// ```
pub fn rotation_angle(r: &Mat3, r_d: &Mat3) -> f64 {
    let m = r.transpose() * r_d;
    (0.5 * (m.trace() - 1.0)).clamp(-1.0, 1.0).acos()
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
}

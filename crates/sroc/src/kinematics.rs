//! Forward kinematics, geometric Jacobians and the bias acceleration `J̇ q̇`.
//!
//! [`forward_kinematics`] computes a [`Kinematics`] (the world pose of every joint frame);
//! Jacobians and frame poses are read from it, so the order "FK first" is enforced by the
//! types. Nothing here allocates: a `Kinematics` is a fixed-size value.

use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{iso, rotation, Iso3, JVec, Jac, Mat3, Vec3, Vec6, MAX_DOF};

/// World poses of all joint frames at a configuration `q` (output of [`forward_kinematics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    n: usize,
    q: JVec,
    rot: [Mat3; MAX_DOF],
    pos: [Vec3; MAX_DOF],
}

/// In which frame a Jacobian's rows are expressed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expressed {
    /// The base (world) frame.
    Base,
    /// The frame of the point itself (body / "local" Jacobian: `diag(Rᵀ, Rᵀ) J_base`).
    Local,
    /// An arbitrary frame with rotation `ᴮR_F` (base ← F): `diag(Rᵀ, Rᵀ) J_base`.
    Rotated(Mat3),
}

/// A point rigidly attached to a frame of the model: the origin of `frame · offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Frame it moves with.
    pub frame: FrameId,
    /// Pose relative to that frame (its origin is the point; its rotation orients `Local`).
    pub offset: Iso3,
}

impl Point {
    /// The model's control point.
    pub fn control_point(model: &Model) -> Point {
        let cp = model.control_point();
        Point { frame: cp.frame, offset: cp.offset }
    }
    /// The origin of a frame.
    pub fn origin(frame: FrameId) -> Point {
        Point { frame, offset: Iso3::identity() }
    }
}

/// Forward kinematics: `⁰T_i = ⁰T_{i−1} X_i M_i(q_i)` for every joint frame.
///
/// Computed on the factored relative transforms of the dynamics kernels (the recursion of a
/// control tick, bit for bit): `⁰R_{i−1} X_i` as a signed permutation of columns for the
/// `Rx(0)`, `Rx(±π/2)` placements, `Rz(θ_i)` on two columns, the translation skipped where it
/// is zero (PUMA 560: ≈ 1.6 k instructions, against ≈ 1.9 k with general 3×3 products).
///
/// ```
/// use sroc::{kinematics::{forward_kinematics, Point}, model::robots};
/// let puma = robots::puma560();
/// let kin = forward_kinematics(&puma, &puma.pose("qz").unwrap());
/// let t = kin.pose(&puma, &Point::control_point(&puma));
/// // Wrist centre at q = 0 (docs/puma560.md §3.3): [0.4115, 0.1501, 0.4331].
/// assert!((t.translation.vector - sroc::spatial::Vec3::new(0.4115, 0.1501, 0.4331)).norm() < 1e-12);
/// ```
pub fn forward_kinematics(model: &Model, q: &JVec) -> Kinematics {
    let mut k = Kinematics::empty();
    crate::dynamics::tick_kinematics_into(model, q, &mut k);
    k
}

impl Kinematics {
    /// An empty value (no joints), to be filled in place.
    pub(crate) fn empty() -> Kinematics {
        Kinematics { n: 0, q: JVec::zeros(), rot: [Mat3::identity(); MAX_DOF], pos: [Vec3::zeros(); MAX_DOF] }
    }

    /// Sets the joint count and configuration and gives the world poses of the joint frames to
    /// fill (entries `≥ n` unused), so the dynamics' relative transforms (one pass of sines and
    /// cosines) serve both, in place.
    pub(crate) fn frames_mut(&mut self, n: usize, q: &JVec) -> (&mut [Mat3; MAX_DOF], &mut [Vec3; MAX_DOF]) {
        self.n = n;
        self.q = *q;
        (&mut self.rot, &mut self.pos)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }
    /// The configuration this was computed at.
    pub fn q(&self) -> &JVec {
        &self.q
    }
    /// World pose of joint frame `i` (0-based code index; its z axis is joint `i + 1`'s axis).
    pub fn joint_frame(&self, i: usize) -> (Mat3, Vec3) {
        (self.rot[i], self.pos[i])
    }
    /// World rotation and origin of a model frame.
    pub fn frame(&self, model: &Model, f: FrameId) -> (Mat3, Vec3) {
        match f {
            FrameId::Base => (rotation(model.base()), model.base().translation.vector),
            FrameId::Link(k) => {
                let i = k.clamp(1, self.n) - 1;
                let j = &model.joints()[i];
                if j.link_identity {
                    (self.rot[i], self.pos[i])
                } else {
                    (self.rot[i] * j.link_rot, self.pos[i] + self.rot[i] * j.joint_to_link.translation.vector)
                }
            }
            FrameId::Flange => {
                let (r, p) = self.frame(model, FrameId::Link(self.n));
                let t = model.tool();
                (r * rotation(t), p + r * t.translation.vector)
            }
        }
    }
    /// World pose of a point's frame (`frame · offset`).
    pub fn pose(&self, model: &Model, pt: &Point) -> Iso3 {
        let (r, p) = self.point_frame(model, pt);
        iso(&r, &p)
    }
    /// World rotation and position of a point's frame.
    pub fn point_frame(&self, model: &Model, pt: &Point) -> (Mat3, Vec3) {
        let (r, p) = self.frame(model, pt.frame);
        if pt.offset == Iso3::identity() {
            return (r, p);
        }
        (r * rotation(&pt.offset), p + r * pt.offset.translation.vector)
    }
    /// World position of a point (the origin of `frame · offset`), without forming any
    /// rotation matrix: the transforms' quaternions act on vectors directly.
    #[inline]
    fn point_position(&self, model: &Model, pt: &Point) -> Vec3 {
        let local = pt.offset.translation.vector;
        match pt.frame {
            FrameId::Base => model.base() * nalgebra::Point3::from(local) - nalgebra::Point3::origin(),
            FrameId::Link(k) => self.link_point(model, k.clamp(1, self.n) - 1, &local),
            FrameId::Flange => {
                let in_link = model.tool() * nalgebra::Point3::from(local) - nalgebra::Point3::origin();
                self.link_point(model, self.n - 1, &in_link)
            }
        }
    }
    /// World position of a point given in link frame `i + 1` (0-based joint index `i`).
    #[inline(always)]
    fn link_point(&self, model: &Model, i: usize, local: &Vec3) -> Vec3 {
        let post = &model.joints()[i].joint_to_link;
        self.pos[i] + self.rot[i] * (post * nalgebra::Point3::from(*local) - nalgebra::Point3::origin())
    }
    /// Index (0-based) of the last joint that moves frame `f`, or `None` for the base.
    fn last_joint(&self, f: FrameId) -> Option<usize> {
        match f {
            FrameId::Base => None,
            FrameId::Link(k) => Some(k.clamp(1, self.n) - 1),
            FrameId::Flange => Some(self.n - 1),
        }
    }
}

/// Geometric Jacobian of a point: `[v; ω] = J q̇`, rows `[v; ω]`, columns `≥ n` zero.
///
/// Column `i` is `[zᵢ × (p − oᵢ); zᵢ]` for a revolute joint and `[zᵢ; 0]` for a prismatic one
/// (`zᵢ`, `oᵢ`: axis and origin of joint frame `i`; joints past the point's link give zero
/// columns). `expressed` chooses the frame of the rows.
///
/// ```
/// use sroc::{kinematics::*, model::robots};
/// let puma = robots::puma560();
/// let kin = forward_kinematics(&puma, &puma.pose("qz").unwrap());
/// let j = jacobian(&puma, &kin, &Point::control_point(&puma), Expressed::Base);
/// assert!((j[(1, 0)] - 0.4115).abs() < 1e-12); // ∂y/∂q1 = x of the wrist centre
/// ```
#[inline]
pub fn jacobian(model: &Model, kin: &Kinematics, pt: &Point, expressed: Expressed) -> Jac {
    let mut j = Jac::zeros();
    let p = kin.point_position(model, pt);
    if let Some(last) = kin.last_joint(pt.frame) {
        for (i, jt) in model.joints().iter().enumerate().take(last + 1) {
            let z = kin.rot[i].column(2).into_owned();
            match jt.kind {
                JointKind::Revolute => {
                    let v = z.cross(&(p - kin.pos[i]));
                    j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
                    j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
                }
                JointKind::Prismatic => j.fixed_view_mut::<3, 1>(0, i).copy_from(&z),
            }
        }
    }
    rotate_rows(&mut j, &expressed, model, kin, pt);
    j
}

fn rotate_rows(j: &mut Jac, expressed: &Expressed, model: &Model, kin: &Kinematics, pt: &Point) {
    let rt = match expressed {
        Expressed::Base => return,
        Expressed::Local => kin.point_frame(model, pt).0.transpose(),
        Expressed::Rotated(r) => r.transpose(),
    };
    let top = rt * j.fixed_rows::<3>(0);
    let bot = rt * j.fixed_rows::<3>(3);
    j.fixed_rows_mut::<3>(0).copy_from(&top);
    j.fixed_rows_mut::<3>(3).copy_from(&bot);
}

/// Twist `[v; ω]` of a point in the base frame: `J q̇`.
pub fn point_velocity(model: &Model, kin: &Kinematics, qd: &JVec, pt: &Point) -> Vec6 {
    jacobian(model, kin, pt, Expressed::Base) * qd
}

/// Bias acceleration `J̇ q̇` of a point, in the base frame: the classical linear and the angular
/// acceleration of the point when `q̈ = 0`, so that `[a; α] = J q̈ + J̇ q̇`.
///
/// Computed by the forward recursion (world frame, `rᵢ = oᵢ − oᵢ₋₁`):
/// `aᵢ = aᵢ₋₁ + αᵢ₋₁ × rᵢ + ωᵢ₋₁ × (ωᵢ₋₁ × rᵢ)` (`+ 2 ωᵢ₋₁ × q̇ᵢ zᵢ` if prismatic),
/// `αᵢ = αᵢ₋₁ + ωᵢ₋₁ × q̇ᵢ zᵢ` and `ωᵢ = ωᵢ₋₁ + q̇ᵢ zᵢ` (revolute), then
/// `a_p = a_j + α_j × r + ω_j × (ω_j × r)` for the point at `r` from its link's origin.
///
/// ```
/// use sroc::{kinematics::*, model::robots};
/// let arm = robots::planar2();
/// let q = arm.joint_vector("q", &[0.0, 0.0]).unwrap();
/// let qd = arm.joint_vector("qd", &[1.0, 0.0]).unwrap();
/// let kin = forward_kinematics(&arm, &q);
/// let a = bias_acceleration(&arm, &kin, &qd, &Point::control_point(&arm));
/// // Uniform rotation at 1 rad/s: centripetal acceleration −ω² r = −0.9 m/s² along x.
/// assert!((a[0] + 0.9).abs() < 1e-12 && a[1].abs() < 1e-12);
/// ```
pub fn bias_acceleration(model: &Model, kin: &Kinematics, qd: &JVec, pt: &Point) -> Vec6 {
    let Some(last) = kin.last_joint(pt.frame) else { return Vec6::zeros() };
    let (mut w, mut al, mut a) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    let mut o_prev = model.base().translation.vector;
    for (i, jt) in model.joints().iter().enumerate().take(last + 1) {
        let z = kin.rot[i].column(2).into_owned();
        let r = kin.pos[i] - o_prev;
        a += al.cross(&r) + w.cross(&w.cross(&r));
        match jt.kind {
            JointKind::Revolute => {
                al += w.cross(&(z * qd[i]));
                w += z * qd[i];
            }
            JointKind::Prismatic => a += 2.0 * w.cross(&(z * qd[i])),
        }
        o_prev = kin.pos[i];
    }
    let r = kin.point_position(model, pt) - o_prev;
    a += al.cross(&r) + w.cross(&w.cross(&r));
    Vec6::new(a.x, a.y, a.z, al.x, al.y, al.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robots;

    fn q(m: &Model, v: &[f64]) -> JVec {
        m.joint_vector("q", v).unwrap()
    }

    #[test]
    fn jacobian_matches_finite_differences_of_fk() {
        for m in [robots::puma560(), robots::puma560_std(), robots::planar2()] {
            let n = m.dof();
            let qv: Vec<f64> = (0..n).map(|i| 0.3 + 0.7 * i as f64).collect();
            let q0 = q(&m, &qv);
            let pt = Point::control_point(&m);
            let kin = forward_kinematics(&m, &q0);
            let j = jacobian(&m, &kin, &pt, Expressed::Base);
            let h = 1e-6;
            for i in 0..n {
                let (mut qp, mut qm) = (q0, q0);
                qp[i] += h;
                qm[i] -= h;
                let tp = forward_kinematics(&m, &qp).pose(&m, &pt);
                let tm = forward_kinematics(&m, &qm).pose(&m, &pt);
                let dv = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let dr = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                let col = j.column(i);
                assert!((dv - col.fixed_rows::<3>(0)).norm() < 1e-8, "{} v col {i}", m.name());
                assert!((dr - col.fixed_rows::<3>(3)).norm() < 1e-8, "{} w col {i}", m.name());
            }
        }
    }

    #[test]
    fn bias_acceleration_matches_finite_differences() {
        for m in [robots::puma560(), robots::puma560_std(), robots::planar2()] {
            let n = m.dof();
            let q0 = q(&m, &(0..n).map(|i| -0.4 + 0.9 * i as f64).collect::<Vec<_>>());
            let qd = q(&m, &(0..n).map(|i| 0.5 - 0.3 * i as f64).collect::<Vec<_>>());
            let pt = Point::control_point(&m);
            let h = 1e-6;
            let jp = jacobian(&m, &forward_kinematics(&m, &(q0 + qd * h)), &pt, Expressed::Base);
            let jm = jacobian(&m, &forward_kinematics(&m, &(q0 - qd * h)), &pt, Expressed::Base);
            let fd = (jp - jm) / (2.0 * h) * qd;
            let b = bias_acceleration(&m, &forward_kinematics(&m, &q0), &qd, &pt);
            assert!((fd - b).norm() < 1e-7 * (1.0 + b.norm()), "{}: {fd} vs {b}", m.name());
        }
    }

    #[test]
    fn local_jacobian_is_rotated_base_jacobian() {
        let m = robots::puma560();
        let kin = forward_kinematics(&m, &q(&m, &[0.1, -0.5, 0.3, 1.0, 0.7, -0.2]));
        let pt = Point::control_point(&m);
        let jb = jacobian(&m, &kin, &pt, Expressed::Base);
        let jl = jacobian(&m, &kin, &pt, Expressed::Local);
        let (r, _) = kin.point_frame(&m, &pt);
        let back = crate::spatial::twist_rotation(&r) * jl;
        assert!((back - jb).norm() < 1e-14);
    }
}

//! Rigid-body dynamics: RNEA inverse dynamics, CRBA joint-space inertia, the bias terms
//! `b(q, q̇)` and `g(q)`, forward dynamics and energies.
//!
//! Equation of motion (the plant): `A(q) q̈ + b(q, q̇) + g(q) + τ_f(q̇) = τ`, with `A` including
//! the rotor armature `G² J_m` on its diagonal, `b` the Coriolis/centrifugal torques, `g` the
//! gravity torques and `τ_f = B q̇` the viscous friction ([`Model::friction_torque`]).
//! [`rnea`] returns `A q̈ + b + g` (no friction), exactly what Pinocchio's `rnea` and
//! roboticstoolbox's friction-free `rne` return.
//!
//! All functions are allocation-free and work on fixed-size stack values.

use crate::linalg::cholesky_solve;
use crate::model::{JointKind, Model};
use crate::spatial::{mul_rz, sin_cos, JMat, JVec, Mat3, Vec3, MAX_DOF};
use thiserror::Error;

/// Errors from dynamics computations on finite inputs.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum DynamicsError {
    /// The joint-space inertia is not positive definite (a massless chain with no armature).
    #[error("joint-space inertia is not positive definite")]
    SingularInertia,
    /// The result overflowed to a non-finite number.
    #[error("non-finite result (inputs too large)")]
    NonFinite,
}

/// Relative transforms `ⁱ⁻¹R_i`, `ⁱ⁻¹p_i` of every joint frame at `q` (entries `≥ n` unused).
struct Relative {
    r: [Mat3; MAX_DOF],
    p: [Vec3; MAX_DOF],
}

#[inline(always)]
fn relative(model: &Model, q: &JVec) -> Relative {
    let mut rel = Relative { r: [Mat3::identity(); MAX_DOF], p: [Vec3::zeros(); MAX_DOF] };
    for (i, j) in model.joints().iter().enumerate() {
        let s = q[i] + j.offset;
        match j.kind {
            JointKind::Revolute => {
                let (sn, cs) = sin_cos(s);
                rel.r[i] = mul_rz(&j.x_rot, sn, cs);
                rel.p[i] = j.x_pos;
            }
            JointKind::Prismatic => {
                rel.r[i] = j.x_rot;
                rel.p[i] = j.x_pos + j.x_rot.column(2) * s;
            }
        }
    }
    rel
}

fn rnea_impl(model: &Model, q: &JVec, qd: &JVec, qdd: &JVec, gravity: &Vec3) -> JVec {
    rnea_rel(model, &relative(model, q), qd, qdd, gravity)
}

#[inline(always)]
fn rnea_rel(model: &Model, rel: &Relative, qd: &JVec, qdd: &JVec, gravity: &Vec3) -> JVec {
    let n = model.dof();
    let joints = model.joints();
    let (rel_r, rel_p) = (&rel.r, &rel.p);
    let mut force = [Vec3::zeros(); MAX_DOF];
    let mut moment = [Vec3::zeros(); MAX_DOF];
    let z = Vec3::z();
    let (mut w, mut wd, mut vd) = (Vec3::zeros(), Vec3::zeros(), -gravity);
    for i in 0..n {
        let j = &joints[i];
        let r = &rel_r[i];
        let p = &rel_p[i];
        let vd_new = r.tr_mul(&(vd + wd.cross(p) + w.cross(&w.cross(p))));
        let w_in = r.tr_mul(&w);
        let wd_in = r.tr_mul(&wd);
        match j.kind {
            JointKind::Revolute => {
                // w_in × (q̇ z) = q̇ (w_in.y, −w_in.x, 0)
                w = Vec3::new(w_in.x, w_in.y, w_in.z + qd[i]);
                wd = Vec3::new(wd_in.x + w_in.y * qd[i], wd_in.y - w_in.x * qd[i], wd_in.z + qdd[i]);
                vd = vd_new;
            }
            JointKind::Prismatic => {
                w = w_in;
                wd = wd_in;
                vd = vd_new + 2.0 * w.cross(&(z * qd[i])) + z * qdd[i];
            }
        }
        let c = &j.inertia.com;
        let ac = vd + wd.cross(c) + w.cross(&w.cross(c));
        force[i] = ac * j.inertia.mass;
        let i_c = &j.inertia.inertia;
        moment[i] = i_c * wd + w.cross(&(i_c * w));
    }
    let mut tau = JVec::zeros();
    let (mut f, mut m) = (Vec3::zeros(), Vec3::zeros());
    for i in (0..n).rev() {
        let j = &joints[i];
        // f, m hold the wrench of link i+1 on link i, already expressed in frame i.
        let fi = force[i] + f;
        let mi = moment[i] + m + j.inertia.com.cross(&force[i]) + next_moment_arm(rel_p, i, n).cross(&f);
        tau[i] = match j.kind {
            JointKind::Revolute => mi.z,
            JointKind::Prismatic => fi.z,
        } + j.armature * qdd[i];
        let r = &rel_r[i];
        f = r * fi;
        m = r * mi;
    }
    tau
}

#[inline(always)]
fn next_moment_arm(rel_p: &[Vec3; MAX_DOF], i: usize, n: usize) -> Vec3 {
    if i + 1 < n {
        rel_p[i + 1]
    } else {
        Vec3::zeros()
    }
}

/// Recursive Newton–Euler inverse dynamics: `τ = A(q) q̈ + b(q, q̇) + g(q)` (armature included,
/// friction excluded).
///
/// Forward pass (joint frame `i`, `R = ⁱ⁻¹R_i`, revolute joint about `z`):
/// `ωᵢ = Rᵀωᵢ₋₁ + q̇ᵢ z`, `ω̇ᵢ = Rᵀω̇ᵢ₋₁ + Rᵀωᵢ₋₁ × q̇ᵢ z + q̈ᵢ z`,
/// `v̇ᵢ = Rᵀ(v̇ᵢ₋₁ + ω̇ᵢ₋₁ × pᵢ + ωᵢ₋₁ × (ωᵢ₋₁ × pᵢ))`, with `v̇₀ = −g`;
/// `Fᵢ = m(v̇ᵢ + ω̇ᵢ × c + ωᵢ × (ωᵢ × c))`, `Nᵢ = I_c ω̇ᵢ + ωᵢ × I_c ωᵢ`.
/// Backward pass: `fᵢ = Fᵢ + R fᵢ₊₁`, `nᵢ = Nᵢ + R nᵢ₊₁ + c × Fᵢ + pᵢ₊₁ × R fᵢ₊₁`,
/// `τᵢ = nᵢ·z + G²J_m q̈ᵢ` (or `fᵢ·z` for a prismatic joint).
///
/// ```
/// use sroc::{dynamics::rnea, model::robots};
/// let puma = robots::puma560();
/// let z = sroc::JVec::zeros();
/// let g = rnea(&puma, &puma.pose("qz").unwrap(), &z, &z);
/// // AKB gravity load at q = 0 (docs/puma560.md §3.3): [0, −36.9858, 0.2489, 0, 0, 0].
/// assert!((g[1] + 36.9858).abs() < 1e-4 && (g[2] - 0.2489).abs() < 1e-4);
/// ```
pub fn rnea(model: &Model, q: &JVec, qd: &JVec, qdd: &JVec) -> JVec {
    rnea_impl(model, q, qd, qdd, &model.gravity())
}

/// Gravity torques `g(q)`: the torques that hold the arm still, `rnea(q, 0, 0)`.
pub fn gravity_torque(model: &Model, q: &JVec) -> JVec {
    let z = JVec::zeros();
    rnea_impl(model, q, &z, &z, &model.gravity())
}

/// Coriolis and centrifugal torques `b(q, q̇) = C(q, q̇) q̇`: `rnea(q, q̇, 0)` with gravity off.
pub fn coriolis_torque(model: &Model, q: &JVec, qd: &JVec) -> JVec {
    rnea_impl(model, q, qd, &JVec::zeros(), &Vec3::zeros())
}

/// Nonlinear effects `b(q, q̇) + g(q)` in one pass: `rnea(q, q̇, 0)`.
pub fn nonlinear_effects(model: &Model, q: &JVec, qd: &JVec) -> JVec {
    rnea_impl(model, q, qd, &JVec::zeros(), &model.gravity())
}

/// Forward kinematics, `A(q)` and `b(q, q̇) + g(q)` from one computation of the relative joint
/// transforms: everything a control tick needs from the model at a state.
///
/// ```
/// use sroc::{dynamics::*, kinematics::forward_kinematics, model::robots};
/// let p = robots::puma560();
/// let q = p.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
/// let qd = p.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
/// let (kin, a, nle) = kinematics_and_dynamics(&p, &q, &qd);
/// let fk = forward_kinematics(&p, &q);
/// for i in 0..6 {
///     let ((r1, p1), (r2, p2)) = (kin.joint_frame(i), fk.joint_frame(i));
///     assert!((r1 - r2).norm() < 1e-14 && (p1 - p2).norm() < 1e-14);
/// }
/// assert!((a - crba(&p, &q)).norm() < 1e-14 && (nle - nonlinear_effects(&p, &q, &qd)).norm() < 1e-12);
/// ```
pub fn kinematics_and_dynamics(model: &Model, q: &JVec, qd: &JVec) -> (crate::kinematics::Kinematics, JMat, JVec) {
    let mut kin = crate::kinematics::Kinematics::empty();
    let (mut a, mut nle) = (JMat::zeros(), JVec::zeros());
    kinematics_and_dynamics_into(model, q, qd, &mut kin, &mut a, &mut nle);
    (kin, a, nle)
}

/// [`kinematics_and_dynamics`] writing into existing values (no moves of large results).
#[inline]
pub(crate) fn kinematics_and_dynamics_into(
    model: &Model,
    q: &JVec,
    qd: &JVec,
    kin: &mut crate::kinematics::Kinematics,
    a: &mut JMat,
    nle: &mut JVec,
) {
    let rel = relative(model, q);
    kin.fill_from_relative(model.dof(), q, &rel.r, &rel.p);
    *a = crba_rel(model, &rel);
    *nle = rnea_rel(model, &rel, qd, &JVec::zeros(), &model.gravity());
}

/// `A(q)` and `b(q, q̇) + g(q)` together ([`crba`] and [`nonlinear_effects`] sharing one
/// computation of the relative joint transforms), as one control tick needs them.
///
/// ```
/// use sroc::{dynamics::*, model::robots};
/// let p = robots::puma560();
/// let q = p.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
/// let qd = p.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
/// let (a, nle) = mass_matrix_and_nonlinear_effects(&p, &q, &qd);
/// assert!((a - crba(&p, &q)).norm() < 1e-14 && (nle - nonlinear_effects(&p, &q, &qd)).norm() < 1e-12);
/// ```
pub fn mass_matrix_and_nonlinear_effects(model: &Model, q: &JVec, qd: &JVec) -> (JMat, JVec) {
    let rel = relative(model, q);
    (crba_rel(model, &rel), rnea_rel(model, &rel, qd, &JVec::zeros(), &model.gravity()))
}

/// Composite-rigid-body algorithm: the joint-space inertia `A(q)` (kinetic-energy matrix),
/// armature `G² J_m` included on the diagonal. Entries past `n` form an identity block, so the
/// padded matrix stays positive definite.
///
/// Composite inertias are accumulated tip to base as `(m, h = m c, I_O)` about each joint
/// frame's origin; moving one to its parent frame (`R`, origin at `p`) uses
/// `h' = R h + m p`, `I' = R I Rᵀ + 2(h_R·p) E − h_R pᵀ − p h_Rᵀ + m(|p|² E − p pᵀ)`.
/// Then `A_ii = Sᵢᵀ Iᶜᵢ Sᵢ`, and the wrench `Iᶜᵢ Sᵢ` carried down the chain gives `A_ji`.
///
/// ```
/// use sroc::{dynamics::crba, model::robots};
/// let puma = robots::puma560();
/// let a = crba(&puma, &puma.pose("qz").unwrap());
/// // AKB inertia at q = 0 (docs/puma560.md §3.3): diagonal [4.2740, 6.7967, 1.1787, 0.2040, 0.1817, 0.2059].
/// assert!((a[(0, 0)] - 4.2740).abs() < 1e-4 && (a[(1, 1)] - 6.7967).abs() < 1e-4);
/// assert_eq!(a[(7, 7)], 1.0);
/// ```
pub fn crba(model: &Model, q: &JVec) -> JMat {
    crba_rel(model, &relative(model, q))
}

/// Symmetric 3×3 tensor stored as its six distinct entries `[xx, yy, zz, xy, xz, yz]`.
type Sym3 = [f64; 6];

/// `R S Rᵀ` for a symmetric `S` (the six distinct entries only): `tᵦ = S rᵦ`, `E_ab = r_a · tᵦ`
/// with `r_a` the rows of `R` (45 + 30 flops).
#[inline(always)]
fn rotate_sym(r: &Mat3, s: &Sym3) -> Sym3 {
    let [xx, yy, zz, xy, xz, yz] = *s;
    let row = |a: usize| [r[(a, 0)], r[(a, 1)], r[(a, 2)]];
    let (r0, r1, r2) = (row(0), row(1), row(2));
    let sv = |v: &[f64; 3]| [xx * v[0] + xy * v[1] + xz * v[2], xy * v[0] + yy * v[1] + yz * v[2], xz * v[0] + yz * v[1] + zz * v[2]];
    let (t0, t1, t2) = (sv(&r0), sv(&r1), sv(&r2));
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    [dot(&r0, &t0), dot(&r1, &t1), dot(&r2, &t2), dot(&r0, &t1), dot(&r0, &t2), dot(&r1, &t2)]
}

/// `R v` on plain arrays (15 flops).
#[inline(always)]
fn rot3(r: &Mat3, v: &[f64; 3]) -> [f64; 3] {
    [
        r[(0, 0)] * v[0] + r[(0, 1)] * v[1] + r[(0, 2)] * v[2],
        r[(1, 0)] * v[0] + r[(1, 1)] * v[1] + r[(1, 2)] * v[2],
        r[(2, 0)] * v[0] + r[(2, 1)] * v[1] + r[(2, 2)] * v[2],
    ]
}

/// Inertia of each body about its joint frame's origin: mass `m`, first moment `h = m c` and
/// `I_O = I_c + m(|c|² E − c cᵀ)` (six entries).
#[inline(always)]
fn body_inertias(model: &Model, mass: &mut [f64; MAX_DOF], h: &mut [[f64; 3]; MAX_DOF], io: &mut [Sym3; MAX_DOF]) {
    for (i, j) in model.joints().iter().enumerate() {
        let b = &j.inertia;
        let (m, c, ic) = (b.mass, &b.com, &b.inertia);
        let (cx, cy, cz) = (c.x, c.y, c.z);
        mass[i] = m;
        h[i] = [cx * m, cy * m, cz * m];
        let (xx, yy, zz) = (cx * cx, cy * cy, cz * cz);
        io[i] = [
            ic[(0, 0)] + (yy + zz) * m,
            ic[(1, 1)] + (xx + zz) * m,
            ic[(2, 2)] + (xx + yy) * m,
            ic[(0, 1)] - cx * cy * m,
            ic[(0, 2)] - cx * cz * m,
            ic[(1, 2)] - cy * cz * m,
        ];
    }
}

#[inline(always)]
fn crba_rel(model: &Model, rel: &Relative) -> JMat {
    let mut a = JMat::identity();
    crba_rel_into(model, rel, &mut a);
    a
}

/// The CRBA on relative transforms, writing the leading `n×n` block of `a` (the rest is left
/// as it is; callers start from the identity).
#[inline(always)]
fn crba_rel_into(model: &Model, rel: &Relative, a: &mut JMat) {
    let n = model.dof();
    let joints = model.joints();
    let (rel_r, rel_p) = (&rel.r, &rel.p);
    let mut mass = [0.0; MAX_DOF];
    let mut h = [[0.0; 3]; MAX_DOF];
    let mut io = [[0.0; 6]; MAX_DOF];
    body_inertias(model, &mut mass, &mut h, &mut io);
    // Composite inertias, tip to base, each in its own joint frame.
    for i in (1..n).rev() {
        let r = &rel_r[i];
        let p = [rel_p[i].x, rel_p[i].y, rel_p[i].z];
        let m = mass[i];
        let hr = rot3(r, &h[i]);
        let ir = rotate_sym(r, &io[i]);
        // I' = R I Rᵀ − (u pᵀ + p uᵀ) + d E with u = R h + m p / 2, d = 2 (R h)·p + m |p|².
        let u = [hr[0] + 0.5 * m * p[0], hr[1] + 0.5 * m * p[1], hr[2] + 0.5 * m * p[2]];
        let d = 2.0 * (hr[0] * p[0] + hr[1] * p[1] + hr[2] * p[2]) + m * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        let s = |a: usize, b: usize| u[a] * p[b] + p[a] * u[b];
        let par = &mut io[i - 1];
        par[0] += ir[0] + (d - s(0, 0));
        par[1] += ir[1] + (d - s(1, 1));
        par[2] += ir[2] + (d - s(2, 2));
        par[3] += ir[3] - s(0, 1);
        par[4] += ir[4] - s(0, 2);
        par[5] += ir[5] - s(1, 2);
        mass[i - 1] += m;
        let hp = &mut h[i - 1];
        hp[0] += hr[0] + p[0] * m;
        hp[1] += hr[1] + p[1] * m;
        hp[2] += hr[2] + p[2] * m;
    }
    // Column i: the wrench Iᶜᵢ Sᵢ in frame i, carried down the chain; A_ki = S_kᵀ (wrench in k).
    for i in 0..n {
        let hi = &h[i];
        let (mut f, mut mo) = match joints[i].kind {
            // Iᶜ z = (z × h, I_O z), z × h = (−h.y, h.x, 0)
            JointKind::Revolute => ([-hi[1], hi[0], 0.0], [io[i][4], io[i][5], io[i][2]]),
            JointKind::Prismatic => ([0.0, 0.0, mass[i]], [hi[1], -hi[0], 0.0]),
        };
        a[(i, i)] = project3(joints[i].kind, &f, &mo) + joints[i].armature;
        for k in (0..i).rev() {
            let r = &rel_r[k + 1];
            let p = &rel_p[k + 1];
            let v = if k == 0 {
                // Only the component the base joint projects on.
                match joints[0].kind {
                    JointKind::Revolute => {
                        let fx = r[(0, 0)] * f[0] + r[(0, 1)] * f[1] + r[(0, 2)] * f[2];
                        let fy = r[(1, 0)] * f[0] + r[(1, 1)] * f[1] + r[(1, 2)] * f[2];
                        r[(2, 0)] * mo[0] + r[(2, 1)] * mo[1] + r[(2, 2)] * mo[2] + (p.x * fy - p.y * fx)
                    }
                    JointKind::Prismatic => r[(2, 0)] * f[0] + r[(2, 1)] * f[1] + r[(2, 2)] * f[2],
                }
            } else {
                f = rot3(r, &f);
                let rm = rot3(r, &mo);
                mo = [rm[0] + (p.y * f[2] - p.z * f[1]), rm[1] + (p.z * f[0] - p.x * f[2]), rm[2] + (p.x * f[1] - p.y * f[0])];
                project3(joints[k].kind, &f, &mo)
            };
            a[(k, i)] = v;
            a[(i, k)] = v;
        }
    }
}

#[inline(always)]
fn project3(kind: JointKind, f: &[f64; 3], m: &[f64; 3]) -> f64 {
    match kind {
        JointKind::Revolute => m[2],
        JointKind::Prismatic => f[2],
    }
}

/// Forward dynamics: `q̈ = A⁻¹ (τ − b − g − τ_f)` (viscous friction `τ_f = B q̇` included),
/// by CRBA and a Cholesky solve ([`crate::linalg::cholesky_solve`]).
///
/// ```
/// use sroc::{dynamics::{forward_dynamics, rnea}, model::robots};
/// let puma = robots::puma560();
/// let q = puma.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
/// let qd = puma.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
/// let qdd = puma.joint_vector("qdd", &[1.0, 2.0, -1.0, 0.5, 0.0, 3.0]).unwrap();
/// let tau = rnea(&puma, &q, &qd, &qdd);
/// let back = forward_dynamics(&puma, &q, &qd, &tau).unwrap();
/// assert!((back - qdd).norm() < 1e-9);
/// ```
pub fn forward_dynamics(model: &Model, q: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
    // One set of relative transforms (one sin/cos per joint) serves both passes.
    let rel = relative(model, q);
    let rhs = tau - rnea_rel(model, &rel, qd, &JVec::zeros(), &model.gravity()) - model.friction_torque(qd);
    let qdd = cholesky_solve(crba_rel(model, &rel), model.dof(), rhs).ok_or(DynamicsError::SingularInertia)?;
    if qdd.iter().all(|x| x.is_finite()) {
        Ok(qdd)
    } else {
        Err(DynamicsError::NonFinite)
    }
}

/// Kinetic energy `T = ½ q̇ᵀ A(q) q̇` (J), armature included.
pub fn kinetic_energy(model: &Model, q: &JVec, qd: &JVec) -> f64 {
    0.5 * qd.dot(&(crba(model, q) * qd))
}

/// Potential energy `U = −Σᵢ mᵢ gᵀ cᵢ` (J), `cᵢ` the world position of link `i`'s centre of mass
/// (zero at the base origin; the convention of Pinocchio's `computePotentialEnergy`).
pub fn potential_energy(model: &Model, q: &JVec) -> f64 {
    let kin = crate::kinematics::forward_kinematics(model, q);
    let g = model.gravity();
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let (r, p) = kin.joint_frame(i);
            -j.inertia.mass * g.dot(&(p + r * j.inertia.com))
        })
        .sum()
}

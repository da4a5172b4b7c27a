//! Rigid-body dynamics: RNEA inverse dynamics, CRBA joint-space inertia, the bias terms
//! `b(q, q̇)` and `g(q)`, forward dynamics (CRBA + Cholesky: [`forward_dynamics`],
//! [`ForwardDynamics`]; the articulated-body algorithm: [`aba`]) and energies.
//!
//! The kernels work in the local joint frames on the factored relative transforms
//! `ⁱ⁻¹R_i = X_i Rz(θ_i)` (see [`crba`]); loops run to the model's `n`, not to [`MAX_DOF`].
//! The configuration-independent quantities — the kind of each placement `X_i` (a signed
//! permutation or general) and translation, each body's inertia about its joint origin — are
//! model constants, computed once by the model builder, not per call.
//! The CRBA's columns and the RNEA's backward pass move wrenches down the chain by the same map,
//! so they run as one tip-to-base pass (`backward_pass`) that carries them all together, two
//! wrenches per packed (SSE2) operation.
//! At 6 and 7 joints CRBA + Cholesky takes fewer instructions than the ABA here (callgrind,
//! PUMA 560: ≈ 5.3 k vs 6.3 k per forward-dynamics evaluation; Panda: ≈ 6.3 k vs 7.5 k; the ABA's
//! figures from before that shared pass, which it does not use), so the plant integrates it.
//!
//! Equation of motion (the plant): `A(q) q̈ + b(q, q̇) + g(q) + τ_f(q̇) = τ`, with `A` including
//! the rotor armature `G² J_m` on its diagonal, `b` the Coriolis/centrifugal torques, `g` the
//! gravity torques and `τ_f = B q̇` the viscous friction ([`Model::friction_torque`]).
//! [`rnea`] returns `A q̈ + b + g` (no friction), exactly what Pinocchio's `rnea` and
//! roboticstoolbox's friction-free `rne` return.
//!
//! All functions are allocation-free and work on fixed-size stack values.

use crate::linalg::cholesky_solve_in_place;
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

/// How the constant rotation `X_i` of a joint placement acts: the common cases of (modified) DH
/// tables and URDF arms, `Rx(0)` and `Rx(±π/2)`, are signed permutations and cost no flops.
/// A model constant, classified once by the model builder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum XKind {
    Identity,
    /// `Rx(+π/2)`: `(x, y, z) ↦ (x, −z, y)`.
    RxPos,
    /// `Rx(−π/2)`: `(x, y, z) ↦ (x, z, −y)`.
    RxNeg,
    General,
}

impl XKind {
    /// Classifies `x` (entries within `10⁻¹⁵` of 0 or ±1 count as exact: the rounding of
    /// `cos(π/2)`, far below the kernels' own rounding).
    fn of(x: &Mat3) -> XKind {
        const TOL: f64 = 1e-15;
        let col_row0 = (x[(0, 0)] - 1.0).abs() + x[(0, 1)].abs() + x[(0, 2)].abs() + x[(1, 0)].abs() + x[(2, 0)].abs();
        if !(col_row0 <= TOL) {
            return XKind::General;
        }
        let (a, b, c, d) = (x[(1, 1)], x[(1, 2)], x[(2, 1)], x[(2, 2)]);
        if a.abs() + d.abs() <= TOL {
            if (b + 1.0).abs() + (c - 1.0).abs() <= TOL {
                return XKind::RxPos;
            }
            if (b - 1.0).abs() + (c + 1.0).abs() <= TOL {
                return XKind::RxNeg;
            }
        } else if (a - 1.0).abs() + (d - 1.0).abs() + b.abs() + c.abs() <= TOL {
            return XKind::Identity;
        }
        XKind::General
    }

    /// `x` with the entries of a signed permutation snapped to exact 0 and ±1 (the placement the
    /// model stores, so that every kernel, permutation shortcut or general product, sees the same
    /// matrix); `x` itself if general.
    pub(crate) fn snapped(x: &Mat3) -> Mat3 {
        let (p, m) = (1.0, -1.0);
        match XKind::of(x) {
            XKind::Identity => Mat3::identity(),
            XKind::RxPos => Mat3::new(p, 0.0, 0.0, 0.0, 0.0, m, 0.0, p, 0.0),
            XKind::RxNeg => Mat3::new(p, 0.0, 0.0, 0.0, 0.0, p, 0.0, m, 0.0),
            XKind::General => *x,
        }
    }
}

/// One joint's relative transform `ⁱ⁻¹R_i = X_i Rz(θ_i)`, `ⁱ⁻¹p_i`, kept factored: `(sin θ, cos θ)`
/// (`(0, 1)` for a prismatic joint), the kind of `X_i` and the translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Link {
    x: XKind,
    s: f64,
    c: f64,
    p: [f64; 3],
    /// `p = 0` (a wrist): every moment-arm term vanishes.
    p_zero: bool,
}

impl Link {
    /// The configuration-independent part of a joint's relative transform (`θ = 0`; for a
    /// prismatic joint the translation at `q + offset = 0`), computed once per model by the
    /// builder ([`crate::model::Joint`]'s `link`).
    pub(crate) fn constant(x_rot: &Mat3, x_pos: &Vec3) -> Link {
        let p = [x_pos.x, x_pos.y, x_pos.z];
        Link { x: XKind::of(x_rot), s: 0.0, c: 1.0, p, p_zero: (p[0] == 0.0) & (p[1] == 0.0) & (p[2] == 0.0) }
    }
}

/// Relative transforms of every joint frame at `q` (entries `≥ n` unused).
#[derive(Debug, Clone)]
struct Relative {
    l: [Link; MAX_DOF],
}

/// Padding entries (never read); all bits zero, so an array of them is cleared, not copied.
const LINK0: Link = Link { x: XKind::Identity, s: 0.0, c: 0.0, p: [0.0; 3], p_zero: false };

/// Fills `rel` with the relative transforms at `q`: each joint's constant part (the model's) completed by
/// `(sin θ, cos θ)` of a revolute joint or the translation of a prismatic one.
#[inline(always)]
fn relative(model: &Model, q: &JVec, rel: &mut Relative) {
    relative_n(model, MAX_DOF, q, rel);
}

/// [`relative`] for the first `n` joints (`n` a constant where the caller knows it).
#[inline(always)]
fn relative_n(model: &Model, n: usize, q: &JVec, rel: &mut Relative) {
    links_into(model, n, rel, |i, j| sin_cos(q[i] + j.offset), |i| q[i]);
}

/// The one loop that writes relative transforms (in place: the forward kinematics of a tick
/// compiles to tighter code than with a `Link` built and moved): for each of the first `n`
/// joints its constant part, completed by `(sin θ, cos θ) = angle(i, joint)` of a revolute joint
/// or the translation at coordinate `coordinate(i)` of a prismatic one.
#[inline(always)]
fn links_into(
    model: &Model,
    n: usize,
    rel: &mut Relative,
    angle: impl Fn(usize, &crate::model::Joint) -> (f64, f64),
    coordinate: impl Fn(usize) -> f64,
) {
    for (i, (l, j)) in rel.l.iter_mut().zip(model.joints()).enumerate().take(n) {
        *l = j.link;
        match j.kind {
            JointKind::Revolute => (l.s, l.c) = angle(i, j),
            JointKind::Prismatic => prismatic_link(l, j, coordinate(i)),
        }
    }
}

type V3 = [f64; 3];

#[inline(always)]
fn cross(a: &V3, b: &V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn add3(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `M v` for a general 3×3 `M` (15 flops).
#[inline(always)]
fn rot3(r: &Mat3, v: &V3) -> V3 {
    [
        r[(0, 0)] * v[0] + r[(0, 1)] * v[1] + r[(0, 2)] * v[2],
        r[(1, 0)] * v[0] + r[(1, 1)] * v[1] + r[(1, 2)] * v[2],
        r[(2, 0)] * v[0] + r[(2, 1)] * v[1] + r[(2, 2)] * v[2],
    ]
}

/// `Mᵀ v` for a general 3×3 `M`.
#[inline(always)]
fn rot3_t(r: &Mat3, v: &V3) -> V3 {
    [
        r[(0, 0)] * v[0] + r[(1, 0)] * v[1] + r[(2, 0)] * v[2],
        r[(0, 1)] * v[0] + r[(1, 1)] * v[1] + r[(2, 1)] * v[2],
        r[(0, 2)] * v[0] + r[(1, 2)] * v[1] + r[(2, 2)] * v[2],
    ]
}

/// A scalar, or a pair of them operated on lane by lane ([`P2`]): what [`Link::rot`] and
/// [`Link::wrench_to_parent`] act on.
trait Lane:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Neg<Output = Self> + std::ops::Mul<f64, Output = Self>
{
}

impl Lane for f64 {}

/// Two lanes of one quantity (two wrenches carried down the chain together, one packed SSE2
/// operation per flop).
#[derive(Debug, Clone, Copy, PartialEq)]
struct P2([f64; 2]);

impl std::ops::Add for P2 {
    type Output = P2;
    #[inline(always)]
    fn add(self, o: P2) -> P2 {
        P2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}

impl std::ops::Sub for P2 {
    type Output = P2;
    #[inline(always)]
    fn sub(self, o: P2) -> P2 {
        P2([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}

impl std::ops::Neg for P2 {
    type Output = P2;
    #[inline(always)]
    fn neg(self) -> P2 {
        P2([-self.0[0], -self.0[1]])
    }
}

impl std::ops::Mul<f64> for P2 {
    type Output = P2;
    #[inline(always)]
    fn mul(self, s: f64) -> P2 {
        P2([self.0[0] * s, self.0[1] * s])
    }
}

impl Lane for P2 {}

/// `p × v` for a constant `p` (9 flops).
#[inline(always)]
fn cross_pv<T: Lane>(p: &V3, v: &[T; 3]) -> [T; 3] {
    [v[2] * p[1] - v[1] * p[2], v[0] * p[2] - v[2] * p[0], v[1] * p[0] - v[0] * p[1]]
}

impl Link {
    /// `R v = X (Rz v)`: 6 flops plus `X` (0 for a signed permutation, 15 otherwise).
    #[inline(always)]
    fn rot<T: Lane>(&self, x: &Mat3, v: &[T; 3]) -> [T; 3] {
        let (s, c) = (self.s, self.c);
        let u = [v[0] * c - v[1] * s, v[0] * s + v[1] * c, v[2]];
        match self.x {
            XKind::Identity => u,
            XKind::RxPos => [u[0], -u[2], u[1]],
            XKind::RxNeg => [u[0], u[2], -u[1]],
            XKind::General => [
                u[0] * x[(0, 0)] + u[1] * x[(0, 1)] + u[2] * x[(0, 2)],
                u[0] * x[(1, 0)] + u[1] * x[(1, 1)] + u[2] * x[(1, 2)],
                u[0] * x[(2, 0)] + u[1] * x[(2, 1)] + u[2] * x[(2, 2)],
            ],
        }
    }

    /// A wrench `(f, m)` in this joint's frame, moment about its origin, re-expressed in the
    /// parent joint frame, moment about the parent's origin: `f' = R f`, `m' = R m + p × f'`
    /// (the `p × f'` term skipped for `p = 0`).
    #[inline(always)]
    fn wrench_to_parent<T: Lane>(&self, x: &Mat3, f: &[T; 3], m: &[T; 3]) -> ([T; 3], [T; 3]) {
        let f = self.rot(x, f);
        let mut m = self.rot(x, m);
        if !self.p_zero {
            let pf = cross_pv(&self.p, &f);
            m = [m[0] + pf[0], m[1] + pf[1], m[2] + pf[2]];
        }
        (f, m)
    }

    /// `Rᵀ v = Rzᵀ (Xᵀ v)`.
    #[inline(always)]
    fn rot_t(&self, x: &Mat3, v: &V3) -> V3 {
        let u = match self.x {
            XKind::Identity => *v,
            XKind::RxPos => [v[0], v[2], -v[1]],
            XKind::RxNeg => [v[0], -v[2], v[1]],
            XKind::General => rot3_t(x, v),
        };
        let (s, c) = (self.s, self.c);
        [c * u[0] + s * u[1], c * u[1] - s * u[0], u[2]]
    }

    /// `R S Rᵀ` for a symmetric `S`: `Rz S Rzᵀ` by the double-angle form (21 flops), then `X`.
    #[inline(always)]
    fn rot_sym(&self, x: &Mat3, t: &Sym3) -> Sym3 {
        let [xx, yy, zz, xy, xz, yz] = *t;
        let (s, c) = (self.s, self.c);
        let (c2, s2) = (c * c - s * s, 2.0 * s * c);
        let (a, b) = (0.5 * (xx - yy), 0.5 * (xx + yy));
        let t = a * c2 - xy * s2;
        let u = [b + t, b - t, zz, a * s2 + xy * c2, c * xz - s * yz, s * xz + c * yz];
        let [xx, yy, zz, xy, xz, yz] = u;
        match self.x {
            XKind::Identity => u,
            XKind::RxPos => [xx, zz, yy, -xz, xy, -yz],
            XKind::RxNeg => [xx, zz, yy, xz, -xy, -yz],
            XKind::General => rotate_sym(x, &u),
        }
    }
}

fn rnea_impl(model: &Model, q: &JVec, qd: &JVec, qdd: Option<&JVec>, gravity: &Vec3) -> JVec {
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    rnea_rel(model, &rel, qd, qdd, gravity)
}

/// The RNEA on relative transforms; `qdd = None` is `q̈ = 0` (the bias terms), with the `q̈`
/// terms left out rather than added as zeros.
#[inline(always)]
fn rnea_rel(model: &Model, rel: &Relative, qd: &JVec, qdd: Option<&JVec>, gravity: &Vec3) -> JVec {
    let n = model.dof().min(MAX_DOF);
    let mut links = ([[0.0; 3]; MAX_DOF], [[0.0; 3]; MAX_DOF]);
    rnea_forward(model, n, rel, qd, qdd, gravity, &mut links);
    let mut tau = JVec::zeros();
    backward_pass::<false>(model, n, rel, Some((&links, qdd, &mut tau)), |_, _, _| ());
    tau
}

/// The net force `Fᵢ` and moment `Nᵢ` (about the centre of mass) of every link, frame `i`: the
/// RNEA's forward pass (see [`rnea`]).
type LinkWrenches = ([V3; MAX_DOF], [V3; MAX_DOF]);

/// The RNEA's forward pass (velocities and accelerations base to tip, then each link's net
/// wrench, written to `links` for `i < n`); `qdd = None` is `q̈ = 0`.
#[inline(always)]
fn rnea_forward(model: &Model, n: usize, rel: &Relative, qd: &JVec, qdd: Option<&JVec>, gravity: &Vec3, links: &mut LinkWrenches) {
    let joints = model.joints();
    let (force, moment) = links;
    let (mut w, mut wd, mut vd) = ([0.0; 3], [0.0; 3], [-gravity.x, -gravity.y, -gravity.z]);
    for i in 0..n {
        let j = &joints[i];
        let l = &rel.l[i];
        let xr = &j.x_rot;
        // v̇ᵢ = Rᵀ(v̇ + ω̇ × p + ω × (ω × p)), ωᵢ = Rᵀω + q̇ z, ω̇ᵢ = Rᵀω̇ + Rᵀω × q̇ z + q̈ z.
        let t = if l.p_zero { vd } else { add3(&add3(&vd, &cross(&wd, &l.p)), &cross(&w, &cross(&w, &l.p))) };
        let vd_new = l.rot_t(xr, &t);
        let w_in = l.rot_t(xr, &w);
        let wd_in = l.rot_t(xr, &wd);
        match j.kind {
            JointKind::Revolute => {
                w = [w_in[0], w_in[1], w_in[2] + qd[i]];
                wd = [wd_in[0] + w_in[1] * qd[i], wd_in[1] - w_in[0] * qd[i], wd_in[2]];
                if let Some(qdd) = qdd {
                    wd[2] += qdd[i];
                }
                vd = vd_new;
            }
            JointKind::Prismatic => {
                w = w_in;
                wd = wd_in;
                // 2 ω × (q̇ z) + q̈ z
                vd = [vd_new[0] + 2.0 * w[1] * qd[i], vd_new[1] - 2.0 * w[0] * qd[i], vd_new[2]];
                if let Some(qdd) = qdd {
                    vd[2] += qdd[i];
                }
            }
        }
        let b = &j.inertia;
        let c = [b.com.x, b.com.y, b.com.z];
        let ac = add3(&add3(&vd, &cross(&wd, &c)), &cross(&w, &cross(&w, &c)));
        force[i] = [ac[0] * b.mass, ac[1] * b.mass, ac[2] * b.mass];
        let ic = &b.inertia;
        moment[i] = add3(&rot3(ic, &wd), &cross(&w, &rot3(ic, &w)));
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
    rnea_impl(model, q, qd, Some(qdd), &model.gravity())
}

/// Gravity torques `g(q)`: the torques that hold the arm still, `rnea(q, 0, 0)`.
pub fn gravity_torque(model: &Model, q: &JVec) -> JVec {
    rnea_impl(model, q, &JVec::zeros(), None, &model.gravity())
}

/// Coriolis and centrifugal torques `b(q, q̇) = C(q, q̇) q̇`: `rnea(q, q̇, 0)` with gravity off.
pub fn coriolis_torque(model: &Model, q: &JVec, qd: &JVec) -> JVec {
    rnea_impl(model, q, qd, None, &Vec3::zeros())
}

/// Nonlinear effects `b(q, q̇) + g(q)` in one pass: `rnea(q, q̇, 0)`.
pub fn nonlinear_effects(model: &Model, q: &JVec, qd: &JVec) -> JVec {
    rnea_impl(model, q, qd, None, &model.gravity())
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
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    world_frames(model, q, &rel, kin);
    *a = JMat::identity();
    crba_rel_into(model, &rel, a);
    *nle = rnea_rel(model, &rel, qd, None, &model.gravity());
}

/// `A` (into the leading `n×n` block of `a`) and `b + g` (into `nle`) on relative transforms:
/// the RNEA's forward pass, then its backward pass and the CRBA in one ([`backward_pass`]).
#[inline(always)]
fn crba_nle_rel_into(model: &Model, rel: &Relative, qd: &JVec, a: &mut JMat, nle: &mut JVec) {
    let n = model.dof().min(MAX_DOF);
    let mut links = ([[0.0; 3]; MAX_DOF], [[0.0; 3]; MAX_DOF]);
    rnea_forward(model, n, rel, qd, None, &model.gravity(), &mut links);
    *nle = JVec::zeros();
    backward_pass::<true>(model, n, rel, Some((&links, None, nle)), |k, i, v| {
        a[(k, i)] = v;
        a[(i, k)] = v;
    });
}

/// The forward kinematics of [`kinematics_and_dynamics_into`] alone, bit for bit the same
/// (the same relative transforms and world-pose recursion), without `A` and `b + g`: what a
/// velocity-level tick needs from the model (`control::TickData<KinematicOnly>`).
#[inline]
pub(crate) fn tick_kinematics_into(model: &Model, q: &JVec, kin: &mut crate::kinematics::Kinematics) {
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    world_frames(model, q, &rel, kin);
}

/// Fills `kin` with the world poses of the joint frames from the relative transforms `rel` at `q`.
#[inline(always)]
fn world_frames(model: &Model, q: &JVec, rel: &Relative, kin: &mut crate::kinematics::Kinematics) {
    // World poses `⁰R_i = ⁰R_{i−1} X_i Rz(θ_i)`, `⁰p_i = ⁰p_{i−1} + ⁰R_{i−1} p_i`: `R X_i` is a
    // signed permutation of `R`'s columns for the `Rx(0)`, `Rx(±π/2)` placements, and `Rz` acts
    // on two columns (12 flops), instead of two general 3×3 products per joint.
    let (rot, pos) = kin.frames_mut(model.dof(), q);
    let (mut r, mut p) = (Mat3::identity(), Vec3::zeros());
    for (i, (l, j)) in rel.l.iter().zip(model.joints()).enumerate() {
        if !l.p_zero {
            p += r * Vec3::new(l.p[0], l.p[1], l.p[2]);
        }
        let rx = match l.x {
            XKind::Identity => r,
            XKind::RxPos => Mat3::from_columns(&[r.column(0).into_owned(), r.column(2).into_owned(), -r.column(1)]),
            XKind::RxNeg => Mat3::from_columns(&[r.column(0).into_owned(), -r.column(2), r.column(1).into_owned()]),
            XKind::General => r * j.x_rot,
        };
        r = mul_rz(&rx, l.s, l.c);
        rot[i] = r;
        pos[i] = p;
    }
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
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    let (mut a, mut nle) = (JMat::identity(), JVec::zeros());
    crba_nle_rel_into(model, &rel, qd, &mut a, &mut nle);
    (a, nle)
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
/// Everything stays in the local joint frames, where `Sᵢ = z`: the column wrench of a revolute
/// joint is read off the composite, `Iᶜᵢ z = (z × h, I_O z)`, no rotation. `R = X_i Rz(θ_i)` is
/// applied in factored form: `Rz` by its sine and cosine (a symmetric tensor by the double-angle
/// form, `xx' = (xx+yy)/2 + (xx−yy)/2 cos 2θ − xy sin 2θ`, `xy' = (xx−yy)/2 sin 2θ + xy cos 2θ`,
/// `xz' = c xz − s yz`, `yz' = s xz + c yz`), and `X_i`, for the `Rx(0)`, `Rx(±π/2)` placements of DH
/// tables and most URDF arms, as a signed permutation (no flops); the moment-arm terms are skipped
/// where `p = 0` (wrists). For a 6R PUMA that is ≈ 690 flops (+ 6 sine/cosine pairs); the body
/// inertias about the joint origins are model constants.
///
/// ```
/// use sroc::{dynamics::crba, model::robots};
/// let puma = robots::puma560();
/// let a = crba(&puma, &puma.pose("qz").unwrap());
/// // AKB inertia at q = 0 (docs/puma560.md §3.3): diagonal [4.2740, 6.7967, 1.1787, 0.2040, 0.1817, 0.2059].
/// assert!((a[(0, 0)] - 4.2740).abs() < 1e-4 && (a[(1, 1)] - 6.7967).abs() < 1e-4);
/// assert_eq!(a[(7, 7)], 1.0);
/// ```
#[inline]
pub fn crba(model: &Model, q: &JVec) -> JMat {
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    let mut a = JMat::identity();
    crba_rel_into(model, &rel, &mut a);
    a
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

/// Inertia of a body about its joint frame's origin: mass `m`, first moment `h = m c` and
/// `I_O = I_c + m(|c|² E − c cᵀ)` (six entries). A model constant, computed once by the model
/// builder from the joint-frame inertia ([`crate::model::Joint`]'s `body`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Body {
    mass: f64,
    h: [f64; 3],
    io: Sym3,
}

impl Body {
    pub(crate) fn of(bi: &crate::spatial::Inertia) -> Body {
        let (m, c, ic) = (bi.mass, &bi.com, &bi.inertia);
        let (cx, cy, cz) = (c.x, c.y, c.z);
        let (xx, yy, zz) = (cx * cx, cy * cy, cz * cz);
        Body {
            mass: m,
            h: [cx * m, cy * m, cz * m],
            io: [
                ic[(0, 0)] + (yy + zz) * m,
                ic[(1, 1)] + (xx + zz) * m,
                ic[(2, 2)] + (xx + yy) * m,
                ic[(0, 1)] - cx * cy * m,
                ic[(0, 2)] - cx * cz * m,
                ic[(1, 2)] - cy * cz * m,
            ],
        }
    }
}

/// The CRBA on relative transforms, writing the leading `n×n` block of `a` (the rest is left
/// as it is; callers start from the identity).
#[inline(always)]
fn crba_rel_into(model: &Model, rel: &Relative, a: &mut JMat) {
    let n = model.dof().min(MAX_DOF);
    backward_pass::<true>(model, n, rel, None, |k, i, v| {
        a[(k, i)] = v;
        a[(i, k)] = v;
    });
}

/// Wrench lanes of [`backward_pass`]: lane `i < n` the CRBA's column `i`, lane `n` the RNEA's
/// wrench (`MAX_DOF + 1` lanes, in pairs).
const PAIRS: usize = MAX_DOF / 2 + 1;

/// The wrenches `(f, m)` of [`backward_pass`], component by component: `v[c][i]` is component
/// `c` (`f.x, f.y, f.z, m.x, m.y, m.z`) of lane `i`, so that lanes `2p`, `2p + 1` are one [`P2`]
/// per component.
struct Lanes {
    v: [[f64; 2 * PAIRS]; 6],
}

impl Lanes {
    #[inline(always)]
    fn get(&self, i: usize) -> (V3, V3) {
        let v = &self.v;
        ([v[0][i], v[1][i], v[2][i]], [v[3][i], v[4][i], v[5][i]])
    }

    #[inline(always)]
    fn put(&mut self, i: usize, f: &V3, m: &V3) {
        for (c, x) in f.iter().chain(m).enumerate() {
            self.v[c][i] = *x;
        }
    }

    /// Lanes `2p`, `2p + 1` (`p < PAIRS`) moved into the parent frame of `l`.
    #[inline(always)]
    fn move_to_parent(&mut self, l: &Link, x: &Mat3, p: usize) {
        let v = &mut self.v;
        let i = 2 * p.min(PAIRS - 1);
        let g = |c: &[f64; 2 * PAIRS]| P2([c[i], c[i + 1]]);
        let (f, m) = l.wrench_to_parent(x, &[g(&v[0]), g(&v[1]), g(&v[2])], &[g(&v[3]), g(&v[4]), g(&v[5])]);
        for (c, w) in v.iter_mut().zip(f.iter().chain(&m)) {
            (c[i], c[i + 1]) = (w.0[0], w.0[1]);
        }
    }
}

/// The tip-to-base pass shared by the CRBA and the RNEA: the CRBA's composite inertias and
/// columns (`COLUMNS`, each `A_ki`, `k ≤ i`, handed to `set(k, i, A_ki)`) and the RNEA's backward
/// pass (`rnea = Some((link wrenches of the forward pass, q̈, τ))`, writing `τ`).
///
/// Both carry wrenches down the chain by the same map (`f' = R f`, `m' = R m + p × f'`,
/// [`Link::wrench_to_parent`]): column `i` of the CRBA is the wrench `Iᶜᵢ Sᵢ` (frame `i`), read off
/// as `A_ki = S_kᵀ (the wrench in frame k)` on its way to the base; the RNEA's is
/// `fᵢ = Fᵢ + R fᵢ₊₁`, `nᵢ = Nᵢ + cᵢ × Fᵢ + (R nᵢ₊₁ + pᵢ₊₁ × R fᵢ₊₁)`, `τᵢ = nᵢ·z + G²J_m q̈ᵢ`
/// (`fᵢ·z` for a prismatic joint). So all of them move together, one joint at a time: the lanes
/// `k..=n` (columns `k..n` and the RNEA's) from frame `k` to frame `k − 1`, two lanes per packed
/// operation, with one dispatch on the joint's transform for them all (rather than one scalar
/// wrench at a time: `n(n−1)/2` of them).
#[inline(always)]
fn backward_pass<const COLUMNS: bool>(
    model: &Model,
    n: usize,
    rel: &Relative,
    mut rnea: Option<(&LinkWrenches, Option<&JVec>, &mut JVec)>,
    mut set: impl FnMut(usize, usize, f64),
) {
    if n == 0 {
        return;
    }
    let joints = model.joints();
    let mut lanes = Lanes { v: [[0.0; 2 * PAIRS]; 6] };
    // The RNEA's wrench: lane n beside the columns, or, with no columns to pair it with, scalars.
    let mut alone = ([0.0; 3], [0.0; 3]);
    let mut comp = Composite::of(&joints[n - 1].body);
    for k in (0..n).rev() {
        let j = &joints[k];
        if COLUMNS {
            // Iᶜ S: revolute (z × h, I_O z), z × h = (−h.y, h.x, 0); prismatic (m z, h × z).
            let (h, io) = (&comp.h, &comp.io);
            let (f, m) = match j.kind {
                JointKind::Revolute => ([-h[1], h[0], 0.0], [io[4], io[5], io[2]]),
                JointKind::Prismatic => ([0.0, 0.0, comp.mass], [h[1], -h[0], 0.0]),
            };
            set(k, k, project3(j.kind, &f, &m) + j.armature);
            lanes.put(k, &f, &m);
        }
        if let Some((links, qdd, tau)) = &mut rnea {
            let (f, m) = if COLUMNS { lanes.get(n) } else { alone };
            let (force, moment) = (&links.0[k], &links.1[k]);
            let c = [j.inertia.com.x, j.inertia.com.y, j.inertia.com.z];
            let fi = add3(force, &f);
            let mi = add3(&add3(moment, &m), &cross(&c, force));
            tau[k] = project3(j.kind, &fi, &mi);
            if let Some(qdd) = qdd {
                tau[k] += j.armature * qdd[k];
            }
            if COLUMNS {
                lanes.put(n, &fi, &mi);
            } else {
                alone = (fi, mi);
            }
        }
        if k == 0 {
            break;
        }
        let l = &rel.l[k];
        let parent = &joints[k - 1];
        if !COLUMNS {
            alone = l.wrench_to_parent(&j.x_rot, &alone.0, &alone.1);
            continue;
        }
        let hi = if rnea.is_some() { n / 2 } else { (n - 1) / 2 };
        for p in k / 2..=hi {
            lanes.move_to_parent(l, &j.x_rot, p);
        }
        // A_{k−1,i}, i ≥ k: the component joint k − 1 projects on.
        let c = match parent.kind {
            JointKind::Revolute => 5,
            JointKind::Prismatic => 2,
        };
        for i in k..n {
            set(k - 1, i, lanes.v[c][i]);
        }
        comp = comp.parent_composite(l, &j.x_rot, &parent.body);
    }
}

/// The composite inertia `(m, h = m c, I_O)` of the subtree `i..n`, about joint frame `i`'s
/// origin, in frame `i`.
#[derive(Clone, Copy)]
struct Composite {
    mass: f64,
    h: V3,
    io: Sym3,
}

impl Composite {
    /// A single body's.
    #[inline(always)]
    fn of(b: &Body) -> Composite {
        Composite { mass: b.mass, h: b.h, io: b.io }
    }

    /// Composite `i − 1` from this one, composite `i` (`l`, `x_rot`: joint `i`'s relative
    /// transform): this one moved into frame `i − 1` plus `body`, body `i − 1`.
    #[inline(always)]
    fn parent_composite(&self, l: &Link, xr: &Mat3, body: &Body) -> Composite {
        let m = self.mass;
        let hr = l.rot(xr, &self.h);
        let mut ir = l.rot_sym(xr, &self.io);
        let mut hp = hr;
        if !l.p_zero {
            // I' = R I Rᵀ − (u pᵀ + p uᵀ) + d E with u = R h + m p / 2, d = 2 (R h)·p + m |p|².
            let p = &l.p;
            let u = [hr[0] + 0.5 * m * p[0], hr[1] + 0.5 * m * p[1], hr[2] + 0.5 * m * p[2]];
            let d = 2.0 * (hr[0] * p[0] + hr[1] * p[1] + hr[2] * p[2]) + m * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            let s = |a: usize, b: usize| u[a] * p[b] + p[a] * u[b];
            ir = [ir[0] + (d - s(0, 0)), ir[1] + (d - s(1, 1)), ir[2] + (d - s(2, 2)), ir[3] - s(0, 1), ir[4] - s(0, 2), ir[5] - s(1, 2)];
            hp = [hr[0] + p[0] * m, hr[1] + p[1] * m, hr[2] + p[2] * m];
        }
        Composite { mass: body.mass + m, h: add3(&body.h, &hp), io: std::array::from_fn(|k| body.io[k] + ir[k]) }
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
#[inline]
pub fn forward_dynamics(model: &Model, q: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
    forward_dynamics_q(model, q, qd, tau)
}

/// [`forward_dynamics`], dispatched on the joint count.
#[inline(always)]
fn forward_dynamics_q(model: &Model, q: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
    forward_dynamics_with(model, |n, rel| relative_n(model, n, q, rel), qd, tau)
}

/// Forward dynamics with the relative transforms written by `fill(n, rel)`, dispatched on the
/// joint count: the common arms' joint counts as constants, so that the loops' bounds are known.
#[inline(always)]
fn forward_dynamics_with(model: &Model, fill: impl FnOnce(usize, &mut Relative), qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
    match model.dof() {
        6 => forward_dynamics_n(model, 6, fill, qd, tau),
        7 => forward_dynamics_n(model, 7, fill, qd, tau),
        n => forward_dynamics_n(model, n.min(MAX_DOF), fill, qd, tau),
    }
}

/// [`forward_dynamics`] for a model of `n = model.dof() ≤ MAX_DOF` joints. One set of relative
/// transforms (one sine/cosine per joint) serves every pass; the RNEA's backward pass (`q̈ = 0`)
/// and the CRBA run as one tip-to-base pass ([`backward_pass`]), which writes only the lower
/// triangle of `A`, all the Cholesky factorisation reads.
#[inline(always)]
fn forward_dynamics_n(
    model: &Model,
    n: usize,
    fill: impl FnOnce(usize, &mut Relative),
    qd: &JVec,
    tau: &JVec,
) -> Result<JVec, DynamicsError> {
    if n == 0 {
        return Ok(JVec::zeros());
    }
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    fill(n, &mut rel);
    let rel = &rel;
    let mut links = ([[0.0; 3]; MAX_DOF], [[0.0; 3]; MAX_DOF]);
    rnea_forward(model, n, rel, qd, None, &model.gravity(), &mut links);
    let mut a = JMat::identity();
    let mut nle = JVec::zeros();
    backward_pass::<true>(model, n, rel, Some((&links, None, &mut nle)), |k, i, v| a[(i, k)] = v);
    let mut rhs = JVec::zeros();
    for (i, j) in model.joints().iter().enumerate().take(n) {
        rhs[i] = (tau[i] - nle[i]) - j.viscous * qd[i];
    }
    let qdd = chol_solve(&mut a, n, &rhs).ok_or(DynamicsError::SingularInertia)?;
    if qdd.iter().all(|x| x.is_finite()) {
        Ok(qdd)
    } else {
        Err(DynamicsError::NonFinite)
    }
}

/// [`forward_dynamics`] for repeated evaluation on one model (an integrator's stages). The
/// configuration-independent quantities — the structure of each joint placement `X_i` and the
/// body inertias about the joint origins, `m`, `h = m c`, `I_O = I_c + m(|c|² E − c cᵀ)` — are
/// model constants, computed once when the [`Model`] is built, so [`ForwardDynamics::eval`] is
/// exactly [`forward_dynamics`] (kept as the integrators' handle on a model).
///
/// ```
/// use sroc::{dynamics::{forward_dynamics, ForwardDynamics}, model::robots};
/// let puma = robots::puma560();
/// let fd = ForwardDynamics::new(&puma);
/// let q = puma.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
/// let qd = puma.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
/// let tau = puma.joint_vector("tau", &[1.0, 20.0, -3.0, 0.5, 0.0, 0.1]).unwrap();
/// assert_eq!(fd.eval(&q, &qd, &tau), forward_dynamics(&puma, &q, &qd, &tau));
/// ```
#[derive(Debug, Clone)]
pub struct ForwardDynamics<'a> {
    model: &'a Model,
}

impl<'a> ForwardDynamics<'a> {
    /// A forward-dynamics evaluator on `model` (its constants are the model's own).
    #[inline]
    pub fn new(model: &'a Model) -> Self {
        ForwardDynamics { model }
    }

    /// The model this evaluates.
    pub fn model(&self) -> &'a Model {
        self.model
    }

    /// `q̈ = A(q)⁻¹ (τ − b(q, q̇) − g(q) − B q̇)`, as [`forward_dynamics`].
    #[inline]
    pub fn eval(&self, q: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
        forward_dynamics_q(self.model, q, qd, tau)
    }

    /// The sines and cosines of the joint angles at `q`, from which [`ForwardDynamics::eval_at`]
    /// evaluates at `q` itself and [`ForwardDynamics::eval_shifted`] at configurations near it.
    #[inline]
    pub fn angles(&self, q: &JVec) -> JointAngles {
        let mut a = JointAngles { q: *q, s: [0.0; MAX_DOF], c: [1.0; MAX_DOF] };
        for (i, j) in self.model.joints().iter().enumerate() {
            if j.kind == JointKind::Revolute {
                (a.s[i], a.c[i]) = sin_cos(q[i] + j.offset);
            }
        }
        a
    }

    /// [`ForwardDynamics::eval`] at the configuration of `at`, bit for bit (the same sines and
    /// cosines).
    #[inline]
    pub fn eval_at(&self, at: &JointAngles, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
        let m = self.model;
        forward_dynamics_with(m, |n, rel| links_into(m, n, rel, |i, _| (at.s[i], at.c[i]), |i| at.q[i]), qd, tau)
    }

    /// Forward dynamics at `q + δ`, `q` the configuration of `at`, with the joint angles' sines
    /// and cosines by angle addition, `sin(θ + δ) = sin θ cos δ + cos θ sin δ`,
    /// `cos(θ + δ) = cos θ cos δ − sin θ sin δ`, and `sin δ`, `cos δ` by their Taylor series
    /// where `|δ| ≤ 2⁻⁷` (to `δ⁷` and `δ⁸`: truncation below `10⁻²²`, far under the rounding of a
    /// product); a direct sine and cosine of `θ + δ` elsewhere. What an integrator's later stages
    /// need (the stage offsets of an RK4 step at a millisecond are `q̇ h/2`, `q̇ h`): the result is
    /// that of [`ForwardDynamics::eval`] at `q + δ` to rounding, a few ulps of each sine and
    /// cosine, at a fraction of the cost of computing them.
    ///
    /// ```
    /// use sroc::{dynamics::ForwardDynamics, model::robots};
    /// let puma = robots::puma560();
    /// let fd = ForwardDynamics::new(&puma);
    /// let q = puma.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
    /// let qd = puma.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
    /// let tau = puma.joint_vector("tau", &[1.0, 20.0, -3.0, 0.5, 0.0, 0.1]).unwrap();
    /// let at = fd.angles(&q);
    /// assert_eq!(fd.eval_at(&at, &qd, &tau), fd.eval(&q, &qd, &tau));
    /// let d = qd * 1e-4; // half an RK4 step of 0.2 ms
    /// let (near, direct) = (fd.eval_shifted(&at, &d, &qd, &tau).unwrap(), fd.eval(&(q + d), &qd, &tau).unwrap());
    /// assert!((near - direct).amax() < 1e-12 * direct.amax());
    /// ```
    #[inline]
    pub fn eval_shifted(&self, at: &JointAngles, delta: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
        let m = self.model;
        forward_dynamics_with(
            m,
            |n, rel| {
                let angle = |i: usize, j: &crate::model::Joint| {
                    let d = delta[i];
                    if d.abs() > SHIFT_SERIES {
                        return sin_cos(at.q[i] + d + j.offset);
                    }
                    let d2 = d * d;
                    // Horner in d², the coefficients 1/3!, 1/5!, … as constants (no divisions).
                    let sd = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))));
                    let cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40320.0))));
                    let (s, c) = (at.s[i], at.c[i]);
                    (s * cd + c * sd, c * cd - s * sd)
                };
                links_into(m, n, rel, angle, |i| at.q[i] + delta[i])
            },
            qd,
            tau,
        )
    }
}

/// Largest joint offset `|δ|` (rad) that [`ForwardDynamics::eval_shifted`] takes by angle
/// addition with Taylor series (`2⁻⁷`).
const SHIFT_SERIES: f64 = 0.0078125;

/// The joint angles' sines and cosines at a configuration ([`ForwardDynamics::angles`]), for
/// [`ForwardDynamics::eval_at`] and [`ForwardDynamics::eval_shifted`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles {
    q: JVec,
    s: [f64; MAX_DOF],
    c: [f64; MAX_DOF],
}

/// A prismatic joint's relative transform at its coordinate `q` (the translation along the
/// joint axis; the rotation is the placement's).
#[inline(always)]
fn prismatic_link(l: &mut Link, j: &crate::model::Joint, q: f64) {
    let p = j.x_pos + j.x_rot.column(2) * (q + j.offset);
    l.p = [p.x, p.y, p.z];
    l.p_zero = (p.x == 0.0) & (p.y == 0.0) & (p.z == 0.0);
}

/// `A x = b` for the leading `n×n` block of a symmetric positive-definite `A` by Cholesky, in
/// place ([`crate::linalg::cholesky_solve_in_place`]), with the loops fully unrolled for 6 and 7
/// joints. `None` if a pivot is not positive (or NaN). Entries `≥ n` of the result are those of
/// `b` (the forward dynamics' right-hand sides are zero there).
#[inline(always)]
fn chol_solve(a: &mut JMat, n: usize, b: &JVec) -> Option<JVec> {
    let mut x = *b;
    let ok = match n {
        6 => cholesky_solve_in_place(a, 6, &mut x),
        7 => cholesky_solve_in_place(a, 7, &mut x),
        _ => cholesky_solve_in_place(a, n, &mut x),
    };
    ok.then_some(x)
}

/// General 3×3 matrix, row-major (the coupling block of an articulated inertia).
type M3 = [[f64; 3]; 3];

/// Spatial articulated-body inertia about a frame's origin, blocks in `(ω, v)` order:
/// `Iᴬ = [J H; Hᵀ M]`, `J`, `M` symmetric. A rigid body has `J = I_O`, `H = [h×]`, `M = m E`.
#[derive(Clone, Copy)]
struct ArtInertia {
    j: Sym3,
    h: M3,
    m: Sym3,
}

/// `(i, k)` entry of a [`Sym3`].
#[inline(always)]
fn sym_at(s: &Sym3, i: usize, k: usize) -> f64 {
    const IDX: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];
    s[IDX[i][k]]
}

impl Link {
    /// `R H Rᵀ` for a general `H`: `Rz H Rzᵀ` (36 flops), then `X` (free for a signed permutation).
    #[inline(always)]
    fn rot_gen(&self, x: &Mat3, h: &M3) -> M3 {
        let (s, c) = (self.s, self.c);
        // G = Rz H (rows), K = G Rzᵀ (columns).
        let g = [
            [c * h[0][0] - s * h[1][0], c * h[0][1] - s * h[1][1], c * h[0][2] - s * h[1][2]],
            [s * h[0][0] + c * h[1][0], s * h[0][1] + c * h[1][1], s * h[0][2] + c * h[1][2]],
            h[2],
        ];
        let k = [
            [c * g[0][0] - s * g[0][1], s * g[0][0] + c * g[0][1], g[0][2]],
            [c * g[1][0] - s * g[1][1], s * g[1][0] + c * g[1][1], g[1][2]],
            [c * g[2][0] - s * g[2][1], s * g[2][0] + c * g[2][1], g[2][2]],
        ];
        // X K Xᵀ: for Rx(±π/2) the rows of X are (e₀, ∓e₂, ±e₁): entry (a, b) = σₐσ_b K[πₐ][π_b].
        let perm = |sg: [f64; 3]| {
            const P: [usize; 3] = [0, 2, 1];
            let mut o = [[0.0; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    o[a][b] = if sg[a] * sg[b] > 0.0 { k[P[a]][P[b]] } else { -k[P[a]][P[b]] };
                }
            }
            o
        };
        match self.x {
            XKind::Identity => k,
            XKind::RxPos => perm([1.0, -1.0, 1.0]),
            XKind::RxNeg => perm([1.0, 1.0, -1.0]),
            XKind::General => {
                let xk = |a: usize, b: usize| x[(a, 0)] * k[0][b] + x[(a, 1)] * k[1][b] + x[(a, 2)] * k[2][b];
                let t = [[xk(0, 0), xk(0, 1), xk(0, 2)], [xk(1, 0), xk(1, 1), xk(1, 2)], [xk(2, 0), xk(2, 1), xk(2, 2)]];
                let o = |a: usize, b: usize| t[a][0] * x[(b, 0)] + t[a][1] * x[(b, 1)] + t[a][2] * x[(b, 2)];
                [[o(0, 0), o(0, 1), o(0, 2)], [o(1, 0), o(1, 1), o(1, 2)], [o(2, 0), o(2, 1), o(2, 2)]]
            }
        }
    }

    /// `ᵖX_c* Iᴬ ᶜX_p`: an articulated inertia about this frame's origin re-expressed about the
    /// parent's. Rotation `J, H, M ↦ R J Rᵀ, R H Rᵀ, R M Rᵀ`, then the shift by `P = [p×]`:
    /// `M' = M`, `H' = H + P M`, `J' = J − H P − (H P)ᵀ − P M P`.
    #[inline(always)]
    fn inertia_to_parent(&self, x: &Mat3, ia: &ArtInertia) -> ArtInertia {
        let j = self.rot_sym(x, &ia.j);
        let h = self.rot_gen(x, &ia.h);
        let m = self.rot_sym(x, &ia.m);
        if self.p_zero {
            return ArtInertia { j, h, m };
        }
        let p = &self.p;
        // P M (rows: p × column of M... computed entrywise), H P, (P M) P.
        let mm = |i: usize, k: usize| sym_at(&m, i, k);
        let pm = |i: usize, k: usize| match i {
            0 => p[1] * mm(2, k) - p[2] * mm(1, k),
            1 => p[2] * mm(0, k) - p[0] * mm(2, k),
            _ => p[0] * mm(1, k) - p[1] * mm(0, k),
        };
        let pmm = [[pm(0, 0), pm(0, 1), pm(0, 2)], [pm(1, 0), pm(1, 1), pm(1, 2)], [pm(2, 0), pm(2, 1), pm(2, 2)]];
        // (A P)_ik = Σ_l A_il P_lk with P = [[0, −pz, py], [pz, 0, −px], [−py, px, 0]].
        let right_p = |a: &M3, i: usize, k: usize| match k {
            0 => a[i][1] * p[2] - a[i][2] * p[1],
            1 => a[i][2] * p[0] - a[i][0] * p[2],
            _ => a[i][0] * p[1] - a[i][1] * p[0],
        };
        let hp = |i: usize, k: usize| right_p(&h, i, k);
        let pmp = |i: usize, k: usize| right_p(&pmm, i, k);
        let jn = |i: usize, k: usize| sym_at(&j, i, k) - hp(i, k) - hp(k, i) - pmp(i, k);
        let j2 = [jn(0, 0), jn(1, 1), jn(2, 2), jn(0, 1), jn(0, 2), jn(1, 2)];
        let mut h2 = h;
        for (row, prow) in h2.iter_mut().zip(&pmm) {
            for (e, pe) in row.iter_mut().zip(prow) {
                *e += pe;
            }
        }
        ArtInertia { j: j2, h: h2, m }
    }
}

/// `Iᴬ (w, v) = (J w + H v, Hᵀ w + M v)`.
#[inline(always)]
fn art_mul(ia: &ArtInertia, w: &V3, v: &V3) -> (V3, V3) {
    let (j, h, m) = (&ia.j, &ia.h, &ia.m);
    let jw = [j[0] * w[0] + j[3] * w[1] + j[4] * w[2], j[3] * w[0] + j[1] * w[1] + j[5] * w[2], j[4] * w[0] + j[5] * w[1] + j[2] * w[2]];
    let mv = [m[0] * v[0] + m[3] * v[1] + m[4] * v[2], m[3] * v[0] + m[1] * v[1] + m[5] * v[2], m[4] * v[0] + m[5] * v[1] + m[2] * v[2]];
    let hv = [
        h[0][0] * v[0] + h[0][1] * v[1] + h[0][2] * v[2],
        h[1][0] * v[0] + h[1][1] * v[1] + h[1][2] * v[2],
        h[2][0] * v[0] + h[2][1] * v[1] + h[2][2] * v[2],
    ];
    let htw = [
        h[0][0] * w[0] + h[1][0] * w[1] + h[2][0] * w[2],
        h[0][1] * w[0] + h[1][1] * w[1] + h[2][1] * w[2],
        h[0][2] * w[0] + h[1][2] * w[1] + h[2][2] * w[2],
    ];
    (add3(&jw, &hv), add3(&htw, &mv))
}

/// Articulated-body algorithm (Featherstone): forward dynamics
/// `q̈ = A⁻¹ (τ − b − g − τ_f)` in `O(n)`, the same quantity as [`forward_dynamics`] (armature and
/// viscous friction `τ_f = B q̇` included) without forming `A`.
///
/// In each joint frame, with spatial vectors in `(ω, v)` order, `Sᵢ = (z, 0)` (revolute) or
/// `(0, z)` (prismatic) and `ⁱX_{i−1}` the motion transform of the relative pose:
/// 1. tip-ward: `vᵢ = ⁱX_{i−1} v_{i−1} + Sᵢ q̇ᵢ`, `cᵢ = vᵢ × Sᵢ q̇ᵢ`, `Iᴬᵢ = Iᵢ`,
///    `pᴬᵢ = vᵢ ×* Iᵢ vᵢ`;
/// 2. base-ward: `Uᵢ = Iᴬᵢ Sᵢ`, `Dᵢ = Sᵢᵀ Uᵢ + G²J_m`, `uᵢ = τᵢ − B q̇ᵢ − Sᵢᵀ pᴬᵢ`, and into the
///    parent `Iᴬ_{i−1} += X* (Iᴬᵢ − Uᵢ Uᵢᵀ / Dᵢ) X`,
///    `pᴬ_{i−1} += X* (pᴬᵢ + Iᵃᵢ cᵢ + Uᵢ uᵢ / Dᵢ)`;
/// 3. tip-ward from `a₀ = (0, −g)`: `a'ᵢ = ⁱX_{i−1} a_{i−1} + cᵢ`, `q̈ᵢ = (uᵢ − Uᵢᵀ a'ᵢ) / Dᵢ`,
///    `aᵢ = a'ᵢ + Sᵢ q̈ᵢ`.
///
/// ```
/// use sroc::{dynamics::{aba, forward_dynamics}, model::robots};
/// let puma = robots::puma560();
/// let q = puma.joint_vector("q", &[0.1, -0.4, 0.2, 0.3, 0.9, -0.5]).unwrap();
/// let qd = puma.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
/// let tau = puma.joint_vector("tau", &[1.0, 20.0, -3.0, 0.5, 0.0, 0.1]).unwrap();
/// let (a, b) = (aba(&puma, &q, &qd, &tau).unwrap(), forward_dynamics(&puma, &q, &qd, &tau).unwrap());
/// assert!((a - b).norm() <= 1e-12 * b.norm());
/// ```
pub fn aba(model: &Model, q: &JVec, qd: &JVec, tau: &JVec) -> Result<JVec, DynamicsError> {
    let n = model.dof().min(MAX_DOF);
    let joints = model.joints();
    let mut rel = Relative { l: [LINK0; MAX_DOF] };
    relative(model, q, &mut rel);
    let mut pa = [([0.0; 3], [0.0; 3]); MAX_DOF];
    let mut cb = [([0.0; 3], [0.0; 3]); MAX_DOF];
    // Pass 1: velocities, velocity-product accelerations and bias forces.
    let (mut w, mut v) = ([0.0; 3], [0.0; 3]);
    for i in 0..n {
        let l = &rel.l[i];
        let xr = &joints[i].x_rot;
        let vp = if l.p_zero { v } else { add3(&v, &cross(&w, &l.p)) };
        w = l.rot_t(xr, &w);
        v = l.rot_t(xr, &vp);
        let qdi = qd[i];
        match joints[i].kind {
            JointKind::Revolute => {
                w[2] += qdi;
                cb[i] = ([w[1] * qdi, -w[0] * qdi, 0.0], [v[1] * qdi, -v[0] * qdi, 0.0]);
            }
            JointKind::Prismatic => {
                v[2] += qdi;
                cb[i] = ([0.0; 3], [w[1] * qdi, -w[0] * qdi, 0.0]);
            }
        }
        // Body momentum (n, f) = (I_O ω + h × v, m v − h × ω), bias force v ×* (n, f).
        let b = &joints[i].body;
        let (m, h, t) = (b.mass, &b.h, &b.io);
        let iw =
            [t[0] * w[0] + t[3] * w[1] + t[4] * w[2], t[3] * w[0] + t[1] * w[1] + t[5] * w[2], t[4] * w[0] + t[5] * w[1] + t[2] * w[2]];
        let mn = add3(&iw, &cross(h, &v));
        let hw = cross(h, &w);
        let mf = [m * v[0] - hw[0], m * v[1] - hw[1], m * v[2] - hw[2]];
        pa[i] = (add3(&cross(&w, &mn), &cross(&v, &mf)), cross(&w, &mf));
    }
    // Pass 2: articulated inertias and bias forces, tip to base.
    let mut uu = [([0.0; 3], [0.0; 3]); MAX_DOF];
    let mut dinv = [0.0; MAX_DOF];
    let mut ui = [0.0; MAX_DOF];
    // The child's articulated inertia and bias force, already in this frame (none at the tip).
    let mut carry = ArtInertia { j: [0.0; 6], h: [[0.0; 3]; 3], m: [0.0; 6] };
    let (mut carry_n, mut carry_f) = ([0.0; 3], [0.0; 3]);
    for i in (0..n).rev() {
        let j = &joints[i];
        let (m, h) = (j.body.mass, &j.body.h);
        let mut a = carry;
        for (e, b) in a.j.iter_mut().zip(&j.body.io) {
            *e += b;
        }
        a.m[0] += m;
        a.m[1] += m;
        a.m[2] += m;
        // + [h×]
        a.h[0][1] -= h[2];
        a.h[0][2] += h[1];
        a.h[1][0] += h[2];
        a.h[1][2] -= h[0];
        a.h[2][0] -= h[1];
        a.h[2][1] += h[0];
        let pan = add3(&pa[i].0, &carry_n);
        let paf = add3(&pa[i].1, &carry_f);
        let a = &a;
        let (un, uf, d, sp) = match j.kind {
            JointKind::Revolute => ([a.j[4], a.j[5], a.j[2]], [a.h[2][0], a.h[2][1], a.h[2][2]], a.j[2], pan[2]),
            JointKind::Prismatic => ([a.h[0][2], a.h[1][2], a.h[2][2]], [a.m[4], a.m[5], a.m[2]], a.m[2], paf[2]),
        };
        let d = d + j.armature;
        if d.is_nan() || d <= 0.0 {
            return Err(DynamicsError::SingularInertia);
        }
        let di = 1.0 / d;
        let u = (tau[i] - j.viscous * qd[i]) - sp;
        uu[i] = (un, uf);
        dinv[i] = di;
        ui[i] = u;
        if i == 0 {
            break;
        }
        // Iᵃ = Iᴬ − U Uᵀ / D, pᵃ = pᴬ + Iᵃ c + U u / D.
        let (sn, sf) = ([un[0] * di, un[1] * di, un[2] * di], [uf[0] * di, uf[1] * di, uf[2] * di]);
        let mut r = *a;
        let sym_sub = |s: &mut Sym3, x: &V3, y: &V3| {
            s[0] -= x[0] * y[0];
            s[1] -= x[1] * y[1];
            s[2] -= x[2] * y[2];
            s[3] -= x[0] * y[1];
            s[4] -= x[0] * y[2];
            s[5] -= x[1] * y[2];
        };
        sym_sub(&mut r.j, &sn, &un);
        sym_sub(&mut r.m, &sf, &uf);
        for (row, s) in r.h.iter_mut().zip(&sn) {
            for (e, f) in row.iter_mut().zip(&uf) {
                *e -= s * f;
            }
        }
        let (cn, cf) = art_mul(&r, &cb[i].0, &cb[i].1);
        let ud = u * di;
        let pn = [pan[0] + cn[0] + un[0] * ud, pan[1] + cn[1] + un[1] * ud, pan[2] + cn[2] + un[2] * ud];
        let pf = [paf[0] + cf[0] + uf[0] * ud, paf[1] + cf[1] + uf[1] * ud, paf[2] + cf[2] + uf[2] * ud];
        let l = &rel.l[i];
        let xr = &j.x_rot;
        carry = l.inertia_to_parent(xr, &r);
        carry_f = l.rot(xr, &pf);
        carry_n = l.rot(xr, &pn);
        if !l.p_zero {
            carry_n = add3(&carry_n, &cross(&l.p, &carry_f));
        }
    }
    // Pass 3: accelerations, base to tip.
    let g = model.gravity();
    let (mut aw, mut av) = ([0.0; 3], [-g.x, -g.y, -g.z]);
    let mut qdd = JVec::zeros();
    for i in 0..n {
        let l = &rel.l[i];
        let xr = &joints[i].x_rot;
        let ap = if l.p_zero { av } else { add3(&av, &cross(&aw, &l.p)) };
        aw = add3(&l.rot_t(xr, &aw), &cb[i].0);
        av = add3(&l.rot_t(xr, &ap), &cb[i].1);
        let (un, uf) = &uu[i];
        let x = (ui[i] - (un[0] * aw[0] + un[1] * aw[1] + un[2] * aw[2] + uf[0] * av[0] + uf[1] * av[1] + uf[2] * av[2])) * dinv[i];
        qdd[i] = x;
        match joints[i].kind {
            JointKind::Revolute => aw[2] += x,
            JointKind::Prismatic => av[2] += x,
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{robots, Drive, JointSpec, ModelBuilder, Placement};
    use crate::spatial::{iso, rot_x, rot_y, rot_z, Inertia, Iso3};

    /// A 7-joint arm with general joint placements (no Rx(0/±π/2) structure), offsets
    /// everywhere, one prismatic joint, full inertia tensors, armature and viscous friction.
    fn general7() -> Model {
        let mut b = ModelBuilder::new("general7");
        for i in 0..7 {
            let k = i as f64;
            let joint = iso(
                &(rot_z(0.3 * k - 0.5) * rot_y(0.7 - 0.2 * k) * rot_x(0.4 + 0.1 * k)),
                &Vec3::new(0.1 + 0.02 * k, -0.05 * k, 0.2 - 0.01 * k),
            );
            let link = iso(&rot_x(0.2 * k), &Vec3::new(0.01 * k, 0.02, -0.03));
            let mut j =
                JointSpec::revolute(crate::model::DhConvention::Modified, crate::model::Dh { a: 0.0, alpha: 0.0, d: 0.0, theta: 0.0 });
            if i == 3 {
                j.kind = JointKind::Prismatic;
            }
            j.placement = Placement::Transform { joint, link: if i % 2 == 0 { link } else { Iso3::identity() } };
            j.inertial = Inertia::from_components(2.0 - 0.2 * k, [0.03 * k, -0.02, 0.05], [0.05, 0.04, 0.03, 0.002, -0.001, 0.003]);
            j.drive = Drive { rotor_inertia: 1e-4 * (k + 1.0), gear_ratio: 50.0 };
            j.viscous = 0.1 * k;
            b = b.joint(j);
        }
        b.build().unwrap()
    }

    fn states(n: usize, count: usize) -> Vec<(JVec, JVec, JVec)> {
        let mut u: u64 = 11;
        let mut r = || {
            u = u.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (u >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        };
        (0..count)
            .map(|_| {
                let (mut q, mut qd, mut t) = (JVec::zeros(), JVec::zeros(), JVec::zeros());
                for i in 0..n {
                    (q[i], qd[i], t[i]) = (r(), r(), 10.0 * r());
                }
                (q, qd, t)
            })
            .collect()
    }

    #[test]
    fn aba_matches_crba_and_cholesky() {
        for m in [robots::puma560(), robots::puma560_std(), robots::planar2(), general7()] {
            for (q, qd, tau) in states(m.dof(), 500) {
                let a = aba(&m, &q, &qd, &tau).unwrap();
                let b = forward_dynamics(&m, &q, &qd, &tau).unwrap();
                assert!((a - b).norm() <= 1e-12 * b.norm().max(1.0), "{}: {a} vs {b}", m.name());
            }
        }
    }

    #[test]
    fn factored_kernels_match_the_general_formulas() {
        // The Rx(±π/2) / identity shortcuts and the general path agree with plain matrix algebra.
        let m = general7();
        for (q, qd, qdd) in states(m.dof(), 50) {
            let a = crba(&m, &q);
            let tau = rnea(&m, &q, &qd, &qdd);
            let back = forward_dynamics(&m, &q, &qd, &(tau + m.friction_torque(&qd))).unwrap();
            assert!((back - qdd).norm() <= 1e-10 * qdd.norm().max(1.0));
            // T = ½ q̇ᵀ A q̇ against the sum of the links' kinetic energies from FK velocities.
            let kin = crate::kinematics::forward_kinematics(&m, &q);
            let mut t = 0.0;
            let (mut w, mut vo, mut o_prev) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
            for (i, j) in m.joints().iter().enumerate() {
                // Velocity of joint frame i's origin and its angular velocity, from the world poses.
                let (r, o) = kin.joint_frame(i);
                vo += w.cross(&(o - o_prev));
                let z = r.column(2).into_owned();
                match j.kind {
                    JointKind::Revolute => w += z * qd[i],
                    JointKind::Prismatic => vo += z * qd[i],
                }
                o_prev = o;
                let b = &j.inertia;
                let (c, ic) = (r * b.com, r * b.inertia * r.transpose());
                let vc = vo + w.cross(&c);
                t += 0.5 * b.mass * vc.norm_squared() + 0.5 * w.dot(&(ic * w)) + 0.5 * j.armature * qd[i] * qd[i];
            }
            let ta = 0.5 * qd.dot(&(a * qd));
            assert!((t - ta).abs() <= 1e-12 * ta.max(1.0), "{t} vs {ta}");
        }
    }
}

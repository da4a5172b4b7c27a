//! What every controller computes at a state ([`TickData`]: kinematics, task Jacobian, pose
//! error, `ẍ*`, the velocity command and, at the [`JointDynamics`] level the torque controllers
//! fill, `A` and `b + g`), and the operational space of a possibly collapsed task
//! ([`OperationalSpace`], [`operational_space`], [`retained_basis`]); see the module docs of
//! [`crate::control`] for the equations.

use super::{CommandKind, Diagnostics, Gains, Health, JointState, Output, TaskReference, MAX_SINGULARITIES};
use crate::dynamics::{kinematics_and_dynamics_into, tick_kinematics_into};
use crate::kinematics::{bias_acceleration, Kinematics, Point};
use crate::linalg::{gram, SmallCholesky};
use crate::model::Model;
use crate::singularity::{task_jacobian_into, TaskJacobian};
use crate::spatial::{orientation_error, JMat, JVec, Jac, Mat3, Mat6, Vec3, Vec6, MAX_DOF};
use nalgebra::SMatrix;

/// `n × 6` matrix (e.g. `A⁻¹ J_Cᵀ`).
pub type JacT = SMatrix<f64, MAX_DOF, 6>;

/// Quantities a controller needs at a state, computed once per tick: the kinematic part every
/// controller reads (forward kinematics, task Jacobian, pose error, velocity command, task
/// velocity, reference), and the dynamics of its [`Level`] `D`:
///
/// * [`JointDynamics`] (the default, `TickData` alone): also `A(q)`, `b + g + B q̇`, `J̇ q̇` and
///   `ẍ*`, for the torque controllers ([`TickData::inertia`], [`TickData::nle`],
///   [`TickData::jdot_qd`], [`TickData::xdd_star`]);
/// * [`KinematicOnly`]: nothing more, for the velocity-level controllers (`sr-rmrc`,
///   `dls-rmrc`), whose commands read neither the dynamics nor the task acceleration: their
///   ticks skip the CRBA, the RNEA and the `J̇ q̇` recursion.
///
/// `inertia()`, `nle()`, `jdot_qd()` and `xdd_star()` exist only on a `TickData<JointDynamics>`,
/// whose `fill` computes them with the rest; code that reads them cannot be given a `TickData`
/// without them.
#[derive(Debug, Clone, Copy)]
pub struct TickData<D: Level = JointDynamics> {
    /// Forward kinematics.
    pub(crate) kin: Kinematics,
    /// Task Jacobian (packed task rows).
    pub(crate) task: TaskJacobian,
    /// Pose error `[p_d − p; δΦ]` (base frame, all six rows).
    pub(crate) error: Vec6,
    /// Commanded velocity `ẋ_d + (K_p/K_v) e` (base frame, all six rows).
    pub(crate) velocity_command: Vec6,
    /// Measured task velocity `J q̇` (base frame, all six rows).
    pub(crate) xd: Vec6,
    /// The reference the commands were computed from (after any workspace limit).
    pub(crate) reference: TaskReference,
    /// The joint-space dynamics of the level (none for [`KinematicOnly`]).
    pub(crate) dynamics: D,
}

/// How much of the model's dynamics a [`TickData`] holds and [`TickData::fill`] computes:
/// [`JointDynamics`] or [`KinematicOnly`] (sealed: these two are all).
pub trait Level: sealed::Sealed + std::fmt::Debug + Clone + Copy + Default {}

mod sealed {
    use crate::control::JointState;
    use crate::kinematics::Kinematics;
    use crate::model::Model;

    pub trait Sealed {
        /// Fills `kin` with the forward kinematics at `state.q` and `self` with the level's
        /// joint-space dynamics at `state`.
        fn fill_model(&mut self, model: &Model, state: &JointState, kin: &mut Kinematics);
        /// Fills the level's task-acceleration terms at `state` (`J̇ q̇` of the task rows), after
        /// the forward kinematics and the task Jacobian.
        fn fill_task_bias(&mut self, model: &Model, kin: &Kinematics, qd: &crate::spatial::JVec, task: &crate::singularity::TaskJacobian);
        /// Sets the level's commanded task acceleration from the base-frame `ẍ*` (all six rows).
        fn set_task_accel(&mut self, xdd: &crate::spatial::Vec6, task: &crate::singularity::TaskJacobian);
    }
}

/// The [`Level`] of a velocity-level tick: no joint-space dynamics; [`TickData::fill`] computes
/// the kinematic part alone (its forward kinematics bit for bit those of a [`JointDynamics`]
/// fill), without the CRBA and the RNEA.
#[derive(Debug, Clone, Copy, Default)]
pub struct KinematicOnly;

impl sealed::Sealed for KinematicOnly {
    #[inline(always)]
    fn fill_model(&mut self, model: &Model, state: &JointState, kin: &mut Kinematics) {
        tick_kinematics_into(model, &state.q, kin);
    }
    #[inline(always)]
    fn fill_task_bias(&mut self, _: &Model, _: &Kinematics, _: &JVec, _: &TaskJacobian) {}
    #[inline(always)]
    fn set_task_accel(&mut self, _: &Vec6, _: &TaskJacobian) {}
}

impl Level for KinematicOnly {}

/// The [`Level`] of a torque tick: the joint-space dynamics at the tick's state, `A(q)` (CRBA)
/// and `b + g + B q̇` (RNEA and the model's viscous friction), which [`TickData::fill`] computes
/// from the same relative joint transforms as the forward kinematics
/// ([`crate::dynamics::kinematics_and_dynamics`]).
#[derive(Debug, Clone, Copy)]
pub struct JointDynamics {
    /// Joint-space inertia `A` (padded with identity).
    pub(crate) a: JMat,
    /// `b + g + B q̇` (less the observer's estimate once corrected).
    pub(crate) nle: JVec,
    /// `J̇ q̇` in packed task coordinates.
    pub(crate) jdot_qd: Vec6,
    /// `ẍ*` in packed task coordinates.
    pub(crate) xdd_star: Vec6,
}

impl Default for JointDynamics {
    /// `A = I`, `b + g = 0`, `J̇ q̇ = ẍ* = 0`, to be filled by [`TickData::fill`].
    fn default() -> Self {
        JointDynamics { a: JMat::identity(), nle: JVec::zeros(), jdot_qd: Vec6::zeros(), xdd_star: Vec6::zeros() }
    }
}

impl sealed::Sealed for JointDynamics {
    #[inline(always)]
    fn fill_model(&mut self, model: &Model, state: &JointState, kin: &mut Kinematics) {
        kinematics_and_dynamics_into(model, &state.q, &state.qd, kin, &mut self.a, &mut self.nle);
        self.nle += model.friction_torque(&state.qd);
    }
    #[inline(always)]
    fn fill_task_bias(&mut self, model: &Model, kin: &Kinematics, qd: &JVec, task: &TaskJacobian) {
        self.jdot_qd = task.pack(&bias_acceleration(model, kin, qd, &Point::control_point(model)));
    }
    #[inline(always)]
    fn set_task_accel(&mut self, xdd: &Vec6, task: &TaskJacobian) {
        self.xdd_star = task.pack(xdd);
    }
}

impl Level for JointDynamics {}

/// Computes [`TickData`] with the joint-space dynamics ([`JointDynamics`]).
///
/// ```
/// use sroc::control::{tick_data, Gains, JointState, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let mut r = TaskReference::hold(&puma, &q);
/// r.position.x += 0.01; // 1 cm ahead along base x
/// let td = tick_data(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &r, &Gains::default());
/// assert!((td.error()[0] - 0.01).abs() < 1e-12);
/// assert!((td.xdd_star()[0] - 400.0 * 0.01).abs() < 1e-9); // ẍ* = K_p e at rest
/// ```
pub fn tick_data(model: &Model, state: &JointState, reference: &TaskReference, gains: &Gains) -> TickData {
    let mut td = TickData::default();
    td.fill(model, state, reference, gains);
    td
}

impl<D: Level> Default for TickData<D> {
    /// An empty value (no joints) to be filled by [`TickData::fill`].
    fn default() -> Self {
        TickData {
            kin: Kinematics::empty(),
            task: TaskJacobian { m: 0, rows: [0; 6], j: Jac::zeros(), full: Jac::zeros() },
            error: Vec6::zeros(),
            velocity_command: Vec6::zeros(),
            xd: Vec6::zeros(),
            reference: TaskReference::at(Vec3::zeros(), Mat3::identity()),
            dynamics: D::default(),
        }
    }
}

impl<D: Level> TickData<D> {
    /// Forward kinematics at the measured `q`.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }
    /// The task Jacobian (packed task rows).
    pub fn task(&self) -> &TaskJacobian {
        &self.task
    }
    /// Pose error `[p_d − p; δΦ]` (base frame, all six rows).
    pub fn error(&self) -> &Vec6 {
        &self.error
    }
    /// Commanded velocity `ẋ_d + (K_p/K_v) e` (base frame, all six rows).
    pub fn velocity_command(&self) -> &Vec6 {
        &self.velocity_command
    }
    /// Measured task velocity `J q̇` (base frame, all six rows).
    pub fn task_velocity(&self) -> &Vec6 {
        &self.xd
    }
    /// The reference the commands were computed from (after any workspace limit).
    pub fn reference(&self) -> &TaskReference {
        &self.reference
    }
}

impl TickData<JointDynamics> {
    /// `J̇ q̇` in packed task coordinates.
    pub fn jdot_qd(&self) -> &Vec6 {
        &self.dynamics.jdot_qd
    }
    /// `ẍ* = ẍ_d + K_v (ẋ_d − ẋ) + K_p e` in packed task coordinates.
    pub fn xdd_star(&self) -> &Vec6 {
        &self.dynamics.xdd_star
    }
    /// Joint-space inertia `A(q)` (padded with identity past `n`).
    pub fn inertia(&self) -> &JMat {
        &self.dynamics.a
    }
    /// `b + g + B q̇`: Coriolis, centrifugal and gravity torques, and the model's viscous
    /// friction ([`Model::friction_torque`], zero where the model has none), so that the model
    /// arm obeys `A q̈ + nle = τ`.
    pub fn nle(&self) -> &JVec {
        &self.dynamics.nle
    }
}

impl<D: Level> TickData<D> {
    /// [`tick_data`] in place: controllers keep one `TickData` as their workspace, so the tick
    /// writes its intermediate results where they stay instead of moving kilobytes around.
    ///
    /// Computes, at every level, the forward kinematics at `state.q`, the task Jacobian, the task
    /// velocity `J q̇`, the pose error, `J̇ q̇`, the reference, `ẍ*` and the velocity command;
    /// with [`JointDynamics`] also `A(q)` and `b + g + B q̇` (from the same relative joint
    /// transforms), with [`KinematicOnly`] nothing more (no CRBA, no RNEA).
    ///
    /// ```
    /// use sroc::control::{tick_data, Gains, JointState, KinematicOnly, TaskReference, TickData};
    /// let puma = sroc::model::robots::puma560();
    /// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
    /// let qd = puma.joint_vector("qd", &[0.5, -0.2, 0.1, 0.0, 1.0, 0.3]).unwrap();
    /// let (state, r) = (JointState { q, qd }, TaskReference::hold(&puma, &q));
    /// let mut td = TickData::<KinematicOnly>::default();
    /// td.fill(&puma, &state, &r, &Gains::default());
    /// // The same kinematic part as with the dynamics, to the bit.
    /// let full = tick_data(&puma, &state, &r, &Gains::default());
    /// assert_eq!(td.task().j, full.task().j);
    /// assert_eq!(td.velocity_command(), full.velocity_command());
    /// ```
    pub fn fill(&mut self, model: &Model, state: &JointState, reference: &TaskReference, gains: &Gains) {
        self.dynamics.fill_model(model, state, &mut self.kin);
        let pt = Point::control_point(model);
        let (r, p) = self.kin.point_frame(model, &pt);
        task_jacobian_into(model, &self.kin, &mut self.task);
        self.xd = self.task.full * state.qd;
        let dphi = orientation_error(&r, &reference.rotation);
        let dp = reference.position - p;
        self.error = Vec6::new(dp.x, dp.y, dp.z, dphi.x, dphi.y, dphi.z);
        self.dynamics.fill_task_bias(model, &self.kin, &state.qd, &self.task);
        self.reference = *reference;
        self.command(gains);
    }
}

impl<D: Level> TickData<D> {
    /// (Re)computes `ẍ*` and the velocity command from `error`, `reference` and `xd`.
    pub(crate) fn command(&mut self, gains: &Gains) {
        let r = &self.reference;
        let xdd = r.accel + gains.kv.component_mul(&(r.twist - self.xd)) + gains.kp.component_mul(&self.error);
        self.dynamics.set_task_accel(&xdd, &self.task);
        let mut vel = r.twist;
        for k in 0..6 {
            vel[k] += gains.kp[k] / gains.kv[k].max(1e-9) * self.error[k];
        }
        self.velocity_command = vel;
    }
}

/// Operational-space quantities of a (possibly collapsed) task: `J_C = Sᵀ J`, the Cholesky factor
/// of `Λ_C⁻¹ = J_C A⁻¹ J_Cᵀ` (`Λ_C` itself is never formed in a tick), its condition estimate, and
/// of the null space what its [`Projection`] `P` holds:
///
/// * [`NullSpace`] (the default): `A⁻¹ J_Cᵀ`, what projects into the null space, `N_Cᵀ τ₀ =
///   τ₀ − J_Cᵀ Λ_C (A⁻¹ J_Cᵀ)ᵀ τ₀` ([`OperationalSpace::project_null`]);
/// * [`TaskOnly`]: nothing, for the ticks that read only the task torque `J_Cᵀ Λ_C Sᵀ (ẍ* − J̇ q̇)`
///   and the condition (`osc`, `osc-dls`, and `sr-osc` outside every region with no null-space
///   objective): they skip the backward substitution `A⁻¹ J_Cᵀ = L⁻ᵀ (L⁻¹ J_Cᵀ)`.
#[derive(Debug, Clone, Copy)]
pub struct OperationalSpace<P: Projection = NullSpace> {
    /// Retained task rank `r`.
    pub(crate) r: usize,
    /// Retained basis `S` (first `r` columns, packed task coordinates).
    pub(crate) s: Mat6,
    /// Whether `S` is the identity on the whole task (nothing removed).
    pub(crate) basis: Basis,
    /// `J_C` (first `r` rows).
    pub(crate) jc: Jac,
    /// What the space holds of its null space.
    pub(crate) null: P,
    /// Cholesky factor of `Λ_C⁻¹ (+ λ² I)`, when it exists.
    pub(crate) lambda_inv: Option<SmallCholesky<6>>,
    /// Condition estimate of `Λ_C⁻¹`.
    pub(crate) condition: f64,
    /// Whether `Λ_C⁻¹ + λ² I` was factorised.
    pub(crate) ok: bool,
    /// `tr(Λ_C⁻¹)` (undamped).
    pub(crate) trace: f64,
}

/// The retained basis `S` of an [`OperationalSpace`]: the identity on the whole task (nothing
/// removed: `J_C = J`, `Sᵀ x = x`, no product formed), or a collapsed one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Basis {
    /// `S = I`, `r = m`.
    Whole,
    /// Anything else.
    Retained,
}

/// What an [`OperationalSpace`] holds of its null space: [`NullSpace`] or [`TaskOnly`] (sealed:
/// these two are all).
pub trait Projection: projection::Sealed + std::fmt::Debug + Clone + Copy + Default {}

mod projection {
    use super::JacT;
    use crate::linalg::SmallCholesky;
    use crate::spatial::MAX_DOF;

    pub trait Sealed {
        /// Fills the null-space part from the tick's factor `A = L Lᵀ` and `Y = L⁻¹ J_Cᵀ`
        /// (`r` columns).
        fn fill_null(&mut self, chol_a: &SmallCholesky<MAX_DOF>, y: &JacT, r: usize);
    }
}

/// The [`Projection`] of the spaces whose null space is read (`sr-osc`'s inside a region, or with
/// a null-space objective): `A⁻¹ J_Cᵀ = L⁻ᵀ Y` (first `r` columns), with `A = L Lᵀ`,
/// `Y = L⁻¹ J_Cᵀ`, for [`OperationalSpace::project_null`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullSpace {
    a_inv_jct: JacT,
}

impl Default for NullSpace {
    /// `A⁻¹ J_Cᵀ = 0`, to be filled.
    fn default() -> Self {
        NullSpace { a_inv_jct: JacT::zeros() }
    }
}

impl projection::Sealed for NullSpace {
    #[inline(always)]
    fn fill_null(&mut self, chol_a: &SmallCholesky<MAX_DOF>, y: &JacT, r: usize) {
        self.a_inv_jct = chol_a.backward_columns(y, r);
    }
}

impl Projection for NullSpace {}

/// The [`Projection`] of the spaces whose null space is never read: nothing is computed for it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TaskOnly;

impl projection::Sealed for TaskOnly {
    #[inline(always)]
    fn fill_null(&mut self, _: &SmallCholesky<MAX_DOF>, _: &JacT, _: usize) {}
}

impl Projection for TaskOnly {}

impl<P: Projection> OperationalSpace<P> {
    /// `Λ_C` (top-left `r × r`, identity beyond; zero if not factorised).
    pub fn lambda(&self) -> Mat6 {
        self.lambda_inv.map_or(Mat6::zeros(), |c| c.inverse())
    }
    /// `Λ_C f` for a task-space vector (first `r` entries).
    pub fn apply_lambda(&self, f: &Vec6) -> Vec6 {
        match &self.lambda_inv {
            Some(c) => self.mask(&c.solve(f)),
            None => Vec6::zeros(),
        }
    }
    /// `Λ_C f` without zeroing the entries past `r` (those of `f` pass through the solve).
    fn apply_lambda_unmasked(&self, f: &Vec6) -> Vec6 {
        match &self.lambda_inv {
            Some(c) => c.solve(f),
            None => Vec6::zeros(),
        }
    }
    fn mask(&self, f: &Vec6) -> Vec6 {
        let mut out = *f;
        for k in self.r..6 {
            out[k] = 0.0;
        }
        out
    }
}

impl OperationalSpace<NullSpace> {
    /// `J̄_C = A⁻¹ J_Cᵀ Λ_C`, the dynamically consistent generalised inverse.
    pub fn jbar(&self) -> JacT {
        let mut l = self.lambda();
        for k in self.r..6 {
            l[(k, k)] = 0.0;
        }
        self.null.a_inv_jct * l
    }
    /// `N_Cᵀ τ₀ = τ₀ − J_Cᵀ Λ_C (A⁻¹ J_Cᵀ)ᵀ τ₀`.
    pub fn project_null(&self, tau0: &JVec) -> JVec {
        let f = self.apply_lambda(&(self.null.a_inv_jct.transpose() * tau0));
        tau0 - self.jc.transpose() * f
    }
    /// The full `N_Cᵀ` matrix (for tests and diagnostics).
    pub fn null_projector_t(&self) -> JMat {
        JMat::identity() - self.jc.transpose() * self.jbar().transpose()
    }
    /// `A⁻¹ J_Cᵀ` (first `r` columns).
    pub fn a_inv_jct(&self) -> &JacT {
        &self.null.a_inv_jct
    }
}

impl<P: Projection> OperationalSpace<P> {
    /// Retained task rank `r`.
    pub fn rank(&self) -> usize {
        self.r
    }
    /// Retained basis `S` (first `r` columns, packed task coordinates).
    pub fn basis(&self) -> &Mat6 {
        &self.s
    }
    /// `J_C = Sᵀ J` (first `r` rows).
    pub fn jc(&self) -> &Jac {
        &self.jc
    }
    /// Condition estimate of `Λ_C⁻¹` (`∞` if not factorised).
    pub fn condition(&self) -> f64 {
        self.condition
    }
    /// Whether `Λ_C⁻¹ (+ λ² I)` was factorised (otherwise every product with `Λ_C` is zero).
    pub fn is_factorised(&self) -> bool {
        self.ok
    }
}

/// Orthonormal basis of the task directions retained after removing `removed` (packed task
/// coordinates, `m` used), by Householder QR of the removed directions: with `Q = H₁ ⋯ H_d`
/// reflecting them onto the first `d` axes, the last `m − d` columns of `Q` span their orthogonal
/// complement. Directions (numerically) spanned by earlier ones are skipped. Returns `(S, r)`;
/// with nothing removed, `S = I`.
///
/// ```
/// use sroc::{control::retained_basis, spatial::Vec6};
/// let lost = Vec6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0); // rotation about x lost
/// let (s, r) = retained_basis(6, &[lost]);
/// assert_eq!(r, 5);
/// let s5 = s.fixed_view::<6, 5>(0, 0);
/// assert!((s5.transpose() * lost).norm() < 1e-15);
/// assert!((s5.transpose() * s5 - nalgebra::Matrix5::identity()).norm() < 1e-14);
/// ```
#[inline]
pub fn retained_basis(m: usize, removed: &[Vec6]) -> (Mat6, usize) {
    let m = m.min(6);
    if removed.is_empty() {
        return (Mat6::identity(), m);
    }
    let mut h = [Vec6::zeros(); 6];
    let mut d = 0;
    for v in removed {
        if d == m {
            break;
        }
        // Apply the reflectors found so far, then reflect rows d.. onto axis d.
        let mut x = *v;
        for hk in h.iter().take(d) {
            x -= hk * (2.0 * hk.dot(&x));
        }
        let mut tail = 0.0;
        for i in d..m {
            tail += x[i] * x[i];
        }
        let norm = tail.sqrt();
        if norm < 1e-6 * v.norm().max(f64::MIN_POSITIVE) {
            continue;
        }
        let mut w = Vec6::zeros();
        for i in d..m {
            w[i] = x[i];
        }
        w[d] += if x[d] >= 0.0 { norm } else { -norm };
        let wn = w.norm();
        h[d] = w / wn;
        d += 1;
    }
    let r = m - d;
    let mut s = Mat6::zeros();
    if d == 1 {
        // One reflector (one direction removed, the common case): column `c` is
        // `e_{1+c} − h (2 h_{1+c})`, the same operations as the general loop below (`h · e_j` is
        // `h_j` exactly), written without the vector temporaries.
        let h0 = &h[0];
        for c in 0..r {
            let f = 2.0 * h0[1 + c];
            for i in 0..6 {
                let e = if i == 1 + c { 1.0 } else { 0.0 };
                s[(i, c)] = e - h0[i] * f;
            }
        }
        return (s, r);
    }
    for c in 0..r {
        let mut x = Vec6::zeros();
        x[d + c] = 1.0;
        for hk in h.iter().take(d).rev() {
            x -= hk * (2.0 * hk.dot(&x));
        }
        s.set_column(c, &x);
    }
    (s, r)
}

/// Builds the operational space of the task retained by basis `s` (`r` columns), with damping
/// `λ²` added to `Λ_C⁻¹` (0 for the exact formulation). `chol_a` factors the joint-space inertia.
///
/// ```
/// use sroc::control::*;
/// use sroc::linalg::SmallCholesky;
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let td = tick_data(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q), &Gains::default());
/// let chol = SmallCholesky::factor(td.inertia(), 6).unwrap();
/// let (s, r) = retained_basis(6, &[]);
/// let os = operational_space(&td, &chol, &s, r, 0.0);
/// // Λ = (J A⁻¹ Jᵀ)⁻¹: Λ (J A⁻¹ Jᵀ) = I.
/// let a_inv = td.inertia().try_inverse().unwrap();
/// let linv = os.jc() * a_inv * os.jc().transpose();
/// assert!((os.lambda() * linv - sroc::spatial::Mat6::identity()).norm() < 1e-9);
/// ```
pub fn operational_space(td: &TickData, chol_a: &SmallCholesky<MAX_DOF>, s: &Mat6, r: usize, damping_sq: f64) -> OperationalSpace {
    let mut os = OperationalSpace::default();
    operational_space_into(&mut os, td, chol_a, s, r, damping_sq);
    os
}

impl<P: Projection> Default for OperationalSpace<P> {
    /// An empty space (rank 0), to be filled by [`operational_space_into`].
    fn default() -> Self {
        OperationalSpace {
            r: 0,
            s: Mat6::identity(),
            basis: Basis::Whole,
            jc: Jac::zeros(),
            null: P::default(),
            lambda_inv: None,
            condition: 1.0,
            ok: false,
            trace: 0.0,
        }
    }
}

/// [`operational_space`] written into an existing value (a controller's workspace), of either
/// [`Projection`].
///
/// With `A = L Lᵀ` (`chol_a`) and `Y = L⁻¹ J_Cᵀ`: `Λ_C⁻¹ = Yᵀ Y (+ λ² I)`, factorised for `Λ_C`
/// (its condition estimate from that factor); for a [`NullSpace`] also `A⁻¹ J_Cᵀ = L⁻ᵀ Y`,
/// which a [`TaskOnly`] space skips.
pub fn operational_space_into<P: Projection>(
    os: &mut OperationalSpace<P>,
    td: &TickData,
    chol_a: &SmallCholesky<MAX_DOF>,
    s: &Mat6,
    r: usize,
    damping_sq: f64,
) {
    let m = td.task.m;
    os.r = r;
    os.s = *s;
    os.basis = if r == m && s.as_slice() == Mat6::identity().as_slice() { Basis::Whole } else { Basis::Retained };
    // S has zero columns past r and the packed J zero rows past m, so J_C = Sᵀ J is exact as
    // one fixed-size product (rows past r zero).
    os.jc = match os.basis {
        Basis::Whole => td.task.j,
        Basis::Retained => s.tr_mul(&td.task.j),
    };
    // With A = L Lᵀ and Y = L⁻¹ J_Cᵀ: Λ_C⁻¹ = Yᵀ Y and A⁻¹ J_Cᵀ = L⁻ᵀ Y.
    let y = chol_a.forward_columns_of_transpose(&os.jc);
    // Bit for bit `y.tr_mul(&y)`, from the lower triangle.
    let mut linv = gram(&y);
    for i in 0..r.min(6) {
        linv[(i, i)] += damping_sq;
    }
    os.lambda_inv = SmallCholesky::factor(&linv, r);
    os.condition = os.lambda_inv.as_ref().map_or(f64::INFINITY, |c| c.condition_estimate());
    os.ok = os.lambda_inv.is_some();
    os.trace = (0..r.min(6)).map(|i| linv[(i, i)]).sum();
    os.null.fill_null(chol_a, &y, r);
}

/// Largest condition (estimate) of `Λ_C⁻¹` the singularity-robust controllers accept before
/// regularising it.
pub const CONDITION_LIMIT: f64 = 1e8;

/// [`operational_space_into`] with `Λ_C⁻¹` kept well conditioned whatever the retained task:
/// where it cannot be factorised or its condition estimate exceeds [`CONDITION_LIMIT`] (a
/// direction the retained task cannot carry, e.g. more simultaneous singularities than the
/// catalog's directions account for), it is regularised as `Λ_C⁻¹ + λ² I` with
/// `λ² = tr(Λ_C⁻¹) / CONDITION_LIMIT`, which bounds its condition by `1 + CONDITION_LIMIT`
/// (its largest eigenvalue is at most the trace; Tikhonov). Returns whether it regularised.
pub(crate) fn operational_space_conditioned<P: Projection>(
    os: &mut OperationalSpace<P>,
    td: &TickData,
    chol_a: &SmallCholesky<MAX_DOF>,
    s: &Mat6,
    r: usize,
) -> bool {
    operational_space_into(os, td, chol_a, s, r, 0.0);
    if r == 0 || (os.ok && os.condition <= CONDITION_LIMIT) {
        return false;
    }
    let lambda_sq = os.trace.max(f64::MIN_POSITIVE) / CONDITION_LIMIT;
    operational_space_into(os, td, chol_a, s, r, lambda_sq);
    true
}

/// The Cholesky factor of the tick's `A` (`None`: not positive definite), computed once per
/// torque tick and shared by its command and its [`super::hold::Compensation::finish`].
pub(crate) fn factor_a(td: &TickData, n: usize) -> Option<SmallCholesky<MAX_DOF>> {
    SmallCholesky::factor(&td.dynamics.a, n)
}

/// `J_Cᵀ Λ_C Sᵀ (ẍ* − J̇q̇)`: the task torque of an operational space.
pub(crate) fn task_torque<P: Projection>(td: &TickData, os: &OperationalSpace<P>) -> TaskTorque {
    let jct = os.jc.transpose();
    // With the whole task `Sᵀ x = x` (and `Λ_C f` needs no mask: `r = m`, packed entries past `m`
    // are zero).
    let (accel, bias) = match os.basis {
        Basis::Whole => (os.apply_lambda_unmasked(&td.dynamics.xdd_star), os.apply_lambda_unmasked(&td.dynamics.jdot_qd)),
        Basis::Retained => (os.apply_lambda(&os.s.tr_mul(&td.dynamics.xdd_star)), os.apply_lambda(&os.s.tr_mul(&td.dynamics.jdot_qd))),
    };
    TaskTorque { accel: jct * accel, bias: -(jct * bias) }
}

/// The two parts of the task torque `J_Cᵀ Λ_C Sᵀ (ẍ* − J̇ q̇)`: the one the command bound may
/// scale (the commanded acceleration `ẍ*`) and the velocity-product compensation it keeps, so
/// that a scaled command gives the task acceleration `α ẍ*`, along `ẍ*`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TaskTorque {
    /// `J_Cᵀ Λ_C Sᵀ ẍ*`.
    pub(crate) accel: JVec,
    /// `−J_Cᵀ Λ_C Sᵀ J̇ q̇`.
    pub(crate) bias: JVec,
}

impl<D: Level> TickData<D> {
    /// A base-frame 6-vector in packed task coordinates.
    pub fn pack(&self, v: &Vec6) -> Vec6 {
        self.task.pack(v)
    }
}

pub(crate) fn base_diagnostics<D: Level>(td: &TickData<D>) -> Diagnostics {
    Diagnostics {
        active: [false; MAX_SINGULARITIES],
        removed: 0,
        task_rank: td.task.m,
        null_command: JVec::zeros(),
        condition: f64::NAN,
        sigma_min: f64::NAN,
        blend: 1.0,
        task_scale: 1.0,
        null_scale: 1.0,
        clamped: false,
        regularised: false,
        limit_scale: 1.0,
        near_limit: false,
        limit_braking: false,
        limit_saturated: false,
        beyond_fold: false,
        position_error: td.error.fixed_rows::<3>(0).into_owned(),
        orientation_error: td.error.fixed_rows::<3>(3).into_owned(),
        disturbance: JVec::zeros(),
        health: Health::Ok,
    }
}

pub(crate) fn health_of(ok: bool, cond: f64) -> Health {
    if !ok {
        Health::Singular
    } else if !(cond < 1e8) {
        Health::IllConditioned
    } else {
        Health::Ok
    }
}

/// Replaces a non-finite command by the fallback and marks the tick singular.
pub(crate) fn finite_or(cmd: JVec, fallback: JVec, d: &mut Diagnostics) -> JVec {
    if cmd.iter().all(|x| x.is_finite()) {
        cmd
    } else {
        d.health = Health::Singular;
        if fallback.iter().all(|x| x.is_finite()) {
            fallback
        } else {
            JVec::zeros()
        }
    }
}

pub(crate) fn torque_output(cmd: JVec, d: Diagnostics) -> Output {
    Output { kind: CommandKind::Torque, command: cmd, diagnostics: d }
}

pub(crate) fn velocity_output(cmd: JVec, d: Diagnostics) -> Output {
    Output { kind: CommandKind::Velocity, command: cmd, diagnostics: d }
}

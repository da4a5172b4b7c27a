//! Task-space controllers: Khatib's operational space formulation (`osc`), its damped variant
//! (`osc-dls`), the paper's singularity-robust algorithm (`sr-osc`, `sr-osc-svd`) and two
//! velocity-level (resolved-rate) controllers for position-controlled arms (`sr-rmrc`,
//! `dls-rmrc`). `algorithm.md` §2–§4.
//!
//! # The control law (all controllers)
//!
//! Task error `e = [p_d − p; δΦ]` with `δΦ = ½ (n × n_d + o × o_d + a × a_d)` (eq. 25), task
//! velocity `ẋ = J q̇`, and the commanded task acceleration
//! `ẍ* = ẍ_d + K_v (ẋ_d − ẋ) + K_p e` (per-axis diagonal gains, base-frame axes). Only the
//! model's task rows ([`crate::model::TaskAxes`]) are controlled.
//!
//! # Operational space formulation (eq. 9–12), with a collapsed task
//!
//! With an orthonormal basis `S` of the retained task directions (all of them outside a
//! singular region; the complement of the lost directions inside), `J_C = Sᵀ J`:
//! `Λ_C = (J_C A⁻¹ J_Cᵀ)⁻¹`, `J̄_C = A⁻¹ J_Cᵀ Λ_C`, `N_Cᵀ = I − J_Cᵀ J̄_Cᵀ`, and
//!
//! `τ = J_Cᵀ Λ_C Sᵀ(ẍ* − J̇ q̇) + b + g + N_Cᵀ τ₀`.
//!
//! This equals the paper's `J_Cᵀ (Λ_C ẍ*_C + μ_C + p_C) + N_Cᵀ τ₀'` with
//! `μ_C = J̄_Cᵀ b − Λ_C J̇_C q̇`, `p_C = J̄_Cᵀ g` and `τ₀' = τ₀ + b + g`: the null-space share of
//! `b + g` is compensated too, so that self-motion is governed by `τ₀` alone rather than by
//! gravity (otherwise the arm sags along its self-motion inside the region).
//!
//! # Null-space torque (eq. 13–15)
//!
//! `τ₀ = −A (∇v₀ + D q̇)` (joint damping `D` included, §5), summed over the active
//! singularities:
//! * type I: `v₀ = ½ k_N ((s − s_t)/|∇s|)²` (the joint-space distance to the level set
//!   `s = s_t`, with `∇v₀ = k_N (s − s_t) ∇s/|∇s|²`), `s_t = ±s₀` on the side the arm came from:
//!   drives `s` back to the region boundary (with [`WorkspaceLimit`] this realises the software
//!   workspace limit `|s| ≥ s₀` of boundary singularities, eq. 16);
//! * type II: `v₀ = ½ k_N (φ − π/2)²`, `φ ∈ [0, π/2]` the angle between the lost direction
//!   `d_S` and the commanded motion `f = ẋ_d + (K_p/K_v) e` (its angular part for a rotational
//!   lost direction, linear otherwise), gradient through the associated joint `q_S` only:
//!   `∂φ/∂q_S = −(f̂ · ∂d_S/∂q_S)/sin φ`. At `φ = 0` (the paper's experiment, where the gradient of
//!   `½ (fᵀ d_S)²` vanishes) the rule is `∂φ/∂q_S = |(∂d_S/∂q_S)⊥f̂|`: turn in the positive sense
//!   of `q_S`.
//!
//! # The region boundary ([`Transition`])
//!
//! * `Switch`: the paper's hard switch at `|s_k| = s0_k`.
//! * `Blend { inner }`: continuous by construction. With `β_k = smoothstep((|s_k| − inner·s0_k)
//!   / ((1 − inner) s0_k))` (`β = 1` outside the region, `0` deep inside), the torque is the
//!   multilinear blend over the subsets `R` of blending singularities,
//!   `τ = Σ_R Π_{k∈R}(1−β_k) Π_{k∉R} β_k · τ(R removed)`, and `τ₀` of singularity `k` is weighted by
//!   `1 − β_k`. Every term is finite in the band (`|s_k| ≥ inner·s0_k > 0`) and the weights are
//!   C¹ in `q`, so `τ(q)` is continuous across the region boundary.

use crate::dynamics::kinematics_and_dynamics_into;
use crate::kinematics::{bias_acceleration, forward_kinematics, Kinematics, Point};
use crate::linalg::SmallCholesky;
use crate::linalg::{svd, Svd};
use crate::model::{LostDirection, Model, SingularityType, MAX_SINGULARITIES};
use crate::singularity::{direction_base, measure_gradient, singular_value_gradient, task_jacobian, TaskJacobian};
use crate::spatial::{orientation_error, JMat, JVec, Jac, Mat3, Mat6, Vec3, Vec6, MAX_DOF};
use nalgebra::SMatrix;

/// `n × 6` matrix (e.g. `A⁻¹ J_Cᵀ`).
pub type JacT = SMatrix<f64, MAX_DOF, 6>;

/// Measured joint state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Positions (rad, m).
    pub q: JVec,
    /// Velocities (rad/s, m/s).
    pub qd: JVec,
}

/// Desired motion of the control point, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskReference {
    /// Desired position `p_d` (m).
    pub position: Vec3,
    /// Desired orientation `R_d`.
    pub rotation: Mat3,
    /// Desired twist `ẋ_d = [v; ω]` (m/s, rad/s).
    pub twist: Vec6,
    /// Desired acceleration `ẍ_d` (m/s², rad/s²).
    pub accel: Vec6,
}

impl TaskReference {
    /// Hold the current pose of the control point (zero twist and acceleration).
    pub fn hold(model: &Model, q: &JVec) -> Self {
        let (r, p) = forward_kinematics(model, q).point_frame(model, &Point::control_point(model));
        TaskReference { position: p, rotation: r, twist: Vec6::zeros(), accel: Vec6::zeros() }
    }
}

/// Per-axis task gains (base-frame axes, `[linear; angular]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Stiffness `K_p` (1/s²).
    pub kp: Vec6,
    /// Damping `K_v` (1/s).
    pub kv: Vec6,
}

impl Default for Gains {
    /// `K_p = 400 /s²`, `K_v = 40 /s` on every axis (critically damped, 20 rad/s bandwidth).
    fn default() -> Self {
        Gains { kp: Vec6::repeat(400.0), kv: Vec6::repeat(40.0) }
    }
}

/// What a controller's command is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Joint torques (N·m).
    Torque,
    /// Joint velocities (rad/s), for position-controlled arms.
    Velocity,
}

/// Health of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Health {
    /// Well conditioned.
    Ok,
    /// `Λ⁻¹` (or `J Jᵀ`) is ill-conditioned (condition number above 1e8): the command is large
    /// and unreliable.
    IllConditioned,
    /// `Λ⁻¹` could not be factorised: the command falls back to `b + g` (or zero velocity).
    Singular,
}

/// Diagnostics of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics {
    /// Which declared singularities are active (`|s_k| ≤ s0_k`), by catalog index.
    pub active: [bool; MAX_SINGULARITIES],
    /// Number of task directions removed (largest weight term).
    pub removed: usize,
    /// Task rank used (`m − removed`).
    pub task_rank: usize,
    /// Null-space torque `N_Cᵀ τ₀` applied (N·m; or null-space velocity for velocity control).
    pub null_torque: JVec,
    /// Condition number estimate of `Λ⁻¹` (or `J Jᵀ`).
    pub lambda_condition: f64,
    /// Smallest singular value of the task Jacobian (computed by controllers that need it,
    /// else `NaN`).
    pub sigma_min: f64,
    /// Blend weight of the fully controlled term (1 outside every region).
    pub blend: f64,
    /// Position error `p_d − p` (m).
    pub position_error: Vec3,
    /// Orientation error `δΦ` (eq. 25).
    pub orientation_error: Vec3,
    /// Health.
    pub health: Health,
}

/// Output of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Torque or velocity.
    pub kind: CommandKind,
    /// The command, one entry per joint (entries `≥ n` zero). Always finite.
    pub command: JVec,
    /// Diagnostics.
    pub diagnostics: Diagnostics,
}

/// A task-space controller. One `tick` per control period; implementations never allocate and
/// never return non-finite commands for finite inputs.
///
/// ```
/// use sroc::control::{by_name, JointState, TaskReference, NAMES};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let state = JointState { q, qd: sroc::JVec::zeros() };
/// let reference = TaskReference::hold(&puma, &q);
/// for name in NAMES {
///     let mut c = by_name(name).unwrap();
///     let out = c.tick(&puma, &state, &reference);
///     assert!(out.command.iter().all(|x| x.is_finite()), "{name}");
/// }
/// ```
pub trait Controller {
    /// Name as used by the CLI and scenario files.
    fn name(&self) -> &'static str;
    /// Computes the command for the measured state and the reference.
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output;
}

/// Quantities every controller needs at a state, computed once per tick.
#[derive(Debug, Clone, Copy)]
pub struct TickData {
    /// Forward kinematics.
    pub kin: Kinematics,
    /// Task Jacobian (packed task rows).
    pub task: TaskJacobian,
    /// `J̇ q̇` in packed task coordinates.
    pub jdot_qd: Vec6,
    /// Joint-space inertia `A` (padded with identity).
    pub a: JMat,
    /// `b + g`.
    pub nle: JVec,
    /// Pose error `[p_d − p; δΦ]` (base frame, all six rows).
    pub error: Vec6,
    /// `ẍ*` in packed task coordinates.
    pub xdd_star: Vec6,
    /// Commanded velocity `ẋ_d + (K_p/K_v) e` (base frame, all six rows).
    pub velocity_command: Vec6,
    /// Measured task velocity `J q̇` (base frame, all six rows).
    pub xd: Vec6,
    /// The reference the commands were computed from (after any workspace limit).
    pub reference: TaskReference,
}

/// Computes [`TickData`].
///
/// ```
/// use sroc::control::{tick_data, Gains, JointState, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let mut r = TaskReference::hold(&puma, &q);
/// r.position.x += 0.01; // 1 cm ahead along base x
/// let td = tick_data(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &r, &Gains::default());
/// assert!((td.error[0] - 0.01).abs() < 1e-12);
/// assert!((td.xdd_star[0] - 400.0 * 0.01).abs() < 1e-9); // ẍ* = K_p e at rest
/// ```
pub fn tick_data(model: &Model, state: &JointState, reference: &TaskReference, gains: &Gains) -> TickData {
    let mut td = TickData::default();
    td.fill(model, state, reference, gains);
    td
}

impl Default for TickData {
    /// An empty value (no joints) to be filled by [`TickData::fill`].
    fn default() -> Self {
        TickData {
            kin: Kinematics::empty(),
            task: TaskJacobian { m: 0, rows: [0; 6], j: Jac::zeros(), full: Jac::zeros() },
            jdot_qd: Vec6::zeros(),
            a: JMat::identity(),
            nle: JVec::zeros(),
            error: Vec6::zeros(),
            xdd_star: Vec6::zeros(),
            velocity_command: Vec6::zeros(),
            xd: Vec6::zeros(),
            reference: TaskReference { position: Vec3::zeros(), rotation: Mat3::identity(), twist: Vec6::zeros(), accel: Vec6::zeros() },
        }
    }
}

impl TickData {
    /// [`tick_data`] in place: controllers keep one `TickData` as their workspace, so the tick
    /// writes its intermediate results where they stay instead of moving kilobytes around.
    pub fn fill(&mut self, model: &Model, state: &JointState, reference: &TaskReference, gains: &Gains) {
        kinematics_and_dynamics_into(model, &state.q, &state.qd, &mut self.kin, &mut self.a, &mut self.nle);
        let pt = Point::control_point(model);
        let (r, p) = self.kin.point_frame(model, &pt);
        self.task = task_jacobian(model, &self.kin);
        self.xd = self.task.full * state.qd;
        let dphi = orientation_error(&r, &reference.rotation);
        let dp = reference.position - p;
        self.error = Vec6::new(dp.x, dp.y, dp.z, dphi.x, dphi.y, dphi.z);
        let bias = bias_acceleration(model, &self.kin, &state.qd, &pt);
        self.jdot_qd = Vec6::zeros();
        for k in 0..self.task.m {
            self.jdot_qd[k] = bias[self.task.rows[k]];
        }
        self.reference = *reference;
        self.command(gains);
    }
}

impl TickData {
    /// (Re)computes `ẍ*` and the velocity command from `error`, `reference` and `xd`.
    fn command(&mut self, gains: &Gains) {
        let r = &self.reference;
        let xdd = r.accel + gains.kv.component_mul(&(r.twist - self.xd)) + gains.kp.component_mul(&self.error);
        for k in 0..6 {
            self.xdd_star[k] = if k < self.task.m { xdd[self.task.rows[k]] } else { 0.0 };
        }
        let mut vel = r.twist;
        for k in 0..6 {
            vel[k] += gains.kp[k] / gains.kv[k].max(1e-9) * self.error[k];
        }
        self.velocity_command = vel;
    }
}

/// Operational-space quantities of a (possibly collapsed) task: `J_C = Sᵀ J`, `A⁻¹ J_Cᵀ` and the
/// Cholesky factor of `Λ_C⁻¹ = J_C A⁻¹ J_Cᵀ` (`Λ_C` itself is never formed in a tick).
#[derive(Debug, Clone, Copy)]
pub struct OperationalSpace {
    /// Retained task rank `r`.
    pub r: usize,
    /// Retained basis `S` (first `r` columns, packed task coordinates).
    pub s: Mat6,
    /// `J_C` (first `r` rows).
    pub jc: Jac,
    /// `A⁻¹ J_Cᵀ` (first `r` columns).
    pub a_inv_jct: JacT,
    /// Cholesky factor of `Λ_C⁻¹ (+ λ² I)`, when it exists.
    pub lambda_inv: Option<SmallCholesky<6>>,
    /// Condition estimate of `Λ_C⁻¹`.
    pub condition: f64,
    /// Whether `Λ_C⁻¹ + λ² I` was factorised.
    pub ok: bool,
}

impl OperationalSpace {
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
    /// `J̄_C = A⁻¹ J_Cᵀ Λ_C`, the dynamically consistent generalised inverse.
    pub fn jbar(&self) -> JacT {
        let mut l = self.lambda();
        for k in self.r..6 {
            l[(k, k)] = 0.0;
        }
        self.a_inv_jct * l
    }
    /// `N_Cᵀ τ₀ = τ₀ − J_Cᵀ Λ_C (A⁻¹ J_Cᵀ)ᵀ τ₀`.
    pub fn project_null(&self, tau0: &JVec) -> JVec {
        let f = self.apply_lambda(&(self.a_inv_jct.transpose() * tau0));
        tau0 - self.jc.transpose() * f
    }
    /// The full `N_Cᵀ` matrix (for tests and diagnostics).
    pub fn null_projector_t(&self) -> JMat {
        JMat::identity() - self.jc.transpose() * self.jbar().transpose()
    }
    fn mask(&self, f: &Vec6) -> Vec6 {
        let mut out = *f;
        for k in self.r..6 {
            out[k] = 0.0;
        }
        out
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
/// let chol = SmallCholesky::factor(&td.a, 6).unwrap();
/// let (s, r) = retained_basis(6, &[]);
/// let os = operational_space(&td, &chol, &s, r, 0.0);
/// // Λ = (J A⁻¹ Jᵀ)⁻¹: Λ (J A⁻¹ Jᵀ) = I.
/// let a_inv = td.a.try_inverse().unwrap();
/// let linv = os.jc * a_inv * os.jc.transpose();
/// assert!((os.lambda() * linv - sroc::spatial::Mat6::identity()).norm() < 1e-9);
/// ```
pub fn operational_space(td: &TickData, chol_a: &SmallCholesky<MAX_DOF>, s: &Mat6, r: usize, damping_sq: f64) -> OperationalSpace {
    let mut os = OperationalSpace::default();
    operational_space_into(&mut os, td, chol_a, s, r, damping_sq);
    os
}

impl Default for OperationalSpace {
    /// An empty space (rank 0), to be filled by [`operational_space_into`].
    fn default() -> Self {
        OperationalSpace {
            r: 0,
            s: Mat6::identity(),
            jc: Jac::zeros(),
            a_inv_jct: JacT::zeros(),
            lambda_inv: None,
            condition: 1.0,
            ok: false,
        }
    }
}

/// [`operational_space`] written into an existing value (a controller's workspace).
pub fn operational_space_into(
    os: &mut OperationalSpace,
    td: &TickData,
    chol_a: &SmallCholesky<MAX_DOF>,
    s: &Mat6,
    r: usize,
    damping_sq: f64,
) {
    let m = td.task.m;
    os.r = r;
    os.s = *s;
    // S has zero columns past r and the packed J zero rows past m, so J_C = Sᵀ J is exact as
    // one fixed-size product (rows past r zero).
    os.jc = if r == m && *s == Mat6::identity() { td.task.j } else { s.tr_mul(&td.task.j) };
    // With A = L Lᵀ and Y = L⁻¹ J_Cᵀ: Λ_C⁻¹ = Yᵀ Y and A⁻¹ J_Cᵀ = L⁻ᵀ Y.
    let y = chol_a.forward_columns(&os.jc.transpose(), r);
    os.a_inv_jct = chol_a.backward_columns(&y, r);
    let mut linv = y.tr_mul(&y);
    for i in 0..r.min(6) {
        linv[(i, i)] += damping_sq;
    }
    os.lambda_inv = SmallCholesky::factor(&linv, r);
    os.condition = os.lambda_inv.as_ref().map_or(f64::INFINITY, |c| c.condition_estimate());
    os.ok = os.lambda_inv.is_some();
}

fn factor_a(td: &TickData, n: usize) -> Option<SmallCholesky<MAX_DOF>> {
    SmallCholesky::factor(&td.a, n)
}

/// `J_Cᵀ Λ_C Sᵀ (ẍ* − J̇q̇)`: the task torque of an operational space.
fn task_torque(td: &TickData, os: &OperationalSpace) -> JVec {
    let xc = os.s.tr_mul(&(td.xdd_star - td.jdot_qd));
    os.jc.transpose() * os.apply_lambda(&xc)
}

impl TickData {
    /// A base-frame 6-vector in packed task coordinates.
    pub fn pack(&self, v: &Vec6) -> Vec6 {
        let mut out = Vec6::zeros();
        for k in 0..self.task.m {
            out[k] = v[self.task.rows[k]];
        }
        out
    }
}

fn base_diagnostics(td: &TickData) -> Diagnostics {
    Diagnostics {
        active: [false; MAX_SINGULARITIES],
        removed: 0,
        task_rank: td.task.m,
        null_torque: JVec::zeros(),
        lambda_condition: f64::NAN,
        sigma_min: f64::NAN,
        blend: 1.0,
        position_error: td.error.fixed_rows::<3>(0).into_owned(),
        orientation_error: td.error.fixed_rows::<3>(3).into_owned(),
        health: Health::Ok,
    }
}

fn health_of(ok: bool, cond: f64) -> Health {
    if !ok {
        Health::Singular
    } else if !(cond < 1e8) {
        Health::IllConditioned
    } else {
        Health::Ok
    }
}

/// Replaces a non-finite command by the fallback and marks the tick singular.
fn finite_or(cmd: JVec, fallback: JVec, d: &mut Diagnostics) -> JVec {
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

fn torque_output(cmd: JVec, d: Diagnostics) -> Output {
    Output { kind: CommandKind::Torque, command: cmd, diagnostics: d }
}

fn smallest_sigma(td: &TickData, n: usize) -> f64 {
    svd(&td.task.j, td.task.m, n).sigma_min()
}

// ---------------------------------------------------------------------------------------------
// osc

/// Options of [`Osc`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OscOptions {
    /// Task gains.
    pub gains: Gains,
}

/// `osc`: Khatib's operational space formulation with the full task Jacobian. Near a
/// singularity `Λ` blows up: the diagnostics report `IllConditioned` (condition > 1e8) and, if
/// `Λ⁻¹` cannot be factorised, `Singular` with the command falling back to `b + g`.
#[derive(Debug, Clone, Default)]
pub struct Osc {
    /// Options.
    pub options: OscOptions,
}

impl Controller for Osc {
    fn name(&self) -> &'static str {
        "osc"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        full_task_tick(model, state, reference, &self.options.gains, None)
    }
}

/// The operational-space tick on the full task, shared by `osc` (`damping = None`) and
/// `osc-dls`: `τ = Jᵀ Λ (ẍ* − J̇ q̇) + b + g` with `Λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`.
fn full_task_tick(model: &Model, state: &JointState, reference: &TaskReference, gains: &Gains, damping: Option<&Damping>) -> Output {
    let td = tick_data(model, state, reference, gains);
    let mut d = base_diagnostics(&td);
    let Some(chol) = factor_a(&td, model.dof()) else {
        d.health = Health::Singular;
        return torque_output(finite_or(td.nle, JVec::zeros(), &mut d), d);
    };
    let lambda_sq = match damping {
        None => 0.0,
        Some(schedule) => {
            let sig = smallest_sigma(&td, model.dof());
            d.sigma_min = sig;
            damping_sq(schedule, sig)
        }
    };
    let (s, r) = retained_basis(td.task.m, &[]);
    let os = operational_space(&td, &chol, &s, r, lambda_sq);
    d.lambda_condition = os.condition;
    d.health = health_of(os.ok, os.condition);
    let cmd = if os.ok { task_torque(&td, &os) + td.nle } else { td.nle };
    let cmd = finite_or(cmd, td.nle, &mut d);
    torque_output(cmd, d)
}

// ---------------------------------------------------------------------------------------------
// osc-dls

/// Damping schedule of [`OscDls`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// Constant `λ` (units of `σ`).
    Constant(f64),
    /// `λ² = λ_max² (1 − (σ_min/ε)²)` for `σ_min < ε`, else 0 (Nakamura–Hanafusa / Maciejewski).
    Adaptive {
        /// Largest damping `λ_max`.
        lambda_max: f64,
        /// Threshold `ε` on the smallest singular value.
        epsilon: f64,
    },
}

/// Options of [`OscDls`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscDlsOptions {
    /// Task gains.
    pub gains: Gains,
    /// Damping schedule (default adaptive, `λ_max = 0.05`, `ε = 0.05`).
    pub damping: Damping,
}

impl Default for OscDlsOptions {
    fn default() -> Self {
        OscDlsOptions { gains: Gains::default(), damping: Damping::Adaptive { lambda_max: 0.05, epsilon: 0.05 } }
    }
}

/// `osc-dls`: operational space with a damped inverse `Λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`.
#[derive(Debug, Clone, Default)]
pub struct OscDls {
    /// Options.
    pub options: OscDlsOptions,
}

fn damping_sq(d: &Damping, sigma_min: f64) -> f64 {
    match *d {
        Damping::Constant(l) => l * l,
        Damping::Adaptive { lambda_max, epsilon } => {
            if sigma_min < epsilon {
                lambda_max * lambda_max * (1.0 - (sigma_min / epsilon).powi(2))
            } else {
                0.0
            }
        }
    }
}

impl Controller for OscDls {
    fn name(&self) -> &'static str {
        "osc-dls"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        full_task_tick(model, state, reference, &self.options.gains, Some(&self.options.damping))
    }
}

// ---------------------------------------------------------------------------------------------
// sr-osc

/// Null-space motion inside a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NullMotion {
    /// No null-space torque (the paper's comparison run).
    Off,
    /// Potential-driven null motion with joint damping.
    On {
        /// Potential gain `k_N` (1/s²).
        gain: f64,
        /// Joint damping `D` (1/s).
        damping: f64,
    },
}

impl Default for NullMotion {
    /// `On { gain: 25, damping: 10 }` (torque level).
    fn default() -> Self {
        NullMotion::On { gain: 25.0, damping: 10.0 }
    }
}

/// Behaviour at the region boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transition {
    /// The paper's hard switch at `|s| = s0`.
    Switch,
    /// Continuous blend between `inner · s0` and `s0` (see the module docs).
    Blend {
        /// Inner fraction of the threshold where the task is fully collapsed (0 < inner < 1).
        inner: f64,
    },
}

impl Default for Transition {
    /// `Blend { inner: 0.5 }`.
    fn default() -> Self {
        Transition::Blend { inner: 0.5 }
    }
}

/// Where the lost directions come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DirectionSource {
    /// The robot's declared catalog (DH singular frames); falls back to the SVD if empty.
    Catalog,
    /// The SVD alone: directions of `U` with `σ < sigma0` (region `σ_min ≤ sigma0`). With no
    /// catalog type to go by, the null potential drives `σ_min` back up to `sigma0`
    /// (`∇v₀ = k_N (σ_min − σ0) ∇σ_min/|∇σ_min|²`, the gradient from
    /// [`crate::singularity::singular_value_gradient`]) and the [`WorkspaceLimit`] acts along
    /// `u_min` with `σ_min` as the measure (band capped at `2 σ0`). Robots without a catalog get
    /// this source from `Catalog` too.
    Svd {
        /// Region threshold on the singular values.
        sigma0: f64,
    },
}

/// Options of [`SrOsc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SrOscOptions {
    /// Task gains.
    pub gains: Gains,
    /// Null motion (default on).
    pub null_motion: NullMotion,
    /// Boundary transition (default `Blend { inner: 0.5 }`).
    pub transition: Transition,
    /// Direction source (default catalog).
    pub source: DirectionSource,
    /// Software workspace limit at boundary singularities (default on, margin 4).
    pub workspace_limit: WorkspaceLimit,
}

impl Default for SrOscOptions {
    fn default() -> Self {
        SrOscOptions {
            gains: Gains::default(),
            null_motion: NullMotion::default(),
            transition: Transition::default(),
            source: DirectionSource::Catalog,
            workspace_limit: WorkspaceLimit::default(),
        }
    }
}

/// The software workspace limit `|s_k| ≥ s0_k` of boundary singularities (eq. 16, 20).
///
/// Within `s0 ≤ |s_k| ≤ (1 + margin) s0` the components of the reference (desired velocity and
/// acceleration) and of the pose error along the lost direction `u_k` *toward* the singularity
/// are scaled by `γ = smoothstep((|s_k| − s0) / (margin · s0))`, reaching 0 at the region
/// boundary (and removed inside), so the velocity feedback `K_v (ẋ_d − ẋ)` brakes the arm. The
/// sense of `u_k` that approaches the singularity is `−sign(side · ∇s_k · J⁺ u_k)`, `side` the sign
/// of `s_k` on the side the arm came from (moving along it decreases `side · s_k`). Motion away from
/// the boundary and the other directions are untouched, so the arm stops at the boundary of the
/// usable workspace instead of chattering across it. The side of the singular manifold the arm
/// was on when it came within the band is remembered: if it crosses anyway, `s_k` is measured
/// from that side (so motion back is allowed and motion further is not), and the type I null
/// potential drives it back to `+s0` on that side, never through to the other branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorkspaceLimit {
    /// No limit: the task may pull the arm into the region.
    Off,
    /// Limit with a margin (fraction of `s0`) over which the approach is slowed.
    On {
        /// Width of the slowing band, as a fraction of `s0`.
        margin: f64,
    },
}

impl Default for WorkspaceLimit {
    /// `On { margin: 4.0 }`: slowing starts at `5 s0`.
    fn default() -> Self {
        WorkspaceLimit::On { margin: 4.0 }
    }
}

/// Per-tick evaluation of the declared catalog: every factor `s_k(q)` once, and a factor's lost
/// direction and gradient on first use, so the workspace limit, the region collapse and the null
/// potential never evaluate the same thing twice in a tick.
struct CatalogEval {
    values: [f64; MAX_SINGULARITIES],
    dirs: [Option<Vec6>; MAX_SINGULARITIES],
    grads: [Option<JVec>; MAX_SINGULARITIES],
}

impl CatalogEval {
    fn new(model: &Model, kin: &Kinematics) -> Self {
        let mut values = [0.0; MAX_SINGULARITIES];
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            values[k] = crate::singularity::measure_value(model, kin, decl);
        }
        CatalogEval { values, dirs: [None; MAX_SINGULARITIES], grads: [None; MAX_SINGULARITIES] }
    }
    /// Lost direction of singularity `k`, base frame.
    fn direction(&mut self, model: &Model, kin: &Kinematics, k: usize) -> Vec6 {
        *self.dirs[k].get_or_insert_with(|| direction_base(model, kin, &model.singularities()[k]))
    }
    /// `∇s_k`.
    fn gradient(&mut self, model: &Model, kin: &Kinematics, k: usize) -> JVec {
        *self.grads[k].get_or_insert_with(|| measure_gradient(model, kin, &model.singularities()[k]))
    }
}

fn update_sides(model: &Model, values: &[f64; MAX_SINGULARITIES], limit: WorkspaceLimit, side: &mut [f64; MAX_SINGULARITIES]) {
    let margin = match limit {
        WorkspaceLimit::On { margin } => margin,
        WorkspaceLimit::Off => 0.0,
    };
    for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
        let s = values[k];
        if s.abs() >= (1.0 + margin) * decl.threshold || side[k] == 0.0 {
            side[k] = if s < 0.0 { -1.0 } else { 1.0 };
        }
    }
}

fn apply_workspace_limit(
    model: &Model,
    td: &mut TickData,
    gains: &Gains,
    limit: WorkspaceLimit,
    cat: &mut CatalogEval,
    side: &[f64; MAX_SINGULARITIES],
) {
    let WorkspaceLimit::On { margin } = limit else { return };
    for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
        if !decl.boundary {
            continue;
        }
        // Signed distance on the side the arm came from (negative once it has crossed).
        let s = cat.values[k] * side[k];
        let s0 = decl.threshold;
        if s >= (1.0 + margin) * s0 {
            continue;
        }
        let u6 = cat.direction(model, &td.kin, k);
        let u = td.pack(&u6);
        if u.norm() < 1e-9 {
            continue;
        }
        let u = u.normalize();
        // J⁺ u = Jᵀ (J Jᵀ)⁻¹ u (packed task rows); skipped where J Jᵀ cannot be factorised.
        let j = &td.task.j;
        let g = j * j.transpose();
        let Some(c) = SmallCholesky::factor(&g, td.task.m) else { continue };
        let qd_u = j.transpose() * c.solve(&u);
        let grad = cat.gradient(model, &td.kin, k) * side[k];
        let mut toward = -(grad.dot(&qd_u)).signum();
        if toward == 0.0 {
            toward = 1.0;
        }
        let gamma = if s <= s0 { 0.0 } else { smoothstep((s - s0) / (margin.max(1e-9) * s0)) };
        // `dir` approaches the singularity: scale the reference's components along it (desired
        // velocity, acceleration and the error) by γ, so that the velocity feedback brakes the
        // arm to rest at the boundary.
        let dir = u6 * toward;
        let clip = |v: &mut Vec6| {
            let c = v.dot(&dir);
            if c > 0.0 {
                *v -= dir * (c * (1.0 - gamma));
            }
        };
        clip(&mut td.reference.twist);
        clip(&mut td.reference.accel);
        clip(&mut td.error);
    }
    td.command(gains);
}

/// `sr-osc` / `sr-osc-svd`: the paper's singularity-robust operational space controller.
///
/// It keeps one piece of state: the turning sense chosen for each type II singularity while it
/// is active (so that the choice made near alignment is kept, not re-decided each tick).
#[derive(Debug, Clone, Default)]
pub struct SrOsc {
    /// Options.
    pub options: SrOscOptions,
    sense: [f64; MAX_SINGULARITIES],
    side: [f64; MAX_SINGULARITIES],
    /// Workspace: the tick's intermediate results, written in place each tick.
    ws: TickData,
    /// Workspace: the fully collapsed operational space of the tick.
    os_all: OperationalSpace,
}

impl SrOsc {
    /// A controller with the given options.
    pub fn new(options: SrOscOptions) -> Self {
        SrOsc {
            options,
            sense: [0.0; MAX_SINGULARITIES],
            side: [0.0; MAX_SINGULARITIES],
            ws: TickData::default(),
            os_all: OperationalSpace::default(),
        }
    }
    /// `sr-osc-svd`: lost directions from the SVD (generic robots).
    pub fn svd(sigma0: f64) -> Self {
        SrOsc::new(SrOscOptions { source: DirectionSource::Svd { sigma0 }, ..SrOscOptions::default() })
    }
}

/// One singularity taking part in a tick: its direction (packed task coordinates) and weight.
#[derive(Debug, Clone, Copy)]
struct Lost {
    /// Packed task coordinates, unit.
    dir: Vec6,
    /// Base-frame `[v; ω]` direction (catalog entries).
    dir_base: Vec6,
    beta: f64,
    catalog: Option<usize>,
}

/// Weight `β` of the fully controlled task at `|s|` for region threshold `s0` (1 outside, 0 deep
/// inside; see [`Transition`]).
fn region_weight(transition: Transition, abs_s: f64, s0: f64) -> f64 {
    match transition {
        Transition::Switch => {
            if abs_s <= s0 {
                0.0
            } else {
                1.0
            }
        }
        Transition::Blend { inner } => {
            let inner = inner.clamp(0.0, 0.999);
            smoothstep((abs_s - inner * s0) / ((1.0 - inner) * s0))
        }
    }
}

/// The smallest singular pair of the task Jacobian and the gradient of `σ_min`, for the SVD
/// direction source (robots without a catalog): what the SVD-based workspace limit and null
/// potential need.
#[derive(Debug, Clone, Copy)]
struct SigmaMin {
    sigma: f64,
    /// `u` as a base-frame `[v; ω]` 6-vector.
    u6: Vec6,
    v: JVec,
    grad: JVec,
}

/// Largest slowing band of the SVD-based workspace limit, as a multiple of `σ0`: singular values
/// mix units and are small over much of the workspace, so the band is kept narrow.
const SVD_MARGIN: f64 = 1.0;

fn sigma_min_pair(model: &Model, td: &TickData, sv: &Svd) -> Option<SigmaMin> {
    let (m, n) = (td.task.m, model.dof());
    if m > n || m == 0 {
        return None;
    }
    let k = m - 1;
    let mut u = Vec6::zeros();
    for t in 0..m {
        u[t] = sv.u[(t, k)];
    }
    let u6 = td.task.unpack(&u);
    let v = sv.v.column(k).into_owned();
    Some(SigmaMin { sigma: sv.sigma[k], u6, v, grad: singular_value_gradient(model, &td.kin, &u6, &v) })
}

/// The [`WorkspaceLimit`] for the SVD source: the same clipping of the reference toward the
/// singularity, along `u_min`, with `σ_min` as the measure (band `σ0 ≤ σ_min ≤ (1 + margin) σ0`).
/// Moving along `+u_min` takes `q̇ = J⁺ u_min = v_min/σ_min`, so it approaches the singularity
/// when `∇σ_min · v_min < 0`.
fn apply_svd_workspace_limit(td: &mut TickData, gains: &Gains, limit: WorkspaceLimit, sigma0: f64, sm: &SigmaMin) {
    let WorkspaceLimit::On { margin } = limit else { return };
    let margin = margin.min(SVD_MARGIN);
    if sm.sigma >= (1.0 + margin) * sigma0 {
        return;
    }
    let rate = sm.grad.dot(&sm.v);
    if rate == 0.0 {
        return;
    }
    let gamma = if sm.sigma <= sigma0 { 0.0 } else { smoothstep((sm.sigma - sigma0) / (margin.max(1e-9) * sigma0)) };
    let dir = sm.u6 * -rate.signum();
    let clip = |x: &mut Vec6| {
        let c = x.dot(&dir);
        if c > 0.0 {
            *x -= dir * (c * (1.0 - gamma));
        }
    };
    clip(&mut td.reference.twist);
    clip(&mut td.reference.accel);
    clip(&mut td.error);
    td.command(gains);
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Collects the lost directions and their weights `β` (1 = fully controlled).
fn lost_directions(
    model: &Model,
    td: &TickData,
    opts: &SrOscOptions,
    cat: &mut CatalogEval,
    sv: Option<&Svd>,
    d: &mut Diagnostics,
) -> ([Lost; MAX_SINGULARITIES], usize) {
    let empty = Lost { dir: Vec6::zeros(), dir_base: Vec6::zeros(), beta: 1.0, catalog: None };
    let mut out = [empty; MAX_SINGULARITIES];
    let mut c = 0;
    let weight = |abs_s: f64, s0: f64| region_weight(opts.transition, abs_s, s0);
    let use_catalog = matches!(opts.source, DirectionSource::Catalog) && !model.singularities().is_empty();
    if use_catalog {
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            let s = cat.values[k];
            d.active[k] = s.abs() <= decl.threshold;
            let beta = weight(s.abs(), decl.threshold);
            if beta < 1.0 {
                let dir_base = cat.direction(model, &td.kin, k);
                let dir = td.pack(&dir_base);
                if dir.norm() > 1e-9 {
                    out[c] = Lost { dir: dir.normalize(), dir_base, beta, catalog: Some(k) };
                    c += 1;
                }
            }
        }
    } else {
        let sigma0 = match opts.source {
            DirectionSource::Svd { sigma0 } => sigma0,
            DirectionSource::Catalog => 0.02,
        };
        let computed;
        let sv = match sv {
            Some(sv) => sv,
            None => {
                computed = svd(&td.task.j, td.task.m, model.dof());
                &computed
            }
        };
        d.sigma_min = sv.sigma_min();
        for k in 0..td.task.m.min(model.dof()) {
            let beta = weight(sv.sigma[k], sigma0);
            if beta < 1.0 && c < MAX_SINGULARITIES {
                let mut u = Vec6::zeros();
                for t in 0..td.task.m {
                    u[t] = sv.u[(t, k)];
                }
                out[c] = Lost { dir: u, dir_base: td.task.unpack(&u), beta, catalog: None };
                c += 1;
            }
        }
        if td.task.m > model.dof() {
            // More task rows than joints: never full rank; those directions are always lost.
            for k in model.dof()..td.task.m {
                if c < MAX_SINGULARITIES {
                    let mut u = Vec6::zeros();
                    for t in 0..td.task.m {
                        u[t] = sv.u[(t, k)];
                    }
                    out[c] = Lost { dir: u, dir_base: td.task.unpack(&u), beta: 0.0, catalog: None };
                    c += 1;
                }
            }
        }
    }
    (out, c)
}

/// Angle (rad) between the lost direction and the commanded motion below which a type II null
/// motion turns in its chosen sense rather than by the local gradient.
const PHI_DECIDED: f64 = 0.05;

/// Chooses the sense in which a type II null motion turns the lost direction `d`: the one in
/// which the null motion itself moves the control point along the commanded motion.
///
/// `dq` is the joint motion that a positive push on the associated joint produces in the null
/// space of the collapsed task; `J dq` then lies along the lost direction (it is all the null
/// motion can do to the task) and `sign((J dq)·d · f·d)` is the helpful sense. Returns `None`
/// when undecidable (exactly singular, or no commanded motion along `d`).
fn turning_sense(td: &TickData, d6: &Vec6, dq: &JVec) -> Option<f64> {
    let along = d6.dot(&(td.task.full * dq));
    let command = d6.dot(&td.velocity_command);
    if along.abs() > 1e-9 * (1.0 + dq.norm()) && command.abs() > 1e-9 {
        Some((along * command).signum())
    } else {
        None
    }
}

/// The `sense` argument of [`potential_gradient`]: the remembered side for type I, the chosen
/// turning sense (positive until decided) for type II.
fn potential_sense(kind: SingularityType, side: f64, sense: f64) -> f64 {
    match kind {
        SingularityType::I => side,
        SingularityType::II if sense != 0.0 => sense,
        SingularityType::II => 1.0,
    }
}

/// Gradient `∇v₀` of one catalog singularity's null potential (see the module docs); `sense`
/// (±1) is the turning sense of a type II null motion near alignment.
fn potential_gradient(model: &Model, td: &TickData, k: usize, cat: &mut CatalogEval, d6: &Vec6, gain: f64, sense: f64) -> JVec {
    let decl = &model.singularities()[k];
    match decl.kind {
        SingularityType::I => {
            // `sense` is the side the arm came from: drive s back to sense · s0.
            let s = cat.values[k];
            let s0 = decl.threshold;
            let target = sense * s0;
            let g = cat.gradient(model, &td.kin, k);
            let g2 = g.norm_squared();
            if g2 < 1e-18 {
                return JVec::zeros();
            }
            // (s − s_t)/|∇s| is the joint-space distance to the target level set (rad): the
            // gain acts on it as a stiffness, independent of the units and scale of s.
            g * (gain * (s - target) / g2)
        }
        SingularityType::II => {
            let d6 = *d6;
            let rotational = d6.fixed_rows::<3>(3).norm() > d6.fixed_rows::<3>(0).norm();
            let pick = |v: &Vec6| -> Vec3 {
                if rotational {
                    v.fixed_rows::<3>(3).into_owned()
                } else {
                    v.fixed_rows::<3>(0).into_owned()
                }
            };
            let f = pick(&td.velocity_command);
            let fnorm = f.norm();
            if fnorm < 1e-9 {
                return JVec::zeros();
            }
            let fh = f / fnorm;
            let d = pick(&d6);
            let js = decl.associated_joint;
            // ∂d/∂q_S: analytic for a direction fixed in a frame that joint S moves.
            let dd = match decl.direction {
                LostDirection::InFrame(_) => {
                    let (r, _) = td.kin.joint_frame(js);
                    r.column(2).cross(&d)
                }
                _ => {
                    let h = 1e-6;
                    let mut qp = *td.kin.q();
                    qp[js] += h;
                    let dp = pick(&direction_base(model, &forward_kinematics(model, &qp), decl));
                    (dp - d) / h
                }
            };
            let sign = if d.dot(&fh) < 0.0 { -1.0 } else { 1.0 };
            let (d, dd) = (d * sign, dd * sign);
            let c = d.dot(&fh).clamp(0.0, 1.0);
            let phi = c.acos();
            let sphi = phi.sin();
            // Near alignment the geometric sign of ∂φ/∂q_S is meaningless (φ has a cone point at
            // 0): turn in the sense chosen by the controller (see `turning_sense`).
            let dphi = if phi > PHI_DECIDED { -fh.dot(&dd) / sphi } else { sense * (dd - fh * fh.dot(&dd)).norm() };
            // Fade in with the commanded motion's magnitude (φ is meaningless when f ≈ 0).
            let w = (fnorm / 1e-3).min(1.0);
            let mut g = JVec::zeros();
            g[js] = w * gain * (phi - std::f64::consts::FRAC_PI_2) * dphi;
            g
        }
    }
}

impl Controller for SrOsc {
    fn name(&self) -> &'static str {
        match self.options.source {
            DirectionSource::Catalog => "sr-osc",
            DirectionSource::Svd { .. } => "sr-osc-svd",
        }
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = self.options;
        let SrOsc { sense: self_sense, side: self_side, ws: td, os_all, .. } = self;
        td.fill(model, state, reference, &o.gains);
        let mut cat = CatalogEval::new(model, &td.kin);
        update_sides(model, &cat.values, o.workspace_limit, self_side);
        let svd_mode = !matches!(o.source, DirectionSource::Catalog) || model.singularities().is_empty();
        let sigma0 = match o.source {
            DirectionSource::Svd { sigma0 } => sigma0,
            DirectionSource::Catalog => 0.02,
        };
        let sv = if svd_mode { Some(svd(&td.task.j, td.task.m, model.dof())) } else { None };
        let sm = sv.as_ref().and_then(|sv| sigma_min_pair(model, td, sv));
        if let Some(sm) = &sm {
            apply_svd_workspace_limit(td, &o.gains, o.workspace_limit, sigma0, sm);
        } else {
            apply_workspace_limit(model, td, &o.gains, o.workspace_limit, &mut cat, &*self_side);
        }
        let mut d = base_diagnostics(td);
        let Some(chol) = factor_a(td, model.dof()) else {
            d.health = Health::Singular;
            return torque_output(finite_or(td.nle, JVec::zeros(), &mut d), d);
        };
        let (lost, nl) = lost_directions(model, td, &o, &mut cat, sv.as_ref(), &mut d);
        // Forget the turning sense of singularities no longer taking part.
        for (k, sense) in self_sense.iter_mut().enumerate() {
            if !lost.iter().take(nl).any(|l| l.catalog == Some(k)) {
                *sense = 0.0;
            }
        }
        // Always removed (β = 0) and blending (0 < β < 1) directions.
        let mut always = [Vec6::zeros(); MAX_SINGULARITIES];
        let mut na = 0;
        let mut blending = [(Vec6::zeros(), 0.0); 2];
        let mut nb = 0;
        for l in lost.iter().take(nl) {
            if l.beta <= 0.0 || nb == 2 {
                always[na] = l.dir;
                na += 1;
            } else {
                blending[nb] = (l.dir, l.beta);
                nb += 1;
            }
        }
        // Subset `mask` of the blending directions removed (on top of the always removed
        // ones), with its blend weight. The full subset is also the space the null motion is
        // designed in, so it is built first and reused.
        let subset_space = |mask: usize, os: &mut OperationalSpace| -> f64 {
            let mut w = 1.0;
            let mut dirs = [Vec6::zeros(); MAX_SINGULARITIES + 2];
            dirs[..na].copy_from_slice(&always[..na]);
            let mut nd = na;
            for (b, (dir, beta)) in blending.iter().take(nb).enumerate() {
                if mask & (1 << b) != 0 {
                    w *= 1.0 - beta;
                    dirs[nd] = *dir;
                    nd += 1;
                } else {
                    w *= beta;
                }
            }
            let (sb, r) = retained_basis(td.task.m, &dirs[..nd]);
            operational_space_into(os, td, &chol, &sb, r, 0.0);
            w
        };
        let all_mask = (1usize << nb) - 1;
        let w_all = subset_space(all_mask, os_all);
        let os_all: &OperationalSpace = os_all;
        // τ₀ = −A (Σ (1−β_k) ∇v₀_k + D q̇), only when some direction is (partly) removed.
        let mut tau0 = JVec::zeros();
        if let NullMotion::On { gain, damping } = o.null_motion {
            if nl > 0 {
                let mut grad = JVec::zeros();
                let mut wmax = 0.0f64;
                for l in lost.iter().take(nl) {
                    let w = 1.0 - l.beta;
                    wmax = wmax.max(w);
                    if let Some(k) = l.catalog {
                        let decl = &model.singularities()[k];
                        // Exactly singular (and at rest) the sense cannot be decided: skip the test.
                        let decidable = cat.values[k].abs() > 1e-12 * decl.threshold;
                        if decl.kind == SingularityType::II && self_sense[k] == 0.0 && os_all.ok && decidable {
                            let mut push = JVec::zeros();
                            push[decl.associated_joint] = 1.0;
                            let dq = chol.solve(&os_all.project_null(&(td.a * push)));
                            if let Some(sense) = turning_sense(td, &l.dir_base, &dq) {
                                self_sense[k] = sense;
                            }
                        }
                        let sense = potential_sense(decl.kind, self_side[k], self_sense[k]);
                        grad += potential_gradient(model, td, k, &mut cat, &l.dir_base, gain, sense) * w;
                    }
                }
                // SVD source: drive σ_min back up to σ0 (the type I potential on σ_min).
                if let Some(sm) = &sm {
                    let w = 1.0 - region_weight(o.transition, sm.sigma, sigma0);
                    let g2 = sm.grad.norm_squared();
                    if w > 0.0 && g2 > 1e-18 {
                        grad += sm.grad * (w * gain * (sm.sigma - sigma0) / g2);
                    }
                }
                tau0 = -(td.a * (grad + state.qd * (damping * wmax)));
            }
        }
        let mut cmd = JVec::zeros();
        let mut null_applied = JVec::zeros();
        let (mut worst_cond, mut all_ok) = (1.0f64, true);
        let mut top_weight = -1.0;
        let mut accumulate = |os: &OperationalSpace, w: f64| {
            if w <= 0.0 {
                return;
            }
            all_ok &= os.ok;
            worst_cond = worst_cond.max(os.condition);
            if w > top_weight {
                top_weight = w;
                d.removed = td.task.m - os.r;
                d.task_rank = os.r;
            }
            if !os.ok {
                return;
            }
            let nt = if nl > 0 { os.project_null(&tau0) } else { JVec::zeros() };
            null_applied += nt * w;
            cmd += (task_torque(td, os) + nt) * w;
        };
        if all_mask > 0 {
            let mut os = OperationalSpace::default();
            for mask in 0..all_mask {
                let w = subset_space(mask, &mut os);
                accumulate(&os, w);
            }
        }
        accumulate(os_all, w_all);
        cmd += td.nle;
        d.blend = lost.iter().take(nl).map(|l| l.beta).fold(1.0, f64::min);
        d.lambda_condition = worst_cond;
        d.health = health_of(all_ok, worst_cond);
        d.null_torque = null_applied;
        let cmd = finite_or(cmd, td.nle, &mut d);
        torque_output(cmd, d)
    }
}

// ---------------------------------------------------------------------------------------------
// Velocity level

/// Options of [`SrRmrc`] and [`DlsRmrc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmrcOptions {
    /// Task gains: the velocity command is `ẋ* = ẋ_d + (K_p/K_v) e`.
    pub gains: Gains,
    /// Null motion (`sr-rmrc`): `q̇₀ = −Σ(1−β_k)∇v₀_k` with the potential gain `k_N` in 1/s
    /// (default `On { gain: 2, damping: 0 }`; `damping` is unused at velocity level).
    pub null_motion: NullMotion,
    /// Boundary transition (`sr-rmrc`).
    pub transition: Transition,
    /// Damping (`dls-rmrc`).
    pub damping: Damping,
    /// Software workspace limit (`sr-rmrc`).
    pub workspace_limit: WorkspaceLimit,
}

impl Default for RmrcOptions {
    fn default() -> Self {
        RmrcOptions {
            gains: Gains::default(),
            null_motion: NullMotion::On { gain: 2.0, damping: 0.0 },
            transition: Transition::default(),
            damping: Damping::Adaptive { lambda_max: 0.05, epsilon: 0.05 },
            workspace_limit: WorkspaceLimit::default(),
        }
    }
}

/// `sr-rmrc`: resolved-rate control with the same region logic:
/// `q̇ = J_C⁺ ẋ*_C + (I − J_C⁺ J_C) q̇₀`, `J_C⁺ = J_Cᵀ (J_C J_Cᵀ)⁻¹`, `q̇₀ = −Σ(1−β_k)∇v₀_k`.
#[derive(Debug, Clone, Default)]
pub struct SrRmrc {
    /// Options.
    pub options: RmrcOptions,
    sense: [f64; MAX_SINGULARITIES],
    side: [f64; MAX_SINGULARITIES],
}

impl SrRmrc {
    /// A controller with the given options.
    pub fn new(options: RmrcOptions) -> Self {
        SrRmrc { options, sense: [0.0; MAX_SINGULARITIES], side: [0.0; MAX_SINGULARITIES] }
    }
}

/// `dls-rmrc`: damped least squares `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ*`.
#[derive(Debug, Clone, Default)]
pub struct DlsRmrc {
    /// Options.
    pub options: RmrcOptions,
}

/// `q̇ = J_Cᵀ (J_C J_Cᵀ + λ²I)⁻¹ x` for the retained basis; returns `(q̇, J_C⁺ J_C applied to v0)`.
fn rmrc_solve(td: &TickData, s: &Mat6, r: usize, damping_sq: f64, x: &Vec6, v0: &JVec) -> (JVec, JVec, f64, bool) {
    let jc = s.tr_mul(&td.task.j);
    let mut g = jc * jc.transpose();
    for k in 0..6 {
        if k < r {
            g[(k, k)] += damping_sq;
        } else {
            for l in 0..6 {
                g[(k, l)] = 0.0;
                g[(l, k)] = 0.0;
            }
            g[(k, k)] = 1.0;
        }
    }
    let xc = s.tr_mul(x);
    match SmallCholesky::factor(&g, r) {
        Some(c) => {
            let cond = c.condition_estimate();
            let qd = jc.transpose() * c.solve(&xc);
            let pv = jc.transpose() * c.solve(&(jc * v0));
            (qd, v0 - pv, cond, true)
        }
        None => (JVec::zeros(), JVec::zeros(), f64::INFINITY, false),
    }
}

fn velocity_output(cmd: JVec, d: Diagnostics) -> Output {
    Output { kind: CommandKind::Velocity, command: cmd, diagnostics: d }
}

impl Controller for SrRmrc {
    fn name(&self) -> &'static str {
        "sr-rmrc"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = self.options;
        let mut td = tick_data(model, state, reference, &o.gains);
        let mut cat = CatalogEval::new(model, &td.kin);
        update_sides(model, &cat.values, o.workspace_limit, &mut self.side);
        apply_workspace_limit(model, &mut td, &o.gains, o.workspace_limit, &mut cat, &self.side);
        let mut d = base_diagnostics(&td);
        let sro = SrOscOptions {
            gains: o.gains,
            null_motion: o.null_motion,
            transition: o.transition,
            source: DirectionSource::Catalog,
            workspace_limit: o.workspace_limit,
        };
        let (lost, nl) = lost_directions(model, &td, &sro, &mut cat, None, &mut d);
        for k in 0..MAX_SINGULARITIES {
            if !lost.iter().take(nl).any(|l| l.catalog == Some(k)) {
                self.sense[k] = 0.0;
            }
        }
        let mut v0 = JVec::zeros();
        if let NullMotion::On { gain, .. } = o.null_motion {
            let mut all = [Vec6::zeros(); MAX_SINGULARITIES];
            for (i, l) in lost.iter().take(nl).enumerate() {
                all[i] = l.dir;
            }
            let (s_all, r_all) = retained_basis(td.task.m, &all[..nl]);
            for l in lost.iter().take(nl) {
                if let Some(k) = l.catalog {
                    let decl = &model.singularities()[k];
                    let decidable = cat.values[k].abs() > 1e-12 * decl.threshold;
                    if decl.kind == SingularityType::II && self.sense[k] == 0.0 && decidable {
                        let mut push = JVec::zeros();
                        push[decl.associated_joint] = 1.0;
                        let (_, dq, _, ok) = rmrc_solve(&td, &s_all, r_all, 0.0, &Vec6::zeros(), &push);
                        if ok {
                            if let Some(sense) = turning_sense(&td, &l.dir_base, &dq) {
                                self.sense[k] = sense;
                            }
                        }
                    }
                    let sense = potential_sense(decl.kind, self.side[k], self.sense[k]);
                    v0 -= potential_gradient(model, &td, k, &mut cat, &l.dir_base, gain, sense) * (1.0 - l.beta);
                }
            }
        }
        let x = td.pack(&td.velocity_command);
        let mut always = [Vec6::zeros(); MAX_SINGULARITIES];
        let mut na = 0;
        let mut blend = None;
        for l in lost.iter().take(nl) {
            if l.beta <= 0.0 || blend.is_some() {
                always[na] = l.dir;
                na += 1;
            } else {
                blend = Some((l.dir, l.beta));
            }
        }
        let mut cmd = JVec::zeros();
        let mut nullv = JVec::zeros();
        let (mut worst, mut ok_all) = (1.0f64, true);
        let variants = if blend.is_some() { 2 } else { 1 };
        for v in 0..variants {
            let mut dirs = [Vec6::zeros(); MAX_SINGULARITIES + 1];
            dirs[..na].copy_from_slice(&always[..na]);
            let mut nd = na;
            let w = match (v, blend) {
                (0, Some((_, beta))) => beta,
                (1, Some((dir, beta))) => {
                    dirs[nd] = dir;
                    nd += 1;
                    1.0 - beta
                }
                _ => 1.0,
            };
            let (s, r) = retained_basis(td.task.m, &dirs[..nd]);
            let (qd, nv, cond, ok) = rmrc_solve(&td, &s, r, 0.0, &x, &v0);
            worst = worst.max(cond);
            ok_all &= ok;
            if w >= 0.5 {
                d.removed = td.task.m - r;
                d.task_rank = r;
            }
            cmd += (qd + nv) * w;
            nullv += nv * w;
        }
        d.lambda_condition = worst;
        d.health = health_of(ok_all, worst);
        d.null_torque = nullv;
        d.blend = lost.iter().take(nl).map(|l| l.beta).fold(1.0, f64::min);
        let cmd = finite_or(cmd, JVec::zeros(), &mut d);
        velocity_output(cmd, d)
    }
}

impl Controller for DlsRmrc {
    fn name(&self) -> &'static str {
        "dls-rmrc"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let td = tick_data(model, state, reference, &self.options.gains);
        let mut d = base_diagnostics(&td);
        let sig = smallest_sigma(&td, model.dof());
        d.sigma_min = sig;
        let (s, r) = retained_basis(td.task.m, &[]);
        let x = td.pack(&td.velocity_command);
        let (qd, _, cond, ok) = rmrc_solve(&td, &s, r, damping_sq(&self.options.damping, sig), &x, &JVec::zeros());
        d.lambda_condition = cond;
        d.health = health_of(ok, cond);
        let cmd = finite_or(qd, JVec::zeros(), &mut d);
        velocity_output(cmd, d)
    }
}

/// Names of all controllers, as accepted by [`by_name`].
pub const NAMES: [&str; 6] = ["osc", "osc-dls", "sr-osc", "sr-osc-svd", "sr-rmrc", "dls-rmrc"];

/// A controller with default options, by name.
///
/// ```
/// let c = sroc::control::by_name("sr-osc").unwrap();
/// assert_eq!(c.name(), "sr-osc");
/// assert!(sroc::control::by_name("pid").is_err());
/// ```
pub fn by_name(name: &str) -> Result<Box<dyn Controller + Send>, crate::ModelError> {
    Ok(match name {
        "osc" => Box::new(Osc::default()),
        "osc-dls" => Box::new(OscDls::default()),
        "sr-osc" => Box::new(SrOsc::default()),
        "sr-osc-svd" => Box::new(SrOsc::svd(0.02)),
        "sr-rmrc" => Box::new(SrRmrc::default()),
        "dls-rmrc" => Box::new(DlsRmrc::default()),
        _ => return Err(crate::ModelError::Unknown { kind: "controller", name: name.into(), known: NAMES.join(", ") }),
    })
}

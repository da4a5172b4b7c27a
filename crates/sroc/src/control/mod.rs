//! Task-space controllers: Khatib's operational space formulation (`osc`), its damped variant
//! (`osc-dls`), the paper's singularity-robust algorithm (`sr-osc`, `sr-osc-svd`) and two
//! velocity-level (resolved-rate) controllers for position-controlled arms (`sr-rmrc`,
//! `dls-rmrc`). The equations are restated in `docs/algorithm.md` §2–§4.
//!
//! # Layout
//!
//! One controller per file, each stating its equations: [`osc`](Osc), [`osc_dls`](OscDls),
//! [`sr_osc`](SrOsc) and [`rmrc`](SrRmrc) (both velocity-level controllers). What they share:
//! the per-tick task quantities and the operational space ([`TickData`], [`OperationalSpace`],
//! module `task`), the options ([`SrOscOptions`], …, module `options`), the region bookkeeping
//! of the singularity-robust controllers (one `RegionTracker`, module `region`: lost directions,
//! blend weights, the type II turning sense and the side of a boundary singularity) with the null
//! potentials (module `potential`), and the registry that builds a controller by name
//! ([`by_name`], [`REGISTRY`]).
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
//! * type II, by default ([`Escape::Branch`]): the branch escape — the arm is driven within the
//!   null space toward `q*`, the inverse-kinematics solution of the current pose on the branch
//!   the pose previewed ahead decides, `τ₀ = A (q̈* + k_B (q* − q) + D_B (q̇* − q̇))` (module
//!   `branch`; `docs/algorithm.md` §3.2);
//! * type II, the paper's form ([`Escape::Angle`]): `v₀ = ½ k_N (φ − π/2)²`, `φ ∈ [0, π/2]` the angle between the lost direction
//!   `d_S` and the commanded motion `f = ẋ_d + (K_p/K_v) e` (its angular part for a rotational
//!   lost direction, linear otherwise), gradient through the associated joint `q_S` only:
//!   `∂φ/∂q_S = −(f̂ · ∂d_S/∂q_S)/sin φ`. At `φ = 0` (the paper's experiment, where the gradient of
//!   `½ (fᵀ d_S)²` vanishes) the rule is `∂φ/∂q_S = σ |(∂d_S/∂q_S)⊥f̂|`: turn in the sense `σ = ±1`
//!   in which the null motion itself moves the control point along the commanded motion, chosen
//!   once and kept while the singularity takes part.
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

mod bound;
mod branch;
mod hold;
mod joint_space;
mod observer;
mod options;
mod osc;
mod osc_dls;
mod potential;
mod region;
mod registry;
mod rmrc;
mod spec;
mod sr_osc;
mod task;

pub use hold::{Zoh, ZohOptions, ZohPredictor};
pub use joint_space::{JointObjectives, LimitHandling, Posture, LIMIT_HORIZON};
pub use observer::{CoulombEstimate, FrictionEstimate, MomentumObserver, Observer, ObserverOptions};
pub use options::{
    Damping, DirectionSource, ErrorSplit, Escape, Gains, NullMotion, OptionsError, OscDlsOptions, OscOptions, RmrcOptions, SrOscOptions,
    Transition, WorkspaceLimit, DEFAULT_SIGMA0,
};
pub use osc::Osc;
pub use osc_dls::OscDls;
pub use registry::{by_name, from_spec, names, BoxedController, Entry, REGISTRY};
pub use rmrc::{DlsRmrc, SrRmrc};
pub use spec::{ControllerSpec, PerAxis};
pub use sr_osc::SrOsc;
pub use task::{
    operational_space, operational_space_into, retained_basis, tick_data, JacT, JointDynamics, KinematicOnly, Level, NullSpace,
    OperationalSpace, Projection, TaskOnly, TickData, CONDITION_LIMIT,
};

use crate::model::Model;
pub(crate) use crate::model::MAX_SINGULARITIES;
use crate::spatial::{JVec, Mat3, Vec3, Vec6};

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
    /// The desired pose a horizon ahead, when the trajectory is known in advance
    /// ([`Controller::preview_horizon`] says which horizon a controller wants). `None`: the
    /// controller treats the current pose as the pose ahead.
    pub preview: Option<Preview>,
}

/// The desired pose of the control point `horizon` seconds ahead of a [`TaskReference`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preview {
    /// How far ahead (s).
    pub horizon: f64,
    /// Desired position then (m).
    pub position: Vec3,
    /// Desired orientation then.
    pub rotation: Mat3,
}

impl TaskReference {
    /// Hold the current pose of the control point (zero twist and acceleration).
    ///
    /// ```
    /// let puma = sroc::model::robots::puma560();
    /// let q = puma.pose("qz").unwrap();
    /// let r = sroc::control::TaskReference::hold(&puma, &q);
    /// assert!((r.position - nalgebra::Vector3::new(0.4115, 0.1501, 0.4331)).norm() < 1e-4); // wrist centre
    /// assert_eq!(r.twist, sroc::spatial::Vec6::zeros());
    /// ```
    pub fn hold(model: &Model, q: &JVec) -> Self {
        let (r, p) = crate::kinematics::forward_kinematics(model, q).point_frame(model, &crate::kinematics::Point::control_point(model));
        TaskReference::at(p, r)
    }

    /// Stand still at pose `(position, rotation)` (no preview).
    pub fn at(position: Vec3, rotation: Mat3) -> Self {
        TaskReference { position, rotation, twist: Vec6::zeros(), accel: Vec6::zeros(), preview: None }
    }

    /// The pose ahead: the preview's, else the current one.
    pub fn pose_ahead(&self) -> (Vec3, Mat3) {
        match &self.preview {
            Some(p) => (p.position, p.rotation),
            None => (self.position, self.rotation),
        }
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
    /// The matrix the controller inverts (`Λ⁻¹` or `J Jᵀ`) is ill-conditioned (condition number
    /// above 1e8): the command is large and unreliable.
    IllConditioned,
    /// That matrix could not be factorised: the command falls back to `b + g` (or zero velocity).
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
    /// The null-space part of the command, in the command's units ([`Output::kind`]): the torque
    /// `N_Cᵀ τ₀` (N·m) of a torque controller, the joint velocity `(I − J_C⁺ J_C) q̇₀` (rad/s) of
    /// a velocity controller.
    pub null_command: JVec,
    /// Condition number estimate of the matrix the controller inverts: `Λ_C⁻¹ = J_C A⁻¹ J_Cᵀ`
    /// for a torque controller, `J_C J_Cᵀ` for a velocity controller (worst over blend terms).
    pub condition: f64,
    /// Smallest singular value of the task Jacobian (computed by controllers that need it,
    /// else `NaN`).
    pub sigma_min: f64,
    /// Blend weight of the fully controlled term (1 outside every region).
    pub blend: f64,
    /// Scale `α ∈ [0, 1]` of the task part of the command that keeps it within the model's
    /// limits (1: unscaled; see the command bound in `control::bound`).
    pub task_scale: f64,
    /// Scale `β ∈ [0, 1]` of the null-space part within the headroom the task leaves.
    pub null_scale: f64,
    /// The part that is not scaled (`b + g`) alone exceeded a limit, and was clamped.
    pub clamped: bool,
    /// `Λ_C⁻¹` was regularised to keep it well conditioned (see
    /// [`CONDITION_LIMIT`]).
    pub regularised: bool,
    /// Scale of the task acceleration that keeps every joint within the acceleration bounds of
    /// its position and velocity limits (1: unscaled; see `control::joint_space`).
    pub limit_scale: f64,
    /// Some joint is within the band of its position limits (the null-space potential acts).
    pub near_limit: bool,
    /// Some joint's acceleration was set to its bound against the rest of the command.
    pub limit_braking: bool,
    /// Saturation in the null space held some joint at its acceleration bound and kept the
    /// tracked task with the others (`sr-osc`; see `control::joint_space`).
    pub limit_saturated: bool,
    /// The reference lies beyond the fold of the workspace at the smallest singular pair
    /// (`σ_min² + 2 c e_u < −(σ0/2)²`, `c = u_minᵀ J̇(v_min) v_min`, `e_u = u_minᵀ e`): out of
    /// reach across a type I singularity, so the arm is held in the fold with the `σ_min`
    /// potential off (`sr-osc` with the SVD source; docs/algorithm.md §4.2).
    pub beyond_fold: bool,
    /// Position error `p_d − p` (m).
    pub position_error: Vec3,
    /// Orientation error `δΦ` (eq. 25).
    pub orientation_error: Vec3,
    /// The disturbance torque `r ≈ τ_d` the momentum observer estimates and the command
    /// compensates (N·m; zero without it: see [`Observer`]); with the Coulomb friction estimate,
    /// `r − F̂ tanh(q̇ / v_c)`, the friction model's part included.
    pub disturbance: JVec,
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
/// use sroc::control::{by_name, names, JointState, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let state = JointState { q, qd: sroc::JVec::zeros() };
/// let reference = TaskReference::hold(&puma, &q);
/// for name in names() {
///     let mut c = by_name(name).unwrap();
///     let out = c.tick(&puma, &state, &reference);
///     assert!(out.command.iter().all(|x| x.is_finite()), "{name}");
/// }
/// ```
pub trait Controller: std::fmt::Debug {
    /// Name as used by the CLI and scenario files.
    fn name(&self) -> &'static str;
    /// Computes the command for the measured state and the reference.
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output;
    /// How far ahead (s) this controller would like the reference previewed
    /// ([`TaskReference::preview`]); `None` if it makes no use of a preview.
    fn preview_horizon(&self) -> Option<f64> {
        None
    }
    /// The Coulomb friction magnitudes `F̂ᵢ` (N·m or N) its momentum observer has learnt
    /// ([`FrictionEstimate::Coulomb`]); `None` for a controller without that estimate, or
    /// before its first tick.
    fn coulomb_estimate(&self) -> Option<JVec> {
        None
    }
}

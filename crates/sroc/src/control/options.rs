//! Controller options: named structs with `Default`, enums instead of flags, one `validate()`
//! each, and [`ControllerSpec`](super::ControllerSpec), the flat key/value form in which scenario files (`[controller]`,
//! with the `serde` feature), the CLI and bindings give them. Every default lives in a `Default`
//! impl here and nowhere else.

use crate::spatial::Vec6;
use thiserror::Error;

/// Default region threshold `σ0` on the singular values for the SVD direction source.
pub const DEFAULT_SIGMA0: f64 = 0.02;

/// An option is out of range, or a controller name is unknown.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OptionsError {
    /// A value is out of range; `key` is the [`ControllerSpec`](super::ControllerSpec) key (`null_gain`, `kp/kv`, …).
    #[error("{key}: {message}")]
    Invalid {
        /// The key.
        key: &'static str,
        /// What was expected, and what was given.
        message: String,
    },
    /// No controller of that name.
    #[error("unknown controller '{name}'; known: {known}")]
    UnknownController {
        /// The name asked for.
        name: String,
        /// Comma-separated registered names.
        known: String,
    },
}

impl OptionsError {
    /// The key of an [`OptionsError::Invalid`], `name` for an unknown controller.
    pub fn key(&self) -> &'static str {
        match self {
            OptionsError::Invalid { key, .. } => key,
            OptionsError::UnknownController { .. } => "name",
        }
    }
    /// What was expected (the message without its key).
    pub fn expected(&self) -> String {
        match self {
            OptionsError::Invalid { message, .. } => message.clone(),
            OptionsError::UnknownController { name, known } => format!("one of {known}, got \"{name}\""),
        }
    }
}

pub(super) fn invalid(key: &'static str, message: String) -> OptionsError {
    OptionsError::Invalid { key, message }
}

/// `x` finite and `≥ 0`, else an error naming `key`.
pub(super) fn non_negative(key: &'static str, x: f64) -> Result<(), OptionsError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, format!("a finite value ≥ 0, got {x}")))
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

impl Gains {
    /// Every gain finite and `> 0`.
    ///
    /// ```
    /// let mut g = sroc::control::Gains::default();
    /// assert!(g.validate().is_ok());
    /// g.kv[3] = 0.0;
    /// assert_eq!(g.validate().unwrap_err().key(), "kp/kv");
    /// ```
    pub fn validate(&self) -> Result<(), OptionsError> {
        if self.kp.iter().chain(self.kv.iter()).all(|x| x.is_finite() && *x > 0.0) {
            Ok(())
        } else {
            Err(invalid("kp/kv", "finite gains > 0".into()))
        }
    }
}

/// Damping schedule of the damped-least-squares controllers (`osc-dls`, `dls-rmrc`).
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

impl Default for Damping {
    /// `Adaptive { lambda_max: 0.05, epsilon: 0.05 }`.
    fn default() -> Self {
        Damping::Adaptive { lambda_max: 0.05, epsilon: 0.05 }
    }
}

impl Damping {
    /// `λ` (or `λ_max`) and `ε` finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            Damping::Constant(l) => non_negative("lambda", l),
            Damping::Adaptive { lambda_max, epsilon } => {
                non_negative("lambda", lambda_max)?;
                non_negative("epsilon", epsilon)
            }
        }
    }
    /// `λ²` at the smallest singular value `σ_min`.
    ///
    /// ```
    /// use sroc::control::Damping;
    /// let d = Damping::Adaptive { lambda_max: 0.1, epsilon: 0.05 };
    /// assert_eq!(d.lambda_sq(0.06), 0.0);                       // outside the band: undamped
    /// assert!((d.lambda_sq(0.0) - 0.01).abs() < 1e-15);          // λ_max² at the singularity
    /// assert!((Damping::Constant(0.2).lambda_sq(1.0) - 0.04).abs() < 1e-15);
    /// ```
    pub fn lambda_sq(&self, sigma_min: f64) -> f64 {
        match *self {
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
}

/// Null-space motion inside a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NullMotion {
    /// No null-space motion (the paper's comparison run).
    Off,
    /// Potential-driven null motion with joint damping.
    On {
        /// Potential gain `k_N` (1/s² at torque level, 1/s at velocity level).
        gain: f64,
        /// Joint damping `D` (1/s; torque level only).
        damping: f64,
    },
}

impl Default for NullMotion {
    /// `On { gain: 400, damping: 40 }` (torque level: critically damped at 20 rad/s, the task's
    /// bandwidth; the null torque is scaled into the torque headroom).
    fn default() -> Self {
        NullMotion::On { gain: 400.0, damping: 40.0 }
    }
}

impl NullMotion {
    /// Gain and damping finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            NullMotion::Off => Ok(()),
            NullMotion::On { gain, damping } => {
                non_negative("null_gain", gain)?;
                non_negative("null_damping", damping)
            }
        }
    }
}

/// How the null motion of a type II singularity turns its lost direction (the type I and
/// `σ_min` potentials are governed by [`NullMotion`] alone).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Escape {
    /// The angle potential `v₀ = ½ k_N (φ − π/2)²` with [`NullMotion`]'s gains, its turning sense
    /// chosen from the measured state (the helpful-sense rule; see the module docs).
    Angle,
    /// The branch escape: the wrist (or other type II) branch is decided from the pose previewed
    /// `horizon` seconds ahead ([`crate::control::TaskReference::preview`]) and committed; the
    /// null motion tracks `q*`, the inverse-kinematics solution of the current pose on that
    /// branch, with its differential-kinematics feed-forward,
    /// `τ₀ = A (q̈* + k_B (q* − q) + D_B (q̇* − q̇))`, scaled into the torque headroom (the
    /// decision, commitment and jump rules are in the docs of `control/branch.rs`, restated in
    /// `docs/algorithm.md` §3.2).
    Branch {
        /// Stiffness `k_B` toward `q*` (1/s²; 1/s at velocity level).
        gain: f64,
        /// Joint damping `D_B` (1/s; torque level only).
        damping: f64,
        /// Preview horizon (s).
        horizon: f64,
    },
}

impl Default for Escape {
    /// `Branch { gain: 900, damping: 60, horizon: 0.3 }` (critically damped at 30 rad/s).
    fn default() -> Self {
        Escape::Branch { gain: 900.0, damping: 60.0, horizon: 0.3 }
    }
}

impl Escape {
    /// Gains and horizon finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            Escape::Angle => Ok(()),
            Escape::Branch { gain, damping, horizon } => {
                non_negative("escape_gain", gain)?;
                non_negative("escape_damping", damping)?;
                non_negative("preview", horizon)
            }
        }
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

impl Transition {
    /// `0 < inner < 1` for a blend.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            Transition::Switch => Ok(()),
            Transition::Blend { inner } if inner > 0.0 && inner < 1.0 => Ok(()),
            Transition::Blend { inner } => Err(invalid("blend_inner", format!("0 < blend_inner < 1, got {inner}"))),
        }
    }
}

/// Where the lost directions come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DirectionSource {
    /// The robot's declared catalog (DH singular frames); falls back to the SVD (with
    /// [`DEFAULT_SIGMA0`]) if the robot declares none.
    Catalog,
    /// The SVD alone: directions of `U` with `σ < sigma0` (region `σ_min ≤ sigma0`). With no
    /// catalog type to go by, the null potential drives `σ_min` back up to `sigma0`
    /// (`∇v₀ = k_N (σ_min − σ0) ∇σ_min/|∇σ_min|²`, the gradient from
    /// [`crate::singularity::singular_value_gradient`]) and the [`WorkspaceLimit`] acts along
    /// `u_min` with `σ_min` as the measure (band capped at `2 σ0`).
    Svd {
        /// Region threshold on the singular values.
        sigma0: f64,
    },
}

impl DirectionSource {
    /// `sigma0` finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            DirectionSource::Catalog => Ok(()),
            DirectionSource::Svd { sigma0 } => non_negative("sigma0", sigma0),
        }
    }
}

/// The software workspace limit `|s_k| ≥ s0_k` of boundary singularities (eq. 16, 20).
///
/// Within `s0 ≤ |s_k| ≤ (1 + margin) s0` the components of the reference (desired velocity and
/// acceleration) and of the pose error along the lost direction `u_k` *toward* the singularity
/// are scaled by `γ = x (2 − x)`, `x = (|s_k| − s0) / (margin · s0)` in `sr-osc` (linear at the
/// boundary, so the arm settles there exponentially), `γ = 3x² − 2x³` in `sr-rmrc` and on the SVD
/// source, reaching 0 at the region boundary (and removed inside), so the velocity feedback
/// `K_v (ẋ_d − ẋ)` brakes the arm. The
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

impl WorkspaceLimit {
    /// The margin finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            WorkspaceLimit::Off => Ok(()),
            WorkspaceLimit::On { margin } => non_negative("workspace_margin", margin),
        }
    }
    /// The margin (0 when off).
    pub(crate) fn margin(&self) -> f64 {
        match *self {
            WorkspaceLimit::On { margin } => margin,
            WorkspaceLimit::Off => 0.0,
        }
    }
}

/// Where the error goes that a lost direction leaves: how a singular pass splits what it cannot
/// track between position and orientation.
///
/// Inside a region part of the reference's motion is out of reach: with `n` the left-null
/// direction of `J` (the wrench that does no work on any joint; near the locus the smallest left
/// singular vector), every error `e` the arm can keep satisfies `nᵀ e = c`, a component fixed by
/// the reference. Removing the task direction `u` from the task (the collapsed Jacobian) puts the
/// error along `u`: `e = (c / nᵀu) u`. The paper removes the physical direction of the
/// catalog's singular frame, which for a wrist singularity is a rotation, so the whole error is
/// orientation. With a characteristic length `L` the removed direction is instead the one of
/// least weighted error `|e_p|²/L² + |e_o|²` under `nᵀe = c`:
///
/// `u = W⁻¹ n / |W⁻¹ n|`,  `W = diag(I₃/L², I₃)`,  i.e. `u ∝ [L² n_p; n_o]`,
///
/// so `L` says how many metres of position error weigh as much as one radian of orientation
/// error (`L → 0`: all error in orientation; `L = 1 m`: the unit metric of the SVD source). With
/// several directions lost at once, `n` spans the left singular vectors of the smallest singular
/// values, one per lost direction, and each catalog direction is replaced by its projection on
/// `W⁻¹ span(n)`. Only the task direction removed is changed: the null potentials, the escape and
/// the workspace limit still use the catalog's physical direction. Boundary singularities
/// (`boundary = true`) keep it too: the reference beyond them is out of reach, not passing, and
/// the workspace limit clips it along the physical direction. The SVD source's directions are
/// `u_min` themselves, the `L = 1 m` split; `sr-osc` (and `sr-osc-svd`) and `sr-rmrc` split
/// them, `W⁻¹ u_min / |W⁻¹ u_min|`, where the run-time type test finds `σ_min`'s pair of type II,
/// and keep `u_min` on a type I loss (`sr-rmrc` computes `∇σ_min` for that test only then). Cost: one SVD of the task Jacobian
/// per tick while a catalog direction is lost (none outside the regions; none for the SVD
/// source, whose SVD the tick has).
///
/// `tools/pareto/pareto.py` computes, for a recorded reference, the least peak orientation error
/// any joint trajectory within the speed limits can have for a given peak position error;
/// `docs/pareto.md` places the controllers against it.
///
/// ```
/// use sroc::control::{ErrorSplit, SrOscOptions};
/// let o = SrOscOptions { error_split: ErrorSplit::Length { length: 0.3 }, ..Default::default() };
/// assert!(o.validate().is_ok());
/// let bad = SrOscOptions { error_split: ErrorSplit::Length { length: -1.0 }, ..Default::default() };
/// assert_eq!(bad.validate().unwrap_err().key(), "error_length");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ErrorSplit {
    /// The source's direction: the catalog's physical direction (the paper's), `u_min` for the
    /// SVD source.
    #[default]
    Source,
    /// The direction of least `|e_p|²/L² + |e_o|²`.
    Length {
        /// `L` (m), finite and `> 0`.
        length: f64,
    },
}

impl ErrorSplit {
    /// `length` finite and `> 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match *self {
            ErrorSplit::Source => Ok(()),
            ErrorSplit::Length { length } if length.is_finite() && length > 0.0 => Ok(()),
            ErrorSplit::Length { length } => Err(invalid("error_length", format!("a length > 0 (m), got {length}"))),
        }
    }
}

/// Options of [`crate::control::Osc`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OscOptions {
    /// Task gains.
    pub gains: Gains,
    /// Disturbance observer (default off).
    pub observer: super::Observer,
    /// Zero-order-hold compensation (default off).
    pub zoh: super::Zoh,
}

impl OscOptions {
    /// Checks every option.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()?;
        self.observer.validate()?;
        self.zoh.validate()
    }
}

/// Options of [`crate::control::OscDls`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OscDlsOptions {
    /// Task gains.
    pub gains: Gains,
    /// Damping schedule (default adaptive, `λ_max = 0.05`, `ε = 0.05`).
    pub damping: Damping,
    /// Disturbance observer (default off).
    pub observer: super::Observer,
    /// Zero-order-hold compensation (default off).
    pub zoh: super::Zoh,
}

impl OscDlsOptions {
    /// Checks every option.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()?;
        self.damping.validate()?;
        self.observer.validate()?;
        self.zoh.validate()
    }
}

/// Options of [`crate::control::SrOsc`].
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
    /// Type II null motion (default toward the previewed branch).
    pub escape: Escape,
    /// Fraction of each joint's torque limit the command may use before the null-space torque
    /// is scaled down (default 0.9; the task torque is never scaled here).
    pub headroom: f64,
    /// Joint limits and the posture of a redundant arm (default: limits honoured, posture held
    /// from the first tick).
    pub joint: super::JointObjectives,
    /// Disturbance observer (default off).
    pub observer: super::Observer,
    /// Zero-order-hold compensation (default off).
    pub zoh: super::Zoh,
    /// How a lost catalog direction's error splits between position and orientation (default:
    /// the catalog's physical direction).
    pub error_split: ErrorSplit,
}

impl Default for SrOscOptions {
    fn default() -> Self {
        SrOscOptions {
            gains: Gains::default(),
            null_motion: NullMotion::default(),
            transition: Transition::default(),
            source: DirectionSource::Catalog,
            workspace_limit: WorkspaceLimit::default(),
            escape: Escape::default(),
            headroom: 0.9,
            joint: super::JointObjectives::default(),
            observer: super::Observer::Off,
            zoh: super::Zoh::Off,
            error_split: ErrorSplit::Source,
        }
    }
}

impl SrOscOptions {
    /// Checks every option.
    ///
    /// ```
    /// use sroc::control::{SrOscOptions, Transition};
    /// let bad = SrOscOptions { transition: Transition::Blend { inner: 1.5 }, ..Default::default() };
    /// assert_eq!(bad.validate().unwrap_err().to_string(), "blend_inner: 0 < blend_inner < 1, got 1.5");
    /// ```
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()?;
        self.null_motion.validate()?;
        self.transition.validate()?;
        self.source.validate()?;
        self.workspace_limit.validate()?;
        self.escape.validate()?;
        self.observer.validate()?;
        self.zoh.validate()?;
        self.error_split.validate()?;
        if !(self.headroom > 0.0 && self.headroom <= 1.0) {
            return Err(invalid("headroom", format!("0 < headroom ≤ 1, got {}", self.headroom)));
        }
        self.joint.validate()
    }
}

/// Options of [`crate::control::SrRmrc`] and [`crate::control::DlsRmrc`].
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
    /// Type II null motion (`sr-rmrc`; default toward the previewed branch, `q̇₀ = k_B (q* − q)`
    /// with `k_B = 10 /s`, ramped by at most 0.05 rad/s per tick).
    pub escape: Escape,
    /// How a lost catalog direction's error splits between position and orientation (`sr-rmrc`;
    /// default: the catalog's physical direction).
    pub error_split: ErrorSplit,
}

impl Default for RmrcOptions {
    fn default() -> Self {
        RmrcOptions {
            gains: Gains::default(),
            null_motion: NullMotion::On { gain: 2.0, damping: 0.0 },
            transition: Transition::default(),
            damping: Damping::default(),
            workspace_limit: WorkspaceLimit::default(),
            escape: Escape::Branch { gain: 10.0, damping: 0.0, horizon: 0.3 },
            error_split: ErrorSplit::Source,
        }
    }
}

impl RmrcOptions {
    /// Checks every option.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()?;
        self.null_motion.validate()?;
        self.transition.validate()?;
        self.damping.validate()?;
        self.workspace_limit.validate()?;
        self.escape.validate()?;
        self.error_split.validate()
    }
}

//! Controller options: named structs with `Default`, enums instead of flags, one `validate()`
//! each, and [`ControllerSpec`], the flat key/value form in which scenario files (`[controller]`,
//! with the `serde` feature), the CLI and bindings give them. Every default lives in a `Default`
//! impl here and nowhere else.

use crate::spatial::Vec6;
use thiserror::Error;

/// Default region threshold `σ0` on the singular values for the SVD direction source.
pub const DEFAULT_SIGMA0: f64 = 0.02;

/// An option is out of range, or a controller name is unknown.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OptionsError {
    /// A value is out of range; `key` is the [`ControllerSpec`] key (`null_gain`, `kp/kv`, …).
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

fn invalid(key: &'static str, message: String) -> OptionsError {
    OptionsError::Invalid { key, message }
}

/// `x` finite and `≥ 0`, else an error naming `key`.
fn non_negative(key: &'static str, x: f64) -> Result<(), OptionsError> {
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
    /// Toward the configuration branch of the pose previewed `horizon` seconds ahead
    /// ([`crate::control::TaskReference::preview`]): `τ₀ = A (k_B (q* − q) − D_B q̇)` with `q*` the
    /// inverse-kinematics solution of that pose on the branch chosen at region entry (see the
    /// `sr-osc` docs for the decision rule), scaled into the torque headroom.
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

/// Options of [`crate::control::Osc`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OscOptions {
    /// Task gains.
    pub gains: Gains,
}

impl OscOptions {
    /// Checks every option.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()
    }
}

/// Options of [`crate::control::OscDls`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OscDlsOptions {
    /// Task gains.
    pub gains: Gains,
    /// Damping schedule (default adaptive, `λ_max = 0.05`, `ε = 0.05`).
    pub damping: Damping,
}

impl OscDlsOptions {
    /// Checks every option.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains.validate()?;
        self.damping.validate()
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
        self.escape.validate()
    }
}

/// One number or six (per task axis `[x, y, z, rx, ry, rz]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(untagged))]
pub enum PerAxis {
    /// The same value on every axis.
    Scalar(f64),
    /// Per axis.
    Axes([f64; 6]),
}

impl PerAxis {
    /// As a 6-vector.
    pub fn vec(&self) -> Vec6 {
        match self {
            PerAxis::Scalar(x) => Vec6::repeat(*x),
            PerAxis::Axes(a) => Vec6::from_column_slice(a),
        }
    }
}

/// A controller and its options in flat key/value form: the `[controller]` table of a scenario
/// file (deserialisable with the `serde` feature; unknown keys are errors), a CLI's or a
/// binding's keyword arguments. Every key but `name` is optional; a missing key takes the
/// default of the controller's options struct. Keys that a controller has no use for are
/// ignored by it, but every value given is validated ([`ControllerSpec::validate`]).
///
/// | key | applies to | meaning |
/// |---|---|---|
/// | `name` | all | registry name ([`crate::control::names`]) |
/// | `kp`, `kv` | all | task gains (1/s², 1/s), one value or six `[x y z rx ry rz]` |
/// | `null_motion` | `sr-*` | `"on"` / `"off"` |
/// | `null_gain`, `null_damping` | `sr-*` | `k_N`, `D` ([`NullMotion`]) |
/// | `transition`, `blend_inner` | `sr-*` | `"blend"` / `"switch"`, inner fraction ([`Transition`]) |
/// | `damping`, `lambda`, `epsilon` | `osc-dls`, `dls-rmrc` | `"adaptive"` / `"constant"`, `λ` or `λ_max`, `ε` ([`Damping`]) |
/// | `sigma0` | `sr-osc-svd` | SVD region threshold ([`DirectionSource::Svd`]) |
/// | `workspace_limit`, `workspace_margin` | `sr-*` | `"on"` / `"off"`, margin ([`WorkspaceLimit`]) |
/// | `escape`, `escape_gain`, `escape_damping`, `preview` | `sr-*` | `"branch"` / `"angle"`, `k_B`, `D_B`, horizon (s) ([`Escape`]) |
/// | `headroom` | `sr-osc`, `sr-osc-svd` | fraction of the torque limits the null torque may fill |
/// | `limits`, `limit_gain`, `limit_damping` | `sr-osc`, `sr-osc-svd` | `"on"` / `"off"`, `k_L`, `D_L` ([`super::LimitHandling`]) |
/// | `posture`, `posture_q`, `posture_gain`, `posture_damping` | `sr-osc`, `sr-osc-svd` (redundant arms) | `"hold"` / `"centre"` / `"off"` or a configuration, `k_P`, `D_P` ([`super::Posture`]) |
///
/// ```
/// use sroc::control::{from_spec, ControllerSpec};
/// let spec = ControllerSpec { name: "sr-osc".into(), null_gain: Some(40.0), ..Default::default() };
/// assert_eq!(from_spec(&spec).unwrap().name(), "sr-osc");
/// let bad = ControllerSpec { null_gain: Some(-1.0), ..spec };
/// assert_eq!(from_spec(&bad).unwrap_err().key(), "null_gain");
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(deny_unknown_fields))]
pub struct ControllerSpec {
    /// Controller name.
    pub name: String,
    /// Stiffness `K_p`.
    pub kp: Option<PerAxis>,
    /// Damping `K_v`.
    pub kv: Option<PerAxis>,
    /// `on` / `off`.
    pub null_motion: Option<String>,
    /// Null potential gain `k_N`.
    pub null_gain: Option<f64>,
    /// Null joint damping `D`.
    pub null_damping: Option<f64>,
    /// `blend` / `switch`.
    pub transition: Option<String>,
    /// Blend inner fraction.
    pub blend_inner: Option<f64>,
    /// `adaptive` / `constant`.
    pub damping: Option<String>,
    /// `λ` (constant) or `λ_max` (adaptive).
    pub lambda: Option<f64>,
    /// `ε` (adaptive).
    pub epsilon: Option<f64>,
    /// `σ0` for `sr-osc-svd`.
    pub sigma0: Option<f64>,
    /// `on` / `off`: software workspace limit at boundary singularities.
    pub workspace_limit: Option<String>,
    /// Its margin (fraction of `s0`).
    pub workspace_margin: Option<f64>,
    /// `branch` / `angle`: type II null motion ([`Escape`]).
    pub escape: Option<String>,
    /// `k_B` of [`Escape::Branch`].
    pub escape_gain: Option<f64>,
    /// `D_B` of [`Escape::Branch`].
    pub escape_damping: Option<f64>,
    /// Preview horizon of [`Escape::Branch`] (s).
    pub preview: Option<f64>,
    /// Torque headroom fraction of the null motion (`sr-osc`).
    pub headroom: Option<f64>,
    /// `on` / `off`: joint limits honoured (`sr-osc`).
    pub limits: Option<String>,
    /// `k_L` of the joint-limit potential.
    pub limit_gain: Option<f64>,
    /// `D_L` of the joint-limit potential.
    pub limit_damping: Option<f64>,
    /// `hold` / `centre` / `off`: posture of a redundant arm (`sr-osc`); or the posture itself as
    /// `posture_q`.
    pub posture: Option<String>,
    /// A fixed posture (one value per joint; overrides `posture`).
    pub posture_q: Option<Vec<f64>>,
    /// `k_P` of the posture.
    pub posture_gain: Option<f64>,
    /// `D_P` of the posture.
    pub posture_damping: Option<f64>,
}

fn choice<'a>(key: &'static str, given: Option<&'a str>, default: &'a str, allowed: [&str; 2]) -> Result<&'a str, OptionsError> {
    let v = given.unwrap_or(default);
    if allowed.contains(&v) {
        Ok(v)
    } else {
        Err(invalid(key, format!("\"{}\" or \"{}\", got \"{v}\"", allowed[0], allowed[1])))
    }
}

impl ControllerSpec {
    /// Every value given, validated against the generic defaults (so that a bad value is
    /// reported whichever controller runs).
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.gains()?;
        self.null_motion(NullMotion::default())?;
        self.transition(Transition::default())?;
        self.damping(Damping::default())?;
        self.sigma0()?;
        self.workspace_limit(WorkspaceLimit::default())?;
        self.escape(Escape::default())?;
        self.headroom(SrOscOptions::default().headroom)?;
        self.joint_objectives(super::JointObjectives::default())?;
        Ok(())
    }
    /// `escape`, `escape_gain`, `escape_damping`, `preview` over `default`.
    pub fn escape(&self, default: Escape) -> Result<Escape, OptionsError> {
        let (g, d, h) = match default {
            Escape::Branch { gain, damping, horizon } => (gain, damping, horizon),
            Escape::Angle => match Escape::default() {
                Escape::Branch { gain, damping, horizon } => (gain, damping, horizon),
                Escape::Angle => (0.0, 0.0, 0.0),
            },
        };
        let on = if matches!(default, Escape::Angle) { "angle" } else { "branch" };
        let branch = Escape::Branch {
            gain: self.escape_gain.unwrap_or(g),
            damping: self.escape_damping.unwrap_or(d),
            horizon: self.preview.unwrap_or(h),
        };
        branch.validate()?;
        Ok(match choice("escape", self.escape.as_deref(), on, ["branch", "angle"])? {
            "branch" => branch,
            _ => Escape::Angle,
        })
    }
    /// `limits`, `limit_gain`, `limit_damping`, `posture`, `posture_q`, `posture_gain`,
    /// `posture_damping` over `default`.
    pub fn joint_objectives(&self, default: super::JointObjectives) -> Result<super::JointObjectives, OptionsError> {
        use super::{LimitHandling, Posture};
        let (g, d) = match default.limits {
            LimitHandling::On { gain, damping } => (gain, damping),
            LimitHandling::Off => (400.0, 40.0),
        };
        let on = if matches!(default.limits, LimitHandling::Off) { "off" } else { "on" };
        let limits = match choice("limits", self.limits.as_deref(), on, ["on", "off"])? {
            "on" => LimitHandling::On { gain: self.limit_gain.unwrap_or(g), damping: self.limit_damping.unwrap_or(d) },
            _ => LimitHandling::Off,
        };
        let posture = match (&self.posture_q, self.posture.as_deref()) {
            (Some(q), _) => {
                if q.len() > crate::MAX_DOF || q.iter().any(|x| !x.is_finite()) {
                    return Err(invalid("posture_q", format!("at most {} finite joint values, got {:?}", crate::MAX_DOF, q)));
                }
                let mut t = crate::JVec::zeros();
                t.as_mut_slice()[..q.len()].copy_from_slice(q);
                Posture::Fixed(t)
            }
            (None, None) => default.posture,
            (None, Some("hold")) => Posture::HoldStart,
            (None, Some("centre")) => Posture::Centre,
            (None, Some("off")) => Posture::Off,
            (None, Some(x)) => return Err(invalid("posture", format!("\"hold\", \"centre\" or \"off\", got \"{x}\""))),
        };
        let o = super::JointObjectives {
            limits,
            posture,
            posture_gains: (self.posture_gain.unwrap_or(default.posture_gains.0), self.posture_damping.unwrap_or(default.posture_gains.1)),
        };
        o.validate()?;
        Ok(o)
    }
    /// `headroom` over `default`.
    pub fn headroom(&self, default: f64) -> Result<f64, OptionsError> {
        let h = self.headroom.unwrap_or(default);
        if h > 0.0 && h <= 1.0 {
            Ok(h)
        } else {
            Err(invalid("headroom", format!("0 < headroom ≤ 1, got {h}")))
        }
    }
    /// `kp`, `kv` over [`Gains::default`].
    pub fn gains(&self) -> Result<Gains, OptionsError> {
        let mut g = Gains::default();
        if let Some(kp) = &self.kp {
            g.kp = kp.vec();
        }
        if let Some(kv) = &self.kv {
            g.kv = kv.vec();
        }
        g.validate()?;
        Ok(g)
    }
    /// `null_motion`, `null_gain`, `null_damping` over `default` (a controller's default).
    pub fn null_motion(&self, default: NullMotion) -> Result<NullMotion, OptionsError> {
        let (g, d) = match default {
            NullMotion::On { gain, damping } => (gain, damping),
            NullMotion::Off => match NullMotion::default() {
                NullMotion::On { gain, damping } => (gain, damping),
                NullMotion::Off => (0.0, 0.0),
            },
        };
        let on = if matches!(default, NullMotion::Off) { "off" } else { "on" };
        let v = match choice("null_motion", self.null_motion.as_deref(), on, ["on", "off"])? {
            "on" => NullMotion::On { gain: self.null_gain.unwrap_or(g), damping: self.null_damping.unwrap_or(d) },
            _ => NullMotion::Off,
        };
        // Values given are checked even when the motion is off.
        non_negative("null_gain", self.null_gain.unwrap_or(g))?;
        non_negative("null_damping", self.null_damping.unwrap_or(d))?;
        v.validate()?;
        Ok(v)
    }
    /// `transition`, `blend_inner` over `default`.
    pub fn transition(&self, default: Transition) -> Result<Transition, OptionsError> {
        let inner = match default {
            Transition::Blend { inner } => inner,
            Transition::Switch => match Transition::default() {
                Transition::Blend { inner } => inner,
                Transition::Switch => 0.5,
            },
        };
        let d = if matches!(default, Transition::Switch) { "switch" } else { "blend" };
        let v = match choice("transition", self.transition.as_deref(), d, ["blend", "switch"])? {
            "blend" => Transition::Blend { inner: self.blend_inner.unwrap_or(inner) },
            _ => Transition::Switch,
        };
        if let Some(x) = self.blend_inner {
            Transition::Blend { inner: x }.validate()?;
        }
        v.validate()?;
        Ok(v)
    }
    /// `damping`, `lambda`, `epsilon` over `default`.
    pub fn damping(&self, default: Damping) -> Result<Damping, OptionsError> {
        let (l, e) = match default {
            Damping::Adaptive { lambda_max, epsilon } => (lambda_max, epsilon),
            Damping::Constant(l) => match Damping::default() {
                Damping::Adaptive { epsilon, .. } => (l, epsilon),
                Damping::Constant(_) => (l, 0.0),
            },
        };
        let d = if matches!(default, Damping::Constant(_)) { "constant" } else { "adaptive" };
        let lambda = self.lambda.unwrap_or(l);
        non_negative("lambda", lambda)?;
        let v = match choice("damping", self.damping.as_deref(), d, ["adaptive", "constant"])? {
            "adaptive" => Damping::Adaptive { lambda_max: lambda, epsilon: self.epsilon.unwrap_or(e) },
            _ => Damping::Constant(lambda),
        };
        non_negative("epsilon", self.epsilon.unwrap_or(e))?;
        v.validate()?;
        Ok(v)
    }
    /// `sigma0` (default [`DEFAULT_SIGMA0`]).
    pub fn sigma0(&self) -> Result<f64, OptionsError> {
        let s = self.sigma0.unwrap_or(DEFAULT_SIGMA0);
        non_negative("sigma0", s)?;
        Ok(s)
    }
    /// `workspace_limit`, `workspace_margin` over `default`.
    pub fn workspace_limit(&self, default: WorkspaceLimit) -> Result<WorkspaceLimit, OptionsError> {
        let m = match default {
            WorkspaceLimit::On { margin } => margin,
            WorkspaceLimit::Off => WorkspaceLimit::default().margin(),
        };
        let d = if matches!(default, WorkspaceLimit::Off) { "off" } else { "on" };
        let margin = self.workspace_margin.unwrap_or(m);
        non_negative("workspace_margin", margin)?;
        let v = match choice("workspace_limit", self.workspace_limit.as_deref(), d, ["on", "off"])? {
            "on" => WorkspaceLimit::On { margin },
            _ => WorkspaceLimit::Off,
        };
        v.validate()?;
        Ok(v)
    }
    /// The options of `osc`.
    pub fn osc_options(&self) -> Result<OscOptions, OptionsError> {
        let o = OscOptions { gains: self.gains()? };
        o.validate()?;
        Ok(o)
    }
    /// The options of `osc-dls`.
    pub fn osc_dls_options(&self) -> Result<OscDlsOptions, OptionsError> {
        let d = OscDlsOptions::default();
        let o = OscDlsOptions { gains: self.gains()?, damping: self.damping(d.damping)? };
        o.validate()?;
        Ok(o)
    }
    /// The options of `sr-osc` (`source` = catalog) or `sr-osc-svd` (`source` = SVD with
    /// `sigma0`).
    pub fn sr_osc_options(&self, source: DirectionSource) -> Result<SrOscOptions, OptionsError> {
        let d = SrOscOptions::default();
        let source = match source {
            DirectionSource::Svd { .. } => DirectionSource::Svd { sigma0: self.sigma0()? },
            DirectionSource::Catalog => DirectionSource::Catalog,
        };
        let o = SrOscOptions {
            gains: self.gains()?,
            null_motion: self.null_motion(d.null_motion)?,
            transition: self.transition(d.transition)?,
            source,
            workspace_limit: self.workspace_limit(d.workspace_limit)?,
            escape: self.escape(d.escape)?,
            headroom: self.headroom(d.headroom)?,
            joint: self.joint_objectives(d.joint)?,
        };
        o.validate()?;
        Ok(o)
    }
    /// The options of `sr-rmrc` and `dls-rmrc`.
    pub fn rmrc_options(&self) -> Result<RmrcOptions, OptionsError> {
        let d = RmrcOptions::default();
        let o = RmrcOptions {
            gains: self.gains()?,
            null_motion: self.null_motion(d.null_motion)?,
            transition: self.transition(d.transition)?,
            damping: self.damping(d.damping)?,
            workspace_limit: self.workspace_limit(d.workspace_limit)?,
            escape: self.escape(d.escape)?,
        };
        o.validate()?;
        Ok(o)
    }
}

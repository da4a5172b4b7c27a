//! [`ControllerSpec`]: the flat key/value form of every controller's options (a scenario
//! file's `[controller]` table with the `serde` feature, the CLI's and the bindings' keyword
//! arguments), resolved over the options' `Default`s with their `validate()`.

use super::options::{invalid, non_negative};
use super::{
    CoulombEstimate, Damping, DirectionSource, ErrorSplit, Escape, FrictionEstimate, Gains, NullMotion, Observer, ObserverOptions,
    OptionsError, OscDlsOptions, OscOptions, RmrcOptions, SrOscOptions, Transition, WorkspaceLimit, Zoh, ZohOptions, DEFAULT_SIGMA0,
};
use crate::spatial::Vec6;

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
/// | `observer`, `observer_gain`, `observer_period` | torque controllers | `"off"` / `"momentum"`, `K_O` (1/s), control period (s) ([`Observer`]) |
/// | `friction`, `friction_velocity`, `friction_rate`, `friction_high_pass`, `friction_max` | torque controllers with `observer = "momentum"` | `"off"` / `"coulomb"`, `v_c` (rad/s), `γ` (1/s), `ω_f` (rad/s), bound as a fraction of the torque limit ([`super::CoulombEstimate`]) |
/// | `zoh`, `zoh_period` | torque controllers | `"off"` / `"predict"`, control period (s) ([`Zoh`]) |
/// | `error_length` | `sr-osc`, `sr-rmrc` | characteristic length `L` (m) that splits a lost catalog direction's error between position and orientation ([`ErrorSplit`]; absent: the physical direction; on SVD regions `sr-osc` splits `u_min` where the loss is of type II) |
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
    /// `off` / `momentum`: disturbance observer around a torque controller ([`Observer`]).
    pub observer: Option<String>,
    /// `K_O` of the momentum observer (1/s).
    pub observer_gain: Option<f64>,
    /// The control period the observer integrates over (s; a scenario fills in its own).
    pub observer_period: Option<f64>,
    /// `off` / `coulomb`: the observer's online Coulomb friction estimate
    /// ([`super::FrictionEstimate`]).
    pub friction: Option<String>,
    /// `v_c` of the friction estimate (rad/s).
    pub friction_velocity: Option<f64>,
    /// `γ` of the friction estimate (1/s).
    pub friction_rate: Option<f64>,
    /// `ω_f` of the friction estimate's high-pass (rad/s).
    pub friction_high_pass: Option<f64>,
    /// Bound of the friction estimate, as a fraction of the torque limit.
    pub friction_max: Option<f64>,
    /// `off` / `predict`: zero-order-hold compensation of a torque controller ([`Zoh`]).
    pub zoh: Option<String>,
    /// The control period the command is held for (s; a scenario fills in its own).
    pub zoh_period: Option<f64>,
    /// Characteristic length `L` (m) of [`ErrorSplit::Length`]; absent: [`ErrorSplit::Source`].
    pub error_length: Option<f64>,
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
        self.observer()?;
        self.zoh()?;
        self.error_split()?;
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
    /// The disturbance observer ([`Observer`]; off unless `observer = "momentum"`), with the
    /// Coulomb friction estimate if `friction = "coulomb"` ([`FrictionEstimate`]).
    ///
    /// ```
    /// use sroc::control::{ControllerSpec, FrictionEstimate, Observer};
    /// let s = ControllerSpec { observer: Some("momentum".into()), friction: Some("coulomb".into()), friction_rate: Some(50.0), ..Default::default() };
    /// let Observer::Momentum(o) = s.observer().unwrap() else { panic!() };
    /// let FrictionEstimate::Coulomb(c) = o.friction else { panic!() };
    /// assert_eq!((c.rate, c.velocity), (50.0, 0.01));
    /// // The estimate needs the observer; its values are checked even when it is off.
    /// let alone = ControllerSpec { friction: Some("coulomb".into()), ..Default::default() };
    /// assert_eq!(alone.observer().unwrap_err().key(), "friction");
    /// let bad = ControllerSpec { friction_velocity: Some(-0.01), ..Default::default() };
    /// assert_eq!(bad.observer().unwrap_err().key(), "friction_velocity");
    /// let bad = ControllerSpec { observer: Some("momentum".into()), friction: Some("stiction".into()), ..Default::default() };
    /// assert_eq!(bad.observer().unwrap_err().key(), "friction");
    /// ```
    pub fn observer(&self) -> Result<Observer, OptionsError> {
        let d = ObserverOptions::default();
        let c = CoulombEstimate::default();
        let coulomb = CoulombEstimate {
            velocity: self.friction_velocity.unwrap_or(c.velocity),
            rate: self.friction_rate.unwrap_or(c.rate),
            high_pass: self.friction_high_pass.unwrap_or(c.high_pass),
            max_fraction: self.friction_max.unwrap_or(c.max_fraction),
            ..c
        };
        let friction = match choice("friction", self.friction.as_deref(), "off", ["off", "coulomb"])? {
            "coulomb" => FrictionEstimate::Coulomb(coulomb),
            _ => FrictionEstimate::Off,
        };
        let o = ObserverOptions { gain: self.observer_gain.unwrap_or(d.gain), period: self.observer_period.unwrap_or(d.period), friction };
        // The estimate's values are checked whether or not it is on.
        ObserverOptions { friction: FrictionEstimate::Coulomb(coulomb), ..o }.validate()?;
        Ok(match choice("observer", self.observer.as_deref(), "off", ["off", "momentum"])? {
            "momentum" => Observer::Momentum(o),
            _ if matches!(friction, FrictionEstimate::Coulomb(_)) => {
                return Err(invalid("friction", "\"coulomb\" needs the momentum observer (observer = \"momentum\")".to_string()))
            }
            _ => Observer::Off,
        })
    }
    /// The zero-order-hold compensation ([`Zoh`]; off unless `zoh = "predict"`).
    pub fn zoh(&self) -> Result<Zoh, OptionsError> {
        let o = ZohOptions { period: self.zoh_period.unwrap_or(ZohOptions::default().period) };
        Zoh::Predict(o).validate()?;
        Ok(match choice("zoh", self.zoh.as_deref(), "off", ["off", "predict"])? {
            "predict" => Zoh::Predict(o),
            _ => Zoh::Off,
        })
    }
    /// The error split of a lost catalog direction ([`ErrorSplit`]; the physical direction
    /// unless `error_length` is given).
    pub fn error_split(&self) -> Result<ErrorSplit, OptionsError> {
        let e = match self.error_length {
            Some(length) => ErrorSplit::Length { length },
            None => ErrorSplit::Source,
        };
        e.validate()?;
        Ok(e)
    }
    /// The options of `osc`.
    pub fn osc_options(&self) -> Result<OscOptions, OptionsError> {
        let o = OscOptions { gains: self.gains()?, observer: self.observer()?, zoh: self.zoh()? };
        o.validate()?;
        Ok(o)
    }
    /// The options of `osc-dls`.
    pub fn osc_dls_options(&self) -> Result<OscDlsOptions, OptionsError> {
        let d = OscDlsOptions::default();
        let o = OscDlsOptions { gains: self.gains()?, damping: self.damping(d.damping)?, observer: self.observer()?, zoh: self.zoh()? };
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
            observer: self.observer()?,
            zoh: self.zoh()?,
            error_split: self.error_split()?,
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
            error_split: self.error_split()?,
        };
        o.validate()?;
        Ok(o)
    }
}

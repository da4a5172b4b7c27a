//! Scenario files (TOML): robot, initial configuration, trajectory, controller and its options,
//! plant perturbations, rates and duration. Unknown keys, missing fields and out-of-range values
//! are errors naming the key (`segments[1].duration: expected a duration in (0, 1e7] s, got -1`).
//!
//! ```toml
//! name = "wrist-escape"
//! description = "The paper's §8 experiment"
//! robot = "puma560"             # built-in name, or a robot file relative to this file
//! duration = 4.5                # optional; default: the trajectory's length (run bounds below)
//!
//! [initial]
//! pose = "qz"                   # or: q = [0, 0, 0, 0, 0, 0] (|q| ≤ 1e3); inside the joint limits
//!
//! [rates]                       # optional
//! control_dt = 0.001            # s, in [1e-5, 0.1]
//! plant_dt = 0.0002             # s, divides control_dt into at most 1000 steps
//! integrator = "rk4"            # or "semi-implicit-euler"
//!
//! [controller]
//! name = "sr-osc"               # osc, osc-dls, sr-osc, sr-osc-svd, sr-rmrc, dls-rmrc
//! kp = 400.0                    # 1/s², scalar or 6 per-axis values [x y z rx ry rz]
//! kv = 40.0                     # 1/s
//! null_motion = "on"            # or "off"   (sr-*)
//! null_gain = 25.0              # sr-osc: 1/s²; sr-rmrc: 1/s
//! null_damping = 10.0           # 1/s (sr-osc)
//! transition = "blend"          # or "switch" (sr-*)
//! blend_inner = 0.5             # fraction of s0 fully collapsed (blend)
//! damping = "adaptive"          # or "constant" (osc-dls, dls-rmrc)
//! lambda = 0.05                 # damping λ (constant) or λ_max (adaptive)
//! epsilon = 0.05                # adaptive threshold on σ_min
//! sigma0 = 0.02                 # sr-osc-svd region threshold on σ
//! workspace_limit = "on"        # or "off": |s| ≥ s0 at boundary singularities (sr-osc, sr-rmrc)
//! workspace_margin = 4.0        # slowing band above s0, as a multiple of s0
//!
//! [plant]                       # optional: how the simulated robot differs from the model
//! mass_scale = 1.0              # in [1e-3, 1e3]
//! inertia_scale = 1.0           # in [1e-3, 1e3]
//! com_offset = [0.0, 0.0, 0.0]  # m, link frame, every link with mass; |x| ≤ 1e3
//! extra_viscous = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # N m s/rad, in [0, 1e9]
//! saturation = "limits"         # or "none"
//! noise_q = 0.0                 # rad (std. dev.), in [0, 1]
//! noise_qd = 0.0                # rad/s, in [0, 100]
//! seed = 1
//! delay_ticks = 0               # 0 to 10 control ticks
//! coulomb = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # N m, Coulomb friction the controller does not model, in [0, 1e9]
//!
//! [campaign]                    # optional: ranges of `sroc campaign`'s perturbations (defaults shown)
//! noise_q = 1e-4                # rad, largest encoder noise σ
//! noise_qd = 1e-3               # rad/s
//! delay_ticks = 2               # largest delay
//! mass_scale = [0.8, 1.2]
//! inertia_scale = [0.8, 1.2]
//! com_offset = 0.01             # m, largest COM offset
//! viscous_fraction = 0.01       # extra viscous friction ≤ this × torque limit per rad/s
//! coulomb_fraction = 0.02       # Coulomb friction ≤ this × torque limit
//!
//! [outputs]                     # optional: what `sroc simulate` writes besides summary.json
//! timeseries = true             # timeseries.csv
//! decimate = 1                  # every n-th control tick in the CSV (at most 2e6 rows)
//! plots = true                  # errors.png, joints.png, torques.png
//!
//! [[segments]]
//! type = "cartesian"            # relative move with quintic timing
//! duration = 3.0                # s, in (0, 1e7]
//! translate = [-0.15, 0.0, 0.0] # m, in `frame`; |x| ≤ 1e3
//! axis = [1.0, 0.0, 0.0]        # rotation axis, in `frame` (any non-zero finite vector)
//! angle_deg = 15.0              # |angle| ≤ 3600
//! frame = "start:4"             # "base", or "start:K": DH frame K at the segment's start
//!
//! [[segments]]
//! type = "hold"                 # every scenario ends with a hold of at least 1 s
//! duration = 1.5
//! ```
//! A `type = "joint"` segment takes `duration` and `q = [...]` (|q| ≤ 1e3) or `pose = "..."`;
//! joint segments must come before Cartesian ones.
//!
//! The ranges are physically meaningful magnitudes (`sroc::model::bounds` for lengths and joint
//! positions, the constants of this module for the rest); a run is further bounded by
//! [`Simulation::validate`]: at most 2·10⁷ control ticks and 10⁸ plant steps, so that no file can
//! ask for more than about 10 minutes of computing.

use crate::plant::{Integrator, Perturbation, Plant};
use crate::run::{Noise, Saturation, SimError, Simulation};
use crate::trajectory::{MoveFrame, Segment, Trajectory};
use serde::Deserialize;
use sroc::control::{self, BoxedController, ControllerSpec, OptionsError};
use sroc::model::bounds::{self, MAX_JOINT_POSITION, MAX_LENGTH, MAX_VISCOUS};
use sroc::model::{FrameId, Model};
use sroc::spatial::Vec3;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Longest segment (s): 10⁷ s, beyond what [`Simulation::validate`] lets a run simulate.
pub const MAX_SEGMENT_DURATION: f64 = 1e7;
/// Largest rotation of a Cartesian segment (degrees): ten turns.
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Plant mass and inertia factors lie in `[1 / MAX_SCALE, MAX_SCALE]`.
pub const MAX_SCALE: f64 = 1e3;
/// Largest standard deviation of the noise on `q` (rad).
pub const MAX_NOISE_Q: f64 = 1.0;
/// Largest standard deviation of the noise on `q̇` (rad/s).
pub const MAX_NOISE_QD: f64 = 100.0;
/// Largest Coulomb friction torque (N·m).
pub const MAX_COULOMB: f64 = 1e9;

/// A number as messages show it: plain unless very large or small (`1e300`, not 301 digits).
pub(crate) fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Errors reading or validating a scenario; each names the file and key.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("{path}: cannot read the file: {source}")]
    Read {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax, unknown key, missing field or wrong type.
    #[error("{origin}: {message}")]
    Parse {
        /// File.
        origin: String,
        /// toml's message (with line and column).
        message: String,
    },
    /// A value is out of range.
    #[error("{origin}: {key}: {message}")]
    Invalid {
        /// File.
        origin: String,
        /// Key.
        key: String,
        /// What was expected.
        message: String,
    },
    /// The robot could not be loaded.
    #[error("{origin}: robot: {source}")]
    Robot {
        /// File.
        origin: String,
        /// Cause.
        source: sroc_io::IoError,
    },
}

/// `[initial]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// A named pose of the robot.
    pub pose: Option<String>,
    /// Joint positions.
    pub q: Option<Vec<f64>>,
}

/// `[rates]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Rates {
    /// Control period (s).
    pub control_dt: f64,
    /// Plant step (s).
    pub plant_dt: f64,
    /// `rk4` or `semi-implicit-euler`.
    pub integrator: String,
}

impl Default for Rates {
    fn default() -> Self {
        Rates { control_dt: 1e-3, plant_dt: 2e-4, integrator: "rk4".into() }
    }
}

/// `[plant]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// Mass factor.
    pub mass_scale: f64,
    /// Inertia factor.
    pub inertia_scale: f64,
    /// COM offset (m).
    pub com_offset: [f64; 3],
    /// Extra viscous friction per joint.
    pub extra_viscous: Vec<f64>,
    /// `limits` / `none`.
    pub saturation: String,
    /// Noise on q.
    pub noise_q: f64,
    /// Noise on q̇.
    pub noise_qd: f64,
    /// Seed.
    pub seed: u64,
    /// Delay ticks.
    pub delay_ticks: usize,
    /// Coulomb friction per joint (N·m), unknown to the controller.
    pub coulomb: Vec<f64>,
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            com_offset: [0.0; 3],
            extra_viscous: Vec::new(),
            saturation: "limits".into(),
            noise_q: 0.0,
            noise_qd: 0.0,
            seed: 1,
            delay_ticks: 0,
            coulomb: Vec::new(),
        }
    }
}

/// `[outputs]`: what `sroc simulate` writes besides `summary.json` (always written).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Outputs {
    /// Write `timeseries.csv`.
    pub timeseries: bool,
    /// Write every `decimate`-th control tick to the CSV (≥ 1).
    pub decimate: usize,
    /// Draw the PNG plots.
    pub plots: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs { timeseries: true, decimate: 1, plots: true }
    }
}

/// `[[segments]]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum SegmentSpec {
    /// Relative Cartesian move.
    Cartesian {
        /// s.
        duration: f64,
        /// m.
        #[serde(default)]
        translate: [f64; 3],
        /// Rotation axis.
        #[serde(default = "default_axis")]
        axis: [f64; 3],
        /// Degrees.
        #[serde(default)]
        angle_deg: f64,
        /// `base` or `start:K`.
        #[serde(default = "default_frame")]
        frame: String,
    },
    /// Joint-space move.
    Joint {
        /// s.
        duration: f64,
        /// Target.
        q: Option<Vec<f64>>,
        /// Target pose name.
        pose: Option<String>,
    },
    /// Stand still.
    Hold {
        /// s.
        duration: f64,
    },
}

fn default_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn default_frame() -> String {
    "base".into()
}

/// A scenario file, parsed (not yet validated against its robot; see [`Scenario::build`]).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Robot (built-in name or file).
    pub robot: String,
    /// Simulated time (s).
    pub duration: Option<f64>,
    /// Initial configuration.
    pub initial: Initial,
    /// Rates.
    #[serde(default)]
    pub rates: Rates,
    /// Controller.
    pub controller: ControllerSpec,
    /// Plant.
    #[serde(default)]
    pub plant: PlantSpec,
    /// Trajectory.
    pub segments: Vec<SegmentSpec>,
    /// What `sroc simulate` writes.
    #[serde(default)]
    pub outputs: Outputs,
    /// Perturbation ranges of `sroc campaign` ([`crate::campaign::Ranges`]).
    #[serde(default)]
    pub campaign: crate::campaign::Ranges,
    /// Where the file was read from (for errors and relative paths).
    #[serde(skip)]
    pub origin: String,
    #[serde(skip)]
    dir: Option<PathBuf>,
}

impl Scenario {
    /// Reads a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read { path: path.display().to_string(), source })?;
        let mut s = Scenario::parse(&text, &path.display().to_string())?;
        s.dir = path.parent().map(|p| p.to_path_buf());
        Ok(s)
    }

    /// Parses scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let mut s: Scenario = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { origin: origin.into(), message: e.to_string().trim_end().to_string() })?;
        s.origin = origin.into();
        Ok(s)
    }

    fn invalid(&self, key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid { origin: self.origin.clone(), key: key.into(), message: message.into() }
    }

    /// Loads the robot named by the scenario.
    pub fn robot(&self) -> Result<Model, ScenarioError> {
        let name = &self.robot;
        let resolved = match (&self.dir, name.ends_with(".toml") || name.ends_with(".urdf")) {
            (Some(d), true) if !Path::new(name).is_absolute() => d.join(name).display().to_string(),
            _ => name.clone(),
        };
        sroc_io::resolve_robot(&resolved).map_err(|source| ScenarioError::Robot { origin: self.origin.clone(), source })
    }

    /// The controller of the scenario (or `name_override`), with the scenario's options
    /// ([`ControllerSpec`]: every key's default and range is that of the controller's options).
    pub fn controller(&self, name_override: Option<&str>) -> Result<BoxedController, ScenarioError> {
        let mut spec = self.controller.clone();
        if let Some(name) = name_override {
            spec.name = name.to_string();
        }
        // The observer integrates over the scenario's control period unless told otherwise.
        if spec.observer.as_deref() == Some("momentum") {
            spec.observer_period.get_or_insert(self.rates.control_dt);
        }
        // So does the zero-order-hold compensation: the command is held for that period.
        if spec.zoh.as_deref() == Some("predict") {
            spec.zoh_period.get_or_insert(self.rates.control_dt);
        }
        control::from_spec(&spec).map_err(|e| match e {
            OptionsError::UnknownController { .. } => {
                self.invalid(if name_override.is_some() { "--controller" } else { "controller.name" }, e.expected())
            }
            OptionsError::Invalid { key, message } => self.invalid(format!("controller.{key}"), message),
        })
    }

    /// Validates everything against the robot and builds the simulation.
    pub fn build(&self, controller_override: Option<&str>) -> Result<Simulation, ScenarioError> {
        let model = self.robot()?;
        let n = model.dof();
        let q0 = match (&self.initial.pose, &self.initial.q) {
            (Some(p), None) => model.pose(p).map_err(|e| self.invalid("initial.pose", e.to_string()))?,
            (None, Some(q)) => {
                let v = model.joint_vector("initial.q", q).map_err(|e| self.invalid("initial.q", e.to_string()))?;
                self.check_positions("initial.q", q)?;
                v
            }
            _ => return Err(self.invalid("initial", "exactly one of `pose` or `q`")),
        };
        let initial_key = if self.initial.pose.is_some() { "initial.pose" } else { "initial.q" };
        let mut segments = Vec::new();
        let mut seen_cartesian = false;
        for (i, s) in self.segments.iter().enumerate() {
            let key = |k: &str| format!("segments[{i}].{k}");
            let dur = match s {
                SegmentSpec::Cartesian { duration, .. } | SegmentSpec::Joint { duration, .. } | SegmentSpec::Hold { duration } => *duration,
            };
            if !(dur.is_finite() && dur > 0.0 && dur <= MAX_SEGMENT_DURATION) {
                return Err(
                    self.invalid(key("duration"), format!("expected a duration in (0, {MAX_SEGMENT_DURATION:e}] s, got {}", num(dur)))
                );
            }
            segments.push(match s {
                SegmentSpec::Cartesian { translate, axis, angle_deg, frame, .. } => {
                    seen_cartesian = true;
                    if translate.iter().chain(axis.iter()).chain(std::iter::once(angle_deg)).any(|x| !x.is_finite()) {
                        return Err(self.invalid(key("translate/axis/angle_deg"), "finite numbers"));
                    }
                    if let Some((_, x)) = bounds::first_beyond(translate, MAX_LENGTH) {
                        return Err(self.invalid(key("translate"), format!("components in m within ±{MAX_LENGTH:e}, got {}", num(x))));
                    }
                    if !(angle_deg.abs() <= MAX_ANGLE_DEG) {
                        return Err(
                            self.invalid(key("angle_deg"), format!("an angle within ±{MAX_ANGLE_DEG} degrees, got {}", num(*angle_deg)))
                        );
                    }
                    // Scaled first, so that no finite axis overflows when normalised.
                    let ax = Vec3::from(*axis);
                    let ax = if ax.amax() > 0.0 { ax / ax.amax() } else { ax };
                    if *angle_deg != 0.0 && ax.norm() < 1e-9 {
                        return Err(self.invalid(key("axis"), "a non-zero rotation axis"));
                    }
                    let frame = match frame.as_str() {
                        "base" => MoveFrame::Base,
                        f => match f.strip_prefix("start:").and_then(|k| k.parse::<usize>().ok()) {
                            Some(k) if k <= n => MoveFrame::AtStart(if k == 0 { FrameId::Base } else { FrameId::Link(k) }),
                            _ => return Err(self.invalid(key("frame"), format!("\"base\" or \"start:K\" with K in 0..={n}, got \"{f}\""))),
                        },
                    };
                    let ax = if ax.norm() > 0.0 { ax.normalize() } else { Vec3::z() };
                    Segment::Cartesian {
                        duration: dur,
                        translation: Vec3::from(*translate),
                        axis: ax,
                        angle: angle_deg.to_radians(),
                        frame,
                    }
                }
                SegmentSpec::Joint { q, pose, .. } => {
                    if seen_cartesian {
                        return Err(self.invalid(key("type"), "joint segments must come before Cartesian ones"));
                    }
                    let target = match (pose, q) {
                        (Some(p), None) => model.pose(p).map_err(|e| self.invalid(key("pose"), e.to_string()))?,
                        (None, Some(q)) => {
                            let v = model.joint_vector("q", q).map_err(|e| self.invalid(key("q"), e.to_string()))?;
                            self.check_positions(&key("q"), q)?;
                            v
                        }
                        _ => return Err(self.invalid(key("q"), "exactly one of `q` or `pose`")),
                    };
                    Segment::Joint { duration: dur, q: target }
                }
                SegmentSpec::Hold { .. } => Segment::Hold { duration: dur },
            });
        }
        match segments.last() {
            Some(Segment::Hold { duration }) if *duration >= 1.0 => {}
            _ => return Err(self.invalid("segments", "the last segment must be a hold of at least 1 s")),
        }
        self.campaign.validate().map_err(|(key, message)| self.invalid(key, message))?;
        if self.outputs.decimate == 0 {
            return Err(self.invalid("outputs.decimate", "a positive tick count (1 = every tick)"));
        }
        let r = &self.rates;
        let integrator = match r.integrator.as_str() {
            "rk4" => Integrator::Rk4,
            "semi-implicit-euler" => Integrator::SemiImplicitEuler,
            x => return Err(self.invalid("rates.integrator", format!("\"rk4\" or \"semi-implicit-euler\", got \"{x}\""))),
        };
        let p = &self.plant;
        for (k, v) in [("plant.mass_scale", p.mass_scale), ("plant.inertia_scale", p.inertia_scale)] {
            if !(v.is_finite() && (1.0 / MAX_SCALE..=MAX_SCALE).contains(&v)) {
                return Err(self.invalid(k, format!("a factor in [{:e}, {MAX_SCALE:e}], got {}", 1.0 / MAX_SCALE, num(v))));
            }
        }
        if let Some((_, x)) = bounds::first_beyond(&p.com_offset, MAX_LENGTH) {
            return Err(self.invalid("plant.com_offset", format!("components in m within ±{MAX_LENGTH:e}, got {}", num(x))));
        }
        for (k, v, max, unit) in [("plant.noise_q", p.noise_q, MAX_NOISE_Q, "rad"), ("plant.noise_qd", p.noise_qd, MAX_NOISE_QD, "rad/s")] {
            if !(v.is_finite() && v >= 0.0 && v <= max) {
                return Err(self.invalid(k, format!("a standard deviation in [0, {max}] {unit}, got {}", num(v))));
            }
        }
        for (key, v, max) in [("plant.extra_viscous", &p.extra_viscous, MAX_VISCOUS), ("plant.coulomb", &p.coulomb, MAX_COULOMB)] {
            if !v.is_empty() && v.len() != n {
                return Err(self.invalid(key, format!("{n} values (one per joint), got {}", v.len())));
            }
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0 && **x <= max)) {
                return Err(self.invalid(key, format!("values in [0, {max:e}], got {}", num(*x))));
            }
        }
        let saturation = match p.saturation.as_str() {
            "limits" => Saturation::AtLimits,
            "none" => Saturation::None,
            x => return Err(self.invalid("plant.saturation", format!("\"limits\" or \"none\", got \"{x}\""))),
        };
        let pert = Perturbation {
            mass_scale: p.mass_scale,
            inertia_scale: p.inertia_scale,
            com_offset: Vec3::from(p.com_offset),
            extra_viscous: p.extra_viscous.clone(),
            coulomb: p.coulomb.clone(),
        };
        let plant_model = pert.apply(&model).map_err(|e| self.invalid("plant", e.to_string()))?;
        let trajectory = Trajectory::new(&model, &q0, &segments);
        let duration = self.duration.unwrap_or(trajectory.duration());
        let controller = self.controller(controller_override)?;
        let mut sim = Simulation::new(model, q0, controller, trajectory);
        sim.plant = Plant::new(plant_model, q0, integrator);
        for (i, c) in pert.coulomb.iter().enumerate() {
            sim.plant.coulomb[i] = *c;
        }
        sim.duration = duration;
        sim.control_dt = r.control_dt;
        sim.plant_dt = r.plant_dt;
        sim.saturation = saturation;
        sim.noise = Noise { q_std: p.noise_q, qd_std: p.noise_qd, seed: p.seed };
        sim.delay_ticks = p.delay_ticks;
        sim.validate().map_err(|e| match e {
            SimError::Invalid { key, message } if key == "initial" => self.invalid(initial_key, message),
            SimError::Invalid { key, message } => self.invalid(key, message),
            SimError::Sink(e) => self.invalid("outputs", e.to_string()),
        })?;
        Ok(sim)
    }

    /// Joint positions within ±[`MAX_JOINT_POSITION`] (rad or m).
    fn check_positions(&self, key: &str, q: &[f64]) -> Result<(), ScenarioError> {
        match bounds::first_beyond(q, MAX_JOINT_POSITION) {
            Some((i, x)) => Err(self.invalid(
                format!("{key}[{i}]"),
                format!("joint {}: a joint position within ±{MAX_JOINT_POSITION:e} rad or m, got {}", i + 1, num(x)),
            )),
            None => Ok(()),
        }
    }
}

//! The serde schema of a robot file (the tables and keys of the format documented in the parent
//! module); every table rejects unknown keys.

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use sroc::model::FrameId;
use std::fmt;

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RobotFile {
    pub(super) name: String,
    pub(super) convention: Convention,
    #[serde(default = "default_gravity")]
    pub(super) gravity: [f64; 3],
    pub(super) base: Option<PoseFile>,
    pub(super) tool: Option<PoseFile>,
    pub(super) task_axes: Option<Vec<Axis>>,
    pub(super) control_point: Option<ControlPointFile>,
    pub(super) joints: Vec<JointFile>,
    #[serde(default)]
    pub(super) poses: Vec<NamedPoseFile>,
    #[serde(default)]
    pub(super) singularities: Vec<SingularityFile>,
    /// Catalog files whose `[[singularities]]` are appended (paths relative to this file).
    pub(super) include: Option<Include>,
}

/// `include = "catalog.toml"` or `include = ["a.toml", "b.toml"]`.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum Include {
    One(String),
    Many(Vec<String>),
}

impl Include {
    pub(super) fn paths(&self) -> Vec<&str> {
        match self {
            Include::One(p) => vec![p.as_str()],
            Include::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

/// A robot file wrapping a URDF (`urdf = "..."`): the URDF gives the chain, the file the rest.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UrdfRobotFile {
    /// Path of the URDF, relative to the robot file.
    pub(super) urdf: String,
    /// Default: the URDF robot name.
    pub(super) name: Option<String>,
    /// The link that is the base frame (default: the URDF's root link).
    pub(super) base_link: Option<String>,
    /// The link where the chain ends (default: the end of the serial chain).
    pub(super) tip_link: Option<String>,
    #[serde(default = "default_gravity")]
    pub(super) gravity: [f64; 3],
    pub(super) task_axes: Option<Vec<Axis>>,
    pub(super) control_point: Option<ControlPointFile>,
    #[serde(default)]
    pub(super) poses: Vec<NamedPoseFile>,
    #[serde(default)]
    pub(super) singularities: Vec<SingularityFile>,
    /// Catalog files whose `[[singularities]]` are appended (paths relative to this file).
    pub(super) include: Option<Include>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
pub(super) enum Convention {
    Standard,
    Modified,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Debug)]
#[serde(rename_all = "lowercase")]
pub(super) enum Axis {
    Vx,
    Vy,
    Vz,
    Wx,
    Wy,
    Wz,
}

/// `{ xyz, rpy }`, both optional.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct PoseFile {
    #[serde(default)]
    pub(super) xyz: [f64; 3],
    #[serde(default)]
    pub(super) rpy: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ControlPointFile {
    pub(super) name: Option<String>,
    /// A URDF link name (robot files with `urdf` only); excludes `frame`.
    pub(super) link: Option<String>,
    /// Default: the flange.
    pub(super) frame: Option<FrameRef>,
    #[serde(default)]
    pub(super) xyz: [f64; 3],
    #[serde(default)]
    pub(super) rpy: [f64; 3],
}

/// `frame = k` (1-based link frame, 0 = base), `"flange"` or `"base"`.
#[derive(Default, Clone, Copy)]
pub(super) enum FrameRef {
    Base,
    Link(usize),
    #[default]
    Flange,
}

impl FrameRef {
    pub(super) fn id(self) -> FrameId {
        match self {
            FrameRef::Base => FrameId::Base,
            FrameRef::Link(k) => FrameId::Link(k),
            FrameRef::Flange => FrameId::Flange,
        }
    }
}

impl<'de> Deserialize<'de> for FrameRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = FrameRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a link frame number (1-based; 0 = base) or \"flange\" or \"base\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<FrameRef, E> {
                match usize::try_from(v) {
                    Ok(0) => Ok(FrameRef::Base),
                    Ok(k) => Ok(FrameRef::Link(k)),
                    Err(_) => Err(E::invalid_value(de::Unexpected::Signed(v), &self)),
                }
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<FrameRef, E> {
                self.visit_i64(i64::try_from(v).unwrap_or(-1))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<FrameRef, E> {
                match v {
                    "flange" => Ok(FrameRef::Flange),
                    "base" => Ok(FrameRef::Base),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
pub(super) enum Kind {
    Revolute,
    Prismatic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct JointFile {
    pub(super) name: Option<String>,
    #[serde(rename = "type")]
    pub(super) kind: Kind,
    pub(super) a: f64,
    pub(super) alpha: f64,
    pub(super) d: f64,
    #[serde(default)]
    pub(super) theta: f64,
    pub(super) mass: f64,
    pub(super) com: [f64; 3],
    pub(super) inertia: [f64; 6],
    #[serde(default)]
    pub(super) rotor_inertia: f64,
    #[serde(default)]
    pub(super) gear_ratio: f64,
    #[serde(default)]
    pub(super) viscous: f64,
    #[serde(default)]
    pub(super) limits: LimitsFile,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct LimitsFile {
    pub(super) lower: Option<f64>,
    pub(super) upper: Option<f64>,
    pub(super) velocity: Option<f64>,
    pub(super) torque: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NamedPoseFile {
    pub(super) name: String,
    pub(super) q: Vec<f64>,
}

/// One `[[singularities]]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SingularityFile {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) kind: SingularityTypeFile,
    #[serde(default)]
    pub(super) boundary: bool,
    pub(super) threshold: f64,
    /// 1-based.
    pub(super) associated_joint: i64,
    pub(super) frame: FrameRef,
    pub(super) measure: MeasureFile,
    pub(super) direction: DirectionFile,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum SingularityTypeFile {
    I,
    II,
}

fn one() -> f64 {
    1.0
}

/// `measure = { kind = "...", ... }`.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum MeasureFile {
    JointSine {
        /// 1-based.
        joint: i64,
        #[serde(default)]
        offset: f64,
        #[serde(default = "one")]
        scale: f64,
    },
    PointCoordinate {
        frame: FrameRef,
        axis: CoordinateAxis,
        #[serde(default = "one")]
        scale: f64,
    },
    LinkPointCoordinate {
        link: FrameRef,
        #[serde(default)]
        point: [f64; 3],
        frame: FrameRef,
        axis: CoordinateAxis,
        #[serde(default)]
        offset: f64,
        #[serde(default = "one")]
        scale: f64,
    },
    TaskDeterminant {},
    SigmaMin {},
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
pub(super) enum CoordinateAxis {
    X,
    Y,
    Z,
}

/// `direction = { kind = "...", ... }`.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum DirectionFile {
    InFrame { vector: [f64; 6] },
    ScrewInFrame { vector: [f64; 6] },
    TowardControlPoint { from: FrameRef },
    LinearBlock { joints: usize },
    Svd {},
}

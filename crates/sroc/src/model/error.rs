//! [`ModelError`] and the typed location of an invalid value ([`Field`]), plus the small checks
//! the builder, the catalog and [`super::Model`] share.

use super::{bounds, FrameId, Inertial};
use crate::spatial::Iso3;
use std::fmt;
use thiserror::Error;

/// Errors raised while building a model or validating inputs against it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A value is not a finite number, out of range, or physically impossible.
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// Which value. Its `Display` is the human text (`joint 2 mass`, 1-based joints); a
        /// reader of a file maps it to its own key with a `match` (`joints[1].mass`).
        field: Field,
        /// What was expected.
        reason: String,
    },
    /// A vector has the wrong number of entries.
    #[error("{what} has {got} entries, expected {expected} (one per joint)")]
    Length {
        /// Which input (`q`, `qd`, …).
        what: String,
        /// The robot's number of joints.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A name (robot, pose, frame) is unknown.
    #[error("unknown {kind} '{name}'; known: {known}")]
    Unknown {
        /// What kind of name.
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// Comma-separated list of valid names.
        known: String,
    },
}

/// Where an invalid value is in a model's description (the location of a
/// [`ModelError::Invalid`]). Indices are 0-based, as given to [`super::ModelBuilder`].
///
/// `Display` gives the human text used in the error message, with joints numbered from 1:
///
/// ```
/// use sroc::model::{Field, JointField, SingularityField};
/// assert_eq!(Field::Joint { index: 2, field: JointField::Mass }.to_string(), "joint 3 mass");
/// let f = Field::Singularity { index: 1, name: "wrist".into(), field: SingularityField::MeasureJoint };
/// assert_eq!(f.to_string(), "singularity 'wrist' measure joint");
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Field {
    /// The number of joints: `joints`.
    Joints,
    /// A value of joint `index`: `joint <index + 1> <field>`.
    Joint {
        /// Joint index, 0-based.
        index: usize,
        /// Which value of the joint.
        field: JointField,
    },
    /// The gravity vector: `gravity`.
    Gravity,
    /// The base transform: `base transform`.
    BaseTransform,
    /// The tool transform: `tool transform`.
    ToolTransform,
    /// The control point: `control point <field>`.
    ControlPoint(ControlPointField),
    /// The controlled task directions: `task axes`.
    TaskAxes,
    /// An entry of a named pose given to the builder: `pose '<name>'[<entry>] (joint <entry + 1>)`.
    Pose {
        /// Index of the pose among the builder's poses, 0-based.
        index: usize,
        /// Its name.
        name: String,
        /// The offending entry (joint index, 0-based).
        entry: usize,
    },
    /// An entry of a joint-space vector given to [`super::Model::joint_vector`]:
    /// `<what>[<entry>] (joint <entry + 1>)`.
    JointVector {
        /// The vector's name as given (`q`, `qd`, …).
        what: String,
        /// The offending entry (joint index, 0-based).
        entry: usize,
    },
    /// A frame index given to [`super::Model::link_frame`]: `frame`.
    Frame,
    /// The number of singularity declarations: `singularities`.
    Singularities,
    /// A value of singularity declaration `index`: `singularity '<name>' <field>` (the index
    /// instead of the name if the name is empty).
    Singularity {
        /// Index of the declaration, 0-based, in the order given to the builder.
        index: usize,
        /// Its name (possibly empty: that is the error then).
        name: String,
        /// Which value of the declaration.
        field: SingularityField,
    },
}

/// A value of a joint ([`Field::Joint`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointField {
    /// The DH parameters `a, α, d, θ`: `DH parameters`.
    DhParameters,
    /// The kind of placement (DH or transform, mixed): `placement`; also the transform of a
    /// [`super::Placement::Transform`].
    Placement,
    /// The DH convention (standard and modified mixed): `DH convention`.
    DhConvention,
    /// The joint → link transform of a [`super::Placement::Transform`]: `link transform`.
    LinkTransform,
    /// The link mass: `mass`.
    Mass,
    /// The centre of mass: `centre of mass`.
    CentreOfMass,
    /// The inertia tensor: `inertia`.
    Inertia,
    /// The viscous friction coefficient: `viscous friction`.
    ViscousFriction,
    /// The rotor inertia: `rotor inertia`.
    RotorInertia,
    /// The gear ratio; shown as `rotor inertia` (the drive's two numbers are reported under
    /// one name, as they always were).
    GearRatio,
    /// Lower and upper position limits: `position limits`.
    PositionLimits,
    /// The velocity limit: `velocity limit`.
    VelocityLimit,
    /// The torque limit: `torque limit`.
    TorqueLimit,
}

/// A value of the control point ([`Field::ControlPoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlPointField {
    /// The frame it is attached to: `frame`.
    Frame,
    /// Its pose in that frame: `offset`.
    Offset,
}

/// A value of a singularity declaration ([`Field::Singularity`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularityField {
    /// The name (empty or not unique): `name`.
    Name,
    /// The region threshold: `threshold`.
    Threshold,
    /// The singular frame: `frame`.
    Frame,
    /// The associated joint: `associated joint`.
    AssociatedJoint,
    /// The joint of a [`super::Measure::JointSine`]: `measure joint`.
    MeasureJoint,
    /// The angle offset of a [`super::Measure::JointSine`]; shown as `measure`.
    MeasureOffset,
    /// The scale of a measure; shown as `measure`.
    MeasureScale,
    /// The frame of a [`super::Measure::PointCoordinate`]: `measure frame`.
    MeasureFrame,
    /// The axis of a [`super::Measure::PointCoordinate`]: `measure axis`.
    MeasureAxis,
    /// The link frame of a [`super::Measure::LinkPointCoordinate`]: `measure link`.
    MeasureLink,
    /// The point of a [`super::Measure::LinkPointCoordinate`]: `measure point`.
    MeasurePoint,
    /// The vector of a [`super::LostDirection::InFrame`]: `direction`.
    DirectionVector,
    /// The frame of a [`super::LostDirection::TowardControlPoint`]: `direction frame`.
    DirectionFrame,
    /// The joint count of a [`super::LostDirection::LinearBlock`]: `direction joints`.
    DirectionJoints,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Field::Joints => f.write_str("joints"),
            Field::Joint { index, field } => write!(f, "joint {} {field}", index + 1),
            Field::Gravity => f.write_str("gravity"),
            Field::BaseTransform => f.write_str("base transform"),
            Field::ToolTransform => f.write_str("tool transform"),
            Field::ControlPoint(field) => write!(f, "control point {field}"),
            Field::TaskAxes => f.write_str("task axes"),
            Field::Pose { name, entry, .. } => write!(f, "pose '{name}'[{entry}] (joint {})", entry + 1),
            Field::JointVector { what, entry } => write!(f, "{what}[{entry}] (joint {})", entry + 1),
            Field::Frame => f.write_str("frame"),
            Field::Singularities => f.write_str("singularities"),
            Field::Singularity { index, name, field } => {
                if name.is_empty() {
                    write!(f, "singularity '{index}' {field}")
                } else {
                    write!(f, "singularity '{name}' {field}")
                }
            }
        }
    }
}

impl fmt::Display for JointField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            JointField::DhParameters => "DH parameters",
            JointField::Placement => "placement",
            JointField::DhConvention => "DH convention",
            JointField::LinkTransform => "link transform",
            JointField::Mass => "mass",
            JointField::CentreOfMass => "centre of mass",
            JointField::Inertia => "inertia",
            JointField::ViscousFriction => "viscous friction",
            JointField::RotorInertia | JointField::GearRatio => "rotor inertia",
            JointField::PositionLimits => "position limits",
            JointField::VelocityLimit => "velocity limit",
            JointField::TorqueLimit => "torque limit",
        })
    }
}

impl fmt::Display for ControlPointField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ControlPointField::Frame => "frame",
            ControlPointField::Offset => "offset",
        })
    }
}

impl fmt::Display for SingularityField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SingularityField::Name => "name",
            SingularityField::Threshold => "threshold",
            SingularityField::Frame => "frame",
            SingularityField::AssociatedJoint => "associated joint",
            SingularityField::MeasureJoint => "measure joint",
            SingularityField::MeasureOffset | SingularityField::MeasureScale => "measure",
            SingularityField::MeasureFrame => "measure frame",
            SingularityField::MeasureAxis => "measure axis",
            SingularityField::MeasureLink => "measure link",
            SingularityField::MeasurePoint => "measure point",
            SingularityField::DirectionVector => "direction",
            SingularityField::DirectionFrame => "direction frame",
            SingularityField::DirectionJoints => "direction joints",
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Checks shared by the builder, the catalog and the model.

/// A number as messages show it: plain (`0.35`, `-1`) unless very large or small (`1e300`).
pub(super) fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

pub(super) fn invalid(field: Field, reason: impl Into<String>) -> ModelError {
    ModelError::Invalid { field, reason: reason.into() }
}

/// Every entry finite.
pub(super) fn check_finite(field: Field, v: &[f64]) -> Result<(), ModelError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(invalid(field, format!("finite numbers, got {x}"))),
        None => Ok(()),
    }
}

/// A link frame index in `1..=n` (the base and the flange always exist).
pub(super) fn check_frame(field: Field, f: FrameId, n: usize) -> Result<(), ModelError> {
    match f {
        FrameId::Link(k) if k == 0 || k > n => Err(invalid(field, format!("a link frame in 1..={n}, got {k}"))),
        _ => Ok(()),
    }
}

/// Every entry finite and within `±bound`; `what` describes the accepted values
/// (`lengths in m`), the message states the range (`lengths in m within ±1e3, got 1e300`).
pub(super) fn check_bounded(field: Field, v: &[f64], bound: f64, what: &str) -> Result<(), ModelError> {
    check_finite(field.clone(), v)?;
    match bounds::first_beyond(v, bound) {
        Some((_, x)) => Err(invalid(field, format!("{what} within ±{bound:e}, got {}", num(x)))),
        None => Ok(()),
    }
}

/// A finite rigid transform with a unit quaternion and a translation within
/// [`bounds::MAX_LENGTH`].
pub(super) fn check_iso(field: Field, t: &Iso3) -> Result<(), ModelError> {
    check_bounded(field.clone(), t.translation.vector.as_slice(), bounds::MAX_LENGTH, "a translation in m")?;
    check_finite(field.clone(), t.rotation.coords.as_slice())?;
    if (t.rotation.coords.norm() - 1.0).abs() > 1e-9 {
        return Err(invalid(field, "a proper rotation"));
    }
    Ok(())
}

/// Validates a link's inertial parameters and viscous friction (joint `i`, 0-based): finite,
/// `0 ≤ m ≤` [`bounds::MAX_MASS`], the centre of mass within [`bounds::MAX_LENGTH`], the tensor
/// within [`bounds::MAX_INERTIA`], symmetric and positive semi-definite
/// ([`crate::spatial::Inertia::check_tensor`]), `0 ≤ B ≤` [`bounds::MAX_VISCOUS`]. (The
/// triangle inequality is the builder's: [`check_triangle`].)
pub(super) fn check_link_dynamics(i: usize, inl: &Inertial, viscous: f64) -> Result<(), ModelError> {
    let f = |field: JointField| Field::Joint { index: i, field };
    check_finite(f(JointField::Mass), &[inl.mass])?;
    if inl.mass < 0.0 {
        return Err(invalid(f(JointField::Mass), format!("a mass ≥ 0 kg, got {}", inl.mass)));
    }
    if inl.mass > bounds::MAX_MASS {
        return Err(invalid(f(JointField::Mass), format!("a mass ≤ {:e} kg, got {}", bounds::MAX_MASS, num(inl.mass))));
    }
    check_bounded(f(JointField::CentreOfMass), inl.com.as_slice(), bounds::MAX_LENGTH, "coordinates in m")?;
    check_bounded(f(JointField::Inertia), inl.inertia.as_slice(), bounds::MAX_INERTIA, "components in kg·m²")?;
    inl.check_tensor().map_err(|defect| invalid(f(JointField::Inertia), defect.to_string()))?;
    check_finite(f(JointField::ViscousFriction), &[viscous])?;
    if viscous < 0.0 {
        return Err(invalid(f(JointField::ViscousFriction), format!("≥ 0, got {viscous}")));
    }
    if viscous > bounds::MAX_VISCOUS {
        return Err(invalid(f(JointField::ViscousFriction), format!("≤ {:e}, got {}", bounds::MAX_VISCOUS, num(viscous))));
    }
    Ok(())
}

/// For a link with mass, principal moments obeying the triangle inequality (each at most the sum
/// of the other two, as for every rigid body), with a 10⁻⁴ relative allowance for rounded
/// values. A massless link may carry a tensor outside it: that is how published models give the
/// effective inertia of a link about its only moving axis (the PUMA 560's link 1, `Izz = 0.35`
/// alone).
pub(super) fn check_triangle(i: usize, inl: &Inertial) -> Result<(), ModelError> {
    if inl.mass > 0.0 {
        let e = inl.inertia.symmetric_eigenvalues();
        let mut m = [e[0], e[1], e[2]];
        m.sort_by(f64::total_cmp);
        if m[2] > (m[0] + m[1]) + 1e-4 * m[2] {
            return Err(invalid(
                Field::Joint { index: i, field: JointField::Inertia },
                format!(
                    "principal moments obeying the triangle inequality (each at most the sum of the other two, as for any rigid body), \
                     got {:.4e}, {:.4e}, {:.4e}",
                    m[0], m[1], m[2]
                ),
            ));
        }
    }
    Ok(())
}

/// A gravity vector: finite, each component within [`bounds::MAX_GRAVITY`].
pub(super) fn check_gravity(g: &[f64]) -> Result<(), ModelError> {
    check_bounded(Field::Gravity, g, bounds::MAX_GRAVITY, "components in m/s²")
}

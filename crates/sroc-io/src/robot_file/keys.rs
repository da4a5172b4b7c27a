//! Robot-file keys of the core's typed error locations: a [`ModelError`] from
//! [`sroc::model::ModelBuilder::build`] names a [`Field`]; a `match` turns it into the key of the
//! file (`joints[2].mass`, `singularities[1].measure.joint`, `control_point.frame`, …), with
//! 0-based array indices in file order.

use crate::error::IoError;
use sroc::model::{ControlPointField, Field, JointField, SingularityField};
use sroc::ModelError;

/// Translates a [`ModelError`] from the builder into an [`IoError`] naming the robot file's key
/// (`invalid joint 3 mass: a mass ≥ 0 kg, got -1` → `joints[2].mass: expected a mass ≥ 0 kg,
/// got -1`); errors without a location name the `robot`.
pub(super) fn map_model_error(origin: &str, e: ModelError) -> IoError {
    match e {
        ModelError::Invalid { field, reason } => IoError::invalid(origin, toml_key(&field), format!("expected {reason}")),
        other => IoError::invalid(origin, "robot", other.to_string()),
    }
}

/// The robot-file key of a [`Field`]. The builder's joints and singularities are the file's
/// `[[joints]]` and `[[singularities]]` tables in order, so their indices carry over.
pub(super) fn toml_key(field: &Field) -> String {
    match field {
        Field::Joints => "joints".into(),
        Field::Joint { field: JointField::DhConvention, .. } => "convention".into(),
        Field::Joint { index, field } => match joint_key(*field) {
            Some(key) => format!("joints[{index}].{key}"),
            None => format!("joints[{index}]"),
        },
        Field::Gravity => "gravity".into(),
        Field::BaseTransform => "base".into(),
        Field::ToolTransform => "tool".into(),
        Field::ControlPoint(ControlPointField::Offset) => "control_point".into(),
        Field::ControlPoint(ControlPointField::Frame) => "control_point.frame".into(),
        Field::TaskAxes => "task_axes".into(),
        Field::Pose { index, entry, .. } => format!("poses[{index}].q[{entry}]"),
        Field::Singularities => "singularities".into(),
        Field::Singularity { index, field, .. } => format!("singularities[{index}].{}", singularity_key(*field)),
        // Not raised by the builder (inputs of `Model::joint_vector` and `Model::link_frame`).
        Field::JointVector { .. } | Field::Frame => field.to_string(),
    }
}

/// The key inside a `[[joints]]` table; `None` for values that are the whole table (the DH
/// parameters together, the placement).
fn joint_key(field: JointField) -> Option<&'static str> {
    Some(match field {
        JointField::Mass => "mass",
        JointField::CentreOfMass => "com",
        JointField::Inertia => "inertia",
        JointField::RotorInertia => "rotor_inertia",
        JointField::GearRatio => "gear_ratio",
        JointField::ViscousFriction => "viscous",
        JointField::PositionLimits => "limits",
        JointField::VelocityLimit => "limits.velocity",
        JointField::TorqueLimit => "limits.torque",
        JointField::DhParameters | JointField::Placement | JointField::LinkTransform | JointField::DhConvention => return None,
    })
}

/// The key inside a `[[singularities]]` table.
fn singularity_key(field: SingularityField) -> &'static str {
    match field {
        SingularityField::Name => "name",
        SingularityField::Threshold => "threshold",
        SingularityField::Frame => "frame",
        SingularityField::AssociatedJoint => "associated_joint",
        SingularityField::MeasureJoint => "measure.joint",
        SingularityField::MeasureOffset => "measure.offset",
        SingularityField::MeasureScale => "measure.scale",
        SingularityField::MeasureFrame => "measure.frame",
        SingularityField::MeasureAxis => "measure.axis",
        SingularityField::MeasureLink => "measure.link",
        SingularityField::MeasurePoint => "measure.point",
        SingularityField::DirectionVector => "direction.vector",
        SingularityField::DirectionFrame => "direction.from",
        SingularityField::DirectionJoints => "direction.joints",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_error_fields_map_to_keys() {
        let joint = |index, field| toml_key(&Field::Joint { index, field });
        assert_eq!(joint(2, JointField::Mass), "joints[2].mass");
        assert_eq!(joint(0, JointField::TorqueLimit), "joints[0].limits.torque");
        assert_eq!(joint(1, JointField::PositionLimits), "joints[1].limits");
        assert_eq!(joint(0, JointField::CentreOfMass), "joints[0].com");
        assert_eq!(joint(3, JointField::GearRatio), "joints[3].gear_ratio");
        assert_eq!(joint(1, JointField::DhConvention), "convention");
        assert_eq!(joint(1, JointField::DhParameters), "joints[1]");
        assert_eq!(toml_key(&Field::ControlPoint(ControlPointField::Frame)), "control_point.frame");
        assert_eq!(toml_key(&Field::ControlPoint(ControlPointField::Offset)), "control_point");
        assert_eq!(toml_key(&Field::Joints), "joints");
        assert_eq!(toml_key(&Field::TaskAxes), "task_axes");
        assert_eq!(toml_key(&Field::BaseTransform), "base");
        assert_eq!(toml_key(&Field::Pose { index: 1, name: "qz".into(), entry: 4 }), "poses[1].q[4]");
        // The index, not the name, locates a singularity (names may contain anything).
        let sing = |index, name: &str, field| toml_key(&Field::Singularity { index, name: name.into(), field });
        assert_eq!(sing(1, "wrist", SingularityField::Threshold), "singularities[1].threshold");
        assert_eq!(sing(0, "elbow", SingularityField::MeasureJoint), "singularities[0].measure.joint");
        assert_eq!(sing(0, "elbow", SingularityField::AssociatedJoint), "singularities[0].associated_joint");
        assert_eq!(sing(1, "wrist", SingularityField::Frame), "singularities[1].frame");
        assert_eq!(sing(1, "wrist", SingularityField::MeasureFrame), "singularities[1].measure.frame");
        assert_eq!(sing(1, "wrist", SingularityField::MeasureAxis), "singularities[1].measure.axis");
        assert_eq!(sing(1, "wrist", SingularityField::MeasureScale), "singularities[1].measure.scale");
        assert_eq!(sing(1, "wrist", SingularityField::DirectionVector), "singularities[1].direction.vector");
        assert_eq!(sing(1, "wrist", SingularityField::DirectionFrame), "singularities[1].direction.from");
        assert_eq!(sing(1, "wrist", SingularityField::DirectionJoints), "singularities[1].direction.joints");
        assert_eq!(sing(2, "wrist' x", SingularityField::Name), "singularities[2].name");
        assert_eq!(sing(3, "", SingularityField::Name), "singularities[3].name");
        // The message keeps the core's reason after the key.
        let e = ModelError::Invalid { field: Field::Joint { index: 2, field: JointField::Mass }, reason: "a mass ≥ 0 kg, got -1".into() };
        assert_eq!(map_model_error("arm.toml", e).to_string(), "arm.toml: joints[2].mass: expected a mass ≥ 0 kg, got -1");
    }
}

//! Declarations of a robot's named singularities (the data; the algorithms that evaluate them
//! are in [`crate::singularity`]).
//!
//! Each singularity `k` is a factor `s_k(q)` of the singularity measure (`det J` for the PUMA,
//! eq. 18), with a threshold `s0_k` defining its region `D_k = { q : |s_k(q)| ≤ s0_k }` (eq. 3),
//! a singular frame (a DH frame) with the degenerate task direction in it, the associated joint
//! whose null motion acts on it, its type and whether it bounds the workspace.
//!
//! A model carries at most [`MAX_SINGULARITIES`] declarations; [`super::ModelBuilder::build`]
//! validates them against the chain (names unique, thresholds positive, joints and frames in
//! range, directions unit).

use super::error::{check_finite, check_frame, invalid, Field, ModelError, SingularityField};
use super::FrameId;
use crate::spatial::{Vec3, Vec6};

/// Largest number of declared singularities a model may carry (the capacity of the fixed-size
/// per-singularity arrays of [`crate::singularity`] and the controllers).
pub const MAX_SINGULARITIES: usize = 8;

/// Type of a singularity (paper §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularityType {
    /// Null motion moves the end effector out of the singularity (e.g. elbow lock).
    I,
    /// Null motion only turns the singular direction; the arm stays singular (wrist, head lock).
    II,
}

/// A closed-form scalar factor `s_k(q)` of the singularity measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measure {
    /// `s = scale · sin(q_j + offset)`, `joint` 0-based (e.g. wrist lock `−sin q5`, elbow lock
    /// `d4 c3 − a3 s3 = √(d4² + a3²) · sin(q3 + atan2(a3, d4) + π/2)`).
    JointSine {
        /// Joint index, 0-based.
        joint: usize,
        /// Angle offset (rad).
        offset: f64,
        /// Scale factor.
        scale: f64,
    },
    /// `s = scale · e_axisᵀ ᶠRᵀ (p − o_f)`: a coordinate of the control point in a frame `f`
    /// (e.g. head lock: the wrist centre's `x` in frame 1, `d4 s23 + a2 c2 + a3 c23`).
    PointCoordinate {
        /// Frame the coordinate is measured in.
        frame: FrameId,
        /// Axis 0, 1, 2 = x, y, z.
        axis: usize,
        /// Scale factor.
        scale: f64,
    },
    /// `s = scale · (e_axisᵀ ᶠRᵀ (p − o_f) − offset)` with `p = o_l + ˡR · point`: a coordinate of
    /// a point fixed in a link frame `l` (not necessarily the control point) in a frame `f`,
    /// minus a constant. Real arms need it where the factor is a coordinate of an inner point
    /// while the control point is elsewhere (the UR5's shoulder singularity with the control
    /// point at the flange: `a2 c2 + a3 c23 − d5 s234` is a coordinate of the wrist point, the
    /// origin of `wrist_3_link`, in frame 1), as `sroc discover` finds.
    LinkPointCoordinate {
        /// Frame the point is fixed in.
        link: FrameId,
        /// The point in that frame (m).
        point: Vec3,
        /// Frame the coordinate is measured in.
        frame: FrameId,
        /// Axis 0, 1, 2 = x, y, z.
        axis: usize,
        /// Constant subtracted from the coordinate (m).
        offset: f64,
        /// Scale factor.
        scale: f64,
    },
    /// The whole task measure: `det J_t` (square) or `det(J_t J_tᵀ)` (redundant).
    TaskDeterminant,
    /// The smallest singular value of the task Jacobian.
    SigmaMin,
}

/// The degenerate task direction of a singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LostDirection {
    /// A fixed unit `[v; ω]` 6-vector expressed in the singular frame (wrist lock: rotation about
    /// `x4` = `[0,0,0,1,0,0]` in frame 4; head lock: translation along `y1`).
    InFrame(Vec6),
    /// A unit twist `[v; ω]` fixed in the singular frame and referred to the frame's origin `o`
    /// (`v` is the velocity of the point at `o`): at the control point `p` it is
    /// `[R v + R ω × (p − o); R ω]`, normalised. A lost rotation about a point fixed in a link
    /// (the wrist centre) when the control point is elsewhere (a tool frame), as
    /// `sroc discover` finds it on the Jaco2.
    ScrewInFrame(Vec6),
    /// Translation along the line from the origin of `from` to the control point, with its
    /// component along `from`'s z axis removed (the planar arm's radial direction).
    TowardControlPoint {
        /// Frame whose origin starts the line.
        from: FrameId,
    },
    /// The translation the first `joints` joints reach least: the left singular vector of the
    /// smallest singular value of the `3 × joints` linear block of the control-point Jacobian
    /// (PUMA elbow lock: joints 1–3; near the line from the shoulder to the wrist centre, the
    /// paper's description, and exact where the block loses rank).
    LinearBlock {
        /// Number of leading joints (≤ 3 is typical).
        joints: usize,
    },
    /// The last column of `U` of the SVD (generic robots).
    Svd,
}

/// One declared singularity.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularityDecl {
    /// Name (`elbow`, `head`, `wrist`).
    pub name: String,
    /// The factor `s_k(q)`.
    pub measure: Measure,
    /// Region threshold `s0_k > 0`: active when `|s_k| ≤ s0_k`.
    pub threshold: f64,
    /// Singular frame (a DH frame).
    pub frame: FrameId,
    /// Degenerate direction.
    pub direction: LostDirection,
    /// Associated joint (0-based) whose null motion acts on the singularity.
    pub associated_joint: usize,
    /// Type I or II.
    pub kind: SingularityType,
    /// Whether it lies on the workspace boundary (a software workspace limit applies, eq. 16).
    pub boundary: bool,
}

/// Validates a catalog for a chain of `n` joints, in order: at most [`MAX_SINGULARITIES`]
/// declarations; then per declaration a unique non-empty name, a finite threshold `> 0`, the
/// singular frame and the associated joint in range, the measure's joint, frame and axis in
/// range and its numbers finite, and the direction (a finite unit vector to `1e-9`, a frame in
/// range, or `1 ≤ joints ≤ min(n, 6)`).
pub(crate) fn validate(decls: &[SingularityDecl], n: usize) -> Result<(), ModelError> {
    if decls.len() > MAX_SINGULARITIES {
        return Err(invalid(Field::Singularities, format!("at most {} declarations, got {}", MAX_SINGULARITIES, decls.len())));
    }
    for (k, d) in decls.iter().enumerate() {
        let f = |field: SingularityField| Field::Singularity { index: k, name: d.name.clone(), field };
        if d.name.is_empty() || decls[..k].iter().any(|o| o.name == d.name) {
            return Err(invalid(f(SingularityField::Name), "a unique, non-empty name"));
        }
        if !(d.threshold.is_finite() && d.threshold > 0.0) {
            return Err(invalid(f(SingularityField::Threshold), format!("a finite threshold > 0, got {}", d.threshold)));
        }
        check_frame(f(SingularityField::Frame), d.frame, n)?;
        if d.associated_joint >= n {
            return Err(invalid(f(SingularityField::AssociatedJoint), format!("a joint in 1..={n}, got {}", d.associated_joint + 1)));
        }
        match d.measure {
            Measure::JointSine { joint, offset, scale } => {
                if joint >= n {
                    return Err(invalid(f(SingularityField::MeasureJoint), format!("a joint in 1..={n}, got {}", joint + 1)));
                }
                check_finite(f(SingularityField::MeasureOffset), &[offset])?;
                check_finite(f(SingularityField::MeasureScale), &[scale])?;
            }
            Measure::PointCoordinate { frame, axis, scale } => {
                check_frame(f(SingularityField::MeasureFrame), frame, n)?;
                if axis > 2 {
                    return Err(invalid(f(SingularityField::MeasureAxis), "x, y or z"));
                }
                check_finite(f(SingularityField::MeasureScale), &[scale])?;
            }
            Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => {
                check_frame(f(SingularityField::MeasureLink), link, n)?;
                check_finite(f(SingularityField::MeasurePoint), point.as_slice())?;
                check_frame(f(SingularityField::MeasureFrame), frame, n)?;
                if axis > 2 {
                    return Err(invalid(f(SingularityField::MeasureAxis), "x, y or z"));
                }
                check_finite(f(SingularityField::MeasureOffset), &[offset])?;
                check_finite(f(SingularityField::MeasureScale), &[scale])?;
            }
            Measure::TaskDeterminant | Measure::SigmaMin => {}
        }
        match d.direction {
            LostDirection::InFrame(v) | LostDirection::ScrewInFrame(v) => {
                check_finite(f(SingularityField::DirectionVector), v.as_slice())?;
                if (v.norm() - 1.0).abs() > 1e-9 {
                    return Err(invalid(f(SingularityField::DirectionVector), format!("a unit 6-vector, got norm {}", v.norm())));
                }
            }
            LostDirection::TowardControlPoint { from } => check_frame(f(SingularityField::DirectionFrame), from, n)?,
            LostDirection::LinearBlock { joints } => {
                if joints == 0 || joints > n || joints > 6 {
                    return Err(invalid(f(SingularityField::DirectionJoints), format!("1..={}, got {joints}", n.min(6))));
                }
            }
            LostDirection::Svd => {}
        }
    }
    Ok(())
}

//! Declarations of a robot's named singularities (the data; the algorithms that evaluate them
//! are in [`crate::singularity`]).
//!
//! Each singularity `k` is a factor `s_k(q)` of the singularity measure (`det J` for the PUMA,
//! eq. 18), with a threshold `s0_k` defining its region `D_k = { q : |s_k(q)| ≤ s0_k }` (eq. 3),
//! a singular frame (a DH frame) with the degenerate task direction in it, the associated joint
//! whose null motion acts on it, its type and whether it bounds the workspace.

use super::FrameId;
use crate::spatial::Vec6;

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

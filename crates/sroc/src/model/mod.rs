//! Robot model: an immutable, validated serial chain.
//!
//! A [`Model`] is built once (from Denavit–Hartenberg parameters with [`ModelBuilder`], from a
//! built-in robot in [`robots`], or by the `sroc-io` crate from a TOML robot file or a URDF) and
//! never changes afterwards; algorithms take it by shared reference, so one model can serve any
//! number of threads.
//!
//! # Frames
//!
//! Internally every joint `i` (0-based in code, `i + 1` in user-facing text as the paper counts)
//! has a *joint frame* whose z axis is the joint axis. The chain is
//!
//! `⁰T_i = ⁰T_{i−1}^{joint} · X_i · M_i(q_i)`,  `M_i = Rz(q_i + θ_offset)` (revolute) or
//! `Tz(q_i + d_offset)` (prismatic),
//!
//! where `X_i` is a constant transform (for `i = 1` it includes the base transform). The *link
//! frame* `i` (the DH frame `i` of the convention used) is `⁰T_i^{joint} · P_i` with a constant
//! `P_i`: identity for modified DH (Craig), `Tx(a_i) Rx(α_i)` for standard DH. Inertial
//! parameters are given in the link frame and stored in the joint frame. The *flange* is link
//! frame `n` followed by the tool transform. All poses are expressed in the world frame, called
//! the *base frame* in user-facing output (it coincides with DH frame 0 when the base transform
//! is the identity, as for every built-in robot).
//!
//! # Validation and errors
//!
//! [`ModelBuilder::build`] checks every value once (the catalog's declarations in
//! [`catalog`]). A rejected value is a [`ModelError::Invalid`] carrying a typed location,
//! [`Field`] (`Field::Joint { index: 1, field: JointField::Mass }`), whose `Display` is the
//! human text (`joint 2 mass`); file readers map the location to their own keys with a `match`.
//! Inertial parameters are [`crate::spatial::Inertia`] values ([`Inertial`]).

pub mod bounds;
mod builder;
pub mod catalog;
mod error;
pub mod robots;

pub use builder::ModelBuilder;
pub use catalog::{LostDirection, Measure, SingularityDecl, SingularityType, MAX_SINGULARITIES};
pub use error::{ControlPointField, Field, JointField, ModelError, SingularityField};

use crate::spatial::{Inertia, Iso3, JVec, Mat3, Vec3};
use error::{check_gravity, check_link_dynamics, invalid};

/// Kind of a joint. Both act along/about the joint frame's z axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about z; `q` in rad.
    Revolute,
    /// Translation along z; `q` in m.
    Prismatic,
}

/// Denavit–Hartenberg convention of a link's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Standard (distal) DH: `T_{i−1,i} = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`; joint `i` moves
    /// about `z_{i−1}`; link frame `i` sits at the distal end of link `i`.
    Standard,
    /// Modified (proximal, Craig) DH: `T_{i−1,i} = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)`;
    /// link frame `i` lies on joint axis `i`. Here `a` and `alpha` hold `a_{i−1}`, `α_{i−1}`.
    Modified,
}

/// DH parameters of one link (m, rad). `theta` is the joint-angle offset for a revolute joint
/// (`θ_i = q_i + theta`) and the constant angle for a prismatic one; `d` likewise is the
/// constant offset for a revolute joint and the offset added to `q_i` for a prismatic one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dh {
    /// Link length `a_i` (standard) or `a_{i−1}` (modified), m.
    pub a: f64,
    /// Link twist `α_i` (standard) or `α_{i−1}` (modified), rad.
    pub alpha: f64,
    /// Link offset `d_i`, m.
    pub d: f64,
    /// Joint angle offset `θ_i`, rad.
    pub theta: f64,
}

/// Inertial parameters of a link, in its link frame: mass `m ≥ 0` (kg), centre of mass `c` in
/// the link frame (m) and the inertia tensor about the centre of mass in link-frame axes
/// (kg·m², symmetric, positive semi-definite). The builder moves them into the joint frame.
///
/// ```
/// let i = sroc::model::Inertial::from_components(1.0, [0.0; 3], [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
/// assert_eq!(i.inertia[(0, 1)], 0.1);
/// assert_eq!(i.inertia[(2, 0)], 0.3);
/// ```
pub type Inertial = Inertia;

/// Joint limits; each defaults to "none" (infinite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Velocity limit `|q̇| ≤ velocity` (rad/s or m/s).
    pub velocity: f64,
    /// Torque (force) limit `|τ| ≤ torque` (N·m or N).
    pub torque: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, torque: f64::INFINITY }
    }
}

/// Drive train of a joint: rotor inertia `J_m` (motor side, kg·m²) and gear ratio `G`. The link-
/// side armature `G² J_m` is added to the diagonal of the joint-space inertia.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drive {
    /// Rotor inertia `J_m`, motor side (kg·m²).
    pub rotor_inertia: f64,
    /// Gear ratio `G` (motor turns per joint turn; its sign is irrelevant here).
    pub gear_ratio: f64,
}

/// How a joint is placed relative to the previous one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement {
    /// Denavit–Hartenberg parameters in the given convention. A model must use one convention
    /// throughout.
    Dh(DhConvention, Dh),
    /// A general placement (used for URDF import): `X` from the previous link frame (or the
    /// base) to the joint frame, whose z axis is the joint axis, and `P` from the joint frame to
    /// this link's frame.
    Transform {
        /// Previous link frame → joint frame.
        joint: Iso3,
        /// Joint frame → link frame.
        link: Iso3,
    },
}

/// Description of one joint and the link it moves, as given to [`ModelBuilder::joint`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Joint name (defaults to `joint{i}`, 1-based).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Geometry.
    pub placement: Placement,
    /// Inertial parameters of the moved link, in its link frame.
    pub inertial: Inertial,
    /// Rotor inertia and gear ratio.
    pub drive: Drive,
    /// Link-side viscous friction coefficient `B` (N·m·s/rad): friction torque `−B q̇`.
    pub viscous: f64,
    /// Position, velocity and torque limits.
    pub limits: Limits,
}

impl JointSpec {
    /// A revolute joint with the given DH parameters and no inertia, drive, friction or limits.
    pub fn revolute(convention: DhConvention, dh: Dh) -> Self {
        JointSpec {
            name: String::new(),
            kind: JointKind::Revolute,
            placement: Placement::Dh(convention, dh),
            inertial: Inertial::default(),
            drive: Drive::default(),
            viscous: 0.0,
            limits: Limits::default(),
        }
    }
    /// A prismatic joint with the given DH parameters and no inertia, drive, friction or limits.
    pub fn prismatic(convention: DhConvention, dh: Dh) -> Self {
        JointSpec { kind: JointKind::Prismatic, ..Self::revolute(convention, dh) }
    }
    /// Sets the inertial parameters.
    pub fn with_inertial(mut self, inertial: Inertial) -> Self {
        self.inertial = inertial;
        self
    }
    /// Sets the drive.
    pub fn with_drive(mut self, drive: Drive) -> Self {
        self.drive = drive;
        self
    }
    /// Sets the limits.
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }
    /// Sets the link-side viscous friction coefficient.
    pub fn with_viscous(mut self, b: f64) -> Self {
        self.viscous = b;
        self
    }
    /// Sets the name.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }
}

/// A frame of the model that points, Jacobians and singular directions refer to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameId {
    /// The base (world) frame.
    Base,
    /// Link (DH) frame `k`, **1-based** as the paper counts (`1..=n`).
    Link(usize),
    /// The flange: link frame `n` followed by the tool transform.
    Flange,
}

/// The task directions a controller acts on, as a subset of the 6 rows `[vx vy vz ωx ωy ωz]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskAxes(pub [bool; 6]);

impl TaskAxes {
    /// All six directions (spatial arms).
    pub const ALL: TaskAxes = TaskAxes([true; 6]);
    /// Planar position `[vx, vy]` (planar arms moving in the base x–y plane).
    pub const PLANAR_XY: TaskAxes = TaskAxes([true, true, false, false, false, false]);
    /// Number of selected directions `m`.
    pub fn count(&self) -> usize {
        self.0.iter().filter(|b| **b).count()
    }
}

/// The point whose motion is controlled, rigidly attached to a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlPoint {
    /// Name (e.g. `wrist_centre`).
    pub name: String,
    /// Frame it is attached to.
    pub frame: FrameId,
    /// Pose of the control point in that frame.
    pub offset: Iso3,
}

/// A named joint configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPose {
    /// Name (e.g. `qz`).
    pub name: String,
    /// Joint positions (rad or m), one per joint.
    pub q: Vec<f64>,
}

/// One joint of a validated model: its description (name, kind, inertial parameters as given,
/// drive, friction, limits) and the derived quantities the algorithms use (crate-internal).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Offset added to `q` in the joint motion (rad or m).
    pub(crate) offset: f64,
    /// Rotation of `X_i` (previous joint frame → this joint frame, before the joint motion).
    pub(crate) x_rot: Mat3,
    /// Translation of `X_i`.
    pub(crate) x_pos: Vec3,
    /// Joint frame → link frame (`P_i`).
    pub(crate) joint_to_link: Iso3,
    /// Rotation matrix of `P_i` (precomputed).
    pub(crate) link_rot: Mat3,
    /// Whether `P_i` is the identity (modified DH), so link frame = joint frame.
    pub(crate) link_identity: bool,
    /// Inertial parameters as given, in the link frame.
    pub inertial: Inertial,
    /// The same inertial parameters in the joint frame.
    pub(crate) inertia: Inertia,
    /// The constant part of the relative transform `X_i` (its kind, translation) for the
    /// dynamics kernels, derived from `x_rot`, `x_pos` once at build.
    pub(crate) link: crate::dynamics::Link,
    /// The body's inertia about the joint origin (`m`, `m c`, `I_O`), derived from `inertia`.
    pub(crate) body: crate::dynamics::Body,
    /// Drive parameters.
    pub drive: Drive,
    /// Armature `G² J_m` (kg·m² or kg).
    pub(crate) armature: f64,
    /// Link-side viscous friction coefficient.
    pub viscous: f64,
    /// Limits.
    pub limits: Limits,
}

impl Joint {
    /// Offset added to `q_i` in the joint motion (rad or m): the DH `θ_i` of a revolute joint,
    /// `d_i` of a prismatic one, 0 for a transform placement.
    ///
    /// ```
    /// let p = sroc::model::robots::puma560();
    /// assert_eq!(p.joints()[0].offset(), 0.0);
    /// ```
    pub fn offset(&self) -> f64 {
        self.offset
    }
    /// Link-side armature `G² J_m` (kg·m² or kg), added to the diagonal of `A(q)`.
    ///
    /// ```
    /// let p = sroc::model::robots::puma560();
    /// let j = &p.joints()[0];
    /// assert_eq!(j.armature(), j.drive.gear_ratio * j.drive.gear_ratio * j.drive.rotor_inertia);
    /// ```
    pub fn armature(&self) -> f64 {
        self.armature
    }
    /// The constant transform `X_i` that places this joint's frame, before its own motion
    /// `M_i(q_i)`, in the previous joint frame (after that joint's motion); for joint 1 in the
    /// world frame, base transform included. So `⁰T_i = ⁰T_{i−1} · X_i · M_i(q_i)` with
    /// `M_i = Rz(q_i + offset)` or `Tz(q_i + offset)` (see the [module docs](self)); exporters
    /// (MJCF) nest bodies with it.
    ///
    /// ```
    /// use sroc::{kinematics::forward_kinematics, model::robots, spatial::rot_z};
    /// let p = robots::puma560();
    /// let q = p.joint_vector("q", &[0.3, -0.2, 0.1, 0.5, 0.4, -0.6]).unwrap();
    /// let (r1, _) = forward_kinematics(&p, &q).joint_frame(0);
    /// let x1 = p.joints()[0].placement();
    /// assert!((r1 - x1.rotation.to_rotation_matrix().matrix() * rot_z(0.3 + p.joints()[0].offset())).norm() < 1e-15);
    /// ```
    pub fn placement(&self) -> Iso3 {
        crate::spatial::iso(&self.x_rot, &self.x_pos)
    }
    /// The constant transform `P_i` from the joint frame to the link frame (identity for
    /// modified DH; `Tx(a_i) Rx(α_i)` for standard DH; the URDF link frame's pose otherwise).
    pub fn joint_to_link(&self) -> &Iso3 {
        &self.joint_to_link
    }
    /// The link's inertial parameters expressed in the joint frame (the [`Joint::inertial`]
    /// given in the link frame, moved by [`Joint::joint_to_link`]): what the dynamics use.
    pub fn joint_frame_inertia(&self) -> &Inertia {
        &self.inertia
    }
}

/// An immutable, validated serial-chain robot model.
///
/// Build one with [`ModelBuilder`] or take a built-in with [`robots::by_name`].
///
/// ```
/// let puma = sroc::model::robots::puma560();
/// assert_eq!(puma.dof(), 6);
/// assert_eq!(puma.control_point().name, "wrist_centre");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    name: String,
    joints: Vec<Joint>,
    gravity: Vec3,
    base: Iso3,
    tool: Iso3,
    control_point: ControlPoint,
    task_axes: TaskAxes,
    poses: Vec<NamedPose>,
    convention: Option<DhConvention>,
    singularities: Vec<SingularityDecl>,
}

impl Model {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// The joints, in chain order (index 0 is joint 1).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Gravity acceleration vector in the base frame (m/s²), e.g. `[0, 0, −9.81]`.
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// Base transform (world ← DH frame 0).
    pub fn base(&self) -> &Iso3 {
        &self.base
    }
    /// Tool transform (link frame n → flange).
    pub fn tool(&self) -> &Iso3 {
        &self.tool
    }
    /// The controlled point.
    pub fn control_point(&self) -> &ControlPoint {
        &self.control_point
    }
    /// Controlled task directions.
    pub fn task_axes(&self) -> TaskAxes {
        self.task_axes
    }
    /// Named poses.
    pub fn poses(&self) -> &[NamedPose] {
        &self.poses
    }
    /// DH convention, if the model was built from DH parameters.
    pub fn convention(&self) -> Option<DhConvention> {
        self.convention
    }
    /// The declared singularity catalog (empty: the SVD is used).
    pub fn singularities(&self) -> &[SingularityDecl] {
        &self.singularities
    }
    /// Looks up a named pose.
    pub fn pose(&self, name: &str) -> Result<JVec, ModelError> {
        self.poses
            .iter()
            .find(|p| p.name == name)
            .map(|p| self.joint_vector("pose", &p.q).expect("poses are validated at build"))
            .ok_or_else(|| ModelError::Unknown {
                kind: "pose",
                name: name.into(),
                known: self.poses.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
            })
    }

    /// Validates a joint-space vector (`q`, `q̇`, `q̈`, `τ`) once, at the boundary: it must have
    /// one finite entry per joint. Returns it as a fixed-capacity [`JVec`] (padded with zeros),
    /// the type every algorithm takes, so no algorithm needs to re-check.
    ///
    /// ```
    /// let puma = sroc::model::robots::puma560();
    /// assert!(puma.joint_vector("q", &[0.0; 6]).is_ok());
    /// assert!(puma.joint_vector("q", &[0.0; 5]).is_err());
    /// assert!(puma.joint_vector("q", &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).is_err());
    /// ```
    pub fn joint_vector(&self, what: &str, v: &[f64]) -> Result<JVec, ModelError> {
        joint_vector(self.dof(), v, || what.to_string(), |entry| Field::JointVector { what: what.to_string(), entry })
    }

    /// Resolves a user-facing 1-based link index into a [`FrameId`], checking its range.
    pub fn link_frame(&self, k: usize) -> Result<FrameId, ModelError> {
        if k == 0 {
            Ok(FrameId::Base)
        } else if k <= self.dof() {
            Ok(FrameId::Link(k))
        } else {
            Err(invalid(Field::Frame, format!("a link frame index in 0..={}, got {k}", self.dof())))
        }
    }

    /// A copy with changed dynamic parameters: `f(i, inertial, viscous)` may edit joint `i`'s
    /// link inertial parameters (link frame) and viscous friction; the result is re-validated.
    /// Kinematics, drives and limits are kept. Used to build a plant that differs from the
    /// controller's model.
    ///
    /// ```
    /// let p = sroc::model::robots::puma560();
    /// let heavy = p.with_dynamics(|_, inl, _| inl.mass *= 1.2).unwrap();
    /// assert!((heavy.joints()[1].inertial.mass - 1.2 * 17.4).abs() < 1e-12);
    /// ```
    pub fn with_dynamics(&self, mut f: impl FnMut(usize, &mut Inertial, &mut f64)) -> Result<Model, ModelError> {
        let mut out = self.clone();
        for (i, j) in out.joints.iter_mut().enumerate() {
            let (mut inl, mut b) = (j.inertial, j.viscous);
            f(i, &mut inl, &mut b);
            check_link_dynamics(i, &inl, b)?;
            j.inertia = inl.transformed(&j.joint_to_link);
            j.body = crate::dynamics::Body::of(&j.inertia);
            j.inertial = inl;
            j.viscous = b;
        }
        Ok(out)
    }

    /// A copy with another singularity catalog (validated as at build: names, thresholds,
    /// frames, joints, measures and directions), e.g. to tune a region's threshold `s0_k`.
    ///
    /// ```
    /// let p = sroc::model::robots::puma560();
    /// let mut cat = p.singularities().to_vec();
    /// cat[2].threshold *= 2.0; // a wider wrist region
    /// let wide = p.with_catalog(cat).unwrap();
    /// assert_eq!(wide.singularities()[2].threshold, 2.0 * p.singularities()[2].threshold);
    /// let mut bad = p.singularities().to_vec();
    /// bad[0].threshold = -1.0;
    /// assert!(p.with_catalog(bad).unwrap_err().to_string().contains("threshold"));
    /// ```
    pub fn with_catalog(&self, singularities: Vec<SingularityDecl>) -> Result<Model, ModelError> {
        catalog::validate(&singularities, self.dof())?;
        Ok(Model { singularities, ..self.clone() })
    }

    /// A copy with another gravity vector (base frame, m/s²).
    ///
    /// ```
    /// let p = sroc::model::robots::puma560().with_gravity([0.0; 3]).unwrap();
    /// assert_eq!(p.gravity().norm(), 0.0);
    /// ```
    pub fn with_gravity(&self, g: [f64; 3]) -> Result<Model, ModelError> {
        check_gravity(&g)?;
        Ok(Model { gravity: Vec3::from(g), ..self.clone() })
    }

    /// Viscous friction torque the motors must supply at `q̇`: `τ_f,i = B_i q̇_i` (so that the
    /// plant obeys `A q̈ + b + g + τ_f = τ`).
    pub fn friction_torque(&self, qd: &JVec) -> JVec {
        let mut t = JVec::zeros();
        for (i, j) in self.joints.iter().enumerate() {
            t[i] = j.viscous * qd[i];
        }
        t
    }
}

/// A joint-space vector of `n` finite entries as a [`JVec`]; `what` names it in a length error,
/// `field(i)` locates a non-finite entry `i`.
fn joint_vector(n: usize, v: &[f64], what: impl FnOnce() -> String, field: impl FnOnce(usize) -> Field) -> Result<JVec, ModelError> {
    if v.len() != n {
        return Err(ModelError::Length { what: what(), expected: n, got: v.len() });
    }
    let mut out = JVec::zeros();
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(field(i), format!("a finite number, got {x}")));
        }
        out[i] = *x;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ModelBuilder {
        ModelBuilder::new("t").joint(JointSpec::revolute(DhConvention::Standard, Dh { a: 1.0, ..Dh::default() }))
    }

    #[test]
    fn joint_vector_checks_length_and_finiteness() {
        let m = arm().build().unwrap();
        assert_eq!(m.joint_vector("q", &[0.5]).unwrap()[0], 0.5);
        assert!(matches!(m.joint_vector("q", &[]), Err(ModelError::Length { expected: 1, got: 0, .. })));
        assert!(m.joint_vector("q", &[f64::INFINITY]).unwrap_err().to_string().contains("q[0] (joint 1)"));
    }
}

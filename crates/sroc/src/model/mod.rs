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

pub mod catalog;
pub mod robots;

pub use catalog::{LostDirection, Measure, SingularityDecl, SingularityType};

use crate::spatial::{iso, rot_x, rot_z, rotation, Iso3, JVec, Mat3, Vec3, MAX_DOF};
use nalgebra::Translation3;
use thiserror::Error;

/// Errors raised while building a model or validating inputs against it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A value is not a finite number, out of range, or physically impossible.
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// Which value, e.g. `joint 2 mass` (1-based joint numbers).
        field: String,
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

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::Invalid { field: field.into(), reason: reason.into() }
}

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

/// Inertial parameters of a link, in its link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass `m` (kg), `m ≥ 0`.
    pub mass: f64,
    /// Centre of mass `c` in the link frame (m).
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, link-frame axes (kg·m²): symmetric, positive
    /// semi-definite.
    pub inertia: Mat3,
}

impl Default for Inertial {
    fn default() -> Self {
        Inertial { mass: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros() }
    }
}

impl Inertial {
    /// Inertia tensor from the six components `[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` (the order of
    /// roboticstoolbox and of Corke's tables).
    ///
    /// ```
    /// let i = sroc::model::Inertial::from_components(1.0, [0.0; 3], [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    /// assert_eq!(i.inertia[(0, 1)], 0.1);
    /// assert_eq!(i.inertia[(2, 0)], 0.3);
    /// ```
    pub fn from_components(mass: f64, com: [f64; 3], i: [f64; 6]) -> Self {
        let [xx, yy, zz, xy, yz, xz] = i;
        Inertial { mass, com: Vec3::from(com), inertia: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
    }
}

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

/// One joint of a validated model, with the derived quantities the algorithms use.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Offset added to `q` in the joint motion (rad or m).
    pub offset: f64,
    /// Rotation of `X_i` (previous joint frame → this joint frame, before the joint motion).
    pub x_rot: Mat3,
    /// Translation of `X_i`.
    pub x_pos: Vec3,
    /// Joint frame → link frame (`P_i`).
    pub joint_to_link: Iso3,
    /// Rotation matrix of `P_i` (precomputed).
    pub link_rot: Mat3,
    /// Whether `P_i` is the identity (modified DH), so link frame = joint frame.
    pub link_identity: bool,
    /// Inertial parameters as given, in the link frame.
    pub inertial: Inertial,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the joint frame (m).
    pub com: Vec3,
    /// Inertia about the centre of mass, joint-frame axes (kg·m²).
    pub inertia_com: Mat3,
    /// Drive parameters.
    pub drive: Drive,
    /// Armature `G² J_m` (kg·m² or kg).
    pub armature: f64,
    /// Link-side viscous friction coefficient.
    pub viscous: f64,
    /// Limits.
    pub limits: Limits,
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
        if v.len() != self.dof() {
            return Err(ModelError::Length { what: what.into(), expected: self.dof(), got: v.len() });
        }
        let mut out = JVec::zeros();
        for (i, x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(format!("{what}[{}] (joint {})", i, i + 1), format!("a finite number, got {x}")));
            }
            out[i] = *x;
        }
        Ok(out)
    }

    /// Resolves a user-facing 1-based link index into a [`FrameId`], checking its range.
    pub fn link_frame(&self, k: usize) -> Result<FrameId, ModelError> {
        if k == 0 {
            Ok(FrameId::Base)
        } else if k <= self.dof() {
            Ok(FrameId::Link(k))
        } else {
            Err(invalid("frame", format!("a link frame index in 0..={}, got {k}", self.dof())))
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
    /// assert!((heavy.joints()[1].mass - 1.2 * 17.4).abs() < 1e-12);
    /// ```
    pub fn with_dynamics(&self, mut f: impl FnMut(usize, &mut Inertial, &mut f64)) -> Result<Model, ModelError> {
        let mut out = self.clone();
        for (i, j) in out.joints.iter_mut().enumerate() {
            let (mut inl, mut b) = (j.inertial, j.viscous);
            f(i, &mut inl, &mut b);
            check_link_dynamics(i, &inl, b)?;
            (j.com, j.inertia_com) = inertial_in_joint_frame(&j.joint_to_link, &inl);
            j.inertial = inl;
            j.mass = inl.mass;
            j.viscous = b;
        }
        Ok(out)
    }

    /// A copy with another gravity vector (base frame, m/s²).
    ///
    /// ```
    /// let p = sroc::model::robots::puma560().with_gravity([0.0; 3]).unwrap();
    /// assert_eq!(p.gravity().norm(), 0.0);
    /// ```
    pub fn with_gravity(&self, g: [f64; 3]) -> Result<Model, ModelError> {
        check_finite("gravity", &g)?;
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

/// Builder of a [`Model`]; [`ModelBuilder::build`] validates everything once.
///
/// ```
/// use sroc::model::{ModelBuilder, JointSpec, DhConvention, Dh, Inertial, TaskAxes};
/// let link = |a: f64| JointSpec::revolute(DhConvention::Standard, Dh { a, ..Dh::default() })
///     .with_inertial(Inertial::from_components(1.0, [-a / 2.0, 0.0, 0.0], [1e-3, 0.02, 0.02, 0.0, 0.0, 0.0]));
/// let arm = ModelBuilder::new("two-link")
///     .joint(link(0.5))
///     .joint(link(0.4))
///     .gravity([0.0, -9.81, 0.0])
///     .task_axes(TaskAxes::PLANAR_XY)
///     .build()
///     .unwrap();
/// assert_eq!(arm.dof(), 2);
/// // Invalid values are rejected with the offending field named:
/// let err = ModelBuilder::new("bad").joint(link(0.5).with_inertial(Inertial::from_components(-1.0, [0.0; 3], [0.0; 6]))).build();
/// assert!(err.unwrap_err().to_string().contains("joint 1 mass"));
/// ```
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    name: String,
    joints: Vec<JointSpec>,
    gravity: [f64; 3],
    base: Iso3,
    tool: Iso3,
    control_point: Option<ControlPoint>,
    task_axes: TaskAxes,
    poses: Vec<NamedPose>,
    singularities: Vec<SingularityDecl>,
}

impl ModelBuilder {
    /// Starts a model with standard gravity `[0, 0, −9.81]`, identity base and tool, control
    /// point at the flange and all six task directions.
    pub fn new(name: impl Into<String>) -> Self {
        ModelBuilder {
            name: name.into(),
            joints: Vec::new(),
            gravity: [0.0, 0.0, -9.81],
            base: Iso3::identity(),
            tool: Iso3::identity(),
            control_point: None,
            task_axes: TaskAxes::ALL,
            poses: Vec::new(),
            singularities: Vec::new(),
        }
    }
    /// Declares a named singularity (see [`catalog`]).
    pub fn singularity(mut self, s: SingularityDecl) -> Self {
        self.singularities.push(s);
        self
    }
    /// Appends a joint (and the link it moves).
    pub fn joint(mut self, j: JointSpec) -> Self {
        self.joints.push(j);
        self
    }
    /// Gravity in the base frame (m/s²).
    pub fn gravity(mut self, g: [f64; 3]) -> Self {
        self.gravity = g;
        self
    }
    /// Base transform (world ← DH frame 0).
    pub fn base(mut self, t: Iso3) -> Self {
        self.base = t;
        self
    }
    /// Tool transform (link frame n → flange).
    pub fn tool(mut self, t: Iso3) -> Self {
        self.tool = t;
        self
    }
    /// The controlled point (default: the flange, named `flange`).
    pub fn control_point(mut self, name: impl Into<String>, frame: FrameId, offset: Iso3) -> Self {
        self.control_point = Some(ControlPoint { name: name.into(), frame, offset });
        self
    }
    /// Controlled task directions (default: all six).
    pub fn task_axes(mut self, axes: TaskAxes) -> Self {
        self.task_axes = axes;
        self
    }
    /// Adds a named pose.
    pub fn pose(mut self, name: impl Into<String>, q: &[f64]) -> Self {
        self.poses.push(NamedPose { name: name.into(), q: q.to_vec() });
        self
    }

    /// Validates and builds the model.
    ///
    /// Checks: `1 ≤ n ≤ MAX_DOF`; one DH convention; every number finite; `m ≥ 0`; inertia
    /// symmetric and positive semi-definite; `J_m ≥ 0`; `B ≥ 0`; `lower ≤ upper`; velocity and
    /// torque limits `> 0`; rigid transforms orthonormal; control-point frame in range; at least
    /// one task axis and no more than `n`… (a task of `m > n` rows is allowed, it is simply never
    /// full rank); poses of length `n` with finite entries.
    pub fn build(self) -> Result<Model, ModelError> {
        let n = self.joints.len();
        if n == 0 {
            return Err(invalid("joints", "at least one joint"));
        }
        if n > MAX_DOF {
            return Err(invalid("joints", format!("at most {MAX_DOF} joints, got {n}")));
        }
        let g = Vec3::from(self.gravity);
        check_finite("gravity", g.as_slice())?;
        check_iso("base transform", &self.base)?;
        check_iso("tool transform", &self.tool)?;
        let mut convention = None;
        let mut joints = Vec::with_capacity(n);
        // Constant transform from the previous joint frame to the previous link frame
        // (the base transform for the first joint).
        let mut prev_post = self.base;
        for (i, s) in self.joints.iter().enumerate() {
            let f = |what: &str| format!("joint {} {what}", i + 1);
            let (pre, post, offset) = match s.placement {
                Placement::Dh(conv, dh) => {
                    check_finite(&f("DH parameters"), &[dh.a, dh.alpha, dh.d, dh.theta])?;
                    if i > 0 && convention.is_none() {
                        return Err(invalid(
                            f("placement"),
                            "a general transform like the previous joints (DH and transform placements mixed)",
                        ));
                    }
                    match convention {
                        None => convention = Some(conv),
                        Some(c) if c != conv => {
                            return Err(invalid(f("DH convention"), "the same convention for every joint (standard and modified mixed)"))
                        }
                        _ => {}
                    }
                    let (fixed_rz, fixed_tz, offset) = match s.kind {
                        JointKind::Revolute => (0.0, dh.d, dh.theta),
                        JointKind::Prismatic => (dh.theta, 0.0, dh.d),
                    };
                    let rz_tz = iso(&rot_z(fixed_rz), &Vec3::new(0.0, 0.0, fixed_tz));
                    match conv {
                        DhConvention::Modified => {
                            let xa = iso(&rot_x(dh.alpha), &Vec3::zeros()) * Translation3::new(dh.a, 0.0, 0.0);
                            (xa * rz_tz, Iso3::identity(), offset)
                        }
                        DhConvention::Standard => {
                            let post = Iso3::from_parts(Translation3::new(dh.a, 0.0, 0.0), Iso3::identity().rotation)
                                * iso(&rot_x(dh.alpha), &Vec3::zeros());
                            (rz_tz, post, offset)
                        }
                    }
                }
                Placement::Transform { joint, link } => {
                    check_iso(&f("placement"), &joint)?;
                    check_iso(&f("link transform"), &link)?;
                    if convention.is_some() {
                        return Err(invalid(f("placement"), "DH parameters like the other joints"));
                    }
                    (joint, link, 0.0)
                }
            };
            let x = prev_post * pre;
            prev_post = post;
            let inl = &s.inertial;
            check_link_dynamics(i, inl, s.viscous)?;
            check_finite(&f("rotor inertia"), &[s.drive.rotor_inertia, s.drive.gear_ratio])?;
            if s.drive.rotor_inertia < 0.0 {
                return Err(invalid(f("rotor inertia"), format!("≥ 0, got {}", s.drive.rotor_inertia)));
            }
            let l = &s.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return Err(invalid(f("position limits"), format!("lower ≤ upper, got [{}, {}]", l.lower, l.upper)));
            }
            if !(l.velocity > 0.0) {
                return Err(invalid(f("velocity limit"), format!("> 0, got {}", l.velocity)));
            }
            if !(l.torque > 0.0) {
                return Err(invalid(f("torque limit"), format!("> 0, got {}", l.torque)));
            }
            let rp = rotation(&post);
            let (com, inertia_com) = inertial_in_joint_frame(&post, inl);
            joints.push(Joint {
                name: if s.name.is_empty() { format!("joint{}", i + 1) } else { s.name.clone() },
                kind: s.kind,
                offset,
                x_rot: rotation(&x),
                x_pos: x.translation.vector,
                joint_to_link: post,
                link_rot: rp,
                link_identity: post.translation.vector == Vec3::zeros() && rp == Mat3::identity(),
                inertial: *inl,
                mass: inl.mass,
                com,
                inertia_com,
                drive: s.drive,
                armature: s.drive.gear_ratio * s.drive.gear_ratio * s.drive.rotor_inertia,
                viscous: s.viscous,
                limits: *l,
            });
        }
        let control_point =
            self.control_point.unwrap_or(ControlPoint { name: "flange".into(), frame: FrameId::Flange, offset: Iso3::identity() });
        check_iso("control point offset", &control_point.offset)?;
        if let FrameId::Link(k) = control_point.frame {
            if k == 0 || k > n {
                return Err(invalid("control point frame", format!("a link frame in 1..={n}, got {k}")));
            }
        }
        if self.task_axes.count() == 0 {
            return Err(invalid("task axes", "at least one controlled direction"));
        }
        let model = Model {
            name: self.name,
            joints,
            gravity: g,
            base: self.base,
            tool: self.tool,
            control_point,
            task_axes: self.task_axes,
            poses: Vec::new(),
            convention,
            singularities: Vec::new(),
        };
        for p in &self.poses {
            model.joint_vector(&format!("pose '{}'", p.name), &p.q)?;
        }
        if self.singularities.len() > crate::singularity::MAX_SINGULARITIES {
            return Err(invalid(
                "singularities",
                format!("at most {} declarations, got {}", crate::singularity::MAX_SINGULARITIES, self.singularities.len()),
            ));
        }
        for (k, d) in self.singularities.iter().enumerate() {
            let f = |what: &str| format!("singularity '{}' {what}", if d.name.is_empty() { k.to_string() } else { d.name.clone() });
            if d.name.is_empty() || self.singularities[..k].iter().any(|o| o.name == d.name) {
                return Err(invalid(f("name"), "a unique, non-empty name"));
            }
            if !(d.threshold.is_finite() && d.threshold > 0.0) {
                return Err(invalid(f("threshold"), format!("a finite threshold > 0, got {}", d.threshold)));
            }
            check_frame(&f("frame"), d.frame, n)?;
            if d.associated_joint >= n {
                return Err(invalid(f("associated joint"), format!("a joint in 1..={n}, got {}", d.associated_joint + 1)));
            }
            match d.measure {
                Measure::JointSine { joint, offset, scale } => {
                    if joint >= n {
                        return Err(invalid(f("measure joint"), format!("a joint in 1..={n}, got {}", joint + 1)));
                    }
                    check_finite(&f("measure"), &[offset, scale])?;
                }
                Measure::PointCoordinate { frame, axis, scale } => {
                    check_frame(&f("measure frame"), frame, n)?;
                    if axis > 2 {
                        return Err(invalid(f("measure axis"), "x, y or z"));
                    }
                    check_finite(&f("measure"), &[scale])?;
                }
                Measure::TaskDeterminant | Measure::SigmaMin => {}
            }
            match d.direction {
                LostDirection::InFrame(v) => {
                    check_finite(&f("direction"), v.as_slice())?;
                    if (v.norm() - 1.0).abs() > 1e-9 {
                        return Err(invalid(f("direction"), format!("a unit 6-vector, got norm {}", v.norm())));
                    }
                }
                LostDirection::TowardControlPoint { from } => check_frame(&f("direction frame"), from, n)?,
                LostDirection::LinearBlock { joints } => {
                    if joints == 0 || joints > n || joints > 6 {
                        return Err(invalid(f("direction joints"), format!("1..={}, got {joints}", n.min(6))));
                    }
                }
                LostDirection::Svd => {}
            }
        }
        Ok(Model { poses: self.poses, singularities: self.singularities, ..model })
    }
}

/// Validates a link's inertial parameters and viscous friction (joint `i`, 0-based).
fn check_link_dynamics(i: usize, inl: &Inertial, viscous: f64) -> Result<(), ModelError> {
    let f = |w: &str| format!("joint {} {w}", i + 1);
    check_finite(&f("mass"), &[inl.mass])?;
    if inl.mass < 0.0 {
        return Err(invalid(f("mass"), format!("a mass ≥ 0 kg, got {}", inl.mass)));
    }
    check_finite(&f("centre of mass"), inl.com.as_slice())?;
    check_finite(&f("inertia"), inl.inertia.as_slice())?;
    check_inertia(&f("inertia"), &inl.inertia)?;
    check_finite(&f("viscous friction"), &[viscous])?;
    if viscous < 0.0 {
        return Err(invalid(f("viscous friction"), format!("≥ 0, got {viscous}")));
    }
    Ok(())
}

/// Centre of mass and inertia about it, moved from the link frame into the joint frame
/// (`P_i` = joint → link).
fn inertial_in_joint_frame(joint_to_link: &Iso3, inl: &Inertial) -> (Vec3, Mat3) {
    let rp = rotation(joint_to_link);
    (joint_to_link * nalgebra::Point3::from(inl.com) - nalgebra::Point3::origin(), rp * inl.inertia * rp.transpose())
}

fn check_frame(field: &str, f: FrameId, n: usize) -> Result<(), ModelError> {
    match f {
        FrameId::Link(k) if k == 0 || k > n => Err(invalid(field, format!("a link frame in 1..={n}, got {k}"))),
        _ => Ok(()),
    }
}

fn check_finite(field: &str, v: &[f64]) -> Result<(), ModelError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(invalid(field, format!("finite numbers, got {x}"))),
        None => Ok(()),
    }
}

fn check_iso(field: &str, t: &Iso3) -> Result<(), ModelError> {
    check_finite(field, t.translation.vector.as_slice())?;
    check_finite(field, t.rotation.coords.as_slice())?;
    if (t.rotation.coords.norm() - 1.0).abs() > 1e-9 {
        return Err(invalid(field, "a proper rotation"));
    }
    Ok(())
}

fn check_inertia(field: &str, i: &Mat3) -> Result<(), ModelError> {
    let scale = i.abs().max().max(1e-300);
    if (i - i.transpose()).abs().max() > 1e-12 * scale {
        return Err(invalid(field, "a symmetric tensor"));
    }
    let eig = i.symmetric_eigenvalues();
    if eig.min() < -1e-12 * scale {
        return Err(invalid(
            field,
            format!("a positive semi-definite tensor, got principal moments {:.3e}, {:.3e}, {:.3e}", eig[0], eig[1], eig[2]),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ModelBuilder {
        ModelBuilder::new("t").joint(JointSpec::revolute(DhConvention::Standard, Dh { a: 1.0, ..Dh::default() }))
    }

    #[test]
    fn rejects_bad_values_naming_them() {
        let bad_inertia = Inertial::from_components(1.0, [0.0; 3], [1.0, -1.0, 1.0, 0.0, 0.0, 0.0]);
        let e = arm().joint(JointSpec::revolute(DhConvention::Standard, Dh::default()).with_inertial(bad_inertia)).build();
        let msg = e.unwrap_err().to_string();
        assert!(msg.contains("joint 2 inertia") && msg.contains("positive semi-definite"), "{msg}");
        let e = arm().gravity([0.0, f64::NAN, 0.0]).build().unwrap_err().to_string();
        assert!(e.contains("gravity"), "{e}");
        let e = arm().joint(JointSpec::revolute(DhConvention::Modified, Dh::default())).build().unwrap_err().to_string();
        assert!(e.contains("convention"), "{e}");
        let e = arm().pose("p", &[0.0, 1.0]).build().unwrap_err().to_string();
        assert!(e.contains("pose 'p'"), "{e}");
        let e = arm()
            .joint(JointSpec::revolute(DhConvention::Standard, Dh::default()).with_limits(Limits {
                lower: 1.0,
                upper: 0.0,
                ..Limits::default()
            }))
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint 2 position limits"), "{e}");
        let mut b = arm();
        for _ in 0..MAX_DOF {
            b = b.joint(JointSpec::revolute(DhConvention::Standard, Dh::default()));
        }
        assert!(b.build().unwrap_err().to_string().contains("at most"));
    }

    #[test]
    fn joint_vector_checks_length_and_finiteness() {
        let m = arm().build().unwrap();
        assert_eq!(m.joint_vector("q", &[0.5]).unwrap()[0], 0.5);
        assert!(matches!(m.joint_vector("q", &[]), Err(ModelError::Length { expected: 1, got: 0, .. })));
        assert!(m.joint_vector("q", &[f64::INFINITY]).unwrap_err().to_string().contains("q[0] (joint 1)"));
    }
}

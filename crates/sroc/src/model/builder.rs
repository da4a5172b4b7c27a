//! [`ModelBuilder`]: describes a chain and validates it once into a [`Model`].

use super::bounds::{self, MAX_ANGLE, MAX_GEAR_RATIO, MAX_INERTIA, MAX_JOINT_POSITION, MAX_LENGTH};
use super::catalog::{self, SingularityDecl};
use super::error::{
    check_bounded, check_gravity, check_iso, check_link_dynamics, check_triangle, invalid, num, ControlPointField, Field, JointField,
    ModelError,
};
use super::{joint_vector, ControlPoint, DhConvention, FrameId, Joint, JointKind, JointSpec, Model, NamedPose, Placement, TaskAxes};
use crate::spatial::{iso, rot_x, rot_z, rotation, Iso3, Mat3, Vec3, MAX_DOF};
use nalgebra::Translation3;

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
    inertia_triangle: bool,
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
            inertia_triangle: true,
        }
    }
    /// Accepts link inertias whose principal moments violate the triangle inequality (no rigid
    /// body has them; checked by default). Only for reproducing published parameter sets that
    /// contain such values, e.g. roboticstoolbox's standard-DH PUMA 560, whose link 3 has
    /// `Iyy = 0.086 > Ixx + Izz = 0.0785`.
    pub fn allow_non_physical_inertia(mut self) -> Self {
        self.inertia_triangle = false;
        self
    }
    /// Declares a named singularity (see [`catalog`]); at most [`catalog::MAX_SINGULARITIES`].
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
    /// Checks: `1 ≤ n ≤ MAX_DOF`; one DH convention; every number finite and within the
    /// physically meaningful magnitudes of [`bounds`] (lengths ≤ 10³ m, masses ≤ 10⁶ kg, …);
    /// `m ≥ 0`; inertia symmetric and positive semi-definite, and for a link with mass obeying
    /// the triangle inequality (unless [`ModelBuilder::allow_non_physical_inertia`]); `J_m ≥ 0`; `B ≥ 0`; unique joint names; `lower ≤ upper`; velocity
    /// and torque limits `> 0`; rigid transforms orthonormal; control-point frame in range; at least
    /// one task axis and no more than `n`… (a task of `m > n` rows is allowed, it is simply never
    /// full rank); poses of length `n` with finite entries; the singularity catalog (at most
    /// [`catalog::MAX_SINGULARITIES`] declarations, consistent with the chain). A rejected value
    /// is a [`ModelError::Invalid`] whose [`Field`] locates it:
    ///
    /// ```
    /// use sroc::model::{Dh, DhConvention, Field, JointField, JointSpec, Limits, ModelBuilder, ModelError};
    /// let bad = Limits { velocity: 0.0, ..Limits::default() };
    /// let e = ModelBuilder::new("t").joint(JointSpec::revolute(DhConvention::Standard, Dh::default()).with_limits(bad)).build();
    /// let e = e.unwrap_err();
    /// assert!(matches!(&e, ModelError::Invalid { field: Field::Joint { index: 0, field: JointField::VelocityLimit }, .. }));
    /// assert_eq!(e.to_string(), "invalid joint 1 velocity limit: > 0, got 0");
    /// ```
    pub fn build(self) -> Result<Model, ModelError> {
        let n = self.joints.len();
        if n == 0 {
            return Err(invalid(Field::Joints, "at least one joint"));
        }
        if n > MAX_DOF {
            return Err(invalid(Field::Joints, format!("at most {MAX_DOF} joints, got {n}")));
        }
        let g = Vec3::from(self.gravity);
        check_gravity(g.as_slice())?;
        check_iso(Field::BaseTransform, &self.base)?;
        check_iso(Field::ToolTransform, &self.tool)?;
        let mut convention = None;
        let mut joints = Vec::with_capacity(n);
        // Constant transform from the previous joint frame to the previous link frame
        // (the base transform for the first joint).
        let mut prev_post = self.base;
        for (i, s) in self.joints.iter().enumerate() {
            let f = |field: JointField| Field::Joint { index: i, field };
            let (pre, post, offset) = match s.placement {
                Placement::Dh(conv, dh) => {
                    check_bounded(f(JointField::DhParameters), &[dh.a, dh.d], MAX_LENGTH, "lengths a, d in m")?;
                    check_bounded(f(JointField::DhParameters), &[dh.alpha, dh.theta], MAX_ANGLE, "angles alpha, theta in rad")?;
                    if i > 0 && convention.is_none() {
                        return Err(invalid(
                            f(JointField::Placement),
                            "a general transform like the previous joints (DH and transform placements mixed)",
                        ));
                    }
                    match convention {
                        None => convention = Some(conv),
                        Some(c) if c != conv => {
                            return Err(invalid(
                                f(JointField::DhConvention),
                                "the same convention for every joint (standard and modified mixed)",
                            ))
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
                    check_iso(f(JointField::Placement), &joint)?;
                    check_iso(f(JointField::LinkTransform), &link)?;
                    if convention.is_some() {
                        return Err(invalid(f(JointField::Placement), "DH parameters like the other joints"));
                    }
                    (joint, link, 0.0)
                }
            };
            let x = prev_post * pre;
            prev_post = post;
            let inl = &s.inertial;
            check_link_dynamics(i, inl, s.viscous)?;
            if self.inertia_triangle {
                check_triangle(i, inl)?;
            }
            check_bounded(f(JointField::RotorInertia), &[s.drive.rotor_inertia], MAX_INERTIA, "a rotor inertia in kg·m²")?;
            check_bounded(f(JointField::GearRatio), &[s.drive.gear_ratio], MAX_GEAR_RATIO, "a gear ratio")?;
            if s.drive.rotor_inertia < 0.0 {
                return Err(invalid(f(JointField::RotorInertia), format!("≥ 0, got {}", s.drive.rotor_inertia)));
            }
            let l = &s.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return Err(invalid(f(JointField::PositionLimits), format!("lower ≤ upper, got [{}, {}]", l.lower, l.upper)));
            }
            if !(l.velocity > 0.0) {
                return Err(invalid(f(JointField::VelocityLimit), format!("> 0, got {}", l.velocity)));
            }
            if l.velocity < bounds::MIN_VELOCITY_LIMIT {
                let min = bounds::MIN_VELOCITY_LIMIT;
                return Err(invalid(
                    f(JointField::VelocityLimit),
                    format!("≥ {min:e} rad/s or m/s (or no limit), got {}", num(l.velocity)),
                ));
            }
            if !(l.torque > 0.0) {
                return Err(invalid(f(JointField::TorqueLimit), format!("> 0, got {}", l.torque)));
            }
            let rp = rotation(&post);
            let name = if s.name.is_empty() { format!("joint{}", i + 1) } else { s.name.clone() };
            if let Some(k) = joints.iter().position(|j: &Joint| j.name == name) {
                return Err(invalid(Field::Joints, format!("unique joint names, got joints {} and {} both named '{name}'", k + 1, i + 1)));
            }
            let (x_rot, x_pos, inertia) = (crate::dynamics::XKind::snapped(&rotation(&x)), x.translation.vector, inl.transformed(&post));
            joints.push(Joint {
                name,
                kind: s.kind,
                offset,
                x_rot,
                x_pos,
                link: crate::dynamics::Link::constant(&x_rot, &x_pos),
                joint_to_link: post,
                link_rot: rp,
                link_identity: post.translation.vector == Vec3::zeros() && rp == Mat3::identity(),
                inertial: *inl,
                inertia,
                body: crate::dynamics::Body::of(&inertia),
                drive: s.drive,
                armature: s.drive.gear_ratio * s.drive.gear_ratio * s.drive.rotor_inertia,
                viscous: s.viscous,
                limits: *l,
            });
        }
        let control_point =
            self.control_point.unwrap_or(ControlPoint { name: "flange".into(), frame: FrameId::Flange, offset: Iso3::identity() });
        check_iso(Field::ControlPoint(ControlPointField::Offset), &control_point.offset)?;
        if let FrameId::Link(k) = control_point.frame {
            if k == 0 || k > n {
                return Err(invalid(Field::ControlPoint(ControlPointField::Frame), format!("a link frame in 1..={n}, got {k}")));
            }
        }
        if self.task_axes.count() == 0 {
            return Err(invalid(Field::TaskAxes, "at least one controlled direction"));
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
        for (k, p) in self.poses.iter().enumerate() {
            joint_vector(n, &p.q, || format!("pose '{}'", p.name), |entry| Field::Pose { index: k, name: p.name.clone(), entry })?;
            if let Some((entry, x)) = bounds::first_beyond(&p.q, MAX_JOINT_POSITION) {
                let field = Field::Pose { index: k, name: p.name.clone(), entry };
                return Err(invalid(field, format!("a joint position within ±{MAX_JOINT_POSITION:e} rad or m, got {}", num(x))));
            }
        }
        catalog::validate(&self.singularities, n)?;
        Ok(Model { poses: self.poses, singularities: self.singularities, ..model })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Dh, Inertial, Limits};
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
        // The location is typed; its text is the message's.
        let e = arm().joint(JointSpec::revolute(DhConvention::Standard, Dh::default()).with_inertial(bad_inertia)).build().unwrap_err();
        assert!(matches!(e, ModelError::Invalid { field: Field::Joint { index: 1, field: JointField::Inertia }, .. }), "{e:?}");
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
    fn rejects_magnitudes_that_cannot_be_meant() {
        let msg = |b: ModelBuilder| b.build().unwrap_err().to_string();
        let dh = |a: f64, alpha: f64| JointSpec::revolute(DhConvention::Standard, Dh { a, alpha, ..Dh::default() });
        let e = msg(arm().joint(dh(1e300, 0.0)));
        assert_eq!(e, "invalid joint 2 DH parameters: lengths a, d in m within ±1e3, got 1e300");
        let e = msg(arm().joint(dh(0.1, 90.0)));
        assert!(e.contains("joint 2 DH parameters: angles alpha, theta in rad within ±1.2566"), "{e}");
        let heavy = Inertial::from_components(1e308, [0.0; 3], [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(msg(arm().joint(dh(0.1, 0.0).with_inertial(heavy))), "invalid joint 2 mass: a mass ≤ 1e6 kg, got 1e308");
        let far = Inertial::from_components(1.0, [0.0, 2e3, 0.0], [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert!(msg(arm().joint(dh(0.1, 0.0).with_inertial(far))).contains("joint 2 centre of mass: coordinates in m within ±1e3"));
        let huge = Inertial::from_components(1.0, [0.0; 3], [1e13, 1e13, 1e13, 0.0, 0.0, 0.0]);
        assert!(msg(arm().joint(dh(0.1, 0.0).with_inertial(huge))).contains("joint 2 inertia: components in kg·m² within ±1e12"));
        assert!(msg(arm().gravity([0.0, 0.0, -1e300])).contains("gravity: components in m/s² within ±1e3"));
        let b = arm().tool(iso(&Mat3::identity(), &Vec3::new(0.0, 0.0, 1e4)));
        assert!(msg(b).contains("tool transform: a translation in m within ±1e3"));
        let geared = dh(0.1, 0.0).with_drive(super::super::Drive { rotor_inertia: 1e-4, gear_ratio: 1e200 });
        assert!(msg(arm().joint(geared)).contains("joint 2 rotor inertia: a gear ratio within ±1e4"));
        assert!(msg(arm().joint(dh(0.1, 0.0).with_viscous(1e300))).contains("joint 2 viscous friction: ≤ 1e9"));
        assert!(msg(arm().pose("far", &[5e3])).contains("pose 'far'[0] (joint 1): a joint position within ±1e3"));
        // The bounds themselves are accepted.
        let ok = Inertial::from_components(1e6, [1e3, 0.0, 0.0], [1e12, 1e12, 1e12, 0.0, 0.0, 0.0]);
        arm().joint(dh(1e3, 4.0 * std::f64::consts::PI).with_inertial(ok)).gravity([0.0, 0.0, -1e3]).build().unwrap();
    }

    #[test]
    fn rejects_duplicate_joint_names_and_impossible_inertias() {
        let named = |n: &str| JointSpec::revolute(DhConvention::Standard, Dh { a: 0.1, ..Dh::default() }).named(n);
        let e = ModelBuilder::new("t").joint(named("a")).joint(named("b")).joint(named("a")).build().unwrap_err();
        assert!(matches!(e, ModelError::Invalid { field: Field::Joints, .. }), "{e:?}");
        assert_eq!(e.to_string(), "invalid joints: unique joint names, got joints 1 and 3 both named 'a'");
        // A default name colliding with a given one.
        let e = ModelBuilder::new("t").joint(named("joint2")).joint(named("")).build().unwrap_err().to_string();
        assert!(e.contains("joints 1 and 2 both named 'joint2'"), "{e}");
        // Principal moments 1, 1, 3: positive definite, but no rigid body has them.
        let bad = Inertial::from_components(1.0, [0.0; 3], [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]);
        let e = arm().joint(named("x").with_inertial(bad)).build().unwrap_err();
        assert!(matches!(e, ModelError::Invalid { field: Field::Joint { index: 1, field: JointField::Inertia }, .. }), "{e:?}");
        assert!(e.to_string().contains("triangle inequality"), "{e}");
        // Equality (a thin disc, a slender rod) and its rounded print are fine; so is a massless
        // link's axis-only tensor (the PUMA 560's link 1).
        for (m, i) in [(1.0, [0.25, 0.25, 0.5]), (1.0, [0.0833333, 0.0833333, 0.166667]), (2.0, [0.0, 0.1, 0.1]), (0.0, [0.0, 0.0, 0.35])] {
            let inl = Inertial::from_components(m, [0.0; 3], [i[0], i[1], i[2], 0.0, 0.0, 0.0]);
            arm().joint(named("x").with_inertial(inl)).build().unwrap();
        }
    }
}

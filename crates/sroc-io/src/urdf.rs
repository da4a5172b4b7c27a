//! URDF import for serial chains.
//!
//! [`load_urdf`] reads a file, [`parse_urdf`] parses text (with [`urdf_rs`]); both return a
//! validated [`sroc::Model`] whose joints use [`Placement::Transform`]. `robots/planar2.urdf`
//! is an example (the built-in `planar2` arm).
//!
//! # What is read
//!
//! * **Structure.** The root link is the one link that is no joint's child; it is the base
//!   (world) frame of the model. From it the chain follows the links' child joints. A link may
//!   have several child joints only if at most one of them leads to further movable joints;
//!   the other branches must consist of `fixed` joints only and are welded to that link (a
//!   sensor or mounting frame). Two branches with movable joints (a tree), a link that is the
//!   child of two joints (a closed loop), a joint whose parent or child link is not defined, or
//!   links not connected to the root are errors naming the link or joint.
//! * **Joints.** `revolute` and `continuous` become revolute joints, `prismatic` prismatic ones;
//!   `fixed` joints are merged away: their transform is folded into the next joint's placement
//!   (or, past the last movable joint, into the tool transform) and their child link's inertia
//!   is lumped into the moving link they are attached to. `floating`, `planar` and `spherical`
//!   joints, and movable joints with `<mimic>`, are errors naming the joint.
//! * **Frames.** A joint's `<origin>` places the joint (= child link) frame in the parent link
//!   frame (`rpy`: `R = Rz(yaw) Ry(pitch) Rx(roll)`); its `<axis>` (default `1 0 0`, normalised)
//!   may be any direction. sroc's joint frame has its z axis along the joint axis, so the
//!   placement is `joint = origin · R_align` with `R_align z = axis` and `link = R_alignᵀ`; link
//!   frame `k` of the model ([`FrameId::Link`]`(k)`) is therefore exactly the URDF frame of the
//!   child link of the `k`-th movable joint.
//! * **Inertia.** `<inertial>`: mass, centre of mass `<origin xyz>` and the inertia tensor about
//!   the centre of mass in the axes of `<origin rpy>`, rotated into the link frame. Lumping uses
//!   the parallel-axis theorem. Links welded to the root do not move and are ignored (but
//!   still validated). A missing `<inertial>` means a massless link.
//! * **Limits.** `<limit lower upper velocity effort>` → [`Limits`]. A `continuous` joint has no
//!   position limits; `lower = upper` (which includes an absent `<limit>` or absent
//!   `lower`/`upper`, read as 0) means no position limits either; `velocity` or `effort` of 0
//!   or absent means none (infinite).
//! * **Friction.** `<dynamics damping>` → viscous friction `B` (N·m·s/rad); Coulomb
//!   `friction` is ignored.
//! * **Not in URDF**, hence taken from [`UrdfOptions`]: gravity (default `[0, 0, −9.81]`) and
//!   the control point, which is the frame of a named link, or by default the flange: the end
//!   of the chain, i.e. the last link reached by following single child joints past the last
//!   movable joint (the tool transform is the fixed transform from the last moving link to it).
//!   All six task axes are controlled; no poses are defined. A TOML robot file with a `urdf`
//!   key wraps a URDF and adds all of these, plus a singularity catalog (see
//!   [`crate::robot_file`], section *Wrapping a URDF*).
//!
//! ```
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm">
//!     <inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
//!       <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
//!   </link>
//!   <joint name="hinge" type="continuous">
//!     <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
//!   </joint>
//! </robot>"#;
//! let m = sroc_io::parse_urdf(urdf, "pendulum.urdf", &sroc_io::UrdfOptions::default()).unwrap();
//! assert_eq!((m.dof(), m.joints()[0].name.as_str()), (1, "hinge"));
//! ```

use crate::error::IoError;
use crate::pose::{fmt_num, xyz_rpy};
use sroc::model::{Drive, Field, FrameId, JointKind, JointSpec, Limits, ModelBuilder, Placement};
use sroc::spatial::{iso, Inertia, Iso3, Mat3, Vec3};
use sroc::{Model, ModelError};
use std::collections::HashMap;
use std::path::Path;
use urdf_rs::{Joint, JointType, Link, Robot};

/// What a URDF does not say: gravity and which link is controlled.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// Gravity acceleration in the root link's frame (m/s²). Default `[0, 0, −9.81]`.
    pub gravity: [f64; 3],
    /// Name of the link whose frame is the control point; `None` (default): the end of the
    /// chain (the flange).
    pub control_link: Option<String>,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions { gravity: [0.0, 0.0, -9.81], control_link: None }
    }
}

/// Reads a URDF file describing a serial chain (see the [module documentation](self)).
///
/// Errors name `path` and the offending link or joint.
///
/// ```
/// use sroc_io::{load_urdf, UrdfOptions};
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar2.urdf");
/// let arm = load_urdf(&path, &UrdfOptions { gravity: [0.0, -9.81, 0.0], control_link: None }).unwrap();
/// assert_eq!(arm.dof(), 2);
/// assert_eq!(arm.control_point().name, "tip");
/// ```
pub fn load_urdf(path: &Path, options: &UrdfOptions) -> Result<Model, IoError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read { path: origin.clone(), source })?;
    parse_urdf(&text, &origin, options)
}

/// Parses URDF text describing a serial chain (see the [module documentation](self)).
///
/// `origin` (usually the file name) starts every error message.
pub fn parse_urdf(text: &str, origin: &str, options: &UrdfOptions) -> Result<Model, IoError> {
    let (b, chain) = import(text, origin, None, options.gravity)?;
    let b = match &options.control_link {
        None => b,
        Some(cl) => match chain.link_frame(cl) {
            None => {
                return Err(chain.err("control link", format!("expected the name of a link, got '{cl}' (links: {})", chain.link_names())))
            }
            Some((frame, t)) => b.control_point(cl.clone(), frame, t),
        },
    };
    chain.build(b)
}

/// Imports the URDF text as a [`ModelBuilder`] with the chain's joints, the tool transform to
/// the end of the chain, `gravity` and the control point at the end link (named after it), and
/// the [`UrdfChain`] that resolves link names and maps the builder's errors back to URDF
/// elements. `name` overrides the URDF robot name.
///
/// The caller may change the builder (gravity, control point, task axes, poses, singularities)
/// before [`UrdfChain::build`].
pub(crate) fn import(text: &str, origin: &str, name: Option<String>, gravity: [f64; 3]) -> Result<(ModelBuilder, UrdfChain), IoError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| IoError::Syntax {
        origin: origin.to_string(),
        message: format!("invalid URDF: {e}"),
        line: None,
        column: None,
    })?;
    Importer::new(&robot, origin)?.chain(name, gravity)
}

/// What [`import`] learnt about a URDF chain besides the [`ModelBuilder`]: where its links are
/// in the model and which URDF joint is which model joint.
#[derive(Debug)]
pub(crate) struct UrdfChain {
    /// The origin of error messages (the URDF file).
    origin: String,
    /// The URDF robot name.
    robot: String,
    /// Per movable joint (model joint order): the URDF joint's name and its child link.
    joints: Vec<(String, String)>,
    /// Per link: the body it is welded to (0 = base, k = k-th moving link) and its pose there.
    frames: HashMap<String, (usize, Iso3)>,
    /// The end of the chain (the flange).
    end: String,
    /// All link names, sorted.
    links: Vec<String>,
}

impl UrdfChain {
    /// Number of movable joints.
    pub(crate) fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The model frame the URDF link `link` is rigidly attached to and the link frame's pose in
    /// it: the end of the chain is the flange; other links are placed in the base or link frame
    /// of the body they are welded to. `None` for an unknown link.
    pub(crate) fn link_frame(&self, link: &str) -> Option<(FrameId, Iso3)> {
        if link == self.end {
            return Some((FrameId::Flange, Iso3::identity()));
        }
        self.frames.get(link).map(|(k, t)| (if *k == 0 { FrameId::Base } else { FrameId::Link(*k) }, *t))
    }

    /// The link names, sorted and comma-separated (for error messages).
    pub(crate) fn link_names(&self) -> String {
        self.links.join(", ")
    }

    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> IoError {
        IoError::invalid(&self.origin, key, message)
    }

    /// Builds the model, naming the URDF joint in the builder's errors.
    pub(crate) fn build(&self, b: ModelBuilder) -> Result<Model, IoError> {
        b.build().map_err(|e| self.map_model_error(e))
    }

    /// Names the URDF element in a [`ModelError`] from the builder: a joint's value
    /// ([`Field::Joint`], `joint 2 mass`) becomes the key `joint 'elbow'` with the value and the
    /// link in the message; other locations keep their text (`tool transform`).
    pub(crate) fn map_model_error(&self, e: ModelError) -> IoError {
        match e {
            ModelError::Invalid { field, reason } => {
                if let Field::Joint { index, field: what } = field {
                    if let Some((joint, link)) = self.joints.get(index) {
                        return self
                            .err(joint_key(joint), format!("{what} (of link '{link}' and what is welded to it): expected {reason}"));
                    }
                }
                self.err(field.to_string(), format!("expected {reason}"))
            }
            other => self.err(format!("robot '{}'", self.robot), other.to_string()),
        }
    }
}

// ---------------------------------------------------------------------------------------------

fn link_key(name: &str) -> String {
    format!("link '{name}'")
}

fn joint_key(name: &str) -> String {
    format!("joint '{name}'")
}

/// A rotation taking z onto the unit vector `a`.
fn align_z(a: &Vec3) -> Mat3 {
    // Rodrigues for the minimal rotation z → b, stable for z·b ≥ 0: R = I + K + K²/(1 + c).
    fn minimal(b: &Vec3) -> Mat3 {
        let v = Vec3::z().cross(b);
        let c = b.z;
        let k = sroc::spatial::skew(&v);
        Mat3::identity() + k + k * k / (1.0 + c)
    }
    if a.z >= 0.0 {
        minimal(a)
    } else {
        // R = R_min(−a) · Rx(π): Rx(π) takes z to −z, R_min(−a) takes −z to a.
        minimal(&-a) * Mat3::from_diagonal(&Vec3::new(1.0, -1.0, -1.0))
    }
}

/// One movable joint of the chain being built.
struct Moving<'a> {
    joint: &'a Joint,
    kind: JointKind,
    /// Previous body frame → joint frame.
    placement: Iso3,
    /// Joint frame → link frame.
    link: Iso3,
    /// The body's inertia, in its link frame.
    lump: Inertia,
}

struct Importer<'a> {
    robot: &'a Robot,
    origin: &'a str,
    links: HashMap<&'a str, &'a Link>,
    children: HashMap<&'a str, Vec<&'a Joint>>,
    root: &'a str,
}

impl<'a> Importer<'a> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> IoError {
        IoError::invalid(self.origin, key, message)
    }

    /// Indexes links and joints and finds the root, checking names and parent/child links.
    fn new(robot: &'a Robot, origin: &'a str) -> Result<Self, IoError> {
        let err = |key: String, msg: String| IoError::invalid(origin, key, msg);
        let mut links = HashMap::new();
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(err(link_key(&l.name), "is defined twice; expected unique link names".into()));
            }
        }
        if robot.links.is_empty() {
            return Err(err(format!("robot '{}'", robot.name), "has no links".into()));
        }
        let mut parent_of: HashMap<&str, &Joint> = HashMap::new();
        let mut children: HashMap<&str, Vec<&Joint>> = HashMap::new();
        let mut joint_names: HashMap<&str, ()> = HashMap::new();
        for j in &robot.joints {
            if joint_names.insert(j.name.as_str(), ()).is_some() {
                return Err(err(joint_key(&j.name), "is defined twice; expected unique joint names".into()));
            }
            for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(l.as_str()) {
                    return Err(err(joint_key(&j.name), format!("{role} link '{l}' is not defined")));
                }
            }
            if j.parent.link == j.child.link {
                return Err(err(joint_key(&j.name), format!("connects link '{}' to itself", j.child.link)));
            }
            if let Some(other) = parent_of.insert(j.child.link.as_str(), j) {
                return Err(err(
                    link_key(&j.child.link),
                    format!(
                        "is the child of two joints ('{}' and '{}'); expected a tree (closed loops and multiple parents are not supported)",
                        other.name, j.name
                    ),
                ));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).filter(|l| !parent_of.contains_key(l)).collect();
        let root = match roots.as_slice() {
            [] => {
                return Err(err(
                    format!("robot '{}'", robot.name),
                    "has no root link (every link is the child of a joint); expected a tree without closed loops".into(),
                ))
            }
            [r] => *r,
            [r, s, ..] => {
                return Err(err(
                    link_key(s),
                    format!("has no parent joint, like link '{r}'; expected a single root link (all links connected)"),
                ))
            }
        };
        Ok(Importer { robot, origin, links, children, root })
    }

    fn children_of(&self, link: &str) -> &[&'a Joint] {
        self.children.get(link).map_or(&[], |v| v.as_slice())
    }

    /// Whether the subtree below `joint` (including it) has a movable joint.
    fn has_moving(&self, joint: &Joint) -> bool {
        joint.joint_type != JointType::Fixed || self.children_of(&joint.child.link).iter().any(|j| self.has_moving(j))
    }

    /// The link's inertial parameters in its own frame, validated.
    fn link_inertia(&self, link: &Link) -> Result<Inertia, IoError> {
        let key = link_key(&link.name);
        let i = &link.inertial;
        let m = i.mass.value;
        let c = &i.inertia;
        let values = [m, c.ixx, c.iyy, c.izz, c.ixy, c.iyz, c.ixz];
        let names = ["mass", "ixx", "iyy", "izz", "ixy", "iyz", "ixz"];
        for (v, n) in values.iter().zip(names) {
            if !v.is_finite() {
                return Err(self.err(key, format!("inertial {n}: expected a finite number, got {}", fmt_num(*v))));
            }
        }
        if m < 0.0 {
            return Err(self.err(key, format!("inertial mass: expected a mass ≥ 0 kg, got {}", fmt_num(m))));
        }
        self.check_pose(&key, "inertial origin", &i.origin)?;
        let body =
            Inertia { mass: m, com: Vec3::zeros(), inertia: Mat3::new(c.ixx, c.ixy, c.ixz, c.ixy, c.iyy, c.iyz, c.ixz, c.iyz, c.izz) };
        body.check_tensor().map_err(|defect| self.err(key, format!("inertial inertia: expected {defect}")))?;
        let frame = xyz_rpy(*i.origin.xyz, *i.origin.rpy);
        Ok(body.transformed(&frame))
    }

    fn check_pose(&self, key: &str, what: &str, p: &urdf_rs::Pose) -> Result<(), IoError> {
        for (name, v) in [("xyz", &p.xyz), ("rpy", &p.rpy)] {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(self.err(key, format!("{what} {name}: expected finite numbers, got {}", fmt_num(*x))));
            }
        }
        Ok(())
    }

    /// Welds the link `name` and its (fixed-only) subtree, placed at `t` (body ← link), to the
    /// current body; records every link's placement.
    fn weld(
        &self,
        name: &'a str,
        t: Iso3,
        body: usize,
        lump: &mut Inertia,
        frames: &mut HashMap<&'a str, (usize, Iso3)>,
    ) -> Result<(), IoError> {
        *lump = lump.combined(&self.link_inertia(self.links[name])?.transformed(&t));
        frames.insert(name, (body, t));
        for j in self.children_of(name) {
            debug_assert_eq!(j.joint_type, JointType::Fixed);
            self.check_pose(&joint_key(&j.name), "origin", &j.origin)?;
            self.weld(&j.child.link, t * xyz_rpy(*j.origin.xyz, *j.origin.rpy), body, lump, frames)?;
        }
        Ok(())
    }

    fn moving_joint(&self, j: &'a Joint, pending: Iso3) -> Result<Moving<'a>, IoError> {
        let key = joint_key(&j.name);
        let kind = match j.joint_type {
            JointType::Revolute | JointType::Continuous => JointKind::Revolute,
            JointType::Prismatic => JointKind::Prismatic,
            ref t => {
                let t = format!("{t:?}").to_lowercase();
                return Err(self.err(key, format!("has type '{t}'; expected revolute, continuous, prismatic or fixed")));
            }
        };
        if j.mimic.is_some() {
            return Err(self.err(key, "is a mimic joint; expected independent joints (mimic is not supported)"));
        }
        self.check_pose(&key, "origin", &j.origin)?;
        let axis = Vec3::from(*j.axis.xyz);
        if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 1e-12 {
            return Err(self.err(key, format!("axis: expected a non-zero finite vector, got [{} {} {}]", axis.x, axis.y, axis.z)));
        }
        let r_align = align_z(&axis.normalize());
        let placement = pending * xyz_rpy(*j.origin.xyz, *j.origin.rpy) * iso(&r_align, &Vec3::zeros());
        let link = iso(&r_align.transpose(), &Vec3::zeros());
        Ok(Moving { joint: j, kind, placement, link, lump: Inertia::default() })
    }

    fn limits(&self, j: &Joint) -> Result<(Limits, f64), IoError> {
        let key = joint_key(&j.name);
        let l = &j.limit;
        for (n, v) in [("lower", l.lower), ("upper", l.upper), ("velocity", l.velocity), ("effort", l.effort)] {
            if v.is_nan() {
                return Err(self.err(key, format!("limit {n}: expected a number, got nan")));
            }
        }
        let mut out = Limits::default();
        if j.joint_type != JointType::Continuous && l.lower != l.upper {
            if l.lower > l.upper {
                return Err(self.err(key, format!("limit: expected lower ≤ upper, got lower {} > upper {}", l.lower, l.upper)));
            }
            (out.lower, out.upper) = (l.lower, l.upper);
        }
        for (n, v, dst) in [("velocity", l.velocity, &mut out.velocity), ("effort", l.effort, &mut out.torque)] {
            if v < 0.0 {
                return Err(self.err(key.clone(), format!("limit {n}: expected ≥ 0 (0 = none), got {v}")));
            }
            if v > 0.0 {
                *dst = v;
            }
        }
        let damping = j.dynamics.as_ref().map_or(0.0, |d| d.damping);
        if !(damping >= 0.0 && damping.is_finite()) {
            return Err(self.err(key, format!("dynamics damping: expected a finite number ≥ 0, got {}", fmt_num(damping))));
        }
        Ok((out, damping))
    }

    fn chain(&self, name: Option<String>, gravity: [f64; 3]) -> Result<(ModelBuilder, UrdfChain), IoError> {
        // Walk the main path from the root. Body 0 is the base; body k the k-th moving link.
        let mut frames: HashMap<&str, (usize, Iso3)> = HashMap::new();
        let mut moving: Vec<Moving> = Vec::new();
        let mut base_lump = Inertia::default();
        let mut link = self.root;
        let mut pending = Iso3::identity(); // current body frame ← `link` frame
        loop {
            let body = moving.len();
            let lump = match moving.last_mut() {
                Some(m) => &mut m.lump,
                None => &mut base_lump,
            };
            *lump = lump.combined(&self.link_inertia(self.links[link])?.transformed(&pending));
            frames.insert(link, (body, pending));
            let kids = self.children_of(link);
            let leading: Vec<&Joint> = kids.iter().copied().filter(|j| self.has_moving(j)).collect();
            let main = match (leading.as_slice(), kids) {
                ([a, b, ..], _) => {
                    return Err(self.err(
                        link_key(link),
                        format!(
                            "has {} child joints leading to movable joints ('{}', '{}'); expected a serial chain (side branches may contain fixed joints only)",
                            leading.len(),
                            a.name,
                            b.name
                        ),
                    ))
                }
                ([a], _) => Some(*a),
                ([], [only]) => Some(*only),
                ([], _) => None,
            };
            for j in kids.iter().filter(|j| !main.is_some_and(|m| std::ptr::eq(**j, m))) {
                self.check_pose(&joint_key(&j.name), "origin", &j.origin)?;
                let t = pending * xyz_rpy(*j.origin.xyz, *j.origin.rpy);
                let lump = match moving.last_mut() {
                    Some(m) => &mut m.lump,
                    None => &mut base_lump,
                };
                self.weld(&j.child.link, t, body, lump, &mut frames)?;
            }
            let Some(j) = main else { break };
            if j.joint_type == JointType::Fixed {
                self.check_pose(&joint_key(&j.name), "origin", &j.origin)?;
                pending *= xyz_rpy(*j.origin.xyz, *j.origin.rpy);
            } else {
                moving.push(self.moving_joint(j, pending)?);
                pending = Iso3::identity();
            }
            link = &j.child.link;
        }
        if let Some(l) = self.robot.links.iter().find(|l| !frames.contains_key(l.name.as_str())) {
            return Err(self.err(
                link_key(&l.name),
                format!("is not connected to the root link '{}' (a closed loop of joints?); expected a single connected tree", self.root),
            ));
        }
        if moving.is_empty() {
            return Err(self.err(
                format!("robot '{}'", self.robot.name),
                "has no movable joint; expected at least one revolute, continuous or prismatic joint",
            ));
        }
        let end = link;

        let robot = if self.robot.name.is_empty() { self.origin.to_string() } else { self.robot.name.clone() };
        let mut b = ModelBuilder::new(name.unwrap_or_else(|| robot.clone())).gravity(gravity).tool(pending);
        for m in &moving {
            let (limits, damping) = self.limits(m.joint)?;
            // The builder wants the link's inertial in its link frame, which is the body frame;
            // the rounding asymmetry of `R I Rᵀ` and parallel-axis sums is removed.
            let inertial = m.lump.symmetrized();
            b = b.joint(JointSpec {
                name: m.joint.name.clone(),
                kind: m.kind,
                placement: Placement::Transform { joint: m.placement, link: m.link },
                inertial,
                drive: Drive::default(),
                viscous: damping,
                limits,
            });
        }
        b = b.control_point(end, FrameId::Flange, Iso3::identity());
        let mut links: Vec<String> = self.robot.links.iter().map(|l| l.name.clone()).collect();
        links.sort_unstable();
        let chain = UrdfChain {
            origin: self.origin.to_string(),
            robot,
            joints: moving.iter().map(|m| (m.joint.name.clone(), m.joint.child.link.clone())).collect(),
            frames: frames.into_iter().map(|(l, f)| (l.to_string(), f)).collect(),
            end: end.to_string(),
            links,
        };
        Ok((b, chain))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn align_z_maps_z_onto_axis() {
        for a in
            [Vec3::z(), -Vec3::z(), Vec3::x(), Vec3::y(), Vec3::new(0.3, -0.2, 0.9), Vec3::new(1e-9, 0.0, -1.0), Vec3::new(0.2, 0.5, -0.4)]
        {
            let a = a.normalize();
            let r = align_z(&a);
            assert!((r * Vec3::z() - a).norm() < 1e-15, "{a}");
            assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-15);
            assert!((r.determinant() - 1.0).abs() < 1e-15);
        }
        assert_eq!(align_z(&Vec3::z()), Mat3::identity());
    }

    #[test]
    fn builder_errors_name_the_urdf_joint() {
        let chain = UrdfChain {
            origin: "arm.urdf".into(),
            robot: "arm".into(),
            joints: vec![("shoulder".into(), "upper".into()), ("elbow".into(), "fore".into())],
            frames: HashMap::new(),
            end: "fore".into(),
            links: vec!["base".into(), "fore".into(), "upper".into()],
        };
        let invalid = |field| ModelError::Invalid { field, reason: "a mass ≥ 0 kg, got -1".into() };
        let e = chain.map_model_error(invalid(Field::Joint { index: 1, field: sroc::model::JointField::Mass }));
        assert!(matches!(&e, IoError::Invalid { key, .. } if key == "joint 'elbow'"), "{e:?}");
        assert_eq!(
            e.to_string(),
            "arm.urdf: joint 'elbow': mass (of link 'fore' and what is welded to it): expected a mass ≥ 0 kg, got -1"
        );
        let e = chain.map_model_error(invalid(Field::ToolTransform));
        assert_eq!(e.to_string(), "arm.urdf: tool transform: expected a mass ≥ 0 kg, got -1");
        let e = chain.map_model_error(ModelError::Length { what: "q".into(), expected: 2, got: 1 });
        assert_eq!(e.to_string(), "arm.urdf: robot 'arm': q has 1 entries, expected 2 (one per joint)");
    }
}

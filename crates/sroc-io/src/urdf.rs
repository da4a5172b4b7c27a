//! URDF import: the chain of a URDF tree from a base link to a tip link.
//!
//! [`load_urdf`] reads a file, [`parse_urdf`] parses text (with [`urdf_rs`]); both return a
//! validated [`sroc::Model`] whose joints use [`Placement::Transform`]. `robots/planar2.urdf`
//! is a small example, `robots/ur5_robot.urdf`, `robots/panda.urdf` and `robots/kinova.urdf`
//! are real arms (wrapped by `robots/ur5.toml`, `panda.toml`, `jaco2.toml`).
//!
//! # What is read
//!
//! * **Structure.** The URDF must be a tree: one root link (the one that is no joint's child),
//!   every link reached from it, no link the child of two joints. The robot is the **chain**
//!   of joints from the *base link* to the *tip link* ([`ChainSelection`]):
//!   * the base link (default: the root) is the base (world) frame of the model; links above
//!     it are ignored (they do not move with the chain);
//!   * the tip link, if given, ends the chain: the joints on the path from the base down to it
//!     are the robot. Everything else hanging off the chain (fingers past a hand, a sensor
//!     mount, another branch) is carried as a rigid payload: its joints, of any type and
//!     including `<mimic>` joints, are **locked** at `q = 0` (a mimic joint at its `offset`)
//!     and its links' inertia is lumped into the chain link it hangs from. Fingers past a
//!     Panda hand are therefore a 2 × 15 g payload of the hand, closed.
//!   * without a tip, the chain follows the one child joint that leads to movable joints, and
//!     at its end single `fixed` child joints; side branches made of `fixed` joints only are
//!     welded to their link (sensor and mounting frames). A link with two child joints leading
//!     to movable joints is then an error that lists the candidate tips (the branching link
//!     and the ends of its branches); say where the arm ends with a tip.
//!
//!   Closed loops, undefined links, links not connected to the root, a tip not below the base
//!   and duplicate link or joint names are errors naming the link or joint.
//! * **Joints** on the chain: `revolute` and `continuous` become revolute joints, `prismatic`
//!   prismatic ones; `fixed` joints are merged away: their transform is folded into the next
//!   joint's placement (or, past the last movable joint, into the tool transform) and their
//!   child link's inertia is lumped into the moving link they are attached to. `floating`,
//!   `planar` and `spherical` joints, and `<mimic>` joints, on the chain are errors naming the
//!   joint.
//! * **Frames.** A joint's `<origin>` places the joint (= child link) frame in the parent link
//!   frame (`rpy`: `R = Rz(yaw) Ry(pitch) Rx(roll)`); its `<axis>` (default `1 0 0`, normalised)
//!   may be any direction. sroc's joint frame has its z axis along the joint axis, so the
//!   placement is `joint = origin · R_align` with `R_align z = axis` and `link = R_alignᵀ`; link
//!   frame `k` of the model ([`FrameId::Link`]`(k)`) is therefore exactly the URDF frame of the
//!   child link of the `k`-th movable joint. The **flange** ([`FrameId::Flange`]) is the tip
//!   link (without a tip: the end of the chain), and the tool transform the fixed transform
//!   from the last moving link to it.
//! * **Inertia.** `<inertial>`: mass, centre of mass `<origin xyz>` and the inertia tensor about
//!   the centre of mass in the axes of `<origin rpy>`, rotated into the link frame. Lumping uses
//!   the parallel-axis theorem. Links welded to the base do not move and are ignored (but
//!   still validated). A missing `<inertial>` means a massless link; a chain in which some
//!   joint moves no mass or inertia at all (every link past it massless: the mass matrix is
//!   singular) is refused, naming the massless links.
//! * **Limits.** `<limit lower upper velocity effort>` → [`Limits`] (the model's
//!   `Joint::limits`). A `continuous` joint has no position limits; `lower = upper` (which
//!   includes an absent `<limit>` or absent `lower`/`upper`, read as 0) means no position
//!   limits either; `velocity` or `effort` of 0 or absent means none (infinite).
//! * **Friction.** `<dynamics damping>` → viscous friction `B` (N·m·s/rad); Coulomb
//!   `friction` is ignored.
//! * **xacro** is not expanded: a file with `<xacro:…>` elements is refused with the command
//!   that expands it (`xacro arm.urdf.xacro > arm.urdf`).
//! * **Not in URDF**, hence taken from [`UrdfOptions`]: gravity (default `[0, 0, −9.81]`, in
//!   the base link's frame) and the control point: the frame of a named link (any link of the
//!   chain or rigidly attached to it), by default the flange (the tip link), named after its
//!   link. All six task axes are controlled; no poses are defined. A TOML robot file with a
//!   `urdf` key wraps a URDF and adds all of these, plus `base_link` / `tip_link` and a
//!   singularity catalog (see [`crate::robot_file`], section *Wrapping a URDF*).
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
//! assert!(m.joints()[0].limits.upper.is_infinite()); // continuous: no position limits
//! ```
//!
//! A tree is cut with a tip link (here a hand with a finger):
//!
//! ```
//! use sroc_io::{parse_urdf, ChainSelection, UrdfOptions};
//! let link = |n: &str| format!(r#"<link name="{n}"><inertial><mass value="1"/>
//!     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"#);
//! let joint = |n: &str, t: &str, p: &str, c: &str| format!(
//!     r#"<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><origin xyz="0 0 0.1"/></joint>"#);
//! let urdf = format!("<robot name=\"arm\">{}{}{}{}{}{}{}{}</robot>",
//!     link("base"), link("upper"), link("hand"), link("finger_a"), link("finger_b"),
//!     joint("shoulder", "revolute", "base", "upper"), joint("wrist", "revolute", "upper", "hand"),
//!     joint("fa", "prismatic", "hand", "finger_a") + &joint("fb", "prismatic", "hand", "finger_b"));
//! let e = parse_urdf(&urdf, "arm.urdf", &UrdfOptions::default()).unwrap_err().to_string();
//! assert!(e.contains("candidate tips: hand, finger_a, finger_b"), "{e}");
//! let opts = UrdfOptions { chain: ChainSelection::tip("hand"), ..UrdfOptions::default() };
//! let m = parse_urdf(&urdf, "arm.urdf", &opts).unwrap();
//! assert_eq!((m.dof(), m.control_point().name.as_str()), (2, "hand"));
//! ```

use crate::error::{line_column, IoError};
use crate::pose::{fmt_num, xyz_rpy};
use sroc::dynamics::crba;
use sroc::model::{Drive, Field, FrameId, JointKind, JointSpec, Limits, ModelBuilder, Placement};
use sroc::spatial::{iso, Inertia, Iso3, JVec, Mat3, Vec3};
use sroc::{Model, ModelError};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use urdf_rs::{Joint, JointType, Link, Robot};

/// Which part of a URDF tree is the robot: the chain of joints from `base` down to `tip`
/// (see the [module documentation](self)). Both default to `None`.
///
/// ```
/// let s = sroc_io::ChainSelection::tip("tool0");
/// assert_eq!((s.base.as_deref(), s.tip.as_deref()), (None, Some("tool0")));
/// assert!(sroc_io::ChainSelection::default().is_default());
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChainSelection {
    /// The link that is the model's base frame; `None`: the URDF's root link.
    pub base: Option<String>,
    /// The link where the chain ends (the flange, and the default control point); `None`: the
    /// end of the serial chain (an error if the tree branches into movable joints).
    pub tip: Option<String>,
}

impl ChainSelection {
    /// The chain from the root link to `tip`.
    pub fn tip(tip: impl Into<String>) -> Self {
        ChainSelection { base: None, tip: Some(tip.into()) }
    }

    /// Whether neither end is given.
    pub fn is_default(&self) -> bool {
        self.base.is_none() && self.tip.is_none()
    }

    /// This selection with each end that `over` gives replaced by `over`'s.
    pub fn overridden_by(&self, over: &ChainSelection) -> ChainSelection {
        ChainSelection { base: over.base.clone().or_else(|| self.base.clone()), tip: over.tip.clone().or_else(|| self.tip.clone()) }
    }
}

/// What a URDF does not say: gravity, which link is controlled and where the chain runs.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// Gravity acceleration in the base link's frame (m/s²). Default `[0, 0, −9.81]`.
    pub gravity: [f64; 3],
    /// Name of the link whose frame is the control point; `None` (default): the flange (the
    /// tip link, or the end of the chain).
    pub control_link: Option<String>,
    /// Base and tip link of the chain (default: the root, and the end of the serial chain).
    pub chain: ChainSelection,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions { gravity: [0.0, 0.0, -9.81], control_link: None, chain: ChainSelection::default() }
    }
}

/// Reads a URDF file (see the [module documentation](self)).
///
/// Errors name `path` and the offending link or joint.
///
/// ```
/// use sroc_io::{load_urdf, UrdfOptions};
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar2.urdf");
/// let arm = load_urdf(&path, &UrdfOptions { gravity: [0.0, -9.81, 0.0], ..UrdfOptions::default() }).unwrap();
/// assert_eq!(arm.dof(), 2);
/// assert_eq!(arm.control_point().name, "tip");
/// ```
pub fn load_urdf(path: &Path, options: &UrdfOptions) -> Result<Model, IoError> {
    let origin = path.display().to_string();
    if is_xacro_path(path) {
        return Err(xacro_error(&origin, None));
    }
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read { path: origin.clone(), source })?;
    parse_urdf(&text, &origin, options)
}

/// Parses URDF text (see the [module documentation](self)).
///
/// `origin` (usually the file name) starts every error message; errors in `options.chain`
/// name the key `base link` or `tip link`, in `options.control_link` the key `control link`.
pub fn parse_urdf(text: &str, origin: &str, options: &UrdfOptions) -> Result<Model, IoError> {
    let keys = SelectionKeys { base: (origin, "base link"), tip: (origin, "tip link") };
    let (b, chain) = import(text, origin, None, options.gravity, &options.chain, &keys)?;
    let b = match &options.control_link {
        None => b,
        Some(cl) => match chain.link_frame(cl) {
            None => {
                return Err(chain
                    .err("control link", format!("expected the name of a link of the chain, got '{cl}' (links: {})", chain.link_names())))
            }
            Some((frame, t)) => b.control_point(cl.clone(), frame, t),
        },
    };
    chain.build(b)
}

/// Whether `path` names a xacro file (`*.xacro`, e.g. `arm.urdf.xacro`).
pub(crate) fn is_xacro_path(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("xacro"))
}

/// The error for a xacro file: not supported, and how to expand it.
pub(crate) fn xacro_error(origin: &str, element: Option<(&str, usize)>) -> IoError {
    // A URDF wrapped by a robot file is shown as `path (urdf of file.toml)`.
    let stem = Path::new(origin.split(" (urdf of ").next().unwrap_or(origin));
    let name = stem.file_name().and_then(|f| f.to_str()).unwrap_or("arm.urdf.xacro");
    // `arm.urdf.xacro` → `arm.urdf`, `arm.xacro` → `arm.urdf`; a file already named `.urdf`
    // must not be overwritten by its own expansion: `arm.urdf` → `arm.expanded.urdf`.
    let urdf = match name.len().checked_sub(6).filter(|&i| name.is_char_boundary(i) && name[i..].eq_ignore_ascii_case(".xacro")) {
        Some(i) if name[..i].ends_with(".urdf") => name[..i].to_string(),
        Some(i) => format!("{}.urdf", &name[..i]),
        None => format!("{}.expanded.urdf", name.strip_suffix(".urdf").unwrap_or(name)),
    };
    let key = match element {
        Some((e, line)) => format!("element <{e}> (line {line})"),
        None => "file name".to_string(),
    };
    IoError::invalid(
        origin,
        key,
        format!(
            "xacro is not supported; expected a plain URDF: expand it first with `xacro {name} > {urdf}` \
             (xacro comes with ROS, or `pip install xacro`) and load the .urdf"
        ),
    )
}

/// The first `<xacro:…>` element of `text` and its line.
fn xacro_element(text: &str) -> Option<(&str, usize)> {
    let at = text.find("<xacro:")?;
    let rest = &text[at + 1..];
    let end = rest.find(|c: char| c.is_whitespace() || c == '>' || c == '/').unwrap_or(rest.len());
    Some((&rest[..end], line_column(text, at).0))
}

/// Where errors about the chain's ends go: `(origin, key)` of the base and of the tip.
pub(crate) struct SelectionKeys<'a> {
    /// For an unknown or misplaced base link.
    pub(crate) base: (&'a str, &'a str),
    /// For an unknown or misplaced tip link.
    pub(crate) tip: (&'a str, &'a str),
}

/// Imports the URDF text as a [`ModelBuilder`] with the chain's joints (from `sel.base` to
/// `sel.tip`), the tool transform to the tip, `gravity` and the control point at the tip
/// (named after it), and the [`UrdfChain`] that resolves link names and maps the builder's
/// errors back to URDF elements. `name` overrides the URDF robot name; errors in `sel` are
/// reported at `keys`.
///
/// The caller may change the builder (gravity, control point, task axes, poses, singularities)
/// before [`UrdfChain::build`].
pub(crate) fn import(
    text: &str,
    origin: &str,
    name: Option<String>,
    gravity: [f64; 3],
    sel: &ChainSelection,
    keys: &SelectionKeys,
) -> Result<(ModelBuilder, UrdfChain), IoError> {
    if let Some(element) = xacro_element(text) {
        return Err(xacro_error(origin, Some(element)));
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let hint = if text.contains("${") || text.contains("$(") {
            " (the file contains xacro substitutions `${…}` / `$(…)`: expand it with xacro first)"
        } else {
            ""
        };
        IoError::Syntax { origin: origin.to_string(), message: format!("invalid URDF: {e}{hint}"), line: None, column: None }
    })?;
    Importer::new(&robot, origin)?.chain(name, gravity, sel, keys)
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
    /// Per link of the model: the body it is welded to (0 = base, k = k-th moving link) and its
    /// pose there.
    frames: HashMap<String, (usize, Iso3)>,
    /// The tip: the end of the chain (the flange).
    end: String,
    /// The links of the model, sorted.
    links: Vec<String>,
    /// Links of moving bodies without mass and inertia: `(body, name)`, base to tip.
    massless: Vec<(usize, String)>,
}

impl UrdfChain {
    /// Number of movable joints.
    pub(crate) fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The model frame the URDF link `link` is rigidly attached to and the link frame's pose in
    /// it: the tip is the flange; other links are placed in the base or link frame of the body
    /// they are welded to. `None` for a link that is not part of the model.
    pub(crate) fn link_frame(&self, link: &str) -> Option<(FrameId, Iso3)> {
        if link == self.end {
            return Some((FrameId::Flange, Iso3::identity()));
        }
        self.frames.get(link).map(|(k, t)| (if *k == 0 { FrameId::Base } else { FrameId::Link(*k) }, *t))
    }

    /// The tip link (the flange).
    pub(crate) fn tip(&self) -> &str {
        &self.end
    }

    /// The model's link names, sorted and comma-separated (for error messages).
    pub(crate) fn link_names(&self) -> String {
        self.links.join(", ")
    }

    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> IoError {
        IoError::invalid(&self.origin, key, message)
    }

    /// Builds the model, naming the URDF joint in the builder's errors, and checks that every
    /// joint moves some inertia ([`UrdfChain::check_inertia`]).
    pub(crate) fn build(&self, b: ModelBuilder) -> Result<Model, IoError> {
        let m = b.build().map_err(|e| self.map_model_error(e))?;
        self.check_inertia(&m)?;
        Ok(m)
    }

    /// Refuses a chain whose mass matrix is singular because a joint moves no inertia: the
    /// diagonal of `A(0)` must be positive. The error names the massless links past that joint
    /// (a URDF without `<inertial>` elements has a zero mass matrix).
    pub(crate) fn check_inertia(&self, m: &Model) -> Result<(), IoError> {
        let a = crba(m, &JVec::zeros());
        let Some(i) = (0..m.dof()).find(|&i| !(a[(i, i)] > 0.0)) else { return Ok(()) };
        let joint = &self.joints[i].0;
        let names: Vec<String> = self.massless.iter().filter(|(b, _)| *b > i).map(|(_, l)| format!("'{l}'")).collect();
        let what = if i == 0 { "the mass matrix is zero" } else { "the mass matrix is singular" };
        let expected = format!(
            "{what}: joint '{joint}' (joint {}) moves no mass or inertia; expected an <inertial> with mass > 0 on a link past it",
            i + 1
        );
        Err(match names.as_slice() {
            [] => self.err(joint_key(joint), format!("{expected} (its links have mass, but none off its axis at q = 0)")),
            [one] => self.err(format!("link {one}"), format!("has no <inertial> (or zero mass and inertia): {expected}")),
            many => self.err(format!("links {}", many.join(", ")), format!("have no <inertial> (or zero mass and inertia): {expected}")),
        })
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
}

/// The URDF indexed as a tree. Every map is built once, so importing is linear in the number
/// of links and joints.
struct Importer<'a> {
    robot: &'a Robot,
    origin: &'a str,
    links: HashMap<&'a str, &'a Link>,
    children: HashMap<&'a str, Vec<&'a Joint>>,
    parent_of: HashMap<&'a str, &'a Joint>,
    root: &'a str,
    /// Links with a movable joint somewhere below them.
    moving_below: HashSet<&'a str>,
}

/// Most names listed in one message.
const MAX_LISTED: usize = 16;

/// `names` comma-separated, at most [`MAX_LISTED`] of them.
fn listed<S: AsRef<str>>(names: &[S]) -> String {
    let mut s = names.iter().take(MAX_LISTED).map(AsRef::as_ref).collect::<Vec<_>>().join(", ");
    if names.len() > MAX_LISTED {
        s.push_str(&format!(", … ({} more)", names.len() - MAX_LISTED));
    }
    s
}

impl<'a> Importer<'a> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> IoError {
        IoError::invalid(self.origin, key, message)
    }

    /// Indexes links and joints, finds the root and checks that the links form one tree
    /// (unique names, defined parent and child links, one parent per link, all connected).
    fn new(robot: &'a Robot, origin: &'a str) -> Result<Self, IoError> {
        let err = |key: String, msg: String| IoError::invalid(origin, key, msg);
        let mut links = HashMap::with_capacity(robot.links.len());
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(err(link_key(&l.name), "is defined twice; expected unique link names".into()));
            }
        }
        if robot.links.is_empty() {
            return Err(err(format!("robot '{}'", robot.name), "has no links".into()));
        }
        let mut parent_of: HashMap<&str, &Joint> = HashMap::with_capacity(robot.joints.len());
        let mut children: HashMap<&str, Vec<&Joint>> = HashMap::new();
        let mut joint_names: HashSet<&str> = HashSet::with_capacity(robot.joints.len());
        for j in &robot.joints {
            if !joint_names.insert(j.name.as_str()) {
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
        // Pre-order from the root (iterative: a long chain of fixed joints must not overflow
        // the stack); then, in reverse, which links have a movable joint below them.
        let mut order: Vec<&str> = Vec::with_capacity(robot.links.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            order.push(l);
            if let Some(kids) = children.get(l) {
                stack.extend(kids.iter().rev().map(|j| j.child.link.as_str()));
            }
        }
        if order.len() < robot.links.len() {
            let reached: HashSet<&str> = order.iter().copied().collect();
            let l = robot.links.iter().find(|l| !reached.contains(l.name.as_str())).expect("a link was not reached");
            return Err(err(
                link_key(&l.name),
                format!("is not connected to the root link '{root}' (a closed loop of joints?); expected a single connected tree"),
            ));
        }
        let mut moving_below = HashSet::new();
        for l in order.iter().rev() {
            let kids = children.get(l).map_or(&[][..], |v| v.as_slice());
            if kids.iter().any(|j| j.joint_type != JointType::Fixed || moving_below.contains(j.child.link.as_str())) {
                moving_below.insert(*l);
            }
        }
        Ok(Importer { robot, origin, links, children, parent_of, root, moving_below })
    }

    fn children_of(&self, link: &str) -> &[&'a Joint] {
        self.children.get(link).map_or(&[], |v| v.as_slice())
    }

    /// Whether `joint` is movable or has a movable joint below it.
    fn leads_to_moving(&self, joint: &Joint) -> bool {
        joint.joint_type != JointType::Fixed || self.moving_below.contains(joint.child.link.as_str())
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

    /// The joint's axis, unit length.
    fn axis(&self, j: &Joint) -> Result<Vec3, IoError> {
        let axis = Vec3::from(*j.axis.xyz);
        if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 1e-12 {
            return Err(
                self.err(joint_key(&j.name), format!("axis: expected a non-zero finite vector, got [{} {} {}]", axis.x, axis.y, axis.z))
            );
        }
        Ok(axis.normalize())
    }

    /// Parent link frame → child link frame of a joint off the chain, locked: at `q = 0`, or a
    /// `<mimic>` joint at its `offset` (the joint it mimics is locked at 0 too, unless it is on
    /// the chain, which is an error: the payload would move with the chain's joints).
    fn locked(&self, j: &Joint, chain: &HashSet<&str>) -> Result<Iso3, IoError> {
        let key = joint_key(&j.name);
        self.check_pose(&key, "origin", &j.origin)?;
        let origin = xyz_rpy(*j.origin.xyz, *j.origin.rpy);
        let Some(m) = &j.mimic else { return Ok(origin) };
        if chain.contains(m.joint.as_str()) {
            return Err(self.err(
                key,
                format!(
                    "mimics joint '{}' of the chain, so it moves with the chain; expected the joints off the chain (past the tip) to be independent of it",
                    m.joint
                ),
            ));
        }
        let offset = m.offset.unwrap_or(0.0);
        if !offset.is_finite() {
            return Err(self.err(key, format!("mimic offset: expected a finite number, got {}", fmt_num(offset))));
        }
        let motion = match j.joint_type {
            JointType::Revolute | JointType::Continuous if offset != 0.0 => {
                iso(nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(self.axis(j)?), offset).matrix(), &Vec3::zeros())
            }
            JointType::Prismatic if offset != 0.0 => iso(&Mat3::identity(), &(self.axis(j)? * offset)),
            _ => Iso3::identity(),
        };
        Ok(origin * motion)
    }

    /// Welds the subtree of link `top` (its links and, locked, its joints), placed at `t`
    /// (body ← `top`), to `body`; records every link's placement and massless links.
    #[allow(clippy::too_many_arguments)]
    fn weld(
        &self,
        top: &'a str,
        t: Iso3,
        body: usize,
        chain: &HashSet<&str>,
        lump: &mut Inertia,
        frames: &mut HashMap<&'a str, (usize, Iso3)>,
        massless: &mut Vec<(usize, String)>,
    ) -> Result<(), IoError> {
        let mut stack = vec![(top, t)];
        while let Some((name, t)) = stack.pop() {
            self.attach(name, t, body, lump, frames, massless)?;
            for j in self.children_of(name).iter().rev() {
                stack.push((&j.child.link, t * self.locked(j, chain)?));
            }
        }
        Ok(())
    }

    /// Adds link `name`, placed at `t` (body ← link), to `body`.
    fn attach(
        &self,
        name: &'a str,
        t: Iso3,
        body: usize,
        lump: &mut Inertia,
        frames: &mut HashMap<&'a str, (usize, Iso3)>,
        massless: &mut Vec<(usize, String)>,
    ) -> Result<(), IoError> {
        let inertia = self.link_inertia(self.links[name])?;
        if body > 0 && inertia.mass == 0.0 && inertia.inertia == Mat3::zeros() {
            massless.push((body, name.to_string()));
        }
        *lump = lump.combined(&inertia.transformed(&t));
        frames.insert(name, (body, t));
        Ok(())
    }

    fn moving_joint(&self, j: &'a Joint, pending: Iso3) -> Result<Moving<'a>, IoError> {
        let key = joint_key(&j.name);
        let kind = match j.joint_type {
            JointType::Revolute | JointType::Continuous => JointKind::Revolute,
            JointType::Prismatic => JointKind::Prismatic,
            ref t => {
                let t = format!("{t:?}").to_lowercase();
                return Err(self.err(
                    key,
                    format!("has type '{t}'; expected revolute, continuous, prismatic or fixed on the chain (end the chain before it with a tip link)"),
                ));
            }
        };
        if let Some(m) = &j.mimic {
            return Err(self.err(
                key,
                format!(
                    "is a mimic joint (of '{}') on the chain; expected independent joints (mimic joints are locked only past the tip: end the chain before it with a tip link)",
                    m.joint
                ),
            ));
        }
        self.check_pose(&key, "origin", &j.origin)?;
        let r_align = align_z(&self.axis(j)?);
        let placement = pending * xyz_rpy(*j.origin.xyz, *j.origin.rpy) * iso(&r_align, &Vec3::zeros());
        let link = iso(&r_align.transpose(), &Vec3::zeros());
        Ok(Moving { joint: j, kind, placement, link })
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

    /// All link names of the URDF, sorted.
    fn all_links(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.robot.links.iter().map(|l| l.name.as_str()).collect();
        v.sort_unstable();
        v
    }

    /// A link named by the selection, checked to exist.
    fn named_link(&self, name: &str, (origin, key): (&str, &str)) -> Result<&'a str, IoError> {
        match self.links.get_key_value(name) {
            Some((l, _)) => Ok(*l),
            None => Err(IoError::invalid(
                origin,
                key,
                format!("expected the name of a link of {}, got '{name}' (links: {})", self.origin, listed(&self.all_links())),
            )),
        }
    }

    /// The links where the arm could end when the serial chain branches at `link`: the link
    /// itself and the ends (leaves) of its subtree, in file order.
    fn candidate_tips(&self, link: &'a str) -> Vec<&'a str> {
        let mut out = vec![link];
        let mut stack: Vec<&str> = self.children_of(link).iter().rev().map(|j| j.child.link.as_str()).collect();
        while let Some(l) = stack.pop() {
            let kids = self.children_of(l);
            if kids.is_empty() {
                out.push(l);
            }
            stack.extend(kids.iter().rev().map(|j| j.child.link.as_str()));
        }
        out
    }

    /// The joints of the chain, base to tip, and the tip link.
    fn path(&self, base: &'a str, sel: &ChainSelection, keys: &SelectionKeys) -> Result<(Vec<&'a Joint>, &'a str), IoError> {
        let mut path = Vec::new();
        if let Some(tip) = &sel.tip {
            let tip = self.named_link(tip, keys.tip)?;
            let (origin, key) = keys.tip;
            let mut l = tip;
            while l != base {
                match self.parent_of.get(l) {
                    Some(j) => {
                        path.push(*j);
                        l = &j.parent.link;
                    }
                    None => {
                        return Err(IoError::invalid(
                            origin,
                            key,
                            format!(
                                "expected a link below the base link '{base}' (the chain runs from the base down to the tip), got '{tip}'"
                            ),
                        ))
                    }
                }
            }
            if path.is_empty() {
                return Err(IoError::invalid(origin, key, format!("expected a link below the base link '{base}', got '{tip}' itself")));
            }
            path.reverse();
            return Ok((path, tip));
        }
        let mut link = base;
        loop {
            let kids = self.children_of(link);
            let leading: Vec<&Joint> = kids.iter().copied().filter(|j| self.leads_to_moving(j)).collect();
            let next = match (leading.as_slice(), kids) {
                ([a, b, ..], _) => {
                    return Err(self.err(
                        link_key(link),
                        format!(
                            "has {} child joints leading to movable joints ('{}', '{}'); expected a serial chain: say where the arm ends with a tip link (--tip LINK, or tip_link in a robot file); candidate tips: {}",
                            leading.len(),
                            a.name,
                            b.name,
                            listed(&self.candidate_tips(link))
                        ),
                    ))
                }
                ([a], _) => *a,
                ([], [only]) => *only,
                ([], _) => return Ok((path, link)),
            };
            path.push(next);
            link = &next.child.link;
        }
    }

    fn chain(
        &self,
        name: Option<String>,
        gravity: [f64; 3],
        sel: &ChainSelection,
        keys: &SelectionKeys,
    ) -> Result<(ModelBuilder, UrdfChain), IoError> {
        let base = match &sel.base {
            Some(b) => self.named_link(b, keys.base)?,
            None => self.root,
        };
        let (path, end) = self.path(base, sel, keys)?;
        let on_chain: HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();
        // Walk the chain from the base. Body 0 is the base; body k the k-th moving link. Every
        // subtree hanging off a chain link is welded (locked) to that link's body.
        let mut frames: HashMap<&str, (usize, Iso3)> = HashMap::new();
        let mut massless = Vec::new();
        let mut moving: Vec<Moving> = Vec::new();
        let mut lumps = vec![Inertia::default()];
        let mut link = base;
        let mut pending = Iso3::identity(); // current body frame ← `link` frame
        for step in 0..=path.len() {
            let body = moving.len();
            self.attach(link, pending, body, &mut lumps[body], &mut frames, &mut massless)?;
            let next = path.get(step).copied();
            for j in self.children_of(link).iter().filter(|j| !next.is_some_and(|n| std::ptr::eq(**j, n))) {
                let t = pending * self.locked(j, &on_chain)?;
                self.weld(&j.child.link, t, body, &on_chain, &mut lumps[body], &mut frames, &mut massless)?;
            }
            let Some(j) = next else { break };
            if j.joint_type == JointType::Fixed {
                self.check_pose(&joint_key(&j.name), "origin", &j.origin)?;
                pending *= xyz_rpy(*j.origin.xyz, *j.origin.rpy);
            } else {
                moving.push(self.moving_joint(j, pending)?);
                lumps.push(Inertia::default());
                pending = Iso3::identity();
            }
            link = &j.child.link;
        }
        if moving.is_empty() {
            let span = if sel.is_default() { String::new() } else { format!(" between link '{base}' and link '{end}'") };
            return Err(self.err(
                format!("robot '{}'", self.robot.name),
                format!("has no movable joint{span}; expected at least one revolute, continuous or prismatic joint"),
            ));
        }

        let robot = if self.robot.name.is_empty() { self.origin.to_string() } else { self.robot.name.clone() };
        let mut b = ModelBuilder::new(name.unwrap_or_else(|| robot.clone())).gravity(gravity).tool(pending);
        for (k, m) in moving.iter().enumerate() {
            let (limits, damping) = self.limits(m.joint)?;
            // The builder wants the link's inertial in its link frame, which is the body frame;
            // the rounding asymmetry of `R I Rᵀ` and parallel-axis sums is removed.
            let inertial = lumps[k + 1].symmetrized();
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
        let mut links: Vec<String> = frames.keys().map(|l| l.to_string()).collect();
        links.sort_unstable();
        let chain = UrdfChain {
            origin: self.origin.to_string(),
            robot,
            joints: moving.iter().map(|m| (m.joint.name.clone(), m.joint.child.link.clone())).collect(),
            frames: frames.into_iter().map(|(l, f)| (l.to_string(), f)).collect(),
            end: end.to_string(),
            links,
            massless,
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
            massless: Vec::new(),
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

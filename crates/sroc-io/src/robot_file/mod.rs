//! Robot files: a serial chain described by Denavit–Hartenberg parameters in TOML, or a URDF
//! wrapped by a TOML file that adds what URDF cannot say ([below](#wrapping-a-urdf)).
//!
//! [`load_robot`] reads a file, [`parse_robot_toml`] parses text; both return a validated
//! [`sroc::Model`] built with [`sroc::model::ModelBuilder`]. The shipped examples are
//! `robots/puma560.toml` (the AKB PUMA 560, identical to the built-in `puma560`),
//! `robots/planar3.toml` (a planar three-link arm), `robots/planar2-urdf.toml` (the built-in
//! `planar2`, wrapping `robots/planar2.urdf`) and the real arms `robots/ur5.toml`,
//! `robots/panda.toml`, `robots/jaco2.toml` (wrapping public URDFs; also built into the crate
//! and loadable by name, [`shipped`]), and `robots/puma560-flange.toml` (the AKB PUMA with the
//! control point at the tool flange, built in by name too); `robots/README.md` repeats this
//! reference.
//!
//! # Format
//!
//! SI units (m, kg, kg·m², N·m, s) and radians throughout. Integers are accepted wherever a
//! number is expected (`xyz = [0, 0, 0]`). Every table rejects unknown keys, so a misspelt key
//! is an error that names it, never silently ignored.
//!
//! ```toml
//! name = "my-arm"                 # required
//! convention = "modified"         # required: "modified" (Craig, proximal) or "standard" (distal)
//! gravity = [0.0, 0.0, -9.81]     # optional, m/s² in the base frame; this is the default
//! base = { xyz = [0, 0, 0], rpy = [0, 0, 0] }    # optional: world ← DH frame 0
//! tool = { xyz = [0, 0, 0.1], rpy = [0, 0, 0] }  # optional: link frame n → flange
//! task_axes = ["vx", "vy", "vz", "wx", "wy", "wz"]  # optional, default all six
//!
//! [control_point]                 # optional; default: the flange, named "flange"
//! name = "wrist_centre"           # optional (default "flange", "base" or "link<k>")
//! frame = 6                       # 1-based link frame, 0 = base, or "flange" (default)
//! xyz = [0, 0, 0]                 # optional offset in that frame
//! rpy = [0, 0, 0]                 # optional
//!
//! [[joints]]                      # one table per joint, base to tip (at least one)
//! name = "joint1"                 # optional, default "joint<i>" (1-based)
//! type = "revolute"               # required: "revolute" or "prismatic"
//! a = 0.0                         # required, m: a_{i-1} (modified) or a_i (standard)
//! alpha = 0.0                     # required, rad: α_{i-1} (modified) or α_i (standard)
//! d = 0.0                         # required, m: link offset (added to q for a prismatic joint)
//! theta = 0.0                     # optional, rad, default 0: joint-angle offset (revolute),
//!                                 #   constant angle (prismatic)
//! mass = 0.0                      # required, kg, ≥ 0
//! com = [0, 0, 0]                 # required, m: centre of mass in the link frame
//! inertia = [0, 0, 0.35, 0, 0, 0] # required, kg·m²: [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] about the
//!                                 #   centre of mass, link-frame axes; positive semi-definite
//! rotor_inertia = 291e-6          # optional, kg·m² (motor side), default 0, ≥ 0
//! gear_ratio = -62.6111           # optional, default 0; armature G² J_m is added to A(q)
//! viscous = 0.0                   # optional, N·m·s/rad (link side), default 0, ≥ 0
//! limits = { lower = -2.8, upper = 2.8, velocity = 2.0, torque = 97.6 }
//!                                 # optional, each key optional (default: none = infinite);
//!                                 #   lower ≤ upper, velocity > 0, torque > 0; inf allowed
//!
//! [[poses]]                       # optional named configurations
//! name = "qz"
//! q = [0, 0, 0, 0, 0, 0]          # one entry per joint, rad (m for prismatic joints)
//!
//! include = "arm.catalog.toml"    # optional: catalog files whose [[singularities]] are
//!                                 #   appended (a path or an array of paths, relative to this file)
//!
//! [[singularities]]               # optional singularity catalog (see below), at most 8
//! name = "wrist"                  # required, unique
//! type = "II"                     # required: "I" or "II" (the paper's §4)
//! boundary = false                # optional, default false: on the workspace boundary
//! threshold = 0.1                 # required, > 0: the region is |s(q)| ≤ threshold
//! associated_joint = 4            # required, 1-based: the joint whose null motion acts on it
//! frame = 4                       # required: singular frame, 0 = base, k = link frame k
//!                                 #   (1-based), or "flange"
//! measure = { kind = "joint-sine", joint = 5, offset = 0.0, scale = -1.0 }   # s(q) = −sin q5
//! direction = { kind = "in-frame", vector = [0, 0, 0, 1, 0, 0] }   # rotation about x4
//! ```
//!
//! * `rpy` is roll–pitch–yaw in the URDF convention: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
//! * Link frames are DH frames: with `convention = "modified"` link frame `i` lies on joint axis
//!   `i` and `T_{i−1,i} = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)`; with `"standard"` it sits at
//!   the distal end of link `i` and `T_{i−1,i} = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`. The joint
//!   variable `q_i` is added to `θ_i` (revolute) or `d_i` (prismatic).
//! * `task_axes` lists the controlled rows of the task Jacobian `[vx vy vz wx wy wz]` (linear
//!   then angular velocity, base frame), each at most once.
//! * Every number must be finite (TOML's `nan` and `inf` are errors), except that position,
//!   velocity and torque limits may be `inf` / `-inf`.
//!
//! # Singularity catalog
//!
//! Each `[[singularities]]` table declares one named singularity of the robot, a
//! [`sroc::model::SingularityDecl`] (see [`sroc::model::catalog`]): a closed-form factor `s(q)`
//! of the singularity measure, its region `|s(q)| ≤ threshold`, the singular frame with the
//! lost task direction, the associated joint, its type and whether it bounds the workspace.
//! Without the array the robot has no catalog and the controllers use the SVD. Joint numbers
//! are 1-based, as the paper counts; frames are written as for `control_point.frame`.
//!
//! `measure = { kind = ..., ... }`, the factor `s(q)`:
//!
//! | `kind` | keys | `s(q)` |
//! |---|---|---|
//! | `"joint-sine"` | `joint` (1-based), `offset` (rad, default 0), `scale` (default 1) | `scale · sin(q_joint + offset)` |
//! | `"point-coordinate"` | `frame`, `axis` (`"x"`, `"y"` or `"z"`), `scale` (default 1) | `scale ·` the control point's coordinate along `axis` of `frame` |
//! | `"link-point-coordinate"` | `link` (a frame), `point` (m, default `[0, 0, 0]`), `frame`, `axis`, `offset` (m, default 0), `scale` (default 1) | `scale · (`the coordinate along `axis` of `frame` of the point `point` fixed in `link` `− offset)` |
//! | `"task-determinant"` | none | `det J_t` (`m = n`) or `det(J_t J_tᵀ)` (`m < n`) |
//! | `"sigma-min"` | none | the smallest singular value of `J_t` |
//!
//! `direction = { kind = ..., ... }`, the lost task direction:
//!
//! | `kind` | keys | direction |
//! |---|---|---|
//! | `"in-frame"` | `vector`: 6 numbers `[vx, vy, vz, wx, wy, wz]`, unit to 1e-9 | fixed in the singularity's `frame` |
//! | `"screw-in-frame"` | `vector`, as for `"in-frame"` | a twist fixed in the singularity's `frame` and referred to its origin `o` (`v` is the velocity at `o`): `[R v + R ω × (p − o); R ω]` at the control point `p`, normalised (a rotation about a wrist centre when the control point is a tool frame) |
//! | `"toward-control-point"` | `from` (a frame) | translation along the line from the origin of `from` to the control point, its component along `from`'s z axis removed |
//! | `"linear-block"` | `joints` (`1..=min(n, 6)`) | the translation the first `joints` joints reach least (the smallest left singular vector of the `3 × joints` linear block of the control-point Jacobian) |
//! | `"svd"` | none | the last left singular vector of `J_t` |
//!
//! Each kind accepts only its own keys. `robots/puma560.toml` declares the PUMA's elbow, head
//! and wrist singularities exactly as the built-in model
//! ([`sroc::model::robots::puma560_singularities`]); `robots/planar3.toml` declares its elbow
//! (`det J = a1 a2 sin q2`).
//!
//! # Catalog files
//!
//! A catalog file ([`parse_catalog`], [`load_catalog`]; written by [`catalog_toml`], as `sroc
//! discover` does) holds `[[singularities]]` tables and an optional `[catalog]` table (`robot`,
//! `dof`, `control_point`, `source`; `dof` and `control_point` are checked against the robot
//! that includes it). A robot file appends its singularities with `include = "file.toml"` (or
//! an array); errors in it name it and its keys (`… (included by arm.toml):
//! singularities[0].threshold: …`).
//!
//! # Errors
//!
//! Every error names the file and the key, with 0-based array indices in file order
//! (`joints[0]` is joint 1, `singularities[1]` the second `[[singularities]]` table):
//!
//! ```
//! let text = r#"
//! name = "bad"
//! convention = "standard"
//! [[joints]]
//! type = "revolute"
//! a = 1.0
//! alpha = 0.0
//! d = 0.0
//! mass = -1
//! com = [0, 0, 0]
//! inertia = [0, 0, 0, 0, 0, 0]
//! "#;
//! let e = sroc_io::parse_robot_toml(text, "arm.toml").unwrap_err();
//! assert_eq!(e.to_string(), "arm.toml: joints[0].mass: expected a mass ≥ 0 kg, got -1");
//!
//! // Joint numbers in a singularity are 1-based: joint 2 of a one-joint arm does not exist.
//! let text = text.replace("mass = -1", "mass = 1") + r#"
//! [[singularities]]
//! name = "elbow"
//! type = "I"
//! threshold = 0.02
//! associated_joint = 1
//! frame = 0
//! measure = { kind = "joint-sine", joint = 2 }
//! direction = { kind = "svd" }
//! "#;
//! let e = sroc_io::parse_robot_toml(&text, "arm.toml").unwrap_err();
//! assert_eq!(e.to_string(), "arm.toml: singularities[0].measure.joint: expected a joint in 1..=1, got 2");
//! ```
//!
//! Schema errors inside a singularity (an unknown `kind`, a key the kind does not take) are
//! TOML errors with line and column, like an unknown key anywhere else.
//!
//! # Wrapping a URDF
//!
//! With a `urdf` key the chain (joints, inertia, limits, base and tool) comes from a URDF,
//! imported as by [`crate::urdf`], and the TOML file says where the chain runs and adds
//! gravity, the task, the control point, named poses and the singularity catalog:
//!
//! ```toml
//! name = "my-arm"                 # optional: default the URDF robot name
//! urdf = "my_arm.urdf"            # required: path relative to this file's directory
//! base_link = "base_link"         # optional: the base frame; default the URDF's root link
//! tip_link = "tool0"              # optional: where the chain ends (the flange); default the
//!                                 #   end of the serial chain (required if the URDF branches)
//! gravity = [0.0, -9.81, 0.0]     # optional, base-link frame; default [0, 0, -9.81]
//! task_axes = ["vx", "vy"]        # optional, default all six
//!
//! [control_point]                 # optional; default: the tip link, named after it
//! link = "tool0"                  # a link of the chain or rigidly attached to it (name
//!                                 #   default: the link name), or else frame = k / "flange" /
//!                                 #   "base" as in any robot file; neither: the tip link
//! xyz = [0, 0, 0.05]              # optional offset in that link's (or frame's) axes
//! rpy = [0, 0, 0]                 # optional
//!
//! [[poses]]                       # optional, as above (one entry per movable joint)
//! [[singularities]]               # optional, as above
//! ```
//!
//! * `convention`, `joints`, `base` and `tool` must be absent (an error naming the key);
//!   `base_link` and `tip_link` need `urdf`.
//! * The chain is the path of joints from `base_link` to `tip_link`; joints past the tip or
//!   off the chain (fingers, mimic joints, other branches) are locked at 0 and their links
//!   carried as a payload (see [`crate::urdf`]). [`load_robot_with`] (the command line's
//!   `--base` / `--tip`) replaces either end.
//! * Model frames: link frame `k` is the URDF frame of the child link of the `k`-th movable
//!   joint, `0` (`"base"`) the base link, `"flange"` the tip link; joints are numbered 1, 2, …
//!   along the movable joints. Singularities and `control_point.frame` use these numbers;
//!   `control_point.link` takes any link of the model, also one welded by fixed joints or
//!   locked past the tip.
//! * Errors in the TOML file name its keys as elsewhere (an unknown link is
//!   `control_point.link`, an unreadable URDF `urdf`); errors in the URDF name its elements
//!   and both files, e.g. `robots/arm.urdf (urdf of robots/arm.toml): joint 'wrist': …`.
//! * [`parse_robot_toml`] resolves `urdf` relative to the directory of its `origin` argument
//!   read as a path.
//!
//! ```
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar2-urdf.toml");
//! let arm = sroc_io::load_robot(&path).unwrap();
//! assert_eq!((arm.dof(), arm.control_point().name.as_str()), (2, "tip"));
//! assert_eq!(arm.singularities()[0].name, "elbow");
//!
//! let text = "urdf = \"planar2.urdf\"\n[[joints]]\ntype = \"revolute\"\n";
//! let e = sroc_io::parse_robot_toml(text, "robots/arm.toml").unwrap_err();
//! assert!(e.to_string().starts_with("robots/arm.toml: joints: expected no `joints` with `urdf`"), "{e}");
//! ```

mod catalog;
mod catalog_file;
mod keys;
mod schema;
mod shipped;

pub use catalog_file::{catalog_toml, load_catalog, parse_catalog, Catalog, CatalogMeta};

use crate::error::{line_column, IoError};
use crate::pose::{fmt_num, xyz_rpy};
use crate::urdf::{ChainSelection, SelectionKeys, UrdfChain};
use schema::{
    Axis, ControlPointFile, Convention, FrameRef, Include, JointFile, Kind, NamedPoseFile, PoseFile, RobotFile, SingularityFile,
    UrdfRobotFile,
};
use sroc::model::{Dh, DhConvention, Drive, Field, FrameId, Inertial, JointSpec, Limits, ModelBuilder, TaskAxes, MAX_SINGULARITIES};
use sroc::spatial::Iso3;
use sroc::{Model, ModelError};
use std::path::Path;

/// Reads a TOML robot file (format in the [module documentation](self)).
///
/// Errors name `path` and the offending key.
///
/// ```
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3.toml");
/// let arm = sroc_io::load_robot(&path).unwrap();
/// assert_eq!(arm.dof(), 3);
/// ```
pub fn load_robot(path: &Path) -> Result<Model, IoError> {
    load_robot_with(path, &ChainSelection::default())
}

/// [`load_robot`] with the chain's ends given by the caller (a command line's `--base` /
/// `--tip`): each end that `chain` gives replaces the file's `base_link` / `tip_link`. Only a
/// robot file wrapping a URDF has a chain to select; for a Denavit–Hartenberg file a
/// non-default `chain` is an error.
///
/// ```
/// use sroc_io::{load_robot_with, ChainSelection};
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/panda.toml");
/// // End the chain at the flange: the hand becomes a payload, the file's control point (the
/// // hand's TCP) stays rigidly attached to the chain.
/// let flange = load_robot_with(&path, &ChainSelection::tip("panda_link8")).unwrap();
/// assert_eq!((flange.dof(), flange.control_point().name.as_str()), (7, "panda_hand_tcp"));
/// // A tip that shortens the chain leaves the file's 7-joint poses the wrong length:
/// let e = load_robot_with(&path, &ChainSelection::tip("panda_link6")).unwrap_err().to_string();
/// assert!(e.contains("poses[0].q: expected 6 entries"), "{e}");
/// ```
pub fn load_robot_with(path: &Path, chain: &ChainSelection) -> Result<Model, IoError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read { path: origin.clone(), source })?;
    parse_in(&text, &origin, &UrdfSource::Dir(path.parent().unwrap_or(Path::new(""))), chain)
}

/// Parses the text of a TOML robot file (format in the [module documentation](self)).
///
/// `origin` (usually the file name) starts every error message. A `urdf` path is resolved
/// relative to the directory of `origin` read as a path (the working directory if it has none).
///
/// ```
/// let text = r#"
/// name = "slider"
/// convention = "standard"
/// task_axes = ["vz"]
/// [[joints]]
/// type = "prismatic"
/// a = 0
/// alpha = 0
/// d = 0
/// mass = 1.0
/// com = [0, 0, 0]
/// inertia = [1e-3, 1e-3, 1e-3, 0, 0, 0]
/// limits = { lower = 0.0, upper = 0.5 }
/// "#;
/// let m = sroc_io::parse_robot_toml(text, "slider.toml").unwrap();
/// assert_eq!(m.dof(), 1);
/// assert_eq!(m.joints()[0].limits.upper, 0.5);
/// assert!(m.joints()[0].limits.torque.is_infinite());
/// ```
pub fn parse_robot_toml(text: &str, origin: &str) -> Result<Model, IoError> {
    parse_in(text, origin, &UrdfSource::Dir(Path::new(origin).parent().unwrap_or(Path::new(""))), &ChainSelection::default())
}

/// A robot file shipped in `robots/` and built into the crate, loadable by name
/// ([`crate::resolve_robot`]), with `chain` as in [`load_robot_with`]. `None` for another name.
///
/// ```
/// let ur5 = sroc_io::robot_file::shipped("ur5", &Default::default()).unwrap().unwrap();
/// assert_eq!((ur5.dof(), ur5.control_point().name.as_str()), (6, "tool0"));
/// let puma = sroc_io::robot_file::shipped("puma560-flange", &Default::default()).unwrap().unwrap();
/// assert_eq!((puma.dof(), puma.control_point().name.as_str()), (6, "flange"));
/// assert!(sroc_io::robot_file::shipped("ur10", &Default::default()).is_none());
/// ```
pub fn shipped(name: &str, chain: &ChainSelection) -> Option<Result<Model, IoError>> {
    let s = shipped::SHIPPED.iter().find(|s| s.name == name)?;
    let source = match s.urdf {
        Some(u) => UrdfSource::Shipped(u),
        None => UrdfSource::Dir(Path::new("")),
    };
    Some(parse_in(s.text, &format!("robots/{} (built in)", s.file), &source, chain))
}

/// Names of the robot files [`shipped`] knows, in `robots/` order.
pub fn shipped_names() -> Vec<&'static str> {
    shipped::SHIPPED.iter().map(|s| s.name).collect()
}

/// The keys a robot file wrapping a URDF must not have: the URDF defines the chain.
const CHAIN_KEYS: [&str; 4] = ["convention", "joints", "base", "tool"];

/// The keys that select the chain of a URDF, which a DH robot file must not have.
const SELECTION_KEYS: [&str; 2] = ["base_link", "tip_link"];

/// Where a robot file's `urdf` is read from.
enum UrdfSource<'a> {
    /// A path relative to this directory.
    Dir(&'a Path),
    /// A shipped URDF: `(file name, text)`.
    Shipped((&'static str, &'static str)),
}

/// Parses a robot file whose `urdf` comes from `source`; `chain` overrides its ends.
fn parse_in(text: &str, origin: &str, source: &UrdfSource, chain: &ChainSelection) -> Result<Model, IoError> {
    let table: toml::Table = from_toml(text, origin)?;
    if !table.contains_key("urdf") {
        if let Some(key) = SELECTION_KEYS.iter().find(|k| table.contains_key(**k)) {
            return Err(IoError::invalid(
                origin,
                *key,
                format!("expected `{key}` only with `urdf = \"...\"`: it selects the chain of a URDF, and a Denavit–Hartenberg file's chain is its [[joints]]"),
            ));
        }
        if !chain.is_default() {
            let key = if chain.tip.is_some() { "tip link" } else { "base link" };
            return Err(IoError::invalid(
                origin,
                key,
                "expected a URDF or a robot file wrapping one (`urdf = \"...\"`): a Denavit–Hartenberg robot file's chain is fixed by its [[joints]]",
            ));
        }
        let file: RobotFile = from_toml(text, origin)?;
        return file.into_model(origin, source);
    }
    if let Some(key) = CHAIN_KEYS.iter().find(|k| table.contains_key(**k)) {
        return Err(IoError::invalid(
            origin,
            *key,
            format!("expected no `{key}` with `urdf`: the URDF defines the chain (joints, base and tool); remove one of them"),
        ));
    }
    let file: UrdfRobotFile = from_toml(text, origin)?;
    file.into_model(origin, source, chain)
}

/// Deserialises TOML text, keeping the parser's message, line and column.
fn from_toml<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> Result<T, IoError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = match e.span() {
            Some(span) => {
                let (l, c) = line_column(text, span.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        IoError::Syntax { origin: origin.to_string(), message: e.to_string().trim_end().to_string(), line, column }
    })
}

/// Checks values of the file, reporting errors as `origin: key: expected …, got …`.
struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> IoError {
        IoError::invalid(self.origin, key, message)
    }

    /// Every entry finite; an array entry is reported as `key[i]`.
    fn finite(&self, key: &str, values: &[f64]) -> Result<(), IoError> {
        self.check(key, values, "a finite number", |x| x.is_finite())
    }

    /// Every entry a number (`±inf` allowed).
    fn not_nan(&self, key: &str, values: &[f64]) -> Result<(), IoError> {
        self.check(key, values, "a number (inf and -inf allowed)", |x| !x.is_nan())
    }

    fn check(&self, key: &str, values: &[f64], expected: &str, ok: impl Fn(f64) -> bool) -> Result<(), IoError> {
        match values.iter().position(|x| !ok(*x)) {
            None => Ok(()),
            Some(i) => {
                let key = if values.len() > 1 { format!("{key}[{i}]") } else { key.to_string() };
                Err(self.err(key, format!("expected {expected}, got {}", fmt_num(values[i]))))
            }
        }
    }

    fn transform(&self, key: &str, p: &PoseFile) -> Result<Iso3, IoError> {
        self.finite(&format!("{key}.xyz"), &p.xyz)?;
        self.finite(&format!("{key}.rpy"), &p.rpy)?;
        Ok(xyz_rpy(p.xyz, p.rpy))
    }
}

impl RobotFile {
    fn into_model(self, origin: &str, source: &UrdfSource) -> Result<Model, IoError> {
        let c = Checker { origin };
        let convention = match self.convention {
            Convention::Standard => DhConvention::Standard,
            Convention::Modified => DhConvention::Modified,
        };
        let n = self.joints.len();
        c.finite("gravity", &self.gravity)?;
        let mut b = ModelBuilder::new(self.name).gravity(self.gravity);
        if let Some(p) = &self.base {
            b = b.base(c.transform("base", p)?);
        }
        if let Some(p) = &self.tool {
            b = b.tool(c.transform("tool", p)?);
        }
        if let Some(cp) = &self.control_point {
            let (name, frame, offset) = control_point(&c, cp, None)?;
            b = b.control_point(name, frame, offset);
        }
        for (i, j) in self.joints.iter().enumerate() {
            b = b.joint(joint_spec(&c, i, j, convention)?);
        }
        let included = read_includes(&c, self.include.as_ref(), source, n)?;
        let b = add_task(&c, b, self.task_axes.as_deref(), &self.poses, &self.singularities, &included, n)?;
        let m = b.build().map_err(|e| map_build_error(origin, self.singularities.len(), &included, e))?;
        check_included_control_point(origin, &m, &included)?;
        Ok(m)
    }
}

impl UrdfRobotFile {
    /// The URDF from `source` with this file's additions; URDF errors name the URDF (and this
    /// file), errors of the additions this file's keys. `over` replaces `base_link` /
    /// `tip_link` (its errors name the URDF's `base link` / `tip link`).
    fn into_model(self, origin: &str, source: &UrdfSource, over: &ChainSelection) -> Result<Model, IoError> {
        let c = Checker { origin };
        if self.urdf.is_empty() {
            return Err(c.err("urdf", "expected the path of a URDF file, got \"\""));
        }
        for (key, v) in [("base_link", &self.base_link), ("tip_link", &self.tip_link)] {
            if v.as_deref() == Some("") {
                return Err(c.err(key, "expected the name of a URDF link, got \"\""));
            }
        }
        c.finite("gravity", &self.gravity)?;
        let (shown, text) = match source {
            UrdfSource::Dir(dir) => {
                let path = dir.join(&self.urdf);
                let shown = path.display().to_string();
                if crate::urdf::is_xacro_path(&path) {
                    return Err(crate::urdf::xacro_error(&shown, None));
                }
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| c.err("urdf", format!("expected a readable URDF file, cannot read '{shown}': {e}")))?;
                (shown, std::borrow::Cow::Owned(text))
            }
            UrdfSource::Shipped((file, text)) if *file == self.urdf => (format!("robots/{file}"), std::borrow::Cow::Borrowed(*text)),
            UrdfSource::Shipped((file, _)) => {
                return Err(c.err("urdf", format!("expected '{file}', the URDF shipped with this robot file, got '{}'", self.urdf)))
            }
        };
        let urdf_origin = format!("{shown} (urdf of {origin})");
        let file_sel = ChainSelection { base: self.base_link.clone(), tip: self.tip_link.clone() };
        let sel = file_sel.overridden_by(over);
        let key = |given: bool, file_key| {
            if given {
                (urdf_origin.as_str(), if file_key == "base_link" { "base link" } else { "tip link" })
            } else {
                (origin, file_key)
            }
        };
        let keys = SelectionKeys { base: key(over.base.is_some(), "base_link"), tip: key(over.tip.is_some(), "tip_link") };
        let (mut b, chain) = crate::urdf::import(&text, &urdf_origin, self.name, self.gravity, &sel, &keys)?;
        if let Some(cp) = &self.control_point {
            let (name, frame, offset) = control_point(&c, cp, Some(&chain))?;
            b = b.control_point(name, frame, offset);
        }
        let included = read_includes(&c, self.include.as_ref(), source, chain.dof())?;
        let b = add_task(&c, b, self.task_axes.as_deref(), &self.poses, &self.singularities, &included, chain.dof())?;
        let m = b.build().map_err(|e| match &e {
            // The chain's own values are the URDF's.
            ModelError::Invalid { field: Field::Joints | Field::Joint { .. } | Field::BaseTransform | Field::ToolTransform, .. } => {
                chain.map_model_error(e)
            }
            _ => map_build_error(origin, self.singularities.len(), &included, e),
        })?;
        chain.check_inertia(&m)?;
        check_included_control_point(origin, &m, &included)?;
        Ok(m)
    }
}

/// The control point `(name, frame, offset)` of `[control_point]`; `chain` resolves `link`
/// (robot files wrapping a URDF only).
fn control_point(c: &Checker, cp: &ControlPointFile, chain: Option<&UrdfChain>) -> Result<(String, FrameId, Iso3), IoError> {
    c.finite("control_point.xyz", &cp.xyz)?;
    c.finite("control_point.rpy", &cp.rpy)?;
    let offset = xyz_rpy(cp.xyz, cp.rpy);
    let link = match (&cp.link, cp.frame, chain) {
        (Some(link), _, _) => link,
        // Wrapping a URDF, the default frame is the tip link, named after it.
        (None, None, Some(chain)) => return Ok((cp.name.clone().unwrap_or_else(|| chain.tip().to_string()), FrameId::Flange, offset)),
        (None, frame, _) => {
            let (frame, default_name) = match frame.unwrap_or_default() {
                FrameRef::Base => (FrameId::Base, "base".to_string()),
                FrameRef::Link(k) => (FrameId::Link(k), format!("link{k}")),
                FrameRef::Flange => (FrameId::Flange, "flange".to_string()),
            };
            return Ok((cp.name.clone().unwrap_or(default_name), frame, offset));
        }
    };
    if cp.frame.is_some() {
        return Err(c.err("control_point.link", "expected either `link` or `frame`, not both"));
    }
    let Some(chain) = chain else {
        return Err(c.err("control_point.link", "expected `frame`: a link name needs a URDF (`urdf = \"...\"`)"));
    };
    match chain.link_frame(link) {
        None => Err(c.err(
            "control_point.link",
            format!("expected the name of a link of the chain (or rigidly attached to it), got '{link}' (links: {})", chain.link_names()),
        )),
        Some((frame, t)) => Ok((cp.name.clone().unwrap_or_else(|| link.clone()), frame, t * offset)),
    }
}

/// A catalog file a robot file includes: the origin its errors name and its contents.
struct Included {
    origin: String,
    catalog: Catalog,
}

/// Reads the catalog files of `include` (paths relative to the robot file's directory), each
/// of whose `[catalog] dof` must be `n`.
fn read_includes(c: &Checker, include: Option<&Include>, source: &UrdfSource, n: usize) -> Result<Vec<Included>, IoError> {
    let Some(include) = include else { return Ok(Vec::new()) };
    let paths = include.paths();
    let key = |i: usize| if matches!(include, Include::One(_)) { "include".to_string() } else { format!("include[{i}]") };
    let mut out = Vec::new();
    for (i, p) in paths.iter().enumerate() {
        let dir = match source {
            UrdfSource::Dir(dir) => dir,
            UrdfSource::Shipped(_) => return Err(c.err(key(i), "expected no `include` in a robot file built into sroc")),
        };
        if p.is_empty() {
            return Err(c.err(key(i), "expected the path of a catalog file, got \"\""));
        }
        let path = dir.join(p);
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| c.err(key(i), format!("expected a readable catalog file, cannot read '{shown}': {e}")))?;
        let origin = format!("{shown} (included by {})", c.origin);
        let catalog = parse_catalog(&text, &origin)?;
        if let Some(d) = catalog.meta.dof {
            if d != n {
                return Err(IoError::invalid(&origin, "catalog.dof", format!("expected {n} (the joints of {}), got {d}", c.origin)));
            }
        }
        out.push(Included { origin, catalog });
    }
    Ok(out)
}

/// A builder error as the key of the robot file, or of the included catalog file that holds the
/// offending singularity (the file's own `own` singularities come first, then each include's).
fn map_build_error(origin: &str, own: usize, included: &[Included], e: ModelError) -> IoError {
    if let ModelError::Invalid { field: Field::Singularity { index, name, field }, reason } = &e {
        let mut start = own;
        for inc in included {
            let len = inc.catalog.singularities.len();
            if *index >= start && *index < start + len {
                let local = Field::Singularity { index: index - start, name: name.clone(), field: *field };
                return IoError::invalid(&inc.origin, keys::toml_key(&local), format!("expected {reason}"));
            }
            start += len;
        }
    }
    keys::map_model_error(origin, e)
}

/// Each included catalog's `[catalog] control_point`, if given, must be the model's.
fn check_included_control_point(origin: &str, m: &Model, included: &[Included]) -> Result<(), IoError> {
    for inc in included {
        if let Some(cp) = &inc.catalog.meta.control_point {
            if cp != &m.control_point().name {
                return Err(IoError::invalid(
                    &inc.origin,
                    "catalog.control_point",
                    format!(
                        "expected '{}' (the control point of {origin}: the catalog's coordinates and directions refer to its control point), got '{cp}'",
                        m.control_point().name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Applies `task_axes`, `[[poses]]` and `[[singularities]]` (validated; `n` joints), then the
/// included catalogs' singularities, to `b`.
fn add_task(
    c: &Checker,
    mut b: ModelBuilder,
    task_axes: Option<&[Axis]>,
    poses: &[NamedPoseFile],
    singularities: &[SingularityFile],
    included: &[Included],
    n: usize,
) -> Result<ModelBuilder, IoError> {
    if let Some(axes) = task_axes {
        let mut sel = [false; 6];
        for (i, a) in axes.iter().enumerate() {
            let k = *a as usize;
            if sel[k] {
                return Err(c.err(format!("task_axes[{i}]"), format!("expected each axis at most once, got '{}' again", axis_name(*a))));
            }
            sel[k] = true;
        }
        b = b.task_axes(TaskAxes(sel));
    }
    if let Some((k, i)) = first_duplicate(poses.iter().map(|p| p.name.as_str())) {
        return Err(c.err(format!("poses[{i}].name"), format!("expected a unique pose name, got '{}' (also poses[{k}])", poses[i].name)));
    }
    for (i, p) in poses.iter().enumerate() {
        if p.q.len() != n {
            return Err(c.err(format!("poses[{i}].q"), format!("expected {n} entries (one per joint), got {}", p.q.len())));
        }
        c.finite(&format!("poses[{i}].q"), &p.q)?;
        b = b.pose(p.name.clone(), &p.q);
    }
    if singularities.len() > MAX_SINGULARITIES {
        return Err(c.err("singularities", format!("expected at most {MAX_SINGULARITIES} singularities, got {}", singularities.len())));
    }
    for i in 0..singularities.len() {
        b = b.singularity(catalog::singularity_decl(c, i, singularities, n)?);
    }
    let total = singularities.len() + included.iter().map(|i| i.catalog.singularities.len()).sum::<usize>();
    if total > MAX_SINGULARITIES {
        return Err(c.err("include", format!("expected at most {MAX_SINGULARITIES} singularities with the included catalogs, got {total}")));
    }
    for inc in included {
        for d in &inc.catalog.singularities {
            b = b.singularity(d.clone());
        }
    }
    Ok(b)
}

/// The first repeated key `(earlier index, index)`, in one pass with a hash set: a robot file
/// with hundreds of thousands of poses loads in linear time (comparing each name with all
/// earlier ones made loading quadratic: 40 000 poses took 7 s).
fn first_duplicate<K: std::hash::Hash + Eq>(keys: impl IntoIterator<Item = K>) -> Option<(usize, usize)> {
    let mut seen = std::collections::HashMap::new();
    for (i, k) in keys.into_iter().enumerate() {
        if let Some(first) = seen.insert(k, i) {
            return Some((first, i));
        }
    }
    None
}

fn axis_name(a: Axis) -> &'static str {
    ["vx", "vy", "vz", "wx", "wy", "wz"][a as usize]
}

fn joint_spec(c: &Checker, i: usize, j: &JointFile, convention: DhConvention) -> Result<JointSpec, IoError> {
    let k = |key: &str| format!("joints[{i}].{key}");
    for (key, v) in [("a", j.a), ("alpha", j.alpha), ("d", j.d), ("theta", j.theta), ("mass", j.mass)] {
        c.finite(&k(key), &[v])?;
    }
    c.finite(&k("com"), &j.com)?;
    c.finite(&k("inertia"), &j.inertia)?;
    for (key, v) in [("rotor_inertia", j.rotor_inertia), ("gear_ratio", j.gear_ratio), ("viscous", j.viscous)] {
        c.finite(&k(key), &[v])?;
    }
    let l = &j.limits;
    let d = Limits::default();
    let limits = Limits {
        lower: l.lower.unwrap_or(d.lower),
        upper: l.upper.unwrap_or(d.upper),
        velocity: l.velocity.unwrap_or(d.velocity),
        torque: l.torque.unwrap_or(d.torque),
    };
    for (key, v) in [("lower", limits.lower), ("upper", limits.upper), ("velocity", limits.velocity), ("torque", limits.torque)] {
        c.not_nan(&k(&format!("limits.{key}")), &[v])?;
    }
    let dh = Dh { a: j.a, alpha: j.alpha, d: j.d, theta: j.theta };
    let spec = match j.kind {
        Kind::Revolute => JointSpec::revolute(convention, dh),
        Kind::Prismatic => JointSpec::prismatic(convention, dh),
    };
    let spec = spec
        .with_inertial(Inertial::from_components(j.mass, j.com, j.inertia))
        .with_drive(Drive { rotor_inertia: j.rotor_inertia, gear_ratio: j.gear_ratio })
        .with_viscous(j.viscous)
        .with_limits(limits);
    Ok(match &j.name {
        Some(name) => spec.named(name.clone()),
        None => spec,
    })
}

#[cfg(test)]
mod tests {
    use super::first_duplicate;
    use std::cell::Cell;
    use std::hash::{Hash, Hasher};

    /// A name that counts how often it is compared.
    struct Counted<'a>(String, &'a Cell<usize>);
    impl PartialEq for Counted<'_> {
        fn eq(&self, other: &Self) -> bool {
            self.1.set(self.1.get() + 1);
            self.0 == other.0
        }
    }
    impl Eq for Counted<'_> {}
    impl Hash for Counted<'_> {
        fn hash<H: Hasher>(&self, h: &mut H) {
            self.0.hash(h)
        }
    }

    #[test]
    fn duplicate_pose_names_are_found_with_linear_work() {
        let comparisons = Cell::new(0);
        let n = 20_000;
        let names = |n: usize| (0..n).map(|i| Counted(format!("p{i}"), &comparisons)).collect::<Vec<_>>();
        assert_eq!(first_duplicate(names(n)), None);
        // The quadratic check made n (n − 1) / 2 = 2e8 comparisons here; hashing makes ~none
        // (only names in the same bucket are compared).
        assert!(comparisons.get() < n, "{} comparisons for {n} names", comparisons.get());
        let mut v = names(10);
        v.push(Counted("p3".into(), &comparisons));
        assert_eq!(first_duplicate(v), Some((3, 10)));
    }
}

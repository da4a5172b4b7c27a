//! Catalog files: a singularity catalog on its own (the `[[singularities]]` tables of a robot
//! file, with an optional `[catalog]` table saying which robot it is for), as `sroc discover`
//! writes them and as a robot file includes them (`include = "ur5.catalog.toml"`).
//!
//! ```toml
//! [catalog]                  # optional; every key optional
//! robot = "ur5"              # informational
//! dof = 6                    # checked: the including robot must have this many joints
//! control_point = "tool0"    # checked: its control point must have this name (point
//!                            #   coordinates and directions depend on it)
//! source = "sroc discover --robot ur5 --samples 2000 --seed 1"   # informational
//!
//! [[singularities]]          # as in a robot file
//! name = "wrist"
//! # ...
//! ```

use super::catalog::singularity_decl;
use super::schema::SingularityFile;
use super::{from_toml, Checker};
use crate::error::IoError;
use crate::pose::fmt_num;
use serde::Deserialize;
use sroc::model::{FrameId, LostDirection, Measure, SingularityDecl, SingularityType};
use std::fmt::Write as _;
use std::path::Path;

/// The `[catalog]` table.
#[derive(Deserialize, Default, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CatalogMeta {
    /// The robot it was made for (informational).
    pub robot: Option<String>,
    /// The number of joints it is for (checked when included).
    pub dof: Option<usize>,
    /// The control point's name it is for (checked when included).
    pub control_point: Option<String>,
    /// How it was made (informational).
    pub source: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogFile {
    #[serde(default)]
    catalog: CatalogMeta,
    #[serde(default)]
    singularities: Vec<SingularityFile>,
}

/// A parsed catalog file: its `[catalog]` table and its declarations (joint numbers converted
/// to 0-based; ranges are checked against a robot only when a robot file includes it).
#[derive(Debug, Clone, PartialEq)]
pub struct Catalog {
    /// The `[catalog]` table.
    pub meta: CatalogMeta,
    /// The declarations, in file order.
    pub singularities: Vec<SingularityDecl>,
}

/// Parses the text of a catalog file; `origin` starts every error message.
///
/// ```
/// let text = r#"
/// [catalog]
/// dof = 6
/// [[singularities]]
/// name = "wrist"
/// type = "II"
/// threshold = 0.1
/// associated_joint = 4
/// frame = 4
/// measure = { kind = "joint-sine", joint = 5 }
/// direction = { kind = "in-frame", vector = [0, 0, 0, 1, 0, 0] }
/// "#;
/// let c = sroc_io::robot_file::parse_catalog(text, "wrist.toml").unwrap();
/// assert_eq!((c.meta.dof, c.singularities[0].associated_joint), (Some(6), 3));
/// let e = sroc_io::robot_file::parse_catalog("[catalog]\ndof = 6\nrobots = 1\n", "c.toml").unwrap_err();
/// assert!(e.to_string().contains("unknown field `robots`"), "{e}");
/// ```
pub fn parse_catalog(text: &str, origin: &str) -> Result<Catalog, IoError> {
    let file: CatalogFile = from_toml(text, origin)?;
    let c = Checker { origin };
    let n = file.catalog.dof.unwrap_or(sroc::MAX_DOF);
    let singularities = (0..file.singularities.len()).map(|i| singularity_decl(&c, i, &file.singularities, n)).collect::<Result<_, _>>()?;
    Ok(Catalog { meta: file.catalog, singularities })
}

/// Reads a catalog file ([`parse_catalog`]).
pub fn load_catalog(path: &Path) -> Result<Catalog, IoError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read { path: origin.clone(), source })?;
    parse_catalog(&text, &origin)
}

/// A frame as a robot file writes it: `0`, `k` or `"flange"`.
fn frame_toml(f: FrameId) -> String {
    match f {
        FrameId::Base => "0".into(),
        FrameId::Link(k) => k.to_string(),
        FrameId::Flange => "\"flange\"".into(),
    }
}

/// A TOML basic string.
fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn nums(v: &[f64]) -> String {
    v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
}

/// One `[[singularities]]` table (without the header line).
fn table(d: &SingularityDecl) -> String {
    const AX: [&str; 3] = ["x", "y", "z"];
    let measure = match d.measure {
        Measure::JointSine { joint, offset, scale } => {
            format!("{{ kind = \"joint-sine\", joint = {}, offset = {}, scale = {} }}", joint + 1, fmt_num(offset), fmt_num(scale))
        }
        Measure::PointCoordinate { frame, axis, scale } => {
            format!("{{ kind = \"point-coordinate\", frame = {}, axis = \"{}\", scale = {} }}", frame_toml(frame), AX[axis], fmt_num(scale))
        }
        Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => format!(
            "{{ kind = \"link-point-coordinate\", link = {}, point = [{}], frame = {}, axis = \"{}\", offset = {}, scale = {} }}",
            frame_toml(link),
            nums(point.as_slice()),
            frame_toml(frame),
            AX[axis],
            fmt_num(offset),
            fmt_num(scale)
        ),
        Measure::TaskDeterminant => "{ kind = \"task-determinant\" }".into(),
        Measure::SigmaMin => "{ kind = \"sigma-min\" }".into(),
    };
    let direction = match d.direction {
        LostDirection::InFrame(v) => format!("{{ kind = \"in-frame\", vector = [{}] }}", nums(v.as_slice())),
        LostDirection::ScrewInFrame(v) => format!("{{ kind = \"screw-in-frame\", vector = [{}] }}", nums(v.as_slice())),
        LostDirection::TowardControlPoint { from } => format!("{{ kind = \"toward-control-point\", from = {} }}", frame_toml(from)),
        LostDirection::LinearBlock { joints } => format!("{{ kind = \"linear-block\", joints = {joints} }}"),
        LostDirection::Svd => "{ kind = \"svd\" }".into(),
    };
    let kind = match d.kind {
        SingularityType::I => "I",
        SingularityType::II => "II",
    };
    format!(
        "name = {}\ntype = \"{kind}\"\nboundary = {}\nthreshold = {}\nassociated_joint = {}\nframe = {}\nmeasure = {measure}\ndirection = {direction}\n",
        quoted(&d.name),
        d.boundary,
        fmt_num(d.threshold),
        d.associated_joint + 1,
        frame_toml(d.frame),
    )
}

/// Writes a catalog file: `header` lines as `#` comments, the `[catalog]` table from `meta`,
/// then one `[[singularities]]` table per declaration, each preceded by its comment lines.
/// Numbers are written in Rust's shortest round-trip form, so reading the file back gives the
/// same declarations bit for bit.
///
/// ```
/// use sroc_io::robot_file::{catalog_toml, parse_catalog, CatalogMeta};
/// let puma = sroc::model::robots::puma560();
/// let meta = CatalogMeta { robot: Some("puma560".into()), dof: Some(6), control_point: Some("wrist_centre".into()), source: None };
/// let entries: Vec<_> = puma.singularities().iter().map(|d| (d.clone(), vec!["hand-written".to_string()])).collect();
/// let text = catalog_toml(&["The PUMA's built-in catalog.".to_string()], &meta, &entries);
/// let back = parse_catalog(&text, "puma.catalog.toml").unwrap();
/// assert_eq!(back.singularities, puma.singularities());
/// assert_eq!(back.meta, meta);
/// ```
pub fn catalog_toml(header: &[String], meta: &CatalogMeta, entries: &[(SingularityDecl, Vec<String>)]) -> String {
    let mut out = String::new();
    for h in header {
        for line in h.lines() {
            let _ = writeln!(out, "# {line}");
        }
    }
    if !header.is_empty() {
        out.push('\n');
    }
    out.push_str("[catalog]\n");
    if let Some(r) = &meta.robot {
        let _ = writeln!(out, "robot = {}", quoted(r));
    }
    if let Some(d) = meta.dof {
        let _ = writeln!(out, "dof = {d}");
    }
    if let Some(c) = &meta.control_point {
        let _ = writeln!(out, "control_point = {}", quoted(c));
    }
    if let Some(s) = &meta.source {
        let _ = writeln!(out, "source = {}", quoted(s));
    }
    for (d, comments) in entries {
        out.push_str("\n[[singularities]]\n");
        for c in comments {
            for line in c.lines() {
                let _ = writeln!(out, "# {line}");
            }
        }
        out.push_str(&table(d));
    }
    out
}

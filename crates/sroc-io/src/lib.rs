//! # sroc-io — robot files and URDF import for sroc
//!
//! Reads robots into the immutable [`sroc::Model`] of the core crate:
//!
//! * [`robot_file`]: TOML robot files (Denavit–Hartenberg parameters, inertia, drives,
//!   limits, control point, task axes, named poses, singularity catalog): [`load_robot`], [`parse_robot_toml`].
//!   A robot file may instead wrap a URDF (`urdf = "arm.urdf"`) and add the rest to it.
//! * [`urdf`]: URDF serial chains: [`load_urdf`], [`parse_urdf`] with [`UrdfOptions`].
//! * [`resolve_robot`]: a built-in robot name or a `.toml` / `.urdf` file, as command-line
//!   tools take it.
//!
//! All readers return an [`IoError`] whose message names the file and the offending key or
//! element and says what was expected.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
pub mod mjcf;
mod pose;
pub mod robot_file;
pub mod urdf;

pub use error::IoError;
pub use robot_file::{load_robot, parse_robot_toml};
pub use urdf::{load_urdf, parse_urdf, UrdfOptions};

use sroc::model::robots;
use sroc::Model;
use std::path::Path;

/// A robot given by built-in name ([`sroc::model::robots::NAMES`]) or by file: a path ending in
/// `.toml` is read with [`load_robot`], one ending in `.urdf` with [`load_urdf`] and
/// [`UrdfOptions::default`] (gravity `[0, 0, −9.81]`, control point at the flange).
///
/// A built-in name takes precedence over a file of the same name in the working directory.
/// Anything else is an error: an existing file with another extension, or an unknown name
/// (whose message lists the built-in robots).
///
/// ```
/// assert_eq!(sroc_io::resolve_robot("puma560").unwrap().dof(), 6);
/// let e = sroc_io::resolve_robot("puma").unwrap_err().to_string();
/// assert!(e.contains("unknown robot 'puma'") && e.contains("puma560, puma560-std, planar2"), "{e}");
/// ```
pub fn resolve_robot(name_or_file: &str) -> Result<Model, IoError> {
    if let Ok(m) = robots::by_name(name_or_file) {
        return Ok(m);
    }
    let path = Path::new(name_or_file);
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("toml") => load_robot(path),
        Some("urdf") => load_urdf(path, &UrdfOptions::default()),
        _ if path.is_file() => {
            Err(IoError::invalid(name_or_file, "file name", "expected a robot file ending in .toml (robot file) or .urdf (URDF)"))
        }
        _ => Err(IoError::UnknownRobot { name: name_or_file.to_string(), known: robots::NAMES.join(", ") }),
    }
}

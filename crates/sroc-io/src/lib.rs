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
pub use robot_file::{load_robot, load_robot_with, parse_robot_toml};
pub use urdf::{load_urdf, parse_urdf, ChainSelection, UrdfOptions};

use sroc::model::robots;
use sroc::Model;
use std::path::Path;

/// A robot given by built-in name ([`sroc::model::robots::NAMES`]), by the name of a robot
/// file shipped in `robots/` ([`robot_file::shipped_names`]: `ur5`, `panda`, `jaco2`, `puma560-flange`) or by
/// file: a path ending in `.toml` is read with [`load_robot`], one ending in `.urdf` with
/// [`load_urdf`] and [`UrdfOptions::default`] (gravity `[0, 0, −9.81]`, the chain from the
/// root link to the end of the serial chain, control point at its tip).
///
/// Names take precedence over files of the same name in the working directory. Anything else
/// is an error: a `.xacro` file (with the command that expands it), an existing file with
/// another extension, or an unknown name (whose message lists the robots known by name).
///
/// ```
/// assert_eq!(sroc_io::resolve_robot("puma560").unwrap().dof(), 6);
/// assert_eq!(sroc_io::resolve_robot("panda").unwrap().dof(), 7);
/// let e = sroc_io::resolve_robot("puma").unwrap_err().to_string();
/// assert!(e.contains("unknown robot 'puma'") && e.contains("puma560, puma560-std, planar2"), "{e}");
/// ```
pub fn resolve_robot(name_or_file: &str) -> Result<Model, IoError> {
    resolve_robot_with(name_or_file, &ChainSelection::default())
}

/// [`resolve_robot`] with the chain's base and tip links (a command line's `--base` and
/// `--tip`): for a URDF they select the chain ([`ChainSelection`]); for a robot file wrapping
/// a URDF (also a shipped one) they replace its `base_link` / `tip_link`. A built-in robot or a
/// Denavit–Hartenberg robot file has a fixed chain, so a non-default `chain` is an error there.
///
/// ```
/// use sroc_io::{resolve_robot_with, ChainSelection};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda.urdf");
/// // The stock Panda URDF branches at the hand (two finger joints): the tip says where the arm ends.
/// let e = sroc_io::resolve_robot(path).unwrap_err().to_string();
/// assert!(e.contains("candidate tips: panda_hand"), "{e}");
/// let arm = resolve_robot_with(path, &ChainSelection::tip("panda_hand")).unwrap();
/// assert_eq!((arm.dof(), arm.control_point().name.as_str()), (7, "panda_hand"));
/// let e = resolve_robot_with("puma560", &ChainSelection::tip("link6")).unwrap_err().to_string();
/// assert!(e.starts_with("puma560: tip link: expected a URDF"), "{e}");
/// ```
pub fn resolve_robot_with(name_or_file: &str, chain: &ChainSelection) -> Result<Model, IoError> {
    if let Ok(m) = robots::by_name(name_or_file) {
        if !chain.is_default() {
            let key = if chain.tip.is_some() { "tip link" } else { "base link" };
            return Err(IoError::invalid(
                name_or_file,
                key,
                "expected a URDF or a robot file wrapping one: a built-in robot's chain is fixed",
            ));
        }
        return Ok(m);
    }
    if let Some(m) = robot_file::shipped(name_or_file, chain) {
        return m;
    }
    let path = Path::new(name_or_file);
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("toml") => load_robot_with(path, chain),
        Some("urdf") => load_urdf(path, &UrdfOptions { chain: chain.clone(), ..UrdfOptions::default() }),
        Some("xacro") => Err(urdf::xacro_error(name_or_file, None)),
        _ if path.is_file() => {
            Err(IoError::invalid(name_or_file, "file name", "expected a robot file ending in .toml (robot file) or .urdf (URDF)"))
        }
        _ => Err(IoError::UnknownRobot { name: name_or_file.to_string(), known: known_names() }),
    }
}

/// The robots known by name, comma-separated: the built-ins, then the shipped robot files.
fn known_names() -> String {
    let mut v: Vec<&str> = robots::NAMES.to_vec();
    v.extend(robot_file::shipped_names());
    v.join(", ")
}

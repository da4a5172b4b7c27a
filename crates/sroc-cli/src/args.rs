//! Arguments shared by several commands, validated once here.

use crate::CliError;
use sroc::{JVec, Model};

/// Loads a robot given by built-in name or file path (`.toml` robot file or `.urdf`).
pub fn robot(name_or_file: &str) -> Result<Model, CliError> {
    Ok(sroc_io::resolve_robot(name_or_file)?)
}

/// Parses a joint vector: comma-separated numbers (radians, metres for prismatic joints), or
/// the name of one of the robot's poses. `what` names the argument in errors (e.g. `--q`).
pub fn joint_vector(model: &Model, what: &str, text: &str) -> Result<JVec, CliError> {
    let t = text.trim();
    if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) && !t.starts_with("nan") && !t.starts_with("inf") {
        return model.pose(t).map_err(|e| CliError::Input(format!("{what}: {e}")));
    }
    let mut v = Vec::new();
    for (i, part) in t.split(',').enumerate() {
        let x: f64 = part.trim().parse().map_err(|_| {
            CliError::Input(format!(
                "{what}: entry {} ('{}') is not a number; expected {} comma-separated values in radians",
                i + 1,
                part.trim(),
                model.dof()
            ))
        })?;
        v.push(x);
    }
    model.joint_vector(what, &v).map_err(|e| CliError::Input(e.to_string()))
}

/// Rows of the leading `rows × cols` block of a fixed-size matrix, as nested vectors.
pub fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>, rows: usize, cols: usize) -> Vec<Vec<f64>> {
    (0..rows).map(|r| (0..cols).map(|c| m[(r, c)]).collect()).collect()
}

/// Prints JSON to stdout.
pub fn print_json(v: &serde_json::Value) -> Result<(), CliError> {
    let s = serde_json::to_string_pretty(v).map_err(|e| CliError::Other(e.to_string()))?;
    println!("{s}");
    Ok(())
}

/// Formats a row of numbers for text output.
pub fn fmt_row(v: &[f64]) -> String {
    v.iter().map(|x| format!("{:>10.5}", x)).collect::<Vec<_>>().join(" ")
}

/// Help text listing the registered controllers (`--controller`).
pub fn controller_help() -> String {
    let mut s = String::from("Run this controller instead of the scenario's, with the scenario's options. One of:");
    for e in sroc::control::REGISTRY.iter() {
        let kind = match e.kind {
            sroc::control::CommandKind::Torque => "torque",
            sroc::control::CommandKind::Velocity => "velocity",
        };
        s.push_str(&format!("\n  {:<11} {} ({kind})", e.name, e.summary));
    }
    s
}

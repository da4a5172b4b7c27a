//! Arguments shared by several commands, validated once here.

use crate::CliError;
use sroc::model::bounds::{self, MAX_JOINT_POSITION, MAX_JOINT_SPEED};
use sroc::{JVec, Model};

/// Loads a robot given by built-in name or file path (`.toml` robot file or `.urdf`).
pub fn robot(name_or_file: &str) -> Result<Model, CliError> {
    Ok(sroc_io::resolve_robot(name_or_file)?)
}

/// Parses joint positions: comma-separated numbers (radians, metres for prismatic joints),
/// each within ±[`MAX_JOINT_POSITION`], or the name of one of the robot's poses. `what` names
/// the argument in errors (e.g. `--q`).
pub fn joint_vector(model: &Model, what: &str, text: &str) -> Result<JVec, CliError> {
    let t = text.trim();
    if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) && !t.starts_with("nan") && !t.starts_with("inf") {
        return model.pose(t).map_err(|e| CliError::Input(format!("{what}: {e}")));
    }
    numbers(model, what, t, MAX_JOINT_POSITION, "joint positions in rad (m for prismatic joints)")
}

/// Parses joint velocities: comma-separated numbers (rad/s, m/s for prismatic joints), each
/// within ±[`MAX_JOINT_SPEED`].
pub fn joint_velocities(model: &Model, what: &str, text: &str) -> Result<JVec, CliError> {
    numbers(model, what, text.trim(), MAX_JOINT_SPEED, "joint velocities in rad/s (m/s for prismatic joints)")
}

fn numbers(model: &Model, what: &str, t: &str, bound: f64, unit: &str) -> Result<JVec, CliError> {
    let mut v = Vec::new();
    for (i, part) in t.split(',').enumerate() {
        let x: f64 = part.trim().parse().map_err(|_| {
            CliError::Input(format!(
                "{what}: entry {} ('{}') is not a number; expected {} comma-separated {unit}",
                i + 1,
                part.trim(),
                model.dof()
            ))
        })?;
        v.push(x);
    }
    let q = model.joint_vector(what, &v).map_err(|e| CliError::Input(e.to_string()))?;
    if let Some((i, x)) = bounds::first_beyond(&v, bound) {
        return Err(CliError::Input(format!("{what}: entry {} (joint {}) is {x:e}; expected {unit} within ±{bound:e}", i + 1, i + 1)));
    }
    Ok(q)
}

/// Fails with an input error naming `what` if a computed number is not finite (not expected
/// within the bounds of the inputs; checked so that nothing non-finite is ever printed).
pub fn finite(what: &str, v: &[f64]) -> Result<(), CliError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(CliError::Input(format!("the {what} at this state is not finite: the inputs are too extreme to evaluate; nothing printed")))
    }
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

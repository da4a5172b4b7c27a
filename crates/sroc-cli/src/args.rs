//! Arguments shared by several commands, validated once here.

use crate::CliError;
use sroc::model::bounds::{self, MAX_JOINT_POSITION, MAX_JOINT_SPEED};
use sroc::{JVec, Model};
use sroc_io::ChainSelection;

/// `--robot` with `--tip` / `--base`, for every command that loads a robot
/// (`#[command(flatten)] robot: RobotArgs`, then `a.robot.load()`).
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// Robot: a built-in name (puma560, puma560-std, planar2), a shipped robot file by name
    /// (ur5, panda, jaco2, puma560-flange), or a file: a robot file (.toml) or a URDF (.urdf).
    #[arg(long)]
    pub robot: String,
    #[command(flatten)]
    pub chain: ChainArgs,
}

impl RobotArgs {
    /// Loads the robot, its chain cut at `--base` / `--tip`.
    pub fn load(&self) -> Result<Model, CliError> {
        robot_with(&self.robot, &self.chain)
    }
}

/// `--tip` / `--base`: which chain of a URDF (or of the URDF a robot file wraps) is the robot.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ChainArgs {
    /// URDF link where the arm ends (the flange and default control point): the chain from the
    /// base to it is the robot; joints past it or off it (fingers, mimic joints) are locked at 0
    /// and carried as payload. Overrides a robot file's tip_link. Needed when the URDF branches
    /// (the error lists the candidate tips), e.g. --tip panda_hand.
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// URDF link that is the base frame (default: the URDF's root link). Overrides a robot
    /// file's base_link.
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
}

impl ChainArgs {
    /// As the `sroc-io` selection.
    pub fn selection(&self) -> ChainSelection {
        ChainSelection { base: self.base.clone(), tip: self.tip.clone() }
    }
}

/// Loads a robot given by name or file path (`.toml` robot file or `.urdf`), its chain cut at
/// `chain`'s `--base` / `--tip`.
pub fn robot_with(name_or_file: &str, chain: &ChainArgs) -> Result<Model, CliError> {
    Ok(sroc_io::resolve_robot_with(name_or_file, &chain.selection())?)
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

//! `sroc export`: a robot in another tool's format. `sroc export mjcf` writes a MuJoCo model
//! (`sroc_io::mjcf`: bodies in sroc's joint frames, armature, damping, inertials,
//! torque-limited motors), so that MuJoCo can simulate the arm an sroc controller drives
//! (`examples/mujoco/`).

use crate::CliError;
use clap::{Args, Subcommand};
use sroc_io::mjcf::{to_mjcf, MjcfOptions, INTEGRATORS};
use std::path::PathBuf;

/// Arguments of `sroc export`.
#[derive(Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    format: Format,
}

#[derive(Subcommand)]
enum Format {
    /// MuJoCo MJCF: bodies in sroc's joint frames (qpos = q), joints with axis, range, armature
    /// (G² J_m) and damping, full inertials, torque-limited motors (ctrl = joint torque), sites
    /// `control_point` and `flange`; contacts disabled.
    Mjcf(MjcfArgs),
}

/// Arguments of `sroc export mjcf`.
#[derive(Args)]
pub struct MjcfArgs {
    #[command(flatten)]
    robot: crate::args::RobotArgs,
    /// Output file (`-`: standard output).
    #[arg(long)]
    out: PathBuf,
    /// MuJoCo time step (s).
    #[arg(long, default_value_t = 2e-4, allow_hyphen_values = true)]
    timestep: f64,
    /// MuJoCo integrator: RK4 (as sroc's plant), Euler, implicit or implicitfast.
    #[arg(long, default_value = "RK4")]
    integrator: String,
    /// Leave out the visual capsules between the joint origins.
    #[arg(long)]
    no_visual: bool,
}

/// Runs the command.
pub fn run(a: &ExportArgs) -> Result<(), CliError> {
    match &a.format {
        Format::Mjcf(m) => mjcf(m),
    }
}

fn mjcf(a: &MjcfArgs) -> Result<(), CliError> {
    if !(a.timestep.is_finite() && a.timestep > 0.0) {
        return Err(CliError::Input(format!("--timestep: expected a time step > 0 s, got {}", a.timestep)));
    }
    if !INTEGRATORS.contains(&a.integrator.as_str()) {
        return Err(CliError::Input(format!("--integrator: expected one of {}, got '{}'", INTEGRATORS.join(", "), a.integrator)));
    }
    let model = a.robot.load()?;
    let options = MjcfOptions { timestep: a.timestep, integrator: a.integrator.clone(), visual: !a.no_visual };
    let xml = to_mjcf(&model, &options).map_err(|e| CliError::Input(format!("--robot: {e}")))?;
    if a.out.as_os_str() == "-" {
        print!("{xml}");
        return Ok(());
    }
    std::fs::write(&a.out, xml).map_err(|e| CliError::Input(format!("--out: cannot write '{}': {e}", a.out.display())))
}

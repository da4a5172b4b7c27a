//! `sroc`: singularity-robust operational-space control from the command line.
//!
//! Exit codes: 0 success, 2 bad input (arguments, robot files, values), 1 any other failure.

mod args;
mod bench;
mod campaign;
mod demo;
mod demo_ur5;
mod discover;
mod export;
mod inspect;
mod map;
mod paper_variant;
mod plots;
mod robustness;
mod simulate;
mod singularities;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Singularity-robust operational-space control of serial manipulators.
#[derive(Parser)]
#[command(name = "sroc", version, about = "Singularity-robust operational-space control of serial manipulators (SI units, radians, joints numbered from 1; every command that prints numbers has --json; bad input exits with code 2)", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Kinematics and dynamics of a robot at one state: pose, Jacobian, det J, singular values,
    /// mass matrix, gravity and Coriolis torques.
    Inspect(inspect::InspectArgs),
    /// Singularity measures at one state: det J / manipulability / SVD, lost directions, null
    /// motions, and the declared catalog's regions, directions and numerical type test.
    Singularities(singularities::SingularitiesArgs),
    /// Heat map (PNG) of log10 |s| over two joints, with each declared singularity's exact locus
    /// and region boundary drawn over it; optional CSV of the samples.
    Map(map::MapArgs),
    /// Runs a scenario file (closed-loop simulation) and writes timeseries.csv, summary.json and
    /// plots (errors.png, joints.png, torques.png) to a directory.
    Simulate(simulate::SimulateArgs),
    /// The paper's experiment (Fig. 11): wrist-escape with sr-osc with and without null motion,
    /// osc-dls and osc, then every other controller; the same at the flange with x4 along base z
    /// (fig11-paper.png); a robustness table (small seeded campaigns); per-run outputs, fig11.png,
    /// comparison.png, joints.png, comparison.md, summary.json.
    #[command(about = demo::about(false), long_about = demo::about(true))]
    Demo(demo::DemoArgs),
    /// Monte-Carlo robustness campaign of a scenario: seeded perturbations of the plant and the
    /// sensors (noise, delay, masses, inertias, COM, friction), every controller under the same
    /// draws; writes campaign.json, campaign.md and campaign.png.
    Campaign(campaign::CampaignArgs),
    /// Times the kernels (fk, jacobian, rnea, crba, forward dynamics, a plant step) and one tick
    /// of each controller outside, inside each region, at a double singularity and in a blend
    /// band: min / median / max ns per call; ratios to the anchors (tools/anchors/) and
    /// callgrind instruction counts on request.
    Bench(bench::BenchArgs),
    /// Writes a robot in another tool's format: `sroc export mjcf` (MuJoCo).
    Export(export::ExportArgs),
    /// Finds a robot's singularity catalog automatically (closed-form factors, thresholds,
    /// singular frames, lost directions, associated joints, types, boundary flags) and writes it
    /// as a catalog file a robot file can include; Markdown or JSON report of the evidence.
    Discover(discover::DiscoverArgs),
    /// The discovered catalog in the closed loop: discovers the UR5's catalog, then runs the UR5
    /// scenarios (wrist crossing, elbow reach, shoulder crossing) with sr-osc on it, sr-osc on
    /// SVD regions and osc-dls; comparison.md, figures, summary.json.
    #[command(name = "demo-ur5")]
    DemoUr5(demo_ur5::DemoUr5Args),
}

/// A failure, classified by who must fix it.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input is wrong (exit code 2).
    #[error("{0}")]
    Input(String),
    /// Something else failed (exit code 1).
    #[error("{0}")]
    Other(String),
}

impl From<sroc::ModelError> for CliError {
    fn from(e: sroc::ModelError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<sroc::control::OptionsError> for CliError {
    fn from(e: sroc::control::OptionsError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<sroc_io::IoError> for CliError {
    fn from(e: sroc_io::IoError) -> Self {
        CliError::Input(e.to_string())
    }
}

fn main() -> ExitCode {
    // Die quietly, like other Unix tools, when stdout is closed early (`sroc ... | head`).
    // SAFETY: restoring the default disposition of SIGPIPE at start-up, before any other
    // thread exists, is what every C program gets by default.
    #[cfg(unix)]
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(&a),
        Command::Singularities(a) => singularities::run(&a),
        Command::Map(a) => map::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Demo(a) => demo::run(&a),
        Command::Campaign(a) => campaign::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Export(a) => export::run(&a),
        Command::Discover(a) => discover::run(&a),
        Command::DemoUr5(a) => demo_ur5::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(CliError::Other(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}

//! `sroc demo-ur5`: the discovered catalog in the closed loop. Discovers the UR5's singularity
//! catalog ([`sroc::discover`], default settings), writes it with a robot file that includes
//! it, and runs the UR5 scenarios (`ur5-wrist-crossing`, `ur5-elbow-reach`,
//! `ur5-shoulder-crossing`) with `sr-osc` on the discovered catalog, `sr-osc` on the SVD
//! regions (the UR5 of `robots/ur5.toml` has no catalog) and `osc-dls`.
//!
//! Writes `ur5.catalog.toml` and `robot/` (the URDF, the catalog and `ur5-discovered.toml`),
//! one folder per scenario with each run's `simulate` outputs, `<scenario>.png` (position and
//! orientation error of the three runs), `comparison.md` and `summary.json`.
//!
//! The scenarios are read from `scenarios/` in the current directory when they exist, else
//! from copies embedded in the binary; the robot files are always the embedded copies of
//! `robots/`, written to the output directory.

use crate::args;
use crate::discover::{catalog_text, Parallel};
use crate::plots::{self, Band, Figure, Line, Markers, Panel, YScale, PALETTE, REGION};
use crate::simulate::RunData;
use crate::CliError;
use clap::Args;
use indicatif::MultiProgress;
use rayon::prelude::*;
use serde_json::{json, Value};
use sroc::discover::{describe_direction, discover, frame_text, DiscoverOptions};
use sroc::model::SingularityType;
use sroc_sim::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `sroc demo-ur5`.
#[derive(Args)]
pub struct DemoUr5Args {
    /// Output directory (created if needed).
    #[arg(long, default_value = "out/demo-ur5")]
    out: PathBuf,
    /// Samples of the discovery (as `sroc discover --samples`).
    #[arg(long, default_value_t = 2000)]
    samples: usize,
    /// Seed of the discovery.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the catalog and every run's summary as JSON instead of the tables.
    #[arg(long)]
    json: bool,
}

/// The scenarios: name and embedded copy.
const SCENARIOS: [(&str, &str); 3] = [
    ("ur5-wrist-crossing", include_str!("../../../scenarios/ur5-wrist-crossing.toml")),
    ("ur5-elbow-reach", include_str!("../../../scenarios/ur5-elbow-reach.toml")),
    ("ur5-shoulder-crossing", include_str!("../../../scenarios/ur5-shoulder-crossing.toml")),
];
const URDF: &str = include_str!("../../../robots/ur5_robot.urdf");
const ROBOT: &str = include_str!("../../../robots/ur5.toml");

/// The runs: label, folder, controller, whether the robot carries the discovered catalog.
const RUNS: [(&str, &str, &str, bool); 3] = [
    ("sr-osc, discovered catalog", "sr-osc-discovered", "sr-osc", true),
    ("sr-osc, SVD regions", "sr-osc-svd-regions", "sr-osc", false),
    ("osc-dls", "osc-dls", "osc-dls", false),
];
const COLOURS: [plotters::prelude::RGBColor; 3] = [PALETTE[0], PALETTE[1], PALETTE[2]];

fn io_err(p: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |e| CliError::Other(format!("cannot write '{}': {e}", p.display()))
}

/// The scenario `name`: `scenarios/<name>.toml` if present, else the embedded copy.
fn load_scenario(name: &str, embedded: &str) -> Result<(Scenario, String), CliError> {
    let p = PathBuf::from(format!("scenarios/{name}.toml"));
    if p.is_file() {
        Ok((Scenario::load(&p)?, p.display().to_string()))
    } else {
        let origin = format!("embedded copy of scenarios/{name}.toml");
        Ok((Scenario::parse(embedded, &origin)?, origin))
    }
}

fn mm(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3}", 1e3 * x)
    } else {
        "n/a".into()
    }
}

fn mrad(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3}", 1e3 * x)
    } else {
        "n/a".into()
    }
}

/// One scenario's table.
fn table(runs: &[RunData]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| run | diverged | max / rms pos. err. [mm] | max / rms orient. err. [mrad] | final pos. / orient. err. [mm / mrad] | time in singular regions [s] | max joint speed [rad/s] | saturated ticks |"
    );
    let _ = writeln!(o, "|---|---|---:|---:|---:|---:|---:|---:|");
    for d in runs {
        let s = &d.summary;
        let _ = writeln!(
            o,
            "| {} | {} | {} / {} | {} / {} | {} / {} | {:.3} | {:.3} | {:.1}% |",
            d.label,
            if s.diverged { "**yes**" } else { "no" },
            mm(s.max_position_error_m),
            mm(s.rms_position_error_m),
            mrad(s.max_orientation_error_rad),
            mrad(s.rms_orientation_error_rad),
            mm(s.final_position_error_m),
            mrad(s.final_orientation_error_rad),
            s.time_in_region_s,
            s.max_joint_speed_rad_s,
            100.0 * s.saturated_fraction
        );
    }
    o
}

/// `a / b` as text.
fn ratio(a: f64, b: f64) -> String {
    if b > 0.0 && a.is_finite() {
        let r = a / b;
        if r >= 10.0 {
            format!("{r:.0}×")
        } else if r >= 0.01 {
            format!("{r:.2}×")
        } else {
            format!("{r:.1e}×")
        }
    } else {
        "n/a".into()
    }
}

/// A sentence comparing the discovered-catalog run with the SVD-regions run (ratios, no verdict).
fn verdict(runs: &[RunData]) -> String {
    let (d, s) = (&runs[0].summary, &runs[1].summary);
    format!(
        "Discovered catalog against SVD regions: largest position error {}, largest orientation error {}, final position error {} mm against {} mm, final orientation error {} mrad against {} mrad.",
        ratio(d.max_position_error_m, s.max_position_error_m),
        ratio(d.max_orientation_error_rad, s.max_orientation_error_rad),
        mm(d.final_position_error_m),
        mm(s.final_position_error_m),
        mrad(d.final_orientation_error_rad),
        mrad(s.final_orientation_error_rad),
    )
}

fn figure(name: &str, runs: &[RunData]) -> Figure {
    let mut pos = Panel::new("position error [mm]", YScale::FromZero);
    let mut ori = Panel::new("orientation error [mrad]", YScale::FromZero);
    pos.title = Some("position tracking error".into());
    ori.title = Some("orientation error".into());
    for p in [&mut pos, &mut ori] {
        p.bands.push(Band {
            label: Some(runs[0].region_label() + ", discovered catalog"),
            intervals: runs[0].region_intervals(),
            colour: REGION,
            alpha: 0.3,
        });
    }
    for (k, d) in runs.iter().enumerate() {
        let width = if k == 0 { 4 } else { 2 };
        pos.lines.push(Line { width, ..Line::new(d.label.clone(), d.series(|r| 1e3 * r.position_error), COLOURS[k]) });
        ori.lines.push(Line { width, ..Line::new(d.label.clone(), d.series(|r| 1e3 * r.orientation_error), COLOURS[k]) });
    }
    for p in [&mut pos, &mut ori] {
        p.markers.push(Markers { label: Some("region exit (discovered catalog)".into()), at: runs[0].exit_times(), colour: COLOURS[0] });
    }
    Figure {
        title: format!("{name}: sr-osc with the catalog found by `sroc discover` next to sr-osc on SVD regions and osc-dls"),
        subtitle: Some(format!(
            "largest errors with the discovered catalog: position {} those on SVD regions, orientation {}; shaded: the catalog's region",
            ratio(runs[0].summary.max_position_error_m, runs[1].summary.max_position_error_m),
            ratio(runs[0].summary.max_orientation_error_rad, runs[1].summary.max_orientation_error_rad)
        )),
        x_desc: "time [s]".into(),
        x_range: (0.0, runs.iter().map(|d| d.t_end()).fold(0.0, f64::max)),
        panels: vec![pos, ori],
        columns: 1,
        size: (1200, 950),
    }
}

/// Runs the command.
pub fn run(a: &DemoUr5Args) -> Result<(), CliError> {
    let start = Instant::now();
    if a.samples < 10 {
        return Err(CliError::Input(format!("--samples: expected at least 10, got {}", a.samples)));
    }
    std::fs::create_dir_all(a.out.join("robot"))
        .map_err(|e| CliError::Input(format!("--out: cannot create directory '{}': {e}", a.out.display())))?;
    // 1. Discover the catalog.
    let ur5 = sroc_io::resolve_robot("ur5")?;
    let opts = DiscoverOptions { samples: a.samples, seed: a.seed, ..DiscoverOptions::default() };
    let d = discover(&ur5, &opts, &Parallel).map_err(|e| CliError::Input(e.to_string()))?;
    let t_discover = start.elapsed().as_secs_f64();
    let catalog = catalog_text(&d, format!("sroc demo-ur5 (sroc discover --robot ur5 --samples {} --seed {})", a.samples, a.seed));
    let robot_dir = a.out.join("robot");
    for (name, text) in [
        ("ur5_robot.urdf", URDF.to_string()),
        ("ur5.catalog.toml", catalog.clone()),
        (
            "ur5-discovered.toml",
            format!(
                "# robots/ur5.toml with the catalog `sroc demo-ur5` discovered (ur5.catalog.toml).\n{}",
                ROBOT.replacen("name = \"ur5\"", "name = \"ur5-discovered\"\ninclude = \"ur5.catalog.toml\"", 1)
            ),
        ),
    ] {
        let p = robot_dir.join(name);
        std::fs::write(&p, text).map_err(io_err(&p))?;
    }
    let p = a.out.join("ur5.catalog.toml");
    std::fs::write(&p, &catalog).map_err(io_err(&p))?;
    let robot_file = robot_dir.join("ur5-discovered.toml");
    let robot_file = robot_file.canonicalize().unwrap_or(robot_file).display().to_string();
    // 2. The closed loop: every scenario × run, in parallel.
    let mut scenarios = Vec::new();
    for (name, embedded) in SCENARIOS {
        scenarios.push(load_scenario(name, embedded)?);
    }
    let jobs: Vec<(usize, usize)> = (0..scenarios.len()).flat_map(|s| (0..RUNS.len()).map(move |r| (s, r))).collect();
    let multi = MultiProgress::new();
    let results: Vec<RunData> = jobs
        .par_iter()
        .map(|&(si, ri)| {
            let (label, folder, controller, discovered) = RUNS[ri];
            let mut s = scenarios[si].0.clone();
            s.robot = if discovered { robot_file.clone() } else { "ur5".into() };
            let sim = s.build(Some(controller))?;
            let dir = a.out.join(&s.name).join(folder);
            let mut data = RunData::run(label, &s, sim, Some(&dir), Some(multi.clone()))?;
            data.extra.insert("run".into(), json!(folder));
            data.write(&dir)?;
            Ok(data)
        })
        .collect::<Result<_, CliError>>()?;
    let by_scenario: Vec<&[RunData]> = results.chunks(RUNS.len()).collect();
    by_scenario.par_iter().zip(&scenarios).try_for_each(|(runs, (s, _))| {
        let p = a.out.join(format!("{}.png", s.name));
        plots::draw(&p, &figure(&s.name, runs)).map_err(|e| CliError::Other(format!("cannot draw '{}': {e}", p.display())))
    })?;
    // 3. Report.
    let mut md = String::new();
    let _ = writeln!(md, "# The UR5 with the singularity catalog `sroc discover` finds\n");
    let _ = writeln!(
        md,
        "Discovered in {t_discover:.2} s ({} samples, seed {}; `ur5.catalog.toml`), {} of {} fresh locus points explained:\n",
        a.samples, a.seed, d.coverage.explained, d.coverage.points
    );
    let _ =
        writeln!(md, "| name | factor s(q) | s0 | frame | lost direction | joint | type | boundary |\n|---|---|---:|---|---|---|---|---|");
    for f in &d.singularities {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | q{} | {} | {} |",
            f.decl.name,
            f.factor.description,
            f.decl.threshold,
            frame_text(f.decl.frame),
            describe_direction(&f.decl.direction, f.decl.frame),
            f.decl.associated_joint + 1,
            if f.decl.kind == SingularityType::I { "I" } else { "II" },
            if f.decl.boundary { "yes" } else { "no" }
        );
    }
    for (runs, (s, source)) in by_scenario.iter().zip(&scenarios) {
        let desc = s.description.split_whitespace().collect::<Vec<_>>().join(" ");
        let _ = writeln!(md, "\n## {} ({source})\n\n{desc}\n", s.name);
        md.push_str(&table(runs));
        let _ = writeln!(md, "\n{} Figure: `{}.png`.", verdict(runs), s.name);
    }
    let _ = writeln!(
        md,
        "\nErrors are those of the simulated robot against the reference (position of tool0, orientation as the rotation angle). \
         \"Time in singular regions\" counts the discovered catalog's regions (|s_k| ≤ s0_k) for the first run, the SVD region (σ_min ≤ σ0) for the others, as the controllers see them."
    );
    let p = a.out.join("comparison.md");
    std::fs::write(&p, &md).map_err(io_err(&p))?;
    let mut all = serde_json::Map::new();
    all.insert("discovery_seconds".into(), json!(t_discover));
    all.insert(
        "catalog".into(),
        json!(d
            .singularities
            .iter()
            .map(|f| json!({
                "name": f.decl.name, "factor": f.factor.description, "threshold": f.decl.threshold,
                "frame": frame_text(f.decl.frame), "direction": describe_direction(&f.decl.direction, f.decl.frame),
                "associated_joint": f.decl.associated_joint + 1, "type": if f.decl.kind == SingularityType::I { "I" } else { "II" },
                "boundary": f.decl.boundary,
            }))
            .collect::<Vec<_>>()),
    );
    for (runs, (s, _)) in by_scenario.iter().zip(&scenarios) {
        let mut m = serde_json::Map::new();
        for (r, (_, folder, _, _)) in runs.iter().zip(RUNS) {
            m.insert(folder.to_string(), r.summary_json());
        }
        all.insert(s.name.clone(), Value::Object(m));
    }
    let all = Value::Object(all);
    let p = a.out.join("summary.json");
    std::fs::write(&p, serde_json::to_string_pretty(&all).map_err(|e| CliError::Other(e.to_string()))? + "\n").map_err(io_err(&p))?;
    if a.json {
        return args::print_json(&all);
    }
    print!("{md}");
    println!(
        "\nwrote {}/{{ur5.catalog.toml, robot/, comparison.md, summary.json, <scenario>.png, <scenario>/<run>/}} in {:.2} s",
        a.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

//! `sroc demo`: the paper's experiment (§8, Fig. 10–11). Runs the `wrist-escape` scenario with
//! the paper's comparison — `sr-osc` (null motion on), `sr-osc-no-null` (the same with null
//! motion off), `osc-dls` and plain `osc` — and the other controllers (`sr-osc-svd`, `sr-rmrc`,
//! `dls-rmrc`) in parallel, writes each run's `simulate` outputs to a
//! subfolder, and compares them: `fig11.png` (the paper's figure), `comparison.png` (every run),
//! `joints.png` (the wrist joints q4, q5, q6), `comparison.md` (table and findings, generated
//! from the numbers) and `summary.json` (every run's summary, keyed by run).
//!
//! Two sections follow (issue 9): the paper's experiment as the paper ran it, with the control
//! point at the flange and x4 along base z (`crate::paper_variant`: `fig11-paper.png`, base-y
//! position error and δΦ_z, and a table beside the wrist-centre runs; `paper_variant` in
//! `summary.json`), and a robustness table, nominal against perturbed per controller, from small
//! seeded campaigns (`crate::robustness`; `robustness` in `summary.json`).
//!
//! The scenario is read from `scenarios/wrist-escape.toml` in the current directory when it
//! exists, else from a copy embedded in the binary. All runs use the scenario's options
//! (gains, rates, plant); only the controller name and, for the two `sr-osc` runs, the
//! `null_motion` switch are overridden.

use crate::args;
use crate::plots::{self, Band, Figure, Line, Markers, Panel, YScale, PALETTE, REGION};
use crate::simulate::{opt, RunData};
use crate::{paper_variant, robustness, CliError};
use clap::Args;
use indicatif::MultiProgress;
use plotters::prelude::RGBColor;
use rayon::prelude::*;
use serde_json::{json, Value};
use sroc_sim::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `sroc demo`.
#[derive(Args)]
pub struct DemoArgs {
    /// Output directory (created if needed).
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    /// Print the runs' summaries (JSON keyed by run) instead of the comparison table.
    #[arg(long)]
    json: bool,
}

/// Where the scenario is looked up, relative to the current directory.
const SCENARIO_PATH: &str = "scenarios/wrist-escape.toml";
/// Fallback copy.
const EMBEDDED: &str = include_str!("../../../scenarios/wrist-escape.toml");
/// The paper's comparison (§8), first in the table.
const PAPER_RUNS: [&str; 4] = ["sr-osc", "sr-osc-no-null", "osc-dls", "osc"];
/// Line colours of the runs, in table order (the paper's four, then the registry's others).
const COLOURS: [RGBColor; 7] = [PALETTE[0], PALETTE[1], PALETTE[2], PALETTE[4], PALETTE[3], PALETTE[5], PALETTE[6]];

/// The runs, in table order: the paper's comparison, then every other registered controller.
pub fn runs() -> Vec<&'static str> {
    let mut v = PAPER_RUNS.to_vec();
    v.extend(sroc::control::names().filter(|n| !PAPER_RUNS.contains(n)));
    v
}

/// The command's help (`long`: naming the runs and the outputs): the runs, counted from the
/// registry.
pub fn about(long: bool) -> String {
    let r = runs();
    let (paper, others) = r.split_at(PAPER_RUNS.len());
    if !long {
        return format!(
            "The paper's experiment (Fig. 11): {} runs of wrist-escape, the paper's 4 then every other controller; the same at the flange; a robustness table",
            r.len()
        );
    }
    format!(
        "The paper's experiment (Fig. 11): {} runs of wrist-escape, the paper's 4 ({}) then every other controller ({}); \
         the paper's experiment as it ran, at the flange with x4 along base z (fig11-paper.png); a robustness table from small seeded campaigns, \
         nominal against perturbed; per-run outputs, fig11.png, comparison.png, joints.png, comparison.md, summary.json",
        r.len(),
        paper.join(", "),
        others.join(", ")
    )
}

/// Loads the scenario; returns it and a description of where it came from.
fn load_scenario() -> Result<(Scenario, String), CliError> {
    let p = Path::new(SCENARIO_PATH);
    if p.is_file() {
        Ok((Scenario::load(p)?, SCENARIO_PATH.to_string()))
    } else {
        let origin = format!("embedded copy of {SCENARIO_PATH}");
        Ok((Scenario::parse(EMBEDDED, &origin)?, origin))
    }
}

/// Builds and runs one of [`runs`], streaming its CSV into `dir` and writing its other outputs
/// there.
fn run_one(scenario: &Scenario, run: &str, dir: &Path, multi: &MultiProgress) -> Result<RunData, CliError> {
    let mut s = scenario.clone();
    let controller = match run {
        "sr-osc" => {
            s.controller.null_motion = Some("on".into());
            "sr-osc"
        }
        "sr-osc-no-null" => {
            s.controller.null_motion = Some("off".into());
            "sr-osc"
        }
        other => other,
    };
    let sim = s.build(Some(controller))?;
    let mut data = RunData::run(run, &s, sim, Some(dir), Some(multi.clone()))?;
    data.extra.insert("run".into(), json!(run));
    data.write(dir)?;
    Ok(data)
}

/// `Σ_j (path length − |net displacement|)` over the joints `js` (0-based): the back-and-forth
/// motion of those joints (rad). `None` if the robot has fewer joints.
fn excess_travel(d: &RunData, js: &[usize]) -> Option<f64> {
    if js.iter().any(|&j| j >= d.dof) || d.ticks == 0 {
        return None;
    }
    Some(js.iter().map(|&j| d.travel[j].path - (d.travel[j].last - d.travel[j].first).abs()).sum())
}

/// Largest `|q̇_j|` over the joints `js` (rad/s).
fn peak_speed(d: &RunData, js: &[usize]) -> Option<f64> {
    if js.iter().any(|&j| j >= d.dof) || d.ticks == 0 {
        return None;
    }
    Some(js.iter().map(|&j| d.travel[j].peak_speed).fold(0.0, f64::max))
}

/// Wrist joints q4, q6 (0-based 3, 5).
const WRIST: [usize; 2] = [3, 5];

fn fmt(v: Option<f64>, digits: usize) -> String {
    match v {
        None => "n/a".into(),
        Some(x) if !x.is_finite() => "n/a".into(),
        Some(x) if x != 0.0 && (x.abs() < 10f64.powi(-(digits as i32)) || x.abs() >= 1e6) => format!("{x:.2e}"),
        Some(x) => format!("{x:.digits$}"),
    }
}

/// The markdown table.
fn table(runs: &[RunData]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| run | diverged | max pos. err. [mm] | max orient. err. [deg] | err. at region exit [mm / deg] | peak ang. accel. 100 ms after exit [rad/s²] | time in region [s] | hold drift [rad] | q4+q6 excess travel [rad] | peak abs q̇4, q̇6 [rad/s] | max abs τ per joint [N·m] |"
    );
    let _ = writeln!(o, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for d in runs {
        let s = &d.summary;
        let exit = match (s.exit_error_m, s.exit_error_rad) {
            (Some(p), Some(r)) => format!("{} / {}", fmt(Some(1e3 * p), 4), fmt(Some(r.to_degrees()), 4)),
            _ => "never left".into(),
        };
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            d.label,
            if s.diverged { "**yes**" } else { "no" },
            fmt(Some(1e3 * s.max_position_error_m), 4),
            fmt(Some(s.max_orientation_error_rad.to_degrees()), 4),
            exit,
            fmt(s.exit_peak_angular_accel_rad_s2, 3),
            fmt(Some(s.time_in_region_s), 3),
            fmt(s.hold_drift_rad, 3),
            fmt(excess_travel(d, &WRIST), 3),
            fmt(peak_speed(d, &WRIST), 3),
            s.max_abs_torque_nm.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")
        );
    }
    o
}

/// `without / with` when both are known and finite.
fn ratio(without: Option<f64>, with: Option<f64>) -> Option<f64> {
    match (without, with) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && b > 0.0 => Some(a / b),
        (Some(a), Some(b)) if a.is_finite() && b == 0.0 && a > 0.0 => Some(f64::INFINITY),
        _ => None,
    }
}

/// A verdict on a "null motion makes it smaller" claim from the ratio no-null / with-null.
/// Returns the text and whether it supports the claim.
fn verdict(r: Option<f64>) -> (String, bool) {
    match r {
        None => ("so the two runs cannot be compared on this measure".into(), false),
        Some(r) if r.is_infinite() => ("null motion removes it entirely, as the paper claims".into(), true),
        Some(r) if r >= 1.5 => (
            format!("null motion reduces it {}-fold, as the paper claims", if r >= 10.0 { ratio_text(Some(r)) } else { format!("{r:.1}") }),
            true,
        ),
        Some(r) if r >= 1.1 => {
            (format!("null motion reduces it by {:.0}%, a modest effect in the direction the paper claims", 100.0 * (1.0 - 1.0 / r)), true)
        }
        Some(r) if r > 1.0 / 1.1 => ("there is no appreciable difference, so this claim is not reproduced here".into(), false),
        Some(_) => ("null motion makes it larger, contrary to the paper's claim".into(), false),
    }
}

fn ratio_text(r: Option<f64>) -> String {
    match r {
        Some(r) if r.is_finite() && r >= 100.0 => format!("{r:.0}"),
        Some(r) if r.is_finite() && r >= 10.0 => format!("{r:.1}"),
        Some(r) if r.is_finite() => format!("{r:.2}"),
        Some(_) => "unbounded (a ratio to zero)".into(),
        None => "n/a".into(),
    }
}

/// One compared measure: `(without, with)` null motion, display scale and unit.
struct Measure {
    without: Option<f64>,
    with: Option<f64>,
    scale: f64,
    unit: &'static str,
    digits: usize,
}

impl Measure {
    fn new(without: Option<f64>, with: Option<f64>, scale: f64, unit: &'static str, digits: usize) -> Self {
        Measure { without, with, scale, unit, digits }
    }
    fn ratio(&self) -> Option<f64> {
        ratio(self.without, self.with)
    }
    /// `A without against B with it (ratio R: verdict)`; returns whether it supports the claim.
    fn text(&self) -> (String, bool) {
        let (v, ok) = verdict(self.ratio());
        let f = |x: Option<f64>| opt(x.map(|x| x * self.scale), self.unit, self.digits);
        (
            format!(
                "{} without null motion against {} with it (ratio sr-osc-no-null / sr-osc = {}: {v})",
                f(self.without),
                f(self.with),
                ratio_text(self.ratio())
            ),
            ok,
        )
    }
}

/// The findings: what the paper claims and whether the numbers show it (generated from the
/// numbers), then a sentence per baseline.
fn findings(runs: &[RunData]) -> String {
    let get = |name: &str| runs.iter().find(|d| d.label == name);
    let (Some(w), Some(n)) = (get("sr-osc"), get("sr-osc-no-null")) else {
        return "The sr-osc runs are missing, so no comparison is possible.".into();
    };
    let (ws, ns) = (&w.summary, &n.summary);
    let deg = 180.0 / std::f64::consts::PI;
    let mut o = String::new();
    o.push_str(
        "The paper (§8, Fig. 11) claims that SR-OSC's null-motion compensation reduces the orientation error that builds up while the arm is inside the singular region, \
         removes the jerk when the arm leaves it, and removes the spurious self-motion of q4 and q6 (drifting in opposite directions) at wrist lock. ",
    );
    if ws.diverged || ns.diverged {
        let which: Vec<&str> = [(ws.diverged, "sr-osc"), (ns.diverged, "sr-osc-no-null")].iter().filter(|x| x.0).map(|x| x.1).collect();
        let _ = write!(o, "Note that {} diverged, so its numbers cover only the ticks before the divergence. ", which.join(" and "));
    }
    let max_ori = Measure::new(Some(ns.max_orientation_error_rad), Some(ws.max_orientation_error_rad), deg, "°", 3);
    let exit_ori = Measure::new(ns.exit_error_rad, ws.exit_error_rad, deg, "°", 3);
    let jerk = Measure::new(ns.exit_peak_angular_accel_rad_s2, ws.exit_peak_angular_accel_rad_s2, 1.0, "rad/s²", 3);
    let travel = Measure::new(excess_travel(n, &WRIST), excess_travel(w, &WRIST), 1.0, "rad", 3);
    let speed = Measure::new(peak_speed(n, &WRIST), peak_speed(w, &WRIST), 1.0, "rad/s", 2);
    let (t1, a) = max_ori.text();
    let (t2, b) = exit_ori.text();
    let (t3, c) = jerk.text();
    let (t4, d) = travel.text();
    let (t5, e) = speed.text();
    let _ = write!(o, "The largest orientation error is {t1}, and the orientation error at the region exit {t2}. ");
    let _ = write!(o, "The peak angular acceleration of the control point in the 100 ms after the exit (the exit jerk) is {t3}. ");
    let _ = write!(o, "For the wrist, the back-and-forth travel of q4 and q6 (path length minus net displacement, summed) is {t4}, and their peak speed {t5}");
    if travel.ratio().is_some_and(|r| r < 1.0 / 1.1) {
        o.push_str("; so here the opposite q4/q6 motion inside the region comes with the null motion rather than being removed by it");
    }
    o.push_str(". ");
    if let (Some(hw), Some(hn)) = (ws.hold_drift_rad, ns.hold_drift_rad) {
        if hw.max(hn) < 1e-6 {
            let _ = write!(o, "Neither run drifts in the final hold ({} and {}), so the noise-free simulation does not show the spurious drift the paper saw on the real robot. ", opt(Some(hw), "rad", 3), opt(Some(hn), "rad", 3));
        } else {
            let _ = write!(
                o,
                "In the final hold the joints drift by up to {} with null motion and {} without. ",
                opt(Some(hw), "rad", 3),
                opt(Some(hn), "rad", 3)
            );
        }
    }
    let support = [a, b, c, d, e].iter().filter(|x| **x).count();
    let _ = write!(o, "Overall, {support} of these 5 measures support the paper's claims.");
    // Baselines.
    let mut base = String::new();
    for d in runs.iter().filter(|d| d.label != "sr-osc" && d.label != "sr-osc-no-null") {
        let s = &d.summary;
        let head = if s.diverged {
            format!("{} diverged ({}) and", d.label, s.diagnosis.as_deref().unwrap_or("unknown cause"))
        } else {
            d.label.clone()
        };
        if s.region_exits == 0 && s.time_in_region_s > 0.0 {
            let _ = write!(
                base,
                "{head} never leaves the singular region ({:.2} s inside) and ends with {} / {} of error. ",
                s.time_in_region_s,
                opt(Some(1e3 * s.final_position_error_m), "mm", 2),
                opt(Some(s.final_orientation_error_rad.to_degrees()), "°", 2)
            );
        } else {
            let _ = write!(
                base,
                "{head} reaches a largest error of {} / {} ({} / {} times sr-osc's) and leaves the region with a peak angular acceleration of {}. ",
                opt(Some(1e3 * s.max_position_error_m), "mm", 3),
                opt(Some(s.max_orientation_error_rad.to_degrees()), "°", 3),
                ratio_text(ratio(Some(s.max_position_error_m), Some(ws.max_position_error_m))),
                ratio_text(ratio(Some(s.max_orientation_error_rad), Some(ws.max_orientation_error_rad))),
                opt(s.exit_peak_angular_accel_rad_s2, "rad/s²", 3)
            );
        }
    }
    if !base.is_empty() {
        let _ = write!(o, "\n\nBaselines: {}", base.trim_end());
    }
    o
}

fn markdown(scenario: &Scenario, source: &str, runs: &[RunData]) -> String {
    let mut o = String::new();
    let desc = scenario.description.split_whitespace().collect::<Vec<_>>().join(" ");
    let robot = runs.first().map_or("?", |d| d.robot.as_str());
    let dt = runs.first().map_or(0.0, |d| d.control_dt);
    let _ = writeln!(o, "# {}: sr-osc with and without null motion, osc-dls, osc, and the other controllers\n", scenario.name);
    let _ = writeln!(o, "Scenario `{}` ({source}), robot {robot}, control period {} ms. {desc}\n", scenario.name, 1e3 * dt);
    o.push_str(&table(runs));
    let _ = writeln!(
        o,
        "\nErrors are those of the simulated robot against the reference (position at the control point, orientation as the rotation angle between actual and desired). \
         \"Err. at region exit\" is taken at the first tick outside the singular region; the acceleration is that of the control point. \
         \"Hold drift\" is the largest joint displacement over the second half of the final hold. \
         \"q4+q6 excess travel\" is, summed over joints 4 and 6, the path length minus the net displacement: the back-and-forth wrist motion.\n"
    );
    let _ = writeln!(o, "## What the paper claims and what these runs show\n");
    let _ = writeln!(o, "{}\n", findings(runs));
    let _ = writeln!(o, "Figures: `fig11.png` (the paper's Fig. 11: sr-osc with and without null motion), `comparison.png` (every run, log scale), `joints.png` (q4, q5, q6).");
    let _ = writeln!(
        o,
        "Per-run outputs (timeseries.csv, summary.json, errors.png, joints.png, torques.png): {}.",
        runs.iter().map(|r| format!("`{}/`", r.label)).collect::<Vec<_>>().join(", ")
    );
    o
}

fn band(d: &RunData, label: String, alpha: f64) -> Band {
    Band { label: Some(label), intervals: d.region_intervals(), colour: REGION, alpha }
}

fn exit_markers(d: &RunData, colour: RGBColor, label: Option<String>) -> Markers {
    Markers { label, at: d.exit_times(), colour }
}

fn t_end(runs: &[&RunData]) -> f64 {
    runs.iter().map(|d| d.t_end()).fold(0.0, f64::max)
}

/// The paper's Fig. 11: position and orientation error, with and without null motion.
fn fig11(scenario: &str, w: &RunData, n: &RunData) -> Figure {
    let mut pos = Panel::new("position error [mm]", YScale::FromZero);
    let mut ori = Panel::new("orientation error [deg]", YScale::FromZero);
    let both = |a: f64, b: f64, unit: &str, k: f64| {
        format!("max {} with null motion, {} without", opt(Some(k * a), unit, 4), opt(Some(k * b), unit, 4))
    };
    let (ws, ns) = (&w.summary, &n.summary);
    pos.title =
        Some(format!("position tracking error (base frame): {}", both(ws.max_position_error_m, ns.max_position_error_m, "mm", 1e3)));
    ori.title = Some(format!(
        "orientation error: {}",
        both(ws.max_orientation_error_rad, ns.max_orientation_error_rad, "°", 180.0 / std::f64::consts::PI)
    ));
    for p in [&mut pos, &mut ori] {
        p.bands.push(band(n, "singular region, null motion off".into(), 0.18));
        p.bands.push(band(w, "singular region, with null motion".into(), 0.35));
    }
    // The with-null line is drawn wider underneath, so it stays visible where the two coincide.
    for (d, c, what, width) in [(w, COLOURS[0], "sr-osc with null motion", 4), (n, COLOURS[1], "sr-osc, null motion off", 2)] {
        pos.lines.push(Line { width, ..Line::new(what, d.series(|r| 1e3 * r.position_error), c) });
        ori.lines.push(Line { width, ..Line::new(what, d.series(|r| r.orientation_error.to_degrees()), c) });
        for p in [&mut pos, &mut ori] {
            p.markers.push(exit_markers(
                d,
                c,
                Some(format!("region exit ({})", if d.label == "sr-osc" { "with null" } else { "null off" })),
            ));
        }
    }
    let r = |a: f64, b: f64| if b > 0.0 { format!("{:.1}×", a / b) } else { "n/a".into() };
    Figure {
        title: format!("{scenario}: SR-OSC with vs without null-motion compensation (cf. paper Fig. 11)"),
        subtitle: Some(format!(
            "robot {}, start in wrist lock; without null motion the max orientation error is {} and the error at exit {} that with it; dashed: region exit",
            w.robot,
            r(ns.max_orientation_error_rad, ws.max_orientation_error_rad),
            match (ns.exit_error_rad, ws.exit_error_rad) {
                (Some(a), Some(b)) => r(a, b),
                _ => "n/a".into(),
            }
        )),
        x_desc: "time [s]".into(),
        x_range: (0.0, t_end(&[w, n])),
        panels: vec![pos, ori],
        columns: 1,
        size: (1200, 950),
    }
}

/// All runs, log scale (plain osc's error is orders of magnitude larger).
fn comparison(scenario: &str, runs: &[RunData]) -> Figure {
    let mut pos = Panel::new("position error [mm], log scale", YScale::Log { decades: 6.0 });
    let mut ori = Panel::new("orientation error [deg], log scale", YScale::Log { decades: 6.0 });
    pos.title = Some("position tracking error".into());
    ori.title = Some("orientation error".into());
    let reference = runs.iter().find(|d| d.label == "sr-osc");
    for p in [&mut pos, &mut ori] {
        if let Some(w) = reference {
            p.bands.push(band(w, "singular region (sr-osc run)".into(), 0.25));
        }
    }
    for (k, d) in runs.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let label = if d.summary.diverged { format!("{} (DIVERGED)", d.label) } else { d.label.clone() };
        let width = if k == 0 { 4 } else { 2 };
        pos.lines.push(Line { width, ..Line::new(label.clone(), d.series(|r| 1e3 * r.position_error), c) });
        ori.lines.push(Line { width, ..Line::new(label, d.series(|r| r.orientation_error.to_degrees()), c) });
        for p in [&mut pos, &mut ori] {
            p.markers.push(exit_markers(d, c, None));
        }
    }
    let all: Vec<&RunData> = runs.iter().collect();
    Figure {
        title: format!("{scenario}: tracking errors of every controller"),
        subtitle: Some(
            "values below the axis are drawn on it; dashed verticals: each run's region exit, in its colour; sr-osc drawn wide underneath"
                .into(),
        ),
        x_desc: "time [s]".into(),
        x_range: (0.0, t_end(&all)),
        panels: vec![pos, ori],
        columns: 1,
        size: (1200, 950),
    }
}

/// Wrist joints of the two sr-osc runs.
fn joints(scenario: &str, w: &RunData, n: &RunData) -> Figure {
    let mut panels = Vec::new();
    for j in [3usize, 4, 5].into_iter().filter(|&j| j < w.dof) {
        let mut p = Panel::new(format!("q{} [rad]", j + 1), YScale::Auto);
        p.title = Some(format!("joint {}", j + 1));
        p.bands.push(band(n, "singular region, null motion off".into(), 0.18));
        p.bands.push(band(w, "singular region, with null motion".into(), 0.35));
        p.lines.push(Line { width: 4, ..Line::new("sr-osc with null motion", w.series(|r| r.q[j]), COLOURS[0]) });
        p.lines.push(Line::new("sr-osc, null motion off", n.series(|r| r.q[j]), COLOURS[1]));
        panels.push(p);
    }
    let rows = panels.len().max(1) as u32;
    Figure {
        title: format!("{scenario}: wrist joints q4, q5, q6, SR-OSC with vs without null motion"),
        subtitle: Some(format!(
            "at wrist lock (q5 = 0) axes 4 and 6 coincide; peak |dq4/dt|, |dq6/dt|: {} with null motion, {} without",
            opt(peak_speed(w, &WRIST), "rad/s", 2),
            opt(peak_speed(n, &WRIST), "rad/s", 2)
        )),
        x_desc: "time [s]".into(),
        x_range: (0.0, t_end(&[w, n])),
        panels,
        columns: 1,
        size: (1200, 140 + 330 * rows),
    }
}

/// Runs the command.
pub fn run(a: &DemoArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let (scenario, source) = load_scenario()?;
    std::fs::create_dir_all(&a.out).map_err(|e| CliError::Input(format!("--out: cannot create directory '{}': {e}", a.out.display())))?;
    // Simulate and write each run's outputs, in parallel.
    let multi = MultiProgress::new();
    let runs: Vec<RunData> = runs().par_iter().map(|r| run_one(&scenario, r, &a.out.join(r), &multi)).collect::<Result<_, CliError>>()?;
    let (w, n) = (&runs[0], &runs[1]);
    // Issue 9: the paper's experiment at the flange, and the robustness campaigns.
    let (variant, robust) = rayon::join(|| paper_variant::run(&scenario), || robustness::run(&scenario));
    let (variant, robust) = (variant?, robust?);
    let mut figures = vec![
        ("fig11.png", fig11(&scenario.name, w, n)),
        ("comparison.png", comparison(&scenario.name, &runs)),
        ("joints.png", joints(&scenario.name, w, n)),
    ];
    if let Some(f) = paper_variant::figure(&variant) {
        figures.push(("fig11-paper.png", f));
    }
    figures.par_iter().try_for_each(|(name, fig)| {
        let p = a.out.join(name);
        plots::draw(&p, fig).map_err(|e| CliError::Other(format!("cannot draw '{}': {e}", p.display())))
    })?;
    let io = |p: PathBuf| move |e: std::io::Error| CliError::Other(format!("cannot write '{}': {e}", p.display()));
    let extra = format!("\n{}\n{}", paper_variant::markdown(&variant), robustness::markdown(&robust));
    let md = markdown(&scenario, &source, &runs) + &extra;
    std::fs::write(a.out.join("comparison.md"), &md).map_err(io(a.out.join("comparison.md")))?;
    let mut all = serde_json::Map::new();
    for d in &runs {
        all.insert(d.label.clone(), d.summary_json());
    }
    all.insert("paper_variant".into(), paper_variant::json(&variant));
    all.insert("robustness".into(), robustness::json(&robust)?);
    let all = Value::Object(all);
    let text = serde_json::to_string_pretty(&all).map_err(|e| CliError::Other(e.to_string()))?;
    std::fs::write(a.out.join("summary.json"), text + "\n").map_err(io(a.out.join("summary.json")))?;
    if a.json {
        return args::print_json(&all);
    }
    println!(
        "scenario {} ({source}), {} runs, the flange variant and the robustness campaigns in {:.2} s\n",
        scenario.name,
        runs.len(),
        start.elapsed().as_secs_f64()
    );
    for d in runs.iter().filter(|d| d.summary.diverged) {
        println!("DIVERGED: {}: {}", d.label, d.summary.diagnosis.as_deref().unwrap_or("unknown cause"));
    }
    print!("{}", table(&runs));
    println!("\n{}\n", findings(&runs));
    println!("{extra}");
    println!(
        "wrote {}/{{fig11.png, fig11-paper.png, comparison.png, joints.png, comparison.md, summary.json}} and {}",
        a.out.display(),
        runs.iter().map(|r| format!("{}/", r.label)).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_follow_the_ratio() {
        assert!(verdict(Some(3.0)).1);
        assert!(verdict(Some(1.2)).1);
        assert!(!verdict(Some(1.0)).1);
        assert!(!verdict(Some(0.5)).1);
        assert!(!verdict(None).1);
        assert_eq!(ratio(Some(2.0), Some(0.0)), Some(f64::INFINITY));
        assert_eq!(ratio(None, Some(1.0)), None);
    }

    #[test]
    fn embedded_scenario_parses_and_builds() {
        let s = Scenario::parse(EMBEDDED, "embedded").unwrap();
        for r in runs() {
            let mut c = s.clone();
            c.controller.null_motion = Some("off".into());
            c.build(Some(if r.starts_with("sr-osc") { "sr-osc" } else { r })).unwrap();
        }
    }
}

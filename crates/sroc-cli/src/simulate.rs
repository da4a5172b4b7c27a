//! `sroc simulate`: runs a scenario file and writes its time series (CSV), summary (JSON) and
//! plots (PNG) to a directory.
//!
//! Outputs, all in `--out DIR`:
//! - `timeseries.csv`: one row per control tick (see [`CSV_DOC`]);
//! - `summary.json`: the run's metrics plus `scenario` and `robot`;
//! - `errors.png`, `joints.png`, `torques.png`.
//!
//! A run that diverges is not an error: the outputs cover the ticks up to the divergence and the
//! text (and `diverged` / `diagnosis` in the JSON) says why.

use crate::args;
use crate::plots::{self, Band, Figure, Line, Markers, Panel, YScale, PALETTE, REGION};
use crate::CliError;
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use nalgebra::{Rotation3, UnitQuaternion};
use plotters::prelude::RGBColor;
use serde_json::{json, Value};
use sroc::control::Health;
use sroc::model::JointKind;
use sroc::spatial::Mat3;
use sroc_sim::{Decimated, Record, RecordSink, Scenario, ScenarioError, SimError, Simulation, Summary};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Column layout of `timeseries.csv` (documented in `--help`).
pub const CSV_DOC: &str = "t [s]; q1..qn [rad]; qd1..qdn [rad/s]; tau1..taun [N m] (applied, after saturation); \
x,y,z and xd,yd,zd: actual and desired control-point position [m, base frame]; \
quat_w,quat_x,quat_y,quat_z and quat_d_w,quat_d_x,quat_d_y,quat_d_z: actual and desired orientation as unit quaternions (w >= 0, base frame); \
position_error_m; orientation_error_rad; region_<name>: 1 while that catalog singularity is active; in_region; task_rank; \
health (ok, ill-conditioned, singular); linear_accel [m/s^2]; angular_accel [rad/s^2] (control-point acceleration norms)";

/// Arguments of `sroc simulate`.
#[derive(Args)]
#[command(after_help = format!("timeseries.csv columns: {CSV_DOC}"))]
pub struct SimulateArgs {
    /// Scenario file (TOML), e.g. scenarios/wrist-escape.toml.
    scenario: PathBuf,
    /// Run this controller instead of the scenario's, with the scenario's options.
    #[arg(long, long_help = crate::args::controller_help())]
    controller: Option<String>,
    /// Output directory (created if needed).
    #[arg(long, required_unless_present = "check")]
    out: Option<PathBuf>,
    /// Print the summary JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Only validate the scenario and say what the run would take (control ticks, plant steps,
    /// timeseries.csv rows and size), without simulating or writing anything.
    #[arg(long)]
    check: bool,
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Most records kept for the plots: every tick of a run up to this many, evenly thinned beyond
/// (the metrics and the CSV always see every tick).
pub const PLOT_POINTS: usize = 20_000;
/// Most rows `timeseries.csv` may have (about 1.6 GB for a 6-joint arm); a longer run must set
/// `[outputs] decimate` or `timeseries = false`.
pub const MAX_CSV_ROWS: usize = 2_000_000;
/// Average size of a CSV value with its comma (measured on the shipped scenarios).
const BYTES_PER_VALUE: f64 = 20.5;
/// Above this estimated size the CSV is announced on stderr before the run.
const CSV_NOTE_BYTES: f64 = 100e6;
/// Wall time after which a run shows a progress bar (on a terminal).
const PROGRESS_AFTER: Duration = Duration::from_secs(2);

/// Travel of one joint over the whole run (for the demo's wrist measures).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointTravel {
    /// Position at the first tick.
    pub first: f64,
    /// Position at the last tick.
    pub last: f64,
    /// `Σ |q(k+1) − q(k)|` over the ticks.
    pub path: f64,
    /// Largest `|q̇|`.
    pub peak_speed: f64,
}

/// A finished run with what is needed to write its outputs.
pub struct RunData {
    /// Name of the run in titles (the controller, or e.g. `sr-osc-no-null`).
    pub label: String,
    /// Scenario name.
    pub scenario: String,
    /// Robot name.
    pub robot: String,
    /// Joints.
    pub dof: usize,
    /// Prismatic joints present (units of `q` are then mixed).
    pub prismatic: bool,
    /// Catalog singularity names, by catalog index.
    pub region_names: Vec<String>,
    /// Torque limits per joint (may be infinite).
    pub torque_limits: Vec<f64>,
    /// Whether some joint has a finite velocity limit.
    pub velocity_limited: bool,
    /// Control period (s).
    pub control_dt: f64,
    /// The records for the plots: every tick up to [`PLOT_POINTS`], evenly thinned beyond, always
    /// ending with the last tick.
    pub records: Vec<Record>,
    /// Ticks between kept records (1: all kept).
    pub stride: usize,
    /// Ticks simulated.
    pub ticks: usize,
    /// Whether each catalog singularity was active at some tick.
    pub visited: Vec<bool>,
    /// Travel of each joint.
    pub travel: Vec<JointTravel>,
    /// Rows written to `timeseries.csv` (`None`: not written).
    pub csv_rows: Option<usize>,
    /// Metrics.
    pub summary: Summary,
    /// Extra fields for `summary.json` (after `scenario` and `robot`).
    pub extra: serde_json::Map<String, Value>,
    /// The scenario's `[outputs]`.
    pub outputs: sroc_sim::scenario::Outputs,
}

fn sim_error(origin: &str, e: SimError) -> CliError {
    match e {
        SimError::Invalid { .. } => CliError::Input(format!("{origin}: {e}")),
        SimError::Sink(e) => CliError::Other(e.to_string()),
    }
}

/// A progress bar on stderr for a run that takes longer than [`PROGRESS_AFTER`] (hidden when
/// stderr is not a terminal); several runs share one display through a [`MultiProgress`].
pub struct Progress {
    label: String,
    multi: Option<MultiProgress>,
    start: Instant,
    total: u64,
    seen: u64,
    bar: Option<ProgressBar>,
}

impl Progress {
    /// Progress of the run `label`, drawn with the other runs of `multi` if given.
    pub fn new(label: &str, multi: Option<MultiProgress>) -> Progress {
        Progress { label: label.to_string(), multi, start: Instant::now(), total: 0, seen: 0, bar: None }
    }
    fn tick(&mut self) {
        self.seen += 1;
        if self.seen % 1024 != 0 {
            return;
        }
        match &self.bar {
            Some(bar) => bar.set_position(self.seen),
            None if self.start.elapsed() >= PROGRESS_AFTER => {
                let bar = ProgressBar::new(self.total);
                if let Ok(style) =
                    ProgressStyle::with_template("{prefix} {bar:40.cyan/blue} {pos}/{len} ticks, {elapsed} elapsed, eta {eta}")
                {
                    bar.set_style(style.progress_chars("##-"));
                }
                bar.set_prefix(format!("simulate {}", self.label));
                let bar = match &self.multi {
                    Some(m) => m.add(bar),
                    None => bar,
                };
                bar.set_position(self.seen);
                self.bar = Some(bar);
            }
            None => {}
        }
    }
    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// Writes `timeseries.csv` row by row as the run proceeds (every `decimate`-th tick).
struct CsvWriter {
    path: PathBuf,
    dof: usize,
    region_names: Vec<String>,
    decimate: usize,
    w: Option<std::io::BufWriter<std::fs::File>>,
    seen: usize,
    rows: usize,
    row: String,
}

impl CsvWriter {
    fn context(&self) -> impl Fn(std::io::Error) -> std::io::Error + '_ {
        move |e| std::io::Error::new(e.kind(), format!("cannot write '{}': {e}", self.path.display()))
    }
    fn header(&self) -> String {
        let n = self.dof;
        let mut head = vec!["t".to_string()];
        for p in ["q", "qd", "tau"] {
            head.extend((1..=n).map(|i| format!("{p}{i}")));
        }
        head.extend(["x", "y", "z", "xd", "yd", "zd"].map(String::from));
        head.extend(["quat_w", "quat_x", "quat_y", "quat_z", "quat_d_w", "quat_d_x", "quat_d_y", "quat_d_z"].map(String::from));
        head.extend(["position_error_m", "orientation_error_rad"].map(String::from));
        head.extend(self.region_names.iter().map(|s| format!("region_{s}")));
        head.extend(["in_region", "task_rank", "health", "linear_accel", "angular_accel"].map(String::from));
        head.join(",")
    }
}

impl RecordSink for CsvWriter {
    fn begin(&mut self, _: &sroc_sim::Timing) -> std::io::Result<()> {
        let f = std::fs::File::create(&self.path).map_err(self.context())?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
        writeln!(w, "{}", self.header()).map_err(self.context())?;
        self.w = Some(w);
        Ok(())
    }
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        use std::fmt::Write as _;
        let k = self.seen;
        self.seen += 1;
        if k % self.decimate != 0 {
            return Ok(());
        }
        let n = self.dof;
        let row = &mut self.row;
        row.clear();
        let _ = write!(row, "{}", r.t);
        for v in [&r.q, &r.qd, &r.tau] {
            for i in 0..n {
                let _ = write!(row, ",{}", v[i]);
            }
        }
        for v in [&r.position, &r.position_desired] {
            let _ = write!(row, ",{},{},{}", v.x, v.y, v.z);
        }
        for m in [&r.rotation, &r.rotation_desired] {
            let q = quaternion(m);
            let _ = write!(row, ",{},{},{},{}", q[0], q[1], q[2], q[3]);
        }
        let _ = write!(row, ",{},{}", r.position_error, r.orientation_error);
        for k in 0..self.region_names.len() {
            let _ = write!(row, ",{}", r.active[k] as u8);
        }
        let health = match r.health {
            Health::Ok => "ok",
            Health::IllConditioned => "ill-conditioned",
            Health::Singular => "singular",
        };
        let _ = write!(row, ",{},{},{},{},{}", r.in_region as u8, r.task_rank, health, r.linear_accel, r.angular_accel);
        self.rows += 1;
        let path = &self.path;
        match &mut self.w {
            Some(w) => {
                writeln!(w, "{}", self.row).map_err(|e| std::io::Error::new(e.kind(), format!("cannot write '{}': {e}", path.display())))
            }
            None => Ok(()),
        }
    }
    fn finish(&mut self) -> std::io::Result<()> {
        let path = self.path.clone();
        match &mut self.w {
            Some(w) => w.flush().map_err(|e| std::io::Error::new(e.kind(), format!("cannot write '{}': {e}", path.display()))),
            None => Ok(()),
        }
    }
}

/// What `sroc simulate` and the demo do with each record: the CSV (optional), the plot series,
/// the visited regions, the joints' travel and the progress bar.
struct RunSink {
    csv: Option<CsvWriter>,
    plot: Decimated,
    visited: Vec<bool>,
    travel: Vec<JointTravel>,
    started: bool,
    progress: Progress,
}

impl RecordSink for RunSink {
    fn begin(&mut self, timing: &sroc_sim::Timing) -> std::io::Result<()> {
        self.progress.total = timing.ticks as u64 + 1;
        match &mut self.csv {
            Some(c) => c.begin(timing),
            None => Ok(()),
        }
    }
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        if let Some(c) = &mut self.csv {
            c.record(r)?;
        }
        self.plot.record(r)?;
        for (k, v) in self.visited.iter_mut().enumerate() {
            *v |= r.active[k];
        }
        for (j, t) in self.travel.iter_mut().enumerate() {
            if self.started {
                t.path += (r.q[j] - t.last).abs();
            } else {
                t.first = r.q[j];
            }
            t.last = r.q[j];
            t.peak_speed = t.peak_speed.max(r.qd[j].abs());
        }
        self.started = true;
        self.progress.tick();
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.progress.finish();
        match &mut self.csv {
            Some(c) => c.finish(),
            None => Ok(()),
        }
    }
}

/// `12.3 MB`, `1.6 GB`.
fn bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}

/// What a run would take: its step counts, the CSV rows and an estimate of the CSV size.
pub struct Plan {
    /// Step counts.
    pub timing: sroc_sim::Timing,
    /// CSV rows (`None`: no CSV).
    pub csv_rows: Option<usize>,
    /// Estimated CSV size (bytes).
    pub csv_bytes: f64,
}

impl Plan {
    /// Validates `sim` and `outputs`: the run's bounds, and at most [`MAX_CSV_ROWS`] CSV rows.
    pub fn new(origin: &str, sim: &Simulation, outputs: &sroc_sim::scenario::Outputs) -> Result<Plan, CliError> {
        let timing = sim.validate().map_err(|e| sim_error(origin, e))?;
        let columns = (1 + 3 * sim.model.dof() + 21 + sim.model.singularities().len()) as f64;
        let decimate = outputs.decimate.max(1);
        let rows = timing.ticks / decimate + 1;
        if outputs.timeseries && rows > MAX_CSV_ROWS {
            let need = (timing.ticks + 1).div_ceil(MAX_CSV_ROWS);
            return Err(CliError::Input(format!(
                "{origin}: outputs.decimate: timeseries.csv would have {rows} rows (about {}) with decimate = {decimate}; \
                 at most {MAX_CSV_ROWS} rows: set [outputs] decimate = {need} or more, or timeseries = false",
                bytes(rows as f64 * columns * BYTES_PER_VALUE)
            )));
        }
        Ok(Plan { timing, csv_rows: outputs.timeseries.then_some(rows), csv_bytes: rows as f64 * columns * BYTES_PER_VALUE })
    }
}

impl RunData {
    /// Runs `sim` to completion (or divergence), streaming `timeseries.csv` into `out` (created
    /// if needed) when given and the scenario asks for it; `multi` shares the progress display
    /// between parallel runs.
    pub fn run(
        label: &str,
        scenario: &Scenario,
        mut sim: Simulation,
        out: Option<&Path>,
        multi: Option<MultiProgress>,
    ) -> Result<RunData, CliError> {
        let plan = Plan::new(&scenario.origin, &sim, &scenario.outputs)?;
        let model = &sim.model;
        let region_names: Vec<String> = model.singularities().iter().map(|d| d.name.clone()).collect();
        let csv = match (out, plan.csv_rows) {
            (Some(dir), Some(rows)) => {
                create_dir(dir)?;
                if plan.csv_bytes > CSV_NOTE_BYTES {
                    eprintln!(
                        "note: {label}: timeseries.csv will have {rows} rows (about {}); [outputs] decimate or timeseries = false make it smaller",
                        bytes(plan.csv_bytes)
                    );
                }
                Some(CsvWriter {
                    path: dir.join("timeseries.csv"),
                    dof: model.dof(),
                    region_names: region_names.clone(),
                    decimate: scenario.outputs.decimate.max(1),
                    w: None,
                    seen: 0,
                    rows: 0,
                    row: String::new(),
                })
            }
            _ => None,
        };
        let mut sink = RunSink {
            csv,
            plot: Decimated::new(PLOT_POINTS),
            visited: vec![false; region_names.len()],
            travel: vec![JointTravel::default(); model.dof()],
            started: false,
            progress: Progress::new(label, multi),
        };
        let summary = sroc_sim::simulate_streamed(&mut sim, &mut sink).map_err(|e| sim_error(&scenario.origin, e))?;
        let model = &sim.model;
        let stride = sink.plot.stride();
        let ticks = sink.plot.seen();
        Ok(RunData {
            label: label.to_string(),
            scenario: scenario.name.clone(),
            robot: model.name().to_string(),
            dof: model.dof(),
            prismatic: model.joints().iter().any(|j| j.kind == JointKind::Prismatic),
            region_names,
            torque_limits: model.joints().iter().map(|j| j.limits.torque).collect(),
            velocity_limited: model.joints().iter().any(|j| j.limits.velocity.is_finite()),
            control_dt: sim.control_dt,
            outputs: scenario.outputs.clone(),
            csv_rows: sink.csv.as_ref().map(|c| c.rows),
            records: sink.plot.into_records(),
            stride,
            ticks,
            visited: sink.visited,
            travel: sink.travel,
            summary,
            extra: serde_json::Map::new(),
        })
    }

    /// `summary.json`: the summary's fields, then `scenario`, `robot` and the extras.
    pub fn summary_json(&self) -> Value {
        let mut v = serde_json::to_value(&self.summary).unwrap_or_else(|_| json!({}));
        if let Value::Object(m) = &mut v {
            m.insert("scenario".into(), json!(self.scenario));
            m.insert("robot".into(), json!(self.robot));
            for (k, x) in &self.extra {
                m.insert(k.clone(), x.clone());
            }
        }
        v
    }

    /// Times of the records.
    pub fn times(&self) -> Vec<f64> {
        self.records.iter().map(|r| r.t).collect()
    }

    /// In-region flags of the records.
    pub fn in_region(&self) -> Vec<bool> {
        self.records.iter().map(|r| r.in_region).collect()
    }

    /// Singular-region intervals `[t_in, t_out]` (at the resolution of the plot records).
    pub fn region_intervals(&self) -> Vec<(f64, f64)> {
        plots::intervals(&self.times(), &self.in_region())
    }

    /// Region exit times (at the resolution of the plot records).
    pub fn exit_times(&self) -> Vec<f64> {
        plots::exits(&self.times(), &self.in_region())
    }

    /// Names of the catalog singularities active at some tick.
    pub fn regions_visited(&self) -> Vec<&str> {
        self.region_names.iter().zip(&self.visited).filter(|(_, v)| **v).map(|(n, _)| n.as_str()).collect()
    }

    /// Legend text of the shaded region.
    pub fn region_label(&self) -> String {
        let v = self.regions_visited();
        if v.is_empty() {
            "singular region (never entered)".into()
        } else {
            format!("singular region ({})", v.join(", "))
        }
    }

    /// Last simulated time (s), at least one control period.
    pub fn t_end(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.t).max(self.control_dt)
    }

    /// `(t, f(record))` points.
    pub fn series(&self, f: impl Fn(&Record) -> f64) -> Vec<(f64, f64)> {
        self.records.iter().map(|r| (r.t, f(r))).collect()
    }

    /// Writes `summary.json` and the plots into `dir` (created if needed; `timeseries.csv` was
    /// written during the run). Refuses to write a summary with a non-finite number.
    pub fn write(&self, dir: &Path) -> Result<(), CliError> {
        create_dir(dir)?;
        let file = |name: &str| dir.join(name);
        let io = |p: PathBuf| move |e: std::io::Error| CliError::Other(format!("cannot write '{}': {e}", p.display()));
        if let Some(field) = self.summary.non_finite() {
            return Err(CliError::Other(format!("internal error: the summary's {field} is not finite; summary.json not written")));
        }
        let text = serde_json::to_string_pretty(&self.summary_json()).map_err(|e| CliError::Other(e.to_string()))?;
        std::fs::write(file("summary.json"), text + "\n").map_err(io(file("summary.json")))?;
        let draw = |name: &str, fig: Figure| {
            plots::draw(&file(name), &fig).map_err(|e| CliError::Other(format!("cannot draw '{}': {e}", file(name).display())))
        };
        if self.outputs.plots {
            draw("errors.png", self.errors_figure())?;
            draw("joints.png", self.joints_figure())?;
            draw("torques.png", self.torques_figure())?;
        }
        Ok(())
    }

    fn title(&self, what: &str) -> String {
        let div = if self.summary.diverged { " — DIVERGED" } else { "" };
        format!("{}: {what}, {}{div}", self.scenario, self.label)
    }

    fn subtitle(&self, extra: &str) -> String {
        let d = match &self.summary.diagnosis {
            Some(d) => format!("; {d}"),
            None => String::new(),
        };
        let thinned = if self.stride > 1 { format!("; 1 tick in {} plotted", self.stride) } else { String::new() };
        format!("robot {}; shaded: {}{extra}{thinned}{d}", self.robot, self.region_label())
    }

    fn region_band(&self) -> Band {
        Band { label: Some(self.region_label()), intervals: self.region_intervals(), colour: REGION, alpha: 0.25 }
    }

    fn exit_markers(&self) -> Markers {
        Markers { label: Some("region exit".into()), at: self.exit_times(), colour: RGBColor(90, 90, 90) }
    }

    fn errors_figure(&self) -> Figure {
        let mut pos = Panel::new("position error [mm]", YScale::FromZero);
        pos.lines.push(Line::new("|p_d − p|", self.series(|r| 1e3 * r.position_error), PALETTE[0]));
        let mut ori = Panel::new("orientation error [deg]", YScale::FromZero);
        ori.lines.push(Line::new("angle(R_d Rᵀ)", self.series(|r| r.orientation_error.to_degrees()), PALETTE[1]));
        for p in [&mut pos, &mut ori] {
            p.bands.push(self.region_band());
            p.markers.push(self.exit_markers());
        }
        pos.title = Some(format!(
            "max {:.4} mm, at exit {}",
            1e3 * self.summary.max_position_error_m,
            opt(self.summary.exit_error_m.map(|x| 1e3 * x), "mm", 4)
        ));
        ori.title = Some(format!(
            "max {:.4}°, at exit {}",
            self.summary.max_orientation_error_rad.to_degrees(),
            opt(self.summary.exit_error_rad.map(f64::to_degrees), "°", 4)
        ));
        Figure {
            title: self.title("tracking errors"),
            subtitle: Some(self.subtitle("; dashed: region exit")),
            x_desc: "time [s]".into(),
            x_range: (0.0, self.t_end()),
            panels: vec![pos, ori],
            columns: 1,
            size: (1200, 900),
        }
    }

    fn joints_figure(&self) -> Figure {
        let unit = if self.prismatic { "rad or m" } else { "rad" };
        let mut p = Panel::new(format!("joint position [{unit}]"), YScale::Auto);
        for i in 0..self.dof {
            p.lines.push(Line::new(format!("q{}", i + 1), self.series(|r| r.q[i]), PALETTE[i % PALETTE.len()]));
        }
        p.bands.push(self.region_band());
        Figure {
            title: self.title("joint positions"),
            subtitle: Some(self.subtitle("")),
            x_desc: "time [s]".into(),
            x_range: (0.0, self.t_end()),
            panels: vec![p],
            columns: 1,
            size: (1200, 700),
        }
    }

    fn torques_figure(&self) -> Figure {
        let t_end = self.t_end();
        let mut panels = Vec::new();
        for i in 0..self.dof {
            let lim = self.torque_limits[i];
            let peak = self.summary.max_abs_torque_nm.get(i).copied().unwrap_or(0.0);
            let scale = if lim.is_finite() { YScale::Fixed(-1.15 * lim.max(peak), 1.15 * lim.max(peak)) } else { YScale::Auto };
            let unit = if self.prismatic { "N·m or N" } else { "N·m" };
            let mut p = Panel::new(format!("τ{} [{unit}]", i + 1), scale);
            p.title = Some(if lim.is_finite() {
                format!("joint {}: max |τ| {peak:.2} of {lim:.1} {unit} ({:.0}%)", i + 1, 100.0 * peak / lim)
            } else {
                format!("joint {}: max |τ| {peak:.2} {unit} (no limit)", i + 1)
            });
            p.bands.push(Band { label: None, ..self.region_band() });
            // No legend: the title names the joint and the subtitle explains the dashed limits.
            p.lines.push(Line { label: None, ..Line::new("", self.series(|r| r.tau[i]), PALETTE[i % PALETTE.len()]) });
            if lim.is_finite() {
                for s in [1.0, -1.0] {
                    p.lines.push(Line {
                        label: None,
                        points: vec![(0.0, s * lim), (t_end, s * lim)],
                        colour: RGBColor(60, 60, 60),
                        width: 1,
                        dashed: true,
                    });
                }
            }
            panels.push(p);
        }
        let columns = if self.dof > 4 { 3 } else { self.dof.clamp(1, 2) };
        let rows = self.dof.div_ceil(columns) as u32;
        Figure {
            title: self.title("joint torques (applied, after saturation)"),
            subtitle: Some(self.subtitle("; dashed: torque limits ±τ_max")),
            x_desc: "time [s]".into(),
            x_range: (0.0, t_end),
            panels,
            columns,
            size: (1500, 120 + 380 * rows),
        }
    }

    /// The human-readable summary.
    pub fn text(&self) -> String {
        let s = &self.summary;
        let mut o = String::new();
        use std::fmt::Write as _;
        if s.diverged {
            let _ = writeln!(o, "DIVERGED: {}", s.diagnosis.as_deref().unwrap_or("unknown cause"));
        }
        let _ = writeln!(
            o,
            "scenario {} (robot {}), controller {}: {:.3} s simulated, {} ticks",
            self.scenario, self.robot, self.label, s.duration_s, self.ticks
        );
        let _ = writeln!(
            o,
            "  position error     max {:.4} mm, rms {:.4} mm, final {:.4} mm",
            1e3 * s.max_position_error_m,
            1e3 * s.rms_position_error_m,
            1e3 * s.final_position_error_m
        );
        let _ = writeln!(
            o,
            "  orientation error  max {:.4} deg, rms {:.4} deg, final {:.4} deg",
            s.max_orientation_error_rad.to_degrees(),
            s.rms_orientation_error_rad.to_degrees(),
            s.final_orientation_error_rad.to_degrees()
        );
        let visited = self.regions_visited();
        let _ = writeln!(
            o,
            "  singular region    {:.3} s inside ({}), {} exit(s)",
            s.time_in_region_s,
            if visited.is_empty() { "none".to_string() } else { visited.join(", ") },
            s.region_exits
        );
        if s.region_exits > 0 {
            let _ = writeln!(
                o,
                "  at region exit     error {} / {}; peak accel in the 100 ms after: {} linear, {} angular",
                opt(s.exit_error_m.map(|x| 1e3 * x), "mm", 4),
                opt(s.exit_error_rad.map(f64::to_degrees), "deg", 4),
                opt(s.exit_peak_accel_m_s2, "m/s²", 3),
                opt(s.exit_peak_angular_accel_rad_s2, "rad/s²", 3)
            );
        }
        let _ = writeln!(o, "  hold drift         {}", opt(s.hold_drift_rad, "rad", 3));
        let _ = writeln!(
            o,
            "  max |tau|          [{}] N·m",
            s.max_abs_torque_nm.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")
        );
        let _ = writeln!(o, "  saturated ticks    {:.1}%", 100.0 * s.saturated_fraction);
        if let Some(f) = &s.coulomb_estimate_nm {
            let _ = writeln!(o, "  Coulomb estimate   [{}] N·m", f.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "));
        }
        if self.velocity_limited {
            let _ = writeln!(
                o,
                "  max joint speed    {:.3} rad/s (up to {:.0}% of a joint's velocity limit)",
                s.max_joint_speed_rad_s,
                100.0 * s.max_speed_ratio
            );
        } else {
            let _ = writeln!(o, "  max joint speed    {:.3} rad/s (no velocity limits)", s.max_joint_speed_rad_s);
        }
        if s.joint_limit_violations > 0 {
            let _ = writeln!(
                o,
                "  position limits    exceeded at {} tick(s), by up to {:.4} rad",
                s.joint_limit_violations, s.max_limit_excess_rad
            );
        } else {
            let _ = writeln!(o, "  position limits    respected");
        }
        let _ = write!(o, "  unhealthy ticks    {}", s.unhealthy_ticks);
        o
    }
}

/// Creates the output directory (an input error if it cannot be made: `--out` names it).
fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Input(format!("--out: cannot create directory '{}': {e}", dir.display())))
}

/// `12.3456 mm`, or `n/a` for `None`.
pub fn opt(v: Option<f64>, unit: &str, digits: usize) -> String {
    let sep = if unit == "°" { "" } else { " " };
    match v {
        Some(x) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) => format!("{x:.2e}{sep}{unit}"),
        Some(x) => format!("{x:.digits$}{sep}{unit}"),
        None => "n/a".into(),
    }
}

/// A unit quaternion `[w, x, y, z]` with `w ≥ 0`.
pub fn quaternion(m: &Mat3) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// Runs the command.
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    let scenario = Scenario::load(&a.scenario)?;
    let sim = scenario.build(a.controller.as_deref())?;
    let label = sim.controller.name().to_string();
    if a.check {
        let plan = Plan::new(&scenario.origin, &sim, &scenario.outputs)?;
        let t = plan.timing;
        let v = json!({
            "scenario": scenario.name,
            "controller": label,
            "duration_s": sim.duration,
            "control_ticks": t.ticks + 1,
            "plant_steps": t.plant_steps(),
            "substeps": t.substeps,
            "timeseries_rows": plan.csv_rows,
            "timeseries_bytes_estimate": plan.csv_rows.map(|_| plan.csv_bytes.round()),
        });
        if a.json {
            return args::print_json(&v);
        }
        println!(
            "{}: valid; {} control ticks ({} plant steps, {} per tick) over {} s with {label}",
            scenario.origin,
            t.ticks + 1,
            t.plant_steps(),
            t.substeps,
            sim.duration
        );
        match plan.csv_rows {
            Some(rows) => println!("timeseries.csv: {rows} rows, about {}", bytes(plan.csv_bytes)),
            None => println!("timeseries.csv: not written ([outputs] timeseries = false)"),
        }
        return Ok(());
    }
    let out = a.out.as_deref().ok_or_else(|| CliError::Input("--out: required (the output directory), unless --check".into()))?;
    let data = RunData::run(&label, &scenario, sim, Some(out), None)?;
    data.write(out)?;
    if a.json {
        return args::print_json(&data.summary_json());
    }
    println!("{}", data.text());
    let o = &data.outputs;
    let mut files = vec!["summary.json".to_string()];
    if let Some(rows) = data.csv_rows {
        files.insert(0, format!("timeseries.csv ({rows} rows)"));
    }
    if o.plots {
        files.extend(["errors.png", "joints.png", "torques.png"].map(String::from));
    }
    println!("wrote {}/{{{}}}", out.display(), files.join(", "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_of_rotation() {
        let r = *Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.5).matrix();
        let q = quaternion(&r);
        assert!((q[0] - 0.25f64.cos()).abs() < 1e-12 && (q[1] - 0.25f64.sin()).abs() < 1e-12);
        let q = quaternion(&Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 3.0).matrix().clone_owned());
        assert!(q[0] >= 0.0);
    }
}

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
use nalgebra::{Rotation3, UnitQuaternion};
use plotters::prelude::RGBColor;
use serde_json::{json, Value};
use sroc::control::Health;
use sroc::model::JointKind;
use sroc::spatial::Mat3;
use sroc_sim::{Record, Scenario, ScenarioError, SimError, Simulation, Summary};
use std::io::Write;
use std::path::{Path, PathBuf};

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
    #[arg(long)]
    out: PathBuf,
    /// Print the summary JSON instead of text.
    #[arg(long)]
    json: bool,
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Input(e.to_string())
    }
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
    /// Control period (s).
    pub control_dt: f64,
    /// Per-tick records.
    pub records: Vec<Record>,
    /// Metrics.
    pub summary: Summary,
    /// Extra fields for `summary.json` (after `scenario` and `robot`).
    pub extra: serde_json::Map<String, Value>,
    /// The scenario's `[outputs]`.
    pub outputs: sroc_sim::scenario::Outputs,
}

fn sim_error(origin: &str, e: SimError) -> CliError {
    CliError::Input(format!("{origin}: {e}"))
}

impl RunData {
    /// Runs `sim` to completion (or divergence).
    pub fn run(label: &str, scenario: &Scenario, mut sim: Simulation) -> Result<RunData, CliError> {
        let (records, summary) = sroc_sim::simulate(&mut sim).map_err(|e| sim_error(&scenario.origin, e))?;
        let model = &sim.model;
        Ok(RunData {
            label: label.to_string(),
            scenario: scenario.name.clone(),
            robot: model.name().to_string(),
            dof: model.dof(),
            prismatic: model.joints().iter().any(|j| j.kind == JointKind::Prismatic),
            region_names: model.singularities().iter().map(|d| d.name.clone()).collect(),
            torque_limits: model.joints().iter().map(|j| j.limits.torque).collect(),
            control_dt: sim.control_dt,
            outputs: scenario.outputs.clone(),
            records,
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

    /// Singular-region intervals `[t_in, t_out]`.
    pub fn region_intervals(&self) -> Vec<(f64, f64)> {
        plots::intervals(&self.times(), &self.in_region())
    }

    /// Region exit times.
    pub fn exit_times(&self) -> Vec<f64> {
        plots::exits(&self.times(), &self.in_region())
    }

    /// Names of the catalog singularities active at some tick.
    pub fn regions_visited(&self) -> Vec<&str> {
        self.region_names.iter().enumerate().filter(|(k, _)| self.records.iter().any(|r| r.active[*k])).map(|(_, n)| n.as_str()).collect()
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

    /// Writes every output into `dir` (created if needed).
    pub fn write(&self, dir: &Path) -> Result<(), CliError> {
        std::fs::create_dir_all(dir).map_err(|e| CliError::Input(format!("--out: cannot create directory '{}': {e}", dir.display())))?;
        let file = |name: &str| dir.join(name);
        let io = |p: PathBuf| move |e: std::io::Error| CliError::Other(format!("cannot write '{}': {e}", p.display()));
        if self.outputs.timeseries {
            self.write_csv(&file("timeseries.csv")).map_err(io(file("timeseries.csv")))?;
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

    fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let n = self.dof;
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut head = vec!["t".to_string()];
        for p in ["q", "qd", "tau"] {
            head.extend((1..=n).map(|i| format!("{p}{i}")));
        }
        head.extend(["x", "y", "z", "xd", "yd", "zd"].map(String::from));
        head.extend(["quat_w", "quat_x", "quat_y", "quat_z", "quat_d_w", "quat_d_x", "quat_d_y", "quat_d_z"].map(String::from));
        head.extend(["position_error_m", "orientation_error_rad"].map(String::from));
        head.extend(self.region_names.iter().map(|s| format!("region_{s}")));
        head.extend(["in_region", "task_rank", "health", "linear_accel", "angular_accel"].map(String::from));
        writeln!(w, "{}", head.join(","))?;
        let mut row = String::new();
        for r in self.records.iter().step_by(self.outputs.decimate.max(1)) {
            use std::fmt::Write as _;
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
            writeln!(w, "{row}")?;
        }
        w.flush()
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
        format!("robot {}; shaded: {}{extra}{d}", self.robot, self.region_label())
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
            self.scenario,
            self.robot,
            self.label,
            s.duration_s,
            self.records.len()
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
        let _ = writeln!(o, "  max joint speed    {:.3} rad/s", s.max_joint_speed_rad_s);
        let _ = write!(o, "  unhealthy ticks    {}", s.unhealthy_ticks);
        o
    }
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
    let data = RunData::run(&label, &scenario, sim)?;
    data.write(&a.out)?;
    if a.json {
        return args::print_json(&data.summary_json());
    }
    println!("{}", data.text());
    let o = &data.outputs;
    let mut files = vec!["summary.json"];
    if o.timeseries {
        files.insert(0, "timeseries.csv");
    }
    if o.plots {
        files.extend(["errors.png", "joints.png", "torques.png"]);
    }
    println!("wrote {}/{{{}}}", a.out.display(), files.join(", "));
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

//! The paper's experiment as the paper ran it (§8; issue 9, item 6), beside the wrist-centre
//! version: `scenarios/wrist-escape-flange.toml`, the AKB PUMA with its control point at the
//! flange (`robots/puma560-flange.toml`), started in a wrist lock whose x4 points along base z,
//! moving 150 mm along −x4 and 15° about x4. `fig11-paper.png` draws what Fig. 11 draws: the
//! position error along base y (top) and `δΦ_z`, the eq. 25 component about base z (bottom), with
//! and without null motion; the markdown section compares both control points.
//!
//! Each run is simulated here from the scenario (not from the demo's per-run outputs), so the
//! signed components are computed from every tick's pose.

use crate::plots::{Band, Figure, Line, Markers, Panel, YScale, PALETTE, REGION};
use crate::simulate::opt;
use crate::CliError;
use rayon::prelude::*;
use serde_json::{json, Value};
use sroc::kinematics::forward_kinematics;
use sroc::model::FrameId;
use sroc::spatial::{orientation_error, Vec3};
use sroc_sim::{simulate, Record, Scenario, Summary};
use std::fmt::Write as _;
use std::path::Path;

/// Where the flange scenario is looked up, relative to the current directory.
const SCENARIO_PATH: &str = "scenarios/wrist-escape-flange.toml";
/// Fallback copy (its robot, `puma560-flange`, is built in by name).
const EMBEDDED: &str = include_str!("../../../scenarios/wrist-escape-flange.toml");
/// The runs of each scenario: `(label, controller, null motion off)`.
const RUNS: [(&str, &str, bool); 3] = [("sr-osc", "sr-osc", false), ("sr-osc-no-null", "sr-osc", true), ("osc-dls", "osc-dls", false)];

/// One run, reduced to what Fig. 11 plots.
pub struct PaperRun {
    /// `sr-osc`, `sr-osc-no-null` or `osc-dls`.
    pub label: &'static str,
    /// The run's summary.
    pub summary: Summary,
    /// Tick times (s).
    pub t: Vec<f64>,
    /// Signed position error `p_d − p` along base x, y, z (m).
    pub e: Vec<[f64; 3]>,
    /// `δΦ` (eq. 25), base frame (rad).
    pub dphi: Vec<[f64; 3]>,
    /// `δΦ · x4`, x4 taken at the start (the lost direction there; base z at the flange start).
    pub dphi_x4: Vec<f64>,
    /// In a singular region.
    pub in_region: Vec<bool>,
}

impl PaperRun {
    fn new(label: &'static str, records: &[Record], summary: Summary, x4: &Vec3) -> Self {
        let e = records.iter().map(|r| (r.position_desired - r.position).into()).collect();
        let d: Vec<Vec3> = records.iter().map(|r| orientation_error(&r.rotation, &r.rotation_desired)).collect();
        PaperRun {
            label,
            summary,
            t: records.iter().map(|r| r.t).collect(),
            e,
            dphi: d.iter().map(|d| (*d).into()).collect(),
            dphi_x4: d.iter().map(|d| d.dot(x4)).collect(),
            in_region: records.iter().map(|r| r.in_region).collect(),
        }
    }
    /// Largest `|δΦ · x4|` (rad).
    pub fn peak_dphi_x4(&self) -> f64 {
        self.dphi_x4.iter().map(|d| d.abs()).fold(0.0, f64::max)
    }
    /// Largest `|p_d − p|` along base axis `k` (m).
    pub fn peak_e(&self, k: usize) -> f64 {
        self.e.iter().map(|e| e[k].abs()).fold(0.0, f64::max)
    }
    /// Largest `|δΦ_z|` (rad).
    pub fn peak_dphi_z(&self) -> f64 {
        self.dphi.iter().map(|d| d[2].abs()).fold(0.0, f64::max)
    }
    /// `|δΦ_z|` at the first tick outside the region after the first exit (rad).
    pub fn exit_dphi_z(&self) -> Option<f64> {
        (1..self.t.len()).find(|&i| self.in_region[i - 1] && !self.in_region[i]).map(|i| self.dphi[i][2].abs())
    }
    fn intervals(&self) -> Vec<(f64, f64)> {
        crate::plots::intervals(&self.t, &self.in_region)
    }
    fn exits(&self) -> Vec<f64> {
        crate::plots::exits(&self.t, &self.in_region)
    }
    fn series(&self, f: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
        (0..self.t.len()).map(|i| (self.t[i], f(i))).collect()
    }
}

/// Both experiments: the wrist-centre one (the demo's scenario) and the flange one.
pub struct PaperVariant {
    /// The flange scenario.
    pub flange: Scenario,
    /// Where it came from.
    pub source: String,
    /// Its runs, in [`RUNS`] order.
    pub flange_runs: Vec<PaperRun>,
    /// The wrist-centre scenario's name.
    pub centre_name: String,
    /// Its runs, in [`RUNS`] order.
    pub centre_runs: Vec<PaperRun>,
}

fn load() -> Result<(Scenario, String), CliError> {
    let p = Path::new(SCENARIO_PATH);
    if p.is_file() {
        Ok((Scenario::load(p)?, SCENARIO_PATH.to_string()))
    } else {
        let origin = format!("embedded copy of {SCENARIO_PATH}");
        Ok((Scenario::parse(EMBEDDED, &origin)?, origin))
    }
}

fn run_scenario(sc: &Scenario) -> Result<Vec<PaperRun>, CliError> {
    RUNS.par_iter()
        .map(|&(label, controller, null_off)| {
            let mut s = sc.clone();
            s.controller.null_motion = Some(if null_off { "off" } else { "on" }.into());
            if controller != "sr-osc" {
                s.controller.null_motion = None;
            }
            let mut sim = s.build(Some(controller))?;
            if sim.model.dof() < 4 {
                return Err(CliError::Input(format!("{}: robot: the paper's experiment needs frame 4", s.origin)));
            }
            let x4 = forward_kinematics(&sim.model, &sim.plant.q).frame(&sim.model, FrameId::Link(4)).0.column(0).into_owned();
            let (records, summary) = simulate(&mut sim).map_err(|e| CliError::Input(format!("{}: {e}", s.origin)))?;
            Ok(PaperRun::new(label, &records, summary, &x4))
        })
        .collect()
}

/// Runs both experiments; `centre` is the demo's (wrist-centre) scenario.
pub fn run(centre: &Scenario) -> Result<PaperVariant, CliError> {
    let (flange, source) = load()?;
    let (f, c) = rayon::join(|| run_scenario(&flange), || run_scenario(centre));
    Ok(PaperVariant { flange, source, flange_runs: f?, centre_name: centre.name.clone(), centre_runs: c? })
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// `fig11-paper.png`: Fig. 11 as the paper draws it, at the flange.
pub fn figure(v: &PaperVariant) -> Option<Figure> {
    let (w, n) = (v.flange_runs.first()?, v.flange_runs.get(1)?);
    let mut pos = Panel::new("position error along base y [µm]", YScale::Auto);
    let mut ori = Panel::new("δΦ_z, eq. 25 about base z [deg]", YScale::Auto);
    pos.title = Some(format!(
        "position tracking error along base y (Fig. 11 top): max |e_y| {} with null motion, {} without",
        opt(Some(1e3 * w.peak_e(1)), "mm", 4),
        opt(Some(1e3 * n.peak_e(1)), "mm", 4)
    ));
    ori.title = Some(format!(
        "orientation error δΦ_z about base z, the lost direction x4 (Fig. 11 bottom): max |δΦ_z| {} with null motion, {} without",
        opt(Some(w.peak_dphi_z() * DEG), "°", 4),
        opt(Some(n.peak_dphi_z() * DEG), "°", 4)
    ));
    for p in [&mut pos, &mut ori] {
        p.bands.push(Band {
            label: Some("singular region, null motion off".into()),
            intervals: n.intervals(),
            colour: REGION,
            alpha: 0.18,
        });
        p.bands.push(Band {
            label: Some("singular region, with null motion".into()),
            intervals: w.intervals(),
            colour: REGION,
            alpha: 0.35,
        });
    }
    for (d, c, what, width) in [(w, PALETTE[0], "sr-osc with null motion", 4), (n, PALETTE[1], "sr-osc, null motion off", 2)] {
        pos.lines.push(Line { width, ..Line::new(what, d.series(|i| 1e6 * d.e[i][1]), c) });
        ori.lines.push(Line { width, ..Line::new(what, d.series(|i| d.dphi[i][2] * DEG), c) });
        for p in [&mut pos, &mut ori] {
            p.markers.push(Markers {
                label: Some(format!("region exit ({})", if d.label == "sr-osc" { "with null" } else { "null off" })),
                at: d.exits(),
                colour: c,
            });
        }
    }
    let t_end = w.t.last().copied().unwrap_or(1.0).max(n.t.last().copied().unwrap_or(1.0));
    Some(Figure {
        title: format!("{}: the paper's Fig. 11 as the paper ran it (control point at the flange, x4 along base z)", v.flange.name),
        subtitle: Some(format!(
            "robot {}, start q = (0, −90°, 0, 0, 0, 0): q5 = 0, x4 ∥ base z; 150 mm along −x4, 15° about x4 in 3 s; signed p_d − p, δΦ; dashed: exit",
            v.flange.robot
        )),
        x_desc: "time [s]".into(),
        x_range: (0.0, t_end),
        panels: vec![pos, ori],
        columns: 1,
        size: (1200, 950),
    })
}

fn row(o: &mut String, point: &str, r: &PaperRun) {
    let s = &r.summary;
    let _ = writeln!(
        o,
        "| {} | {} | {} | {} | {} | {} | {} | {} / {} / {} | {} | {} | {:.1} % |",
        point,
        r.label,
        fmt(s.max_orientation_error_rad * DEG, 4),
        fmt(r.peak_dphi_x4() * DEG, 4),
        fmt(r.peak_dphi_z() * DEG, 4),
        r.exit_dphi_z().map_or("never left".into(), |x| fmt(x * DEG, 4)),
        fmt(1e3 * s.max_position_error_m, 4),
        fmt(1e3 * r.peak_e(0), 4),
        fmt(1e3 * r.peak_e(1), 4),
        fmt(1e3 * r.peak_e(2), 4),
        s.exit_peak_angular_accel_rad_s2.map_or("n/a".into(), |x| fmt(x, 3)),
        if s.diverged { "**yes**" } else { "no" },
        100.0 * s.saturated_fraction,
    );
}

fn fmt(x: f64, digits: usize) -> String {
    if x != 0.0 && (x.abs() < 10f64.powi(-(digits as i32)) || x.abs() >= 1e6) {
        format!("{x:.2e}")
    } else {
        format!("{x:.digits$}")
    }
}

/// The markdown section: the chosen pose and offset, both experiments side by side, and what
/// they show.
pub fn markdown(v: &PaperVariant) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "## The paper's experiment as the paper ran it: control point at the flange\n");
    let desc = v.flange.description.split_whitespace().collect::<Vec<_>>().join(" ");
    let _ = writeln!(o, "Scenario `{}` ({}), robot `{}`. {desc}\n", v.flange.name, v.source, v.flange.robot);
    let _ = writeln!(
        o,
        "| control point | run | max orient. err. [deg] | max abs δΦ·x4, the lost direction [deg] | max abs δΦ_z [deg] | abs δΦ_z at region exit [deg] | max pos. err. [mm] | max abs e_x / e_y / e_z (base) [mm] | peak ang. accel. 100 ms after exit [rad/s²] | diverged | saturated ticks |"
    );
    let _ = writeln!(o, "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|");
    for r in &v.centre_runs {
        row(&mut o, &format!("wrist centre (`{}`)", v.centre_name), r);
    }
    for r in &v.flange_runs {
        row(&mut o, &format!("flange (`{}`)", v.flange.name), r);
    }
    o.push('\n');
    o.push_str(&findings(v));
    let _ = writeln!(o, "\n\nFigure: `fig11-paper.png` (base-y position error and δΦ_z at the flange, with and without null motion, as Fig. 11 draws them).");
    o
}

fn findings(v: &PaperVariant) -> String {
    fn get<'a>(runs: &'a [PaperRun], label: &str) -> Option<&'a PaperRun> {
        runs.iter().find(|r| r.label == label)
    }
    let (Some(fw), Some(fn_), Some(fd)) =
        (get(&v.flange_runs, "sr-osc"), get(&v.flange_runs, "sr-osc-no-null"), get(&v.flange_runs, "osc-dls"))
    else {
        return String::new();
    };
    let ratio = |a: f64, b: f64| if b > 0.0 { format!("{:.0}×", a / b) } else { "∞".into() };
    let mut o = String::new();
    let _ = write!(
        o,
        "At the flange, null motion cuts the peak δΦ_z from {} to {} ({}), the paper's claim on the component it plots",
        opt(Some(fn_.peak_dphi_z() * DEG), "°", 3),
        opt(Some(fw.peak_dphi_z() * DEG), "°", 4),
        ratio(fn_.peak_dphi_z(), fw.peak_dphi_z())
    );
    if let (Some(cw), Some(cn)) = (get(&v.centre_runs, "sr-osc"), get(&v.centre_runs, "sr-osc-no-null")) {
        let _ = write!(
            o,
            " (at the wrist centre, where x4 starts along base x, the component along x4 goes from {} to {}, {})",
            opt(Some(cn.peak_dphi_x4() * DEG), "°", 3),
            opt(Some(cw.peak_dphi_x4() * DEG), "°", 4),
            ratio(cn.peak_dphi_x4(), cw.peak_dphi_x4())
        );
    }
    o.push_str(". ");
    let (ex, ey, ez) = (fd.peak_e(0), fd.peak_e(1), fd.peak_e(2));
    if ey >= ex.max(ez) {
        let _ = write!(
            o,
            "For osc-dls, which damps rather than removes the lost direction, base y is the position component most affected, as the paper says of its robot \
             ({} against {} along x and {} along z): the rotation about x4 = base z that the wrist cannot make swings the flange, 56.25 mm ahead of the wrist centre \
             along the horizontal z6, sideways. ",
            opt(Some(1e3 * ey), "mm", 3),
            opt(Some(1e3 * ex), "mm", 3),
            opt(Some(1e3 * ez), "mm", 3)
        );
    } else {
        let _ = write!(
            o,
            "For osc-dls base y is not the position component most affected here ({} along x, {} along y, {} along z). ",
            opt(Some(1e3 * ex), "mm", 3),
            opt(Some(1e3 * ey), "mm", 3),
            opt(Some(1e3 * ez), "mm", 3)
        );
    }
    let _ = write!(
        o,
        "sr-osc's largest base-y error is {} without null motion and {} with it: the jerk at the region exit that Fig. 11 (top) shows is there without null motion, \
         but at micrometre scale, because in the noise-free model the operational space decouples the controlled position from the uncontrolled rotation; \
         the exit jerk shows in δΦ_z and in the angular acceleration ({} rad/s² in the 100 ms after the exit without null motion, {} with it). \
         Model errors break that decoupling (the perturbed position errors of the robustness table).",
        opt(Some(1e3 * fn_.peak_e(1)), "mm", 4),
        opt(Some(1e3 * fw.peak_e(1)), "mm", 4),
        fn_.summary.exit_peak_angular_accel_rad_s2.map_or("n/a".into(), |x| fmt(x, 3)),
        fw.summary.exit_peak_angular_accel_rad_s2.map_or("n/a".into(), |x| fmt(x, 3)),
    );
    o
}

/// `paper_variant` of the demo's `summary.json`: the flange runs' summaries with their Fig. 11
/// components, and the same components of the wrist-centre runs.
pub fn json(v: &PaperVariant) -> Value {
    let one = |r: &PaperRun, with_summary: bool| {
        let mut m = serde_json::Map::new();
        if with_summary {
            if let Ok(Value::Object(s)) = serde_json::to_value(&r.summary) {
                m.extend(s);
            }
            m.insert("scenario".into(), json!(v.flange.name));
            m.insert("robot".into(), json!(v.flange.robot));
            m.insert("run".into(), json!(r.label));
        }
        m.insert("peak_dphi_z_rad".into(), json!(r.peak_dphi_z()));
        m.insert("peak_dphi_x4_rad".into(), json!(r.peak_dphi_x4()));
        m.insert("exit_dphi_z_rad".into(), json!(r.exit_dphi_z()));
        m.insert("peak_error_base_m".into(), json!([r.peak_e(0), r.peak_e(1), r.peak_e(2)]));
        Value::Object(m)
    };
    let runs =
        |rs: &[PaperRun], with_summary: bool| Value::Object(rs.iter().map(|r| (r.label.to_string(), one(r, with_summary))).collect());
    json!({
        "scenario": v.flange.name,
        "robot": v.flange.robot,
        "runs": runs(&v.flange_runs, true),
        "wrist_centre": { "scenario": v.centre_name, "runs": runs(&v.centre_runs, false) },
    })
}

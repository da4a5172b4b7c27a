//! `sroc map`: a heat map of the generic singularity measure over two joints, with the declared
//! singularities' exact loci (`s_k = 0`) and region boundaries (`|s_k| = s0_k`) drawn over it.
//!
//! The grid samples cell centres: `nx × ny` cells tile `[lo_x, hi_x] × [lo_y, hi_y]`. Rows are
//! computed in parallel (rayon). Text is drawn with DejaVu Sans embedded in the binary, so no
//! system fonts are needed.

use crate::args;
use crate::CliError;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use serde_json::json;
use sroc::kinematics::forward_kinematics;
use sroc::model::bounds::MAX_JOINT_POSITION;
use sroc::model::{JointKind, SingularityType};
use sroc::singularity::{measure_value, measures};
use sroc::Model;
use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `sroc map`.
#[derive(Args)]
pub struct MapArgs {
    #[command(flatten)]
    robot: args::RobotArgs,
    /// Joint on the horizontal axis (1-based).
    #[arg(long, allow_hyphen_values = true)]
    x_joint: usize,
    /// Joint on the vertical axis (1-based).
    #[arg(long, allow_hyphen_values = true)]
    y_joint: usize,
    /// Grid size NXxNY (cells along x and y, each 2..=4000).
    #[arg(long, default_value = "400x400", allow_hyphen_values = true)]
    grid: String,
    /// Positions of the other joints: comma-separated radians or a pose name (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// Range of the x joint, LO:HI (default -pi:pi).
    #[arg(long, allow_hyphen_values = true)]
    range_x: Option<String>,
    /// Range of the y joint, LO:HI (default -pi:pi).
    #[arg(long, allow_hyphen_values = true)]
    range_y: Option<String>,
    /// Output image (PNG).
    #[arg(long)]
    out: PathBuf,
    /// Also write the sampled values as CSV: qx,qy,s and one `s_<name>` column per declared
    /// singularity.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// Largest grid side.
const MAX_GRID: usize = 4000;
/// Image size in pixels.
const WIDTH: u32 = 1200;
const HEIGHT: u32 = 880;
/// Width of the right-hand panel (colour bar and legend).
const PANEL: u32 = 330;
/// Decades of `|s|` shown below the largest value; smaller values saturate.
const DECADES: f64 = 10.0;
/// Overlay colours, one per declared singularity (cycled).
const PALETTE: [RGBColor; 6] = [
    RGBColor(230, 25, 35),
    RGBColor(0, 170, 255),
    RGBColor(255, 150, 0),
    RGBColor(40, 220, 90),
    RGBColor(240, 60, 230),
    RGBColor(255, 255, 255),
];

/// Parses `NXxNY`.
fn parse_grid(text: &str) -> Result<(usize, usize), CliError> {
    let bad = || CliError::Input(format!("--grid: expected NXxNY like 400x400 with each side in 2..={MAX_GRID}, got '{text}'"));
    let (a, b) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let nx: usize = a.trim().parse().map_err(|_| bad())?;
    let ny: usize = b.trim().parse().map_err(|_| bad())?;
    if !(2..=MAX_GRID).contains(&nx) || !(2..=MAX_GRID).contains(&ny) {
        return Err(bad());
    }
    Ok((nx, ny))
}

/// Smallest map range (rad or m).
const MIN_SPAN: f64 = 1e-9;

/// Parses `LO:HI` with finite `LO < HI`, both within ±[`MAX_JOINT_POSITION`], at least
/// [`MIN_SPAN`] apart.
fn parse_range(what: &str, text: Option<&str>) -> Result<(f64, f64), CliError> {
    let Some(text) = text else { return Ok((-PI, PI)) };
    let bad = |why: String| {
        CliError::Input(format!(
            "{what}: expected LO:HI with numbers LO < HI within ±{MAX_JOINT_POSITION:e} rad or m (e.g. -3.14:3.14), got '{text}'{why}"
        ))
    };
    let (a, b) = text.trim().split_once(':').ok_or_else(|| bad(String::new()))?;
    let lo: f64 = a.trim().parse().map_err(|_| bad(String::new()))?;
    let hi: f64 = b.trim().parse().map_err(|_| bad(String::new()))?;
    if !lo.is_finite() || !hi.is_finite() {
        return Err(bad(" (not finite)".into()));
    }
    if lo.abs() > MAX_JOINT_POSITION || hi.abs() > MAX_JOINT_POSITION {
        return Err(bad(" (out of range)".into()));
    }
    if lo >= hi {
        return Err(bad(" (LO must be below HI)".into()));
    }
    if hi - lo < MIN_SPAN {
        return Err(bad(format!(" (the range must span at least {MIN_SPAN:e})")));
    }
    Ok((lo, hi))
}

/// Checks a joint number (1-based) against the robot.
fn check_joint(model: &Model, what: &str, j: usize) -> Result<usize, CliError> {
    if j == 0 || j > model.dof() {
        return Err(CliError::Input(format!(
            "{what}: expected a joint number in 1..={} for robot '{}', got {j}",
            model.dof(),
            model.name()
        )));
    }
    Ok(j - 1)
}

/// Fails early if a file cannot be created in its directory.
fn check_writable_dir(what: &str, p: &Path) -> Result<(), CliError> {
    let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(CliError::Input(format!("{what}: directory '{}' does not exist", dir.display())));
    }
    Ok(())
}

/// Sampled values on the grid, row-major with `y` rows: index `iy * nx + ix`.
struct Samples {
    nx: usize,
    ny: usize,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Generic measure `s`.
    s: Vec<f64>,
    /// One vector per declared singularity: `s_k`.
    sk: Vec<Vec<f64>>,
    /// Largest natural scale of `s` over the grid (`σ_max^m`, or `σ_max^{2m}` for `m < n`), to
    /// tell an identically zero `s` from a small one.
    scale: f64,
}

impl Samples {
    fn idx(&self, ix: usize, iy: usize) -> usize {
        iy * self.nx + ix
    }
    /// Cells `(ix, iy)` where `f` changes sign towards the right or upper neighbour.
    fn sign_changes(&self, values: &[f64], f: impl Fn(f64) -> f64) -> Vec<(usize, usize)> {
        let pos = |ix, iy| f(values[self.idx(ix, iy)]) > 0.0;
        let mut out = Vec::new();
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let p = pos(ix, iy);
                if (ix + 1 < self.nx && pos(ix + 1, iy) != p) || (iy + 1 < self.ny && pos(ix, iy + 1) != p) {
                    out.push((ix, iy));
                }
            }
        }
        out
    }
}

fn centres(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64).collect()
}

/// Evaluates the measures on the grid, rows in parallel, with a progress bar on stderr (hidden
/// when stderr is not a terminal).
fn sample(model: &Model, q0: &sroc::JVec, jx: usize, jy: usize, xs: Vec<f64>, ys: Vec<f64>) -> Samples {
    let (nx, ny) = (xs.len(), ys.len());
    let decls = model.singularities();
    let pb = ProgressBar::new(ny as u64);
    if let Ok(style) = ProgressStyle::with_template("map {bar:40.cyan/blue} {pos}/{len} rows, {elapsed} elapsed, eta {eta}") {
        pb.set_style(style.progress_chars("##-"));
    }
    let rows: Vec<(Vec<f64>, Vec<Vec<f64>>, f64)> = ys
        .par_iter()
        .map(|&y| {
            let mut s = Vec::with_capacity(nx);
            let mut sk = vec![Vec::with_capacity(nx); decls.len()];
            let mut scale = 0.0f64;
            let mut q = *q0;
            q[jy] = y;
            for &x in &xs {
                q[jx] = x;
                let kin = forward_kinematics(model, &q);
                let m = measures(model, &kin);
                let p = if m.task.m == model.dof() { m.task.m } else { 2 * m.task.m };
                scale = scale.max(m.svd.sigma[0].powi(p as i32));
                s.push(m.s);
                for (k, d) in decls.iter().enumerate() {
                    sk[k].push(measure_value(model, &kin, d));
                }
            }
            pb.inc(1);
            (s, sk, scale)
        })
        .collect();
    pb.finish_and_clear();
    let mut out =
        Samples { nx, ny, xs, ys, s: Vec::with_capacity(nx * ny), sk: vec![Vec::with_capacity(nx * ny); decls.len()], scale: 0.0 };
    for (s, sk, scale) in rows {
        out.scale = out.scale.max(scale);
        out.s.extend(s);
        for (k, v) in sk.into_iter().enumerate() {
            out.sk[k].extend(v);
        }
    }
    out
}

/// A perceptually ordered colour map (viridis-like stops, dark = small `|s|`), `t` in [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [13.0, 8.0, 40.0]),
        (0.2, [59.0, 28.0, 110.0]),
        (0.4, [45.0, 90.0, 140.0]),
        (0.6, [33.0, 145.0, 140.0]),
        (0.8, [120.0, 200.0, 100.0]),
        (1.0, [240.0, 235.0, 150.0]),
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let k = STOPS.iter().position(|(p, _)| *p >= t).unwrap_or(STOPS.len() - 1).max(1);
    let (p0, c0) = STOPS[k - 1];
    let (p1, c1) = STOPS[k];
    let w = (t - p0) / (p1 - p0);
    let c = |i: usize| (c0[i] + w * (c1[i] - c0[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Label of a declared singularity: `wrist (II)`, `elbow (I, boundary)`.
fn label(kind: SingularityType, boundary: bool, name: &str) -> String {
    let t = match kind {
        SingularityType::I => "I",
        SingularityType::II => "II",
    };
    if boundary {
        format!("{name} ({t}, boundary)")
    } else {
        format!("{name} ({t})")
    }
}

struct Overlay {
    label: String,
    threshold: f64,
    colour: RGBColor,
    locus: Vec<(usize, usize)>,
    boundary: Vec<(usize, usize)>,
    active_everywhere: bool,
}

struct PlotInfo<'a> {
    title: String,
    subtitle: String,
    x_desc: String,
    y_desc: String,
    measure: &'a str,
    range_x: (f64, f64),
    range_y: (f64, f64),
}

use crate::plots::DrawResult;

fn draw(path: &Path, smp: &Samples, logs: &[f64], (lo, hi): (f64, f64), overlays: &[Overlay], info: &PlotInfo) -> DrawResult<()> {
    crate::plots::register_fonts();
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(&info.title, ("sans-serif", 24).into_font().style(FontStyle::Bold))?;
    let root = root.titled(&info.subtitle, ("sans-serif", 16))?;
    let (left, right) = root.split_horizontally(WIDTH - PANEL);

    // Heat map.
    let (x0, x1) = info.range_x;
    let (y0, y1) = info.range_y;
    let mut chart = ChartBuilder::on(&left).margin(12).x_label_area_size(50).y_label_area_size(70).build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(info.x_desc.as_str())
        .y_desc(info.y_desc.as_str())
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .x_labels(9)
        .y_labels(9)
        .draw()?;
    let dx = (x1 - x0) / smp.nx as f64;
    let dy = (y1 - y0) / smp.ny as f64;
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    chart.draw_series((0..smp.ny).flat_map(|iy| (0..smp.nx).map(move |ix| (ix, iy))).map(|(ix, iy)| {
        let (x, y) = (smp.xs[ix], smp.ys[iy]);
        let t = (logs[smp.idx(ix, iy)] - lo) / span;
        Rectangle::new([(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)], colour(t).filled())
    }))?;

    // Overlays: exact loci solid, region boundaries dashed (every other block of pixels).
    let (px0, py0) = chart.backend_coord(&(x0, y0));
    let (px1, py1) = chart.backend_coord(&(x1, y1));
    let (cell_w, cell_h) = ((px1 - px0).abs() as f64 / smp.nx as f64, (py1 - py0).abs() as f64 / smp.ny as f64);
    // Markers cover a cell, but are at least 5 px (loci) or 3 px (boundaries) wide.
    let (half_w, half_h) = ((cell_w / 2.0).ceil() as i32, (cell_h / 2.0).ceil() as i32);
    let dash = (2.0 * cell_w.max(cell_h)).max(7.0) as i32;
    for o in overlays {
        let marker = |min_half: i32| {
            let (hw, hh) = (half_w.max(min_half), half_h.max(min_half));
            move |(ix, iy): (usize, usize)| {
                EmptyElement::at((smp.xs[ix], smp.ys[iy])) + Rectangle::new([(-hw, -hh), (hw, hh)], o.colour.filled())
            }
        };
        let dashed: Vec<(usize, usize)> = o
            .boundary
            .iter()
            .copied()
            .filter(|&(ix, iy)| {
                let (px, py) = chart.backend_coord(&(smp.xs[ix], smp.ys[iy]));
                (px.div_euclid(dash) + py.div_euclid(dash)) % 2 == 0
            })
            .collect();
        chart.draw_series(dashed.into_iter().map(marker(1)))?;
        chart.draw_series(o.locus.iter().copied().map(marker(2)))?;
    }

    // Right panel: colour bar above, legend below.
    let (bar_area, legend) = right.split_vertically(((HEIGHT as f64) * 0.5) as u32);
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(20)
        .margin_bottom(10)
        .margin_left(10)
        .margin_right(150)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(format!("log10 |{}|", info.measure))
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .y_labels(8)
        .draw()?;
    let steps = 200;
    bar.draw_series((0..steps).map(|i| {
        let a = lo + span * i as f64 / steps as f64;
        let b = lo + span * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour((i as f64 + 0.5) / steps as f64).filled())
    }))?;
    bar.draw_series(std::iter::once(Rectangle::new([(0.0, lo), (1.0, hi)], BLACK.stroke_width(1))))?;

    let font = ("sans-serif", 16).into_font();
    let small = ("sans-serif", 14).into_font();
    let mut y = 10;
    if overlays.is_empty() {
        legend.draw(&Text::new("no declared singularities:", (10, y), font.clone()))?;
        legend.draw(&Text::new("only the generic measure is shown", (10, y + 22), font.clone()))?;
        return Ok(root.present()?);
    }
    legend.draw(&Text::new("declared singularities:", (10, y), font.clone().style(FontStyle::Bold)))?;
    y += 26;
    for o in overlays {
        let name = if !o.locus.is_empty() || !o.boundary.is_empty() {
            o.label.clone()
        } else if o.active_everywhere {
            format!("{}: active on the whole map", o.label)
        } else {
            format!("{}: not in view", o.label)
        };
        legend.draw(&Text::new(name, (10, y), font.clone()))?;
        y += 22;
        let sample_line = |legend: &DrawingArea<BitMapBackend, Shift>, y: i32, dashed: bool| -> DrawResult<()> {
            if dashed {
                for x in (24..64).step_by(14) {
                    legend.draw(&Rectangle::new([(x, y + 5), (x + 7, y + 9)], o.colour.filled()))?;
                }
            } else {
                legend.draw(&Rectangle::new([(24, y + 5), (62, y + 9)], o.colour.filled()))?;
            }
            Ok(())
        };
        sample_line(&legend, y, false)?;
        legend.draw(&Text::new("s_k = 0 (exact)", (72, y), small.clone()))?;
        y += 20;
        sample_line(&legend, y, true)?;
        legend.draw(&Text::new(format!("|s_k| = s0_k = {} (region)", o.threshold), (72, y), small.clone()))?;
        y += 28;
    }
    root.present()?;
    Ok(())
}

fn write_csv(path: &Path, smp: &Samples, names: &[String]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(w, "qx,qy,s")?;
    for n in names {
        write!(w, ",s_{n}")?;
    }
    writeln!(w)?;
    for iy in 0..smp.ny {
        for ix in 0..smp.nx {
            let i = smp.idx(ix, iy);
            write!(w, "{},{},{}", smp.xs[ix], smp.ys[iy], smp.s[i])?;
            for v in &smp.sk {
                write!(w, ",{}", v[i])?;
            }
            writeln!(w)?;
        }
    }
    w.flush()
}

/// Runs the command.
pub fn run(a: &MapArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    let n = model.dof();
    let jx = check_joint(&model, "--x-joint", a.x_joint)?;
    let jy = check_joint(&model, "--y-joint", a.y_joint)?;
    if jx == jy {
        return Err(CliError::Input(format!("--y-joint: must differ from --x-joint (both are joint {})", a.x_joint)));
    }
    let (nx, ny) = parse_grid(&a.grid)?;
    let range_x = parse_range("--range-x", a.range_x.as_deref())?;
    let range_y = parse_range("--range-y", a.range_y.as_deref())?;
    let q0 = match &a.q {
        Some(t) => args::joint_vector(&model, "--q", t)?,
        None => sroc::JVec::zeros(),
    };
    let is_png = a.out.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(CliError::Input(format!("--out: expected a file name ending in .png, got '{}'", a.out.display())));
    }
    check_writable_dir("--out", &a.out)?;
    if let Some(c) = &a.csv {
        check_writable_dir("--csv", c)?;
    }

    let smp = sample(&model, &q0, jx, jy, centres(range_x.0, range_x.1, nx), centres(range_y.0, range_y.1, ny));
    let abs: Vec<f64> = smp.s.iter().map(|s| s.abs()).collect();
    let min_abs = abs.iter().copied().fold(f64::INFINITY, f64::min);
    let max_abs = abs.iter().copied().fold(0.0, f64::max);
    let logs: Vec<f64> = abs.iter().map(|s| s.log10()).collect();
    let finite_max = logs.iter().copied().filter(|v| v.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    let finite_min = logs.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
    // s ≡ 0 (to rounding) on the whole map: the fixed joints hold a singularity everywhere.
    let singular_everywhere = max_abs <= 1e-10 * smp.scale;
    let (lo, hi) = if singular_everywhere {
        let top = if smp.scale > 0.0 { smp.scale.log10() } else { 0.0 };
        (top - DECADES, top)
    } else if finite_max.is_finite() {
        let lo = finite_min.max(finite_max - DECADES);
        if finite_max - lo < 1e-9 {
            (lo - 0.5, finite_max + 0.5)
        } else {
            (lo, finite_max)
        }
    } else {
        (-1.0, 0.0) // s = 0 everywhere
    };

    args::finite("generic singularity measure", &smp.s)?;
    for (k, v) in smp.sk.iter().enumerate() {
        args::finite(&format!("measure of '{}'", model.singularities()[k].name), v)?;
    }
    let decls = model.singularities();
    let overlays: Vec<Overlay> = decls
        .iter()
        .enumerate()
        .map(|(k, d)| Overlay {
            label: label(d.kind, d.boundary, &d.name),
            threshold: d.threshold,
            colour: PALETTE[k % PALETTE.len()],
            locus: smp.sign_changes(&smp.sk[k], |v| v),
            boundary: smp.sign_changes(&smp.sk[k], |v| v.abs() - d.threshold),
            active_everywhere: smp.sk[k].iter().all(|v| v.abs() <= d.threshold),
        })
        .collect();

    let measure = if model.task_axes().count() == n { "det J_t" } else { "det(J_t J_t^T)" };
    let unit = |j: usize| match model.joints()[j].kind {
        JointKind::Revolute => "rad",
        JointKind::Prismatic => "m",
    };
    let others: Vec<String> = (0..n).map(|j| if j == jx || j == jy { "*".to_string() } else { format!("{:.3}", q0[j]) }).collect();
    let others = if n > 2 { format!("other joints q = [{}]", others.join(", ")) } else { "no other joints".to_string() };
    let task_m = model.task_axes().count();
    // Why s vanishes everywhere: more task rows than joints (structural), or the fixed joints.
    let why_zero = if task_m > n {
        format!("the task has {task_m} rows but the robot only {n} joints, so det(J_t J_t^T) = 0 structurally")
    } else {
        format!("the fixed joints hold a singularity ({others}); pass --q to move them")
    };
    let info = PlotInfo {
        title: format!("{}: log10 |{}| over q{}, q{}", model.name(), measure, a.x_joint, a.y_joint),
        subtitle: if singular_everywhere {
            format!("s = 0 on the WHOLE map: {why_zero}")
        } else {
            format!("colour: log10 of the generic singularity measure |s| = |{measure}| (dark = near singular); {others}")
        },
        x_desc: format!("q{} [{}]", a.x_joint, unit(jx)),
        y_desc: format!("q{} [{}]", a.y_joint, unit(jy)),
        measure,
        range_x,
        range_y,
    };
    draw(&a.out, &smp, &logs, (lo, hi), &overlays, &info)
        .map_err(|e| CliError::Input(format!("--out: cannot write '{}': {e}", a.out.display())))?;
    let names: Vec<String> = decls.iter().map(|d| d.name.clone()).collect();
    if singular_everywhere {
        let held: Vec<&str> = overlays.iter().zip(decls).filter(|(o, _)| o.active_everywhere).map(|(_, d)| d.name.as_str()).collect();
        let which = if held.is_empty() { String::new() } else { format!(" ({} active everywhere)", held.join(", ")) };
        eprintln!("note: s = 0 on the whole map{which}: {why_zero}");
    }
    if let Some(c) = &a.csv {
        write_csv(c, &smp, &names).map_err(|e| CliError::Input(format!("--csv: cannot write '{}': {e}", c.display())))?;
    }

    let cells = (nx * ny) as f64;
    let fractions: Vec<f64> =
        decls.iter().enumerate().map(|(k, d)| smp.sk[k].iter().filter(|v| v.abs() <= d.threshold).count() as f64 / cells).collect();
    if a.json {
        let sings: Vec<_> = names.iter().zip(&fractions).map(|(n, f)| json!({ "name": n, "cells_active": f })).collect();
        return args::print_json(&json!({
            "robot": model.name(),
            "out": a.out.display().to_string(),
            "csv": a.csv.as_ref().map(|c| c.display().to_string()),
            "grid": [nx, ny],
            "x_joint": a.x_joint,
            "y_joint": a.y_joint,
            "range_x": [range_x.0, range_x.1],
            "range_y": [range_y.0, range_y.1],
            "measure_kind": measure,
            "min_abs_s": min_abs,
            "singular_everywhere": singular_everywhere,
            "max_abs_s": max_abs,
            "singularities": sings,
        }));
    }
    println!(
        "wrote {} ({nx}x{ny} grid, q{} in [{:.4}, {:.4}], q{} in [{:.4}, {:.4}])",
        a.out.display(),
        a.x_joint,
        range_x.0,
        range_x.1,
        a.y_joint,
        range_y.0,
        range_y.1
    );
    if let Some(c) = &a.csv {
        println!("wrote {} ({} rows)", c.display(), nx * ny);
    }
    println!("|{measure}| in [{min_abs:.3e}, {max_abs:.3e}]");
    for (name, f) in names.iter().zip(&fractions) {
        println!("  {name:<10} active in {:.1}% of the cells", 100.0 * f);
    }
    if names.is_empty() {
        println!("  no declared singularities (catalog empty)");
    }
    Ok(())
}

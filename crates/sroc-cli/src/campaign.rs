//! `sroc campaign`: a Monte-Carlo robustness campaign of a scenario. Every run draws a plant and
//! sensor perturbation from the class of `sroc_sim::campaign` (encoder noise, delay, mass,
//! inertia, centre-of-mass offsets, extra viscous and Coulomb friction; ranges from the
//! scenario's `[campaign]` table), and every requested controller runs under the same draw
//! (the singularity-robust ones also with their null motion off). Runs go in parallel with a
//! progress bar; the result is deterministic for a seed. Writes `campaign.json`, `campaign.md`
//! and `campaign.png` (peak orientation error per run, per controller; the peak position error
//! where no run has an orientation error, as on a planar arm).

use crate::args;
use crate::plots::{register_fonts, PALETTE};
use crate::CliError;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use rayon::prelude::*;
use serde_json::{json, Value};
use sroc::control::Entry;
use sroc_sim::campaign::{draw, perturbed, report, run_variant, Draw, Ranges, RunMetrics, Stats, Variant, VariantReport};
use sroc_sim::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Most runs a campaign accepts (each run simulates the whole scenario once per variant).
pub const MAX_RUNS: usize = 100_000;

/// Arguments of `sroc campaign`.
#[derive(Args)]
pub struct CampaignArgs {
    /// Scenario file (TOML), e.g. scenarios/wrist-escape.toml.
    scenario: PathBuf,
    /// Number of perturbed runs (1 to 100000); each runs every controller.
    #[arg(long, default_value_t = 200)]
    runs: usize,
    /// Seed of the perturbation draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Comma-separated controllers (default: sr-osc,osc-dls). Every singularity-robust one
    /// (sr-*) is also run with its null motion off.
    #[arg(long, value_delimiter = ',')]
    controllers: Option<Vec<String>>,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Print campaign.json's object instead of the table.
    #[arg(long)]
    json: bool,
    /// Instead of the campaign, re-run one of its perturbed runs with full outputs: run N
    /// (numbered from 1, as campaign.json's `worst_run` and campaign.md number them) of the
    /// draws seeded --seed, each of --controllers writing what `sroc simulate` writes into
    /// OUT/<controller>/ (an sr-* one also with its null motion off, into
    /// OUT/<controller>-null-off/, as the campaign runs it), and the perturbation drawn into
    /// OUT/draw.json.
    #[arg(long, value_name = "N")]
    replay: Option<usize>,
}

/// The variants run for `controllers`: each, and each `sr-*` with null motion off.
pub(crate) fn variants(controllers: &[String]) -> Result<Vec<Variant>, CliError> {
    let mut v = Vec::new();
    for c in controllers {
        Entry::find(c).map_err(|e| CliError::Input(format!("--controllers: {e}")))?;
        if v.iter().any(|x: &Variant| &x.controller == c && !x.null_off) {
            return Err(CliError::Input(format!("--controllers: '{c}' is given twice")));
        }
        v.push(Variant { controller: c.clone(), null_off: false });
        if c.starts_with("sr-") {
            v.push(Variant { controller: c.clone(), null_off: true });
        }
    }
    Ok(v)
}

/// Everything the campaign measured.
pub(crate) struct Outcome {
    /// What was run.
    pub(crate) variants: Vec<Variant>,
    /// The unperturbed run of each variant.
    pub(crate) nominal: Vec<RunMetrics>,
    /// `runs[v][k]`: variant `v`, draw `k`.
    pub(crate) runs: Vec<Vec<RunMetrics>>,
    /// The draws.
    pub(crate) draws: Vec<Draw>,
    /// Whether some joint of the robot has a finite velocity limit (else `max |q̇|/limit` is 0
    /// by definition and the tables print "–").
    pub(crate) velocity_limited: bool,
}

/// Runs the nominal and `n` perturbed runs (seeded `seed`) of every variant, in parallel, with a
/// progress bar if `progress`.
pub(crate) fn run_all(scenario: &Scenario, variants: Vec<Variant>, n: usize, seed: u64, progress: bool) -> Result<Outcome, CliError> {
    let model = scenario.robot()?;
    let draws: Vec<Draw> = (0..n).map(|k| draw(&scenario.campaign, &model, seed, k)).collect();
    // Check the set-up once, nominally, before spending the campaign's time.
    let nominal =
        variants.iter().map(|v| run_variant(scenario, v)).collect::<Result<Vec<_>, _>>().map_err(|e| CliError::Input(e.to_string()))?;
    let total = (n * variants.len()) as u64;
    let bar = if progress { ProgressBar::new(total) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} (eta {eta})").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let jobs: Vec<(usize, usize)> = (0..n).flat_map(|k| (0..variants.len()).map(move |v| (k, v))).collect();
    let results: Vec<RunMetrics> = jobs
        .par_iter()
        .map(|&(k, v)| {
            let r = run_variant(&perturbed(scenario, &draws[k]), &variants[v]);
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()
        .map_err(|e| CliError::Other(e.to_string()))?;
    bar.finish_and_clear();
    let mut runs = vec![Vec::with_capacity(n); variants.len()];
    for (i, &(_, v)) in jobs.iter().enumerate() {
        runs[v].push(results[i]);
    }
    let velocity_limited = model.joints().iter().any(|j| j.limits.velocity.is_finite());
    Ok(Outcome { variants, nominal, runs, draws, velocity_limited })
}

/// The report of each variant, paired with its null-off twin where there is one.
pub(crate) fn reports(o: &Outcome) -> Vec<VariantReport> {
    o.variants
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let twin = (!v.null_off).then(|| o.variants.iter().position(|w| w.controller == v.controller && w.null_off)).flatten();
            report(&o.runs[i], twin.map(|t| o.runs[t].as_slice()))
        })
        .collect()
}

fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// A nominal run's metrics in the units of the report (deg, mm).
pub(crate) fn nominal_json(m: &RunMetrics) -> Value {
    let deg = 180.0 / std::f64::consts::PI;
    json!({
        "diverged": m.diverged,
        "saturated": m.saturated,
        "peak_orientation_deg": finite(m.peak_orientation_rad * deg),
        "peak_position_mm": finite(m.peak_position_m * 1e3),
        "exit_orientation_deg": finite(m.exit_orientation_rad * deg),
        "exit_spike_rad_s2": finite(m.exit_spike_rad_s2),
        "joint_limit_violations": m.limit_violations,
        "max_limit_excess_rad": finite(m.max_limit_excess_rad),
        "max_speed_ratio": finite(m.max_speed_ratio),
        "hold_drift_rad": m.hold_drift_rad.map(finite),
    })
}

/// `campaign.json`'s object.
pub(crate) fn to_json(scenario: &Scenario, o: &Outcome, reps: &[VariantReport], seed: u64) -> Result<Value, CliError> {
    let mut per = serde_json::Map::new();
    for (i, v) in o.variants.iter().enumerate() {
        per.insert(
            v.label(),
            json!({
                "controller": v.controller,
                "null_motion_off": v.null_off,
                "nominal": nominal_json(&o.nominal[i]),
                "perturbed": serde_json::to_value(&reps[i]).map_err(|e| CliError::Other(e.to_string()))?,
            }),
        );
    }
    Ok(json!({
        "scenario": scenario.name,
        "runs": o.draws.len(),
        "seed": seed,
        "ranges": serde_json::to_value(&scenario.campaign).map_err(|e| CliError::Other(e.to_string()))?,
        "variants": Value::Object(per),
    }))
}

fn markdown(scenario: &Scenario, o: &Outcome, reps: &[VariantReport], seed: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Campaign: {} ({} perturbed runs, seed {seed})\n", scenario.name, o.draws.len());
    let _ = writeln!(s, "{}\n", class_text(&scenario.campaign));
    let _ = writeln!(
        s,
        "| controller | nominal peak orient. [deg] | perturbed peak orient. median / p95 / max [deg] | nominal peak pos. [mm] | perturbed peak pos. median / p95 / max [mm] | exit error median / max [deg] | exit spike median / max [rad/s²] | divergences | saturated runs | null off better |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let deg = 180.0 / std::f64::consts::PI;
    for (i, v) in o.variants.iter().enumerate() {
        let (n, p) = (&o.nominal[i], &reps[i]);
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} / {:.4} / {:.4} | {:.4} | {:.4} / {:.4} / {:.4} | {:.4} / {:.4} | {:.3} / {:.3} | {} | {} | {} |",
            v.label(),
            n.peak_orientation_rad * deg,
            p.peak_orientation_deg.median,
            p.peak_orientation_deg.p95,
            p.peak_orientation_deg.max,
            n.peak_position_m * 1e3,
            p.peak_position_mm.median,
            p.peak_position_mm.p95,
            p.peak_position_mm.max,
            p.exit_orientation_deg.median,
            p.exit_orientation_deg.max,
            p.exit_spike_rad_s2.median,
            p.exit_spike_rad_s2.max,
            p.divergences,
            p.saturated_runs,
            p.null_off_better_share.map_or("–".into(), |x| format!("{:.1} %", 100.0 * x)),
        );
    }
    let _ = writeln!(s, "\nJoint limits and the final hold, nominal and over the same perturbed runs:\n");
    s.push_str(&limits_table(o, reps));
    s.push_str(&worst_runs_table(scenario, o, reps, seed));
    s
}

/// The run with each variant's largest peak errors, speed ratio and hold drift, for
/// `--replay`.
fn worst_runs_table(scenario: &Scenario, o: &Outcome, reps: &[VariantReport], seed: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nThe run with each largest figure (numbered from 1; `sroc campaign {} --seed {seed} --replay N --controllers C --out DIR` re-runs it with full outputs, an sr-* controller's null-off twin into DIR/C-null-off/):\n",
        scenario.origin
    );
    let _ = writeln!(s, "| controller | peak orient. | peak pos. | max \\|q̇\\|/limit | hold drift |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|");
    let run = |st: Option<&Stats>| st.and_then(|st| st.worst_run).map_or("–".to_string(), |k| k.to_string());
    for (i, v) in o.variants.iter().enumerate() {
        let p = &reps[i];
        let speed = if o.velocity_limited { run(Some(&p.max_speed_ratio)) } else { "–".into() };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            v.label(),
            run(Some(&p.peak_orientation_deg)),
            run(Some(&p.peak_position_mm)),
            speed,
            run(p.hold_drift_rad.as_ref())
        );
    }
    s
}

/// The table of joint limits, speeds and the final hold per variant: limit-violating ticks
/// (nominal) and runs (perturbed), the limit excess, `max |q̇|/limit` and the hold drift (shared
/// by `campaign.md` and the demo's robustness section).
pub(crate) fn limits_table(o: &Outcome, reps: &[VariantReport]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| controller | limit-violating ticks, nominal | limit-violating runs | limit excess median / max [rad] | max \\|q̇\\|/limit nominal / median / max | hold drift nominal / median / max [rad] |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
    let sci = |x: f64| if x == 0.0 { "0".to_string() } else { format!("{x:.2e}") };
    for (i, v) in o.variants.iter().enumerate() {
        let (n, p) = (&o.nominal[i], &reps[i]);
        let drift = match (n.hold_drift_rad.map(finite), &p.hold_drift_rad) {
            (Some(d), Some(st)) => format!("{} / {} / {}", sci(d), sci(st.median), sci(st.max)),
            (None, Some(st)) => format!("– / {} / {}", sci(st.median), sci(st.max)),
            (Some(d), None) => format!("{} / – / –", sci(d)),
            (None, None) => "–".into(),
        };
        let speed = if o.velocity_limited {
            format!("{:.3} / {:.3} / {:.3}", finite(n.max_speed_ratio), p.max_speed_ratio.median, p.max_speed_ratio.max)
        } else {
            "– (no velocity limit)".into()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} | {} | {} |",
            v.label(),
            n.limit_violations,
            p.limit_violation_runs,
            sci(p.max_limit_excess_rad.median),
            sci(p.max_limit_excess_rad.max),
            speed,
            drift,
        );
    }
    s
}

/// The perturbation class of `r`, in one sentence.
pub(crate) fn class_text(r: &Ranges) -> String {
    format!(
        "Perturbations drawn uniformly per run: encoder noise σ_q ≤ {} rad, σ_q̇ ≤ {} rad/s; delay 0–{} ticks; masses × [{}, {}], inertias × [{}, {}]; \
         COM offsets ≤ {} m; extra viscous friction ≤ {} × torque limit per rad/s; Coulomb friction ≤ {} × torque limit. \
         Every controller runs under the same draws.",
        r.noise_q, r.noise_qd, r.delay_ticks, r.mass_scale[0], r.mass_scale[1], r.inertia_scale[0], r.inertia_scale[1], r.com_offset,
        r.viscous_fraction, r.coulomb_fraction
    )
}

/// Strip plot: one column per variant, one dot per perturbed run (peak orientation error, log
/// scale; the peak position error where no run has an orientation error, as on a planar arm),
/// the nominal run as a black bar.
fn plot(path: &Path, title: &str, o: &Outcome) -> Result<(), Box<dyn std::error::Error>> {
    register_fonts();
    let deg = 180.0 / std::f64::consts::PI;
    let positive = |x: &f64| x.is_finite() && *x > 0.0;
    let every = || o.runs.iter().flatten().chain(o.nominal.iter());
    let orientation = |r: &RunMetrics| r.peak_orientation_rad * deg;
    let position = |r: &RunMetrics| r.peak_position_m * 1e3;
    let (value, y_desc): (&dyn Fn(&RunMetrics) -> f64, &str) = if every().map(orientation).any(|x| positive(&x)) {
        (&orientation, "peak orientation error [deg]")
    } else {
        (&position, "peak position error [mm]")
    };
    // Decades from the smallest positive value to the largest (at least one; 1e-6 to 1e-5 where
    // no run has a positive value: the range must be finite, or the axis' key points never end).
    let (min, max) = every().map(value).filter(positive).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (min, max) = if min <= max { (min, max) } else { (1e-6, 1e-5) };
    let lo = min.max(1e-6).log10().floor();
    let hi = max.max(1e-5).log10().ceil().max(lo + 1.0);
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let nv = o.variants.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22).into_font().style(FontStyle::Bold))
        .margin(14)
        .x_label_area_size(70)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5f64..(nv as f64 - 0.5), lo..hi)?;
    let labels: Vec<String> = o.variants.iter().map(|v| v.label()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(nv.max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .y_label_formatter(&|y| format!("1e{}", y.round() as i64))
        .y_labels((hi - lo) as usize + 1)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for (i, runs) in o.runs.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        let n = runs.len().max(1) as f64;
        chart.draw_series(runs.iter().enumerate().filter_map(|(k, r)| {
            let y = value(r);
            // Deterministic jitter across the column.
            positive(&y).then(|| Circle::new((i as f64 - 0.3 + 0.6 * (k as f64 + 0.5) / n, y.log10()), 3, c.mix(0.6).filled()))
        }))?;
        let y = value(&o.nominal[i]);
        if positive(&y) {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(i as f64 - 0.4, y.log10()), (i as f64 + 0.4, y.log10())],
                BLACK.stroke_width(3),
            )))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Runs the command.
pub fn run(a: &CampaignArgs) -> Result<(), CliError> {
    if a.runs == 0 || a.runs > MAX_RUNS {
        return Err(CliError::Input(format!("--runs: expected 1 to {MAX_RUNS} runs, got {}", a.runs)));
    }
    let scenario = Scenario::load(&a.scenario)?;
    let controllers = a.controllers.clone().unwrap_or_else(|| vec!["sr-osc".into(), "osc-dls".into()]);
    if controllers.is_empty() {
        return Err(CliError::Input("--controllers: expected at least one controller".into()));
    }
    let variants = variants(&controllers)?;
    if let Some(n) = a.replay {
        return replay(a, &scenario, &controllers, n);
    }
    create_out(&a.out)?;
    let o = run_all(&scenario, variants, a.runs, a.seed, true)?;
    let reps = reports(&o);
    let j = to_json(&scenario, &o, &reps, a.seed)?;
    write_json(&a.out.join("campaign.json"), &j)?;
    let md = markdown(&scenario, &o, &reps, a.seed);
    write_file(&a.out.join("campaign.md"), &md)?;
    let png = a.out.join("campaign.png");
    plot(&png, &format!("{}: {} perturbed runs per controller", scenario.name, a.runs), &o)
        .map_err(|e| CliError::Other(format!("cannot draw '{}': {e}", png.display())))?;
    if a.json {
        return args::print_json(&j);
    }
    print!("{md}");
    println!("\nwrote {}/{{campaign.json, campaign.md, campaign.png}}", a.out.display());
    Ok(())
}

/// Creates the output directory (an input error: `--out` names it).
fn create_out(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Input(format!("--out: cannot create directory '{}': {e}", dir.display())))
}

/// Writes `text` to `path`, naming the file in the error.
fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::Other(format!("cannot write '{}': {e}", path.display())))
}

/// Writes `v` to `path` as pretty JSON with a final newline.
fn write_json(path: &Path, v: &Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(v).map_err(|e| CliError::Other(e.to_string()))?;
    write_file(path, &(text + "\n"))
}

/// `--replay N`: run `n` (from 1) of the draws seeded `a.seed`, every controller with the full
/// outputs of `sroc simulate`, and the draw itself in `draw.json`.
fn replay(a: &CampaignArgs, scenario: &Scenario, controllers: &[String], n: usize) -> Result<(), CliError> {
    if n == 0 || n > MAX_RUNS {
        return Err(CliError::Input(format!("--replay: expected a run number from 1 to {MAX_RUNS}, got {n}")));
    }
    let model = scenario.robot()?;
    let d = draw(&scenario.campaign, &model, a.seed, n - 1);
    let p = perturbed(scenario, &d);
    create_out(&a.out)?;
    let draw_json = json!({
        "scenario": scenario.name,
        "seed": a.seed,
        "run": n,
        "draw": serde_json::to_value(&d).map_err(|e| CliError::Other(e.to_string()))?,
    });
    write_json(&a.out.join("draw.json"), &draw_json)?;
    let mut summaries = serde_json::Map::new();
    let mut lines = Vec::new();
    for v in variants(controllers)? {
        let c = &v.controller;
        let (dir, p) = if v.null_off {
            let mut off = p.clone();
            off.controller.null_motion = Some("off".into());
            (a.out.join(format!("{c}-null-off")), off)
        } else {
            (a.out.join(c), p.clone())
        };
        let sim = p.build(Some(c))?;
        let data = crate::simulate::RunData::run(c, &p, sim, Some(&dir), None)?;
        data.write(&dir)?;
        let s = &data.summary;
        lines.push(format!(
            "{}: peak position error {:.4} mm, peak orientation error {:.4}°, hold drift {}{} -> {}/",
            v.label(),
            s.max_position_error_m * 1e3,
            s.max_orientation_error_rad.to_degrees(),
            s.hold_drift_rad.map_or("n/a".into(), |x| format!("{x:.3e} rad")),
            if s.diverged { ", DIVERGED" } else { "" },
            dir.display()
        ));
        summaries.insert(v.label(), data.summary_json());
    }
    if a.json {
        return args::print_json(
            &json!({ "scenario": scenario.name, "seed": a.seed, "run": n, "draw": draw_json["draw"], "summaries": summaries }),
        );
    }
    println!("{}: run {n} of the draws seeded {}", scenario.name, a.seed);
    for l in lines {
        println!("{l}");
    }
    println!("wrote {}/draw.json", a.out.display());
    Ok(())
}

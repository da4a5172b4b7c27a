//! `sroc discover`: finds a robot's singularity catalog automatically ([`sroc::discover`]) and
//! writes it as a catalog file (`[[singularities]]` tables a robot file can `include`), with a
//! Markdown report (or JSON) of the evidence. The stages that loop over samples run in parallel
//! (rayon) with a progress bar on stderr.

use crate::args;
use crate::CliError;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::{json, Value};
use sroc::discover::{
    describe_direction, discover, frame_text, DirectionCandidate, DiscoverOptions, Discovery, Executor, Found, Part, Stage,
};
use sroc::model::{FrameId, LostDirection, Measure, SingularityType};
use sroc_io::robot_file::{catalog_toml, CatalogMeta};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `sroc discover`.
#[derive(Args)]
pub struct DiscoverArgs {
    #[command(flatten)]
    robot: args::RobotArgs,
    /// Random configurations to sample and converge onto the singular locus (at least 10).
    #[arg(long, default_value_t = 2000)]
    samples: usize,
    /// Seed of the sampling: the same seed gives the same catalog.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Catalog file to write (TOML: a [catalog] table and [[singularities]] tables; a robot file
    /// loads it with `include = "FILE"`).
    #[arg(long)]
    out: PathBuf,
    /// Threshold rule: s0 is where sigma_min rises to this fraction of its typical (median)
    /// value, walking off the locus (in (0, 1)).
    #[arg(long, default_value_t = 0.25, allow_hyphen_values = true)]
    fraction: f64,
    /// Override a discovered singularity's threshold: NAME=S0 (repeatable), e.g. wrist=0.1.
    #[arg(long = "threshold", value_name = "NAME=S0")]
    thresholds: Vec<String>,
    /// Also write the Markdown report to this file.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Print one JSON object instead of the Markdown report.
    #[arg(long)]
    json: bool,
}

/// The rayon executor with a progress bar per stage (hidden when stderr is not a terminal).
pub(crate) struct Parallel;

impl Executor for Parallel {
    fn map<T: Sync, R: Send>(&self, stage: Stage, items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
        let pb = ProgressBar::new(items.len() as u64);
        let template = format!("discover: {:<9} {{bar:40.cyan/blue}} {{pos}}/{{len}}, {{elapsed}} elapsed, eta {{eta}}", stage.label());
        if let Ok(style) = ProgressStyle::with_template(&template) {
            pb.set_style(style.progress_chars("##-"));
        }
        let out = items
            .par_iter()
            .map(|x| {
                let r = f(x);
                pb.inc(1);
                r
            })
            .collect();
        pb.finish_and_clear();
        out
    }
}

/// `NAME=S0` pairs.
fn parse_thresholds(v: &[String]) -> Result<Vec<(String, f64)>, CliError> {
    v.iter()
        .map(|t| {
            let (name, val) =
                t.split_once('=').ok_or_else(|| CliError::Input(format!("--threshold: expected NAME=S0 (e.g. wrist=0.1), got '{t}'")))?;
            let x: f64 = val.trim().parse().map_err(|_| CliError::Input(format!("--threshold: '{val}' in '{t}' is not a number")))?;
            if !(x.is_finite() && x > 0.0) {
                return Err(CliError::Input(format!("--threshold: expected a finite threshold > 0 in '{t}', got {x}")));
            }
            Ok((name.trim().to_string(), x))
        })
        .collect()
}

/// A number for text output (`-` for a non-finite one).
fn num(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.*e}", digits.min(3))
    } else {
        format!("{x:.digits$}")
    }
}

/// A finite number or JSON null.
fn jnum(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn type_name(t: SingularityType) -> &'static str {
    match t {
        SingularityType::I => "I",
        SingularityType::II => "II",
    }
}

fn frame_json(f: FrameId) -> Value {
    match f {
        FrameId::Base => json!(0),
        FrameId::Link(k) => json!(k),
        FrameId::Flange => json!("flange"),
    }
}

/// A measure as the robot file's `measure` table, in JSON.
fn measure_json(m: &Measure) -> Value {
    const AX: [&str; 3] = ["x", "y", "z"];
    match *m {
        Measure::JointSine { joint, offset, scale } => json!({"kind": "joint-sine", "joint": joint + 1, "offset": offset, "scale": scale}),
        Measure::PointCoordinate { frame, axis, scale } => {
            json!({"kind": "point-coordinate", "frame": frame_json(frame), "axis": AX[axis], "scale": scale})
        }
        Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => json!({
            "kind": "link-point-coordinate", "link": frame_json(link), "point": point.as_slice(), "frame": frame_json(frame),
            "axis": AX[axis], "offset": offset, "scale": scale
        }),
        Measure::TaskDeterminant => json!({"kind": "task-determinant"}),
        Measure::SigmaMin => json!({"kind": "sigma-min"}),
    }
}

fn direction_json(d: &LostDirection) -> Value {
    match d {
        LostDirection::InFrame(v) => json!({"kind": "in-frame", "vector": v.as_slice()}),
        LostDirection::ScrewInFrame(v) => json!({"kind": "screw-in-frame", "vector": v.as_slice()}),
        LostDirection::TowardControlPoint { from } => json!({"kind": "toward-control-point", "from": frame_json(*from)}),
        LostDirection::LinearBlock { joints } => json!({"kind": "linear-block", "joints": joints}),
        LostDirection::Svd => json!({"kind": "svd"}),
    }
}

fn candidate_json(c: &DirectionCandidate) -> Value {
    json!({
        "direction": direction_json(&c.direction),
        "frame": frame_json(c.frame),
        "text": describe_direction(&c.direction, c.frame),
        "part": match c.part {
            Part::Whole => "whole",
            Part::Rotation => "rotation",
            Part::Translation => "translation",
        },
        "fixed_in_frame": jnum(c.fixed),
        "exact": c.is_exact(),
        "min_cos": jnum(c.min_cos),
        "mean_cos": jnum(c.mean_cos),
    })
}

fn joints_text(j: &[usize]) -> String {
    j.iter().map(|k| format!("q{}", k + 1)).collect::<Vec<_>>().join(", ")
}

fn found_json(f: &Found) -> Value {
    let d = &f.decl;
    let mut cands: Vec<&DirectionCandidate> = f.direction.candidates.iter().collect();
    cands.sort_by(|a, b| b.min_cos.total_cmp(&a.min_cos));
    json!({
        "name": d.name,
        "type": type_name(d.kind),
        "boundary": d.boundary,
        "threshold": d.threshold,
        "associated_joint": d.associated_joint + 1,
        "frame": frame_json(d.frame),
        "measure": measure_json(&d.measure),
        "direction": direction_json(&d.direction),
        "locus": {
            "codim": f.locus.codim,
            "joints": f.locus.joints.iter().map(|j| j + 1).collect::<Vec<_>>(),
            "points": f.locus.points,
            "rotational": f.locus.rotational,
        },
        "factor": {
            "formula": f.factor.description,
            "residual_rad": jnum(f.factor.residual),
            "normal_alignment": jnum(f.factor.alignment),
            "scale_rule": f.factor.scale_rule,
            "alternatives": f.factor.alternatives,
            "verification": {
                "tried": f.factor.verification.tried,
                "projected": f.factor.verification.projected,
                "singular": f.factor.verification.singular,
                "regular": f.factor.verification.regular,
                "max_relative_sigma": jnum(f.factor.verification.max_relative_sigma),
            },
        },
        "threshold_rule": {
            "rule": f.threshold.rule,
            "rule_value": jnum(f.threshold.rule_value),
            "crossings": f.threshold.crossings,
            "range": [jnum(f.threshold.range.0), jnum(f.threshold.range.1)],
            "overridden": f.threshold.overridden,
        },
        "direction_evidence": {
            "text": describe_direction(&d.direction, d.frame),
            "exact": f.direction.exact,
            "min_cos": jnum(f.direction.chosen_min_cos),
            "best_in_frame": candidate_json(&f.direction.best_in_frame),
            "candidates": cands.iter().map(|c| candidate_json(c)).collect::<Vec<_>>(),
        },
        "type_evidence": {
            "votes_type_i": f.kind.votes.0,
            "votes_type_ii": f.kind.votes.1,
            "escape_rate": {"min": jnum(f.kind.escape.0), "median": jnum(f.kind.escape.1), "max": jnum(f.kind.escape.2)},
            "turn_rate_median": jnum(f.kind.turn),
            "rule": "classify: type I if some null motion escapes, |∇s·δq|/|∇s| > 0.05",
        },
        "joint_evidence": {
            "rule": f.joint.rule,
            "null_weight": f.joint.null_weight.iter().map(|x| jnum(*x)).collect::<Vec<_>>(),
            "turn_rate": f.joint.turn_rate.iter().map(|x| jnum(*x)).collect::<Vec<_>>(),
        },
        "boundary_evidence": {
            "tested": f.boundary.tested,
            "one_sided": f.boundary.one_sided,
            "both": f.boundary.both,
            "neither": f.boundary.neither,
            "outward_reached_by_another_branch": f.boundary.outward_elsewhere,
            "rule": "boundary when, at most tested locus points, exactly one of x* ± 0.01 u is reachable within the configuration branch (IK seeded within 0.05 rad; solutions whose joints the locus depends on within 0.5 rad)",
        },
    })
}

/// The JSON report.
fn report_json(d: &Discovery, seconds: f64, out: &str) -> Value {
    json!({
        "robot": d.robot,
        "dof": d.dof,
        "task_rows": d.task_rows,
        "control_point": d.control_point,
        "samples": d.options.samples,
        "seed": d.options.seed,
        "threshold_fraction": d.options.threshold_fraction,
        "catalog_file": out,
        "seconds": seconds,
        "typical_sigma_min": jnum(d.typical_sigma),
        "converged": d.converged,
        "intersections": d.intersections,
        "unexplained": d.unexplained,
        "coverage": {
            "fresh_samples": d.coverage.samples,
            "fresh_locus_points": d.coverage.points,
            "explained": d.coverage.explained,
            "max_relative_sigma": jnum(d.coverage.max_relative_sigma),
        },
        "singularities": d.singularities.iter().map(found_json).collect::<Vec<_>>(),
        "unidentified": d.unidentified.iter().map(|u| json!({
            "locus": {"codim": u.locus.codim, "joints": u.locus.joints.iter().map(|j| j + 1).collect::<Vec<_>>(), "points": u.locus.points, "rotational": u.locus.rotational},
            "reason": u.reason,
            "conditions": u.conditions,
            "conditions_verified": u.verification.map(|v| json!({
                "tried": v.tried, "projected": v.projected, "singular": v.singular, "regular": v.regular,
                "max_relative_sigma": jnum(v.max_relative_sigma),
            })),
            "best_direction": candidate_json(&u.best_direction),
        })).collect::<Vec<_>>(),
    })
}

/// The Markdown report.
fn report_markdown(d: &Discovery, seconds: f64, out: &str) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "# sroc discover: {} ({} joints, {} task rows, control point '{}')\n\n",
        d.robot, d.dof, d.task_rows, d.control_point
    ));
    s.push_str(&format!(
        "{} samples (seed {}), {} converged onto the locus, {} at intersections of loci, {} unexplained; typical σ_min {}; {} s. Catalog: `{out}`.\n\n",
        d.options.samples,
        d.options.seed,
        d.converged,
        d.intersections,
        d.unexplained,
        num(d.typical_sigma, 4),
        num(seconds, 1)
    ));
    if d.singularities.is_empty() {
        s.push_str("No catalog entry: no codimension-1 locus with a verified factor.\n\n");
    } else {
        s.push_str("| name | factor s(q) | fit residual (rad) | verified (singular / projected) | s0 | frame | lost direction | joint | type (escape rate median [min, max]; votes I/II) | boundary (one-sided / tested) | locus points (joints) |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for f in &d.singularities {
            let e = &f.kind.escape;
            s.push_str(&format!(
                "| {} | {} | {} | {} / {} | {}{} | {} | {}{} | q{} | {} ({} [{}, {}]; {}/{}) | {} ({}/{}) | {} ({}) |\n",
                f.decl.name,
                f.factor.description,
                num(f.factor.residual, 1),
                f.factor.verification.singular,
                f.factor.verification.projected,
                num(f.decl.threshold, 4),
                if f.threshold.overridden { " (given)" } else { "" },
                frame_text(f.decl.frame),
                describe_direction(&f.decl.direction, f.decl.frame),
                if f.direction.exact { String::new() } else { " (no fixed-frame form is exact)".to_string() },
                f.decl.associated_joint + 1,
                type_name(f.decl.kind),
                num(e.1, 3),
                num(e.0, 3),
                num(e.2, 3),
                f.kind.votes.0,
                f.kind.votes.1,
                if f.decl.boundary { "yes" } else { "no" },
                f.boundary.one_sided,
                f.boundary.tested,
                f.locus.points,
                joints_text(&f.locus.joints),
            ));
        }
        s.push('\n');
        for f in &d.singularities {
            s.push_str(&format!("- **{}**: scale {}; threshold rule: {}", f.decl.name, f.factor.scale_rule, f.threshold.rule));
            if f.threshold.overridden {
                s.push_str(&format!(" (rule value {}, overridden)", num(f.threshold.rule_value, 4)));
            }
            s.push_str(&format!("; joint: {}", f.joint.rule));
            if !f.factor.alternatives.is_empty() {
                s.push_str(&format!("; other factors vanishing on the locus: {}", f.factor.alternatives.join("; ")));
            }
            s.push_str(".\n");
        }
        s.push('\n');
    }
    if !d.unidentified.is_empty() {
        s.push_str("Loci without a catalog entry:\n\n");
        s.push_str("| codim | joints | points | lost direction | reason | independent conditions vanishing on it | their common zero set singular (of projected) |\n|---|---|---|---|---|---|---|\n");
        for u in &d.unidentified {
            s.push_str(&format!(
                "| {} | {} | {} | {} (best fixed frame: {}, min cos {}) | {} | {} | {} |\n",
                u.locus.codim,
                joints_text(&u.locus.joints),
                u.locus.points,
                if u.locus.rotational { "rotation" } else { "translation" },
                describe_direction(&u.best_direction.direction, u.best_direction.frame),
                num(u.best_direction.min_cos, 3),
                u.reason,
                if u.conditions.is_empty() {
                    "-".to_string()
                } else if u.conditions.len() < u.locus.codim {
                    format!("{}; the other is of no catalog kind", u.conditions.join("; "))
                } else {
                    u.conditions.join("; ")
                },
                match u.verification {
                    Some(v) => format!("{} of {} ({} regular)", v.singular, v.projected, v.regular),
                    None => "-".into(),
                },
            ));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "Coverage on fresh samples: {} of {} fresh locus points explained by the catalog (max σ_min/σ_max there {}).\n",
        d.coverage.explained,
        d.coverage.points,
        num(d.coverage.max_relative_sigma, 1)
    ));
    s
}

/// The catalog file's comment lines for one entry.
fn entry_comments(f: &Found) -> Vec<String> {
    let e = &f.kind.escape;
    vec![
        format!(
            "s(q) = {}   ({} locus points on {}; scale: {})",
            f.factor.description,
            f.locus.points,
            joints_text(&f.locus.joints),
            f.factor.scale_rule
        ),
        format!(
            "fit: |s|/|∇s| ≤ {} rad on the locus; verified: {} of {} fresh projections onto s = 0 singular, {} regular",
            num(f.factor.residual, 1),
            f.factor.verification.singular,
            f.factor.verification.projected,
            f.factor.verification.regular
        ),
        format!("threshold: {}", if f.threshold.overridden { "given on the command line".to_string() } else { f.threshold.rule.clone() }),
        format!(
            "direction: {}{}",
            describe_direction(&f.decl.direction, f.decl.frame),
            if f.direction.exact {
                " (exact on the locus)".to_string()
            } else {
                " (no fixed-frame form is exact on the locus)".to_string()
            }
        ),
        format!(
            "type {}: escape rate median {} [{}, {}], votes I/II {}/{}; boundary: {} of {} points one-sided",
            type_name(f.decl.kind),
            num(e.1, 3),
            num(e.0, 3),
            num(e.2, 3),
            f.kind.votes.0,
            f.kind.votes.1,
            f.boundary.one_sided,
            f.boundary.tested
        ),
    ]
}

/// The catalog file of a discovery: header comments (what was found, what was not), the
/// `[catalog]` table (`source`: the command that made it) and the commented entries.
pub(crate) fn catalog_text(d: &Discovery, source: String) -> String {
    let mut header = vec![
        format!("Singularity catalog of {} (control point '{}'), discovered by `sroc discover`.", d.robot, d.control_point),
        format!(
            "{} samples, seed {}: {} locus points, {} entries; {} of {} fresh locus points explained.",
            d.options.samples,
            d.options.seed,
            d.converged,
            d.singularities.len(),
            d.coverage.explained,
            d.coverage.points
        ),
        "Include it in a robot file with `include = \"<this file>\"` (its control point must be the one named below).".into(),
    ];
    for u in &d.unidentified {
        header.push(format!(
            "Not written: a codimension-{} locus on {} ({} points): {}.",
            u.locus.codim,
            joints_text(&u.locus.joints),
            u.locus.points,
            u.reason
        ));
    }
    let meta =
        CatalogMeta { robot: Some(d.robot.clone()), dof: Some(d.dof), control_point: Some(d.control_point.clone()), source: Some(source) };
    let entries: Vec<_> = d.singularities.iter().map(|f| (f.decl.clone(), entry_comments(f))).collect();
    catalog_toml(&header, &meta, &entries)
}

/// Runs the command.
pub fn run(a: &DiscoverArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    if a.samples < 10 {
        return Err(CliError::Input(format!("--samples: expected at least 10, got {}", a.samples)));
    }
    if !(a.fraction > 0.0 && a.fraction < 1.0) {
        return Err(CliError::Input(format!("--fraction: expected a fraction in (0, 1), got {}", a.fraction)));
    }
    let opts = DiscoverOptions {
        samples: a.samples,
        seed: a.seed,
        threshold_fraction: a.fraction,
        thresholds: parse_thresholds(&a.thresholds)?,
        ..DiscoverOptions::default()
    };
    let start = Instant::now();
    let d = discover(&model, &opts, &Parallel).map_err(|e| match e {
        sroc::discover::DiscoverError::UnknownName { .. } => CliError::Input(format!("--threshold: {e}")),
        other => CliError::Input(other.to_string()),
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let out = a.out.display().to_string();
    let mut source = format!("sroc discover --robot {} --samples {} --seed {}", a.robot.robot, a.samples, a.seed);
    if let Some(t) = &a.robot.chain.tip {
        source.push_str(&format!(" --tip {t}"));
    }
    if let Some(b) = &a.robot.chain.base {
        source.push_str(&format!(" --base {b}"));
    }
    let text = catalog_text(&d, source);
    if let Some(dir) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| CliError::Other(format!("--out: cannot create {}: {e}", dir.display())))?;
    }
    std::fs::write(&a.out, text).map_err(|e| CliError::Other(format!("--out: cannot write {out}: {e}")))?;
    let md = report_markdown(&d, seconds, &out);
    if let Some(r) = &a.report {
        std::fs::write(r, &md).map_err(|e| CliError::Other(format!("--report: cannot write {}: {e}", r.display())))?;
    }
    if a.json {
        return args::print_json(&report_json(&d, seconds, &out));
    }
    print!("{md}");
    Ok(())
}

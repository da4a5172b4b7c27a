//! `sroc singularities`: the singularity measures of a robot at one configuration, the state of
//! its declared singularity catalog, and a numerical type test of the exactly singular entries.

use crate::args::{self, fmt_row};
use crate::CliError;
use clap::Args;
use serde_json::{json, Value};
use sroc::kinematics::forward_kinematics;
use sroc::model::{FrameId, SingularityType};
use sroc::singularity::{classify, measures, region_state};

/// Arguments of `sroc singularities`.
#[derive(Args)]
pub struct SingularitiesArgs {
    #[command(flatten)]
    robot: args::RobotArgs,
    /// Joint positions: comma-separated radians (e.g. 0,-0.5,1.2,0,0.3,0) or a pose name (qz).
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Singular-value tolerance: directions with σ < tol count as lost.
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    tol: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// `"I"` or `"II"`.
fn type_name(t: SingularityType) -> &'static str {
    match t {
        SingularityType::I => "I",
        SingularityType::II => "II",
    }
}

/// A DH frame as users count it: 0 for the base, `k` for link frame `k`, `"flange"`.
fn frame_json(f: FrameId) -> Value {
    match f {
        FrameId::Base => json!(0),
        FrameId::Link(k) => json!(k),
        FrameId::Flange => json!("flange"),
    }
}

fn frame_text(f: FrameId) -> String {
    match f {
        FrameId::Base => "0".into(),
        FrameId::Link(k) => k.to_string(),
        FrameId::Flange => "flange".into(),
    }
}

/// A singularity holds exactly (and is worth classifying) when `|s_k| < 1e-6 (1 + s0_k)`.
fn exactly_singular(value: f64, threshold: f64) -> bool {
    value.abs() < 1e-6 * (1.0 + threshold)
}

/// Runs the command.
pub fn run(a: &SingularitiesArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    let n = model.dof();
    let q = args::joint_vector(&model, "--q", &a.q)?;
    if !(a.tol.is_finite() && a.tol > 0.0) {
        return Err(CliError::Input(format!("--tol: expected a finite positive singular-value tolerance, got {}", a.tol)));
    }
    let kin = forward_kinematics(&model, &q);
    let m = measures(&model, &kin);
    let st = region_state(&model, &kin);
    let task_m = m.task.m;
    let sigma: Vec<f64> = m.svd.sigma.as_slice()[..task_m].to_vec();
    let rank_loss = m.svd.rank_loss(a.tol);
    let (dirs, nd) = m.degenerate_directions(a.tol);
    let dirs: Vec<Vec<f64>> = dirs[..nd].iter().map(|d| d.as_slice().to_vec()).collect();
    let (nulls, nn) = m.null_motions(a.tol);
    let nulls: Vec<Vec<f64>> = nulls[..nn].iter().map(|v| v.as_slice()[..n].to_vec()).collect();
    let catalog = if model.singularities().is_empty() { "svd" } else { "declared" };
    let measure_name = if task_m == n { "det J_t" } else { "det(J_t J_t^T)" };

    struct Row {
        name: String,
        kind: SingularityType,
        boundary: bool,
        value: f64,
        threshold: f64,
        active: bool,
        direction: Vec<f64>,
        frame: FrameId,
        joint: usize,
        classified: Option<sroc::singularity::Classification>,
    }
    let rows: Vec<Row> = st
        .entries()
        .iter()
        .map(|e| {
            let d = &model.singularities()[e.index];
            Row {
                name: d.name.clone(),
                kind: d.kind,
                boundary: d.boundary,
                value: e.value,
                threshold: d.threshold,
                active: e.active,
                direction: e.direction_base.as_slice().to_vec(),
                frame: d.frame,
                joint: d.associated_joint + 1,
                classified: exactly_singular(e.value, d.threshold).then(|| classify(&model, &q, d, a.tol)),
            }
        })
        .collect();

    args::finite("singularity measure", &[m.s, m.manipulability, m.sigma_min])?;
    args::finite("singular values", &sigma)?;
    args::finite("lost directions", &dirs.concat())?;
    args::finite("null motions", &nulls.concat())?;
    for r in &rows {
        args::finite(&format!("catalog entry '{}'", r.name), &[&r.direction[..], &[r.value, r.threshold]].concat())?;
        if let Some(c) = r.classified {
            args::finite(&format!("type test of '{}'", r.name), &[c.escape_rate, c.turn_rate])?;
        }
    }
    if a.json {
        let sings: Vec<Value> = rows
            .iter()
            .map(|r| {
                json!({
                    "name": r.name,
                    "type": type_name(r.kind),
                    "boundary": r.boundary,
                    "measure": r.value,
                    "threshold": r.threshold,
                    "active": r.active,
                    "direction_base": r.direction,
                    "frame": frame_json(r.frame),
                    "associated_joint": r.joint,
                    "classified_type": r.classified.map(|c| type_name(c.kind)),
                    "escape_rate": r.classified.map(|c| c.escape_rate),
                    "turn_rate": r.classified.map(|c| c.turn_rate),
                })
            })
            .collect();
        let o = json!({
            "robot": model.name(),
            "dof": n,
            "q": q.as_slice()[..n].to_vec(),
            "tol": a.tol,
            "measure_kind": measure_name,
            "measure": m.s,
            "manipulability": m.manipulability,
            "sigma_min": m.sigma_min,
            "condition": m.condition.is_finite().then_some(m.condition),
            "singular_values": sigma,
            "rank_loss": rank_loss,
            "svd_directions": dirs,
            "null_motions": nulls,
            "catalog": catalog,
            "singularities": sings,
        });
        return args::print_json(&o);
    }

    println!("robot {} ({} joints), control point '{}', base frame", model.name(), n, model.control_point().name);
    println!("q [rad]          {}", fmt_row(&q.as_slice()[..n]));
    println!("{measure_name:<16} {:.6e}", m.s);
    println!("manipulability   {:.6e}", m.manipulability);
    println!("sigma_min        {:.6e}", m.sigma_min);
    if m.condition.is_finite() {
        println!("condition        {:.6e}", m.condition);
    } else {
        println!("condition        unbounded (sigma_min = 0)");
    }
    println!("singular values  {}", fmt_row(&sigma));
    println!("rank loss        {rank_loss} (tol {:e})", a.tol);
    if !dirs.is_empty() {
        println!("lost task directions [vx vy vz wx wy wz] (base frame):");
        for d in &dirs {
            println!("  {}", fmt_row(d));
        }
    }
    if !nulls.is_empty() {
        println!("null motions (joint space, unit):");
        for v in &nulls {
            println!("  {}", fmt_row(v));
        }
    }
    if rows.is_empty() {
        println!("catalog: none declared for this robot; the SVD above identifies the singular directions");
        return Ok(());
    }
    println!("catalog: declared");
    println!(
        "  {:<10} {:<4} {:<8} {:>13} {:>8} {:<6} {:<6} {:<5} {:<47} classified (exactly singular only)",
        "name", "type", "boundary", "s_k", "s0_k", "active", "frame", "joint", "direction (base) [vx vy vz wx wy wz]"
    );
    for r in &rows {
        let classified = match r.classified {
            Some(c) => format!("{} (escape {:.3}, turn {:.3})", type_name(c.kind), c.escape_rate, c.turn_rate),
            None => "-".into(),
        };
        println!(
            "  {:<10} {:<4} {:<8} {:>13.6e} {:>8.4} {:<6} {:<6} {:<5} {:<47} {}",
            r.name,
            type_name(r.kind),
            if r.boundary { "yes" } else { "no" },
            r.value,
            r.threshold,
            if r.active { "yes" } else { "no" },
            frame_text(r.frame),
            r.joint,
            r.direction.iter().map(|x| format!("{x:>7.4}")).collect::<Vec<_>>().join(" "),
            classified,
        );
    }
    Ok(())
}

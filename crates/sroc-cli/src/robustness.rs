//! The demo's robustness table (issue 9): small seeded campaigns of `sroc_sim::campaign` on the
//! paper's escape and two other wrist scenarios, nominal against perturbed, per controller; the
//! paper's escape again with the momentum disturbance observer; plus the same motion as the
//! paper's escape started away from the singularity, the floor that the perturbations alone set.
//!
//! Every scenario is read from `scenarios/` in the current directory when it exists, else from a
//! copy embedded in the binary (as the demo's own scenario is).

use crate::campaign::{class_text, limits_table, reports, run_all, to_json, variants, Outcome};
use crate::CliError;
use serde_json::{json, Value};
use sroc_sim::campaign::{Variant, VariantReport};
use sroc_sim::Scenario;
use std::fmt::Write as _;
use std::path::Path;

/// Perturbed runs per controller on the paper's escape (and its floor run).
pub const RUNS: usize = 12;
/// Perturbed runs per controller on each of the other scenarios (keeps the demo at a few
/// seconds).
pub const OTHER_RUNS: usize = 6;
/// Seed of the draws.
pub const SEED: u64 = 1;
/// The controllers compared (each `sr-*` also with its null motion off).
pub const CONTROLLERS: [&str; 2] = ["sr-osc", "osc-dls"];
/// The other scenarios of the table, with their embedded copies: a command purely along the
/// lost direction (the case a noise-picked turning sense fails) and the escape in 0.5 s (the
/// torque-limited one).
const OTHERS: [(&str, &str); 2] = [
    ("scenarios/wrist-lost-direction.toml", include_str!("../../../scenarios/wrist-lost-direction.toml")),
    ("scenarios/wrist-escape-fast.toml", include_str!("../../../scenarios/wrist-escape-fast.toml")),
];
/// The wrist angle q5 (rad) the floor run of the paper's escape starts at instead of 0.
pub const FLOOR_Q5: f64 = 0.5;

/// One campaign of the table.
pub struct Entry {
    /// Row label.
    pub label: String,
    /// The scenario run.
    pub scenario: Scenario,
    /// The runs.
    pub outcome: Outcome,
    /// Their summaries, per variant.
    pub reports: Vec<VariantReport>,
}

fn load(path: &str, embedded: &str) -> Result<Scenario, CliError> {
    let p = Path::new(path);
    Ok(if p.is_file() { Scenario::load(p)? } else { Scenario::parse(embedded, &format!("embedded copy of {path}"))? })
}

/// The paper's escape started at q5 = [`FLOOR_Q5`], outside the wrist region, with the same
/// motion: what the perturbations cost without any singularity.
fn floor_scenario(paper: &Scenario) -> Result<Scenario, CliError> {
    let model = paper.robot()?;
    let mut q = match (&paper.initial.pose, &paper.initial.q) {
        (Some(p), _) => model.pose(p)?,
        (None, Some(q)) => model.joint_vector("initial.q", q)?,
        _ => return Err(CliError::Input(format!("{}: initial: exactly one of `pose` or `q`", paper.origin))),
    };
    if model.dof() < 5 {
        return Err(CliError::Input(format!("{}: the floor run needs a wrist joint 5", paper.origin)));
    }
    q[4] += FLOOR_Q5;
    let mut s = paper.clone();
    s.initial.pose = None;
    s.initial.q = Some(q.iter().take(model.dof()).copied().collect());
    s.name = format!("{} from q5 = {FLOOR_Q5} rad", paper.name);
    Ok(s)
}

/// Runs the table's campaigns: the paper's escape (`paper`, as the demo loaded it) and
/// [`OTHERS`] with [`CONTROLLERS`], then the floor run (sr-osc only: outside every region the
/// null motion does nothing).
pub fn run(paper: &Scenario) -> Result<Vec<Entry>, CliError> {
    let controllers: Vec<String> = CONTROLLERS.iter().map(|c| c.to_string()).collect();
    let mut scenarios = vec![(paper.clone(), RUNS)];
    for (path, text) in OTHERS {
        scenarios.push((load(path, text)?, OTHER_RUNS));
    }
    // The paper's escape with every torque controller compensating what its momentum observer
    // estimates (`sroc::control::Observer`): the floor the perturbations set, lifted.
    let mut observed = paper.clone();
    observed.controller.observer = Some("momentum".into());
    observed.name = format!("{} with the momentum observer", paper.name);
    scenarios.push((observed, RUNS));
    let mut out = Vec::new();
    for (s, n) in scenarios {
        let outcome = run_all(&s, variants(&controllers)?, n, SEED, false)?;
        let reports = reports(&outcome);
        out.push(Entry { label: s.name.clone(), scenario: s, outcome, reports });
    }
    let floor = floor_scenario(paper)?;
    let outcome = run_all(&floor, vec![Variant { controller: "sr-osc".into(), null_off: false }], RUNS, SEED, false)?;
    let reports = reports(&outcome);
    out.push(Entry { label: format!("{} (floor: no singularity)", floor.name), scenario: floor, outcome, reports });
    Ok(out)
}

/// `robustness` of the demo's `summary.json`: each campaign's `campaign.json` object.
pub fn json(entries: &[Entry]) -> Result<Value, CliError> {
    let mut per = serde_json::Map::new();
    for e in entries {
        per.insert(e.label.clone(), to_json(&e.scenario, &e.outcome, &e.reports, SEED)?);
    }
    Ok(json!({ "seed": SEED, "scenarios": Value::Object(per) }))
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The markdown section: the table, then what it says about the targets.
pub fn markdown(entries: &[Entry]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Robustness: nominal against perturbed (seed {SEED})\n");
    if let Some(e) = entries.first() {
        let _ = writeln!(
            s,
            "{} Draw k is the same in every scenario (`sroc_sim::campaign`; `sroc campaign` runs more). \
             \"null off better\": the share of draws in which the same controller with its null motion off had the smaller peak orientation error.\n",
            class_text(&e.scenario.campaign)
        );
    }
    let _ = writeln!(
        s,
        "| scenario | draws | controller | nominal peak orient. [deg] | perturbed peak orient. median / p95 / max [deg] | nominal peak pos. [mm] | perturbed peak pos. median / p95 / max [mm] | divergences | saturated runs | null off better |"
    );
    let _ = writeln!(s, "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for e in entries {
        for (i, v) in e.outcome.variants.iter().enumerate() {
            let (n, p) = (&e.outcome.nominal[i], &e.reports[i]);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} | {:.4} / {:.4} / {:.4} | {:.4} | {:.4} / {:.4} / {:.4} | {} | {} | {} |",
                e.label,
                e.outcome.draws.len(),
                v.label(),
                n.peak_orientation_rad * DEG,
                p.peak_orientation_deg.median,
                p.peak_orientation_deg.p95,
                p.peak_orientation_deg.max,
                n.peak_position_m * 1e3,
                p.peak_position_mm.median,
                p.peak_position_mm.p95,
                p.peak_position_mm.max,
                p.divergences,
                p.saturated_runs,
                p.null_off_better_share.map_or("–".into(), |x| format!("{:.0} %", 100.0 * x)),
            );
        }
    }
    s.push('\n');
    let _ = writeln!(s, "Joint limits, speeds and the final hold, per scenario (nominal, and over the same perturbed runs):\n");
    for e in entries {
        let _ = writeln!(s, "{}:\n", e.label);
        s.push_str(&limits_table(&e.outcome, &e.reports));
        s.push('\n');
    }
    s.push_str(&targets(entries));
    s
}

/// The perturbation targets against the table, generated from the numbers.
fn targets(entries: &[Entry]) -> String {
    let find = |e: &Entry, label: &str| e.outcome.variants.iter().position(|v| v.label() == label);
    let (singular, floor) = entries.split_at(entries.len().saturating_sub(1));
    let mut s = String::from(
        "Issue 9's targets under every perturbation of the class: peak orientation error ≤ 1.5× the unperturbed peak, the null motion never worse than none, \
         0 divergences, 0 saturated ticks. For sr-osc: ",
    );
    let mut parts = Vec::new();
    for e in singular {
        let Some(i) = find(e, "sr-osc") else { continue };
        let (n, p) = (e.outcome.nominal[i].peak_orientation_rad * DEG, &e.reports[i]);
        let ratio = if n > 0.0 { p.peak_orientation_deg.max / n } else { f64::INFINITY };
        parts.push(format!(
            "{}: worst perturbed peak {:.3}° = {}× the nominal {:.4}° (1.5× target {}), null off better in {:.0} % of the draws, {} divergences, {} saturated runs",
            e.label,
            p.peak_orientation_deg.max,
            if ratio.is_finite() { format!("{ratio:.1}") } else { "∞".into() },
            n,
            if ratio <= 1.5 { "met" } else { "**not met**" },
            100.0 * p.null_off_better_share.unwrap_or(0.0),
            p.divergences,
            p.saturated_runs
        ));
    }
    s.push_str(&parts.join("; "));
    s.push_str(". ");
    if let Some(f) = floor.first() {
        if let (Some(i), Some(paper), Some(j)) = (find(f, "sr-osc"), singular.first(), singular.first().and_then(|e| find(e, "sr-osc"))) {
            let p = &f.reports[i];
            let (nominal, median) = (paper.outcome.nominal[j].peak_orientation_rad * DEG, paper.reports[j].peak_orientation_deg.median);
            let _ = write!(
                s,
                "The floor: the same motion as {} started at q5 = {FLOOR_Q5} rad, outside the wrist region, where sr-osc is plain osc, under the same draws \
                 reaches a peak orientation error of {:.3}° median and {:.3}° worst (nominal {:.4}°) and a peak position error of {:.3} mm median: \
                 unmodelled friction and model errors acting against the fixed PD gains, with no singularity involved. \
                 The 1.5× target is measured against the noise-free nominal run; where that lies far below the floor (here {:.4}°, {:.0}× below its median), \
                 no escape can meet it under the full class. Against the floor, sr-osc's median on {} is {:.2}× it.",
                paper.label,
                p.peak_orientation_deg.median,
                p.peak_orientation_deg.max,
                f.outcome.nominal[i].peak_orientation_rad * DEG,
                p.peak_position_mm.median,
                nominal,
                p.peak_orientation_deg.median / nominal.max(1e-300),
                paper.label,
                median / p.peak_orientation_deg.median.max(1e-300),
            );
        }
    }
    s.push('\n');
    s
}

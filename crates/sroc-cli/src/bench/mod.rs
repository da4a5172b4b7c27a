//! `sroc bench`: times the kernels, one plant step and one tick of each controller in-process,
//! at labelled states (outside every region, inside each region of the catalog, at a double
//! singularity, in a blend band), and reports min / median / max nanoseconds per call over
//! batches of at least 20 µs, in rounds. With anchors (`tools/anchors/`: Pinocchio, MuJoCo),
//! runs each anchor before every round and after the last and reports `ratio = sroc / anchor`
//! for the matched items; with `--callgrind`, the instruction count per call of every item and
//! anchor item beside the times. See BENCHMARKS.md ("How to run").

mod anchor;
mod callgrind;
mod items;

use crate::args::{self};
use crate::CliError;
use clap::Args;
use items::{BenchState, Kind, Pool, Samples, Spec};
use serde_json::{json, Value};
use sroc::Model;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `sroc bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// Robot: a built-in name, a shipped robot file by name (panda, ur5, …), a robot file or a
    /// URDF (with --tip).
    #[arg(long, default_value = "puma560")]
    robot: String,
    #[command(flatten)]
    chain: args::ChainArgs,
    /// Wall time per item, seconds, split over the rounds (the whole run takes about the
    /// number of items, ≈ 50 for the PUMA, times this, plus the anchors).
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    seconds: f64,
    /// Rounds: every item is timed for `seconds / rounds` per round, and the anchors run
    /// before each round and after the last.
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// An anchor binary to compare with (repeatable; see BENCHMARKS.md for the protocol).
    /// Without it, the anchors built under target/anchors/ for this robot are used.
    #[arg(long = "anchor", value_name = "PATH")]
    anchors: Vec<PathBuf>,
    /// Run no anchor, not even the ones found under target/anchors/.
    #[arg(long, conflicts_with = "anchors")]
    no_anchors: bool,
    /// Also count instructions per call of every item and anchor item under valgrind's
    /// callgrind (two runs per item: `--calls N` and `--calls 0`; about 1 s per item).
    #[arg(long)]
    callgrind: bool,
    /// Calls per callgrind run (N above).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    callgrind_calls: u64,
    /// Pin this process (and the anchors it runs) to one CPU core, by its number.
    #[arg(long, value_name = "N")]
    core: Option<usize>,
    /// Only the items whose name contains this text (repeatable: any of them).
    #[arg(long, value_name = "TEXT")]
    filter: Vec<String>,
    /// Only the kernels (no ticks).
    #[arg(long, conflicts_with = "ticks_only")]
    kernels_only: bool,
    /// Only the ticks (no kernels).
    #[arg(long)]
    ticks_only: bool,
    /// Print the item names (after the state search) and exit.
    #[arg(long)]
    list: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Run exactly `--calls` calls of this one item and exit (for callgrind).
    #[arg(long, hide = true, value_name = "ITEM", requires = "calls")]
    only: Option<String>,
    /// Calls of `--only`.
    #[arg(long, hide = true, requires = "only")]
    calls: Option<u64>,
    /// State of a `--only tick:…` item (joint positions, comma-separated).
    #[arg(long, hide = true, allow_hyphen_values = true, requires = "only")]
    q: Option<String>,
}

/// Pins the calling thread (children inherit it) to CPU `core`.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn pin(core: usize) -> Result<(), CliError> {
    if core >= libc::CPU_SETSIZE as usize {
        return Err(CliError::Input(format!("--core: expected a CPU number below {}, got {core}", libc::CPU_SETSIZE)));
    }
    // SAFETY: `cpu_set_t` is plain data (all-zero is the empty set); CPU_SET writes within it
    // (core < CPU_SETSIZE, checked above); sched_setaffinity reads `size_of` bytes of it.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(core, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc != 0 {
        return Err(CliError::Input(format!("--core: cannot pin to CPU {core}: {}", std::io::Error::last_os_error())));
    }
    Ok(())
}

#[cfg(not(target_os = "linux"))]
fn pin(_core: usize) -> Result<(), CliError> {
    Err(CliError::Input("--core: pinning is only supported on Linux (use the system's own tool)".into()))
}

/// An anchor's runs, aggregated per item.
struct AnchorRuns {
    path: PathBuf,
    anchor: String,
    robot: String,
    runs: Vec<anchor::Report>,
    ir: Vec<Option<f64>>,
}

impl AnchorRuns {
    /// Item names in the first run's order.
    fn items(&self) -> Vec<String> {
        self.runs.first().map(|r| r.rows.iter().map(|x| x.name.clone()).collect()).unwrap_or_default()
    }
    /// `(min of the mins, median of the medians, max of the maxima)` of `item` over the runs.
    fn stats(&self, item: &str) -> Option<(f64, f64, f64)> {
        let rows: Vec<&anchor::Row> = self.runs.iter().filter_map(|r| r.rows.iter().find(|x| x.name == item)).collect();
        if rows.is_empty() {
            return None;
        }
        let mut med: Vec<f64> = rows.iter().map(|r| r.median).collect();
        med.sort_by(f64::total_cmp);
        Some((rows.iter().map(|r| r.min).fold(f64::INFINITY, f64::min), med[med.len() / 2], rows.iter().map(|r| r.max).fold(0.0, f64::max)))
    }
    fn ir(&self, item: &str) -> Option<f64> {
        self.items().iter().position(|n| n == item).and_then(|i| self.ir.get(i).copied().flatten())
    }
}

fn validate(a: &BenchArgs) -> Result<(), CliError> {
    if !(a.seconds.is_finite() && a.seconds > 0.0 && a.seconds <= 600.0) {
        return Err(CliError::Input(format!("--seconds: expected a time in (0, 600] s, got {}", a.seconds)));
    }
    if !(1..=100).contains(&a.rounds) {
        return Err(CliError::Input(format!("--rounds: expected 1 to 100, got {}", a.rounds)));
    }
    if !(1..=100_000_000).contains(&a.callgrind_calls) {
        return Err(CliError::Input(format!("--callgrind-calls: expected 1 to 10^8, got {}", a.callgrind_calls)));
    }
    if a.calls.is_some_and(|c| c > 1_000_000_000) {
        return Err(CliError::Input("--calls: expected at most 10^9".into()));
    }
    for p in &a.anchors {
        if !p.is_file() {
            return Err(CliError::Input(format!(
                "--anchor {}: no such file (build the anchors with tools/anchors/build-all.sh)",
                p.display()
            )));
        }
    }
    Ok(())
}

/// The `--only` mode: `--calls` calls of one item, nothing printed.
fn only(model: &Model, a: &BenchArgs, name: &str) -> Result<(), CliError> {
    let calls = a.calls.unwrap_or(0);
    let spec = if let Some(rest) = name.strip_prefix("tick:") {
        let (c, label) =
            rest.split_once(':').ok_or_else(|| CliError::Input(format!("--only {name}: expected tick:<controller>:<state>")))?;
        let c = sroc::control::names().find(|n| *n == c).ok_or_else(|| CliError::Input(format!("--only {name}: no controller '{c}'")))?;
        let q = args::joint_vector(model, "--q", a.q.as_deref().ok_or_else(|| CliError::Input(format!("--only {name}: needs --q")))?)?;
        Spec {
            name: name.into(),
            kind: Kind::Tick,
            tick: Some((c, BenchState { label: label.into(), q, active: vec![], blend: f64::NAN })),
        }
    } else if items::KERNELS.contains(&name) {
        Spec { name: name.into(), kind: Kind::Kernel, tick: None }
    } else {
        return Err(CliError::Input(format!(
            "--only: no item '{name}'; kernels: {}, or tick:<controller>:<state>",
            items::KERNELS.join(", ")
        )));
    };
    let pool = Pool::new(model);
    let mut run = items::runner(model, &pool, &spec)?;
    run(calls);
    Ok(())
}

/// The arguments that select the robot, for a child `sroc bench` process.
fn robot_args(a: &BenchArgs) -> Vec<String> {
    let mut v = vec!["bench".to_string(), "--robot".into(), a.robot.clone()];
    if let Some(t) = &a.chain.tip {
        v.extend(["--tip".into(), t.clone()]);
    }
    if let Some(b) = &a.chain.base {
        v.extend(["--base".into(), b.clone()]);
    }
    v
}

fn head(model: &Model, s: &BenchState) -> Vec<f64> {
    s.q.as_slice()[..model.dof()].to_vec()
}

/// Runs the command.
pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    validate(a)?;
    if let Some(c) = a.core {
        pin(c)?;
    }
    let model = args::robot_with(&a.robot, &a.chain)?;
    if let Some(name) = &a.only {
        return only(&model, a, name);
    }
    let states = items::find_states(&model)?;
    let specs: Vec<Spec> = items::specs(&states)
        .into_iter()
        .filter(|s| match s.kind {
            Kind::Kernel => !a.ticks_only,
            Kind::Tick => !a.kernels_only,
        })
        .filter(|s| a.filter.is_empty() || a.filter.iter().any(|f| s.name.contains(f.as_str())))
        .collect();
    if specs.is_empty() {
        return Err(CliError::Input(format!("--filter: no item matches {:?}", a.filter)));
    }
    if a.list {
        for s in &specs {
            println!("{}", s.name);
        }
        return Ok(());
    }

    // Anchors: given, or found; each must speak the protocol and be for this robot.
    let paths = if !a.anchors.is_empty() {
        a.anchors.clone()
    } else if a.no_anchors {
        vec![]
    } else {
        anchor::discover(model.name())
    };
    let mut anchors = Vec::new();
    for p in paths {
        // A file that does not speak the protocol is bad input (exit 2).
        let info = anchor::run(&p, &["--info".into()]).map_err(|e| CliError::Input(format!("--anchor: {e}")))?;
        if info.robot != model.name() {
            return Err(CliError::Input(format!("--anchor {}: it times robot '{}', not '{}'", p.display(), info.robot, model.name())));
        }
        anchors.push(AnchorRuns { path: p, anchor: info.anchor, robot: info.robot, runs: vec![], ir: vec![] });
    }

    // Rounds: anchors, then every item; the anchors once more at the end.
    let pool = Pool::new(&model);
    let mut runners = specs.iter().map(|s| items::runner(&model, &pool, s)).collect::<Result<Vec<_>, _>>()?;
    let mut samples = vec![Samples::default(); specs.len()];
    let per_round = Duration::from_secs_f64(a.seconds / a.rounds as f64);
    let anchor_args = vec!["--seconds".to_string(), format!("{}", a.seconds / a.rounds as f64)];
    for round in 0..=a.rounds {
        for an in anchors.iter_mut() {
            an.runs.push(anchor::run(&an.path, &anchor_args)?);
        }
        if round == a.rounds {
            break;
        }
        for (r, s) in runners.iter_mut().zip(samples.iter_mut()) {
            s.add(r, per_round);
        }
    }
    drop(runners);

    // Instruction counts.
    let mut ir: Vec<Option<f64>> = vec![None; specs.len()];
    if a.callgrind {
        let exe = std::env::current_exe().map_err(|e| CliError::Other(format!("--callgrind: cannot find this executable: {e}")))?;
        let base = robot_args(a);
        for (s, slot) in specs.iter().zip(ir.iter_mut()) {
            let mut b = base.clone();
            if let Some((_, st)) = &s.tick {
                b.extend(["--q".into(), head(&model, st).iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(",")]);
            }
            *slot = Some(callgrind::per_call(&exe, &b, &s.name, a.callgrind_calls)?);
        }
        for an in anchors.iter_mut() {
            let items = an.items();
            an.ir = items.iter().map(|i| callgrind::per_call(&an.path, &[], i, a.callgrind_calls).map(Some)).collect::<Result<_, _>>()?;
        }
    }

    report(a, &model, &states, &specs, &samples, &ir, &anchors)
}

/// One comparison of a sroc item with an anchor item.
struct Compare<'a> {
    anchor: &'a AnchorRuns,
    item: &'static str,
    stats: (f64, f64, f64),
    ir: Option<f64>,
}

fn ratio(a: f64, b: f64) -> Option<f64> {
    let r = a / b;
    (r.is_finite() && b > 0.0).then_some(r)
}

fn report(
    a: &BenchArgs,
    model: &Model,
    states: &[BenchState],
    specs: &[Spec],
    samples: &[Samples],
    ir: &[Option<f64>],
    anchors: &[AnchorRuns],
) -> Result<(), CliError> {
    let compares = |s: &Spec| -> Vec<Compare> {
        anchors
            .iter()
            .filter_map(|an| {
                let item = anchor::counterpart(&an.anchor, &s.name)?;
                Some(Compare { anchor: an, item, stats: an.stats(item)?, ir: an.ir(item) })
            })
            .collect()
    };
    let stats: Vec<(f64, f64, f64)> = samples.iter().map(Samples::stats).collect();
    for (s, st) in specs.iter().zip(&stats) {
        args::finite(&format!("time of {}", s.name), &[st.0, st.1, st.2])?;
    }
    let state_json = |s: &BenchState| json!({"label": s.label, "q": head(model, s), "active": s.active, "blend": s.blend});
    if a.json {
        let results: Vec<Value> = specs
            .iter()
            .zip(&stats)
            .zip(samples.iter().zip(ir))
            .map(|((s, st), (sm, ir))| {
                let cmp: Vec<Value> = compares(s)
                    .iter()
                    .map(|c| {
                        json!({
                            "anchor": c.anchor.anchor, "item": c.item,
                            "ns_min": c.stats.0, "ns_median": c.stats.1, "ns_max": c.stats.2, "ir_per_call": c.ir,
                            "ratio_median": ratio(st.1, c.stats.1), "ratio_min": ratio(st.0, c.stats.0),
                            "ratio_ir": ir.zip(c.ir).and_then(|(x, y)| ratio(x, y)),
                        })
                    })
                    .collect();
                json!({
                    "name": s.name,
                    "kind": if s.kind == Kind::Kernel { "kernel" } else { "tick" },
                    "controller": s.tick.as_ref().map(|t| t.0),
                    "state": s.tick.as_ref().map(|t| t.1.label.clone()),
                    "ns_min": st.0, "ns_median": st.1, "ns_max": st.2,
                    "batches": sm.ns.len(), "calls_per_batch": sm.batch,
                    "ir_per_call": ir,
                    "compare": cmp,
                })
            })
            .collect();
        let anchors_json: Vec<Value> = anchors
            .iter()
            .map(|an| {
                let rows: Vec<Value> = an
                    .items()
                    .iter()
                    .filter_map(|i| {
                        let (lo, med, hi) = an.stats(i)?;
                        let run_medians: Vec<f64> = an.runs.iter().filter_map(|r| r.rows.iter().find(|x| &x.name == i).map(|x| x.median)).collect();
                        Some(json!({"name": i, "ns_min": lo, "ns_median": med, "ns_max": hi, "run_medians": run_medians, "ir_per_call": an.ir(i)}))
                    })
                    .collect();
                json!({"path": an.path.display().to_string(), "anchor": an.anchor, "robot": an.robot, "runs": an.runs.len(), "items": rows})
            })
            .collect();
        let inside = states.iter().find(|s| s.label.starts_with("inside:")).map(state_json);
        return args::print_json(&json!({
            "robot": model.name(),
            "dof": model.dof(),
            "protocol": {
                "seconds_per_item": a.seconds, "rounds": a.rounds, "min_batch_ns": items::MIN_BATCH.as_nanos() as u64,
                "pool": items::POOL, "plant_step_s": items::STEP, "core": a.core,
                "callgrind_calls": a.callgrind.then_some(a.callgrind_calls),
            },
            "states": states.iter().map(state_json).collect::<Vec<_>>(),
            "outside": state_json(&states[0]),
            "inside": inside,
            "anchors": anchors_json,
            "results": results,
        }));
    }
    let round3 = |v: Vec<f64>| v.iter().map(|x| (x * 1e3).round() / 1e3).collect::<Vec<_>>();
    println!(
        "robot {} ({} joints); ns per call: min / median / max over batches of ≥ {} µs, {} round(s), {} s per item{}",
        model.name(),
        model.dof(),
        items::MIN_BATCH.as_micros(),
        a.rounds,
        a.seconds,
        a.core.map(|c| format!(", core {c}")).unwrap_or_default()
    );
    for s in states {
        let extra =
            if s.active.is_empty() { String::new() } else { format!("  (active: {}; sr-osc blend {:.2})", s.active.join(", "), s.blend) };
        println!("  state {:<24} q = {:?}{extra}", s.label, round3(head(model, s)));
    }
    let irs = |x: Option<f64>| x.map(|v| format!("{v:>9.0}")).unwrap_or_else(|| format!("{:>9}", "-"));
    println!("  {:<40} {:>9} {:>9} {:>9} {:>9}", "item", "min", "median", "max", "Ir/call");
    for ((s, st), ir) in specs.iter().zip(&stats).zip(ir) {
        println!("  {:<40} {:>9.0} {:>9.0} {:>9.0} {}", s.name, st.0, st.1, st.2, irs(*ir));
        for c in compares(s) {
            let r = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
            println!(
                "    ÷ {:<36} {:>9.0} {:>9.0} {:>9.0} {}   ratio median {} min {} Ir {}",
                format!("{} {}", c.anchor.anchor, c.item),
                c.stats.0,
                c.stats.1,
                c.stats.2,
                irs(c.ir),
                r(ratio(st.1, c.stats.1)),
                r(ratio(st.0, c.stats.0)),
                r(ir.zip(c.ir).and_then(|(x, y)| ratio(x, y)))
            );
        }
    }
    for an in anchors {
        println!("anchor {} ({}, {} runs): min of mins / median of medians / max of maxima", an.anchor, an.path.display(), an.runs.len());
        for i in an.items() {
            if let Some((lo, med, hi)) = an.stats(&i) {
                println!("  {:<40} {lo:>9.0} {med:>9.0} {hi:>9.0} {}", i, irs(an.ir(&i)));
            }
        }
    }
    Ok(())
}

//! `sroc bench`: times the kernels and one tick of each controller in-process, so a user can
//! check the real-time margin on their own machine. Reports the median nanoseconds per call over
//! batches (each batch long enough to be timed reliably).

use crate::args::{self};
use crate::CliError;
use clap::Args;
use serde_json::json;
use sroc::control::{by_name, names, JointState, TaskReference};
use sroc::dynamics::{crba, forward_dynamics, rnea};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::singularity::{measures, region_state};
use sroc::spatial::Vec6;
use sroc::{JVec, Model};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Arguments of `sroc bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// Built-in robot name or robot file (default puma560).
    #[arg(long, default_value = "puma560")]
    robot: String,
    #[command(flatten)]
    chain: args::ChainArgs,
    /// Time budget per benchmark, seconds (default 0.25; the whole run takes about 20× that).
    #[arg(long, default_value_t = 0.25)]
    seconds: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Median ns per call of `f`, over batches filling `budget`.
fn time<F: FnMut()>(budget: Duration, mut f: F) -> f64 {
    // Calibrate a batch of about 20 µs.
    let mut batch = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..batch {
            f();
        }
        if t.elapsed() > Duration::from_micros(20) || batch > 1 << 20 {
            break;
        }
        batch *= 2;
    }
    let mut samples = Vec::new();
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 5 {
        let t = Instant::now();
        for _ in 0..batch {
            f();
        }
        samples.push(t.elapsed().as_nanos() as f64 / batch as f64);
    }
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[samples.len() / 2]
}

/// A state inside a singular region and one well outside, found by a seeded search.
fn states(model: &Model) -> (JVec, JVec) {
    let n = model.dof();
    let mut seed = 0x5eed_u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 6.0 - 3.0
    };
    // "Inside" means inside exactly one declared region (a double singularity costs more: it is
    // not the typical case), not at its exact singular configuration.
    let score = |q: &JVec| {
        let kin = forward_kinematics(model, q);
        let st = region_state(model, &kin);
        (st.active_count() == 1, st.any_active(), measures(model, &kin).sigma_min)
    };
    let (mut inside, mut outside) = (None, None);
    let mut best = (f64::INFINITY, JVec::zeros());
    // The robot's own poses first (e.g. the PUMA's q = 0 is in wrist lock), then random ones.
    let mut candidates: Vec<JVec> = model.poses().iter().filter_map(|p| model.joint_vector("pose", &p.q).ok()).collect();
    for _ in 0..2000 {
        let v: Vec<f64> = (0..n).map(|_| rnd()).collect();
        candidates.push(model.joint_vector("q", &v).unwrap());
    }
    for q in candidates {
        let (single, active, sig) = score(&q);
        let singular_enough = if model.singularities().is_empty() { sig < 0.02 } else { single };
        if inside.is_none() && singular_enough && sig > 1e-9 {
            inside = Some(q);
        }
        if outside.is_none() && !active && sig > 0.1 {
            outside = Some(q);
        }
        if sig < best.0 {
            best = (sig, q);
        }
    }
    (inside.unwrap_or(best.1), outside.unwrap_or(best.1))
}

/// Runs the command.
pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    if !(a.seconds.is_finite() && a.seconds > 0.0 && a.seconds <= 60.0) {
        return Err(CliError::Input(format!("--seconds: expected a time in (0, 60] s, got {}", a.seconds)));
    }
    let model = args::robot_with(&a.robot, &a.chain)?;
    let budget = Duration::from_secs_f64(a.seconds);
    let (q_in, q_out) = states(&model);
    let n = model.dof();
    let v = |x: f64| model.joint_vector("v", &vec![x; n]).unwrap();
    let (qd, qdd) = (v(0.3), v(0.5));
    let pt = Point::control_point(&model);
    let kin = forward_kinematics(&model, &q_out);
    let tau = rnea(&model, &q_out, &qd, &qdd);
    let mut results: Vec<(String, f64)> = vec![
        (
            "fk".into(),
            time(budget, || {
                black_box(forward_kinematics(&model, black_box(&q_out)));
            }),
        ),
        (
            "jacobian".into(),
            time(budget, || {
                black_box(jacobian(&model, black_box(&kin), &pt, Expressed::Base));
            }),
        ),
        (
            "rnea".into(),
            time(budget, || {
                black_box(rnea(&model, black_box(&q_out), &qd, &qdd));
            }),
        ),
        (
            "crba".into(),
            time(budget, || {
                black_box(crba(&model, black_box(&q_out)));
            }),
        ),
        (
            "forward_dynamics".into(),
            time(budget, || {
                let _ = black_box(forward_dynamics(&model, black_box(&q_out), &qd, &tau));
            }),
        ),
    ];
    for (region, q) in [("inside", q_in), ("outside", q_out)] {
        let st = JointState { q, qd: v(0.1) };
        let mut r = TaskReference::hold(&model, &q);
        r.twist = Vec6::new(0.02, 0.01, 0.0, 0.1, 0.0, 0.0);
        for name in names() {
            let mut c = by_name(name)?;
            let ns = time(budget, || {
                black_box(c.tick(&model, black_box(&st), &r));
            });
            results.push((format!("tick:{name}:{region}"), ns));
        }
    }
    let active_names = |q: &JVec| -> Vec<String> {
        let st = region_state(&model, &forward_kinematics(&model, q));
        st.entries().iter().filter(|e| e.active).map(|e| model.singularities()[e.index].name.clone()).collect()
    };
    let head = |q: &JVec| q.as_slice()[..n].to_vec();
    if a.json {
        let list: Vec<_> = results.iter().map(|(name, ns)| json!({"name": name, "ns_median": ns})).collect();
        return args::print_json(&json!({
            "robot": model.name(),
            "inside": {"q": head(&q_in), "active": active_names(&q_in)},
            "outside": {"q": head(&q_out)},
            "results": list,
        }));
    }
    println!("robot {} ({} joints); median time per call, this machine", model.name(), n);
    println!(
        "  inside:  q = {:?} (active: {})",
        head(&q_in).iter().map(|x| (x * 1e3).round() / 1e3).collect::<Vec<_>>(),
        active_names(&q_in).join(", ")
    );
    println!("  outside: q = {:?}", head(&q_out).iter().map(|x| (x * 1e3).round() / 1e3).collect::<Vec<_>>());
    for (name, ns) in &results {
        let rate = 1e9 / ns;
        println!("  {name:<28} {ns:>10.0} ns   ({:.0} kHz max rate)", rate / 1e3);
    }
    Ok(())
}

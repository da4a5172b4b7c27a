//! End-to-end tests of `sroc simulate` and `sroc demo`, running the built binary.
//!
//! Debug builds simulate slowly, so the runs use a shortened copy of `wrist-escape` (0.5 s
//! motion, 1 s hold, 2 plant sub-steps per tick) written to a temporary directory.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const WRIST_ESCAPE: &str = include_str!("../../../scenarios/wrist-escape.toml");

fn sroc_in(dir: Option<&Path>, args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sroc"));
    c.args(args);
    if let Some(d) = dir {
        c.current_dir(d);
    }
    c.output().expect("run sroc")
}

fn sroc(args: &[&str]) -> Output {
    sroc_in(None, args)
}

/// A fresh directory for one test.
fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_simulate").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// wrist-escape with a 0.5 s motion, a 1 s hold and a 0.5 ms plant step.
fn short_scenario() -> String {
    let s = WRIST_ESCAPE.replacen("duration = 3.0", "duration = 0.5", 1).replacen("duration = 1.5", "duration = 1.0", 1);
    assert!(s.contains("duration = 0.5") && s.contains("duration = 1.0"), "wrist-escape.toml changed shape");
    s + "\n[rates]\ncontrol_dt = 0.001\nplant_dt = 0.0005\n"
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn assert_png(p: &Path) {
    let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(bytes.len() > 1000, "{}: too small", p.display());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}: not a PNG", p.display());
}

/// The fields every run's summary must carry.
const FIELDS: [&str; 14] = [
    "controller",
    "diverged",
    "max_position_error_m",
    "rms_position_error_m",
    "max_orientation_error_rad",
    "rms_orientation_error_rad",
    "max_abs_torque_nm",
    "max_joint_speed_rad_s",
    "time_in_region_s",
    "exit_error_m",
    "exit_error_rad",
    "exit_peak_accel_m_s2",
    "exit_peak_angular_accel_rad_s2",
    "hold_drift_rad",
];

fn check_summary(v: &Value) {
    for f in FIELDS {
        assert!(v.get(f).is_some(), "summary lacks '{f}': {v}");
    }
    assert_eq!(v["max_abs_torque_nm"].as_array().map(|a| a.len()), Some(6));
    assert_eq!(v["robot"], "puma560");
    assert_eq!(v["scenario"], "wrist-escape");
}

#[test]
fn simulate_writes_csv_summary_and_plots() {
    let dir = tmp("simulate");
    let scen = write(&dir, "short.toml", &short_scenario());
    let out = dir.join("out");
    let o = sroc(&["simulate", scen.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "simulate failed: {}", String::from_utf8_lossy(&o.stderr));
    let printed: Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    let file: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, file);
    check_summary(&file);
    assert_eq!(file["controller"], "sr-osc");
    assert_eq!(file["diverged"], false);
    assert!(file["time_in_region_s"].as_f64().unwrap() > 0.0);
    assert!(file["exit_error_rad"].is_number(), "the run should leave the wrist region");

    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "q1",
        "q6",
        "qd1",
        "qd6",
        "tau1",
        "tau6",
        "x",
        "y",
        "z",
        "xd",
        "yd",
        "zd",
        "quat_w",
        "quat_x",
        "quat_y",
        "quat_z",
        "quat_d_w",
        "quat_d_z",
        "position_error_m",
        "orientation_error_rad",
        "region_elbow",
        "region_head",
        "region_wrist",
        "in_region",
        "task_rank",
        "health",
        "linear_accel",
        "angular_accel",
    ] {
        assert!(header.contains(&col), "header lacks '{col}': {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 1.5 s at 1 ms: 1500 ticks plus the initial state.
    assert_eq!(rows.len(), 1501);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(rows[0][col("t")], "0");
    assert_eq!(rows[0][col("region_wrist")], "1", "wrist-escape starts in wrist lock");
    assert_eq!(rows[1500][col("in_region")], "0");
    let quat: Vec<f64> = ["quat_w", "quat_x", "quat_y", "quat_z"].iter().map(|c| rows[700][col(c)].parse().unwrap()).collect();
    assert!((quat.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);

    for png in ["errors.png", "joints.png", "torques.png"] {
        assert_png(&out.join(png));
    }
}

#[test]
fn simulate_prints_text_and_reports_divergence_with_exit_0() {
    let dir = tmp("diverge");
    // Far too stiff for a 50 Hz loop, on an arm whose torque limits are out of reach (so that
    // the controllers' command bound cannot save it): blows up within a few ticks.
    let robot = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/planar3.toml")).unwrap();
    let robot: String = robot
        .lines()
        .map(|l| if l.starts_with("limits") { "limits = { torque = 1e12 }".to_string() } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n");
    write(&dir, "arm.toml", &robot);
    let text = short_scenario()
        .replace("robot = \"puma560\"", "robot = \"arm.toml\"")
        .replace("pose = \"qz\"", "q = [0.3, 0.9, 0.6]")
        .replace("frame = \"start:4\"", "frame = \"base\"")
        .replace("control_dt = 0.001", "control_dt = 0.02")
        .replace("name = \"sr-osc\"", "name = \"osc-dls\"\nkp = 100000.0\nkv = 600.0")
        + "\n[plant]\nsaturation = \"none\"\n";
    let scen = write(&dir, "diverge.toml", &text);
    let out = dir.join("out");
    let o = sroc(&["simulate", scen.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "a diverged run is not an error: {}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("DIVERGED: "), "{stdout}");
    assert!(stdout.contains("position error"), "{stdout}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["diverged"], true);
    assert!(v["diagnosis"].is_string());
    assert_png(&out.join("errors.png"));
}

/// Runs `simulate` on a scenario text, expecting exit 2 and every `needle` in stderr.
fn bad_scenario(name: &str, text: &str, extra: &[&str], needles: &[&str]) {
    let dir = tmp(&format!("bad-{name}"));
    let scen = write(&dir, &format!("{name}.toml"), text);
    let out = dir.join("out");
    let mut args = vec!["simulate", scen.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = sroc(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: expected exit 2, stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: stderr should contain '{n}': {err}");
    }
    assert!(!out.join("timeseries.csv").exists(), "{name}: no outputs on bad input");
}

#[test]
fn bad_scenarios_exit_2_naming_the_key() {
    let good = short_scenario();
    bad_scenario("unknown-key", &good.replace("[initial]", "bogus_key = 1\n\n[initial]"), &[], &["unknown-key.toml", "bogus_key"]);
    bad_scenario("negative-segment", &good.replacen("duration = 0.5", "duration = -1.0", 1), &[], &["segments[0].duration", "-1"]);
    bad_scenario(
        "negative-duration",
        &good.replace("robot = \"puma560\"", "robot = \"puma560\"\nduration = -2.0"),
        &[],
        &["duration", "-2"],
    );
    bad_scenario("unknown-controller-key", &good.replace("name = \"sr-osc\"", "name = \"sr-osc\"\nkpp = 3.0"), &[], &["kpp"]);
    bad_scenario("unknown-controller", &good, &["--controller", "pid"], &["--controller", "pid", "sr-osc"]);
    bad_scenario("bad-controller-name", &good.replace("name = \"sr-osc\"", "name = \"magic\""), &[], &["controller.name", "magic"]);

    let dir = tmp("missing");
    let missing = dir.join("nope.toml");
    let o = sroc(&["simulate", missing.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("nope.toml"), "{err}");
}

#[test]
fn demo_writes_four_runs_figures_and_comparison() {
    // The demo reads scenarios/wrist-escape.toml relative to the current directory: give it the
    // shortened copy.
    let dir = tmp("demo");
    write(&dir, "scenarios/wrist-escape.toml", &short_scenario());
    let o = sroc_in(Some(&dir), &["demo", "--out", "out", "--json"]);
    assert!(o.status.success(), "demo failed: {}", String::from_utf8_lossy(&o.stderr));
    let printed: Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    let out = dir.join("out");
    let file: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, file);
    let keys: Vec<&String> = file.as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 9, "{keys:?}"); // 7 runs, paper_variant, robustness
    for (run, controller) in [
        ("sr-osc", "sr-osc"),
        ("sr-osc-no-null", "sr-osc"),
        ("osc-dls", "osc-dls"),
        ("osc", "osc"),
        ("sr-osc-svd", "sr-osc-svd"),
        ("sr-rmrc", "sr-rmrc"),
        ("dls-rmrc", "dls-rmrc"),
    ] {
        let v = &file[run];
        check_summary(v);
        assert_eq!(v["controller"], controller);
        assert_eq!(v["run"], run);
        let sub: Value = serde_json::from_str(&std::fs::read_to_string(out.join(run).join("summary.json")).unwrap()).unwrap();
        assert_eq!(&sub, v, "{run}/summary.json matches");
        assert!(out.join(run).join("timeseries.csv").is_file());
        for png in ["errors.png", "joints.png", "torques.png"] {
            assert_png(&out.join(run).join(png));
        }
    }
    // Null motion off really changes the run.
    assert_ne!(file["sr-osc"]["max_orientation_error_rad"], file["sr-osc-no-null"]["max_orientation_error_rad"]);
    for png in ["fig11.png", "fig11-paper.png", "comparison.png", "joints.png"] {
        assert_png(&out.join(png));
    }
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    for needle in [
        "| run |",
        "| sr-osc |",
        "| sr-osc-no-null |",
        "| osc-dls |",
        "| osc |",
        "ratio sr-osc-no-null / sr-osc",
        "paper",
        "## The paper's experiment as the paper ran it",
        "| flange (`wrist-escape-flange`) | sr-osc-no-null |",
        "## Robustness: nominal against perturbed",
        "| wrist-lost-direction | 6 | sr-osc (null off) |",
        "Joint limits, speeds and the final hold, per scenario",
        "| hold drift nominal / median / max [rad] |",
        // The PUMA has no velocity limits: its speed ratio is not a figure.
        "| – (no velocity limit) |",
    ] {
        assert!(md.contains(needle), "comparison.md lacks '{needle}':\n{md}");
    }
    // The flange variant (embedded scenario, built-in robot) and the campaigns, with the short
    // wrist-escape of this directory as the paper's escape.
    let pv = &file["paper_variant"];
    assert_eq!(pv["scenario"], "wrist-escape-flange");
    for run in ["sr-osc", "sr-osc-no-null", "osc-dls"] {
        let v = &pv["runs"][run];
        for f in FIELDS {
            assert!(v.get(f).is_some(), "paper_variant.runs.{run} lacks '{f}': {v}");
        }
        assert_eq!((&v["robot"], &v["scenario"], &v["run"]), (&json!("puma560-flange"), &json!("wrist-escape-flange"), &json!(run)));
        assert_eq!(v["diverged"], false, "{run}");
        assert!(pv["runs"][run]["peak_dphi_z_rad"].as_f64().unwrap() >= 0.0);
        assert!(pv["wrist_centre"]["runs"][run]["peak_error_base_m"].as_array().unwrap().len() == 3);
    }
    let rob = &file["robustness"]["scenarios"];
    assert_eq!(rob.as_object().unwrap().len(), 5, "{rob}");
    // The momentum observer lowers the floor the model error sets. This shortened escape (0.5 s)
    // is torque-limited: measured 0.524° → 0.418° median over the 12 draws; on the demo's own
    // 3 s escape 0.284° → 0.011° (`docs/algorithm.md` §5.4).
    let med = |e: &Value| e["variants"]["sr-osc"]["perturbed"]["peak_orientation_deg"]["median"].as_f64().unwrap();
    let observed = &rob["wrist-escape with the momentum observer"];
    assert!(med(observed) <= 0.9 * med(&rob["wrist-escape"]), "{} {}", med(observed), med(&rob["wrist-escape"]));
    assert_eq!(observed["variants"]["sr-osc"]["perturbed"]["saturated_runs"], 0);
    let paper = &rob["wrist-escape"];
    assert_eq!(paper["runs"], 12);
    for v in ["sr-osc", "sr-osc (null off)", "osc-dls"] {
        let p = &paper["variants"][v]["perturbed"];
        assert_eq!(p["runs"], 12);
        assert_eq!(p["divergences"], 0, "{v}");
    }
    assert_eq!(paper["variants"]["sr-osc"]["perturbed"]["null_off_better_share"], 0.0);

    // Text mode prints the table.
    let o = sroc_in(Some(&dir), &["demo", "--out", "out2"]);
    assert!(o.status.success(), "demo failed: {}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("| sr-osc-no-null |") && text.contains("max orient. err."), "{text}");
}

/// `sroc campaign` reports the joint limits, speeds and hold drift of every variant, nominal and
/// perturbed: on the Panda wrist crossing osc-dls, which ignores the limits, runs q7 past its
/// limit in every run (2272 ticks nominally) and beyond its speed limit, sr-osc in none; the
/// Markdown carries the second table; a bad run count exits 2 and names the argument.
#[test]
fn campaign_reports_limits_speed_and_drift_per_variant() {
    let dir = tmp("campaign");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/panda-wrist-crossing.toml");
    let sc = scenario.to_str().unwrap();
    let o = sroc_in(Some(&dir), &["campaign", sc, "--runs", "3", "--out", "c", "--json"]);
    assert!(o.status.success(), "campaign failed: {}", String::from_utf8_lossy(&o.stderr));
    let printed: Value = serde_json::from_slice(&o.stdout).unwrap();
    let file: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("c/campaign.json")).unwrap()).unwrap();
    assert_eq!(printed, file);
    let v = &file["variants"];
    let (sr, dls) = (&v["sr-osc"], &v["osc-dls"]);
    assert_eq!(sr["nominal"]["joint_limit_violations"], 0);
    assert_eq!(sr["perturbed"]["limit_violation_runs"], 0);
    assert!(dls["nominal"]["joint_limit_violations"].as_u64().unwrap() > 1000, "{dls}");
    assert_eq!(dls["perturbed"]["limit_violation_runs"], 3);
    assert!(dls["perturbed"]["max_limit_excess_rad"]["median"].as_f64().unwrap() > 0.1, "{dls}");
    assert!(dls["perturbed"]["max_speed_ratio"]["max"].as_f64().unwrap() > 1.0, "{dls}");
    let sr_speed = &sr["perturbed"]["max_speed_ratio"];
    assert!(sr_speed["max"].as_f64().unwrap() < 1.0 && sr_speed["median"].as_f64().unwrap() > 0.0, "{sr}");
    // The nominal figures are the run's own: those `sroc simulate` reports for the same scenario.
    let sim = sroc_in(Some(&dir), &["simulate", sc, "--out", "s", "--json"]);
    assert!(sim.status.success(), "simulate failed: {}", String::from_utf8_lossy(&sim.stderr));
    let summary: Value = serde_json::from_slice(&sim.stdout).unwrap();
    for (campaign_key, summary_key) in
        [("joint_limit_violations", "joint_limit_violations"), ("max_speed_ratio", "max_speed_ratio"), ("hold_drift_rad", "hold_drift_rad")]
    {
        assert_eq!(sr["nominal"][campaign_key], summary[summary_key], "nominal {campaign_key}");
    }
    // The scenario ends in a hold: a drift for every perturbed run (3 of 3 counted), larger than
    // the nominal one (the perturbation moves the arm in its hold).
    let drift = &sr["perturbed"]["hold_drift_rad"];
    assert!(drift["median"].as_f64().unwrap() > sr["nominal"]["hold_drift_rad"].as_f64().unwrap(), "{sr}");
    let md = std::fs::read_to_string(dir.join("c/campaign.md")).unwrap();
    assert!(md.contains("| controller | limit-violating ticks, nominal | limit-violating runs |"), "{md}");
    assert!(md.lines().any(|l| l.starts_with("| osc-dls | 2272 | 3 |")), "{md}");

    let bad = sroc_in(Some(&dir), &["campaign", sc, "--runs", "0", "--out", "c2"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--runs"), "{}", String::from_utf8_lossy(&bad.stderr));
}

/// `sroc campaign --replay N` re-runs run N of a campaign with full outputs: on the UR5 elbow
/// reach, the run campaign.json names as sr-osc's worst hold drift (`worst_run`) replays to that
/// drift, bit for bit, sr-osc with its null motion off (written to `sr-osc-null-off/`) to its
/// own worst hold drift, and osc-dls's replay to its own worst peak position; `draw.json` holds
/// the draw; the outputs are those of `sroc simulate`; campaign.md lists the worst runs; run 0
/// exits 2 naming `--replay`.
#[test]
fn campaign_replays_its_worst_run_with_full_outputs() {
    let dir = tmp("replay");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/ur5-elbow-reach.toml");
    let sc = scenario.to_str().unwrap();
    let o = sroc_in(Some(&dir), &["campaign", sc, "--runs", "4", "--seed", "3", "--out", "c", "--json"]);
    assert!(o.status.success(), "campaign failed: {}", String::from_utf8_lossy(&o.stderr));
    let c: Value = serde_json::from_slice(&o.stdout).unwrap();
    let sr = &c["variants"]["sr-osc"]["perturbed"];
    let off = &c["variants"]["sr-osc (null off)"]["perturbed"];
    let dls = &c["variants"]["osc-dls"]["perturbed"];
    let n = sr["hold_drift_rad"]["worst_run"].as_u64().unwrap();
    let k = off["hold_drift_rad"]["worst_run"].as_u64().unwrap();
    let m = dls["peak_position_mm"]["worst_run"].as_u64().unwrap();
    assert!((1..=4).contains(&n) && (1..=4).contains(&k) && (1..=4).contains(&m), "{sr} {off} {dls}");
    let md = std::fs::read_to_string(dir.join("c/campaign.md")).unwrap();
    assert!(md.contains("| controller | peak orient. | peak pos. | max \\|q̇\\|/limit | hold drift |"), "{md}");
    for (controller, label, sub, run, key, summary_key, scale, stats) in [
        ("sr-osc", "sr-osc", "sr-osc", n, "hold_drift_rad", "hold_drift_rad", 1.0, &sr["hold_drift_rad"]),
        ("sr-osc", "sr-osc (null off)", "sr-osc-null-off", k, "hold_drift_rad", "hold_drift_rad", 1.0, &off["hold_drift_rad"]),
        ("osc-dls", "osc-dls", "osc-dls", m, "peak_position_mm", "max_position_error_m", 1e3, &dls["peak_position_mm"]),
    ] {
        let out = format!("r{run}-{sub}");
        let r = sroc_in(
            Some(&dir),
            &["campaign", sc, "--seed", "3", "--replay", &run.to_string(), "--controllers", controller, "--out", &out, "--json"],
        );
        assert!(r.status.success(), "replay failed: {}", String::from_utf8_lossy(&r.stderr));
        let j: Value = serde_json::from_slice(&r.stdout).unwrap();
        assert_eq!(j["run"], run);
        let summary = &j["summaries"][label];
        assert_eq!(summary[summary_key].as_f64().unwrap() * scale, stats["max"].as_f64().unwrap(), "{label}, {key}: {summary}");
        for f in ["timeseries.csv", "summary.json", "errors.png", "joints.png", "torques.png"] {
            assert!(dir.join(&out).join(sub).join(f).is_file(), "{out}/{sub}/{f}");
        }
        let draw: Value = serde_json::from_str(&std::fs::read_to_string(dir.join(&out).join("draw.json")).unwrap()).unwrap();
        assert_eq!(draw["run"], run);
        assert!(draw["draw"]["delay_ticks"].as_u64().unwrap() <= 2 && draw["draw"]["noise_q"].as_f64().unwrap() >= 0.0, "{draw}");
    }
    let bad = sroc_in(Some(&dir), &["campaign", sc, "--replay", "0", "--out", "b"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--replay"), "{}", String::from_utf8_lossy(&bad.stderr));
}

/// A campaign whose runs have no orientation error at all (the planar arm of
/// `scenarios/planar-elbow.toml`) finishes and plots: its strip plot shows the peak position
/// error instead. Before, the plot's log range from an empty set of positive values was infinite
/// and the axis' key points never ended (the command hung). Guarded by a 120 s deadline, so a
/// regression fails instead of hanging the suite.
#[test]
fn campaign_without_orientation_errors_finishes_and_plots() {
    let dir = tmp("campaign-planar");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/planar-elbow.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sroc"))
        .args(["campaign", scenario.to_str().unwrap(), "--runs", "3", "--seed", "1", "--out", "c", "--json"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("run sroc");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("sroc campaign on planar-elbow did not finish within 120 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert!(status.success());
    let mut out = String::new();
    std::io::Read::read_to_string(child.stdout.as_mut().unwrap(), &mut out).unwrap();
    let c: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(c["variants"]["sr-osc"]["perturbed"]["peak_orientation_deg"]["max"].as_f64(), Some(0.0), "{c}");
    assert!(c["variants"]["sr-osc"]["perturbed"]["peak_position_mm"]["median"].as_f64().unwrap() > 1.0, "{c}");
    let png = std::fs::read(dir.join("c/campaign.png")).unwrap();
    assert!(png.len() > 1000 && png.starts_with(b"\x89PNG"), "{} bytes", png.len());
}

//! The repros of issue 13 ("Reliability") and the simulator side of issue 10 (joint limits),
//! end to end through the binary: each bad input exits with code 2 and a message naming the
//! argument or key and the accepted range; nothing non-finite is printed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const WRIST_ESCAPE: &str = include_str!("../../../scenarios/wrist-escape.toml");
const PLANAR3: &str = include_str!("../../../robots/planar3.toml");

fn sroc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_reliability").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Exit code 2, every needle in stderr, nothing on stdout.
fn refused(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr should contain '{n}': {err}");
    }
    assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
}

/// wrist-escape with a line added after `robot = ...` (top-level keys) or at the end (tables).
fn scenario(top: &str, tables: &str) -> String {
    WRIST_ESCAPE.replacen("robot = \"puma560\"", &format!("robot = \"puma560\"\n{top}"), 1) + tables
}

#[test]
fn repro_1_and_2_run_sizes_beyond_the_bounds_are_refused() {
    let dir = tmp("sizes");
    let out = dir.join("out").display().to_string();
    for (name, top, tables, needles) in [
        ("d1e5", "duration = 1e5", "", &["duration", "rates.control_dt", "rates.plant_dt", "20000000 ticks", "100000000 plant steps"][..]),
        ("d1e9", "duration = 1e9", "", &["duration", "1.000e12 control ticks"][..]),
        ("dt1e-12", "", "\n[rates]\ncontrol_dt = 1e-12\nplant_dt = 1e-12\n", &["rates.control_dt", "[1e-5, 0.1] s", "got 1e-12"][..]),
        ("dt1e-7", "", "\n[rates]\ncontrol_dt = 1e-7\nplant_dt = 1e-7\n", &["rates.control_dt", "got 1e-7"][..]),
        (
            "sub",
            "",
            "\n[rates]\ncontrol_dt = 0.1\nplant_dt = 1e-12\n",
            &["rates.plant_dt", "at most 1000 plant steps per control tick"][..],
        ),
        // 10⁴ s at 1 kHz is a valid run, but not with every tick in the CSV.
        ("csv", "duration = 1e4", "", &["outputs.decimate", "10000001 rows", "decimate = 6"][..]),
    ] {
        let p = write(&dir, &format!("{name}.toml"), &scenario(top, tables));
        refused(&sroc(&["simulate", &p, "--out", &out]), needles);
        assert!(!dir.join("out").exists(), "{name}: nothing written");
    }
    // duration = 1000 is accepted: --check says what it takes, without running it.
    let p = write(&dir, "d1000.toml", &scenario("duration = 1000", ""));
    let o = sroc(&["simulate", &p, "--check", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["control_ticks"], 1_000_001);
    assert_eq!(v["plant_steps"], 5_000_000);
    assert_eq!(v["timeseries_rows"], 1_000_001);
    assert!(v["timeseries_bytes_estimate"].as_f64().unwrap() > 5e8);
    let o = sroc(&["simulate", &p, "--check"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("1000001 control ticks") && text.contains("timeseries.csv: 1000001 rows, about"), "{text}");
}

#[test]
fn a_streamed_run_writes_every_decimated_row() {
    let dir = tmp("stream");
    let p = write(&dir, "s.toml", &scenario("duration = 12", "\n[outputs]\ndecimate = 4\nplots = false\n"));
    let out = dir.join("out");
    let o = sroc(&["simulate", &p, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("12001 ticks") && text.contains("timeseries.csv (3001 rows)"), "{text}");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3002);
    assert!(csv.lines().last().unwrap().starts_with("12,"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["duration_s"], 12.0);
    for k in ["joint_limit_violations", "max_limit_excess_rad", "max_speed_ratio"] {
        assert!(v[k].is_number(), "{k}: {v}");
    }
}

#[test]
fn repro_3_map_ranges_must_be_meant() {
    let dir = tmp("map");
    let png = dir.join("m.png").display().to_string();
    let base = ["map", "--robot", "puma560", "--x-joint", "3", "--y-joint", "5", "--grid", "10x10", "--out", &png];
    let with = |extra: &[&str]| sroc(&[&base[..], extra].concat());
    refused(&with(&["--range-x=-1e308:1e308"]), &["--range-x", "within ±1e3", "out of range"]);
    refused(&with(&["--range-y", "0:1e-12"]), &["--range-y", "at least 1e-9"]);
    let o = sroc(&["map", "--robot", "puma560", "--x-joint", "3", "--y-joint", "5", "--grid", "-5x10", "--out", &png]);
    refused(&o, &["--grid", "2..=4000", "-5x10"]);
    let o = sroc(&["map", "--robot", "puma560", "--x-joint", "-3", "--y-joint", "5", "--out", &png]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--x-joint"));
    assert!(!dir.join("m.png").exists());
}

#[test]
fn repro_4_joint_speeds_must_be_meant() {
    refused(&sroc(&["inspect", "--robot", "puma560", "--q", "qz", "--qd", "1e308,1e308,0,0,0,0"]), &["--qd", "joint 1", "within ±1e3"]);
    refused(&sroc(&["inspect", "--robot", "puma560", "--q", "0,0,1e9,0,0,0"]), &["--q", "joint 3", "within ±1e3"]);
    // At the bounds the outputs are finite.
    let o = sroc(&["inspect", "--robot", "puma560", "--q", "1000,-1000,1000,0,1,0", "--qd", "1000,-1000,1000,1000,1000,1000", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(!v.to_string().contains("null"), "{v}");
}

#[test]
fn repro_5_and_10_robot_and_scenario_values_must_be_physical() {
    let dir = tmp("robots");
    for (name, from, to, needles) in [
        ("long", "a = 0.4", "a = 1e300", &["joints[0]", "within ±1e3", "got 1e300"][..]),
        ("heavy", "mass = 2.0", "mass = 1e308", &["joints[0].mass", "a mass ≤ 1e6 kg, got 1e308"][..]),
        ("names", "name = \"elbow\"", "name = \"shoulder\"", &["joints", "joints 1 and 2 both named 'shoulder'"][..]),
        (
            "triangle",
            "inertia = [1e-3, 0.01125, 0.01125, 0.0, 0.0, 0.0]",
            "inertia = [1e-3, 0.01125, 0.03, 0.0, 0.0, 0.0]",
            &["joints[1].inertia", "triangle inequality"][..],
        ),
        ("vlimit", "velocity = 3.0, torque = 60.0", "velocity = 5e-324, torque = 60.0", &["joints[0].limits.velocity", "≥ 1e-6"][..]),
    ] {
        assert!(PLANAR3.contains(from), "{from}");
        let p = write(&dir, &format!("{name}.toml"), &PLANAR3.replacen(from, to, 1));
        refused(&sroc(&["inspect", "--robot", &p, "--q", "0,0,0"]), needles);
    }
    let p = write(&dir, "far.toml", &WRIST_ESCAPE.replace("translate = [-0.15, 0.0, 0.0]", "translate = [1e300, 0, 0]"));
    refused(&sroc(&["simulate", &p, "--out", dir.join("out").to_str().unwrap()]), &["segments[0].translate", "within ±1e3"]);
}

#[test]
fn issue_10_starting_outside_the_limits_names_the_joint() {
    let dir = tmp("limits");
    write(&dir, "planar3.toml", PLANAR3);
    let text = "name = \"out\"\nrobot = \"planar3.toml\"\n[initial]\nq = [0.3, 1.2, -2.9]\n[controller]\nname = \"sr-osc\"\n\
                [[segments]]\ntype = \"hold\"\nduration = 1.0\n";
    let p = write(&dir, "out.toml", text);
    refused(&sroc(&["simulate", &p, "--out", dir.join("out").to_str().unwrap()]), &["initial.q", "joint 3 ('wrist')", "[-2.8, 2.8] rad"]);
}

#[test]
fn repro_10_demo_help_counts_its_runs() {
    let o = sroc(&["demo", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    let runs = 4 + sroc::control::names().filter(|n| !["sr-osc", "osc-dls", "osc"].contains(n)).count();
    assert!(help.contains(&format!("{runs} runs")), "{help}");
}

#[test]
fn singularities_never_print_inf() {
    let o = sroc(&["singularities", "--robot", "planar2", "--q", "zero"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("condition"), "{text}");
    assert!(!text.split_whitespace().any(|w| w == "inf" || w == "NaN"), "{text}");
}

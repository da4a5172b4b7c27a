//! End-to-end tests of `sroc discover` and `sroc demo-ur5`, and of `sroc singularities` and
//! `sroc map` on robot files that include a discovered catalog, running the built binary.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn sroc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

fn ok(args: &[&str]) -> String {
    let out = sroc(args);
    assert!(out.status.success(), "sroc {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).expect("stdout is JSON")
}

fn bad_input(args: &[&str], needle: &str) {
    let out = sroc(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "sroc {args:?}: expected exit 2, stderr: {err}");
    assert!(err.contains(needle), "sroc {args:?}: stderr should name '{needle}': {err}");
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_discover");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn repo(path: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(path).display().to_string()
}

/// No text a command prints may spell a non-finite number.
fn all_finite(text: &str) {
    for bad in ["NaN", "nan", "inf"] {
        assert!(!text.split(|c: char| !c.is_alphanumeric()).any(|w| w == bad), "non-finite number '{bad}' in output:\n{text}");
    }
}

#[test]
fn discover_writes_the_puma_catalog_and_reports_it() {
    let out = tmp("puma.catalog.toml");
    let o = json(&["discover", "--robot", "puma560", "--samples", "200", "--out", out.to_str().unwrap(), "--json"]);
    all_finite(&o.to_string());
    assert_eq!(o["robot"], "puma560");
    let names: Vec<&str> = o["singularities"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["elbow", "shoulder", "wrist"]);
    let wrist = &o["singularities"][2];
    assert_eq!((wrist["type"].as_str(), wrist["associated_joint"].as_u64(), wrist["frame"].as_u64()), (Some("II"), Some(4), Some(4)));
    assert_eq!(wrist["measure"]["kind"], "joint-sine");
    assert_eq!(wrist["direction"]["vector"], serde_json::json!([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]));
    assert!(wrist["factor"]["residual_rad"].as_f64().unwrap() < 1e-8);
    assert_eq!(wrist["factor"]["verification"]["regular"], 0);
    assert!(o["seconds"].as_f64().unwrap() < 60.0);
    // The catalog file is what the report says, and loads back.
    let c = sroc_io::robot_file::load_catalog(&out).unwrap();
    assert_eq!(c.singularities.len(), 3);
    assert_eq!((c.meta.dof, c.meta.control_point.as_deref()), (Some(6), Some("wrist_centre")));
    assert_eq!(c.singularities[2].threshold, wrist["threshold"].as_f64().unwrap());
    // The Markdown report.
    let md = ok(&["discover", "--robot", "puma560", "--samples", "200", "--out", out.to_str().unwrap(), "--threshold", "wrist=0.1"]);
    all_finite(&md);
    assert!(md.contains("| name | factor s(q) |") && md.contains("| wrist | 1 · sin(q5 + 0) |") && md.contains("0.1000 (given)"), "{md}");
}

#[test]
fn discover_reports_the_pandas_codimension_two_loci() {
    let out = tmp("panda.catalog.toml");
    let md = ok(&["discover", "--robot", "panda", "--samples", "300", "--out", out.to_str().unwrap()]);
    all_finite(&md);
    assert!(md.contains("No catalog entry") && md.contains("Loci without a catalog entry") && md.contains("codimension 2"), "{md}");
    let c = sroc_io::robot_file::load_catalog(&out).unwrap();
    assert!(c.singularities.is_empty());
}

#[test]
fn discover_bad_input_exits_2_naming_the_argument() {
    let out = tmp("bad.toml");
    let o = out.to_str().unwrap();
    bad_input(&["discover", "--robot", "puma560", "--samples", "3", "--out", o], "--samples");
    bad_input(&["discover", "--robot", "puma560", "--fraction", "1.5", "--out", o], "--fraction");
    bad_input(&["discover", "--robot", "puma560", "--threshold", "wrist", "--out", o], "--threshold");
    bad_input(&["discover", "--robot", "puma560", "--threshold", "wrist=-1", "--out", o], "--threshold");
    bad_input(
        &["discover", "--robot", "puma560", "--samples", "100", "--threshold", "head=0.1", "--out", o],
        "--threshold: thresholds: no discovered singularity is named 'head'",
    );
    bad_input(&["discover", "--robot", "puma", "--out", o], "unknown robot 'puma'");
    bad_input(&["discover", "--robot", "puma560", "--tip", "link6", "--out", o], "tip link");
    bad_input(&["discover", "--robot", "ur5", "--tip", "nosuch", "--out", o], "nosuch");
}

/// `sroc singularities` and `sroc map` use a discovered catalog included by a robot file exactly
/// as a hand-written one.
#[test]
fn singularities_and_map_use_an_included_discovered_catalog() {
    for robot in [repo("robots/ur5-discovered.toml"), {
        // A fresh discovery, included by a robot file of its own.
        let cat = tmp("ur5.catalog.toml");
        ok(&["discover", "--robot", "ur5", "--samples", "200", "--out", cat.to_str().unwrap()]);
        let file = tmp("ur5-own.toml");
        let urdf = repo("robots/ur5_robot.urdf");
        std::fs::write(&file, format!("urdf = {urdf:?}\ntip_link = \"tool0\"\ninclude = \"ur5.catalog.toml\"\n[[poses]]\nname = \"wrist_singular\"\nq = [0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0, 0.0]\n")).unwrap();
        file.display().to_string()
    }] {
        let o = json(&["singularities", "--robot", &robot, "--q", "wrist_singular", "--json"]);
        all_finite(&o.to_string());
        assert_eq!(o["catalog"], "declared");
        let s = o["singularities"].as_array().unwrap();
        let names: Vec<&str> = s.iter().map(|x| x["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["elbow", "shoulder", "wrist"], "{robot}");
        let wrist = &s[2];
        assert_eq!(
            (wrist["active"].as_bool(), wrist["classified_type"].as_str(), wrist["type"].as_str()),
            (Some(true), Some("II"), Some("II"))
        );
        let png = tmp("map.png");
        let m = json(&[
            "map",
            "--robot",
            &robot,
            "--x-joint",
            "3",
            "--y-joint",
            "5",
            "--grid",
            "61x61",
            "--out",
            png.to_str().unwrap(),
            "--json",
        ]);
        let cells: Vec<f64> = m["singularities"].as_array().unwrap().iter().map(|x| x["cells_active"].as_f64().unwrap()).collect();
        assert_eq!(cells.len(), 3);
        assert!(cells[0] > 0.0 && cells[2] > 0.0, "elbow and wrist regions cross the q3 × q5 map: {cells:?}");
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
}

#[test]
fn demo_ur5_runs_the_discovered_catalog_in_the_closed_loop() {
    let out = tmp("demo-ur5");
    let o = json(&["demo-ur5", "--samples", "200", "--out", out.to_str().unwrap(), "--json"]);
    all_finite(&o.to_string());
    assert_eq!(o["catalog"].as_array().unwrap().len(), 3);
    for scenario in ["ur5-wrist-crossing", "ur5-elbow-reach", "ur5-shoulder-crossing"] {
        for run in ["sr-osc-discovered", "sr-osc-svd-regions", "osc-dls"] {
            let s = &o[scenario][run];
            assert_eq!(s["diverged"], false, "{scenario} {run}");
            assert!(out.join(scenario).join(run).join("summary.json").is_file());
        }
        assert!(out.join(format!("{scenario}.png")).is_file());
    }
    // The wrist crossing: the discovered catalog's region is entered and left, and the position
    // stays within a millimetre (its lost direction is the rotation about x4).
    let w = &o["ur5-wrist-crossing"]["sr-osc-discovered"];
    assert_eq!(w["region_exits"], 1);
    assert!(w["max_position_error_m"].as_f64().unwrap() < 1e-3);
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    all_finite(&md);
    assert!(md.contains("## ur5-wrist-crossing") && md.contains("| sr-osc, discovered catalog |"));
    assert!(out.join("robot/ur5-discovered.toml").is_file() && out.join("ur5.catalog.toml").is_file());
}

//! End-to-end tests of `sroc singularities`, `sroc map` and `sroc inspect`, running the built
//! binary.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn sroc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

/// Runs a command that must succeed and print JSON.
fn json(args: &[&str]) -> Value {
    let out = sroc(args);
    assert!(out.status.success(), "sroc {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Runs a command that must fail with exit code 2 and a message containing `needle`.
fn bad_input(args: &[&str], needle: &str) {
    let out = sroc(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "sroc {args:?}: expected exit 2, stderr: {err}");
    assert!(err.contains(needle), "sroc {args:?}: stderr should name '{needle}': {err}");
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_singularities");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

/// `a ≈ ±b` entrywise.
fn parallel(a: &[f64], b: &[f64], tol: f64) -> bool {
    let d = |s: f64| a.iter().zip(b).all(|(x, y)| (x - s * y).abs() < tol);
    a.len() == b.len() && (d(1.0) || d(-1.0))
}

fn entry<'a>(o: &'a Value, name: &str) -> &'a Value {
    o["singularities"].as_array().unwrap().iter().find(|s| s["name"] == name).unwrap_or_else(|| panic!("no singularity '{name}'"))
}

#[test]
fn puma_at_zero_is_in_wrist_lock_only() {
    let o = json(&["singularities", "--robot", "puma560", "--q", "0,0,0,0,0,0", "--json"]);
    assert_eq!(o["robot"], "puma560");
    assert_eq!(o["catalog"], "declared");
    assert!(o["measure"].as_f64().unwrap().abs() < 1e-12);
    assert!(o["sigma_min"].as_f64().unwrap() < 1e-12);
    assert!(o["condition"].is_null(), "condition is infinite at a singularity");
    assert_eq!(vec_of(&o["singular_values"]).len(), 6);
    assert_eq!(o["rank_loss"], 1);
    let dirs = o["svd_directions"].as_array().unwrap();
    assert_eq!(dirs.len(), 1);
    assert!(parallel(&vec_of(&dirs[0]), &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], 1e-9));
    let nulls = o["null_motions"].as_array().unwrap();
    assert_eq!(nulls.len(), 1);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(parallel(&vec_of(&nulls[0]), &[0.0, 0.0, 0.0, h, 0.0, -h], 1e-9), "joints 4 and 6 counter-rotate");

    let wrist = entry(&o, "wrist");
    assert_eq!(wrist["active"], true);
    assert_eq!(wrist["type"], "II");
    assert_eq!(wrist["boundary"], false);
    assert_eq!(wrist["frame"], 4);
    assert_eq!(wrist["associated_joint"], 4);
    assert_eq!(wrist["threshold"], 0.1);
    assert!(parallel(&vec_of(&wrist["direction_base"]), &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], 1e-9));
    assert_eq!(wrist["classified_type"], "II", "q5 = 0 is exactly singular, so it is classified");
    assert!(wrist["escape_rate"].as_f64().unwrap() < 0.05);

    for (name, frame, joint) in [("elbow", 2, 3), ("head", 1, 1)] {
        let e = entry(&o, name);
        assert_eq!(e["active"], false, "{name}");
        assert_eq!(e["type"], "I", "{name}");
        assert_eq!(e["boundary"], true, "{name}");
        assert_eq!(e["frame"], frame, "{name}");
        assert_eq!(e["associated_joint"], joint, "{name}");
        assert!(e["classified_type"].is_null(), "{name} is not exactly singular");
        assert!(e["escape_rate"].is_null() && e["turn_rate"].is_null(), "{name}");
        let d = vec_of(&e["direction_base"]);
        assert!((d.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9, "{name}: unit direction");
    }
    assert!(parallel(&vec_of(&entry(&o, "head")["direction_base"]), &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0], 1e-9));
}

#[test]
fn head_direction_is_translation_along_y1() {
    let q1: f64 = 0.7;
    let o = json(&["singularities", "--robot", "puma560", "--q", "0.7,0.3,-0.4,0.2,0.9,0.1", "--json"]);
    let head = entry(&o, "head");
    assert!(parallel(&vec_of(&head["direction_base"]), &[-q1.sin(), q1.cos(), 0.0, 0.0, 0.0, 0.0], 1e-9), "{head}");
    // Away from every singularity: nothing lost, nothing classified.
    assert_eq!(o["rank_loss"], 0);
    assert!(o["svd_directions"].as_array().unwrap().is_empty());
    assert!(o["condition"].as_f64().unwrap().is_finite());
    for s in o["singularities"].as_array().unwrap() {
        assert!(s["classified_type"].is_null(), "{s}");
    }
}

#[test]
fn exact_elbow_lock_of_the_planar_arm_is_classified_type_one() {
    let o = json(&["singularities", "--robot", "planar2", "--q", "zero", "--json"]);
    let elbow = entry(&o, "elbow");
    assert_eq!(elbow["active"], true);
    assert_eq!(elbow["frame"], 0);
    assert_eq!(elbow["associated_joint"], 2);
    assert_eq!(elbow["classified_type"], "I");
    assert!(elbow["escape_rate"].as_f64().unwrap() > 0.05);
}

#[test]
fn robot_without_catalog_reports_svd_only() {
    let file = tmp("two_link_no_catalog.toml");
    std::fs::write(
        &file,
        r#"
name = "two-link"
convention = "standard"
gravity = [0.0, -9.81, 0.0]
task_axes = ["vx", "vy"]

[[joints]]
type = "revolute"
a = 0.5
alpha = 0.0
d = 0.0
mass = 1.0
com = [-0.25, 0.0, 0.0]
inertia = [1e-3, 0.02, 0.02, 0.0, 0.0, 0.0]

[[joints]]
type = "revolute"
a = 0.4
alpha = 0.0
d = 0.0
mass = 1.0
com = [-0.2, 0.0, 0.0]
inertia = [1e-3, 0.013, 0.013, 0.0, 0.0, 0.0]
"#,
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = json(&["singularities", "--robot", f, "--q", "0.2,0", "--json"]);
    assert_eq!(o["catalog"], "svd");
    assert!(o["singularities"].as_array().unwrap().is_empty());
    assert_eq!(o["rank_loss"], 1);
    let out = sroc(&["singularities", "--robot", f, "--q", "0.2,0"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("none declared"), "{text}");
    // The map works without a catalog too.
    let png = tmp("two_link.png");
    let m = json(&["map", "--robot", f, "--x-joint", "1", "--y-joint", "2", "--grid", "12x10", "--out", png.to_str().unwrap(), "--json"]);
    assert!(m["singularities"].as_array().unwrap().is_empty());
}

#[test]
fn text_mode_prints_the_catalog_table() {
    let out = sroc(&["singularities", "--robot", "puma560", "--q", "qz"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for word in ["det J_t", "rank loss", "elbow", "head", "wrist", "II (escape"] {
        assert!(text.contains(word), "missing '{word}' in:\n{text}");
    }
}

#[test]
fn map_writes_png_csv_and_summary() {
    let png = tmp("puma_q3_q5.png");
    let csv = tmp("puma_q3_q5.csv");
    let _ = std::fs::remove_file(&png);
    let _ = std::fs::remove_file(&csv);
    let o = json(&[
        "map",
        "--robot",
        "puma560",
        "--x-joint",
        "3",
        "--y-joint",
        "5",
        "--grid",
        "40x30",
        "--out",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert!(bytes.len() > 10_000, "a real image, {} bytes", bytes.len());

    let text = std::fs::read_to_string(&csv).expect("csv written");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "qx,qy,s,s_elbow,s_head,s_wrist");
    assert_eq!(lines.len(), 1 + 40 * 30);
    for l in &lines[1..] {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 6);
        assert!(v.iter().all(|x| x.is_finite()));
        assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&v[0]));
        // s_wrist = −sin q5 (the y joint).
        assert!((v[5] + v[1].sin()).abs() < 1e-12, "{l}");
    }

    assert_eq!(o["robot"], "puma560");
    assert_eq!(o["out"], png.to_str().unwrap());
    assert_eq!(vec_of(&o["grid"]), [40.0, 30.0]);
    assert_eq!(o["x_joint"], 3);
    assert_eq!(o["y_joint"], 5);
    let (lo, hi) = (o["min_abs_s"].as_f64().unwrap(), o["max_abs_s"].as_f64().unwrap());
    assert!(0.0 <= lo && lo < hi, "{lo} {hi}");
    let names: Vec<&str> = o["singularities"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["elbow", "head", "wrist"]);
    for s in o["singularities"].as_array().unwrap() {
        let f = s["cells_active"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f), "{s}");
    }
    // Row centres nearest the wrist lock are q5 = ±π/30 (|sin| = 0.1045 > 0.1): outside; the
    // elbow region (±0.046 rad about each zero) holds one of the 40 columns each.
    assert_eq!(entry(&o, "wrist")["cells_active"].as_f64().unwrap(), 0.0);
    assert!((entry(&o, "elbow")["cells_active"].as_f64().unwrap() - 2.0 / 40.0).abs() < 1e-12);
}

#[test]
fn map_respects_ranges_and_q() {
    let png = tmp("puma_ranges.png");
    let csv = tmp("puma_ranges.csv");
    let out = sroc(&[
        "map",
        "--robot",
        "puma560",
        "--x-joint",
        "2",
        "--y-joint",
        "3",
        "--grid",
        "4x3",
        "--range-x",
        "-1:1",
        "--range-y",
        "0:0.3",
        "--q",
        "0.1,0,0,0,0.5,0",
        "--out",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 12);
    // Cell centres: x = -0.75, -0.25, 0.25, 0.75; y = 0.05, 0.15, 0.25.
    assert!((rows[0][0] + 0.75).abs() < 1e-12 && (rows[0][1] - 0.05).abs() < 1e-12);
    assert!((rows[11][0] - 0.75).abs() < 1e-12 && (rows[11][1] - 0.25).abs() < 1e-12);
    // The fixed q5 = 0.5 shows in the wrist factor.
    assert!(rows.iter().all(|r| (r[5] + 0.5f64.sin()).abs() < 1e-12));
}

#[test]
fn bad_input_exits_2_naming_the_argument() {
    fn s(q: &str) -> Vec<&str> {
        vec!["singularities", "--robot", "puma560", "--q", q]
    }
    bad_input(&s("0,0,nan,0,0,0"), "--q");
    bad_input(&s("0,0,0"), "--q");
    bad_input(&s("0,0,x,0,0,0"), "--q");
    bad_input(&s("nosuchpose"), "--q");
    bad_input(&["singularities", "--robot", "nosuchrobot", "--q", "0"], "unknown robot 'nosuchrobot'");
    bad_input(&["singularities", "--robot", "puma560", "--q", "qz", "--tol", "0"], "--tol");

    let png = tmp("bad.png");
    let p = png.to_str().unwrap();
    let m = |extra: &[&'static str]| {
        let mut v = vec!["map", "--robot", "puma560", "--out", p];
        v.extend_from_slice(extra);
        v
    };
    bad_input(&m(&["--x-joint", "7", "--y-joint", "3"]), "--x-joint");
    bad_input(&m(&["--x-joint", "0", "--y-joint", "3"]), "--x-joint");
    bad_input(&m(&["--x-joint", "2", "--y-joint", "9"]), "--y-joint");
    bad_input(&m(&["--x-joint", "3", "--y-joint", "3"]), "--y-joint");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--grid", "1x400"]), "--grid");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--grid", "4001x4"]), "--grid");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--grid", "40"]), "--grid");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--range-x", "1:-1"]), "--range-x");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--range-y", "0:inf"]), "--range-y");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--range-y", "-1"]), "--range-y");
    bad_input(&m(&["--x-joint", "1", "--y-joint", "2", "--q", "0,0,nan,0,0,0"]), "--q");
    bad_input(&["map", "--robot", "nosuchrobot", "--x-joint", "1", "--y-joint", "2", "--out", p], "unknown robot");
    bad_input(&["map", "--robot", "puma560", "--x-joint", "1", "--y-joint", "2", "--out", "/nonexistent-dir/x.png"], "--out");
    bad_input(&["map", "--robot", "puma560", "--x-joint", "1", "--y-joint", "2", "--out", "map.jpg"], "--out");
    bad_input(&["map", "--robot", "puma560", "--x-joint", "1", "--y-joint", "2", "--out", p, "--csv", "/nonexistent-dir/x.csv"], "--csv");
}

#[test]
fn inspect_puma_at_zero() {
    let o = json(&["inspect", "--robot", "puma560", "--q", "0,0,0,0,0,0", "--json"]);
    assert!(o["det_j"].as_f64().unwrap().abs() < 1e-12);
    let p = vec_of(&o["position"]);
    for (a, b) in p.iter().zip([0.4115, 0.1501, 0.4331]) {
        assert!((a - b).abs() < 5e-5, "position {p:?}");
    }
    let mm = o["mass_matrix"].as_array().unwrap();
    let diag: Vec<f64> = (0..6).map(|i| mm[i][i].as_f64().unwrap()).collect();
    for (a, b) in diag.iter().zip([4.2740, 6.7967, 1.1787, 0.2040, 0.1817, 0.2059]) {
        assert!((a - b).abs() < 5e-5, "mass matrix diagonal {diag:?}");
    }
    bad_input(&["inspect", "--robot", "puma560", "--q", "0,0,0"], "--q");
}

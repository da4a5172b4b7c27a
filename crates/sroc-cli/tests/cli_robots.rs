//! End-to-end tests of robot loading on the command line: `--tip` / `--base` on every command
//! that takes `--robot`, the shipped robot files by name, and exit code 2 for robot files the
//! loader refuses (branched URDF without a tip, xacro, massless chain).

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn sroc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

fn json(args: &[&str]) -> Value {
    let out = sroc(args);
    assert!(out.status.success(), "sroc {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn bad_input(args: &[&str], needle: &str) {
    let out = sroc(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "sroc {args:?}: expected exit 2, stderr: {err}");
    assert!(err.contains(needle), "sroc {args:?}: stderr should contain '{needle}': {err}");
}

fn robots(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(name).display().to_string()
}

fn tmp(name: &str, text: &str) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_robots");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
    dir.join(name).display().to_string()
}

const HOME7: &str = "0,-0.78,0,-2.36,0,1.57,0.78";

#[test]
fn stock_panda_urdf_needs_a_tip_on_every_command() {
    let panda = robots("panda.urdf");
    let png = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_robots-map.png").display().to_string();
    for args in [
        vec!["inspect", "--robot", &panda, "--q", HOME7],
        vec!["singularities", "--robot", &panda, "--q", HOME7],
        vec!["map", "--robot", &panda, "--x-joint", "5", "--y-joint", "6", "--grid", "4x4", "--out", &png],
        vec!["bench", "--robot", &panda, "--seconds", "0.001"],
    ] {
        bad_input(&args, "candidate tips: panda_hand, panda_hand_tcp, panda_leftfinger, panda_rightfinger");
        let mut with_tip = args.clone();
        with_tip.extend(["--tip", "panda_hand"]);
        let out = sroc(&with_tip);
        assert!(out.status.success(), "sroc {with_tip:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let v = json(&["inspect", "--robot", &panda, "--tip", "panda_link8", "--q", HOME7, "--json"]);
    assert_eq!(v["control_point"], "panda_link8", "{v}");
    bad_input(&["inspect", "--robot", &panda, "--tip", "panda_hnd", "--q", HOME7], "tip link: expected the name of a link");
    bad_input(&["inspect", "--robot", "puma560", "--tip", "link6", "--q", "qz"], "puma560: tip link: expected a URDF");
}

#[test]
fn shipped_robot_files_load_by_name() {
    for (name, cp) in [("ur5", "tool0"), ("panda", "panda_hand_tcp"), ("jaco2", "j2s6s200_end_effector")] {
        let v = json(&["inspect", "--robot", name, "--q", "home", "--json"]);
        assert_eq!(v["control_point"], cp, "{name}: {v}");
    }
    // --base / --tip override a robot file's chain.
    let v = json(&["inspect", "--robot", "panda", "--tip", "panda_link8", "--q", "home", "--json"]);
    assert_eq!(v["control_point"], "panda_hand_tcp", "{v}");
    bad_input(&["inspect", "--robot", "panda", "--tip", "panda_link6", "--q", "home"], "poses[0].q: expected 6 entries");
    bad_input(&["inspect", "--robot", "ur10", "--q", "home"], "puma560, puma560-std, planar2, ur5, panda, jaco2");
}

#[test]
fn refused_robot_files_exit_2_naming_the_problem() {
    let xacro = tmp("arm.urdf.xacro", "<robot name=\"a\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\"/>");
    bad_input(&["inspect", "--robot", &xacro, "--q", "0"], "`xacro arm.urdf.xacro > arm.urdf`");
    let ghost = tmp(
        "ghost.urdf",
        r#"<robot name="g"><link name="b"/><link name="u"/><joint name="j" type="revolute"><parent link="b"/><child link="u"/><axis xyz="0 0 1"/></joint></robot>"#,
    );
    bad_input(&["inspect", "--robot", &ghost, "--q", "0"], "link 'u': has no <inertial>");
    let dup = tmp(
        "dup.urdf",
        r#"<robot name="d"><link name="b"/><link name="u"/><link name="v"/>
           <joint name="j" type="revolute"><parent link="b"/><child link="u"/></joint>
           <joint name="j" type="revolute"><parent link="u"/><child link="v"/></joint></robot>"#,
    );
    bad_input(&["inspect", "--robot", &dup, "--q", "0,0"], "joint 'j': is defined twice");
}

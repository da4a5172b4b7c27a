//! The paper's claims (paper §8; docs/algorithm.md §5) on the default wrist-escape run, as measured
//! properties with stated margins, plus scenario-file errors and the shipped scenarios.

use sroc::control::{NullMotion, SrOsc, SrOscOptions};
use sroc_sim::{simulate, Scenario, Summary};
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{name}.toml"));
    Scenario::load(&p).unwrap()
}

fn run(sc: &Scenario, controller: &str, null_off: bool) -> Summary {
    let mut sim = sc.build(Some(controller)).unwrap();
    if null_off {
        sim.controller = Box::new(SrOsc::new(SrOscOptions { null_motion: NullMotion::Off, ..Default::default() }));
    }
    simulate(&mut sim).unwrap().1
}

#[test]
fn wrist_escape_reproduces_the_papers_claims() {
    let sc = scenario("wrist-escape");
    let with = run(&sc, "sr-osc", false);
    let without = run(&sc, "sr-osc", true);
    let dls = run(&sc, "osc-dls", false);
    let osc = run(&sc, "osc", false);
    println!("with null: {with:?}\nwithout: {without:?}\nosc-dls: {dls:?}\nosc: {osc:?}");
    // Both runs start in the region and leave it.
    for s in [&with, &without] {
        assert!(s.time_in_region_s > 0.1 && s.region_exits >= 1, "{s:?}");
    }
    // Null motion reduces the peak orientation error, the error at exit and the acceleration
    // spike after exit substantially. With the type II branch escape (the null motion tracks the
    // inverse-kinematics solution of the reference on the branch decided from the preview)
    // measured: 971× (2.59° against 0.0027°), 3850× (0.92° against 2.4e-4°) and 20× (2.42
    // against 0.121 rad/s²); asserted ≥ 100×, ≥ 100× and ≥ 5×. (The angle potential alone, the
    // earlier escape, gave ≈ 4×, 7× and 4×.)
    let ratio = |a: f64, b: f64| a / b.max(1e-12);
    let r_peak = ratio(without.max_orientation_error_rad, with.max_orientation_error_rad);
    let r_exit = ratio(without.exit_error_rad.unwrap(), with.exit_error_rad.unwrap());
    let r_jerk = ratio(without.exit_peak_angular_accel_rad_s2.unwrap(), with.exit_peak_angular_accel_rad_s2.unwrap());
    println!("no-null / null: peak orientation error {r_peak:.2}, exit error {r_exit:.2}, exit angular acceleration {r_jerk:.2}");
    assert!(r_peak >= 100.0 && r_exit >= 100.0 && r_jerk >= 5.0, "{r_peak} {r_exit} {r_jerk}");
    // No controller but osc diverges; torques stay within the limits (no saturation needed);
    // nothing drifts during the final hold.
    for s in [&with, &without, &dls] {
        assert!(!s.diverged, "{} diverged: {:?}", s.controller, s.diagnosis);
        assert_eq!(s.saturated_fraction, 0.0, "{} saturated", s.controller);
        let limits = sroc::model::robots::PUMA560_TORQUE_LIMITS;
        assert!(s.max_abs_torque_nm.iter().zip(limits).all(|(t, l)| *t <= l));
        assert!(s.hold_drift_rad.unwrap() < 1e-6, "{} drifts {:?}", s.controller, s.hold_drift_rad);
        assert!(s.final_position_error_m < 1e-4 && s.final_orientation_error_rad < 1e-3);
    }
    // The plain inverse cannot start from an exact singularity: it reports it and does not move.
    assert!(osc.unhealthy_ticks > 0);
}

#[test]
fn shipped_scenarios_run_with_sr_osc_without_diverging() {
    for name in ["wrist-escape", "wrist-crossing", "head-crossing", "elbow-reach", "planar-elbow", "wrist-escape-flange"] {
        let sc = scenario(name);
        let s = run(&sc, "sr-osc", false);
        assert!(!s.diverged, "{name}: {:?}", s.diagnosis);
        assert!(s.hold_drift_rad.unwrap() < 1e-2, "{name}: hold drift {:?}", s.hold_drift_rad);
        assert_eq!(s.saturated_fraction, 0.0, "{name}: saturated");
    }
}

/// The SVD direction source (robots without a catalog) handles the type I boundary too: the
/// workspace limit on `σ_min` and its null potential keep the arm from flailing at full stretch
/// (before they existed, planar-elbow saturated 44 % of the ticks and drifted 2.9 rad in the hold).
#[test]
fn svd_source_holds_type_i_boundaries() {
    for name in ["planar-elbow", "elbow-reach", "head-crossing"] {
        let sc = scenario(name);
        let s = run(&sc, "sr-osc-svd", false);
        assert!(!s.diverged, "{name}: {:?}", s.diagnosis);
        assert!(s.saturated_fraction < 0.01, "{name}: saturated {}", s.saturated_fraction);
        assert!(s.hold_drift_rad.unwrap() < 1e-2, "{name}: hold drift {:?}", s.hold_drift_rad);
    }
}

#[test]
fn perturbed_plant_with_noise_and_delay_still_escapes() {
    let mut sc = scenario("wrist-escape");
    sc.plant.mass_scale = 1.1;
    sc.plant.inertia_scale = 0.9;
    sc.plant.com_offset = [0.002, -0.001, 0.003];
    sc.plant.noise_q = 1e-5;
    sc.plant.noise_qd = 1e-4;
    sc.plant.delay_ticks = 1;
    sc.plant.extra_viscous = vec![0.5; 6];
    let s = run(&sc, "sr-osc", false);
    assert!(!s.diverged, "{:?}", s.diagnosis);
    assert!(s.region_exits >= 1 && s.max_position_error_m < 0.01, "{s:?}");
}

fn parse_err(text: &str) -> String {
    match Scenario::parse(text, "test.toml").and_then(|s| s.build(None).map(|_| ())) {
        Ok(()) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const GOOD: &str = r#"
name = "t"
robot = "planar2"
[initial]
pose = "bent"
[controller]
name = "sr-osc"
[[segments]]
type = "cartesian"
duration = 1.0
translate = [0.05, 0.0, 0.0]
[[segments]]
type = "hold"
duration = 1.0
"#;

#[test]
fn scenario_errors_name_the_key() {
    assert!(Scenario::parse(GOOD, "good.toml").unwrap().build(None).is_ok());
    let e = parse_err(&GOOD.replace("name = \"t\"", "name = \"t\"\nspeed = 3"));
    assert!(e.contains("test.toml") && e.contains("speed"), "{e}");
    let e = parse_err(&GOOD.replace("duration = 1.0\ntranslate", "duration = -1.0\ntranslate"));
    assert!(e.contains("segments[0].duration"), "{e}");
    let e = parse_err(&GOOD.replace("robot = \"planar2\"\n", ""));
    assert!(e.contains("robot"), "{e}");
    let e = parse_err(&GOOD.replace("type = \"hold\"\nduration = 1.0", "type = \"hold\"\nduration = 0.5"));
    assert!(e.contains("segments") && e.contains("hold"), "{e}");
    let e = parse_err(&GOOD.replace("name = \"sr-osc\"", "name = \"pid\""));
    assert!(e.contains("controller.name") && e.contains("sr-osc"), "{e}");
    let e = parse_err(&GOOD.replace("pose = \"bent\"", "pose = \"folded\""));
    assert!(e.contains("initial.pose") && e.contains("bent"), "{e}");
    let e = parse_err(&GOOD.replace("translate = [0.05, 0.0, 0.0]", "translate = [0.05, 0.0, 0.0]\nframe = \"start:9\""));
    assert!(e.contains("segments[0].frame"), "{e}");
    let e = parse_err(&GOOD.replace("[controller]\nname = \"sr-osc\"", "[controller]\nname = \"sr-osc\"\ntransition = \"smooth\""));
    assert!(e.contains("controller.transition"), "{e}");
    let e = parse_err(&GOOD.replace("robot = \"planar2\"", "robot = \"nosuch\""));
    assert!(e.contains("robot") && e.contains("puma560"), "{e}");
    let e = parse_err(&format!("{GOOD}\n[plant]\nmass_scale = 0.0\n"));
    assert!(e.contains("plant.mass_scale"), "{e}");
    let e = parse_err(&format!("{GOOD}\n[rates]\ncontrol_dt = 0.001\nplant_dt = 0.0003\n"));
    assert!(e.contains("rates.plant_dt"), "{e}");
    let e = parse_err(&GOOD.replace("[[segments]]\ntype = \"cartesian\"", "[[segments]]\ntype = \"spline\""));
    assert!(e.contains("spline") || e.contains("type"), "{e}");
}

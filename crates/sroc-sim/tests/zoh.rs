//! The zero-order-hold compensation (`zoh = "predict"`, `sroc::control::Zoh`): the command
//! computed for the middle of the hold instead of the sampled instant. Measured properties with
//! stated margins, never timed.

use sroc_sim::{simulate, Scenario, Summary};
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{name}.toml"));
    Scenario::load(&p).unwrap()
}

fn run(sc: &Scenario, controller: &str, zoh: &str) -> Summary {
    let mut sc = sc.clone();
    sc.controller.zoh = Some(zoh.into());
    let (_, s) = simulate(&mut sc.build(Some(controller)).unwrap()).unwrap();
    assert!(!s.diverged && s.saturated_fraction == 0.0, "{controller} zoh {zoh}: {s:?}");
    // osc-dls has no joint-limit handling (on the Panda it runs q7 0.77 rad past its limit).
    assert!(controller == "osc-dls" || s.joint_limit_violations == 0, "{controller} zoh {zoh}: {s:?}");
    s
}

/// Panda wrist crossing (nominal, observer on as shipped): without the compensation every
/// torque controller has a tracking floor proportional to the period, and sr-osc's 7.1 µm is
/// that floor (0.25 ms: 1.8 µm); with it sr-osc peaks at 0.29 µm and 1.3 µrad, against osc-dls's
/// 24.7 µm and 13.9 µrad (whose error is the singularity's, not the hold's). Asserted: sr-osc ≤
/// 1 µm and ≤ 1/10 of osc-dls with no more orientation error; without the compensation ≥ 5× more.
#[test]
fn the_hold_floor_goes_on_the_panda_wrist_crossing() {
    let sc = scenario("panda-wrist-crossing");
    assert_eq!(sc.controller.zoh.as_deref(), Some("predict"));
    let sr = run(&sc, "sr-osc", "predict");
    let dls = run(&sc, "osc-dls", "predict");
    let sr_off = run(&sc, "sr-osc", "off");
    println!(
        "sr-osc {} m {} rad (off: {} m); osc-dls {} m {} rad",
        sr.max_position_error_m,
        sr.max_orientation_error_rad,
        sr_off.max_position_error_m,
        dls.max_position_error_m,
        dls.max_orientation_error_rad
    );
    assert!(sr.max_position_error_m <= 1e-6, "{}", sr.max_position_error_m);
    assert!(sr.max_position_error_m <= dls.max_position_error_m / 10.0);
    assert!(sr.max_orientation_error_rad <= dls.max_orientation_error_rad);
    assert!(sr_off.max_position_error_m >= 5.0 * sr.max_position_error_m);
}

/// On the paper's escape (PUMA, no observer) the compensation changes no decision and only
/// lowers the floor: 1.10 → 0.33 µm, orientation within 1 % (0.0466 → 0.0468 mrad).
#[test]
fn the_hold_compensation_keeps_the_papers_escape() {
    let sc = scenario("wrist-escape");
    let on = run(&sc, "sr-osc", "predict");
    let off = run(&sc, "sr-osc", "off");
    println!(
        "on {} m {} rad; off {} m {} rad",
        on.max_position_error_m, on.max_orientation_error_rad, off.max_position_error_m, off.max_orientation_error_rad
    );
    assert!(on.max_position_error_m <= 0.5 * off.max_position_error_m);
    assert!((on.max_orientation_error_rad - off.max_orientation_error_rad).abs() <= 0.01 * off.max_orientation_error_rad);
}

/// Bad keys are refused with the key named; the scenario fills the period from its rates.
#[test]
fn zoh_keys_are_validated() {
    let mut sc = scenario("wrist-escape");
    sc.controller.zoh = Some("later".into());
    assert!(sc.build(None).err().unwrap().to_string().contains("zoh"));
    sc.controller.zoh = Some("predict".into());
    sc.controller.zoh_period = Some(-1.0);
    assert!(sc.build(None).err().unwrap().to_string().contains("zoh_period"));
}

//! The momentum observer (`observer = "momentum"`, `sroc::control::Observer`) under the
//! campaign's perturbations (encoder noise, 0–2 ticks of delay, masses and inertias ×[0.8, 1.2],
//! COM offsets ≤ 1 cm, extra viscous and Coulomb friction): without it every torque controller
//! has a position floor of a few millimetres set by the model error (task-space PD with the
//! model's `b + g`), which hides what the singularity treatment does. Measured properties with
//! stated margins, never timed.

use sroc_sim::campaign::{draw, perturbed, run_variant, RunMetrics, Variant};
use sroc_sim::{simulate, Scenario};
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{name}.toml"));
    Scenario::load(&p).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// Medians of the peak position (m) and orientation (rad) errors of `controller` over the
/// first `n` draws of the scenario's campaign (seed 1).
fn perturbed_medians(sc: &Scenario, controller: &str, n: usize) -> (f64, f64) {
    let model = sc.robot().unwrap();
    let v = Variant { controller: controller.into(), null_off: false };
    let runs: Vec<RunMetrics> = (0..n).map(|k| run_variant(&perturbed(sc, &draw(&sc.campaign, &model, 1, k)), &v).unwrap()).collect();
    assert!(runs.iter().all(|r| !r.diverged && !r.saturated), "{controller}: {runs:?}");
    (median(runs.iter().map(|r| r.peak_position_m).collect()), median(runs.iter().map(|r| r.peak_orientation_rad).collect()))
}

fn with_observer(mut sc: Scenario) -> Scenario {
    sc.controller.observer = Some("momentum".into());
    sc
}

/// UR5 wrist crossing on the discovered catalog, 20 draws (`sroc campaign`): without the
/// observer sr-osc 4.59 mm / 2.25° and osc-dls 5.70 mm / 2.87° (medians); with it (both
/// controllers, K_O = 200 1/s) sr-osc 0.22 mm / 0.28° and osc-dls 6.67 mm / 0.37°. Asserted over
/// 6 draws: with the observer sr-osc's median position ≤ 1/10 of osc-dls's and ≤ 1/5 of its own
/// without it, and its median orientation no worse than osc-dls's.
#[test]
fn observer_lifts_the_model_error_floor_on_the_ur5_wrist_crossing() {
    let mut sc = scenario("ur5-wrist-crossing");
    sc.robot = "../robots/ur5-discovered.toml".into();
    let n = 6;
    // The shipped scenario has the observer on, with its friction estimate; the floor is
    // measured with both off, then the observer alone is put back.
    sc.controller.observer = Some("off".into());
    sc.controller.friction = None;
    let (sr_off, _) = perturbed_medians(&sc, "sr-osc", n);
    let obs = with_observer(sc);
    let (sr_p, sr_o) = perturbed_medians(&obs, "sr-osc", n);
    let (dls_p, dls_o) = perturbed_medians(&obs, "osc-dls", n);
    println!("sr-osc {sr_p} m {sr_o} rad (without the observer {sr_off} m); osc-dls {dls_p} m {dls_o} rad");
    assert!(sr_p <= dls_p / 10.0, "{sr_p} {dls_p}");
    assert!(sr_p <= sr_off / 5.0, "{sr_p} {sr_off}");
    assert!(sr_o <= dls_o, "{sr_o} {dls_o}");
}

/// Nominal (no perturbation) the observer estimates almost nothing and changes nothing: on the
/// paper's escape the peak errors with it are within 1 % of those without it (measured 1.1031 →
/// 1.1031 µm, 0.0027° → 0.0027°). The discrete observer integrates the momentum balance by the
/// trapezoidal rule; with the rectangle rule it had estimated a fake `O(T)` disturbance that
/// its compensation then injected (1.10 → 2.01 µm here).
#[test]
fn observer_is_quiet_on_an_exact_model() {
    let sc = scenario("wrist-escape");
    let (_, off) = simulate(&mut sc.build(None).unwrap()).unwrap();
    let (_, on) = simulate(&mut with_observer(sc).build(None).unwrap()).unwrap();
    println!(
        "off {} rad {} m; on {} rad {} m",
        off.max_orientation_error_rad, off.max_position_error_m, on.max_orientation_error_rad, on.max_position_error_m
    );
    assert!(on.max_orientation_error_rad <= 1.01 * off.max_orientation_error_rad + 1e-9);
    assert!(on.max_position_error_m <= 1.01 * off.max_position_error_m + 1e-9);
    assert_eq!(on.saturated_fraction, 0.0);
}

/// The model's viscous friction (the Panda URDF's `damping = 0.003` N·m·s/rad) is part of the
/// tick's `b + g` ([`sroc::control::TickData::nle`]), so an exact model is exact with friction
/// too: on the Panda wrist crossing (nominal) sr-osc peaks at 7.1 µm with the observer on or
/// off (before the friction was compensated: 29 µm off, 15 µm on, the observer taking the
/// uncompensated friction for a disturbance). Asserted: ≤ 10 µm both ways, within 1 % of each
/// other.
#[test]
fn model_friction_is_compensated() {
    let sc = scenario("panda-wrist-crossing");
    assert_eq!(sc.controller.observer.as_deref(), Some("momentum"));
    let (_, on) = simulate(&mut sc.build(None).unwrap()).unwrap();
    let mut off = sc.clone();
    off.controller.observer = Some("off".into());
    off.controller.friction = None;
    let (_, off) = simulate(&mut off.build(None).unwrap()).unwrap();
    println!(
        "on {} m {} rad; off {} m {} rad",
        on.max_position_error_m, on.max_orientation_error_rad, off.max_position_error_m, off.max_orientation_error_rad
    );
    for s in [&on, &off] {
        assert!(s.max_position_error_m <= 10e-6, "{}", s.max_position_error_m);
    }
    // The shipped scenario learns Coulomb friction; the summary reports what (an exact model:
    // next to nothing), one value per joint.
    let learnt = on.coulomb_estimate_nm.as_ref().expect("friction = \"coulomb\" in the scenario");
    assert!(learnt.len() == 7 && learnt.iter().all(|x| (0.0..0.05).contains(x)), "{learnt:?}");
    assert!(off.coulomb_estimate_nm.is_none());
    assert!((on.max_position_error_m - off.max_position_error_m).abs() <= 0.01 * off.max_position_error_m);
}

/// Bad observer keys are refused with the key named.
#[test]
fn observer_keys_are_validated() {
    for (key, spec) in [
        ("observer", sroc::control::ControllerSpec { name: "sr-osc".into(), observer: Some("kalman".into()), ..Default::default() }),
        (
            "observer_gain",
            sroc::control::ControllerSpec {
                name: "osc".into(),
                observer: Some("momentum".into()),
                observer_gain: Some(-1.0),
                ..Default::default()
            },
        ),
        (
            "observer_period",
            sroc::control::ControllerSpec {
                name: "osc-dls".into(),
                observer: Some("momentum".into()),
                observer_period: Some(0.0),
                ..Default::default()
            },
        ),
    ] {
        assert_eq!(sroc::control::from_spec(&spec).unwrap_err().key(), key);
    }
}

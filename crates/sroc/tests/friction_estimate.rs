//! The momentum observer's Coulomb friction estimate (`sroc::control::FrictionEstimate`) against
//! a plant with Coulomb friction the model does not have: the PUMA 560 under `osc`, its tool
//! moved back and forth along x (0.05 m, 1 Hz) so that every joint that moves reverses, the
//! plant feeling `−τ_c tanh(q̇ / 0.01)` on top of the model's dynamics (integrated here with
//! semi-implicit Euler at 0.2 ms under the 1 ms zero-order hold). Measured properties with
//! stated margins.

use sroc::control::{Controller, CoulombEstimate, FrictionEstimate, JointState, Observer, ObserverOptions, Osc, OscOptions, TaskReference};
use sroc::dynamics::forward_dynamics;
use sroc::model::robots::puma560;
use sroc::JVec;

/// Coulomb friction of the plant (N·m): about 2 % of the PUMA's drive torques.
const TAU_C: [f64; 6] = [1.5, 2.5, 1.2, 0.4, 0.35, 0.25];
const V_C: f64 = 0.01;

struct Run {
    /// RMS over the last 2 s of the estimated minus the true friction torque, every joint (N·m).
    disturbance_error: f64,
    /// RMS position error over the last 2 s (m).
    position_error: f64,
    /// The controller's learnt Coulomb magnitudes at the end.
    estimate: Option<JVec>,
}

fn run(friction: FrictionEstimate, tau_c: [f64; 6]) -> Run {
    let model = puma560();
    let q0 = model.joint_vector("q", &[0.3, -0.6, 0.5, 0.4, 0.9, -0.3]).unwrap();
    let observer = Observer::Momentum(ObserverOptions { friction, ..Default::default() });
    let mut c = Osc::new(OscOptions { observer, ..Default::default() }).unwrap();
    let start = TaskReference::hold(&model, &q0);
    let mut s = JointState { q: q0, qd: JVec::zeros() };
    let (a, w, dt, sub) = (0.05, 2.0 * std::f64::consts::PI, 1e-3, 5);
    let (mut e_d, mut e_p, mut n) = (0.0, 0.0, 0);
    for k in 0..6000 {
        let t = k as f64 * dt;
        let mut r = start;
        r.position.x += a * (w * t).sin();
        r.twist[0] = a * w * (w * t).cos();
        r.accel[0] = -a * w * w * (w * t).sin();
        let out = c.tick(&model, &s, &r);
        if t >= 4.0 {
            for (i, t_c) in tau_c.iter().enumerate() {
                let truth = -t_c * (s.qd[i] / V_C).tanh();
                e_d += (out.diagnostics.disturbance[i] - truth).powi(2);
            }
            e_p += out.diagnostics.position_error.norm_squared();
            n += 1;
        }
        for _ in 0..sub {
            let mut tau = out.command;
            for (i, t_c) in tau_c.iter().enumerate() {
                tau[i] -= t_c * (s.qd[i] / V_C).tanh();
            }
            let qdd = forward_dynamics(&model, &s.q, &s.qd, &tau).unwrap();
            s.qd += qdd * (dt / sub as f64);
            s.q += s.qd * (dt / sub as f64);
        }
    }
    Run { disturbance_error: (e_d / (6 * n) as f64).sqrt(), position_error: (e_p / n as f64).sqrt(), estimate: c.coulomb_estimate() }
}

/// With the estimate, the compensated torque follows the friction through the reversals: the
/// RMS error of the reported disturbance against the plant's friction drops by ≥ 10× (measured
/// 27×: the observer alone lags each `2 τ_c` step by its 5 ms), and the tracking error by ≥ 2×
/// (measured 2.9×).
#[test]
fn the_estimate_follows_coulomb_friction_through_reversals() {
    let alone = run(FrictionEstimate::Off, TAU_C);
    let with = run(FrictionEstimate::Coulomb(CoulombEstimate::default()), TAU_C);
    println!(
        "disturbance error {:.3e} -> {:.3e} N·m; position error {:.3e} -> {:.3e} m",
        alone.disturbance_error, with.disturbance_error, alone.position_error, with.position_error
    );
    assert!(with.disturbance_error * 10.0 <= alone.disturbance_error);
    assert!(with.position_error * 2.0 <= alone.position_error);
    // What it learnt, through `Controller::coulomb_estimate`: every joint's magnitude within
    // 10 % of the plant's (each joint reverses twice a second; measured: within 2 %).
    assert!(alone.estimate.is_none());
    let f = with.estimate.expect("the estimate runs");
    println!("learnt {:?} against {TAU_C:?}", &f.as_slice()[..6]);
    for (i, t_c) in TAU_C.iter().enumerate() {
        assert!((f[i] - t_c).abs() <= 0.1 * t_c, "joint {}: {} against {t_c}", i + 1, f[i]);
    }
}

/// On a plant without friction the estimate stays near zero: the tracking error is the
/// observer's alone to within 5 %, and the reported disturbance stays below 1 % of the friction
/// the first test uses.
#[test]
fn without_friction_the_estimate_stays_quiet() {
    let alone = run(FrictionEstimate::Off, [0.0; 6]);
    let with = run(FrictionEstimate::Coulomb(CoulombEstimate::default()), [0.0; 6]);
    println!(
        "disturbance {:.3e} / {:.3e} N·m; position error {:.3e} / {:.3e} m",
        alone.disturbance_error, with.disturbance_error, alone.position_error, with.position_error
    );
    assert!(with.position_error <= alone.position_error * 1.05 + 1e-12, "{:e} vs {:e}", with.position_error, alone.position_error);
    assert!(with.disturbance_error <= 0.01 * TAU_C.iter().sum::<f64>() / 6.0, "{:e}", with.disturbance_error);
}

/// A non-finite velocity with the estimate on: the tick reports rather than propagates it, the
/// observer (and its friction estimate) restarts, and the next finite tick's command is finite.
#[test]
fn a_non_finite_velocity_restarts_the_estimate() {
    let model = puma560();
    let q = model.joint_vector("q", &[0.3, -0.6, 0.5, 0.4, 0.9, -0.3]).unwrap();
    let observer =
        Observer::Momentum(ObserverOptions { friction: FrictionEstimate::Coulomb(CoulombEstimate::default()), ..Default::default() });
    let mut c = Osc::new(OscOptions { observer, ..Default::default() }).unwrap();
    let r = TaskReference::hold(&model, &q);
    let moving = JointState { q, qd: model.joint_vector("qd", &[0.2, -0.1, 0.1, 0.3, -0.2, 0.1]).unwrap() };
    for _ in 0..3 {
        c.tick(&model, &moving, &r);
    }
    assert!(c.coulomb_estimate().is_some());
    let mut bad = moving;
    bad.qd[2] = f64::NAN;
    let out = c.tick(&model, &bad, &r);
    assert!(out.command.iter().all(|x| x.is_finite()), "{:?}", out.command);
    assert!(out.diagnostics.disturbance.iter().all(|x| x.is_finite()));
    assert!(c.coulomb_estimate().is_none(), "the observer restarts");
    let out = c.tick(&model, &moving, &r);
    assert!(out.command.iter().all(|x| x.is_finite()) && c.coulomb_estimate().is_some());
}

//! The warm start of `σ_min` (`linalg::SigmaMinTracker`, kept by `osc-dls`, `dls-rmrc` and
//! `sr-osc-svd`) changes the cost of a tick, not its command: along paths through the PUMA's
//! wrist and elbow regions, a controller ticked at every state gives the command of a fresh
//! controller (whose first tick is a full SVD) at that state, to rounding; `sr-osc-svd`, which
//! also keeps region memory, is compared outside its regions and in the band near them. Inside
//! a region the full SVD is warm-started from the last tick's (`SigmaMinTracker::full_svd`):
//! along a path through the wrist and elbow loci (and their double singularity) it is the cold
//! SVD's to rounding, tick after tick.

use sroc::control::{Controller, DlsRmrc, JointState, OscDls, OscDlsOptions, RmrcOptions, SrOsc, TaskReference};
use sroc::linalg::{svd, SigmaMinTracker};
use sroc::model::robots;
use sroc::spatial::Vec6;
use sroc::JVec;

fn path(k: usize, through: usize) -> JVec {
    let s = k as f64 * 1e-3;
    let mut q = JVec::zeros();
    let base = [0.3, -0.5, 0.4, 0.7, 0.3, -0.4];
    for i in 0..6 {
        q[i] = base[i] + 0.05 * (i as f64 + 1.0) * (s * (1.0 + 0.3 * i as f64)).sin();
    }
    // Drive one joint through its singular value (q5 = 0: wrist; q3 ≈ 1.52: elbow).
    q[through] = if through == 4 { 0.25 - 0.5 * s } else { 1.4 + 0.25 * s };
    q
}

fn compare(mut warm: impl Controller, fresh: impl Fn() -> Box<dyn Controller>, through: usize) {
    let p = robots::puma560();
    let mut worst = 0.0f64;
    let mut damped = 0;
    for k in 0..1000 {
        let q = path(k, through);
        let st = JointState { q, qd: JVec::from_fn(|i, _| if i < 6 { 0.2 * (i as f64 - 2.5) } else { 0.0 }) };
        let mut r = TaskReference::hold(&p, &q);
        r.position.x += 0.01;
        r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
        let a = warm.tick(&p, &st, &r);
        let b = fresh().tick(&p, &st, &r);
        let scale = b.command.amax().max(1e-12);
        worst = worst.max((a.command - b.command).amax() / scale);
        let (sa, sb) = (a.diagnostics.sigma_min, b.diagnostics.sigma_min);
        assert!((sa - sb).abs() <= 1e-12 * sb.max(1e-3), "{}: σ_min {sa} vs {sb} at tick {k}", warm.name());
        damped += usize::from(sb < 0.05); // inside the default schedule's band, λ > 0
    }
    assert!(damped > 50, "{}: the path spends only {damped} ticks in the damping band", warm.name());
    assert!(worst < 1e-9, "{}: commands differ by {worst:e} (relative)", warm.name());
}

#[test]
fn osc_dls_with_a_warm_start_commands_what_a_fresh_one_does() {
    for through in [4, 2] {
        compare(OscDls::new(OscDlsOptions::default()).unwrap(), || Box::new(OscDls::new(OscDlsOptions::default()).unwrap()), through);
    }
}

#[test]
fn dls_rmrc_with_a_warm_start_commands_what_a_fresh_one_does() {
    for through in [4, 2] {
        compare(DlsRmrc::new(RmrcOptions::default()).unwrap(), || Box::new(DlsRmrc::new(RmrcOptions::default()).unwrap()), through);
    }
}

#[test]
fn reset_forgets_the_warm_start() {
    let p = robots::puma560();
    let q = path(0, 4);
    let st = JointState { q, qd: JVec::zeros() };
    let r = TaskReference::hold(&p, &q);
    let mut c = OscDls::new(OscDlsOptions::default()).unwrap();
    let first = c.tick(&p, &st, &r);
    c.reset();
    assert_eq!(c.tick(&p, &st, &r), first, "after reset the tick is the first tick's again");
    let mut d = DlsRmrc::new(RmrcOptions::default()).unwrap();
    let first = d.tick(&p, &st, &r);
    d.reset();
    assert_eq!(d.tick(&p, &st, &r), first);
}

#[test]
fn sr_osc_svd_with_a_warm_start_commands_what_a_fresh_one_does_outside_and_near_its_regions() {
    let p = robots::puma560();
    let sigma0 = sroc::control::DEFAULT_SIGMA0;
    let mut warm = SrOsc::svd(sigma0);
    let (mut outside, mut band) = (0, 0);
    for k in 0..2000 {
        let mut q = path(k, 4);
        q[4] = 0.6 - 3e-4 * k as f64; // toward wrist lock, stopping short of the SVD region
        let sigma = sroc::singularity::measures(&p, &sroc::kinematics::forward_kinematics(&p, &q)).sigma_min;
        if sigma < 1.05 * sigma0 {
            break;
        }
        if sigma < 2.0 * sigma0 {
            band += 1;
        } else {
            outside += 1;
        }
        let st = JointState { q, qd: JVec::from_fn(|i, _| if i < 6 { 0.1 * (i as f64 - 2.5) } else { 0.0 }) };
        let mut r = TaskReference::hold(&p, &q);
        r.position.x += 0.01;
        r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
        let a = warm.tick(&p, &st, &r);
        let b = SrOsc::svd(sigma0).tick(&p, &st, &r);
        if sigma < 2.0 * sigma0 {
            // Near a region the full SVD is computed, warm-started from the last tick's
            // (`SigmaMinTracker::full_svd`): the same to rounding.
            let scale = b.command.amax().max(1e-12);
            assert!((a.command - b.command).amax() <= 1e-9 * scale, "tick {k} (σ_min {sigma}): {} vs {}", a.command, b.command);
        } else {
            assert_eq!(a.command, b.command, "tick {k} (σ_min {sigma})");
        }
        let (sa, sb) = (a.diagnostics.sigma_min, b.diagnostics.sigma_min);
        assert!((sa - sb).abs() <= 1e-12 * sb, "σ_min {sa} vs {sb} at tick {k}");
    }
    assert!(outside > 100 && band > 20, "the path covers {outside} ticks outside and {band} in the band");
}

#[test]
fn the_warm_started_full_svd_is_the_cold_one_along_a_path_through_the_loci() {
    let p = robots::puma560();
    let mut tracker = SigmaMinTracker::default();
    let mut near_zero = 0;
    // 6000 ticks: q5 through the wrist lock (tick 500), then q3 through the elbow (≈ 4000) while
    // q5 stays small: single and double singularities, and the accumulated rotations of U.
    for k in 0..6000 {
        let mut q = path(k, 4);
        if k >= 1000 {
            q[4] = 1e-3 * ((k as f64) * 1e-3).sin();
            q[2] = 1.4 + 0.25 * (k - 1000) as f64 * 1e-3 * 0.5;
        }
        let kin = sroc::kinematics::forward_kinematics(&p, &q);
        let j = sroc::singularity::task_jacobian(&p, &kin).j;
        let warm = tracker.full_svd(&j, 6, 6);
        let cold = svd(&j, 6, 6);
        let top = cold.sigma[0];
        for c in 0..6 {
            assert!((warm.sigma[c] - cold.sigma[c]).abs() <= 1e-13 * top, "tick {k}: σ{} {} vs {}", c + 1, warm.sigma[c], cold.sigma[c]);
        }
        near_zero += usize::from(cold.sigma[5] < 1e-3 * top);
        // U orthonormal, J = U Σ Vᵀ, and each distinct pair the cold one up to its sign.
        let u = warm.u;
        let (dw, dc) = (
            (u.transpose() * u - nalgebra::Matrix6::identity()).amax(),
            (cold.u.transpose() * cold.u - nalgebra::Matrix6::identity()).amax(),
        );
        assert!(dw < 1e-13, "tick {k}: U drifts from orthonormal: {dw:e} (cold {dc:e})");
        let sig = nalgebra::Matrix6::from_diagonal(&warm.sigma);
        let v6 = warm.v.fixed_view::<6, 6>(0, 0);
        assert!((u * sig * v6.transpose() - j.fixed_view::<6, 6>(0, 0)).amax() < 1e-13 * top, "tick {k}: U Σ Vᵀ ≠ J");
        for c in 0..6 {
            let gap = (0..6).filter(|&o| o != c).map(|o| (cold.sigma[o] - cold.sigma[c]).abs()).fold(f64::INFINITY, f64::min);
            if gap > 1e-3 * top {
                let d = warm.u.column(c).dot(&cold.u.column(c)).abs();
                assert!((1.0 - d) < 1e-10, "tick {k}: u{} differs from the cold SVD's ({d})", c + 1);
            }
        }
    }
    assert!(near_zero > 50, "the path spends only {near_zero} ticks near a locus");
}

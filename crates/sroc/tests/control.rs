//! Controller properties (docs/algorithm.md §2–§4).

use sroc::control::*;
use sroc::dynamics::forward_dynamics;
use sroc::kinematics::*;
use sroc::model::robots;
use sroc::singularity::*;
use sroc::spatial::{rot_x, JVec, Vec6};
use sroc::Model;

mod common;
use common::lcg;

fn state(m: &Model, q: &[f64], qd: &[f64]) -> JointState {
    JointState { q: m.joint_vector("q", q).unwrap(), qd: m.joint_vector("qd", qd).unwrap() }
}

/// A reference near the current pose, moving.
fn reference(m: &Model, st: &JointState) -> TaskReference {
    let mut r = TaskReference::hold(m, &st.q);
    r.position += sroc::spatial::Vec3::new(0.01, -0.02, 0.015);
    r.rotation *= rot_x(0.05);
    r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
    r.accel = Vec6::new(0.1, 0.2, 0.0, 0.5, -0.3, 0.2);
    r
}

fn singular_configs() -> Vec<(&'static str, [f64; 6])> {
    common::puma_exact_singularities()
}

/// `J_C A⁻¹ N_Cᵀ = 0` with the catalog's directions removed, at random and singular states.
#[test]
fn dynamic_consistency_of_the_collapsed_task() {
    let p = robots::puma560();
    let mut seed = 1;
    let mut configs: Vec<[f64; 6]> = singular_configs().into_iter().map(|(_, q)| q).collect();
    for _ in 0..50 {
        let mut q = [0.0; 6];
        q.iter_mut().for_each(|x| *x = 3.0 * lcg(&mut seed));
        configs.push(q);
    }
    let (mut worst, mut worst_scaled) = (0.0f64, 0.0f64);
    for (ci, q) in configs.into_iter().enumerate() {
        let st = state(&p, &q, &[0.0; 6]);
        let td = tick_data(&p, &st, &TaskReference::hold(&p, &st.q), &Gains::default());
        let chol = sroc::linalg::SmallCholesky::factor(td.inertia(), 6).unwrap();
        // Remove every declared direction (the strongest collapse) and each one singly.
        let dirs: Vec<Vec6> = p.singularities().iter().map(|d| td.pack(&direction_base(&p, td.kinematics(), d))).collect();
        // At a singular state: the active set (removing a direction that is not lost would leave
        // a singular task); at random states any subset.
        let active: Vec<Vec6> =
            region_state(&p, td.kinematics()).entries().iter().filter(|e| e.active).map(|e| td.pack(&e.direction_base)).collect();
        let sets = if ci < 6 { vec![active] } else { vec![dirs.clone(), vec![dirs[0]], vec![dirs[1]], vec![dirs[2]]] };
        for removed in sets {
            let (s, r) = retained_basis(td.task().m, &removed);
            assert_eq!(r, 6 - removed.len());
            let os = operational_space(&td, &chol, &s, r, 0.0);
            assert!(os.is_factorised());
            let a_inv = td.inertia().try_inverse().unwrap();
            let res = (os.jc() * a_inv * os.null_projector_t()).norm() / (os.jc() * a_inv).norm();
            // The residual is rounding amplified by the conditioning of Λ_C⁻¹ (random states
            // can be close to another singularity): bound it relative to that condition number.
            let linv = os.jc() * a_inv * os.jc().transpose();
            let eig = linv.fixed_view::<6, 6>(0, 0).into_owned().symmetric_eigenvalues();
            let ev: Vec<f64> = eig.iter().copied().take(6).collect::<Vec<_>>();
            let mut ev = ev;
            ev.sort_by(|a, b| b.total_cmp(a));
            let cond = ev[0] / ev[r - 1];
            assert!(res < 1e-14 * cond.max(1.0), "state {ci}: residual {res:.2e} at condition {cond:.2e}");
            if cond < 1e4 {
                worst = worst.max(res);
            }
            worst_scaled = worst_scaled.max(res / cond);
        }
    }
    println!("largest dynamic-consistency residual |J_C A⁻¹ N_Cᵀ| / |J_C A⁻¹| where cond(Λ_C⁻¹) < 1e4: {worst:.2e}; largest residual / cond: {worst_scaled:.2e}");
    assert!(worst < 1e-11, "residual {worst}");
}

fn task_accel(m: &Model, st: &JointState, tau: &JVec) -> Vec6 {
    let qdd = forward_dynamics(m, &st.q, &st.qd, tau).unwrap();
    let kin = forward_kinematics(m, &st.q);
    let pt = Point::control_point(m);
    jacobian(m, &kin, &pt, Expressed::Base) * qdd + bias_acceleration(m, &kin, &st.qd, &pt)
}

/// Outside every region the commanded task acceleration is achieved exactly (nominal model).
#[test]
fn outside_regions_the_commanded_acceleration_is_achieved() {
    let p = robots::puma560();
    let st = state(&p, &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4], &[0.2, -0.3, 0.4, 0.5, -0.6, 0.7]);
    let r = reference(&p, &st);
    let kin = forward_kinematics(&p, &st.q);
    assert!(!region_state(&p, &kin).any_active());
    let td = tick_data(&p, &st, &r, &Gains::default());
    let cs: Vec<Box<dyn Controller>> = vec![
        Box::new(Osc::default()),
        Box::new(SrOsc::default()),
        Box::new(SrOsc::new(SrOscOptions { transition: Transition::Switch, ..Default::default() })),
    ];
    for mut c in cs {
        let out = c.tick(&p, &st, &r);
        assert_eq!(out.diagnostics.removed, 0, "{}", c.name());
        // Exactly the commanded acceleration, scaled along itself if the torque limits need it.
        let alpha = out.diagnostics.task_scale;
        assert!(alpha > 0.0 && alpha <= 1.0, "{}: task scale {alpha}", c.name());
        let a = task_accel(&p, &st, &out.command);
        let want = td.xdd_star() * alpha;
        assert!((a - want).norm() < 1e-9 * want.norm(), "{}: {a} vs {want}", c.name());
    }
}

/// Inside a region the retained directions get exactly the commanded acceleration, with or
/// without null motion (the null-space torque changes none of them).
#[test]
fn inside_regions_retained_directions_are_exact_and_null_command_is_invisible() {
    let p = robots::puma560();
    for (name, q) in singular_configs() {
        // Slightly off the exact singularity, deep inside the region.
        let mut q = q;
        q[0] += 0.01;
        let st = state(&p, &q, &[0.1, -0.2, 0.1, 0.3, 0.2, -0.1]);
        let r = reference(&p, &st);
        let td = tick_data(&p, &st, &r, &Gains::default());
        let with = SrOsc::new(SrOscOptions { transition: Transition::Switch, ..Default::default() }).tick(&p, &st, &r);
        let without = SrOsc::new(SrOscOptions { transition: Transition::Switch, null_motion: NullMotion::Off, ..Default::default() })
            .tick(&p, &st, &r);
        assert!(with.diagnostics.removed >= 1, "{name}: nothing removed");
        assert!(with.diagnostics.null_command.norm() > 1e-6, "{name}: null torque should act");
        let kin = forward_kinematics(&p, &st.q);
        let removed: Vec<Vec6> = region_state(&p, &kin).entries().iter().filter(|e| e.active).map(|e| td.pack(&e.direction_base)).collect();
        let (s, rr) = retained_basis(td.task().m, &removed);
        let st6 = s.fixed_view::<6, 6>(0, 0).transpose();
        for out in [&with, &without] {
            let a = task_accel(&p, &st, &out.command);
            let got = (st6 * a).rows(0, rr).into_owned();
            let want = (st6 * td.xdd_star() * out.diagnostics.task_scale).rows(0, rr).into_owned();
            assert!((&got - &want).norm() < 1e-8 * (1.0 + want.norm()), "{name}: retained {got} vs {want}");
        }
        let diff = (with.command - without.command).norm();
        assert!(diff > 1e-6, "{name}: null motion changed nothing");
    }
}

/// Finite, bounded torques at exact single and double singularities (all but `osc`), and
/// `osc` reports the ill-conditioning instead of returning NaN.
#[test]
fn finite_bounded_commands_at_exact_singularities() {
    let p = robots::puma560();
    for (name, q) in singular_configs() {
        let st = state(&p, &q, &[0.1, 0.1, -0.1, 0.2, 0.1, 0.1]);
        let r = reference(&p, &st);
        for cname in names() {
            let mut c = by_name(cname).unwrap();
            let out = c.tick(&p, &st, &r);
            assert!(out.command.iter().all(|x| x.is_finite()), "{cname} at {name}: non-finite");
            if cname == "osc" {
                assert_ne!(out.diagnostics.health, Health::Ok, "osc at {name} must report ill-conditioning");
                continue;
            }
            let bound = if out.kind == CommandKind::Torque { 2000.0 } else { 50.0 };
            assert!(out.command.amax() < bound, "{cname} at {name}: |command| = {}", out.command.amax());
        }
    }
}

/// The blend mode is continuous across the region boundary; the switch is not: refining the
/// sweep across the threshold halves the blend's largest torque step (a Lipschitz command),
/// while the switch keeps its jump.
#[test]
fn blend_transition_is_continuous_across_the_boundary() {
    let p = robots::puma560();
    let base = [0.3, -0.9, 0.4, 0.7, 0.0, -0.4];
    let s0 = p.singularities()[2].threshold; // wrist: |sin q5| ≤ s0
    let sweep = |t: Transition, steps: usize| -> f64 {
        let mut worst = 0.0f64;
        let mut prev: Option<JVec> = None;
        for k in 0..=steps {
            let q5 = (0.2 * s0) + (2.0 * s0 - 0.2 * s0) * k as f64 / steps as f64;
            let mut q = base;
            q[4] = q5.asin();
            let st = state(&p, &q, &[0.0, 0.1, 0.0, 0.2, 0.3, 0.0]);
            let mut r = TaskReference::hold(&p, &state(&p, &base, &[0.0; 6]).q);
            r.twist = Vec6::new(0.0, 0.0, 0.0, 0.3, 0.0, 0.0);
            let out = SrOsc::new(SrOscOptions { transition: t, ..Default::default() }).tick(&p, &st, &r);
            if let Some(pv) = prev {
                worst = worst.max((out.command - pv).amax());
            }
            prev = Some(out.command);
        }
        worst
    };
    let (blend, blend_fine) = (sweep(Transition::Blend { inner: 0.5 }, 400), sweep(Transition::Blend { inner: 0.5 }, 800));
    let (switch, switch_fine) = (sweep(Transition::Switch, 400), sweep(Transition::Switch, 800));
    println!("largest torque step, 400 / 800 steps over the sweep: blend {blend:.3} / {blend_fine:.3} N m, switch {switch:.3} / {switch_fine:.3} N m");
    assert!(blend_fine < 0.6 * blend, "blend steps must shrink with the sweep step: {blend} → {blend_fine}");
    assert!(switch_fine > 0.9 * switch, "the hard switch should keep its jump: {switch} → {switch_fine}");
    assert!(switch > 10.0 * blend, "the hard switch should jump: {switch} vs blend {blend}");
}

/// The type II null motion starts from the exactly aligned configuration (the pitfall of
/// docs/algorithm.md §3): wrist lock at q = 0 with rotation commanded about x4.
#[test]
fn type_ii_null_motion_starts_from_exact_alignment() {
    let p = robots::puma560();
    let st = state(&p, &[0.0; 6], &[0.0; 6]);
    let mut r = TaskReference::hold(&p, &st.q);
    r.twist = Vec6::new(0.0, 0.0, 0.0, 0.3, 0.0, 0.0); // about base x = x4
    let out = SrOsc::default().tick(&p, &st, &r);
    assert!(out.diagnostics.active[2]);
    let qdd = forward_dynamics(&p, &st.q, &st.qd, &out.command).unwrap();
    assert!(qdd[3].abs() > 1.0, "q4 must start turning, q̈4 = {}", qdd[3]);
}

/// Every controller's command stays within the model's limits and finite, at the triple
/// singularity head + elbow + wrist (where the catalog's three directions leave `Λ_C⁻¹`
/// near-singular) and at random states with large velocities; the singularity-robust ones keep
/// `Λ_C` well conditioned there.
#[test]
fn commands_are_bounded_at_simultaneous_singularities() {
    let p = robots::puma560();
    let triple = [-2.1545586037118465, std::f64::consts::FRAC_PI_2, 0.4331f64.atan2(-0.0203), 0.1656172125623464, 0.0, 2.528849398916082];
    let st = state(&p, &triple, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let kin = sroc::kinematics::forward_kinematics(&p, &st.q);
    let active = region_state(&p, &kin).entries().iter().filter(|e| e.active).count();
    assert_eq!(active, 3, "the test state must be a triple singularity");
    let limit: Vec<f64> = p.joints().iter().map(|j| j.limits.torque).collect();
    let mut seed = 11u64;
    let mut states = vec![st];
    for _ in 0..300 {
        let q: Vec<f64> = (0..6).map(|_| 3.0 * lcg(&mut seed)).collect();
        let qd: Vec<f64> = (0..6).map(|_| 5.0 * lcg(&mut seed)).collect();
        states.push(state(&p, &q, &qd));
    }
    for name in names() {
        let mut c = by_name(name).unwrap();
        for (k, st) in states.iter().enumerate() {
            let out = c.tick(&p, st, &TaskReference::hold(&p, &st.q));
            assert!(out.command.iter().all(|x| x.is_finite()), "{name} state {k}");
            if out.kind == CommandKind::Torque {
                for (i, l) in limit.iter().enumerate() {
                    assert!(out.command[i].abs() <= l * (1.0 + 1e-12), "{name} state {k}: τ{} = {} beyond {l}", i + 1, out.command[i]);
                }
            }
            if name.starts_with("sr-osc") {
                assert!(out.diagnostics.condition <= CONDITION_LIMIT * 1.01, "{name} state {k}: condition {}", out.diagnostics.condition);
            }
        }
    }
}

/// The velocity-level ticks' `TickData<KinematicOnly>` holds bit for bit the kinematic part of
/// the torque ticks' `TickData` (same forward kinematics without the CRBA, the RNEA and `J̇ q̇`),
/// so that skipping the dynamics changes no velocity command.
#[test]
fn kinematic_only_tick_data_is_the_kinematic_part_of_the_full_one() {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut seed = 5u64;
    for name in robots::NAMES {
        let m = robots::by_name(name).unwrap();
        let n = m.dof();
        for _ in 0..100 {
            let q: Vec<f64> = (0..n).map(|_| 3.0 * lcg(&mut seed)).collect();
            let qd: Vec<f64> = (0..n).map(|_| 5.0 * lcg(&mut seed)).collect();
            let st = state(&m, &q, &qd);
            let r = reference(&m, &st);
            let full = tick_data(&m, &st, &r, &Gains::default());
            let mut kin = TickData::<KinematicOnly>::default();
            kin.fill(&m, &st, &r, &Gains::default());
            for i in 0..n {
                let ((r1, p1), (r2, p2)) = (full.kinematics().joint_frame(i), kin.kinematics().joint_frame(i));
                assert_eq!(bits(r1.as_slice()), bits(r2.as_slice()), "{name} joint {i}");
                assert_eq!(bits(p1.as_slice()), bits(p2.as_slice()), "{name} joint {i}");
            }
            assert_eq!(full.task(), kin.task(), "{name}");
            for (a, b) in [
                (full.error(), kin.error()),
                (full.velocity_command(), kin.velocity_command()),
                (full.task_velocity(), kin.task_velocity()),
            ] {
                assert_eq!(bits(a.as_slice()), bits(b.as_slice()), "{name}");
            }
            assert_eq!(full.reference(), kin.reference(), "{name}");
        }
    }
}

/// `Diagnostics::beyond_fold` (docs/algorithm.md §4.2): the planar arm stretched (`q2 = 0.01`)
/// under `sr-osc-svd`, at rest. A reference 5 cm further out along the arm is beyond the fold:
/// reported, and the null command holds the posture (at rest, where it is latched: no null
/// torque beyond the damping of a zero velocity); 5 cm further in, or the pose held, is not,
/// and the `σ_min` potential pushes the elbow out of the region.
#[test]
fn a_reference_beyond_the_fold_is_reported_and_the_arm_is_held_there() {
    let m = robots::planar2();
    let tick = |radial: f64| {
        let st = state(&m, &[0.2, 0.01], &[0.0, 0.0]);
        let mut r = TaskReference::hold(&m, &st.q);
        let p = r.position;
        r.position = p + sroc::spatial::Vec3::new(p.x, p.y, 0.0).normalize() * radial;
        let mut c = SrOsc::svd(0.02);
        c.tick(&m, &st, &r).diagnostics
    };
    let beyond = tick(0.05);
    assert!(beyond.beyond_fold && beyond.removed == 1, "{beyond:?}");
    assert!(beyond.null_command.norm() < 1e-9, "{:?}", beyond.null_command);
    for radial in [-0.05, 0.0] {
        let d = tick(radial);
        assert!(!d.beyond_fold && d.removed == 1, "{radial}: {d:?}");
        assert!(d.null_command.norm() > 1e-3, "{radial}: the escape acts: {:?}", d.null_command);
    }
}

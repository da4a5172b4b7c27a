//! The real arms of `robots/` (UR5, Panda, Jaco2): kinematics and dynamics against fixtures
//! from Pinocchio's own URDF import (cross-checked by the generator against roboticstoolbox on
//! an independently lumped serial cut; see `tools/fixtures/generate.py`), the claims the robot
//! files make about their named poses, limits, and chain selection on the stock URDFs.
//!
//! Tolerance against the fixtures: `|a − b| ≤ 1e-9 · max(1, max|b|)` per quantity and state.

mod common;

use common::robots_dir;
use serde::Deserialize;
use sroc::dynamics::{coriolis_torque, crba, gravity_torque, rnea};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{FrameId, Model};
use sroc::singularity::measures;
use sroc::spatial::{JVec, Mat3, Vec3};
use sroc_io::{load_robot, load_robot_with, load_urdf, resolve_robot, resolve_robot_with, ChainSelection, UrdfOptions};

const TOL: f64 = 1e-9;

#[derive(Deserialize)]
struct Fixture {
    robot: String,
    robot_file: String,
    tip_link: String,
    control_point: String,
    locked_joints: Vec<String>,
    gravity: [f64; 3],
    dof: usize,
    states: Vec<State>,
}

#[derive(Deserialize)]
struct State {
    pose: Option<String>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    control_point: Vec<Vec<f64>>,
    jacobian: Vec<Vec<f64>>,
    mass_matrix: Vec<Vec<f64>>,
    gravity_torque: Vec<f64>,
    coriolis_torque: Vec<f64>,
    rnea: Vec<f64>,
}

fn fixture(name: &str) -> Fixture {
    let path = format!("{}/tests/fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// Largest error relative to the reference's scale, per quantity.
#[derive(Default)]
struct Worst(Vec<(&'static str, f64)>);

impl Worst {
    fn check(&mut self, ctx: &str, what: &'static str, ours: &[f64], reference: &[f64]) {
        assert_eq!(ours.len(), reference.len(), "{ctx}: {what} length");
        let scale = reference.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let err = ours.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale;
        assert!(err <= TOL, "{ctx}: {what} differs by {err:.3e}\n ours {ours:?}\n ref  {reference:?}");
        match self.0.iter_mut().find(|(n, _)| *n == what) {
            Some((_, w)) => *w = w.max(err),
            None => self.0.push((what, err)),
        }
    }
}

fn flat(m: &[Vec<f64>]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

fn q_of(m: &Model, v: &[f64]) -> JVec {
    m.joint_vector("q", v).unwrap()
}

/// Compares a shipped robot (by name, and by path: the same model) with its fixture.
fn compare(name: &str) {
    let fx = fixture(name);
    let by_name = resolve_robot(name).unwrap();
    let by_path = load_robot(&robots_dir(&format!("{name}.toml"))).unwrap();
    assert_eq!(by_name, by_path, "{name}: the built-in copy of the robot file differs from robots/{name}.toml");
    let m = by_path;
    assert_eq!((fx.robot.as_str(), fx.robot_file.as_str()), (name, format!("robots/{name}.toml").as_str()));
    assert_eq!((m.dof(), m.control_point().name.as_str()), (fx.dof, fx.control_point.as_str()));
    assert_eq!(m.gravity().as_slice(), &fx.gravity);
    assert!(fx.states.iter().filter(|s| s.pose.is_none()).count() >= 25, "at least 25 random states");
    let n = m.dof();
    let pt = Point::control_point(&m);
    let mut w = Worst::default();
    for (k, s) in fx.states.iter().enumerate() {
        let ctx = format!("{name} state {k} ({})", s.pose.as_deref().unwrap_or("random"));
        if let Some(p) = &s.pose {
            assert_eq!(m.pose(p).unwrap().as_slice()[..n], s.q[..], "{ctx}");
        }
        let (q, qd, qdd) = (q_of(&m, &s.q), q_of(&m, &s.qd), q_of(&m, &s.qdd));
        let kin = forward_kinematics(&m, &q);
        let (r, p) = kin.point_frame(&m, &pt);
        let mut pose = Vec::new();
        for i in 0..3 {
            pose.extend([r[(i, 0)], r[(i, 1)], r[(i, 2)], p[i]]);
        }
        pose.extend([0.0, 0.0, 0.0, 1.0]);
        w.check(&ctx, "control point pose", &pose, &flat(&s.control_point));
        let j = jacobian(&m, &kin, &pt, Expressed::Base);
        let j: Vec<f64> = (0..6).flat_map(|r| (0..n).map(move |c| j[(r, c)])).collect();
        w.check(&ctx, "jacobian", &j, &flat(&s.jacobian));
        let a = crba(&m, &q);
        w.check(&ctx, "mass matrix", &(0..n).flat_map(|r| (0..n).map(move |c| a[(r, c)])).collect::<Vec<_>>(), &flat(&s.mass_matrix));
        let head = |x: JVec| x.as_slice()[..n].to_vec();
        w.check(&ctx, "gravity torque", &head(gravity_torque(&m, &q)), &s.gravity_torque);
        w.check(&ctx, "coriolis torque", &head(coriolis_torque(&m, &q, &qd)), &s.coriolis_torque);
        w.check(&ctx, "rnea", &head(rnea(&m, &q, &qd, &qdd)), &s.rnea);
    }
    println!(
        "{name} vs Pinocchio ({} states, tip {}, locked {:?}): {}",
        fx.states.len(),
        fx.tip_link,
        fx.locked_joints,
        w.0.iter().map(|(n, e)| format!("{n} {e:.1e}")).collect::<Vec<_>>().join(", ")
    );
}

#[test]
fn ur5_matches_pinocchio() {
    compare("ur5");
}

#[test]
fn panda_matches_pinocchio() {
    compare("panda");
}

#[test]
fn jaco2_matches_pinocchio() {
    compare("jaco2");
}

// ---------------------------------------------------------------------------------------------
// The robot files' claims about their poses.

/// The task Jacobian's singular values at pose `p`, descending.
fn sigma(m: &Model, p: &str) -> Vec<f64> {
    let q = m.pose(p).unwrap();
    let s = measures(m, &forward_kinematics(m, &q));
    s.svd.sigma.as_slice()[..s.task.m.min(m.dof())].to_vec()
}

fn within_limits(m: &Model, p: &str) {
    let q = m.pose(p).unwrap();
    for (i, j) in m.joints().iter().enumerate() {
        assert!(j.limits.lower <= q[i] && q[i] <= j.limits.upper, "{} pose {p}: joint {} = {} outside its limits", m.name(), i + 1, q[i]);
    }
}

/// Every pose lies within the joint limits; `home` is well conditioned; every `*_singular` /
/// `elbow_stretched` pose loses exactly one task direction (σ_min < 1e-9, the next σ > 1e-2);
/// the `*_near` / `*_bent` start poses are near but not at a singularity.
#[test]
fn named_poses_have_the_claimed_properties() {
    for name in ["ur5", "panda", "jaco2"] {
        let m = resolve_robot(name).unwrap();
        assert_eq!(m.task_axes().count(), 6, "{name}");
        assert!(m.poses().len() >= 3, "{name}");
        for p in m.poses() {
            within_limits(&m, &p.name);
            let s = sigma(&m, &p.name);
            let (min, next) = (s[s.len() - 1], s[s.len() - 2]);
            match p.name.as_str() {
                "home" => assert!(min > 0.1, "{name} home: σ_min {min:.3e}"),
                n if n.ends_with("_singular") || n == "elbow_stretched" => {
                    assert!(min < 1e-9, "{name} {n}: σ_min {min:.3e}, expected a singularity");
                    assert!(next > 1e-2, "{name} {n}: second-smallest σ {next:.3e}, expected a simple singularity");
                }
                n if n.ends_with("_near") || n.ends_with("_bent") => {
                    assert!((1e-3..0.2).contains(&min), "{name} {n}: σ_min {min:.3e}, expected near a singularity")
                }
                n => panic!("{name}: pose '{n}' has no claim to check"),
            }
        }
    }
}

/// The UR5 file's closed form: det J = −a2 a3 · sin q3 · sin q5 · (a2 c2 + a3 c23 − d5 s234).
#[test]
fn ur5_determinant_factors_as_documented() {
    let m = resolve_robot("ur5").unwrap();
    let (a2, a3, d5) = (0.425, 0.39225, 0.09465);
    let mut rng = common::Rng::new(3);
    for _ in 0..20 {
        let q = rng.jvec(6, 3.0);
        let s = measures(&m, &forward_kinematics(&m, &q)).s;
        let f = q[2].sin() * q[4].sin() * (a2 * q[1].cos() + a3 * (q[1] + q[2]).cos() - d5 * (q[1] + q[2] + q[3]).sin());
        let f = -a2 * a3 * f;
        assert!((s - f).abs() < 1e-12, "det J = {s}, the closed form gives {f} at {q}");
    }
}

/// The Panda file's geometric claims: at `wrist_singular` axis 6 ⟂ axis 4 and axes 5 and 7
/// meet; at `elbow_stretched` q4 = −(atan(a/d3) + atan(a/d5)).
#[test]
fn panda_singular_poses_are_as_described() {
    let m = resolve_robot("panda").unwrap();
    let kin = forward_kinematics(&m, &m.pose("wrist_singular").unwrap());
    // Every Panda joint turns about the z axis of its child link, i.e. of model link frame k.
    let axis = |k| {
        let (r, p): (Mat3, Vec3) = kin.frame(&m, FrameId::Link(k));
        (p, r.column(2).into_owned())
    };
    let ((_, z4), (p5, z5), (_, z6), (p7, z7)) = (axis(4), axis(5), axis(6), axis(7));
    assert!(z6.dot(&z4).abs() < 1e-15);
    let n = z5.cross(&z7);
    assert!(n.norm() > 0.1, "axes 5 and 7 are not parallel");
    assert!(((p7 - p5).dot(&n) / n.norm()).abs() < 1e-12, "axes 5 and 7 do not meet");
    let q4 = m.pose("elbow_stretched").unwrap()[3];
    assert!((q4 + (0.0825f64 / 0.316).atan() + (0.0825f64 / 0.384).atan()).abs() < 1e-15, "{q4}");
}

// ---------------------------------------------------------------------------------------------
// Limits.

#[test]
fn urdf_limits_are_the_models_joint_limits() {
    let ur5 = resolve_robot("ur5").unwrap();
    // The URDF writes π to 12 digits.
    let urdf_pi: f64 = "3.14159265359".parse().unwrap();
    let j = &ur5.joints()[2];
    assert_eq!(
        (j.name.as_str(), j.limits.lower, j.limits.upper, j.limits.velocity, j.limits.torque),
        ("elbow_joint", -urdf_pi, urdf_pi, 3.15, 150.0)
    );
    assert_eq!((ur5.joints()[5].limits.velocity, ur5.joints()[5].limits.torque), (3.2, 28.0));
    let panda = resolve_robot("panda").unwrap();
    let l = panda.joints()[3].limits;
    assert_eq!((l.lower, l.upper, l.velocity, l.torque), (-3.0718, -0.0698, 2.175, 87.0));
    assert_eq!(panda.joints()[6].limits.velocity, 2.61);
    // Jaco2: joints 1, 4, 6 are continuous, so they have no position limits although the URDF
    // writes lower/upper = ∓2π for them; their velocity and effort limits hold.
    let jaco = resolve_robot("jaco2").unwrap();
    for (i, j) in jaco.joints().iter().enumerate() {
        let continuous = [0, 3, 5].contains(&i);
        assert_eq!(j.limits.lower.is_infinite() && j.limits.upper.is_infinite(), continuous, "joint {}", i + 1);
        assert!(j.limits.velocity.is_finite() && j.limits.torque.is_finite(), "joint {}", i + 1);
    }
    assert_eq!((jaco.joints()[1].limits.lower, jaco.joints()[1].limits.upper), (0.820304748437, 5.46288055874));
}

// ---------------------------------------------------------------------------------------------
// Chain selection on the stock URDFs.

fn urdf(name: &str) -> String {
    robots_dir(name).display().to_string()
}

#[test]
fn stock_panda_needs_a_tip_and_loads_with_one() {
    let e = resolve_robot(&urdf("panda.urdf")).unwrap_err().to_string();
    assert!(
        e.contains("link 'panda_hand': has 2 child joints leading to movable joints ('panda_finger_joint1', 'panda_finger_joint2')")
            && e.contains("--tip LINK")
            && e.ends_with("candidate tips: panda_hand, panda_hand_tcp, panda_leftfinger, panda_rightfinger"),
        "{e}"
    );
    let hand = resolve_robot_with(&urdf("panda.urdf"), &ChainSelection::tip("panda_hand")).unwrap();
    let flange = resolve_robot_with(&urdf("panda.urdf"), &ChainSelection::tip("panda_link8")).unwrap();
    assert_eq!((hand.dof(), hand.control_point().name.as_str()), (7, "panda_hand"));
    assert_eq!((flange.dof(), flange.control_point().name.as_str()), (7, "panda_link8"));
    // Past either tip the same bodies are locked on link 7, so the dynamics are identical, and
    // the robot file (tip panda_hand) has them too; only the flanges differ (by the hand mount).
    let file = resolve_robot("panda").unwrap();
    let mut rng = common::Rng::new(11);
    for _ in 0..10 {
        let (q, qd) = (rng.jvec(7, 1.5), rng.jvec(7, 1.0));
        for other in [&flange, &file] {
            assert!(common::mat_diff(&crba(&hand, &q), &crba(other, &q), 7) < 1e-14);
            assert!(common::vec_diff(&rnea(&hand, &q, &qd, &qd), &rnea(other, &q, &qd, &qd), 7) < 1e-12);
        }
        let kin = forward_kinematics(&hand, &q);
        let d = kin.pose(&hand, &Point::origin(FrameId::Flange)).translation.vector
            - forward_kinematics(&flange, &q).pose(&flange, &Point::origin(FrameId::Flange)).translation.vector;
        assert!((d.norm() - 0.0).abs() < 1e-12, "panda_hand and panda_link8 share their origin (the hand is only turned)");
    }
    // A finger as tip would put finger joint 1 on the chain, and the other finger mimics it, so
    // that finger cannot be locked: refused, naming the mimic joint.
    let e = resolve_robot_with(&urdf("panda.urdf"), &ChainSelection::tip("panda_leftfinger")).unwrap_err().to_string();
    assert!(e.contains("joint 'panda_finger_joint2': mimics joint 'panda_finger_joint1' of the chain"), "{e}");
    // The mimic finger itself cannot be on the chain.
    let e = resolve_robot_with(&urdf("panda.urdf"), &ChainSelection::tip("panda_rightfinger")).unwrap_err().to_string();
    assert!(e.contains("joint 'panda_finger_joint2': is a mimic joint (of 'panda_finger_joint1') on the chain"), "{e}");
}

#[test]
fn stock_ur5_and_jaco_urdfs_load_from_their_urdf_alone_with_a_tip() {
    // Without a tip the chain ends at the last moving link (two fixed frames hang off it).
    let plain = resolve_robot(&urdf("ur5_robot.urdf")).unwrap();
    assert_eq!(plain.control_point().name, "wrist_3_link");
    // With --tip tool0 the control point is the tool flange, as in robots/ur5.toml.
    let tool0 = resolve_robot_with(&urdf("ur5_robot.urdf"), &ChainSelection::tip("tool0")).unwrap();
    let file = resolve_robot("ur5").unwrap();
    assert_eq!(tool0.control_point().name, "tool0");
    let mut rng = common::Rng::new(5);
    for _ in 0..10 {
        let q = rng.jvec(6, 3.0);
        assert!(common::pose_diff(&tool0, &Point::control_point(&tool0), &file, &Point::control_point(&file), &q) < 1e-15);
    }
    let jaco = resolve_robot_with(&urdf("kinova.urdf"), &ChainSelection::tip("j2s6s200_end_effector")).unwrap();
    assert_eq!((jaco.dof(), jaco.control_point().name.as_str()), (6, "j2s6s200_end_effector"));
}

#[test]
fn base_link_cuts_the_chain_from_above() {
    let full = resolve_robot_with(&urdf("panda.urdf"), &ChainSelection::tip("panda_link8")).unwrap();
    let sel = ChainSelection { base: Some("panda_link2".into()), tip: Some("panda_link8".into()) };
    let sub = resolve_robot_with(&urdf("panda.urdf"), &sel).unwrap();
    assert_eq!(sub.dof(), 5);
    assert_eq!(sub.joints()[0].name, "panda_joint3");
    // The flange relative to link 2 of the full arm is the flange of the sub-chain.
    let mut rng = common::Rng::new(9);
    for _ in 0..10 {
        let q = rng.jvec(7, 1.5);
        let mut qs = JVec::zeros();
        for i in 0..5 {
            qs[i] = q[i + 2];
        }
        let kin = forward_kinematics(&full, &q);
        let l2 = kin.pose(&full, &Point::origin(FrameId::Link(2)));
        let rel = l2.inverse() * kin.pose(&full, &Point::origin(FrameId::Flange));
        let ours = forward_kinematics(&sub, &qs).pose(&sub, &Point::origin(FrameId::Flange));
        assert!((rel.translation.vector - ours.translation.vector).norm() < 1e-14);
        assert!((rel.rotation.to_rotation_matrix().matrix() - ours.rotation.to_rotation_matrix().matrix()).norm() < 1e-14);
    }
    // Gravity is given in the base link's frame: the default [0, 0, -9.81] there.
    assert_eq!(sub.gravity(), Vec3::new(0.0, 0.0, -9.81));
}

#[test]
fn chain_selection_errors_name_the_key() {
    let panda = urdf("panda.urdf");
    let e = resolve_robot_with(&panda, &ChainSelection::tip("panda_hnd")).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{panda}: tip link: expected the name of a link of {panda}, got 'panda_hnd' (links: panda_hand,")),
        "{e}"
    );
    let sel = ChainSelection { base: Some("panda_link5".into()), tip: Some("panda_link3".into()) };
    let e = resolve_robot_with(&panda, &sel).unwrap_err().to_string();
    assert!(e.contains("tip link: expected a link below the base link 'panda_link5'") && e.ends_with("got 'panda_link3'"), "{e}");
    let sel = ChainSelection { base: Some("panda_link5".into()), tip: Some("panda_link5".into()) };
    let e = resolve_robot_with(&panda, &sel).unwrap_err().to_string();
    assert!(e.contains("got 'panda_link5' itself"), "{e}");
    let e = resolve_robot_with(&panda, &ChainSelection::tip("panda_link0")).unwrap_err().to_string();
    assert!(e.contains("got 'panda_link0' itself"), "{e}");
    // Only fixed joints between base and tip.
    let sel = ChainSelection { base: Some("panda_link7".into()), tip: Some("panda_hand".into()) };
    let e = resolve_robot_with(&panda, &sel).unwrap_err().to_string();
    assert!(e.contains("has no movable joint between link 'panda_link7' and link 'panda_hand'"), "{e}");
    // A chain selection for a robot without a URDF is refused.
    let e = resolve_robot_with("puma560", &ChainSelection::tip("x")).unwrap_err().to_string();
    assert_eq!(e, "puma560: tip link: expected a URDF or a robot file wrapping one: a built-in robot's chain is fixed");
    let e = load_robot_with(&robots_dir("puma560.toml"), &ChainSelection { base: Some("x".into()), tip: None }).unwrap_err().to_string();
    assert!(e.contains("puma560.toml: base link: expected a URDF or a robot file wrapping one"), "{e}");
    // A robot file's own keys name the key; a caller's override names the URDF's.
    let e = load_robot_with(&robots_dir("panda.toml"), &ChainSelection::tip("nope")).unwrap_err().to_string();
    assert!(e.contains("panda.urdf (urdf of ") && e.contains("tip link: expected the name of a link"), "{e}");
    // Overriding the tip shortens the chain: the file's poses then have the wrong length.
    let e = load_robot_with(&robots_dir("panda.toml"), &ChainSelection::tip("panda_link6")).unwrap_err().to_string();
    assert!(e.contains("panda.toml: poses[0].q: expected 6 entries (one per joint), got 7"), "{e}");
    // ... but a tip past which only fixed links remain keeps the file valid.
    let m = load_robot_with(&robots_dir("panda.toml"), &ChainSelection::tip("panda_link8")).unwrap();
    assert_eq!((m.dof(), m.control_point().name.as_str()), (7, "panda_hand_tcp"));
    // UrdfOptions carries the selection for load_urdf.
    let opts =
        UrdfOptions { chain: ChainSelection::tip("panda_hand"), control_link: Some("panda_hand_tcp".into()), ..UrdfOptions::default() };
    let m = load_urdf(&robots_dir("panda.urdf"), &opts).unwrap();
    assert_eq!(m.control_point().name, "panda_hand_tcp");
    assert_eq!(m.control_point().frame, FrameId::Link(7));
}

#[test]
fn robot_files_select_chains_with_base_link_and_tip_link() {
    let dir = std::env::temp_dir().join(format!("sroc-arms-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(robots_dir("panda.urdf"), dir.join("panda.urdf")).unwrap();
    let write = |text: &str| {
        std::fs::write(dir.join("arm.toml"), text).unwrap();
        load_robot(&dir.join("arm.toml"))
    };
    let m = write("urdf = \"panda.urdf\"\nbase_link = \"panda_link2\"\ntip_link = \"panda_link8\"\n[control_point]\nxyz = [0, 0, 0.1]\n")
        .unwrap();
    assert_eq!(m.dof(), 5);
    // The default control point is the tip link, named after it, with the offset applied.
    assert_eq!((m.control_point().name.as_str(), m.control_point().frame), ("panda_link8", FrameId::Flange));
    assert_eq!(m.control_point().offset.translation.vector, Vec3::new(0.0, 0.0, 0.1));
    let e = write("urdf = \"panda.urdf\"\ntip_link = \"panda_hand_tpc\"\n").unwrap_err().to_string();
    assert!(e.contains("arm.toml: tip_link: expected the name of a link of") && e.contains("got 'panda_hand_tpc'"), "{e}");
    let e = write("urdf = \"panda.urdf\"\nbase_link = \"\"\n").unwrap_err().to_string();
    assert!(e.contains("arm.toml: base_link: expected the name of a URDF link, got \"\""), "{e}");
    let e = write("name = \"x\"\nconvention = \"standard\"\ntip_link = \"a\"\n").unwrap_err().to_string();
    assert!(e.contains("arm.toml: tip_link: expected `tip_link` only with `urdf"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The scenarios for the real arms (`scenarios/ur5-*.toml`, `panda-*.toml`) name a shipped robot
/// file and start from one of its named poses, within the limits. (They are run by `sroc
/// simulate`; here only the robot half is checked, as this crate does not simulate.)
#[test]
fn arm_scenarios_start_from_named_poses() {
    let dir = robots_dir("../scenarios");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let file = path.file_name().unwrap().to_str().unwrap().to_string();
        if !(file.starts_with("ur5-") || file.starts_with("panda-")) {
            continue;
        }
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let robot = t["robot"].as_str().unwrap();
        let m = load_robot(&dir.join(robot)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(robot == "../robots/ur5.toml" || robot == "../robots/panda.toml", "{file}: {robot}");
        let pose = t["initial"]["pose"].as_str().unwrap_or_else(|| panic!("{file}: expected initial.pose"));
        within_limits(&m, pose);
        assert!(t["description"].as_str().unwrap().len() > 100, "{file}: a description saying what it tests");
        seen += 1;
    }
    assert_eq!(seen, 5, "ur5-wrist-crossing, ur5-elbow-reach, ur5-shoulder-crossing, panda-wrist-crossing, panda-hold");
}

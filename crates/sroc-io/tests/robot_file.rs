//! TOML robot files: the shipped examples and error reporting.

mod common;

use common::{all_points, mat_diff, pose_diff, robots_dir, vec_diff, Rng};
use sroc::dynamics::{crba, rnea};
use sroc::kinematics::{forward_kinematics, Point};
use sroc::model::{robots, FrameId, JointKind, TaskAxes};
use sroc_io::{load_robot, parse_robot_toml, resolve_robot, IoError};

#[test]
fn puma560_file_matches_builtin() {
    let file = load_robot(&robots_dir("puma560.toml")).unwrap();
    let builtin = robots::puma560();
    assert_eq!(file.name(), builtin.name());
    assert_eq!(file.dof(), 6);
    assert_eq!(file.convention(), builtin.convention());
    assert_eq!(file.gravity(), builtin.gravity());
    assert_eq!(file.control_point(), builtin.control_point());
    assert_eq!(file.task_axes(), builtin.task_axes());
    assert_eq!(file.poses(), builtin.poses());
    for (a, b) in file.joints().iter().zip(builtin.joints()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.kind, b.kind);
        assert_eq!(a.inertial, b.inertial);
        assert_eq!(a.drive, b.drive);
        assert_eq!(a.armature, b.armature);
        assert_eq!(a.viscous, b.viscous);
        assert_eq!(a.limits, b.limits);
    }
    let mut rng = Rng::new(1);
    let mut configs: Vec<_> = builtin.poses().iter().map(|p| builtin.pose(&p.name).unwrap()).collect();
    configs.extend((0..5).map(|_| rng.jvec(6, 3.0)));
    for q in &configs {
        let (qd, qdd) = (rng.jvec(6, 2.0), rng.jvec(6, 5.0));
        for pt in all_points(&builtin) {
            assert!(pose_diff(&file, &pt, &builtin, &pt, q) < 1e-12, "{pt:?} at {q}");
        }
        assert!(mat_diff(&crba(&file, q), &crba(&builtin, q), 6) < 1e-12);
        assert!(vec_diff(&rnea(&file, q, &qd, &qdd), &rnea(&builtin, q, &qd, &qdd), 6) < 1e-12);
    }
}

#[test]
fn planar3_file_loads() {
    let m = load_robot(&robots_dir("planar3.toml")).unwrap();
    assert_eq!(m.name(), "planar3");
    assert_eq!(m.dof(), 3);
    assert_eq!(m.task_axes(), TaskAxes([true, true, false, false, false, true]));
    assert_eq!(m.control_point().name, "tip");
    assert_eq!(m.control_point().frame, FrameId::Flange);
    assert_eq!(m.gravity(), sroc::spatial::Vec3::new(0.0, -9.81, 0.0));
    assert!(m.joints().iter().all(|j| j.kind == JointKind::Revolute));
    let q = m.pose("zero").unwrap();
    let tip = forward_kinematics(&m, &q).pose(&m, &Point::control_point(&m));
    assert!((tip.translation.vector - sroc::spatial::Vec3::new(0.9, 0.0, 0.0)).norm() < 1e-15);
    // Gravity torque at the stretched pose: Σ m g × lever arm about each joint.
    let z = sroc::JVec::zeros();
    let g = rnea(&m, &q, &z, &z);
    let expect1 = 9.81 * (2.0 * 0.2 + 1.5 * (0.4 + 0.15) + 0.5 * (0.7 + 0.1));
    assert!((g[0] - expect1).abs() < 1e-12, "{}", g[0]);
    assert_eq!(m.joints()[2].limits.torque, 20.0);
}

/// A valid one-joint file to which `extra` is appended (inside the joint table unless it
/// starts a new table).
fn one_joint(joint_extra: &str, top_extra: &str) -> String {
    format!(
        r#"name = "t"
convention = "standard"
{top_extra}
[[joints]]
type = "revolute"
a = 1.0
alpha = 0.0
d = 0.0
com = [0, 0, 0]
inertia = [0.1, 0.1, 0.1, 0, 0, 0]
{joint_extra}
"#
    )
}

fn err(text: &str) -> String {
    let e = parse_robot_toml(text, "robots/arm.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("robots/arm.toml: "), "{msg}");
    msg
}

#[test]
fn negative_mass_is_named_with_file_and_key() {
    let two = one_joint("mass = 1.0", "")
        + "[[joints]]\ntype = \"revolute\"\na = 1\nalpha = 0\nd = 0\ncom = [0,0,0]\ninertia = [0,0,0,0,0,0]\nmass = -1\n";
    let e = parse_robot_toml(&two, "robots/arm.toml").unwrap_err();
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "joints[1].mass"), "{e:?}");
    assert_eq!(e.to_string(), "robots/arm.toml: joints[1].mass: expected a mass ≥ 0 kg, got -1");
}

#[test]
fn value_errors_name_the_key() {
    let cases: &[(&str, &str, &str)] = &[
        ("mass = nan", "", "joints[0].mass: expected a finite number, got nan"),
        ("mass = 1\ncom = [0, inf, 0]", "", "duplicate key"),
        ("mass = 1\ntheta = nan", "", "joints[0].theta: expected a finite number, got nan"),
        ("mass = 1\nlimits = { lower = 1.0, upper = -1.0 }", "", "joints[0].limits: expected lower ≤ upper"),
        ("mass = 1\nlimits = { velocity = 0 }", "", "joints[0].limits.velocity: expected > 0, got 0"),
        ("mass = 1\nlimits = { torque = nan }", "", "joints[0].limits.torque: expected a number"),
        ("mass = 1\nrotor_inertia = -1e-4", "", "joints[0].rotor_inertia: expected ≥ 0"),
        ("mass = 1\nviscous = -1", "", "joints[0].viscous: expected ≥ 0"),
        ("mass = 1", "gravity = [0, 0, nan]", "gravity[2]: expected a finite number, got nan"),
        ("mass = 1", "tool = { xyz = [0, 0, inf] }", "tool.xyz[2]: expected a finite number, got inf"),
        ("mass = 1", "task_axes = []", "task_axes: expected at least one controlled direction"),
        ("mass = 1", "task_axes = [\"vx\", \"vx\"]", "task_axes[1]: expected each axis at most once"),
        ("mass = 1", "control_point = { frame = 2 }", "control_point.frame: expected a link frame in 1..=1, got 2"),
    ];
    for (joint, top, expect) in cases {
        let msg = err(&one_joint(joint, top));
        assert!(msg.contains(expect), "{joint} / {top}: {msg}");
    }
}

#[test]
fn non_psd_inertia_is_an_error() {
    let text = one_joint("mass = 1", "").replace("inertia = [0.1, 0.1, 0.1, 0, 0, 0]", "inertia = [1, 1, 1, 2, 0, 0]");
    let msg = err(&text);
    assert!(msg.contains("joints[0].inertia: expected a positive semi-definite tensor"), "{msg}");
    let text = one_joint("mass = 1", "").replace("com = [0, 0, 0]", "com = [0, nan, 0]");
    let msg = err(&text);
    assert!(msg.contains("joints[0].com[1]: expected a finite number, got nan"), "{msg}");
}

#[test]
fn poses_are_checked() {
    let msg = err(&(one_joint("mass = 1", "") + "[[poses]]\nname = \"p\"\nq = [0, 1]\n"));
    assert!(msg.contains("poses[0].q: expected 1 entries (one per joint), got 2"), "{msg}");
    let msg = err(&(one_joint("mass = 1", "") + "[[poses]]\nname = \"p\"\nq = [nan]\n"));
    assert!(msg.contains("poses[0].q: expected a finite number, got nan"), "{msg}");
    let msg = err(&(one_joint("mass = 1", "") + "[[poses]]\nname = \"p\"\nq = [0]\n[[poses]]\nname = \"p\"\nq = [1]\n"));
    assert!(msg.contains("poses[1].name: expected a unique pose name, got 'p' (also poses[0])"), "{msg}");
    let m = parse_robot_toml(&(one_joint("mass = 1", "") + "[[poses]]\nname = \"p\"\nq = [0.5]\n"), "x").unwrap();
    assert_eq!(m.pose("p").unwrap()[0], 0.5);
}

#[test]
fn syntax_and_schema_errors_keep_line_and_key() {
    // Unknown key in a joint.
    let text = one_joint("mass = 1\nmas = 2", "");
    let e = parse_robot_toml(&text, "robots/arm.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("unknown field `mas`") && msg.contains("line 12"), "{msg}");
    assert!(matches!(e, IoError::Syntax { line: Some(12), column: Some(1), .. }), "{e:?}");
    // Unknown top-level table.
    let msg = err(&(one_joint("mass = 1", "") + "[[singularities]]\nq = [0]\n"));
    assert!(msg.contains("unknown field `singularities`"), "{msg}");
    // Unknown key in an inline table.
    let msg = err(&one_joint("mass = 1\nlimits = { toque = 1 }", ""));
    assert!(msg.contains("unknown field `toque`"), "{msg}");
    // Missing required key.
    let msg = err(&one_joint("", ""));
    assert!(msg.contains("missing field `mass`"), "{msg}");
    // Bad enum value and bad frame reference.
    let msg = err(&one_joint("mass = 1", "").replace("\"revolute\"", "\"revolut\""));
    assert!(msg.contains("unknown variant `revolut`") && msg.contains("prismatic"), "{msg}");
    let msg = err(&one_joint("mass = 1", "control_point = { frame = \"tip\" }"));
    assert!(msg.contains("\"flange\""), "{msg}");
    let msg = err(&one_joint("mass = 1", "control_point = { frame = -1 }"));
    assert!(msg.contains("link frame number"), "{msg}");
    // Plain syntax error.
    let e = parse_robot_toml("name = \"x\"\nconvention = \n", "a.toml").unwrap_err();
    assert!(matches!(e, IoError::Syntax { line: Some(2), .. }), "{e:?}");
    // Wrong array length.
    let msg = err(&one_joint("mass = 1", "gravity = [0, -9.81]"));
    assert!(msg.contains("gravity") || msg.contains("length"), "{msg}");
}

#[test]
fn optional_parts_are_applied() {
    let text = one_joint(
        "name = \"hinge\"\nmass = 1\ntheta = 0.25\ngear_ratio = 10\nrotor_inertia = 1e-4\nviscous = 0.5\nlimits = { lower = -inf, upper = 1.0, torque = 5 }",
        "gravity = [0, 0, -1.62]\nbase = { xyz = [1, 2, 3], rpy = [0, 0, 1.5707963267948966] }\ntool = { xyz = [0.1, 0, 0] }\ntask_axes = [\"wz\", \"vx\"]\ncontrol_point = { name = \"pt\", frame = 1, xyz = [0, 0.5, 0] }",
    );
    let m = parse_robot_toml(&text, "x").unwrap();
    let j = &m.joints()[0];
    assert_eq!(j.name, "hinge");
    assert_eq!(j.offset, 0.25);
    assert!((j.armature - 1e-2).abs() < 1e-15);
    assert_eq!(j.viscous, 0.5);
    assert_eq!((j.limits.lower, j.limits.upper, j.limits.torque), (f64::NEG_INFINITY, 1.0, 5.0));
    assert!(j.limits.velocity.is_infinite());
    assert_eq!(m.gravity().z, -1.62);
    assert_eq!(m.task_axes(), TaskAxes([true, false, false, false, false, true]));
    assert_eq!(m.control_point().name, "pt");
    assert_eq!(m.control_point().frame, FrameId::Link(1));
    // Base yaw 90°, joint at q = −θ offset: link 1 lies along base y; the control point is
    // 0.5 m further along link-frame y, i.e. base −x.
    let mut q = sroc::JVec::zeros();
    q[0] = -0.25;
    let p = forward_kinematics(&m, &q).pose(&m, &Point::control_point(&m)).translation.vector;
    assert!((p - sroc::spatial::Vec3::new(0.5, 3.0, 3.0)).norm() < 1e-12, "{p}");
    let f = forward_kinematics(&m, &q).pose(&m, &Point::origin(FrameId::Flange)).translation.vector;
    assert!((f - sroc::spatial::Vec3::new(1.0, 3.1, 3.0)).norm() < 1e-12, "{f}");
}

#[test]
fn load_and_resolve() {
    let e = load_robot(std::path::Path::new("no/such/robot.toml")).unwrap_err();
    assert!(matches!(e, IoError::Read { .. }));
    assert!(e.to_string().starts_with("no/such/robot.toml: cannot read the file"), "{e}");

    assert_eq!(resolve_robot("planar2").unwrap().name(), "planar2");
    let p = robots_dir("planar3.toml");
    assert_eq!(resolve_robot(p.to_str().unwrap()).unwrap().dof(), 3);
    let p = robots_dir("planar2.urdf");
    let m = resolve_robot(p.to_str().unwrap()).unwrap();
    assert_eq!((m.dof(), m.gravity().z), (2, -9.81));
    let e = resolve_robot("no-such-robot").unwrap_err();
    assert!(matches!(e, IoError::UnknownRobot { .. }));
    assert!(e.to_string().contains("puma560, puma560-std, planar2"), "{e}");
    let readme = robots_dir("README.md");
    let e = resolve_robot(readme.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("expected a robot file ending in .toml"), "{e}");
}

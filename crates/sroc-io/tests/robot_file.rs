//! TOML robot files: the shipped examples and error reporting.

mod common;

use common::{all_points, mat_diff, pose_diff, robots_dir, vec_diff, Rng};
use sroc::dynamics::{crba, rnea};
use sroc::kinematics::{forward_kinematics, Point};
use sroc::model::{robots, FrameId, JointKind, LostDirection, Measure, SingularityDecl, SingularityType, TaskAxes};
use sroc::singularity::{classify, direction_base, measure_value, measures, region_state};
use sroc::spatial::Vec6;
use sroc_io::{load_robot, parse_robot_toml, resolve_robot, IoError};

/// Asserts two declarations equal, floats to 1e-12.
fn assert_decl_close(a: &SingularityDecl, b: &SingularityDecl) {
    let close = |x: f64, y: f64, what: &str| assert!((x - y).abs() < 1e-12, "{} {what}: {x} vs {y}", a.name);
    assert_eq!(a.name, b.name);
    close(a.threshold, b.threshold, "threshold");
    assert_eq!(a.frame, b.frame, "{} frame", a.name);
    assert_eq!(a.associated_joint, b.associated_joint, "{} associated joint", a.name);
    assert_eq!(a.kind, b.kind, "{} type", a.name);
    assert_eq!(a.boundary, b.boundary, "{} boundary", a.name);
    match (a.measure, b.measure) {
        (Measure::JointSine { joint: ja, offset: oa, scale: sa }, Measure::JointSine { joint: jb, offset: ob, scale: sb }) => {
            assert_eq!(ja, jb, "{} measure joint", a.name);
            close(oa, ob, "measure offset");
            close(sa, sb, "measure scale");
        }
        (Measure::PointCoordinate { frame: fa, axis: xa, scale: sa }, Measure::PointCoordinate { frame: fb, axis: xb, scale: sb }) => {
            assert_eq!((fa, xa), (fb, xb), "{} measure frame, axis", a.name);
            close(sa, sb, "measure scale");
        }
        (Measure::TaskDeterminant, Measure::TaskDeterminant) | (Measure::SigmaMin, Measure::SigmaMin) => {}
        (x, y) => panic!("{} measure: {x:?} vs {y:?}", a.name),
    }
    match (a.direction, b.direction) {
        (LostDirection::InFrame(va), LostDirection::InFrame(vb)) => {
            assert!((va - vb).abs().max() < 1e-12, "{} direction: {va} vs {vb}", a.name)
        }
        (x, y) => assert_eq!(x, y, "{} direction", a.name),
    }
}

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
        assert_eq!(a.armature(), b.armature());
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

    // The singularity catalog.
    assert_eq!(file.singularities().len(), 3);
    assert_eq!(file.singularities().len(), builtin.singularities().len());
    for (a, b) in file.singularities().iter().zip(builtin.singularities()) {
        assert_decl_close(a, b);
    }
    // Region states agree, including configurations inside each region.
    let elbow_zero = -(-0.0203f64).atan2(0.4331) - std::f64::consts::FRAC_PI_2;
    let mut inside =
        vec![[0.3, -0.4, elbow_zero + 0.01, 0.2, 0.9, -0.3], [0.0, -0.4, 0.5, 0.2, 0.05, -0.3], [1.0, 0.2, -0.7, 1.0, 2.0, 0.0]];
    // Head lock: choose q2 with the wrist centre's x1 = d4 s23 + a2 c2 + a3 c23 ≈ 0.
    let (a2, a3, d4) = (0.4318, -0.0203, 0.4331);
    let q3: f64 = 0.4;
    let head = |q2: f64| d4 * (q2 + q3).sin() + a2 * q2.cos() + a3 * (q2 + q3).cos();
    let (mut lo, mut hi) = (-2.0f64, 0.0f64);
    assert!(head(lo) * head(hi) < 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if head(lo) * head(mid) <= 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    inside.push([0.7, lo + 0.01, q3, -0.5, 1.0, 0.2]);
    configs.extend(inside.iter().map(|q| builtin.joint_vector("q", q).unwrap()));
    let mut active = [false; 3];
    for q in &configs {
        let (sf, sb) = (region_state(&file, &forward_kinematics(&file, q)), region_state(&builtin, &forward_kinematics(&builtin, q)));
        assert_eq!(sf.count, 3);
        for (ef, eb) in sf.entries().iter().zip(sb.entries()) {
            assert_eq!((ef.index, ef.active), (eb.index, eb.active), "at {q}");
            assert!((ef.value - eb.value).abs() < 1e-12, "at {q}: {} vs {}", ef.value, eb.value);
            assert!((ef.direction_base - eb.direction_base).abs().max() < 1e-12, "at {q}");
            active[ef.index] |= ef.active;
        }
    }
    assert_eq!(active, [true; 3], "every region is visited");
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

#[test]
fn planar3_catalog_is_det_j() {
    let m = load_robot(&robots_dir("planar3.toml")).unwrap();
    assert_eq!(m.singularities().len(), 1);
    let elbow = &m.singularities()[0];
    assert_eq!(elbow.name, "elbow");
    assert_eq!(elbow.measure, Measure::JointSine { joint: 1, offset: 0.0, scale: 0.4 * 0.3 });
    assert_eq!((elbow.kind, elbow.boundary, elbow.associated_joint), (SingularityType::I, true, 1));
    assert_eq!(elbow.direction, LostDirection::Svd);
    // The declared factor is the generic measure det J_t (task [vx, vy, wz], m = n = 3).
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let q = rng.jvec(3, 3.0);
        let kin = forward_kinematics(&m, &q);
        let (declared, generic) = (measure_value(&m, &kin, elbow), measures(&m, &kin).s);
        assert!((declared - generic).abs() < 1e-12, "at {q}: {declared} vs {generic}");
    }
    // At q2 = 0 the declared type is confirmed numerically, and the lost direction (from the SVD)
    // translates along links 1–2, coupled with wz unless q3 = 0: not toward the tip.
    for (q1, q3) in [(0.0, 0.0), (0.7, 1.2), (-2.0, -0.6)] {
        let q = m.joint_vector("q", &[q1, 0.0, q3]).unwrap();
        assert_eq!(classify(&m, &q, elbow, 1e-9).kind, SingularityType::I, "at {q}");
        let u = direction_base(&m, &forward_kinematics(&m, &q), elbow);
        let v = u.fixed_rows::<3>(0).normalize();
        assert!(v.dot(&sroc::spatial::Vec3::new(q1.cos(), q1.sin(), 0.0)).abs() > 1.0 - 1e-9, "at {q}: {u}");
        assert!((u[5].abs() > 1e-3) == (q3 != 0.0), "at {q}: {u}");
        let ms = measures(&m, &forward_kinematics(&m, &q));
        let (lost, count) = ms.degenerate_directions(1e-9);
        assert_eq!(count, 1);
        assert!(lost[0].dot(&u).abs() > 1.0 - 1e-9, "at {q}: {u} vs {}", lost[0]);
    }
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
    let msg = err(&(one_joint("mass = 1", "") + "[[links]]\nq = [0]\n"));
    assert!(msg.contains("unknown field `links`"), "{msg}");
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
    assert_eq!(j.offset(), 0.25);
    assert!((j.armature() - 1e-2).abs() < 1e-15);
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

/// A `[[singularities]]` table: a valid default (`name = "s"`, joint-sine on joint 1, SVD
/// direction) with `(key, value)` lines replaced (value `""` removes the key) or appended.
fn singularity(over: &[(&str, &str)]) -> String {
    let mut lines: Vec<(String, String)> = [
        ("name", "\"s\""),
        ("type", "\"I\""),
        ("threshold", "0.1"),
        ("associated_joint", "1"),
        ("frame", "0"),
        ("measure", "{ kind = \"joint-sine\", joint = 1 }"),
        ("direction", "{ kind = \"svd\" }"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    for (k, v) in over {
        match lines.iter_mut().find(|(key, _)| key == k) {
            Some(line) => line.1 = v.to_string(),
            None => lines.push((k.to_string(), v.to_string())),
        }
    }
    let mut out = "[[singularities]]\n".to_string();
    for (k, v) in lines.iter().filter(|(_, v)| !v.is_empty()) {
        out += &format!("{k} = {v}\n");
    }
    out
}

/// The two-joint arm `one_joint` + a second joint, followed by `tables`.
fn two_joints(tables: &str) -> String {
    one_joint("mass = 1", "")
        + "[[joints]]\ntype = \"revolute\"\na = 1\nalpha = 0\nd = 0\nmass = 1\ncom = [0,0,0]\ninertia = [0.1,0.1,0.1,0,0,0]\n"
        + tables
}

#[test]
fn singularities_are_read_with_defaults_and_1_based_joints() {
    let tables = singularity(&[("name", "\"elbow\""), ("associated_joint", "2"), ("measure", "{ kind = \"joint-sine\", joint = 2 }")])
        + &singularity(&[
            ("name", "\"reach\""),
            ("type", "\"II\""),
            ("boundary", "true"),
            ("threshold", "1"),
            ("frame", "\"flange\""),
            ("measure", "{ kind = \"point-coordinate\", frame = 1, axis = \"z\" }"),
            ("direction", "{ kind = \"in-frame\", vector = [0, 0, 1, 0, 0, 0] }"),
        ])
        + &singularity(&[
            ("name", "\"det\""),
            ("frame", "2"),
            ("measure", "{ kind = \"task-determinant\" }"),
            ("direction", "{ kind = \"toward-control-point\", from = 1 }"),
        ])
        + &singularity(&[
            ("name", "\"sigma\""),
            ("measure", "{ kind = \"sigma-min\" }"),
            ("direction", "{ kind = \"linear-block\", joints = 2 }"),
        ]);
    let m = parse_robot_toml(&two_joints(&tables), "x").unwrap();
    let s = m.singularities();
    assert_eq!(s.len(), 4);
    let expect = [
        SingularityDecl {
            name: "elbow".into(),
            measure: Measure::JointSine { joint: 1, offset: 0.0, scale: 1.0 },
            threshold: 0.1,
            frame: FrameId::Base,
            direction: LostDirection::Svd,
            associated_joint: 1,
            kind: SingularityType::I,
            boundary: false,
        },
        SingularityDecl {
            name: "reach".into(),
            measure: Measure::PointCoordinate { frame: FrameId::Link(1), axis: 2, scale: 1.0 },
            threshold: 1.0,
            frame: FrameId::Flange,
            direction: LostDirection::InFrame(Vec6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)),
            associated_joint: 0,
            kind: SingularityType::II,
            boundary: true,
        },
        SingularityDecl {
            name: "det".into(),
            measure: Measure::TaskDeterminant,
            threshold: 0.1,
            frame: FrameId::Link(2),
            direction: LostDirection::TowardControlPoint { from: FrameId::Link(1) },
            associated_joint: 0,
            kind: SingularityType::I,
            boundary: false,
        },
        SingularityDecl {
            name: "sigma".into(),
            measure: Measure::SigmaMin,
            threshold: 0.1,
            frame: FrameId::Base,
            direction: LostDirection::LinearBlock { joints: 2 },
            associated_joint: 0,
            kind: SingularityType::I,
            boundary: false,
        },
    ];
    assert_eq!(s, expect);
    // No table: no catalog.
    assert!(parse_robot_toml(&two_joints(""), "x").unwrap().singularities().is_empty());
}

#[test]
fn singularity_value_errors_name_the_key() {
    let cases: &[(&[(&str, &str)], &str)] = &[
        (
            &[("measure", "{ kind = \"joint-sine\", joint = 0 }")],
            "singularities[0].measure.joint: expected a joint in 1..=2 (1-based), got 0",
        ),
        (
            &[("measure", "{ kind = \"joint-sine\", joint = -1 }")],
            "singularities[0].measure.joint: expected a joint in 1..=2 (1-based), got -1",
        ),
        (&[("measure", "{ kind = \"joint-sine\", joint = 3 }")], "singularities[0].measure.joint: expected a joint in 1..=2, got 3"),
        (&[("associated_joint", "0")], "singularities[0].associated_joint: expected a joint in 1..=2 (1-based), got 0"),
        (&[("associated_joint", "7")], "singularities[0].associated_joint: expected a joint in 1..=2, got 7"),
        (&[("threshold", "0")], "singularities[0].threshold: expected a finite threshold > 0, got 0"),
        (&[("threshold", "-0.1")], "singularities[0].threshold: expected a finite threshold > 0, got -0.1"),
        (&[("threshold", "nan")], "singularities[0].threshold: expected a finite number, got nan"),
        (&[("threshold", "inf")], "singularities[0].threshold: expected a finite number, got inf"),
        (&[("frame", "3")], "singularities[0].frame: expected a link frame in 1..=2, got 3"),
        (
            &[("measure", "{ kind = \"joint-sine\", joint = 1, offset = nan }")],
            "singularities[0].measure.offset: expected a finite number, got nan",
        ),
        (
            &[("measure", "{ kind = \"joint-sine\", joint = 1, scale = -inf }")],
            "singularities[0].measure.scale: expected a finite number, got -inf",
        ),
        (
            &[("measure", "{ kind = \"point-coordinate\", frame = 3, axis = \"x\" }")],
            "singularities[0].measure.frame: expected a link frame in 1..=2, got 3",
        ),
        (
            &[("direction", "{ kind = \"in-frame\", vector = [0, 0, 0, 1, 1, 0] }")],
            "singularities[0].direction.vector: expected a unit 6-vector, got norm 1.414",
        ),
        (
            &[("direction", "{ kind = \"in-frame\", vector = [0, 0, 0, 0, 0, 0] }")],
            "singularities[0].direction.vector: expected a unit 6-vector, got norm 0",
        ),
        (
            &[("direction", "{ kind = \"in-frame\", vector = [0, nan, 0, 1, 0, 0] }")],
            "singularities[0].direction.vector[1]: expected a finite number, got nan",
        ),
        (
            &[("direction", "{ kind = \"toward-control-point\", from = 5 }")],
            "singularities[0].direction.from: expected a link frame in 1..=2, got 5",
        ),
        (&[("direction", "{ kind = \"linear-block\", joints = 0 }")], "singularities[0].direction.joints: expected 1..=2, got 0"),
        (&[("direction", "{ kind = \"linear-block\", joints = 3 }")], "singularities[0].direction.joints: expected 1..=2, got 3"),
        (&[("name", "\"\"")], "singularities[0].name: expected a non-empty name"),
    ];
    for (over, expect) in cases {
        let msg = err(&two_joints(&singularity(over)));
        assert!(msg.contains(expect), "{over:?}: {msg}");
    }
    // The builder's messages map back to the right table by name.
    let text = two_joints(&(singularity(&[]) + &singularity(&[("name", "\"wrist\""), ("threshold", "-1")])));
    let e = parse_robot_toml(&text, "robots/arm.toml").unwrap_err();
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "singularities[1].threshold"), "{e:?}");
    assert_eq!(e.to_string(), "robots/arm.toml: singularities[1].threshold: expected a finite threshold > 0, got -1");
    // Duplicate names.
    let msg = err(&two_joints(&(singularity(&[("name", "\"wrist\"")]) + &singularity(&[]) + &singularity(&[("name", "\"wrist\"")]))));
    assert!(msg.contains("singularities[2].name: expected a unique singularity name, got 'wrist' (also singularities[0])"), "{msg}");
    // More than the core evaluates.
    let many: String = (0..9).map(|k| singularity(&[("name", &format!("\"s{k}\""))])).collect();
    let msg = err(&two_joints(&many));
    assert!(msg.contains("singularities: expected at most 8 singularities, got 9"), "{msg}");
}

#[test]
fn singularity_schema_errors_keep_line_and_key() {
    type Case<'a> = (&'a [(&'a str, &'a str)], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            &[("measure", "{ kind = \"joint-cosine\", joint = 1 }")],
            &["unknown variant `joint-cosine`", "joint-sine", "point-coordinate", "task-determinant", "sigma-min"],
        ),
        (
            &[("direction", "{ kind = \"radial\" }")],
            &["unknown variant `radial`", "in-frame", "toward-control-point", "linear-block", "svd"],
        ),
        (&[("measure", "{ joint = 1 }")], &["missing field `kind`"]),
        (&[("measure", "{ kind = \"joint-sine\" }")], &["missing field `joint`"]),
        (&[("measure", "{ kind = \"joint-sine\", joint = 1, sclae = 2 }")], &["unknown field `sclae`", "`scale`"]),
        (&[("measure", "{ kind = \"sigma-min\", joint = 1 }")], &["unknown field `joint`"]),
        (&[("measure", "{ kind = \"point-coordinate\", frame = 1, axis = \"w\" }")], &["unknown variant `w`", "`x`, `y`, `z`"]),
        (&[("direction", "{ kind = \"svd\", vector = [1, 0, 0, 0, 0, 0] }")], &["unknown field `vector`"]),
        (&[("direction", "{ kind = \"in-frame\", vector = [1, 0, 0] }")], &["expected an array of length 6"]),
        (&[("type", "\"III\"")], &["unknown variant `III`", "`I` or `II`"]),
        (&[("type", "")], &["missing field `type`"]),
        (&[("threshold", "")], &["missing field `threshold`"]),
        (&[("frame", "\"tip\"")], &["\"flange\""]),
    ];
    for (over, expect) in cases {
        let text = two_joints(&singularity(over));
        let e = parse_robot_toml(&text, "robots/arm.toml").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, IoError::Syntax { line: Some(_), .. }), "{over:?}: {e:?}");
        for x in *expect {
            assert!(msg.contains(x), "{over:?}: {x}: {msg}");
        }
    }
    // An unknown key inside a singularity table, reported at its line.
    let text = two_joints(&singularity(&[("thresold", "0.1")]));
    let line = text.lines().position(|l| l.starts_with("thresold")).unwrap() + 1;
    let e = parse_robot_toml(&text, "robots/arm.toml").unwrap_err();
    assert!(e.to_string().contains("unknown field `thresold`"), "{e}");
    assert!(matches!(e, IoError::Syntax { line: Some(l), column: Some(1), .. } if l == line), "{e:?}");
}

//! TOML robot files wrapping a URDF (`urdf = "..."`): the shipped `planar2-urdf.toml` against
//! the built-in `planar2`, and error reporting.

mod common;

use common::{mat_diff, robots_dir, vec_diff, Rng};
use sroc::dynamics::{crba, rnea};
use sroc::kinematics::{forward_kinematics, Point};
use sroc::model::{robots, FrameId, TaskAxes};
use sroc::singularity::region_state;
use sroc::spatial::{rotation, Vec3};
use sroc_io::{load_robot, parse_robot_toml, resolve_robot, IoError};
use std::path::PathBuf;

/// Origin of inline texts: a (non-existent) file in `robots/`, so `urdf = "planar2.urdf"`
/// resolves to the shipped URDF.
fn origin() -> String {
    robots_dir("inline.toml").display().to_string()
}

fn parse(text: &str) -> Result<sroc::Model, IoError> {
    parse_robot_toml(text, &origin())
}

fn err(text: &str) -> (IoError, String) {
    let e = parse(text).unwrap_err();
    let msg = e.to_string();
    (e, msg)
}

const WRAP: &str = "urdf = \"planar2.urdf\"\n";

#[test]
fn shipped_planar2_urdf_toml_matches_builtin() {
    let path = robots_dir("planar2-urdf.toml");
    let file = load_robot(&path).unwrap();
    let builtin = robots::planar2();
    assert_eq!(file.name(), "planar2");
    assert_eq!(file.dof(), 2);
    assert_eq!(file.gravity(), builtin.gravity());
    assert_eq!(file.task_axes(), builtin.task_axes());
    assert_eq!(file.poses(), builtin.poses());
    assert_eq!(file.control_point().name, "tip");
    assert_eq!(file.control_point().frame, FrameId::Flange);
    for (a, b) in file.joints().iter().zip(builtin.joints()) {
        assert_eq!((&a.name, a.kind, a.limits, a.viscous), (&b.name, b.kind, b.limits, b.viscous));
    }
    assert_eq!(file.singularities().len(), 1);
    let (a, b) = (&file.singularities()[0], &builtin.singularities()[0]);
    assert_eq!(
        (&a.name, a.measure, a.threshold, a.frame, a.direction, a.associated_joint, a.kind, a.boundary),
        (&b.name, b.measure, b.threshold, b.frame, b.direction, b.associated_joint, b.kind, b.boundary)
    );

    let (tf, tb) = (Point::control_point(&file), Point::control_point(&builtin));
    let mut rng = Rng::new(11);
    let mut configs: Vec<_> = builtin.poses().iter().map(|p| builtin.pose(&p.name).unwrap()).collect();
    configs.extend((0..30).map(|_| rng.jvec(2, 3.0)));
    // Inside the elbow region |0.2 sin q2| ≤ 0.02, near q2 = 0 and q2 = π.
    for q in [[0.4, 0.05], [-1.0, -0.09], [2.0, std::f64::consts::PI - 0.03], [0.0, 0.0]] {
        configs.push(builtin.joint_vector("q", &q).unwrap());
    }
    let (mut inside, mut outside) = (0, 0);
    for q in &configs {
        let (qd, qdd) = (rng.jvec(2, 2.0), rng.jvec(2, 5.0));
        let (kf, kb) = (forward_kinematics(&file, q), forward_kinematics(&builtin, q));
        let (pf, pb) = (kf.pose(&file, &tf), kb.pose(&builtin, &tb));
        assert!((pf.translation.vector - pb.translation.vector).abs().max() < 1e-12, "at {q}");
        assert!((rotation(&pf) - rotation(&pb)).abs().max() < 1e-12, "at {q}");
        assert!(mat_diff(&crba(&file, q), &crba(&builtin, q), 2) < 1e-12, "at {q}");
        assert!(vec_diff(&rnea(&file, q, &qd, &qdd), &rnea(&builtin, q, &qd, &qdd), 2) < 1e-12, "at {q}");
        let (sf, sb) = (region_state(&file, &kf), region_state(&builtin, &kb));
        assert_eq!((sf.count, sb.count), (1, 1));
        for (ef, eb) in sf.entries().iter().zip(sb.entries()) {
            assert_eq!((ef.index, ef.active), (eb.index, eb.active), "at {q}");
            assert!((ef.value - eb.value).abs() < 1e-12, "at {q}: {} vs {}", ef.value, eb.value);
            assert!((ef.direction_base - eb.direction_base).abs().max() < 1e-12, "at {q}");
            if ef.active {
                inside += 1
            } else {
                outside += 1
            }
        }
    }
    assert!(inside >= 4 && outside > 0, "{inside} inside, {outside} outside the region");

    // resolve_robot takes it like any robot file.
    let r = resolve_robot(path.to_str().unwrap()).unwrap();
    assert_eq!(r, file);
}

#[test]
fn defaults_and_control_point_forms() {
    // Only `urdf`: the URDF's name, default gravity, all six axes, control point at the end link.
    let m = parse(WRAP).unwrap();
    assert_eq!(m.name(), "planar2");
    assert_eq!(m.gravity(), Vec3::new(0.0, 0.0, -9.81));
    assert_eq!(m.task_axes(), TaskAxes::ALL);
    assert_eq!((m.control_point().name.as_str(), m.control_point().frame), ("tip", FrameId::Flange));
    assert!(m.poses().is_empty() && m.singularities().is_empty());

    // A link other than the end, with an offset in that link's frame: forearm (link frame 2, at
    // the elbow) + 0.4 m along its x is the tip.
    let m = parse(&format!("{WRAP}name = \"renamed\"\ncontrol_point = {{ link = \"forearm\", xyz = [0.4, 0, 0] }}\n")).unwrap();
    assert_eq!(m.name(), "renamed");
    assert_eq!((m.control_point().name.as_str(), m.control_point().frame), ("forearm", FrameId::Link(2)));
    let reference = robots::planar2();
    let mut rng = Rng::new(3);
    for _ in 0..10 {
        let q = rng.jvec(2, 3.0);
        let a = forward_kinematics(&m, &q).pose(&m, &Point::control_point(&m)).translation.vector;
        let b = forward_kinematics(&reference, &q).pose(&reference, &Point::control_point(&reference)).translation.vector;
        assert!((a - b).abs().max() < 1e-12, "at {q}");
    }
    // The root link is the base; the frame form works as in any robot file.
    let m = parse(&format!("{WRAP}control_point = {{ link = \"base_link\", name = \"origin\" }}\n")).unwrap();
    assert_eq!((m.control_point().name.as_str(), m.control_point().frame), ("origin", FrameId::Base));
    let m = parse(&format!("{WRAP}control_point = {{ frame = 1, xyz = [0.5, 0, 0] }}\n")).unwrap();
    assert_eq!((m.control_point().name.as_str(), m.control_point().frame), ("link1", FrameId::Link(1)));
}

#[test]
fn chain_keys_are_rejected_with_urdf() {
    let cases = [
        ("[[joints]]\ntype = \"revolute\"\n", "joints"),
        ("convention = \"standard\"\n", "convention"),
        ("base = { xyz = [0, 0, 1] }\n", "base"),
        ("tool = { xyz = [0, 0, 1] }\n", "tool"),
    ];
    for (extra, key) in cases {
        let (e, msg) = err(&format!("{WRAP}{extra}"));
        assert!(matches!(&e, IoError::Invalid { key: k, .. } if k == key), "{e:?}");
        assert!(msg.starts_with(&format!("{}: {key}: expected no `{key}` with `urdf`", origin())), "{msg}");
    }
}

#[test]
fn missing_urdf_file_names_the_key_and_path() {
    let (e, msg) = err("urdf = \"no_such_arm.urdf\"\n");
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "urdf"), "{e:?}");
    let expected_path = robots_dir("no_such_arm.urdf").display().to_string();
    assert!(msg.starts_with(&format!("{}: urdf: ", origin())), "{msg}");
    assert!(msg.contains(&format!("cannot read '{expected_path}'")), "{msg}");
    // Through load_robot the path is relative to the TOML file's directory.
    let dir = tmp_dir("missing");
    std::fs::write(dir.join("arm.toml"), "urdf = \"sub/arm.urdf\"\n").unwrap();
    let msg = load_robot(&dir.join("arm.toml")).unwrap_err().to_string();
    assert!(msg.contains(&format!("urdf: expected a readable URDF file, cannot read '{}'", dir.join("sub/arm.urdf").display())), "{msg}");
    let msg = err("urdf = \"\"\n").1;
    assert!(msg.contains("urdf: expected the path of a URDF file"), "{msg}");
}

#[test]
fn control_point_link_errors() {
    let (e, msg) = err(&format!("{WRAP}[control_point]\nlink = \"tool0\"\n"));
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "control_point.link"), "{e:?}");
    assert_eq!(
        msg,
        format!(
            "{}: control_point.link: expected the name of a link of the chain (or rigidly attached to it), got 'tool0' (links: base_link, forearm, tip, upper_arm)",
            origin()
        )
    );
    let msg = err(&format!("{WRAP}[control_point]\nlink = \"tip\"\nframe = 2\n")).1;
    assert!(msg.contains("control_point.link: expected either `link` or `frame`, not both"), "{msg}");
    let msg = err(&format!("{WRAP}[control_point]\nframe = 3\n")).1;
    assert!(msg.contains("control_point.frame: expected a link frame in 1..=2, got 3"), "{msg}");
    // Without `urdf` there are no link names.
    let dh = "name = \"t\"\nconvention = \"standard\"\ncontrol_point = { link = \"tip\" }\n[[joints]]\ntype = \"revolute\"\na = 1\nalpha = 0\nd = 0\nmass = 1\ncom = [0, 0, 0]\ninertia = [0, 0, 0, 0, 0, 0]\n";
    let msg = parse_robot_toml(dh, "arm.toml").unwrap_err().to_string();
    assert!(msg.starts_with("arm.toml: control_point.link: expected `frame`"), "{msg}");
}

#[test]
fn additions_are_validated_by_key() {
    let cases: &[(&str, &str)] = &[
        ("gravity = [0, nan, 0]", "gravity[1]: expected a finite number, got nan"),
        ("task_axes = []", "task_axes: expected at least one controlled direction"),
        ("task_axes = [\"vx\", \"vx\"]", "task_axes[1]: expected each axis at most once"),
        ("[[poses]]\nname = \"p\"\nq = [0]", "poses[0].q: expected 2 entries (one per joint), got 1"),
        (
            "[[singularities]]\nname = \"s\"\ntype = \"I\"\nthreshold = 0.1\nassociated_joint = 3\nframe = 0\nmeasure = { kind = \"sigma-min\" }\ndirection = { kind = \"svd\" }",
            "singularities[0].associated_joint: expected a joint in 1..=2, got 3",
        ),
        (
            "[[singularities]]\nname = \"s\"\ntype = \"I\"\nthreshold = 0\nassociated_joint = 1\nframe = 0\nmeasure = { kind = \"sigma-min\" }\ndirection = { kind = \"svd\" }",
            "singularities[0].threshold: expected a finite threshold > 0, got 0",
        ),
    ];
    for (extra, expect) in cases {
        let msg = err(&format!("{WRAP}{extra}\n")).1;
        assert!(msg.starts_with(&format!("{}: ", origin())) && msg.contains(expect), "{extra}: {msg}");
    }
    // Unknown keys and wrong types keep the TOML parser's message with its line.
    let e = parse(&format!("{WRAP}gravty = [0, 0, 0]\n")).unwrap_err();
    assert!(matches!(&e, IoError::Syntax { line: Some(2), .. }), "{e:?}");
    assert!(e.to_string().contains("unknown field `gravty`"), "{e}");
    let e = parse("urdf = 3\n").unwrap_err();
    assert!(matches!(&e, IoError::Syntax { line: Some(1), .. }), "{e:?}");
}

/// A fresh directory under the test target's temporary directory.
fn tmp_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("urdf_robot_file_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn urdf_errors_name_the_element_and_both_files() {
    let dir = tmp_dir("bad_urdf");
    let urdf = std::fs::read_to_string(robots_dir("planar2.urdf"))
        .unwrap()
        .replace("<joint name=\"elbow\" type=\"continuous\">", "<joint name=\"elbow\" type=\"floating\">");
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    std::fs::write(dir.join("arm.toml"), "urdf = \"arm.urdf\"\n").unwrap();
    let toml_path = dir.join("arm.toml");
    let e = load_robot(&toml_path).unwrap_err();
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "joint 'elbow'"), "{e:?}");
    let msg = e.to_string();
    let head = format!("{} (urdf of {}): joint 'elbow': has type 'floating'", dir.join("arm.urdf").display(), toml_path.display());
    assert!(msg.starts_with(&head), "{msg}");

    // Malformed XML: a syntax error of the URDF, again naming both files.
    std::fs::write(dir.join("arm.urdf"), "<robot name=\"x\"><link name=\"a\"></robot>").unwrap();
    let e = load_robot(&toml_path).unwrap_err();
    assert!(matches!(&e, IoError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().contains(&format!("(urdf of {})", toml_path.display())), "{e}");
}

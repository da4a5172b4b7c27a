//! URDF import: agreement with the built-in planar2, an independent URDF kinematics and
//! dynamics reference for a tilted-axis chain, and error reporting.

mod common;

use common::{mat_diff, robots_dir, vec_diff, Rng};
use nalgebra::{Isometry3, Rotation3, Translation3, Unit, UnitQuaternion};
use sroc::dynamics::{crba, rnea};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{robots, FrameId, JointKind, Model};
use sroc::spatial::{rotation, Iso3, JMat, JVec, Mat3, Vec3};
use sroc_io::{load_urdf, parse_urdf, IoError, UrdfOptions};
use std::f64::consts::FRAC_PI_2;

const PLANAR2: &str = r#"<robot name="planar2-test">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
      <inertia ixx="1e-3" iyy="0.041666666666666664" izz="0.041666666666666664" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
      <inertia ixx="1e-3" iyy="0.020000000000000004" izz="0.020000000000000004" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/><child link="tool"/><origin xyz="0.4 0 0"/>
  </joint>
</robot>"#;

fn planar_options() -> UrdfOptions {
    UrdfOptions { gravity: [0.0, -9.81, 0.0], ..UrdfOptions::default() }
}

fn check_matches_planar2(m: &Model) {
    let reference = robots::planar2();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.gravity(), reference.gravity());
    assert_eq!(m.control_point().frame, FrameId::Flange);
    let tip = Point::control_point(m);
    let ref_tip = Point::control_point(&reference);
    let mut rng = Rng::new(7);
    for _ in 0..20 {
        let (q, qd, qdd) = (rng.jvec(2, 3.0), rng.jvec(2, 2.0), rng.jvec(2, 5.0));
        let a = forward_kinematics(m, &q).pose(m, &tip);
        let b = forward_kinematics(&reference, &q).pose(&reference, &ref_tip);
        assert!((a.translation.vector - b.translation.vector).abs().max() < 1e-12, "{q}");
        assert!((rotation(&a) - rotation(&b)).abs().max() < 1e-12, "{q}");
        assert!(mat_diff(&crba(m, &q), &crba(&reference, &q), 2) < 1e-12, "{q}");
        assert!(vec_diff(&rnea(m, &q, &qd, &qdd), &rnea(&reference, &q, &qd, &qdd), 2) < 1e-12, "{q}");
    }
}

#[test]
fn planar2_urdf_matches_builtin() {
    let m = parse_urdf(PLANAR2, "planar2-test.urdf", &planar_options()).unwrap();
    check_matches_planar2(&m);
    assert_eq!(m.name(), "planar2-test");
    assert_eq!(m.control_point().name, "tool");
    let j = &m.joints()[1];
    assert_eq!(j.name, "j2");
    assert_eq!((j.limits.lower, j.limits.upper, j.limits.velocity, j.limits.torque), (-3.0, 3.0, 2.0, 50.0));
}

#[test]
fn shipped_planar2_urdf_matches_builtin() {
    let m = load_urdf(&robots_dir("planar2.urdf"), &planar_options()).unwrap();
    check_matches_planar2(&m);
    let reference = robots::planar2();
    for (a, b) in m.joints().iter().zip(reference.joints()) {
        assert_eq!(a.limits, b.limits);
        assert_eq!(a.viscous, 0.0);
    }
    assert_eq!(m.control_point().name, "tip");
}

// ---------------------------------------------------------------------------------------------
// A spatial chain with tilted axes, side branches and lumped fixed links, checked against an
// independent URDF kinematics written directly from the URDF semantics.

struct L {
    name: &'static str,
    mass: f64,
    xyz: [f64; 3],
    rpy: [f64; 3],
    /// ixx, iyy, izz, ixy, iyz, ixz about the COM, inertial-frame axes.
    i: [f64; 6],
}

struct J {
    name: &'static str,
    kind: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
}

fn v3(a: &[f64; 3]) -> String {
    format!("{} {} {}", a[0], a[1], a[2])
}

fn to_urdf(links: &[L], joints: &[J]) -> String {
    let mut s = String::from("<robot name=\"tilted\">\n");
    for l in links {
        let [xx, yy, zz, xy, yz, xz] = l.i;
        s += &format!(
            "<link name=\"{}\"><inertial><origin xyz=\"{}\" rpy=\"{}\"/><mass value=\"{}\"/><inertia ixx=\"{xx}\" iyy=\"{yy}\" izz=\"{zz}\" ixy=\"{xy}\" iyz=\"{yz}\" ixz=\"{xz}\"/></inertial></link>\n",
            l.name, v3(&l.xyz), v3(&l.rpy), l.mass
        );
    }
    for j in joints {
        s += &format!(
            "<joint name=\"{}\" type=\"{}\"><parent link=\"{}\"/><child link=\"{}\"/><origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/><dynamics damping=\"0.1\"/></joint>\n",
            j.name, j.kind, j.parent, j.child, v3(&j.xyz), v3(&j.rpy), v3(&j.axis)
        );
    }
    s + "</robot>\n"
}

fn xyz_rpy(xyz: &[f64; 3], rpy: &[f64; 3]) -> Iso3 {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])),
    )
}

/// World pose of every link (joints listed parent before child); `q` indexed over the movable
/// joints in list order.
fn reference_fk(links: &[L], joints: &[J], q: &JVec) -> Vec<(String, Iso3)> {
    let mut poses = vec![(links[0].name.to_string(), Iso3::identity())];
    let mut k = 0;
    for j in joints {
        let parent = poses.iter().find(|(n, _)| n == j.parent).unwrap().1;
        let axis = Unit::new_normalize(Vec3::from(j.axis));
        let motion = match j.kind {
            "fixed" => Iso3::identity(),
            "prismatic" => Iso3::translation(axis.x * q[k], axis.y * q[k], axis.z * q[k]),
            _ => Iso3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, q[k])),
        };
        if j.kind != "fixed" {
            k += 1;
        }
        poses.push((j.child.to_string(), parent * xyz_rpy(&j.xyz, &j.rpy) * motion));
    }
    poses
}

/// Joint-space inertia and gravity torque from the unlumped links:
/// `A = Σ m Jvᵀ Jv + Jωᵀ I Jω`, `g = −Σ m Jvᵀ g₀`, with each link's COM Jacobian.
fn reference_dynamics(links: &[L], joints: &[J], q: &JVec, gravity: &Vec3) -> (JMat, JVec) {
    let poses = reference_fk(links, joints, q);
    let pose = |n: &str| poses.iter().find(|(m, _)| m == n).unwrap().1;
    // For each link: the movable joints on its path to the root, as (index, world axis, origin, kind).
    let mut a = JMat::zeros();
    let mut g = JVec::zeros();
    let movable: Vec<&J> = joints.iter().filter(|j| j.kind != "fixed").collect();
    for l in links.iter().skip(1) {
        let t = pose(l.name);
        let com_frame = t * xyz_rpy(&l.xyz, &l.rpy);
        let c = com_frame.translation.vector;
        let r = rotation(&com_frame);
        let [xx, yy, zz, xy, yz, xz] = l.i;
        let inertia = r * Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) * r.transpose();
        // Path to the root.
        let mut path = Vec::new();
        let mut cur = l.name;
        while let Some(j) = joints.iter().find(|j| j.child == cur) {
            path.push(j);
            cur = j.parent;
        }
        let mut jv = nalgebra::SMatrix::<f64, 3, 8>::zeros();
        let mut jw = nalgebra::SMatrix::<f64, 3, 8>::zeros();
        for j in path.iter().filter(|j| j.kind != "fixed") {
            let i = movable.iter().position(|m| m.name == j.name).unwrap();
            let child = pose(j.child);
            let z = rotation(&child) * Vec3::from(j.axis).normalize();
            let o = child.translation.vector;
            if j.kind == "prismatic" {
                jv.set_column(i, &z);
            } else {
                jv.set_column(i, &z.cross(&(c - o)));
                jw.set_column(i, &z);
            }
        }
        a += l.mass * jv.transpose() * jv + jw.transpose() * inertia * jw;
        g -= l.mass * jv.transpose() * gravity;
    }
    (a, g)
}

fn tilted() -> (Vec<L>, Vec<J>) {
    let links = vec![
        L { name: "base", mass: 5.0, xyz: [0.0; 3], rpy: [0.0; 3], i: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0] },
        L { name: "a", mass: 1.2, xyz: [0.05, 0.1, -0.02], rpy: [0.3, -0.2, 0.7], i: [0.02, 0.015, 0.01, 0.001, -0.002, 0.0015] },
        L { name: "b", mass: 0.8, xyz: [0.2, 0.0, 0.01], rpy: [0.0, 0.0, 0.0], i: [0.004, 0.012, 0.011, 0.0, 0.0, 0.0] },
        // Welded to b by a fixed joint on the main path.
        L { name: "b_ext", mass: 0.3, xyz: [0.0, 0.02, 0.05], rpy: [1.0, 0.4, -0.3], i: [0.001, 0.002, 0.003, 0.0, 0.0, 0.0] },
        // Side branch of b_ext (fixed only): a sensor with mass.
        L { name: "camera", mass: 0.25, xyz: [0.01, 0.0, 0.0], rpy: [0.0; 3], i: [2e-4, 3e-4, 4e-4, 0.0, 0.0, 0.0] },
        L { name: "camera_optical", mass: 0.0, xyz: [0.0; 3], rpy: [0.0; 3], i: [0.0; 6] },
        L { name: "c", mass: 0.6, xyz: [0.0, 0.0, 0.1], rpy: [0.0; 3], i: [0.003, 0.003, 0.001, 0.0, 0.0, 0.0] },
        L { name: "d", mass: 0.4, xyz: [0.03, -0.01, 0.02], rpy: [-0.5, 0.2, 0.1], i: [0.001, 0.0015, 0.002, 0.0001, 0.0, 0.0] },
        L { name: "e", mass: 0.2, xyz: [0.0, 0.0, 0.03], rpy: [0.0; 3], i: [1e-4, 1e-4, 5e-5, 0.0, 0.0, 0.0] },
        L { name: "flange", mass: 0.1, xyz: [0.0, 0.0, 0.01], rpy: [0.0; 3], i: [1e-5, 1e-5, 1e-5, 0.0, 0.0, 0.0] },
        L { name: "tcp", mass: 0.0, xyz: [0.0; 3], rpy: [0.0; 3], i: [0.0; 6] },
    ];
    let joints = vec![
        J { name: "j1", kind: "revolute", parent: "base", child: "a", xyz: [0.0, 0.0, 0.3], rpy: [0.0, 0.0, 0.0], axis: [0.0, 1.0, 0.0] },
        J { name: "j2", kind: "continuous", parent: "a", child: "b", xyz: [0.1, -0.05, 0.2], rpy: [0.2, 0.5, -0.4], axis: [1.0, 0.0, 0.0] },
        J { name: "weld", kind: "fixed", parent: "b", child: "b_ext", xyz: [0.3, 0.0, 0.0], rpy: [0.0, -0.6, 0.0], axis: [1.0, 0.0, 0.0] },
        J {
            name: "camera_mount",
            kind: "fixed",
            parent: "b_ext",
            child: "camera",
            xyz: [0.0, 0.05, 0.0],
            rpy: [0.0, 0.0, 1.2],
            axis: [1.0, 0.0, 0.0],
        },
        J {
            name: "camera_optical_joint",
            kind: "fixed",
            parent: "camera",
            child: "camera_optical",
            xyz: [0.01, 0.0, 0.0],
            rpy: [-FRAC_PI_2, 0.0, -FRAC_PI_2],
            axis: [1.0, 0.0, 0.0],
        },
        J {
            name: "j3",
            kind: "prismatic",
            parent: "b_ext",
            child: "c",
            xyz: [0.05, 0.0, 0.1],
            rpy: [0.0, 0.3, 0.0],
            axis: [0.3, -0.5, 0.8],
        },
        J { name: "j4", kind: "revolute", parent: "c", child: "d", xyz: [0.0, 0.1, 0.2], rpy: [0.1, 0.0, 0.0], axis: [0.0, 0.0, -1.0] },
        J { name: "j5", kind: "revolute", parent: "d", child: "e", xyz: [0.05, 0.0, 0.0], rpy: [0.0, 0.0, 0.0], axis: [0.0, -0.6, -0.8] },
        J {
            name: "j6",
            kind: "revolute",
            parent: "e",
            child: "flange",
            xyz: [0.0, 0.0, 0.08],
            rpy: [0.0, 0.0, 0.0],
            axis: [0.0, 0.0, 1.0],
        },
        J {
            name: "tcp_joint",
            kind: "fixed",
            parent: "flange",
            child: "tcp",
            xyz: [0.0, 0.0, 0.12],
            rpy: [0.0, 0.4, 0.0],
            axis: [1.0, 0.0, 0.0],
        },
    ];
    (links, joints)
}

fn assert_pose_eq(a: &Iso3, b: &Iso3, tol: f64, what: &str) {
    let dp = (a.translation.vector - b.translation.vector).abs().max();
    let dr = (rotation(a) - rotation(b)).abs().max();
    assert!(dp < tol && dr < tol, "{what}: dp {dp:e}, dr {dr:e}");
}

#[test]
fn tilted_chain_kinematics_match_urdf_semantics() {
    let (links, joints) = tilted();
    let text = to_urdf(&links, &joints);
    let m = parse_urdf(&text, "tilted.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(m.dof(), 6);
    let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j1", "j2", "j3", "j4", "j5", "j6"]);
    assert_eq!(m.joints()[2].kind, JointKind::Prismatic);
    assert_eq!(m.joints()[1].limits.lower, f64::NEG_INFINITY); // continuous
    assert_eq!((m.joints()[0].limits.lower, m.joints()[0].limits.upper), (-1.0, 1.0));
    assert_eq!(m.joints()[3].viscous, 0.1);
    assert_eq!(m.control_point().name, "tcp");
    let child_of_moving = ["a", "b", "c", "d", "e", "flange"];
    let mut rng = Rng::new(3);
    for _ in 0..10 {
        let q = rng.jvec(6, 1.5);
        let reference = reference_fk(&links, &joints, &q);
        let pose = |n: &str| reference.iter().find(|(m, _)| m == n).unwrap().1;
        let kin = forward_kinematics(&m, &q);
        for (k, l) in child_of_moving.iter().enumerate() {
            assert_pose_eq(&kin.pose(&m, &Point::origin(FrameId::Link(k + 1))), &pose(l), 1e-12, l);
        }
        assert_pose_eq(&kin.pose(&m, &Point::origin(FrameId::Flange)), &pose("tcp"), 1e-12, "flange");
        // Control points on welded links of other bodies.
        for (link, frame) in [
            ("camera_optical", FrameId::Link(2)),
            ("b_ext", FrameId::Link(2)),
            ("base", FrameId::Base),
            ("e", FrameId::Link(5)),
            ("tcp", FrameId::Flange),
        ] {
            let mc = parse_urdf(&text, "tilted.urdf", &UrdfOptions { control_link: Some(link.into()), ..UrdfOptions::default() }).unwrap();
            assert_eq!(mc.control_point().frame, frame, "{link}");
            assert_eq!(mc.control_point().name, link);
            let kin = forward_kinematics(&mc, &q);
            assert_pose_eq(&kin.pose(&mc, &Point::control_point(&mc)), &pose(link), 1e-12, link);
        }
    }
}

#[test]
fn tilted_chain_jacobian_matches_finite_differences() {
    let (links, joints) = tilted();
    let text = to_urdf(&links, &joints);
    let mut rng = Rng::new(11);
    for link in ["tcp", "camera_optical", "d"] {
        let m = parse_urdf(&text, "tilted.urdf", &UrdfOptions { control_link: Some(link.into()), ..UrdfOptions::default() }).unwrap();
        let pt = Point::control_point(&m);
        for _ in 0..5 {
            let q = rng.jvec(6, 1.5);
            let jac = jacobian(&m, &forward_kinematics(&m, &q), &pt, Expressed::Base);
            let h = 1e-6;
            for i in 0..6 {
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let tp = forward_kinematics(&m, &qp).pose(&m, &pt);
                let tm = forward_kinematics(&m, &qm).pose(&m, &pt);
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let dr = rotation(&tp) * rotation(&tm).transpose();
                let w = Vec3::new(dr[(2, 1)] - dr[(1, 2)], dr[(0, 2)] - dr[(2, 0)], dr[(1, 0)] - dr[(0, 1)]) / (4.0 * h);
                let col = jac.column(i);
                assert!((col.fixed_rows::<3>(0) - v).norm() < 1e-8, "{link} column {i}: {} vs {v}", col.fixed_rows::<3>(0));
                assert!((col.fixed_rows::<3>(3) - w).norm() < 1e-8, "{link} column {i}");
            }
        }
    }
}

#[test]
fn tilted_chain_dynamics_match_unlumped_links() {
    let (links, joints) = tilted();
    let gravity = Vec3::new(0.3, -1.0, -9.81);
    let opts = UrdfOptions { gravity: gravity.into(), ..UrdfOptions::default() };
    let m = parse_urdf(&to_urdf(&links, &joints), "tilted.urdf", &opts).unwrap();
    let mut rng = Rng::new(5);
    let z = JVec::zeros();
    for _ in 0..10 {
        let q = rng.jvec(6, 1.5);
        let (a_ref, g_ref) = reference_dynamics(&links, &joints, &q, &gravity);
        let a = crba(&m, &q);
        assert!(mat_diff(&a, &a_ref, 6) < 1e-12, "A:\n{a}\nreference:\n{a_ref}");
        assert!(vec_diff(&rnea(&m, &q, &z, &z), &g_ref, 6) < 1e-12);
        // rnea's inertial part agrees with crba.
        let (qd, qdd) = (rng.jvec(6, 1.0), rng.jvec(6, 3.0));
        let lhs = rnea(&m, &q, &qd, &qdd) - rnea(&m, &q, &qd, &z);
        assert!(vec_diff(&lhs, &(a * qdd), 6) < 1e-12);
    }
}

// ---------------------------------------------------------------------------------------------
// Errors.

fn urdf_err(text: &str) -> String {
    let e = parse_urdf(text, "bad.urdf", &UrdfOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("bad.urdf: "), "{msg}");
    msg
}

fn chain(extra_links: &str, extra_joints: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  {extra_links}
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  {extra_joints}
</robot>"#
    )
}

#[test]
fn branched_tree_names_the_link() {
    let msg = urdf_err(&chain(
        r#"<link name="l2"/><link name="l3"/><link name="l3b"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/></joint>
           <joint name="j3" type="fixed"><parent link="l1"/><child link="l3"/></joint>
           <joint name="j3b" type="prismatic"><parent link="l3"/><child link="l3b"/></joint>"#,
    ));
    assert!(msg.contains("link 'l1'") && msg.contains("'j2', 'j3'") && msg.contains("serial chain"), "{msg}");
}

#[test]
fn unsupported_joint_types_name_the_joint() {
    for t in ["floating", "planar"] {
        let msg = urdf_err(&chain(
            r#"<link name="l2"/>"#,
            &format!(r#"<joint name="free" type="{t}"><parent link="l1"/><child link="l2"/></joint>"#),
        ));
        assert!(msg.contains("joint 'free'") && msg.contains(&format!("'{t}'")), "{msg}");
    }
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="m" type="revolute"><parent link="l1"/><child link="l2"/><mimic joint="j1"/></joint>"#,
    ));
    assert!(msg.contains("joint 'm'") && msg.contains("mimic"), "{msg}");
}

#[test]
fn missing_links_name_the_joint() {
    let msg = urdf_err(&chain("", r#"<joint name="j2" type="revolute"><parent link="ghost"/><child link="l1"/></joint>"#));
    assert!(msg.contains("joint 'j2'") && msg.contains("parent link 'ghost' is not defined"), "{msg}");
    let msg = urdf_err(&chain("", r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="ghost"/></joint>"#));
    assert!(msg.contains("joint 'j2'") && msg.contains("child link 'ghost' is not defined"), "{msg}");
}

#[test]
fn negative_mass_names_the_link() {
    let msg = urdf_err(&chain(
        r#"<link name="l2"><inertial><mass value="-2"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/></joint>"#,
    ));
    assert_eq!(msg, "bad.urdf: link 'l2': inertial mass: expected a mass ≥ 0 kg, got -2");
    // Also on a welded (fixed) link, and for a non-PSD tensor or nan.
    let msg = urdf_err(&chain(
        r#"<link name="tool"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="5" ixz="0" iyz="0"/></inertial></link>"#,
        r#"<joint name="t" type="fixed"><parent link="l1"/><child link="tool"/></joint>"#,
    ));
    assert!(msg.contains("link 'tool': inertial inertia: expected a positive semi-definite tensor"), "{msg}");
    let msg = urdf_err(&chain(
        r#"<link name="tool"><inertial><mass value="nan"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
        r#"<joint name="t" type="fixed"><parent link="l1"/><child link="tool"/></joint>"#,
    ));
    assert!(msg.contains("link 'tool': inertial mass: expected a finite number, got nan"), "{msg}");
}

#[test]
fn structural_errors() {
    // Closed loop: l1 is the child of two joints.
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/></joint>
           <joint name="back" type="revolute"><parent link="l2"/><child link="l1"/></joint>"#,
    ));
    assert!(msg.contains("link 'l1'") && msg.contains("'j1' and 'back'"), "{msg}");
    // Two roots.
    let msg = urdf_err(&chain(r#"<link name="stray"/>"#, ""));
    assert!(msg.contains("link 'stray'") && msg.contains("single root"), "{msg}");
    // A loop detached from the root.
    let msg = urdf_err(&chain(
        r#"<link name="x"/><link name="y"/>"#,
        r#"<joint name="xy" type="fixed"><parent link="x"/><child link="y"/></joint>
           <joint name="yx" type="fixed"><parent link="y"/><child link="x"/></joint>"#,
    ));
    assert!(msg.contains("link 'x'") && msg.contains("not connected to the root link 'base'"), "{msg}");
    // No movable joint.
    let msg = urdf_err(
        r#"<robot name="rock"><link name="a"/><link name="b"/><joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    assert!(msg.contains("robot 'rock'") && msg.contains("no movable joint"), "{msg}");
    // Bad values on joints.
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 0"/></joint>"#,
    ));
    assert!(msg.contains("joint 'j2': axis"), "{msg}");
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><limit lower="1" upper="-1" velocity="1"/></joint>"#,
    ));
    assert!(msg.contains("joint 'j2': limit: expected lower ≤ upper"), "{msg}");
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><dynamics damping="-1"/></joint>"#,
    ));
    assert!(msg.contains("joint 'j2': dynamics damping"), "{msg}");
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 nan 0"/></joint>"#,
    ));
    assert!(msg.contains("joint 'j2': origin xyz"), "{msg}");
    // Unknown control link.
    let e =
        parse_urdf(&chain("", ""), "ok.urdf", &UrdfOptions { control_link: Some("hand".into()), ..UrdfOptions::default() }).unwrap_err();
    assert!(e.to_string().contains("control link: expected the name of a link of the chain, got 'hand' (links: base, l1)"), "{e}");
    // Malformed XML.
    let e = parse_urdf("<robot name=\"x\"><link name=\"a\">", "broken.urdf", &UrdfOptions::default()).unwrap_err();
    assert!(matches!(e, IoError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().starts_with("broken.urdf: invalid URDF"), "{e}");
    // Missing file.
    let e = load_urdf(std::path::Path::new("nope.urdf"), &UrdfOptions::default()).unwrap_err();
    assert!(matches!(e, IoError::Read { .. }));
}

#[test]
fn limits_defaults() {
    let m = parse_urdf(
        &chain(
            r#"<link name="l2"><inertial><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
            r#"<joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="0 2 0"/></joint>"#,
        ),
        "ok.urdf",
        &UrdfOptions::default(),
    )
    .unwrap();
    let l = m.joints()[1].limits;
    assert!(l.lower.is_infinite() && l.upper.is_infinite() && l.velocity.is_infinite() && l.torque.is_infinite());
    assert_eq!(m.joints()[1].kind, JointKind::Prismatic);
    assert_eq!(m.gravity(), Vec3::new(0.0, 0.0, -9.81));
    // Non-unit axis is normalised: q2 moves the tip along base y one metre per metre.
    let mut q = JVec::zeros();
    q[1] = 0.7;
    let p = forward_kinematics(&m, &q).pose(&m, &Point::control_point(&m)).translation.vector;
    assert!((p - Vec3::new(0.0, 0.7, 0.0)).norm() < 1e-15, "{p}");
}

// Reliability: massless chains, xacro, duplicate names.

const NO_INERTIAL: &str = r#"<robot name="ghost">
  <link name="base"/><link name="upper"/><link name="fore"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"#;

#[test]
fn massless_chain_is_refused_naming_the_links() {
    let e = parse_urdf(NO_INERTIAL, "ghost.urdf", &UrdfOptions::default()).unwrap_err();
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "links 'upper', 'fore'"), "{e:?}");
    assert_eq!(
        e.to_string(),
        "ghost.urdf: links 'upper', 'fore': have no <inertial> (or zero mass and inertia): the mass matrix is zero: \
         joint 'shoulder' (joint 1) moves no mass or inertia; expected an <inertial> with mass > 0 on a link past it"
    );
    // Mass on the first link only: the second joint moves nothing, so A(q) is singular.
    let one = NO_INERTIAL.replace(
        r#"<link name="upper"/>"#,
        r#"<link name="upper"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
    );
    let e = parse_urdf(&one, "ghost.urdf", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("ghost.urdf: link 'fore': has no <inertial>") && e.contains("singular: joint 'elbow' (joint 2)"), "{e}");
    // Mass on the last link only is enough: both joints move it.
    let last = NO_INERTIAL.replace(
        r#"<link name="fore"/>"#,
        r#"<link name="fore"><inertial><origin xyz="0.3 0 0"/><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
    );
    let m = parse_urdf(&last, "ghost.urdf", &UrdfOptions::default()).unwrap();
    let a = crba(&m, &JVec::zeros());
    assert!(a[(0, 0)] > 0.0 && a[(1, 1)] > 0.0);
    // A point mass on the last joint's axis moves no inertia about it either.
    let on_axis = last.replace(r#"<origin xyz="0.3 0 0"/>"#, "");
    let e = parse_urdf(&on_axis, "ghost.urdf", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("ghost.urdf: joint 'elbow': the mass matrix is singular") && e.contains("none off its axis"), "{e}");
    // Through a robot file, the same check.
    let dir = std::env::temp_dir().join(format!("sroc-massless-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ghost.urdf"), NO_INERTIAL).unwrap();
    std::fs::write(dir.join("ghost.toml"), "urdf = \"ghost.urdf\"\n").unwrap();
    let e = sroc_io::load_robot(&dir.join("ghost.toml")).unwrap_err().to_string();
    assert!(e.contains("ghost.urdf (urdf of ") && e.contains("links 'upper', 'fore': have no <inertial>"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn xacro_is_refused_with_the_command_that_expands_it() {
    let text = r#"<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="l" value="0.5"/>
  <link name="base"/>
</robot>"#;
    let e = parse_urdf(text, "arm.urdf.xacro", &UrdfOptions::default()).unwrap_err();
    assert!(matches!(&e, IoError::Invalid { key, .. } if key == "element <xacro:property> (line 3)"), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("xacro is not supported") && msg.contains("`xacro arm.urdf.xacro > arm.urdf`"), "{msg}");
    // By file name, before reading it (the file need not exist).
    let e = load_urdf(std::path::Path::new("robots/arm.xacro"), &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("robots/arm.xacro: file name: xacro is not supported") && e.contains("`xacro arm.xacro > arm.urdf`"), "{e}");
    let e = sroc_io::resolve_robot("my_arm.urdf.xacro").unwrap_err().to_string();
    assert!(e.contains("`xacro my_arm.urdf.xacro > my_arm.urdf`"), "{e}");
    // A file named .urdf is not overwritten by the suggested command.
    let e = parse_urdf(text, "robots/arm.urdf", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.contains("`xacro arm.urdf > arm.expanded.urdf`"), "{e}");
    // Unexpanded substitutions make the URDF parser fail; the message points at xacro.
    let e = urdf_err(&chain("", "").replace(r#"upper="1""#, r#"upper="${pi}""#));
    assert!(e.contains("expand it with xacro first"), "{e}");
    // A plain URDF that merely declares the namespace (as kinova.urdf does) loads.
    let plain = chain("", "").replace(r#"<robot name="r">"#, r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">"#);
    assert_eq!(parse_urdf(&plain, "ok.urdf", &UrdfOptions::default()).unwrap().dof(), 1);
}

#[test]
fn duplicate_names_are_refused_naming_them() {
    let msg = urdf_err(&chain(
        r#"<link name="l2"/>"#,
        r#"<joint name="j1" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/></joint>"#,
    ));
    assert_eq!(msg, "bad.urdf: joint 'j1': is defined twice; expected unique joint names");
    let msg = urdf_err(&chain(r#"<link name="l1"/>"#, ""));
    assert_eq!(msg, "bad.urdf: link 'l1': is defined twice; expected unique link names");
}

#[test]
fn long_fixed_chains_load_without_deep_recursion() {
    // 20 000 welded links past the last joint: walked iteratively, in linear time.
    let mut links = String::new();
    let mut joints = String::new();
    let mut parent = "l1".to_string();
    for k in 0..20_000 {
        links.push_str(&format!(r#"<link name="f{k}"/>"#));
        joints.push_str(&format!(
            r#"<joint name="w{k}" type="fixed"><parent link="{parent}"/><child link="f{k}"/><origin xyz="0 0 0.001"/></joint>"#
        ));
        parent = format!("f{k}");
    }
    let m = parse_urdf(&chain(&links, &joints), "long.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!((m.dof(), m.control_point().name.as_str()), (1, "f19999"));
    assert!((m.tool().translation.vector.z - 20.0).abs() < 1e-9);
}

//! `sroc::discover` on the arms of `robots/` (planar3, UR5 with its tool flange and with the
//! control point at the wrist centre, Jaco2, Panda), and discovered catalogs written as catalog
//! files and included by robot files. Small sample counts and fixed seeds: each discovery takes
//! well under a second in release builds.

mod common;

use common::robots_dir;
use sroc::discover::{converge, discover, DiscoverOptions, Discovery, Found, LocusPoint, SampleBox, Sequential, SplitMix64};
use sroc::kinematics::forward_kinematics;
use sroc::model::{FrameId, LostDirection, Measure, Model, SingularityDecl, SingularityType};
use sroc::singularity::{classify, measure_value, measures};
use sroc::JVec;
use sroc_io::robot_file::{catalog_toml, parse_catalog, CatalogMeta};
use sroc_io::{load_robot, parse_robot_toml, resolve_robot};

fn run(model: &Model, samples: usize, seed: u64) -> Discovery {
    discover(model, &DiscoverOptions { samples, seed, ..Default::default() }, &Sequential).unwrap()
}

fn fresh(model: &Model, n: usize, seed: u64) -> Vec<JVec> {
    let b = SampleBox::of(model);
    let mut rng = SplitMix64::new(seed);
    (0..n).map(|_| b.sample(&mut rng)).collect()
}

fn fresh_locus(model: &Model, n: usize, seed: u64) -> Vec<LocusPoint> {
    let b = SampleBox::of(model);
    fresh(model, n, seed).iter().filter_map(|q| converge(model, &b, q, 60).point).filter(|p| !p.is_intersection()).collect()
}

fn value(model: &Model, d: &SingularityDecl, q: &JVec) -> f64 {
    measure_value(model, &forward_kinematics(model, q), d)
}

fn find(d: &Discovery, f: impl Fn(&Found) -> bool) -> &Found {
    d.singularities.iter().find(|x| f(x)).unwrap_or_else(|| panic!("not found in {:#?}", d.catalog()))
}

/// Every fresh locus point lies on one of the catalog's factors (`|s|/|∇s|` tiny), and every
/// factor vanishes only where the arm is singular (its own verification by projection).
fn check_against_svd(model: &Model, d: &Discovery, seed: u64) {
    for f in &d.singularities {
        let v = f.factor.verification;
        assert!(v.regular == 0 && v.singular == v.projected && v.projected >= 50, "{}: {v:?}", f.decl.name);
        assert!(v.max_relative_sigma < 1e-9);
    }
    let locus = fresh_locus(model, 200, seed);
    assert!(locus.len() > 50);
    for l in &locus {
        let kin = forward_kinematics(model, &l.q);
        let m = measures(model, &kin);
        assert!(m.sigma_min < 1e-12 * m.svd.sigma[0]);
        let explained = d.singularities.iter().any(|f| {
            let g = sroc::singularity::measure_gradient(model, &kin, &f.decl).norm();
            measure_value(model, &kin, &f.decl).abs() < 1e-7 * g
        });
        assert!(explained, "fresh locus point {:?} on no factor", &l.q.as_slice()[..model.dof()]);
    }
}

/// The type the numerical test gives at most fresh points of the factor's locus.
fn majority_type(model: &Model, d: &SingularityDecl, locus: &[LocusPoint]) -> SingularityType {
    let on: Vec<&LocusPoint> = locus.iter().filter(|l| value(model, d, &l.q).abs() < 1e-9).collect();
    assert!(on.len() >= 10, "{}: {} fresh points", d.name, on.len());
    let ones = on.iter().filter(|l| classify(model, &l.q, d, 1e-6).kind == SingularityType::I).count();
    if 2 * ones >= on.len() {
        SingularityType::I
    } else {
        SingularityType::II
    }
}

fn ur5_wrist_centre() -> Model {
    let text = r#"
name = "ur5"
urdf = "ur5_robot.urdf"
tip_link = "tool0"
[control_point]
link = "wrist_3_link"
name = "wrist_centre"
"#;
    parse_robot_toml(text, &robots_dir("ur5-wrist-centre.toml").display().to_string()).unwrap()
}

/// UR5 with the control point at its tool flange, then at the wrist centre (the origin of
/// `wrist_3_link`, where axes 5 and 6 meet): the wrist (q5), elbow (q3) and shoulder loci, with
/// the types the numerical test gives; the factors multiply to det J as the robot file states,
/// `det J = −a2 a3 s3 s5 (a2 c2 + a3 c23 − d5 s234)`.
#[test]
fn ur5_wrist_elbow_and_shoulder() {
    for (model, cp) in [(resolve_robot("ur5").unwrap(), "tool0"), (ur5_wrist_centre(), "wrist_centre")] {
        assert_eq!(model.control_point().name, cp);
        let d = run(&model, 300, 1);
        assert_eq!(d.singularities.len(), 3, "{cp}: {:#?}", d.catalog());
        assert!(d.unidentified.is_empty(), "{cp}");
        let wrist = find(&d, |f| matches!(f.decl.measure, Measure::JointSine { joint: 4, .. }));
        let elbow = find(&d, |f| matches!(f.decl.measure, Measure::JointSine { joint: 2, .. }));
        let shoulder = find(&d, |f| f.locus.joints == [1, 2, 3]);
        assert_eq!([wrist.decl.name.as_str(), elbow.decl.name.as_str(), shoulder.decl.name.as_str()], ["wrist", "elbow", "shoulder"]);
        let locus = fresh_locus(&model, 400, 2);
        for f in [wrist, elbow, shoulder] {
            assert_eq!(f.decl.kind, majority_type(&model, &f.decl, &locus), "{cp} {}", f.decl.name);
        }
        assert_eq!((wrist.decl.kind, wrist.decl.boundary, wrist.decl.associated_joint), (SingularityType::II, false, 3));
        assert_eq!((elbow.decl.kind, elbow.decl.boundary, elbow.decl.associated_joint), (SingularityType::I, true, 2));
        assert_eq!((shoulder.decl.kind, shoulder.decl.boundary, shoulder.decl.associated_joint), (SingularityType::I, true, 0));
        // The wrist's lost direction: the rotation about x4 that cannot be made with the
        // control point held; the shoulder's: translation along y1 (axis 2's direction).
        assert_eq!(
            (wrist.decl.direction, wrist.decl.frame),
            (LostDirection::InFrame([0.0, 0.0, 0.0, 1.0, 0.0, 0.0].into()), FrameId::Link(4))
        );
        assert_eq!(
            (shoulder.decl.direction, shoulder.decl.frame),
            (LostDirection::InFrame([0.0, 1.0, 0.0, 0.0, 0.0, 0.0].into()), FrameId::Link(1))
        );
        // With the control point at the wrist centre the shoulder factor is the wrist centre's
        // x in frame 1; at the flange, the x of wrist_3_link's origin (link frame 6) in frame 1.
        let expect = if cp == "tool0" {
            Measure::LinkPointCoordinate {
                link: FrameId::Link(6),
                point: Default::default(),
                frame: FrameId::Link(1),
                axis: 0,
                offset: 0.0,
                scale: 1.0,
            }
        } else {
            Measure::PointCoordinate { frame: FrameId::Link(1), axis: 0, scale: 1.0 }
        };
        assert_eq!(shoulder.decl.measure, expect, "{cp}");
        check_against_svd(&model, &d, 3);
        // The closed form: s_wrist = sin q5, s_elbow = a3 sin q3, s_shoulder = ±(a2 c2 + a3 c23 − d5 s234),
        // det J = −a2 · s_elbow · s_wrist · s_shoulder up to the sign.
        let (a2, a3, d5) = (0.425, 0.39225, 0.09465);
        for q in fresh(&model, 100, 4) {
            let closed = a2 * q[1].cos() + a3 * (q[1] + q[2]).cos() - d5 * (q[1] + q[2] + q[3]).sin();
            let sh = value(&model, &shoulder.decl, &q);
            // (1e-9: the URDF writes π/2 to ten digits in its joint placements.)
            assert!((sh.abs() - closed.abs()).abs() < 1e-9, "{sh} vs {closed}");
            assert!((value(&model, &elbow.decl, &q) - a3 * q[2].sin()).abs() < 1e-12);
            assert!((value(&model, &wrist.decl, &q) - q[4].sin()).abs() < 1e-12);
            let det = measures(&model, &forward_kinematics(&model, &q)).s;
            let product = a2 * value(&model, &elbow.decl, &q) * value(&model, &wrist.decl, &q) * sh;
            assert!((det.abs() - product.abs()).abs() < 1e-12, "det J {det} vs {product}");
            let closed_det = -a2 * a3 * q[2].sin() * q[4].sin() * closed;
            assert!((det - closed_det).abs() < 1e-9, "det J {det} vs the robot file's closed form {closed_det}");
        }
    }
}

#[test]
fn planar3_reproduces_its_declared_catalog() {
    let arm = load_robot(&robots_dir("planar3.toml")).unwrap();
    let d = run(&arm, 200, 1);
    assert_eq!(d.singularities.len(), 1);
    let (f, b) = (&d.singularities[0].decl, &arm.singularities()[0]);
    assert_eq!((f.name.as_str(), f.associated_joint, f.kind, f.boundary), (b.name.as_str(), b.associated_joint, b.kind, b.boundary));
    // Declared: det J = a1 a2 sin q2; discovered: the length a2 sin q2 (a factor a1 = 0.4 apart).
    assert_eq!(f.measure, Measure::JointSine { joint: 1, offset: 0.0, scale: 0.3 });
    for q in fresh(&arm, 100, 2) {
        assert!((value(&arm, b, &q) - 0.4 * value(&arm, f, &q)).abs() < 1e-12);
    }
    // Declared: the SVD's direction ("fixed in no frame"); discovered: the translation along link
    // 1 that cannot be made with the orientation held, fixed in frame 1.
    assert_eq!((f.direction, f.frame), (LostDirection::InFrame([1.0, 0.0, 0.0, 0.0, 0.0, 0.0].into()), FrameId::Link(1)));
    check_against_svd(&arm, &d, 3);
}

/// Jaco2: whatever the method finds, its loci checked against the SVD at fresh samples.
#[test]
fn jaco2_loci_agree_with_the_svd() {
    let arm = resolve_robot("jaco2").unwrap();
    let d = run(&arm, 300, 1);
    assert_eq!(d.singularities.len(), 3, "{:#?}", d.catalog());
    check_against_svd(&arm, &d, 5);
    let wrist = find(&d, |f| matches!(f.decl.measure, Measure::JointSine { joint: 4, .. }));
    // The control point is 0.16 m past the wrist centre: the lost rotation is about the wrist
    // centre (the origin of link frame 5), a screw fixed in frame 5.
    assert!(matches!(wrist.decl.direction, LostDirection::ScrewInFrame(_)) && wrist.decl.frame == FrameId::Link(5), "{:?}", wrist.decl);
    let locus = fresh_locus(&arm, 400, 6);
    for f in &d.singularities {
        assert_eq!(f.decl.kind, majority_type(&arm, &f.decl, &locus), "{}", f.decl.name);
    }
}

/// Panda (7 joints, 6 task rows): the singular set has codimension 2, so no catalog entry; the
/// loci are reported with their conditions, and the stretched elbow's two conditions
/// (q4 = −0.467, q5 = 0) are singular wherever both hold.
#[test]
fn panda_loci_have_codimension_two() {
    let arm = resolve_robot("panda").unwrap();
    let d = run(&arm, 600, 1);
    assert!(d.singularities.is_empty(), "{:#?}", d.catalog());
    assert!(d.unidentified.len() >= 2 && d.unidentified.iter().all(|u| u.locus.codim == 2));
    let elbow = d.unidentified.iter().find(|u| u.locus.joints == [3, 4]).expect("the stretched elbow");
    assert_eq!(elbow.condition_measures.len(), 2);
    assert!(matches!(elbow.condition_measures[0], Measure::JointSine { joint: 3, offset, .. } if (offset - 0.467002).abs() < 1e-6));
    assert!(matches!(elbow.condition_measures[1], Measure::JointSine { joint: 4, offset, .. } if offset == 0.0));
    let v = elbow.verification.expect("verified");
    assert!(v.regular == 0 && v.singular == v.projected && v.projected > 20, "{v:?}");
    // Fresh samples with both conditions set are singular.
    let b = SampleBox::of(&arm);
    for mut q in fresh(&arm, 50, 7) {
        q[3] = -0.467002423653;
        q[4] = 0.0;
        if b.wrap(&q).is_some() {
            let m = measures(&arm, &forward_kinematics(&arm, &q));
            assert!(m.sigma_min < 1e-9 * m.svd.sigma[0], "{}", m.sigma_min);
        }
    }
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sroc-discover-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A discovered catalog written as a catalog file and included by a robot file gives the same
/// declarations bit for bit; the include's checks name the included file and its keys.
#[test]
fn robot_files_include_discovered_catalogs() {
    let ur5 = resolve_robot("ur5").unwrap();
    let d = run(&ur5, 200, 1);
    let meta = CatalogMeta { robot: Some("ur5".into()), dof: Some(6), control_point: Some("tool0".into()), source: Some("test".into()) };
    let entries: Vec<_> = d.singularities.iter().map(|f| (f.decl.clone(), vec![f.factor.description.clone()])).collect();
    let text = catalog_toml(&["discovered".into()], &meta, &entries);
    assert_eq!(parse_catalog(&text, "c.toml").unwrap().singularities, d.catalog());
    let dir = temp_dir("include");
    std::fs::write(dir.join("ur5.catalog.toml"), &text).unwrap();
    let urdf = robots_dir("ur5_robot.urdf").canonicalize().unwrap();
    let robot = |extra: &str| format!("urdf = {:?}\ntip_link = \"tool0\"\n{extra}\n", urdf.display().to_string());
    std::fs::write(dir.join("ur5.toml"), robot("include = \"ur5.catalog.toml\"")).unwrap();
    let m = load_robot(&dir.join("ur5.toml")).unwrap();
    assert_eq!(m.singularities(), d.catalog());
    // The same through an array, with a file's own singularity first.
    let own = "[[singularities]]\nname = \"own\"\ntype = \"I\"\nthreshold = 0.1\nassociated_joint = 1\nframe = 0\nmeasure = { kind = \"sigma-min\" }\ndirection = { kind = \"svd\" }\n";
    std::fs::write(dir.join("ur5b.toml"), robot(&format!("include = [\"ur5.catalog.toml\"]\n{own}"))).unwrap();
    let m = load_robot(&dir.join("ur5b.toml")).unwrap();
    assert_eq!(m.singularities().len(), 4);
    assert_eq!(m.singularities()[0].name, "own");
    // Errors name the included file and its key.
    let err = |robot_text: String, catalog: &str| {
        std::fs::write(dir.join("bad.catalog.toml"), catalog).unwrap();
        std::fs::write(dir.join("bad.toml"), robot_text).unwrap();
        load_robot(&dir.join("bad.toml")).unwrap_err().to_string()
    };
    let bad = text.replace("dof = 6", "dof = 7");
    let e = err(robot("include = \"bad.catalog.toml\""), &bad);
    assert!(e.contains("bad.catalog.toml (included by") && e.contains("catalog.dof: expected 6"), "{e}");
    let bad = text.replace("control_point = \"tool0\"", "control_point = \"wrist_centre\"");
    let e = err(robot("include = \"bad.catalog.toml\""), &bad);
    assert!(e.contains("catalog.control_point: expected 'tool0'"), "{e}");
    let bad = text.replacen("associated_joint = 3", "associated_joint = 9", 1);
    let e = err(robot(&format!("include = \"bad.catalog.toml\"\n{own}")), &bad);
    assert!(
        e.contains("bad.catalog.toml (included by") && e.contains("singularities[0].associated_joint: expected a joint in 1..=6, got 9"),
        "{e}"
    );
    let e = err(robot("include = \"missing.toml\""), "");
    assert!(e.contains(": include: expected a readable catalog file"), "{e}");
    let e = err(robot("include = \"bad.catalog.toml\""), &format!("{text}\nrobot = 1\n"));
    assert!(e.contains("bad.catalog.toml (included by"), "{e}");
    let e = err(robot(&format!("include = [\"ur5.catalog.toml\", \"ur5.catalog.toml\"]\n{own}")), "");
    assert!(e.contains("singularities[0].name"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

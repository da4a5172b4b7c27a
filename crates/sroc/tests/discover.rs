//! `sroc::discover` on the built-in robots: the PUMA 560's catalog (elbow, head, wrist) and
//! the planar arm's are found again from the kinematics alone. Small sample counts and fixed
//! seeds keep each test to well under a second in release builds.

use sroc::discover::{converge, discover, DiscoverError, DiscoverOptions, Discovery, Found, LocusPoint, SampleBox, Sequential, SplitMix64};
use sroc::kinematics::forward_kinematics;
use sroc::model::{robots, FrameId, LostDirection, Measure, Model, SingularityDecl, SingularityType};
use sroc::singularity::{direction_base, measure_value, measures};
use sroc::JVec;

fn run(model: &Model, samples: usize, seed: u64) -> Discovery {
    discover(model, &DiscoverOptions { samples, seed, ..Default::default() }, &Sequential).unwrap()
}

/// `n` fresh random configurations of the sampled box.
fn fresh(model: &Model, n: usize, seed: u64) -> Vec<JVec> {
    let b = SampleBox::of(model);
    let mut rng = SplitMix64::new(seed);
    (0..n).map(|_| b.sample(&mut rng)).collect()
}

/// Fresh locus points: fresh samples converged onto `σ_min = 0`.
fn fresh_locus(model: &Model, n: usize, seed: u64) -> Vec<LocusPoint> {
    let b = SampleBox::of(model);
    fresh(model, n, seed).iter().filter_map(|q| converge(model, &b, q, 60).point).collect()
}

fn value(model: &Model, d: &SingularityDecl, q: &JVec) -> f64 {
    measure_value(model, &forward_kinematics(model, q), d)
}

/// `max |s_a − σ s_b|` over `qs` for the sign `σ = ±1` that fits: the sign of a factor is a
/// convention (regions `|s| ≤ s0`, the remembered side and the turning sense are all invariant
/// under `s → −s`).
fn diff_up_to_sign(model: &Model, a: &SingularityDecl, b: &SingularityDecl, qs: &[JVec]) -> f64 {
    [1.0, -1.0]
        .iter()
        .map(|sign| qs.iter().map(|q| (value(model, a, q) - sign * value(model, b, q)).abs()).fold(0.0, f64::max))
        .fold(f64::INFINITY, f64::min)
}

fn find(d: &Discovery, f: impl Fn(&Found) -> bool) -> &Found {
    d.singularities.iter().find(|x| f(x)).unwrap_or_else(|| panic!("not found in {:#?}", d.catalog()))
}

fn same_direction(a: &LostDirection, b: &LostDirection) -> bool {
    match (a, b) {
        (LostDirection::InFrame(x), LostDirection::InFrame(y)) => (x - y).norm() < 1e-9 || (x + y).norm() < 1e-9,
        _ => a == b,
    }
}

#[test]
fn puma560_reproduces_the_builtin_catalog() {
    let p = robots::puma560();
    let d = run(&p, 400, 1);
    assert_eq!(d.singularities.len(), 3, "{:#?}", d.catalog());
    assert!(d.unidentified.is_empty() && d.unexplained == 0);
    let builtin = p.singularities();
    let by_name = |n: &str| builtin.iter().find(|b| b.name == n).unwrap();
    let elbow = find(&d, |f| matches!(f.decl.measure, Measure::JointSine { joint: 2, .. }));
    let head = find(&d, |f| matches!(f.decl.measure, Measure::PointCoordinate { frame: FrameId::Link(1), axis: 0, .. }));
    let wrist = find(&d, |f| matches!(f.decl.measure, Measure::JointSine { joint: 4, .. }));
    // The discovered names: elbow, shoulder (the paper's and the built-in catalog's "head"), wrist.
    assert_eq!([elbow.decl.name.as_str(), head.decl.name.as_str(), wrist.decl.name.as_str()], ["elbow", "shoulder", "wrist"]);
    let qs = fresh(&p, 500, 77);
    let locus = fresh_locus(&p, 300, 78);
    for (found, name) in [(elbow, "elbow"), (head, "head"), (wrist, "wrist")] {
        let b = by_name(name);
        let f = &found.decl;
        // The same factor (up to its sign), to 1e-9, at fresh random configurations …
        let dv = diff_up_to_sign(&p, f, b, &qs);
        assert!(dv < 1e-9, "{name}: factor differs by {dv:.2e}: {:?} vs {:?}", f.measure, b.measure);
        // … and vanishing to 1e-9 at fresh points of the built-in locus.
        let on: Vec<&LocusPoint> = locus.iter().filter(|l| value(&p, b, &l.q).abs() < 1e-10).collect();
        assert!(on.len() > 20, "{name}: {} fresh locus points", on.len());
        let worst = on.iter().map(|l| value(&p, f, &l.q).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: discovered factor {worst:.2e} on the built-in locus");
        assert_eq!((f.frame, f.associated_joint, f.kind, f.boundary), (b.frame, b.associated_joint, b.kind, b.boundary), "{name}");
        assert!(same_direction(&f.direction, &b.direction), "{name}: {:?} vs {:?}", f.direction, b.direction);
        // The fit and its verification.
        assert!(found.factor.residual < 1e-8, "{name}: residual {}", found.factor.residual);
        let v = found.factor.verification;
        assert!(v.regular == 0 && v.singular == v.projected && v.projected > 100, "{name}: {v:?}");
        assert!(found.direction.exact, "{name}");
        assert!(found.decl.threshold > 0.0 && found.decl.threshold < 0.2, "{name}: {}", found.decl.threshold);
    }
    // Type evidence: the wrist's null motion never leaves the locus; the elbow's and the head's do.
    assert!(wrist.kind.escape.2 < 1e-6 && wrist.kind.votes.0 == 0);
    assert!(elbow.kind.escape.1 > 0.1 && head.kind.escape.1 > 0.05);
    assert_eq!(d.coverage.explained, d.coverage.points);
}

#[test]
fn puma_without_shoulder_offset_has_the_papers_type_ii_head_lock() {
    use sroc::model::{Dh, DhConvention, JointSpec, ModelBuilder};
    use std::f64::consts::FRAC_PI_2;
    let alpha = [0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2];
    let a = [0.0, 0.0, 0.4318, -0.0203, 0.0, 0.0];
    let dh = [0.0, 0.0934, -0.0934, 0.4331, 0.0, 0.0];
    let mut b = ModelBuilder::new("puma-no-offset");
    for i in 0..6 {
        b = b.joint(JointSpec::revolute(DhConvention::Modified, Dh { a: a[i], alpha: alpha[i], d: dh[i], theta: 0.0 }));
    }
    let p = b.control_point("wc", FrameId::Link(6), sroc::spatial::Iso3::identity()).build().unwrap();
    let d = run(&p, 400, 2);
    let head = find(&d, |f| matches!(f.decl.measure, Measure::PointCoordinate { frame: FrameId::Link(1), axis: 0, .. }));
    assert_eq!((head.decl.kind, head.decl.associated_joint), (SingularityType::II, 0), "{:?}", head.kind);
    assert_eq!(d.singularities.len(), 3);
}

#[test]
fn planar2_reproduces_its_declared_catalog() {
    let arm = robots::planar2();
    let d = run(&arm, 200, 1);
    assert_eq!(d.singularities.len(), 1);
    let f = &d.singularities[0].decl;
    let b = &arm.singularities()[0];
    assert_eq!(f.name, b.name);
    // Same locus q2 = 0, π; the declared factor is det J = a1 a2 sin q2, the discovered one the
    // length a2 sin q2 (the tip's distance from link 1's line): they differ by the constant a1.
    let Measure::JointSine { joint: 1, offset, scale } = f.measure else { panic!("{:?}", f.measure) };
    assert_eq!(offset, 0.0);
    assert!((scale - 0.4).abs() < 1e-12, "{scale}");
    for q in fresh(&arm, 200, 5) {
        assert!((value(&arm, b, &q) - 0.5 * value(&arm, f, &q)).abs() < 1e-12);
    }
    assert_eq!((f.associated_joint, f.kind, f.boundary), (b.associated_joint, b.kind, b.boundary));
    // The declared direction points from the base to the tip; the discovered one is x1 fixed in
    // frame 1 (along link 1): the same on the locus.
    assert!(matches!(f.direction, LostDirection::InFrame(_)) && f.frame == FrameId::Link(1), "{:?}", f.direction);
    for l in fresh_locus(&arm, 100, 6) {
        let kin = forward_kinematics(&arm, &l.q);
        let c = direction_base(&arm, &kin, f).dot(&direction_base(&arm, &kin, b)).abs();
        assert!(c > 1.0 - 1e-9, "{c} at {:?}", l.q);
    }
}

#[test]
fn discovery_is_reproducible_and_the_threshold_can_be_given() {
    let p = robots::puma560();
    let a = run(&p, 120, 9);
    let b = run(&p, 120, 9);
    assert_eq!(a.catalog(), b.catalog());
    let o = DiscoverOptions { samples: 120, seed: 9, thresholds: vec![("wrist".into(), 0.1)], ..Default::default() };
    let c = discover(&p, &o, &Sequential).unwrap();
    let w = c.singularities.iter().find(|f| f.decl.name == "wrist").unwrap();
    assert!(w.threshold.overridden && w.decl.threshold == 0.1 && w.threshold.rule_value > 0.0);
    let o = DiscoverOptions { samples: 120, thresholds: vec![("head".into(), 0.1)], ..Default::default() };
    let e = discover(&p, &o, &Sequential).unwrap_err();
    assert!(matches!(&e, DiscoverError::UnknownName { name, found } if name == "head" && found == "elbow, shoulder, wrist"), "{e}");
    let o = DiscoverOptions { threshold_fraction: 1.5, ..Default::default() };
    assert_eq!(discover(&p, &o, &Sequential).unwrap_err().to_string(), "threshold_fraction: expected a fraction in (0, 1), got 1.5");
}

#[test]
fn converged_points_are_singular_and_their_normal_matches_the_factor() {
    let p = robots::puma560();
    for l in fresh_locus(&p, 50, 11) {
        let m = measures(&p, &forward_kinematics(&p, &l.q));
        assert!(m.sigma_min < 1e-12 * m.svd.sigma[0]);
        assert_eq!(l.codim, 1);
        let joints = l.joints();
        assert!(joints == [2] || joints == [1, 2] || joints == [4], "{joints:?}");
    }
}

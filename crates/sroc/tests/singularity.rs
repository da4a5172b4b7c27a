//! Singularity identification on the PUMA 560 and the planar arm (docs/algorithm.md §1).

use sroc::kinematics::*;
use sroc::model::{robots, SingularityType};
use sroc::singularity::*;
use sroc::spatial::{Mat3, Vec6};

mod common;
use common::lcg;

fn index(model: &sroc::Model, name: &str) -> usize {
    model.singularities().iter().position(|s| s.name == name).unwrap()
}

/// Eq. 18: det J = det J11 · det J22 = −a2 · s_elbow · s_head · s_wrist at random q, for both
/// the generic measure and the catalog's factors.
#[test]
fn catalog_factors_multiply_to_det_j() {
    let p = robots::puma560();
    let mut seed = 11;
    for _ in 0..200 {
        let q = p.joint_vector("q", &(0..6).map(|_| 3.0 * lcg(&mut seed)).collect::<Vec<_>>()).unwrap();
        let kin = forward_kinematics(&p, &q);
        let m = measures(&p, &kin);
        let st = region_state(&p, &kin);
        let prod: f64 = -0.4318 * st.entries().iter().map(|e| e.value).product::<f64>();
        assert!((m.s - prod).abs() < 1e-12, "det J {} vs product {prod}", m.s);
        // Yoshikawa manipulability = |det J| for a square task, and σ_min · cond = σ_max.
        assert!((m.manipulability - m.s.abs()).abs() < 1e-12);
        assert!((m.sigma_min * m.condition - m.svd.sigma[0]).abs() < 1e-9 * m.svd.sigma[0]);
        // SVD reconstructs J.
        let u = m.svd.u;
        let s = nalgebra::Matrix6::from_diagonal(&m.svd.sigma);
        let v = m.svd.v.fixed_view::<6, 6>(0, 0).into_owned();
        let j = m.task.j.fixed_view::<6, 6>(0, 0).into_owned();
        assert!((u * s * v.transpose() - j).norm() < 1e-12);
        assert!((u.transpose() * u - nalgebra::Matrix6::identity()).norm() < 1e-12);
    }
}

#[test]
fn elbow_lock_at_92_68_degrees() {
    let p = robots::puma560();
    let e = &p.singularities()[index(&p, "elbow")];
    // Bisect the elbow factor in θ3 ∈ [80°, 100°].
    let at = |t3: f64| {
        let q = p.joint_vector("q", &[0.2, -0.5, t3, 0.3, 0.8, 0.1]).unwrap();
        measure_value(&p, &forward_kinematics(&p, &q), e)
    };
    let (mut lo, mut hi) = (80f64.to_radians(), 100f64.to_radians());
    assert!(at(lo).signum() != at(hi).signum());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if at(mid).signum() == at(lo).signum() {
            lo = mid
        } else {
            hi = mid
        }
    }
    let deg = lo.to_degrees();
    assert!((deg - 92.68).abs() < 0.005, "elbow lock at {deg}°");
    let q = p.joint_vector("q", &[0.2, -0.5, lo, 0.3, 0.8, 0.1]).unwrap();
    let m = measures(&p, &forward_kinematics(&p, &q));
    assert_eq!(m.svd.rank_loss(1e-9), 1);
    assert!(m.s.abs() < 1e-12);
}

#[test]
fn at_zero_only_the_wrist_is_active_about_base_x() {
    let p = robots::puma560();
    let kin = forward_kinematics(&p, &p.pose("qz").unwrap());
    let st = region_state(&p, &kin);
    for e in st.entries() {
        let name = &p.singularities()[e.index].name;
        assert_eq!(e.active, name == "wrist", "{name} active = {}", e.active);
    }
    let w = st.entries()[index(&p, "wrist")].direction_base;
    assert!((w.abs() - Vec6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0)).norm() < 1e-12, "wrist direction {w}");
}

#[test]
fn head_direction_is_translation_along_y1() {
    let p = robots::puma560();
    let h = &p.singularities()[index(&p, "head")];
    let mut seed = 5;
    for _ in 0..20 {
        let q = p.joint_vector("q", &(0..6).map(|_| 3.0 * lcg(&mut seed)).collect::<Vec<_>>()).unwrap();
        let kin = forward_kinematics(&p, &q);
        let (r1, _): (Mat3, _) = kin.frame(&p, sroc::model::FrameId::Link(1));
        let d = direction_base(&p, &kin, h);
        let y1 = r1.column(1);
        assert!((d.fixed_rows::<3>(0) - y1).norm() < 1e-12 && d.fixed_rows::<3>(3).norm() == 0.0);
    }
}

/// Exact single singularities of each kind for the PUMA: `[q]` with the factor zero.
/// The three single exact singularities of the PUMA (see `common`).
fn exact_singular_configs() -> Vec<(&'static str, [f64; 6])> {
    common::puma_exact_singularities().into_iter().take(3).collect()
}

#[test]
fn svd_and_catalog_agree_at_exact_singularities_and_collapse_restores_rank() {
    let p = robots::puma560();
    for (name, qv) in exact_singular_configs() {
        let q = p.joint_vector("q", &qv).unwrap();
        let kin = forward_kinematics(&p, &q);
        let m = measures(&p, &kin);
        let st = region_state(&p, &kin);
        let active: Vec<&str> =
            st.entries().iter().filter(|e| e.value.abs() < 1e-9).map(|e| p.singularities()[e.index].name.as_str()).collect();
        assert_eq!(active, [name], "exactly {name} should vanish");
        assert_eq!(m.svd.rank_loss(1e-9), 1, "{name}: SVD rank loss");
        let (dirs, count) = m.degenerate_directions(1e-9);
        assert_eq!(count, 1);
        // Removing the catalog direction leaves a full-rank 5-row task: its direction has a
        // substantial component along the SVD's left null vector.
        let d = st.entries()[index(&p, name)].direction_base;
        let overlap = d.dot(&dirs[0]).abs();
        assert!(overlap > 0.5, "{name}: catalog direction {d} vs SVD {}", dirs[0]);
        if name != "wrist" {
            // Translational lost directions are exact.
            assert!(overlap > 1.0 - 1e-9, "{name}: overlap {overlap}");
        }
        // Null motions produce no task motion.
        let (null, nc) = m.null_motions(1e-9);
        assert_eq!(nc, 1);
        assert!((m.task.j * null[0]).norm() < 1e-9);
    }
}

#[test]
fn numerical_classification_agrees_with_catalog_types() {
    let p = robots::puma560();
    for (name, qv) in exact_singular_configs() {
        let q = p.joint_vector("q", &qv).unwrap();
        let d = &p.singularities()[index(&p, name)];
        let c = classify(&p, &q, d, 1e-9);
        assert_eq!(c.kind, d.kind, "{name}: escape rate {} turn rate {}", c.escape_rate, c.turn_rate);
        if c.kind == SingularityType::II {
            assert!(c.escape_rate < 1e-6, "{name}: null motion must stay on the manifold");
            assert!(c.turn_rate > 1e-3, "{name}: null motion must turn the lost direction, {}", c.turn_rate);
        } else {
            assert!(c.escape_rate > 0.1, "{name}: escape rate {}", c.escape_rate);
        }
    }
    // The paper's type II head lock holds for a PUMA without shoulder offset (d2 + d3 = 0).
    let p0 = puma_without_shoulder_offset();
    let (_, qv) = exact_singular_configs()[1];
    let c = classify(&p0, &p0.joint_vector("q", &qv).unwrap(), &p0.singularities()[index(&p0, "head")], 1e-9);
    assert_eq!(c.kind, SingularityType::II, "{c:?}");
    assert!(c.turn_rate > 0.1);
    // Planar arm, stretched: type I.
    let a = robots::planar2();
    let c = classify(&a, &a.pose("zero").unwrap(), &a.singularities()[0], 1e-9);
    assert_eq!(c.kind, SingularityType::I);
}

#[test]
fn double_singularity_reports_both() {
    let p = robots::puma560();
    let (_, head) = exact_singular_configs()[1];
    let mut qv = head;
    qv[4] = 0.0; // and wrist lock
    let kin = forward_kinematics(&p, &p.joint_vector("q", &qv).unwrap());
    let st = region_state(&p, &kin);
    let active: Vec<&str> = st.entries().iter().filter(|e| e.active).map(|e| p.singularities()[e.index].name.as_str()).collect();
    assert_eq!(active, ["head", "wrist"]);
    // Both factors vanish (det J = 0), yet J loses only one rank here: J = [[J11, 0], [J21, J22]]
    // with rank J11 = rank J22 = 2 can still have rank 5.
    assert!(measures(&p, &kin).s.abs() < 1e-12);
    assert_eq!(measures(&p, &kin).svd.rank_loss(1e-9), 1);
}

#[test]
fn planar_arm_generic_measures() {
    let a = robots::planar2();
    let q = a.joint_vector("q", &[0.3, 1.2]).unwrap();
    let m = measures(&a, &forward_kinematics(&a, &q));
    assert_eq!(m.task.m, 2);
    assert!((m.s - 0.5 * 0.4 * 1.2f64.sin()).abs() < 1e-12, "det J = a1 a2 sin q2, got {}", m.s);
    let st = region_state(&a, &forward_kinematics(&a, &q));
    assert!((st.entries()[0].value - m.s).abs() < 1e-12);
}

fn puma_without_shoulder_offset() -> sroc::Model {
    use sroc::model::*;
    use std::f64::consts::FRAC_PI_2;
    let alpha = [0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2];
    let a = [0.0, 0.0, 0.4318, -0.0203, 0.0, 0.0];
    let d = [0.0, 0.0934, -0.0934, 0.4331, 0.0, 0.0];
    let mut b = ModelBuilder::new("puma-no-offset");
    for i in 0..6 {
        b = b.joint(JointSpec::revolute(DhConvention::Modified, Dh { a: a[i], alpha: alpha[i], d: d[i], theta: 0.0 }));
    }
    for s in robots::puma560_singularities(a[3], d[3]) {
        b = b.singularity(s);
    }
    b.control_point("wc", FrameId::Link(6), sroc::spatial::Iso3::identity()).build().unwrap()
}

/// The closed-form smallest left singular vector of a `3 × n` block (`linalg::
/// smallest_left_singular_3`, behind the PUMA elbow's lost direction) against the one-sided
/// Jacobi SVD, on random blocks whose smallest singular value is scaled down to 1, 10⁻³, 10⁻⁶
/// and 0 of the largest, and two whose two smallest are equal (where it must decline).
#[test]
fn closed_form_smallest_left_singular_vector_is_the_jacobi_one() {
    use sroc::linalg::{left_singular, smallest_left_singular_3, svd};
    use sroc::spatial::{Jac, MAX_DOF};
    let mut seed = 5;
    let mut checked = 0;
    for trial in 0..400 {
        let n = 3 + trial % 4; // 3..=6 columns
        let mut j = Jac::zeros();
        for r in 0..3 {
            for c in 0..n {
                j[(r, c)] = lcg(&mut seed);
            }
        }
        // Rebuild with a chosen smallest singular value: U diag(σ) Vᵀ.
        let s = svd(&j, 3, n);
        let shrink = [1.0, 1e-3, 1e-6, 0.0][trial % 4];
        let mut rebuilt = Jac::zeros();
        for k in 0..3 {
            let sigma = if k == 2 { s.sigma[2] * shrink } else { s.sigma[k] };
            for r in 0..3 {
                for c in 0..n {
                    rebuilt[(r, c)] += s.u[(r, k)] * sigma * s.v[(c, k)];
                }
            }
        }
        let block: nalgebra::SMatrix<f64, 3, MAX_DOF> = rebuilt.fixed_rows::<3>(0).into_owned();
        let (u, sigma) = left_singular(&rebuilt, 3, n);
        let reference = nalgebra::Vector3::new(u[(0, 2)], u[(1, 2)], u[(2, 2)]);
        let gap = (sigma[1] * sigma[1] - sigma[2] * sigma[2]) / (sigma[0] * sigma[0]);
        match smallest_left_singular_3(&block, n) {
            Some(x) => {
                // Error bound of the closed form: ε λ₁² / ((λ₁ − λ₃)(λ₂ − λ₃)).
                let tol = 1e-13 / gap;
                assert!((x.norm() - 1.0).abs() < 1e-14, "trial {trial}: not unit");
                assert!(1.0 - x.dot(&reference).abs() < tol, "trial {trial}: {x:?} vs {reference:?} (gap {gap:e})");
                assert!((block.transpose() * x).norm() <= sigma[2] + 1e-13 * sigma[0], "trial {trial}: not the smallest");
                let big = x.iter().copied().fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
                assert!(big > 0.0, "trial {trial}: sign convention");
                checked += 1;
            }
            None => assert!(gap < 1e-5, "trial {trial}: declined at gap {gap:e}"),
        }
    }
    assert!(checked >= 390, "only {checked} of 400 checked");
    // Two equal smallest singular values (rank one): the direction is ill-determined, declined.
    let mut j = Jac::zeros();
    for c in 0..3 {
        j[(0, c)] = 0.3 + c as f64;
    }
    assert!(smallest_left_singular_3(&j.fixed_rows::<3>(0).into_owned(), 3).is_none());
    assert!(smallest_left_singular_3(&Jac::zeros().fixed_rows::<3>(0).into_owned(), 3).is_none());
}

/// The PUMA elbow's lost direction (a `LinearBlock`) is the smallest left singular vector of the
/// linear block of joints 1–3 (Jacobi SVD), up to sign, around the elbow lock and away from it.
#[test]
fn puma_elbow_direction_is_the_smallest_left_singular_vector_of_the_linear_block() {
    use sroc::linalg::left_singular;
    use sroc::spatial::Jac;
    let p = robots::puma560();
    let k = index(&p, "elbow");
    let decl = &p.singularities()[k];
    let (_, exact) = common::puma_exact_singularities().into_iter().find(|(n, _)| *n == "elbow").unwrap();
    let mut seed = 3;
    for trial in 0..100 {
        let mut q = exact;
        for (i, x) in q.iter_mut().enumerate() {
            *x += if trial < 50 { 1e-3 } else { 1.0 } * lcg(&mut seed) * if i == 2 { 0.1 } else { 1.0 };
        }
        let q = p.joint_vector("q", &q).unwrap();
        let kin = forward_kinematics(&p, &q);
        let d = direction_base(&p, &kin, decl);
        let full = jacobian(&p, &kin, &Point::control_point(&p), Expressed::Base);
        let mut b = Jac::zeros();
        b.fixed_rows_mut::<3>(0).copy_from(&full.fixed_rows::<3>(0));
        let (u, _) = left_singular(&b, 3, 3);
        let dot = d[0] * u[(0, 2)] + d[1] * u[(1, 2)] + d[2] * u[(2, 2)];
        assert!(1.0 - dot.abs() < 1e-12, "trial {trial}: {d:?} vs column 2 of U (dot {dot})");
        assert!(d.fixed_rows::<3>(3).norm() == 0.0);
    }
}

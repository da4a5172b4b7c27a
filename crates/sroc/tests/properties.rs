//! Properties that could fail: published test vectors, identities of the equations of motion,
//! energy balance, and the paper's eq. 18.

use sroc::dynamics::*;
use sroc::kinematics::*;
use sroc::model::{robots, Model};
use sroc::spatial::{JVec, Mat6};

mod common;
use common::lcg;

fn random(model: &Model, seed: &mut u64, scale: f64) -> JVec {
    let v: Vec<f64> = (0..model.dof()).map(|_| scale * lcg(seed)).collect();
    model.joint_vector("v", &v).unwrap()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol, "{what}[{i}]: {x} vs {y} (tol {tol})");
    }
}

/// roboticstoolbox-python `tests/test_DHRobot.py` (docs/puma560.md §3.1), at `qn`, decimal = 4.
#[test]
fn rtb_documented_test_vectors_puma560_std() {
    let p = robots::puma560_std();
    let qn = p.pose("qn").unwrap();
    let g = gravity_torque(&p, &qn);
    close(&g.as_slice()[..6], &[0.0, 31.6399, 6.0351, 0.0, 0.0283, 0.0], 1e-4, "gravload(qn)");
    let m = crba(&p, &qn);
    let expected = [
        [3.6594, -0.4044, 0.1006, -0.0025, 0.0000, -0.0000],
        [-0.4044, 4.4137, 0.3509, 0.0000, 0.0024, 0.0000],
        [0.1006, 0.3509, 0.9378, 0.0000, 0.0015, 0.0000],
        [-0.0025, 0.0, 0.0, 0.1925, 0.0, 0.0],
        [0.0, 0.0024, 0.0015, 0.0, 0.1713, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.1941],
    ];
    for (i, row) in expected.iter().enumerate() {
        close(&(0..6).map(|j| m[(i, j)]).collect::<Vec<_>>(), row, 1e-4, &format!("inertia(qn) row {i}"));
    }
    // coriolis(qn, qd) matrix C: our b = C qd.
    let c = [
        [-0.1735, -2.0494, -0.1178, -0.0002, -0.0045, 0.0001],
        [0.6274, 1.1572, 1.9287, -0.0015, -0.0003, -0.0000],
        [-0.3608, -0.7734, -0.0018, -0.0009, -0.0064, -0.0000],
        [0.0011, 0.0005, -0.0001, 0.0002, 0.0002, -0.0001],
        [-0.0002, 0.0028, 0.0046, -0.0002, -0.0000, -0.0000],
        [0.0001, 0.0000, 0.0000, 0.0000, 0.0000, 0.0],
    ];
    let qd = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0];
    let b = coriolis_torque(&p, &qn, &p.joint_vector("qd", &qd).unwrap());
    for i in 0..6 {
        let cq: f64 = (0..6).map(|j| c[i][j] * qd[j]).sum();
        // C is published to 4 decimals: the product carries up to 6 × 3 × 0.5e-4 of rounding.
        assert!((b[i] - cq).abs() < 1e-3, "coriolis(qn) row {i}: {} vs {cq}", b[i]);
    }
    // itorque(qn, [1,2,3,1,2,3]) = M qdd.
    let it = rnea(&p, &qn, &JVec::zeros(), &p.joint_vector("qdd", &qd).unwrap()) - gravity_torque(&p, &qn);
    close(&it.as_slice()[..6], &[3.1500, 9.4805, 3.6189, 0.1901, 0.3519, 0.5823], 1e-4, "itorque(qn)");
}

/// AKB model figures of docs/puma560.md §3.3 (computed there with an independent re-implementation).
#[test]
fn akb_reference_figures() {
    let p = robots::puma560();
    let qr = p.pose("qr").unwrap();
    let g = gravity_torque(&p, &qr);
    close(&g.as_slice()[..6], &[0.0, -0.7752, 0.2489, 0.0, 0.0, 0.0], 1e-4, "gravload(qr)");
    let one = p.joint_vector("o", &[1.0; 6]).unwrap();
    let t = rnea(&p, &p.pose("qz").unwrap(), &one, &one);
    close(&t.as_slice()[..6], &[6.1461, -29.2222, 0.8640, 0.2057, 0.1828, 0.2059], 1e-4, "rne(qz,1,1)");
    let kin = forward_kinematics(&p, &p.pose("qstretch").unwrap());
    let tcp = kin.pose(&p, &Point::control_point(&p));
    close(tcp.translation.vector.as_slice(), &[0.8649, 0.1501, 0.0203], 1e-4, "fkine(qstretch)");
}

#[test]
fn rnea_equals_mass_matrix_plus_bias_and_mass_matrix_is_spd() {
    let mut seed = 7;
    for m in [robots::puma560(), robots::puma560_std(), robots::planar2()] {
        for _ in 0..50 {
            let (q, qd, qdd) = (random(&m, &mut seed, 3.0), random(&m, &mut seed, 2.0), random(&m, &mut seed, 5.0));
            let a = crba(&m, &q);
            let lhs = rnea(&m, &q, &qd, &qdd);
            let rhs = a * qdd + coriolis_torque(&m, &q, &qd) + gravity_torque(&m, &q);
            assert!((lhs - rhs).norm() < 1e-11 * (1.0 + lhs.norm()), "{}", m.name());
            assert!((a - a.transpose()).norm() < 1e-14);
            let eig = a.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{}: A not positive definite", m.name());
            // Kinetic energy from CRBA equals ½ q̇ᵀ A q̇ computed by RNEA columns.
            let mut col = JVec::zeros();
            for i in 0..m.dof() {
                col[i] = 1.0;
                let ai = rnea(&m, &q, &JVec::zeros(), &col) - gravity_torque(&m, &q);
                col[i] = 0.0;
                assert!((ai - a.column(i)).norm() < 1e-11, "CRBA column {i} vs RNEA");
            }
            // b(q, q̇) is quadratic in q̇.
            let b1 = coriolis_torque(&m, &q, &qd);
            let b2 = coriolis_torque(&m, &q, &(qd * 2.0));
            assert!((b2 - b1 * 4.0).norm() < 1e-10 * (1.0 + b2.norm()));
        }
    }
}

/// Energy balance `dE/dt = q̇ᵀ τ` (no friction on the AKB PUMA): integrate the forward dynamics
/// with RK4 at 0.1 ms under a constant torque, and compare `E(t) − E(0)` with `∫ q̇ᵀ τ dt`.
#[test]
fn energy_balance_along_a_simulated_trajectory() {
    let m = robots::puma560();
    let mut seed = 99;
    let (mut q, mut qd) = (random(&m, &mut seed, 1.5), random(&m, &mut seed, 1.0));
    let tau = random(&m, &mut seed, 5.0);
    let energy = |q: &JVec, qd: &JVec| kinetic_energy(&m, q, qd) + potential_energy(&m, q);
    let f = |q: &JVec, qd: &JVec| forward_dynamics(&m, q, qd, &tau).unwrap();
    let e0 = energy(&q, &qd);
    let (h, steps) = (1e-4, 2000);
    let mut work = 0.0;
    let mut power_prev = qd.dot(&tau);
    for _ in 0..steps {
        let k1 = (qd, f(&q, &qd));
        let k2 = (qd + k1.1 * (h / 2.0), f(&(q + k1.0 * (h / 2.0)), &(qd + k1.1 * (h / 2.0))));
        let k3 = (qd + k2.1 * (h / 2.0), f(&(q + k2.0 * (h / 2.0)), &(qd + k2.1 * (h / 2.0))));
        let k4 = (qd + k3.1 * h, f(&(q + k3.0 * h), &(qd + k3.1 * h)));
        q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0);
        qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (h / 6.0);
        let power = qd.dot(&tau);
        work += 0.5 * (power + power_prev) * h; // trapezoid: O(h²) error
        power_prev = power;
    }
    let de = energy(&q, &qd) - e0;
    assert!(de.abs() > 0.1, "the test must exercise a real energy change, got {de}");
    assert!((de - work).abs() < 1e-6 * (1.0 + work.abs()), "ΔE = {de}, ∫q̇ᵀτ = {work}");
}

/// Paper eq. 18 (docs/algorithm.md §1): at the PUMA wrist centre `det J = det J11 · det J22` with
/// `det J11 = −a2 (d4 c3 − a3 s3)(d4 s23 + a2 c2 + a3 c23)` and `det J22 = −s5`.
#[test]
fn puma_det_j_factorises_as_eq_18() {
    let m = robots::puma560();
    let (a2, a3, d4) = (0.4318, -0.0203, 0.4331);
    let mut seed = 3;
    for _ in 0..200 {
        let q = random(&m, &mut seed, 3.2);
        let kin = forward_kinematics(&m, &q);
        let j = jacobian(&m, &kin, &Point::control_point(&m), Expressed::Base);
        let det = Mat6::from_fn(|r, c| j[(r, c)]).determinant();
        let (s3, c3, s5) = (q[2].sin(), q[2].cos(), q[4].sin());
        let (c2, s23, c23) = (q[1].cos(), (q[1] + q[2]).sin(), (q[1] + q[2]).cos());
        let j11 = -a2 * (d4 * c3 - a3 * s3) * (d4 * s23 + a2 * c2 + a3 * c23);
        assert!((det - j11 * -s5).abs() < 1e-12, "det J = {det}, eq. 18 = {}", j11 * -s5);
    }
}

/// The RK4 stages' forward dynamics by angle addition (`ForwardDynamics::eval_shifted`): at the
/// configuration itself (`eval_at`) and for offsets beyond the series' range (a direct sine and
/// cosine of `q + δ`) bit for bit `eval`; for the small offsets of an integrator's stages
/// (`|δ| ≤ 2⁻⁷`) `eval` at `q + δ` to rounding.
#[test]
fn shifted_forward_dynamics_is_the_direct_one() {
    let mut seed = 31u64;
    for m in [robots::puma560(), robots::puma560_std(), robots::planar2()] {
        let fd = ForwardDynamics::new(&m);
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let (q, qd, tau) = (random(&m, &mut seed, 3.0), random(&m, &mut seed, 2.0), random(&m, &mut seed, 20.0));
            let at = fd.angles(&q);
            assert_eq!(fd.eval_at(&at, &qd, &tau), fd.eval(&q, &qd, &tau));
            // Every offset past 2⁻⁷: the direct path.
            let far = random(&m, &mut seed, 1.0).map(|x| x.signum() * (0.01 + 0.3 * x.abs()));
            assert_eq!(fd.eval_shifted(&at, &far, &qd, &tau), fd.eval(&(q + far), &qd, &tau));
            // Stage offsets: the series.
            let near = random(&m, &mut seed, 0.0078);
            let (a, b) = (fd.eval_shifted(&at, &near, &qd, &tau).unwrap(), fd.eval(&(q + near), &qd, &tau).unwrap());
            worst = worst.max((a - b).amax() / (1.0 + b.amax()));
        }
        assert!(worst < 1e-14, "{}: shifted forward dynamics off by {worst:e} (relative)", m.name());
    }
}

//! Property test: kernels and every controller tick accept any finite state without panicking,
//! and never return a non-finite command (they report instead).

use proptest::prelude::*;
use sroc::control::{by_name, names, JointState, TaskReference};
use sroc::dynamics::{aba, crba, forward_dynamics, rnea};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::robots;
use sroc::singularity::{measures, region_state};
use sroc::spatial::{Vec3, Vec6};

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]
    #[test]
    fn finite_inputs_never_panic_or_return_nan(
        q in proptest::collection::vec(-1e3f64..1e3, 6),
        qd in proptest::collection::vec(-1e2f64..1e2, 6),
        dp in proptest::collection::vec(-10f64..10.0, 3),
        tw in proptest::collection::vec(-10f64..10.0, 6),
        snap in 0usize..4,
        limited in proptest::bool::ANY,
    ) {
        // The standard-DH PUMA carries position limits: states far outside them exercise the
        // joint-limit bounds.
        let p = if limited { robots::puma560_std() } else { robots::puma560() };
        let mut q = q;
        // Sometimes land exactly on a singularity (wrist lock, stretched elbow).
        match snap {
            1 => q[4] = 0.0,
            2 => { q[4] = 0.0; q[2] = -(-0.0203f64).atan2(0.4331) + std::f64::consts::FRAC_PI_2; }
            _ => {}
        }
        let q = p.joint_vector("q", &q).unwrap();
        let qd = p.joint_vector("qd", &qd).unwrap();
        let kin = forward_kinematics(&p, &q);
        let pt = Point::control_point(&p);
        prop_assert!(jacobian(&p, &kin, &pt, Expressed::Base).iter().all(|x| x.is_finite()));
        prop_assert!(bias_acceleration(&p, &kin, &qd, &pt).iter().all(|x| x.is_finite()));
        prop_assert!(rnea(&p, &q, &qd, &qd).iter().all(|x| x.is_finite()));
        prop_assert!(crba(&p, &q).iter().all(|x| x.is_finite()));
        if let Ok(a) = forward_dynamics(&p, &q, &qd, &qd) {
            prop_assert!(a.iter().all(|x| x.is_finite()));
        }
        if let Ok(a) = aba(&p, &q, &qd, &qd) {
            prop_assert!(a.iter().all(|x| x.is_finite()));
        }
        let m = measures(&p, &kin);
        prop_assert!(m.s.is_finite() && m.sigma_min.is_finite());
        let st = region_state(&p, &kin);
        prop_assert!(st.entries().iter().all(|e| e.value.is_finite() && e.direction_base.iter().all(|x| x.is_finite())));
        let st = JointState { q, qd };
        let mut r = TaskReference::hold(&p, &q);
        r.position += Vec3::new(dp[0], dp[1], dp[2]);
        r.twist = Vec6::from_column_slice(&tw);
        for name in names() {
            let mut c = by_name(name).unwrap();
            for _ in 0..2 {
                let out = c.tick(&p, &st, &r);
                prop_assert!(out.command.iter().all(|x| x.is_finite()), "{} returned {:?}", name, out.command);
            }
        }
    }
}

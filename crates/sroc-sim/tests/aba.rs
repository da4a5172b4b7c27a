//! The articulated-body algorithm against CRBA + Cholesky on the shipped arms (the PUMA 560 and
//! the 7-joint Panda robot file), at random states: relative error ≤ 1e-12.

use sroc::dynamics::{aba, forward_dynamics, ForwardDynamics};
use sroc::JVec;

fn states(n: usize, count: usize) -> Vec<[JVec; 3]> {
    let mut u: u64 = 5;
    let mut r = || {
        u = u.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (u >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
    };
    (0..count)
        .map(|_| {
            let mut s = [JVec::zeros(); 3];
            for i in 0..n {
                for (k, v) in s.iter_mut().enumerate() {
                    v[i] = if k == 2 { 20.0 * r() } else { r() };
                }
            }
            s
        })
        .collect()
}

#[test]
fn aba_matches_crba_and_cholesky_on_puma_and_panda() {
    for name in ["puma560", "panda"] {
        let m = sroc_io::resolve_robot(name).unwrap();
        let fd = ForwardDynamics::new(&m);
        for [q, qd, tau] in states(m.dof(), 1000) {
            let a = aba(&m, &q, &qd, &tau).unwrap();
            let b = forward_dynamics(&m, &q, &qd, &tau).unwrap();
            assert!((a - b).norm() <= 1e-12 * b.norm().max(1.0), "{name}: {a} vs {b}");
            assert_eq!(fd.eval(&q, &qd, &tau).unwrap(), b, "{name}");
        }
    }
}

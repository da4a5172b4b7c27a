//! Compares the tracked σ_min with the full SVD's along joint paths (a check, not a benchmark).
use sroc::linalg::{svd, SigmaMinTracker, SmallestSingular};
fn main() {
    let robot = std::env::args().nth(1).unwrap_or("puma560".into());
    let p = sroc_io::resolve_robot(&robot).unwrap();
    let n = p.dof();
    let mut worst = (0.0f64, 0.0, 0.0);
    let (mut warm, mut total) = (0, 0);
    let mut worst_l = 0.0f64;
    for path in 0..6 {
        let mut t = SigmaMinTracker::default();
        let mut q0 = [0.3, -0.5, 0.4, 0.7, 0.3, -0.4, 0.2, 0.1];
        q0[(path + 2) % n] = 0.05;
        for step in 0..4000 {
            let s = step as f64 * 1e-3;
            let mut q = sroc::JVec::zeros();
            for i in 0..n {
                q[i] =
                    q0[i] + (i as f64 + 1.0) * 0.05 * (s * (1.0 + 0.3 * i as f64)).sin() - if i == (path + 2) % n { 0.1 * s } else { 0.0 };
            }
            let kin = sroc::kinematics::forward_kinematics(&p, &q);
            let tj = sroc::singularity::task_jacobian(&p, &kin);
            let e = svd(&tj.j, tj.m, n).sigma_min();
            let got = t.track(&tj.j, tj.m, n);
            total += 1;
            if let SmallestSingular::Warm { sigma, .. } = got {
                warm += 1;
                let r = (sigma - e).abs() / e;
                if r > worst.0 {
                    worst = (r, e, sigma);
                }
                let l = |x: f64| if x < 0.05 { 0.0025 * (1.0 - (x / 0.05).powi(2)) } else { 0.0 };
                worst_l = worst_l.max((l(sigma) - l(e)).abs());
            }
        }
    }
    println!(
        "{robot}: {warm}/{total} warm; worst rel σ diff {:.2e} (svd {:.6e} warm {:.6e}); worst |Δλ²| {:.2e}",
        worst.0, worst.1, worst.2, worst_l
    );
}

//! Helpers shared by the integration tests.
#![allow(dead_code)]

/// Seeded 64-bit LCG: uniform in [−1, 1).
pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
}

/// AKB PUMA 560 configurations exactly at each singularity, computed from the closed forms of
/// eq. 18 (not from the code under test): elbow `d4 c3 − a3 s3 = 0`, head
/// `d4 s23 + a2 c2 + a3 c23 = 0` (solved for q3 by bisection at q2 = −1.2), wrist `s5 = 0`,
/// and three double singularities.
pub fn puma_exact_singularities() -> Vec<(&'static str, [f64; 6])> {
    let (a2, a3, d4) = (0.4318f64, -0.0203f64, 0.4331f64);
    let elbow = -(a3.atan2(d4)) + std::f64::consts::FRAC_PI_2;
    let q2 = -1.2f64;
    let f = |q3: f64| d4 * (q2 + q3).sin() + a2 * q2.cos() + a3 * (q2 + q3).cos();
    let (mut lo, mut hi) = (0.0f64, 3.0f64);
    assert!(f(lo).signum() != f(hi).signum());
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == f(lo).signum() {
            lo = mid
        } else {
            hi = mid
        }
    }
    vec![
        ("elbow", [0.4, -0.6, elbow, 0.5, 1.0, -0.3]),
        ("head", [0.4, q2, lo, 0.5, 1.0, -0.3]),
        ("wrist", [0.4, -0.6, 0.9, 0.5, 0.0, -0.3]),
        ("wrist-at-zero", [0.0; 6]),
        ("head+wrist", [0.4, q2, lo, 0.5, 0.0, -0.3]),
        ("elbow+wrist", [0.4, -0.6, elbow, 0.5, 0.0, -0.3]),
    ]
}

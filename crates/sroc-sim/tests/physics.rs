//! The simulator against physics.

use sroc::dynamics::{kinetic_energy, potential_energy};
use sroc::model::*;
use sroc::JVec;
use sroc_sim::plant::{Integrator, Plant};

/// With no torque and no gravity the energy is conserved. RK4's global error is O(h⁴): at
/// h = 0.2 ms over 2 s on the PUMA (joint speeds ≤ 2 rad/s, so h·ω ≈ 4e-4) the relative energy
/// error is expected near (h ω)⁴ · t/h ≈ 1e-10; the bound 1e-8 leaves two decades of margin.
/// Semi-implicit Euler is symplectic: its energy error stays bounded at O(h ω) ≈ 1e-3.
#[test]
fn energy_is_conserved_without_torque_or_gravity() {
    let m = robots::puma560().with_gravity([0.0; 3]).unwrap();
    let q0 = m.joint_vector("q", &[0.3, -0.8, 0.5, 0.2, 1.0, -0.4]).unwrap();
    let qd0 = m.joint_vector("qd", &[1.0, -1.5, 2.0, 1.2, -0.8, 2.0]).unwrap();
    for (integrator, bound) in [(Integrator::Rk4, 1e-8), (Integrator::SemiImplicitEuler, 5e-3)] {
        let mut p = Plant { qd: qd0, ..Plant::new(m.clone(), q0, integrator) };
        let e0 = kinetic_energy(&m, &q0, &qd0) + potential_energy(&m, &q0);
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            p.step(&JVec::zeros(), 2e-4).unwrap();
            let e = kinetic_energy(&m, &p.q, &p.qd) + potential_energy(&m, &p.q);
            worst = worst.max(((e - e0) / e0).abs());
        }
        println!("{integrator:?}: largest relative energy error over 2 s: {worst:.2e}");
        assert!(worst < bound, "{integrator:?}: {worst}");
        assert!((p.q - q0).norm() > 0.5, "the arm must actually have moved");
    }
}

/// A single pendulum (point mass m at l = 0.5 m plus a small rotational inertia) against its
/// closed-form small-angle period `T = 2π √(I_O / (m g l))`, `I_O = m l² + I_c`. At 0.05 rad the
/// amplitude correction is `θ0²/16 ≈ 1.6e-4`; the bound 5e-4 covers it and the period
/// measurement (zero crossings interpolated linearly at 0.2 ms steps).
#[test]
fn pendulum_small_angle_period() {
    let (mass, l, ic) = (2.0, 0.5, 1e-3);
    let m = ModelBuilder::new("pendulum")
        .joint(JointSpec::revolute(DhConvention::Standard, Dh { a: l, ..Dh::default() }).with_inertial(Inertial::from_components(
            mass,
            [0.0; 3],
            [ic, ic, ic, 0.0, 0.0, 0.0],
        )))
        .gravity([0.0, -9.81, 0.0])
        .build()
        .unwrap();
    let down = -std::f64::consts::FRAC_PI_2;
    let mut p = Plant::new(m.clone(), m.joint_vector("q", &[down + 0.05]).unwrap(), Integrator::Rk4);
    let h = 2e-4;
    let mut crossings = Vec::new();
    let mut prev = p.q[0] - down;
    for k in 1..=40_000 {
        p.step(&JVec::zeros(), h).unwrap();
        let x = p.q[0] - down;
        if prev < 0.0 && x >= 0.0 {
            crossings.push((k as f64 - x / (x - prev)) * h);
        }
        prev = x;
    }
    assert!(crossings.len() >= 4);
    let periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
    let t = periods.iter().sum::<f64>() / periods.len() as f64;
    let t0 = 2.0 * std::f64::consts::PI * ((mass * l * l + ic) / (mass * 9.81 * l)).sqrt();
    println!("pendulum period {t:.6} s, small-angle formula {t0:.6} s");
    assert!(((t - t0) / t0).abs() < 5e-4, "period {t} vs {t0}");
}

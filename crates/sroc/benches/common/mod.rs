//! Shared by the criterion benches (`kernels`, and sroc-io's `kernels_panda`): the state pool of
//! the anchor protocol and the kernel group of one robot.

use criterion::{black_box, Criterion};
use sroc::dynamics::{aba, crba, forward_dynamics, nonlinear_effects, rnea, ForwardDynamics};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::{JVec, Model};
use std::time::Duration;

/// Pool size (as `sroc bench` and the anchors).
pub const POOL: usize = 1024;

/// Minimal 64-bit LCG (Knuth's MMIX constants); the top 53 bits give a uniform f64 in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// One state of the pool.
pub struct State {
    pub q: JVec,
    pub qd: JVec,
    pub qdd: JVec,
}

/// `POOL` states: `q`, `q̇`, `q̈`/`τ` uniform in [−3, 3] (seeded).
pub fn pool(n: usize) -> Vec<State> {
    let mut rng = Lcg(1);
    let v = |rng: &mut Lcg| {
        let mut x = JVec::zeros();
        for i in 0..n {
            x[i] = rng.uniform(-3.0, 3.0);
        }
        x
    };
    (0..POOL).map(|_| State { q: v(&mut rng), qd: v(&mut rng), qdd: v(&mut rng) }).collect()
}

/// The kernel benches of `m`, in group `<name>` (e.g. `puma560/rnea`).
pub fn kernels(c: &mut Criterion, name: &str, m: &Model) {
    let states = pool(m.dof());
    let pt = Point::control_point(m);
    let kins: Vec<_> = states.iter().map(|s| forward_kinematics(m, &s.q)).collect();

    let mut g = c.benchmark_group(name);
    g.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(50);

    macro_rules! bench {
        ($name:expr, |$k:ident| $body:expr) => {{
            let mut $k = 0usize;
            g.bench_function($name, |b| {
                b.iter(|| {
                    $k = ($k + 1) & (POOL - 1);
                    black_box($body)
                })
            });
        }};
    }

    bench!("forward_kinematics", |k| forward_kinematics(m, black_box(&states[k].q)));
    bench!("fk+jacobian", |k| {
        let kin = forward_kinematics(m, black_box(&states[k].q));
        jacobian(m, &kin, &pt, Expressed::Base)
    });
    bench!("jacobian", |k| jacobian(m, black_box(&kins[k]), &pt, Expressed::Base));
    bench!("bias_acceleration", |k| bias_acceleration(m, black_box(&kins[k]), black_box(&states[k].qd), &pt));
    bench!("rnea", |k| rnea(m, black_box(&states[k].q), black_box(&states[k].qd), black_box(&states[k].qdd)));
    bench!("crba", |k| crba(m, black_box(&states[k].q)));
    bench!("nonlinear_effects", |k| nonlinear_effects(m, black_box(&states[k].q), black_box(&states[k].qd)));
    bench!("forward_dynamics", |k| forward_dynamics(m, black_box(&states[k].q), black_box(&states[k].qd), black_box(&states[k].qdd)));
    // The articulated-body algorithm, the O(n) alternative to CRBA + Cholesky (same q̈).
    bench!("aba", |k| aba(m, black_box(&states[k].q), black_box(&states[k].qd), black_box(&states[k].qdd)));
    // Forward dynamics with the model's constants gathered once (the plant's RK4 stages).
    let fd = ForwardDynamics::new(m);
    bench!("forward_dynamics_prepared", |k| fd.eval(black_box(&states[k].q), black_box(&states[k].qd), black_box(&states[k].qdd)));
    g.finish();
}

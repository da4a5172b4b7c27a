//! Instruction-count / timing driver for the dynamics kernels and the plant step.
//!
//! `cargo run --release -p sroc-sim --example dyncount -- <robot> <kernel> <calls>` calls one
//! kernel `calls` times over a pool of 1024 pseudo-random states (uniform in [-3, 3], the
//! protocol of `crates/sroc/benches/kernels.rs`). Under callgrind, the difference of the
//! instruction counts of `calls = N` and `calls = 0` divided by `N` is the cost per call:
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/dyncount puma560 crba 2000`.
//! Without a `calls` argument it prints interleaved wall times (min / median over 31 rounds) of
//! every kernel instead. Robots: `puma560` (built in) and `panda` (the shipped robot file).
//! Kernels: `crba`, `rnea`, `nle`, `fd`, `aba`, `rk4`, `euler`.

use sroc::dynamics::{crba, forward_dynamics, nonlinear_effects, rnea};
use sroc::JVec;
use sroc_sim::plant::{Integrator, Plant};
use std::hint::black_box;
use std::time::Instant;

const POOL: usize = 1024;

struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn pool(n: usize) -> Vec<[JVec; 3]> {
    let mut rng = Lcg(1);
    let v = |rng: &mut Lcg| {
        let mut x = JVec::zeros();
        for i in 0..n {
            x[i] = rng.uniform(-3.0, 3.0);
        }
        x
    };
    (0..POOL).map(|_| [v(&mut rng), v(&mut rng), v(&mut rng)]).collect()
}

const KERNELS: [&str; 7] = ["crba", "rnea", "nle", "fd", "aba", "rk4", "euler"];

fn run(model: &sroc::model::Model, states: &[[JVec; 3]], kernel: &str, calls: usize) -> f64 {
    let mut acc = 0.0;
    match kernel {
        "crba" => (0..calls).for_each(|k| acc += black_box(crba(model, black_box(&states[k & (POOL - 1)][0])))[(0, 0)]),
        "rnea" => (0..calls).for_each(|k| {
            let s = black_box(&states[k & (POOL - 1)]);
            acc += black_box(rnea(model, &s[0], &s[1], &s[2]))[0]
        }),
        "nle" => (0..calls).for_each(|k| {
            let s = black_box(&states[k & (POOL - 1)]);
            acc += black_box(nonlinear_effects(model, &s[0], &s[1]))[0]
        }),
        "fd" => (0..calls).for_each(|k| {
            let s = black_box(&states[k & (POOL - 1)]);
            acc += black_box(forward_dynamics(model, &s[0], &s[1], &s[2]).unwrap())[0]
        }),
        "aba" => (0..calls).for_each(|k| {
            let s = black_box(&states[k & (POOL - 1)]);
            acc += black_box(sroc::dynamics::aba(model, &s[0], &s[1], &s[2]).unwrap())[0]
        }),
        "rk4" | "euler" => {
            let integ = if kernel == "rk4" { Integrator::Rk4 } else { Integrator::SemiImplicitEuler };
            let mut plant = Plant::new(model.clone(), states[0][0], integ);
            (0..calls).for_each(|k| {
                let s = black_box(&states[k & (POOL - 1)]);
                // A fresh state each call, so every step sees varying inputs.
                plant.q = s[0];
                plant.qd = s[1];
                acc += black_box(plant.step(&s[2], 1e-3).unwrap())[0]
            })
        }
        _ => panic!("unknown kernel {kernel}"),
    }
    acc
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = args.get(1).map(String::as_str).unwrap_or("puma560");
    let model = sroc_io::resolve_robot(robot).expect("robot");
    let states = pool(model.dof());
    if let (Some(kernel), Some(calls)) = (args.get(2), args.get(3)) {
        let calls: usize = calls.parse().expect("calls");
        black_box(run(&model, &states, kernel, calls));
        return;
    }
    // Interleaved wall times: each round runs every kernel for a short batch.
    let kernels: Vec<&str> = match args.get(2) {
        Some(k) => k.split(',').collect(),
        None => KERNELS.to_vec(),
    };
    let batch = 20_000;
    let rounds = 31;
    let mut t = vec![Vec::new(); kernels.len()];
    for _ in 0..rounds {
        for (i, k) in kernels.iter().enumerate() {
            let t0 = Instant::now();
            black_box(run(&model, &states, k, batch));
            t[i].push(t0.elapsed().as_nanos() as f64 / batch as f64);
        }
    }
    for (i, k) in kernels.iter().enumerate() {
        t[i].sort_by(f64::total_cmp);
        println!("{robot:8} {k:6} min {:8.1} ns  median {:8.1} ns", t[i][0], t[i][rounds / 2]);
    }
}

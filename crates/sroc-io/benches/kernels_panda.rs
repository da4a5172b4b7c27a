//! Criterion benchmarks on the Panda (7 joints): robots/panda.toml, the repository's Panda URDF
//! cut at `panda_hand` (fingers locked), loaded here because the core crate reads no files.
//! The kernels, on the same pool protocol as sroc's `kernels` bench (planar2, planar3,
//! puma560), whose code it shares; and one tick of each controller at the poses `home` (well
//! conditioned) and `wrist_near` (0.3 rad from the wrist singularity), moving reference as in
//! sroc's `controllers` bench. Run with `cargo bench -p sroc-io --bench kernels_panda`.

#[path = "../../sroc/benches/common/mod.rs"]
mod common;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sroc::control::{by_name, names, JointState, TaskReference};
use sroc::spatial::Vec6;
use std::time::Duration;

fn panda() -> sroc::Model {
    sroc_io::resolve_robot_with("panda", &Default::default()).expect("the shipped Panda loads")
}

fn kernels(c: &mut Criterion) {
    common::kernels(c, "panda", &panda());
}

fn ticks(c: &mut Criterion) {
    let p = panda();
    let mut g = c.benchmark_group("panda-tick");
    g.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(50);
    for pose in ["home", "wrist_near"] {
        let q = p.pose(pose).expect("pose of robots/panda.toml");
        let st = JointState { q, qd: p.joint_vector("qd", &[0.1, -0.2, 0.1, 0.3, 0.2, -0.1, 0.1]).unwrap() };
        let mut r = TaskReference::hold(&p, &st.q);
        r.position.x += 0.01;
        r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
        for name in names() {
            let mut ctl = by_name(name).unwrap();
            g.bench_function(format!("{name}/{pose}"), |b| b.iter(|| black_box(ctl.tick(&p, black_box(&st), black_box(&r)))));
        }
    }
    g.finish();
}

criterion_group!(benches, kernels, ticks);
criterion_main!(benches);

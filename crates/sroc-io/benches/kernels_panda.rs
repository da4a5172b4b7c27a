//! Criterion benchmarks of the core kernels on the Panda (7 joints): robots/panda.toml, the
//! repository's Panda URDF cut at `panda_hand` (fingers locked), loaded here because the core
//! crate reads no files. Same pool protocol as sroc's `kernels` bench (planar2, planar3,
//! puma560), whose code it shares. Run with `cargo bench -p sroc-io --bench kernels_panda`.

#[path = "../../sroc/benches/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};

fn kernels(c: &mut Criterion) {
    let panda = sroc_io::resolve_robot_with("panda", &Default::default()).expect("the shipped Panda loads");
    common::kernels(c, "panda", &panda);
}

criterion_group!(benches, kernels);
criterion_main!(benches);

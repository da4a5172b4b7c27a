//! Criterion benchmarks of the core kernels, per joint count: `planar2` (2 joints), `planar3`
//! (3 joints, the arm of robots/planar3.toml built here), `puma560` (6 joints, AKB parameters);
//! the Panda (7 joints, a URDF) is in sroc-io's `kernels_panda` bench.
//!
//! Each benchmark cycles through a pool of 1024 pseudo-random states (`q`, `q̇`, `q̈`/`τ`
//! uniform in [-3, 3], a seeded LCG), the same protocol as `sroc bench` and the anchors
//! (`tools/anchors/`), so the branch predictor and caches see varying inputs. Run with
//! `cargo bench -p sroc --bench kernels` (`-- puma560/` for one robot); see BENCHMARKS.md.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use sroc::model::{robots, Dh, DhConvention, FrameId, Inertial, JointSpec, Limits, ModelBuilder, TaskAxes};
use sroc::spatial::Iso3;

/// The planar three-link arm of robots/planar3.toml (links 0.4, 0.3, 0.2 m; 2, 1.5, 0.5 kg),
/// without its catalog (the kernels do not use it).
fn planar3() -> sroc::Model {
    let link = |a: f64, m: f64| {
        let i = m * a * a / 12.0;
        JointSpec::revolute(DhConvention::Standard, Dh { a, ..Dh::default() })
            .with_inertial(Inertial::from_components(m, [-a / 2.0, 0.0, 0.0], [1e-3, i, i, 0.0, 0.0, 0.0]))
            .with_limits(Limits { torque: 50.0, ..Limits::default() })
    };
    ModelBuilder::new("planar3")
        .joint(link(0.4, 2.0))
        .joint(link(0.3, 1.5))
        .joint(link(0.2, 0.5))
        .gravity([0.0, -9.81, 0.0])
        .control_point("tip", FrameId::Link(3), Iso3::identity())
        .task_axes(TaskAxes::PLANAR_XY)
        .build()
        .expect("planar3 is valid")
}

fn kernels(c: &mut Criterion) {
    common::kernels(c, "planar2", &robots::planar2());
    common::kernels(c, "planar3", &planar3());
    common::kernels(c, "puma560", &robots::puma560());
}

criterion_group!(benches, kernels);
criterion_main!(benches);

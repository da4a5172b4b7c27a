//! One control tick of each controller on the PUMA 560, outside and inside a singular region
//! (wrist lock, |sin q5| = 0.03 < s0 = 0.1), with a moving reference; and the torque
//! controllers with the compensations the real-arm scenarios run (the momentum observer, the
//! zero-order-hold prediction, the observer's Coulomb friction estimate), outside.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sroc::control::{by_name, from_spec, names, ControllerSpec, JointState, TaskReference};
use sroc::model::robots;
use sroc::spatial::Vec6;
use std::time::Duration;

fn ticks(c: &mut Criterion) {
    let p = robots::puma560();
    let mut g = c.benchmark_group("tick");
    g.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(50);
    for (region, q) in [("outside", [0.3, -0.5, 0.4, 0.7, 1.1, -0.4]), ("inside", [0.3, -0.5, 0.4, 0.7, 0.03, -0.4])] {
        let st = JointState { q: p.joint_vector("q", &q).unwrap(), qd: p.joint_vector("qd", &[0.1, -0.2, 0.1, 0.3, 0.2, -0.1]).unwrap() };
        let mut r = TaskReference::hold(&p, &st.q);
        r.position.x += 0.01;
        r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
        for name in names() {
            let mut ctl = by_name(name).unwrap();
            g.bench_function(format!("{name}/{region}"), |b| b.iter(|| black_box(ctl.tick(&p, black_box(&st), black_box(&r)))));
        }
    }
    g.finish();
}

fn compensated_ticks(c: &mut Criterion) {
    let p = robots::puma560();
    let mut g = c.benchmark_group("tick-compensated");
    g.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(50);
    let st = JointState {
        q: p.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap(),
        qd: p.joint_vector("qd", &[0.1, -0.2, 0.1, 0.3, 0.2, -0.1]).unwrap(),
    };
    let mut r = TaskReference::hold(&p, &st.q);
    r.position.x += 0.01;
    r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
    let some = |v: &str| Some(v.to_string());
    for name in ["osc-dls", "sr-osc"] {
        for (label, observer, zoh, friction) in [
            ("observer", some("momentum"), None, None),
            ("observer+zoh", some("momentum"), some("predict"), None),
            ("observer+zoh+friction", some("momentum"), some("predict"), some("coulomb")),
        ] {
            let spec = ControllerSpec { name: name.into(), observer, zoh, friction, ..Default::default() };
            let mut ctl = from_spec(&spec).unwrap();
            // The observer's state is set by the first tick; the timed ones update it.
            ctl.tick(&p, &st, &r);
            g.bench_function(format!("{name}/{label}"), |b| b.iter(|| black_box(ctl.tick(&p, black_box(&st), black_box(&r)))));
        }
    }
    g.finish();
}

criterion_group!(benches, ticks, compensated_ticks);
criterion_main!(benches);

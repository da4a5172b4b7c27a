//! Controller fuzzing: every controller ticked at random states — exact single, double and
//! triple singularities of the PUMA included, joint speeds up to extreme values, references
//! anywhere — asserting a finite command within the model's limits every tick.
//!
//! The default budget is small for CI; the long run is
//! `SROC_FUZZ_TICKS=1000000 cargo test --release -p sroc --test fuzz_ticks -- --nocapture`.

use sroc::control::{by_name, names, CommandKind, JointState, TaskReference};
use sroc::model::robots;
use sroc::spatial::{Vec3, Vec6};

mod common;
use common::{lcg, puma_exact_singularities};

#[test]
fn every_controller_is_finite_and_bounded_on_fuzzed_states() {
    let budget: usize = std::env::var("SROC_FUZZ_TICKS").ok().and_then(|v| v.parse().ok()).unwrap_or(20_000);
    let triple = [-2.1545586037118465, std::f64::consts::FRAC_PI_2, 0.4331f64.atan2(-0.0203), 0.1656172125623464, 0.0, 2.528849398916082];
    let mut singular: Vec<[f64; 6]> = puma_exact_singularities().into_iter().map(|(_, q)| q).collect();
    singular.push(triple);
    let models = [robots::puma560(), robots::puma560_std(), robots::planar2()];
    let mut seed = 0xF022u64;
    let mut ticks = 0usize;
    let mut scaled = 0usize;
    'outer: loop {
        for model in &models {
            let n = model.dof();
            for name in names() {
                let mut c = by_name(name).unwrap();
                // A short stream of states per controller, so that its memory (turning sense,
                // branch, sides, posture) is exercised across ticks too.
                for k in 0..8 {
                    let kind = ((lcg(&mut seed) + 1.0) * 2.5) as usize;
                    let mut q: Vec<f64> = (0..n).map(|_| 3.2 * lcg(&mut seed)).collect();
                    if n == 6 && kind <= 1 {
                        q = singular[((lcg(&mut seed) + 1.0) * 0.5 * singular.len() as f64) as usize % singular.len()].to_vec();
                    }
                    let speed = [0.0, 1.0, 10.0, 1e3][((lcg(&mut seed) + 1.0) * 2.0) as usize % 4];
                    let qd: Vec<f64> = (0..n).map(|_| speed * lcg(&mut seed)).collect();
                    let q = model.joint_vector("q", &q).unwrap();
                    let st = JointState { q, qd: model.joint_vector("qd", &qd).unwrap() };
                    let mut r = TaskReference::hold(model, &q);
                    r.position += Vec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * [0.0, 0.01, 1.0, 100.0][k % 4];
                    r.twist = Vec6::from_fn(|_, _| 10.0 * lcg(&mut seed));
                    r.accel = Vec6::from_fn(|_, _| 100.0 * lcg(&mut seed));
                    let out = c.tick(model, &st, &r);
                    assert!(out.command.iter().all(|x| x.is_finite()), "{name} on {}: {:?} at {st:?}", model.name(), out.command);
                    for (i, j) in model.joints().iter().enumerate() {
                        let limit = match out.kind {
                            CommandKind::Torque => j.limits.torque,
                            CommandKind::Velocity => j.limits.velocity,
                        };
                        assert!(
                            out.command[i].abs() <= limit * (1.0 + 1e-12),
                            "{name} on {}: joint {} commands {} beyond {limit} at {st:?}",
                            model.name(),
                            i + 1,
                            out.command[i]
                        );
                    }
                    scaled += (out.diagnostics.task_scale < 1.0) as usize;
                    ticks += 1;
                    if ticks >= budget {
                        break 'outer;
                    }
                }
            }
        }
    }
    println!("{ticks} fuzzed ticks, all finite and within the limits; the command bound scaled the task in {scaled}");
}

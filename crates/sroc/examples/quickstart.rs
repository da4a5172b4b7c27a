//! Quick start: identify the PUMA 560's singularities at a configuration and run one tick of
//! the singularity-robust controller and of the plain operational-space controller there.
//!
//! `cargo run --release -p sroc --example quickstart`

use sroc::control::{Controller, JointState, Osc, SrOsc, TaskReference};
use sroc::kinematics::forward_kinematics;
use sroc::model::robots;
use sroc::singularity::{measures, region_state};
use sroc::spatial::Vec6;

fn main() {
    let puma = robots::puma560();
    // Wrist lock (q5 = 0) at the paper's starting pose.
    let q = puma.pose("qz").expect("built-in pose");
    let kin = forward_kinematics(&puma, &q);
    let m = measures(&puma, &kin);
    println!("det J = {:.3e}, sigma_min = {:.3e}, rank loss = {}", m.s, m.sigma_min, m.svd.rank_loss(1e-6));
    for e in region_state(&puma, &kin).entries() {
        let d = &puma.singularities()[e.index];
        println!(
            "  {:<6} type {:?}  s = {:+.4} (s0 = {})  active = {}  lost direction (base) = {:?}",
            d.name,
            d.kind,
            e.value,
            d.threshold,
            e.active,
            e.direction_base.as_slice()
        );
    }
    // Ask for a rotation about the lost direction (base x = x4 here) and compare the controllers.
    let state = JointState { q, qd: sroc::JVec::zeros() };
    let mut reference = TaskReference::hold(&puma, &q);
    reference.twist = Vec6::new(0.0, 0.0, 0.0, 0.2, 0.0, 0.0);
    for (name, mut c) in [("sr-osc", Box::new(SrOsc::default()) as Box<dyn Controller>), ("osc", Box::new(Osc::default()))] {
        let out = c.tick(&puma, &state, &reference);
        println!(
            "{name:7} tau = {:?}  task rank {}  health {:?}",
            out.command.as_slice()[..6].iter().map(|t| (t * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
            out.diagnostics.task_rank,
            out.diagnostics.health
        );
    }
}

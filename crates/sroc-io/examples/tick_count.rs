//! Ticks one controller N times on one pose, for callgrind instruction counts per tick:
//! `valgrind --tool=callgrind target/release/examples/tick_count CONTROLLER POSE N [ROBOT]`
//! (count at N minus count at 0, divided by N). POSE: outside | wrist | head | wrist-head (PUMA),
//! outside | wrist | elbow (other 6-joint arms, e.g. ur5). `MOVE=1`: the state moves at `qd`.
use sroc::control::{by_name, JointState, TaskReference};
use sroc::spatial::Vec6;
use std::hint::black_box;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map(String::as_str).unwrap_or("osc-dls");
    let pose = a.get(2).map(String::as_str).unwrap_or("outside");
    let n: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let robot = a.get(4).map(String::as_str).unwrap_or("puma560");
    let p = sroc_io::resolve_robot(robot).expect("robot");
    let q: [f64; 6] = match (robot, pose) {
        ("puma560", "outside") => [0.3, -0.5, 0.4, 0.7, 1.1, -0.4],
        ("puma560", "wrist") => [0.3, -0.5, 0.4, 0.7, 0.03, -0.4],
        ("puma560", "head") => [0.3, -1.45, 1.4, 0.7, 1.1, -0.4],
        ("puma560", "wrist-head") => [0.3, -1.45, 1.4, 0.7, 0.03, -0.4],
        (_, "outside") => [0.3, -1.2, 1.4, -0.7, 1.1, -0.4],
        (_, "wrist") => [0.3, -1.2, 1.4, -0.7, 0.03, -0.4],
        (_, "elbow") => [0.3, -1.2, 0.03, -0.7, 1.1, -0.4],
        _ => panic!("pose"),
    };
    let st = JointState { q: p.joint_vector("q", &q).unwrap(), qd: p.joint_vector("qd", &[0.1, -0.2, 0.1, 0.3, 0.2, -0.1]).unwrap() };
    let mut r = TaskReference::hold(&p, &st.q);
    r.position.x += 0.01;
    r.twist = Vec6::new(0.05, 0.0, -0.03, 0.2, 0.1, -0.1);
    let mut ctl = by_name(name).unwrap();
    let mut acc = 0.0;
    let mut last = None;
    let t0 = std::time::Instant::now();
    // MOVE=1: the state moves along the joint velocity (1 ms ticks) instead of holding still.
    let moving = std::env::var("MOVE").is_ok_and(|v| v == "1");
    let mut st = st;
    for _ in 0..n {
        if moving {
            st.q += st.qd * 1e-3;
        }
        let out = ctl.tick(&p, black_box(&st), black_box(&r));
        acc += out.command[0];
        last = Some(out);
    }
    let dt = t0.elapsed().as_secs_f64() / n.max(1) as f64;
    let sigma = sroc::singularity::measures(&p, &sroc::kinematics::forward_kinematics(&p, &st.q)).sigma_min;
    let rank = last.map_or(0, |o| o.diagnostics.task_rank);
    println!("{name} {pose} {robot} n={n} sigma_min={sigma:.4e} task_rank={rank} ns/tick={:.0} {acc:e}", dt * 1e9);
}

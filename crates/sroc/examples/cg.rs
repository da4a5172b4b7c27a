use sroc::control::*;
use sroc::model::robots;
use std::hint::black_box;
fn main() {
    let p = robots::puma560();
    let which = std::env::args().nth(1).unwrap_or("wrist".into());
    let q = match which.as_str() { "wrist" => [0.3, -0.5, 0.4, 0.7, 0.03, -0.4], "head" => [1.81, -0.271, -1.195, -0.268, 0.591, -1.492], _ => [0.3, -0.5, 0.4, 0.7, 1.1, -0.4] };
    let st = JointState { q: p.joint_vector("q", &q).unwrap(), qd: p.joint_vector("qd", &[0.1; 6]).unwrap() };
    let mut r = TaskReference::hold(&p, &st.q);
    r.twist = sroc::spatial::Vec6::new(0.02, 0.01, 0.0, 0.1, 0.0, 0.0);
    let mut c = SrOsc::default();
    for _ in 0..10000 { black_box(c.tick(&p, black_box(&st), &r)); }
}

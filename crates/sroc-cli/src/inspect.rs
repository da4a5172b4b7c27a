//! `sroc inspect`: one state of a robot, all in the base frame at the robot's control point.

use crate::args::{self, fmt_row, rows};
use crate::CliError;
use clap::Args;
use serde_json::json;
use sroc::dynamics::{coriolis_torque, crba, gravity_torque};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::singularity::measures;

/// Arguments of `sroc inspect`.
#[derive(Args)]
pub struct InspectArgs {
    #[command(flatten)]
    robot: args::RobotArgs,
    /// Joint positions: comma-separated radians (e.g. 0,-0.5,1.2,0,0.3,0) or a pose name (qz).
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Joint velocities, comma-separated rad/s (default zero).
    #[arg(long, allow_hyphen_values = true)]
    qd: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs the command.
pub fn run(a: &InspectArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    let n = model.dof();
    let q = args::joint_vector(&model, "--q", &a.q)?;
    let qd = match &a.qd {
        Some(t) => args::joint_velocities(&model, "--qd", t)?,
        None => sroc::JVec::zeros(),
    };
    let kin = forward_kinematics(&model, &q);
    let pt = Point::control_point(&model);
    let (r, p) = kin.point_frame(&model, &pt);
    let j = jacobian(&model, &kin, &pt, Expressed::Base);
    // The task Jacobian (the rows of the robot's controlled directions) and its measures.
    let ms = measures(&model, &kin);
    let task_rows = &ms.task.rows[..ms.task.m];
    let sv = &ms.svd.sigma.as_slice()[..ms.task.m.min(n)];
    let manip = ms.manipulability;
    let det_j = (ms.task.m == n).then_some(ms.s);
    let a_mat = crba(&model, &q);
    let g = gravity_torque(&model, &q);
    let b = coriolis_torque(&model, &q, &qd);
    let head = |v: &sroc::JVec| v.as_slice()[..n].to_vec();
    args::finite("pose", &[p.as_slice(), r.as_slice()].concat())?;
    args::finite("Jacobian", j.as_slice())?;
    args::finite("singularity measure", &[sv, &[manip, ms.s]].concat())?;
    args::finite("mass matrix", a_mat.as_slice())?;
    args::finite("gravity torque", g.as_slice())?;
    args::finite("Coriolis torque", b.as_slice())?;
    if a.json {
        let mut o = json!({
            "robot": model.name(),
            "dof": n,
            "control_point": model.control_point().name,
            "q": head(&q),
            "qd": head(&qd),
            "position": p.as_slice(),
            "rotation": rows(&r, 3, 3),
            "jacobian": rows(&j, 6, n),
            "task_rows": task_rows.iter().map(|k| ["vx", "vy", "vz", "wx", "wy", "wz"][*k]).collect::<Vec<_>>(),
            "manipulability": manip,
            "singular_values": sv,
            "mass_matrix": rows(&a_mat, n, n),
            "gravity": head(&g),
            "coriolis": head(&b),
        });
        if let Some(d) = det_j {
            o["det_j"] = json!(d);
        }
        return args::print_json(&o);
    }
    println!("robot {} ({} joints), control point '{}', base frame, SI units", model.name(), n, model.control_point().name);
    println!("q  [rad]   {}", fmt_row(&head(&q)));
    println!("qd [rad/s] {}", fmt_row(&head(&qd)));
    println!("position [m] {}", fmt_row(p.as_slice()));
    println!("rotation");
    for row in rows(&r, 3, 3) {
        println!("  {}", fmt_row(&row));
    }
    println!("jacobian (rows vx vy vz wx wy wz)");
    for row in rows(&j, 6, n) {
        println!("  {}", fmt_row(&row));
    }
    if let Some(d) = det_j {
        println!("det J            {d:.6e}");
    }
    println!("manipulability   {manip:.6e}");
    println!("singular values  {}", fmt_row(sv));
    println!("mass matrix [kg m^2] (armature included)");
    for row in rows(&a_mat, n, n) {
        println!("  {}", fmt_row(&row));
    }
    println!("gravity torque g(q) [N m]     {}", fmt_row(&head(&g)));
    println!("coriolis torque b(q,qd) [N m] {}", fmt_row(&head(&b)));
    Ok(())
}

//! The closed loop: controller at the control period with zero-order hold, plant sub-steps,
//! torque saturation, measurement noise, an optional tick of delay, divergence detection, and the
//! metrics of the run.

use crate::plant::{Integrator, Plant};
use crate::trajectory::Trajectory;
use sroc::control::{CommandKind, Controller, Health, JointState};
use sroc::dynamics::{crba, nonlinear_effects};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{Model, TaskAxes, MAX_SINGULARITIES};
use sroc::singularity::region_state;
use sroc::spatial::{rotation_angle, JVec, Mat3, Vec3};
use thiserror::Error;

/// Setup errors (a run that diverges is not an error: see [`Summary::diverged`]).
#[derive(Debug, Error)]
pub enum SimError {
    /// An option is out of range.
    #[error("{key}: {message}")]
    Invalid {
        /// The option.
        key: String,
        /// What was expected.
        message: String,
    },
}

/// Measurement noise on the controller's inputs (seeded, Gaussian).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Standard deviation on `q` (rad).
    pub q_std: f64,
    /// Standard deviation on `q̇` (rad/s).
    pub qd_std: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for Noise {
    fn default() -> Self {
        Noise { q_std: 0.0, qd_std: 0.0, seed: 1 }
    }
}

/// Torque saturation at the robot's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Saturation {
    /// Clamp `|τᵢ| ≤ τ_max,i`.
    AtLimits,
    /// No clamping.
    None,
}

/// Largest delay between measurement and actuation, in control ticks.
pub const MAX_DELAY_TICKS: usize = 10;

/// A closed-loop simulation set-up.
pub struct Simulation {
    /// The controller's model.
    pub model: Model,
    /// The plant (its model may differ).
    pub plant: Plant,
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// The reference trajectory.
    pub trajectory: Trajectory,
    /// Simulated time (s).
    pub duration: f64,
    /// Control period (s).
    pub control_dt: f64,
    /// Plant step (s), dividing the control period.
    pub plant_dt: f64,
    /// Saturation.
    pub saturation: Saturation,
    /// Measurement noise.
    pub noise: Noise,
    /// Ticks of delay between measurement and actuation (0 to [`MAX_DELAY_TICKS`]).
    pub delay_ticks: usize,
    /// Inner joint loop for velocity-commanding controllers: `τ = A(K_p (q_ref − q) + K_d (q̇_cmd
    /// − q̇)) + b + g` with `q_ref` the integrated command (1/s², 1/s).
    pub inner_gains: (f64, f64),
}

/// One control tick of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Time (s).
    pub t: f64,
    /// Joint positions (plant).
    pub q: JVec,
    /// Joint velocities (plant).
    pub qd: JVec,
    /// Applied torque (after saturation).
    pub tau: JVec,
    /// Control-point position.
    pub position: Vec3,
    /// Desired position.
    pub position_desired: Vec3,
    /// Control-point orientation.
    pub rotation: Mat3,
    /// Desired orientation.
    pub rotation_desired: Mat3,
    /// `|p_d − p|` over the controlled linear axes (m).
    pub position_error: f64,
    /// Orientation error over the controlled angular axes (rad), see [`task_orientation_error`].
    pub orientation_error: f64,
    /// Active declared singularities (plant configuration).
    pub active: [bool; MAX_SINGULARITIES],
    /// Any singularity active.
    pub in_region: bool,
    /// Controller health.
    pub health: Health,
    /// Task rank the controller used.
    pub task_rank: usize,
    /// Control-point linear acceleration norm (m/s²).
    pub linear_accel: f64,
    /// Control-point angular acceleration norm (rad/s²).
    pub angular_accel: f64,
}

/// Summary of a run (the fields of `summary.json`; `None` is written as `null`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Controller name.
    pub controller: String,
    /// Whether the run diverged.
    pub diverged: bool,
    /// Why it diverged.
    pub diagnosis: Option<String>,
    /// Simulated time reached (s).
    pub duration_s: f64,
    /// Largest position error (m).
    pub max_position_error_m: f64,
    /// RMS position error (m).
    pub rms_position_error_m: f64,
    /// Largest orientation error (rad).
    pub max_orientation_error_rad: f64,
    /// RMS orientation error (rad).
    pub rms_orientation_error_rad: f64,
    /// Largest |τ| per joint (N·m).
    pub max_abs_torque_nm: Vec<f64>,
    /// Fraction of ticks with a saturated joint.
    pub saturated_fraction: f64,
    /// Largest |q̇| over the joints (rad/s).
    pub max_joint_speed_rad_s: f64,
    /// Time spent in a singular region (s).
    pub time_in_region_s: f64,
    /// Number of region exits.
    pub region_exits: usize,
    /// Position error when leaving a region (largest over exits; `None` if it never left one).
    pub exit_error_m: Option<f64>,
    /// Orientation error when leaving a region.
    pub exit_error_rad: Option<f64>,
    /// Peak control-point linear acceleration in the 100 ms after leaving a region.
    pub exit_peak_accel_m_s2: Option<f64>,
    /// Peak angular acceleration in the 100 ms after leaving a region.
    pub exit_peak_angular_accel_rad_s2: Option<f64>,
    /// Largest joint displacement during the final hold (rad).
    pub hold_drift_rad: Option<f64>,
    /// Position error at the end (m).
    pub final_position_error_m: f64,
    /// Orientation error at the end (rad).
    pub final_orientation_error_rad: f64,
    /// Ticks whose health was not `Ok`.
    pub unhealthy_ticks: usize,
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        // xorshift64*: uniform in (0, 1).
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.next(), self.next());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// Runs the simulation; returns the per-tick records and the summary.
///
/// ```
/// use sroc::{control::SrOsc, model::robots, spatial::Vec3};
/// use sroc_sim::{simulate, trajectory::{MoveFrame, Segment, Trajectory}, Simulation};
/// let arm = robots::planar2();
/// let q0 = arm.pose("bent").unwrap();
/// let path = [
///     Segment::Cartesian { duration: 0.5, translation: Vec3::new(0.05, 0.0, 0.0), axis: Vec3::z(), angle: 0.0, frame: MoveFrame::Base },
///     Segment::Hold { duration: 1.0 },
/// ];
/// let trajectory = Trajectory::new(&arm, &q0, &path);
/// let mut sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
/// let (records, summary) = simulate(&mut sim).unwrap();
/// assert_eq!(records.len(), 1501); // 1.5 s at 1 kHz, both ends
/// assert!(!summary.diverged && summary.max_position_error_m < 1e-3);
/// ```
pub fn simulate(sim: &mut Simulation) -> Result<(Vec<Record>, Summary), SimError> {
    let Timing { substeps, ticks } = sim.validate()?;
    let preview = sim.controller.preview_horizon();
    let n = sim.model.dof();
    let cp = Point::control_point(&sim.model);
    let axes = sim.model.task_axes();
    let mut rng = Rng(sim.noise.seed.max(1).wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let mut records = Vec::with_capacity(ticks + 1);
    // Commands waiting to be applied (delay line; the plant starts with zero torque).
    let mut pending = [JVec::zeros(); MAX_DELAY_TICKS];
    let mut q_ref = sim.plant.q;
    let mut diagnosis = None;
    let tau_max: Vec<f64> = sim.model.joints().iter().map(|j| j.limits.torque).collect();
    let mut saturated_ticks = 0usize;
    for k in 0..=ticks {
        let t = k as f64 * sim.control_dt;
        let mut meas = JointState { q: sim.plant.q, qd: sim.plant.qd };
        if sim.noise.q_std > 0.0 || sim.noise.qd_std > 0.0 {
            for i in 0..n {
                meas.q[i] += sim.noise.q_std * rng.gauss();
                meas.qd[i] += sim.noise.qd_std * rng.gauss();
            }
        }
        let reference = sim.trajectory.reference_with_preview(&sim.model, t, preview);
        let out = sim.controller.tick(&sim.model, &meas, &reference);
        let mut tau = match out.kind {
            CommandKind::Torque => out.command,
            CommandKind::Velocity => {
                q_ref += out.command * sim.control_dt;
                let (kp, kd) = sim.inner_gains;
                crba(&sim.model, &meas.q) * ((q_ref - meas.q) * kp + (out.command - meas.qd) * kd)
                    + nonlinear_effects(&sim.model, &meas.q, &meas.qd)
            }
        };
        if sim.delay_ticks > 0 {
            let slot = k % sim.delay_ticks;
            std::mem::swap(&mut tau, &mut pending[slot]);
        }
        let mut saturated = false;
        if sim.saturation == Saturation::AtLimits {
            for i in 0..n {
                let c = tau[i].clamp(-tau_max[i], tau_max[i]);
                saturated |= c != tau[i];
                tau[i] = c;
            }
        }
        saturated_ticks += saturated as usize;
        // Record the plant state at this tick.
        let kin = forward_kinematics(&sim.plant.model, &sim.plant.q);
        let (r, p) = kin.point_frame(&sim.plant.model, &cp);
        let st = region_state(&sim.model, &kin);
        let mut active = [false; MAX_SINGULARITIES];
        for e in st.entries() {
            active[e.index] = e.active;
        }
        let qd_now = sim.plant.qd;
        let q_now = sim.plant.q;
        // Plant sub-steps with the torque held (zero-order hold).
        let mut accel = (0.0, 0.0);
        let mut failed = None;
        if k < ticks {
            for s in 0..substeps {
                match sim.plant.step(&tau, sim.plant_dt) {
                    Ok(qdd) => {
                        if s == 0 {
                            let j = jacobian(&sim.plant.model, &kin, &cp, Expressed::Base);
                            let a = j * qdd + bias_acceleration(&sim.plant.model, &kin, &qd_now, &cp);
                            accel = (a.fixed_rows::<3>(0).norm(), a.fixed_rows::<3>(3).norm());
                        }
                    }
                    Err(e) => {
                        failed = Some(format!("forward dynamics failed at t = {t:.4} s: {e}"));
                        break;
                    }
                }
            }
        }
        records.push(Record {
            t,
            q: q_now,
            qd: qd_now,
            tau,
            position: p,
            position_desired: reference.position,
            rotation: r,
            rotation_desired: reference.rotation,
            position_error: task_position_error(&axes, &(reference.position - p)),
            orientation_error: task_orientation_error(&axes, &r, &reference.rotation),
            active,
            in_region: st.any_active(),
            health: out.diagnostics.health,
            task_rank: out.diagnostics.task_rank,
            linear_accel: accel.0,
            angular_accel: accel.1,
        });
        let speed = sim.plant.qd.amax();
        if failed.is_some() {
            diagnosis = failed;
        } else if !(sim.plant.q.iter().chain(sim.plant.qd.iter()).all(|x| x.is_finite())) {
            diagnosis = Some(format!("state became non-finite at t = {t:.4} s"));
        } else if speed > 50.0 {
            diagnosis = Some(format!("joint speed {speed:.1} rad/s exceeded 50 rad/s at t = {t:.4} s"));
        }
        if diagnosis.is_some() {
            break;
        }
    }
    let summary = summarise(sim, &records, diagnosis, saturated_ticks);
    Ok((records, summary))
}

/// Position error over the controlled linear axes only (m).
pub fn task_position_error(axes: &TaskAxes, e: &Vec3) -> f64 {
    (0..3).filter(|k| axes.0[*k]).map(|k| e[k] * e[k]).sum::<f64>().sqrt()
}

/// Orientation error over the controlled angular axes (rad): the rotation angle between `r` and
/// `r_d` when all three are controlled, `asin` of the controlled components of `δΦ` (eq. 25)
/// when only some are (a planar arm's `ωz`), 0 when none are.
pub fn task_orientation_error(axes: &TaskAxes, r: &Mat3, r_d: &Mat3) -> f64 {
    let controlled = (3..6).filter(|k| axes.0[*k]).count();
    match controlled {
        0 => 0.0,
        3 => rotation_angle(r, r_d),
        _ => {
            let e = sroc::spatial::orientation_error(r, r_d);
            (3..6).filter(|k| axes.0[*k]).map(|k| e[k - 3] * e[k - 3]).sum::<f64>().sqrt().min(1.0).asin()
        }
    }
}

fn summarise(sim: &Simulation, rec: &[Record], diagnosis: Option<String>, saturated_ticks: usize) -> Summary {
    let n = sim.model.dof();
    let count = rec.len().max(1) as f64;
    let fold = |f: &dyn Fn(&Record) -> f64| rec.iter().map(f).fold(0.0, f64::max);
    let rms = |f: &dyn Fn(&Record) -> f64| (rec.iter().map(|r| f(r).powi(2)).sum::<f64>() / count).sqrt();
    let mut exit_err: Option<(f64, f64)> = None;
    let mut exit_acc: Option<(f64, f64)> = None;
    let mut exits = 0;
    let window = (0.1 / sim.control_dt).round() as usize;
    for i in 1..rec.len() {
        if rec[i - 1].in_region && !rec[i].in_region {
            exits += 1;
            let e = exit_err.unwrap_or((0.0, 0.0));
            exit_err = Some((e.0.max(rec[i].position_error), e.1.max(rec[i].orientation_error)));
            let mut a = exit_acc.unwrap_or((0.0, 0.0));
            for r in rec.iter().skip(i).take(window) {
                a = (a.0.max(r.linear_accel), a.1.max(r.angular_accel));
            }
            exit_acc = Some(a);
        }
    }
    let hold_drift = sim.trajectory.holds().last().map(|(t0, t1)| {
        let inside: Vec<&Record> = rec.iter().filter(|r| r.t >= *t0 + 0.5 * (t1 - t0) - 1e-12 && r.t <= *t1 + 1e-12).collect();
        match inside.first() {
            Some(first) => inside.iter().map(|r| (r.q - first.q).amax()).fold(0.0, f64::max),
            None => 0.0,
        }
    });
    let last = rec.last();
    Summary {
        controller: sim.controller.name().to_string(),
        diverged: diagnosis.is_some(),
        diagnosis,
        duration_s: last.map_or(0.0, |r| r.t),
        max_position_error_m: fold(&|r| r.position_error),
        rms_position_error_m: rms(&|r| r.position_error),
        max_orientation_error_rad: fold(&|r| r.orientation_error),
        rms_orientation_error_rad: rms(&|r| r.orientation_error),
        max_abs_torque_nm: (0..n).map(|i| rec.iter().map(|r| r.tau[i].abs()).fold(0.0, f64::max)).collect(),
        saturated_fraction: saturated_ticks as f64 / count,
        max_joint_speed_rad_s: fold(&|r| r.qd.amax()),
        time_in_region_s: rec.iter().filter(|r| r.in_region).count() as f64 * sim.control_dt,
        region_exits: exits,
        exit_error_m: exit_err.map(|e| e.0),
        exit_error_rad: exit_err.map(|e| e.1),
        exit_peak_accel_m_s2: exit_acc.map(|a| a.0),
        exit_peak_angular_accel_rad_s2: exit_acc.map(|a| a.1),
        hold_drift_rad: hold_drift,
        final_position_error_m: last.map_or(0.0, |r| r.position_error),
        final_orientation_error_rad: last.map_or(0.0, |r| r.orientation_error),
        unhealthy_ticks: rec.iter().filter(|r| r.health != Health::Ok).count(),
    }
}

/// The step counts of a validated [`Simulation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// Plant steps per control tick (`control_dt / plant_dt`).
    pub substeps: usize,
    /// Control ticks after the initial one (`duration / control_dt`).
    pub ticks: usize,
}

impl Simulation {
    /// Checks the settings (the one place they are validated; keys as in scenario files): both
    /// periods in `(0, 0.1]` s with `plant_dt` dividing `control_dt`, a finite positive
    /// duration, at most one tick of delay.
    ///
    /// ```
    /// use sroc::{control::SrOsc, model::robots};
    /// use sroc_sim::{trajectory::{Segment, Trajectory}, Simulation};
    /// let arm = robots::planar2();
    /// let q0 = arm.pose("bent").unwrap();
    /// let trajectory = Trajectory::new(&arm, &q0, &[Segment::Hold { duration: 1.0 }]);
    /// let mut sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
    /// assert_eq!(sim.validate().unwrap().substeps, 5); // 1 ms control, 0.2 ms plant
    /// sim.plant_dt = 3e-4;
    /// assert!(sim.validate().unwrap_err().to_string().starts_with("rates.plant_dt"));
    /// ```
    pub fn validate(&self) -> Result<Timing, SimError> {
        let invalid = |key: &str, message: String| SimError::Invalid { key: key.into(), message };
        for (k, v) in [("rates.control_dt", self.control_dt), ("rates.plant_dt", self.plant_dt)] {
            if !(v.is_finite() && v > 0.0 && v <= 0.1) {
                return Err(invalid(k, format!("a period in (0, 0.1] s, got {v}")));
            }
        }
        let sub = self.control_dt / self.plant_dt;
        if (sub - sub.round()).abs() > 1e-9 * sub || sub.round() < 1.0 {
            return Err(invalid("rates.plant_dt", format!("must divide control_dt = {} s", self.control_dt)));
        }
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            return Err(invalid("duration", format!("a positive number of seconds, got {}", self.duration)));
        }
        if self.delay_ticks > MAX_DELAY_TICKS {
            return Err(invalid("plant.delay_ticks", format!("0 to {MAX_DELAY_TICKS} ticks, got {}", self.delay_ticks)));
        }
        Ok(Timing { substeps: sub.round() as usize, ticks: (self.duration / self.control_dt).round() as usize })
    }

    /// A simulation with common defaults: RK4 plant identical to the model, 1 kHz control,
    /// 0.2 ms plant step, saturation at the limits, no noise, no delay.
    pub fn new(model: Model, q0: JVec, controller: Box<dyn Controller + Send>, trajectory: Trajectory) -> Self {
        let duration = trajectory.duration();
        Simulation {
            plant: Plant::new(model.clone(), q0, Integrator::Rk4),
            model,
            controller,
            trajectory,
            duration,
            control_dt: 1e-3,
            plant_dt: 2e-4,
            saturation: Saturation::AtLimits,
            noise: Noise::default(),
            delay_ticks: 0,
            inner_gains: (400.0, 40.0),
        }
    }

    /// The summary of `records` of a run of this set-up, computed by the same code as
    /// [`simulate`]'s: for loops closed elsewhere (another simulator as the plant) that record
    /// their ticks as [`Record`]s. `diagnosis` says why the run stopped early (`None`: it ran to
    /// the end); `saturated_ticks` counts the ticks with a clamped joint torque.
    pub fn summarise(&self, records: &[Record], diagnosis: Option<String>, saturated_ticks: usize) -> Summary {
        summarise(self, records, diagnosis, saturated_ticks)
    }
}

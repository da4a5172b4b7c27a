//! The closed loop: controller at the control period with zero-order hold, plant sub-steps,
//! torque saturation, measurement noise, an optional tick of delay, divergence detection, and the
//! metrics of the run, accumulated online ([`Metrics`]) while each tick's [`Record`] goes to a
//! [`RecordSink`] ([`simulate_streamed`]), so that memory does not grow with the duration.
//!
//! # Bounds
//!
//! [`Simulation::validate`] refuses, naming the keys of a scenario file, any run whose cost is
//! beyond a stated bound: a control period outside `[`[`MIN_CONTROL_DT`]`, `[`MAX_PERIOD`]`]` s,
//! more than [`MAX_SUBSTEPS`] plant steps per control tick, more than [`MAX_TICKS`] control
//! ticks or more than [`MAX_PLANT_STEPS`] plant steps in all. On one core of a 2020s machine a
//! PUMA 560 tick with the default five RK4 sub-steps takes 25 to 35 µs, so the largest accepted
//! run takes about 10 minutes (the default rates then simulate 2·10⁴ s).

use crate::plant::{Integrator, Plant};
use crate::scenario::num;
use crate::sink::RecordSink;
use crate::trajectory::Trajectory;
use sroc::control::DEFAULT_SIGMA0;
use sroc::control::{CommandKind, Controller, Health, JointState};
use sroc::dynamics::{crba, forward_dynamics, nonlinear_effects};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{JointKind, Model, TaskAxes, MAX_SINGULARITIES};
use sroc::singularity::{region_state, svd_region_active};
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
    /// The [`RecordSink`] failed (e.g. the disk is full); the run was stopped.
    #[error("writing the records: {0}")]
    Sink(std::io::Error),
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

/// Shortest control period (s): 100 kHz, beyond any robot controller.
pub const MIN_CONTROL_DT: f64 = 1e-5;
/// Longest control or plant period (s).
pub const MAX_PERIOD: f64 = 0.1;
/// Most plant steps per control tick (`control_dt / plant_dt`).
pub const MAX_SUBSTEPS: usize = 1000;
/// Most control ticks of a run (`duration / control_dt`): 2·10⁴ s at 1 kHz.
pub const MAX_TICKS: usize = 20_000_000;
/// Most plant steps of a run (`duration / plant_dt`): about 10 minutes of computing.
pub const MAX_PLANT_STEPS: usize = 100_000_000;
/// Most control ticks [`simulate`] keeps in memory (about 90 MB of records).
pub const MAX_COLLECTED_TICKS: usize = 200_000;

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
    /// Any singularity active (for a robot without a catalog: the SVD region of the
    /// singularity-robust controllers, `σ_min ≤ σ0` with σ0 = [`DEFAULT_SIGMA0`]).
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

impl Record {
    /// The name of the first non-finite quantity of the record, if any.
    pub fn non_finite(&self) -> Option<&'static str> {
        let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let named: [(&'static str, bool); 9] = [
            ("time", self.t.is_finite()),
            ("joint state", all(self.q.as_slice()) && all(self.qd.as_slice())),
            ("torque", all(self.tau.as_slice())),
            ("control-point pose", all(self.position.as_slice()) && all(self.rotation.as_slice())),
            ("reference pose", all(self.position_desired.as_slice()) && all(self.rotation_desired.as_slice())),
            ("position error", self.position_error.is_finite()),
            ("orientation error", self.orientation_error.is_finite()),
            ("linear acceleration", self.linear_accel.is_finite()),
            ("angular acceleration", self.angular_accel.is_finite()),
        ];
        named.iter().find(|(_, ok)| !ok).map(|(what, _)| *what)
    }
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
    /// Ticks at which some joint was outside its position limits.
    pub joint_limit_violations: usize,
    /// Largest distance of a joint outside its position limits (rad, or m for a prismatic
    /// joint); 0 if none was.
    pub max_limit_excess_rad: f64,
    /// Largest `|q̇ᵢ| / q̇_max,i` over the joints with a finite velocity limit (above 1: a limit
    /// was exceeded); 0 if no joint has one.
    pub max_speed_ratio: f64,
    /// The Coulomb friction magnitudes the controller's momentum observer learnt by the end of
    /// the run (N·m per joint; `friction = "coulomb"`, [`sroc::control::FrictionEstimate`]);
    /// `None` without that estimate.
    pub coulomb_estimate_nm: Option<Vec<f64>>,
}

impl Summary {
    /// The name of the first non-finite number of the summary, if any (none is expected: the
    /// records it is computed from are finite; writers check it before writing).
    pub fn non_finite(&self) -> Option<&'static str> {
        let opt = |v: Option<f64>| v.map_or(true, f64::is_finite);
        let named: [(&'static str, bool); 16] = [
            ("duration_s", self.duration_s.is_finite()),
            ("max_position_error_m", self.max_position_error_m.is_finite()),
            ("rms_position_error_m", self.rms_position_error_m.is_finite()),
            ("max_orientation_error_rad", self.max_orientation_error_rad.is_finite()),
            ("rms_orientation_error_rad", self.rms_orientation_error_rad.is_finite()),
            ("max_abs_torque_nm", self.max_abs_torque_nm.iter().all(|x| x.is_finite())),
            ("saturated_fraction", self.saturated_fraction.is_finite()),
            ("max_joint_speed_rad_s", self.max_joint_speed_rad_s.is_finite()),
            ("time_in_region_s", self.time_in_region_s.is_finite()),
            ("exit_error_m / exit_error_rad", opt(self.exit_error_m) && opt(self.exit_error_rad)),
            ("exit_peak_accel", opt(self.exit_peak_accel_m_s2) && opt(self.exit_peak_angular_accel_rad_s2)),
            ("hold_drift_rad", opt(self.hold_drift_rad)),
            ("final errors", self.final_position_error_m.is_finite() && self.final_orientation_error_rad.is_finite()),
            ("max_limit_excess_rad", self.max_limit_excess_rad.is_finite()),
            ("max_speed_ratio", self.max_speed_ratio.is_finite()),
            ("coulomb_estimate_nm", self.coulomb_estimate_nm.as_ref().map_or(true, |v| v.iter().all(|x| x.is_finite()))),
        ];
        named.iter().find(|(_, ok)| !ok).map(|(what, _)| *what)
    }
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

/// Runs the simulation and returns every record with the summary: the convenient form for short
/// runs (tests, the demo, campaigns of short scenarios). It keeps all records in memory (about
/// 450 bytes a tick), so it refuses runs of more than [`MAX_COLLECTED_TICKS`] control ticks;
/// longer runs go through [`simulate_streamed`] with a [`RecordSink`] (a CSV writer, a
/// [`Decimated`](crate::Decimated) collector for plots, or `()`), whose memory does not grow with the duration.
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
    let timing = sim.validate()?;
    if timing.ticks >= MAX_COLLECTED_TICKS {
        return Err(SimError::Invalid {
            key: "duration".into(),
            message: format!(
                "simulate() keeps every record in memory and takes at most {MAX_COLLECTED_TICKS} control ticks \
                 (duration / rates.control_dt), got {} ({} s at {} s); use simulate_streamed with a RecordSink",
                timing.ticks + 1,
                sim.duration,
                sim.control_dt
            ),
        });
    }
    let mut records = Vec::with_capacity(timing.ticks + 1);
    let summary = simulate_streamed(sim, &mut records)?;
    Ok((records, summary))
}

/// Runs the simulation, handing each control tick's [`Record`] to `sink` as it is computed
/// (in order, once each), and returns the summary. The metrics are accumulated online
/// ([`Metrics`]), so memory does not depend on the duration; the cost is bounded by
/// [`Simulation::validate`] ([`MAX_TICKS`], [`MAX_PLANT_STEPS`], [`MAX_SUBSTEPS`]).
///
/// A record is only emitted when every number in it is finite: a tick whose torque or
/// acceleration is not finite ends the run as diverged, like a non-finite state.
///
/// ```
/// use sroc::{control::SrOsc, model::robots};
/// use sroc_sim::{simulate_streamed, trajectory::{Segment, Trajectory}, Decimated, Simulation};
/// let arm = robots::planar2();
/// let q0 = arm.pose("bent").unwrap();
/// let trajectory = Trajectory::new(&arm, &q0, &[Segment::Hold { duration: 3.0 }]);
/// let mut sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
/// let mut plot = Decimated::new(1000); // at most 1000 records kept, whatever the duration
/// let summary = simulate_streamed(&mut sim, &mut plot).unwrap();
/// assert_eq!(summary.duration_s, 3.0);
/// let kept = plot.into_records();
/// assert!(kept.len() <= 1001 && kept.last().unwrap().t == 3.0);
/// ```
pub fn simulate_streamed(sim: &mut Simulation, sink: &mut dyn RecordSink) -> Result<Summary, SimError> {
    let timing = sim.validate()?;
    let Timing { substeps, ticks } = timing;
    sink.begin(&timing).map_err(SimError::Sink)?;
    let preview = sim.controller.preview_horizon();
    let n = sim.model.dof();
    let cp = Point::control_point(&sim.model);
    let axes = sim.model.task_axes();
    let mut rng = Rng(sim.noise.seed.max(1).wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let mut metrics = Metrics::new(sim);
    // Commands waiting to be applied (delay line; the plant starts with zero torque).
    let mut pending = [JVec::zeros(); MAX_DELAY_TICKS];
    let mut q_ref = sim.plant.q;
    let mut diagnosis = None;
    let tau_max: Vec<f64> = sim.model.joints().iter().map(|j| j.limits.torque).collect();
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
                    + sim.model.friction_torque(&meas.qd)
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
        // Record the plant state at this tick.
        let kin = forward_kinematics(&sim.plant.model, &sim.plant.q);
        let (r, p) = kin.point_frame(&sim.plant.model, &cp);
        let (active, in_region) = regions(&sim.model, &kin);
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
        let record = Record {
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
            in_region,
            health: out.diagnostics.health,
            task_rank: out.diagnostics.task_rank,
            linear_accel: accel.0,
            angular_accel: accel.1,
        };
        if let Some(what) = record.non_finite() {
            diagnosis = Some(format!("{what} became non-finite at t = {t:.4} s"));
            break;
        }
        metrics.push(&record, saturated);
        sink.record(&record).map_err(SimError::Sink)?;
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
    sink.finish().map_err(SimError::Sink)?;
    let mut summary = metrics.summary(sim.controller.name(), diagnosis);
    summary.coulomb_estimate_nm = coulomb_estimate(sim);
    Ok(summary)
}

/// The controller's learnt Coulomb friction, over the model's joints (finite, or `None`).
fn coulomb_estimate(sim: &Simulation) -> Option<Vec<f64>> {
    let f = sim.controller.coulomb_estimate()?;
    let v = f.as_slice()[..sim.model.dof()].to_vec();
    v.iter().all(|x| x.is_finite()).then_some(v)
}

/// The singular regions a record reports at the plant's configuration `kin`: which catalog
/// entries of `model` are active, and whether any region is (for a robot without a catalog:
/// the SVD region `σ_min ≤ σ0` of the singularity-robust controllers, σ0 = [`DEFAULT_SIGMA0`]).
pub fn regions(model: &Model, kin: &sroc::kinematics::Kinematics) -> ([bool; MAX_SINGULARITIES], bool) {
    let st = region_state(model, kin);
    let mut active = [false; MAX_SINGULARITIES];
    for e in st.entries() {
        active[e.index] = e.active;
    }
    let in_region = if model.singularities().is_empty() { svd_region_active(model, kin, DEFAULT_SIGMA0) } else { st.any_active() };
    (active, in_region)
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

/// The run's metrics, accumulated online one [`Record`] at a time (what [`simulate_streamed`]
/// turns into the [`Summary`]); memory is constant in the duration. Each metric is computed in
/// the same order and with the same operations as a pass over all records would, so the
/// summary does not depend on whether the records were kept.
#[derive(Debug, Clone)]
pub struct Metrics {
    n: usize,
    control_dt: f64,
    /// Ticks in the 100 ms after a region exit.
    window: usize,
    /// Second half of the last hold, `[from, to]` (s), with its rounding allowance.
    hold: Option<(f64, f64)>,
    lower: JVec,
    upper: JVec,
    velocity: JVec,
    count: usize,
    max_position_error: f64,
    sum_position_error2: f64,
    max_orientation_error: f64,
    sum_orientation_error2: f64,
    max_abs_torque: JVec,
    saturated: usize,
    max_speed: f64,
    in_region: usize,
    exits: usize,
    exit_error: Option<(f64, f64)>,
    exit_accel: Option<(f64, f64)>,
    window_left: usize,
    previous_in_region: Option<bool>,
    hold_start: Option<JVec>,
    hold_drift: f64,
    last: Option<(f64, f64, f64)>,
    unhealthy: usize,
    limit_violations: usize,
    max_limit_excess: f64,
    max_speed_ratio: f64,
}

impl Metrics {
    /// An empty accumulator for `sim` (its joints, limits, control period and last hold).
    pub fn new(sim: &Simulation) -> Metrics {
        let n = sim.model.dof();
        let (mut lower, mut upper, mut velocity) = (JVec::zeros(), JVec::zeros(), JVec::zeros());
        for (i, j) in sim.model.joints().iter().enumerate() {
            lower[i] = j.limits.lower;
            upper[i] = j.limits.upper;
            velocity[i] = j.limits.velocity;
        }
        Metrics {
            n,
            control_dt: sim.control_dt,
            window: (0.1 / sim.control_dt).round() as usize,
            hold: sim.trajectory.holds().last().map(|(t0, t1)| (*t0 + 0.5 * (t1 - t0) - 1e-12, *t1 + 1e-12)),
            lower,
            upper,
            velocity,
            count: 0,
            max_position_error: 0.0,
            sum_position_error2: 0.0,
            max_orientation_error: 0.0,
            sum_orientation_error2: 0.0,
            max_abs_torque: JVec::zeros(),
            saturated: 0,
            max_speed: 0.0,
            in_region: 0,
            exits: 0,
            exit_error: None,
            exit_accel: None,
            window_left: 0,
            previous_in_region: None,
            hold_start: None,
            hold_drift: 0.0,
            last: None,
            unhealthy: 0,
            limit_violations: 0,
            max_limit_excess: 0.0,
            max_speed_ratio: 0.0,
        }
    }

    /// Adds the next tick; `saturated` says whether a torque was clamped at it.
    pub fn push(&mut self, r: &Record, saturated: bool) {
        self.count += 1;
        self.max_position_error = self.max_position_error.max(r.position_error);
        self.sum_position_error2 += r.position_error.powi(2);
        self.max_orientation_error = self.max_orientation_error.max(r.orientation_error);
        self.sum_orientation_error2 += r.orientation_error.powi(2);
        for i in 0..self.n {
            self.max_abs_torque[i] = self.max_abs_torque[i].max(r.tau[i].abs());
        }
        self.saturated += saturated as usize;
        self.max_speed = self.max_speed.max(r.qd.amax());
        self.in_region += r.in_region as usize;
        if self.previous_in_region == Some(true) && !r.in_region {
            self.exits += 1;
            let e = self.exit_error.unwrap_or((0.0, 0.0));
            self.exit_error = Some((e.0.max(r.position_error), e.1.max(r.orientation_error)));
            self.exit_accel = Some(self.exit_accel.unwrap_or((0.0, 0.0)));
            self.window_left = self.window;
        }
        if self.window_left > 0 {
            self.window_left -= 1;
            if let Some(a) = &mut self.exit_accel {
                *a = (a.0.max(r.linear_accel), a.1.max(r.angular_accel));
            }
        }
        self.previous_in_region = Some(r.in_region);
        if let Some((from, to)) = self.hold {
            if r.t >= from && r.t <= to {
                let first = *self.hold_start.get_or_insert(r.q);
                self.hold_drift = self.hold_drift.max((r.q - first).amax());
            }
        }
        self.last = Some((r.t, r.position_error, r.orientation_error));
        self.unhealthy += (r.health != Health::Ok) as usize;
        let mut violated = false;
        for i in 0..self.n {
            let excess = (self.lower[i] - r.q[i]).max(r.q[i] - self.upper[i]);
            if excess > 0.0 {
                violated = true;
                self.max_limit_excess = self.max_limit_excess.max(excess);
            }
            if self.velocity[i].is_finite() {
                self.max_speed_ratio = self.max_speed_ratio.max(r.qd[i].abs() / self.velocity[i]);
            }
        }
        self.limit_violations += violated as usize;
    }

    /// Ticks added so far.
    pub fn ticks(&self) -> usize {
        self.count
    }

    /// The summary of the ticks added so far; `diagnosis` says why the run diverged, if it did.
    pub fn summary(&self, controller: &str, diagnosis: Option<String>) -> Summary {
        let count = self.count.max(1) as f64;
        Summary {
            controller: controller.to_string(),
            diverged: diagnosis.is_some(),
            diagnosis,
            duration_s: self.last.map_or(0.0, |l| l.0),
            max_position_error_m: self.max_position_error,
            rms_position_error_m: (self.sum_position_error2 / count).sqrt(),
            max_orientation_error_rad: self.max_orientation_error,
            rms_orientation_error_rad: (self.sum_orientation_error2 / count).sqrt(),
            max_abs_torque_nm: self.max_abs_torque.as_slice()[..self.n].to_vec(),
            saturated_fraction: self.saturated as f64 / count,
            max_joint_speed_rad_s: self.max_speed,
            time_in_region_s: self.in_region as f64 * self.control_dt,
            region_exits: self.exits,
            exit_error_m: self.exit_error.map(|e| e.0),
            exit_error_rad: self.exit_error.map(|e| e.1),
            exit_peak_accel_m_s2: self.exit_accel.map(|a| a.0),
            exit_peak_angular_accel_rad_s2: self.exit_accel.map(|a| a.1),
            hold_drift_rad: self.hold.map(|_| self.hold_drift),
            final_position_error_m: self.last.map_or(0.0, |l| l.1),
            final_orientation_error_rad: self.last.map_or(0.0, |l| l.2),
            unhealthy_ticks: self.unhealthy,
            joint_limit_violations: self.limit_violations,
            max_limit_excess_rad: self.max_limit_excess,
            max_speed_ratio: self.max_speed_ratio,
            coulomb_estimate_nm: None,
        }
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

impl Timing {
    /// Plant steps of the whole run (`ticks × substeps`).
    pub fn plant_steps(&self) -> usize {
        self.ticks.saturating_mul(self.substeps)
    }
}

impl Simulation {
    /// Checks the settings (the one place they are validated; keys as in scenario files): the
    /// control period in `[`[`MIN_CONTROL_DT`]`, `[`MAX_PERIOD`]`]` s, the plant step in
    /// `(0, `[`MAX_PERIOD`]`]` s dividing it into at most [`MAX_SUBSTEPS`] steps, a finite
    /// positive duration of at most [`MAX_TICKS`] control ticks and [`MAX_PLANT_STEPS`] plant
    /// steps, at most [`MAX_DELAY_TICKS`] ticks of delay, the plant starting inside every
    /// joint's position limits (key `initial`, naming the joint from 1), and a plant whose
    /// joint-space inertia is positive definite there (key `robot`: a chain without inertial
    /// parameters cannot be simulated).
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
    /// sim.plant_dt = 2e-4;
    /// sim.duration = 1e5; // 10⁸ ticks: refused, naming the keys and the bound
    /// let e = sim.validate().unwrap_err().to_string();
    /// assert!(e.starts_with("duration") && e.contains("rates.control_dt") && e.contains("20000000"), "{e}");
    /// ```
    pub fn validate(&self) -> Result<Timing, SimError> {
        let invalid = |key: &str, message: String| SimError::Invalid { key: key.into(), message };
        let (c, p) = (self.control_dt, self.plant_dt);
        let (cs, ps, ds) = (num(c), num(p), num(self.duration));
        if !(c.is_finite() && (MIN_CONTROL_DT..=MAX_PERIOD).contains(&c)) {
            return Err(invalid("rates.control_dt", format!("a period in [{MIN_CONTROL_DT:e}, {MAX_PERIOD}] s, got {cs}")));
        }
        if !(p.is_finite() && p > 0.0 && p <= MAX_PERIOD) {
            return Err(invalid("rates.plant_dt", format!("a period in (0, {MAX_PERIOD}] s, got {ps}")));
        }
        let sub = c / p;
        if sub > MAX_SUBSTEPS as f64 + 0.5 {
            return Err(invalid(
                "rates.plant_dt",
                format!(
                    "at most {MAX_SUBSTEPS} plant steps per control tick (rates.control_dt / rates.plant_dt), got {sub:.4e} \
                     (control_dt = {cs} s, plant_dt = {ps} s)"
                ),
            ));
        }
        if (sub - sub.round()).abs() > 1e-9 * sub || sub.round() < 1.0 {
            return Err(invalid("rates.plant_dt", format!("must divide control_dt = {cs} s")));
        }
        let d = self.duration;
        if !(d > 0.0 && d.is_finite()) {
            return Err(invalid("duration", format!("a positive number of seconds, got {ds}")));
        }
        let substeps = sub.round() as usize;
        let ticks = (d / c).round();
        let steps = ticks * substeps as f64;
        if ticks > MAX_TICKS as f64 || steps > MAX_PLANT_STEPS as f64 {
            return Err(invalid(
                "duration",
                format!(
                    "the run would take {ticks:.3e} control ticks (duration / rates.control_dt = {ds} s / {cs} s) and {steps:.3e} plant \
                     steps (rates.plant_dt = {ps} s); the bounds are {MAX_TICKS} ticks and {MAX_PLANT_STEPS} plant steps \
                     (about 10 minutes of computing): shorten duration or lengthen rates.control_dt / rates.plant_dt"
                ),
            ));
        }
        if self.delay_ticks > MAX_DELAY_TICKS {
            return Err(invalid("plant.delay_ticks", format!("0 to {MAX_DELAY_TICKS} ticks, got {}", self.delay_ticks)));
        }
        for (i, j) in self.model.joints().iter().enumerate() {
            let q = self.plant.q[i];
            if q < j.limits.lower || q > j.limits.upper {
                let unit = match j.kind {
                    JointKind::Revolute => "rad",
                    JointKind::Prismatic => "m",
                };
                return Err(invalid(
                    "initial",
                    format!(
                        "joint {} ('{}') starts at {q} {unit}, outside its position limits [{}, {}] {unit}",
                        i + 1,
                        j.name,
                        j.limits.lower,
                        j.limits.upper
                    ),
                ));
            }
        }
        // A plant without mass or inertia on some joint cannot be simulated (its forward dynamics
        // has no solution): refused here rather than diverging at the first tick.
        let a = crba(&self.plant.model, &self.plant.q);
        for (i, j) in self.plant.model.joints().iter().enumerate() {
            if !(a[(i, i)] > 0.0) {
                return Err(invalid(
                    "robot",
                    format!(
                        "joint {} ('{}') moves no mass, inertia or rotor at the initial configuration (joint-space inertia {}): \
                         the robot cannot be simulated without inertial parameters",
                        i + 1,
                        j.name,
                        a[(i, i)]
                    ),
                ));
            }
        }
        if let Err(e) = forward_dynamics(&self.plant.model, &self.plant.q, &JVec::zeros(), &JVec::zeros()) {
            return Err(invalid("robot", format!("the robot cannot be simulated at the initial configuration: {e}")));
        }
        Ok(Timing { substeps, ticks: ticks as usize })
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
        let mut m = Metrics::new(self);
        for r in records {
            m.push(r, false);
        }
        m.saturated = saturated_ticks;
        let mut summary = m.summary(self.controller.name(), diagnosis);
        summary.coulomb_estimate_nm = coulomb_estimate(self);
        summary
    }
}

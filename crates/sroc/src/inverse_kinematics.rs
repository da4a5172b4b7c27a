//! Inverse kinematics of the control point by damped least squares (Levenberg–Marquardt), on
//! the model's task rows. Allocation-free; used by the singularity-robust controllers to find the
//! configuration branch of a previewed reference pose.
//!
//! One step from `q`, with the task error `e = [p* − p; δΦ(R, R*)]` (eq. 25) packed to the task
//! rows and the task Jacobian `J`:
//!
//! `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`, scaled down so that `max_i |Δq_i| ≤ max_step`.
//!
//! The damping `λ` keeps the step bounded at and near singularities (where the step along a lost
//! direction is zero at first order, so an exactly singular start moves only the controllable
//! directions).

use crate::kinematics::{Kinematics, Point};
use crate::linalg::SmallCholesky;
use crate::model::Model;
use crate::singularity::{task_jacobian_into, TaskJacobian};
use crate::spatial::{orientation_error, JVec, Jac, Mat3, Mat6, Vec3, Vec6};

/// Options of [`inverse_kinematics_step`] and [`inverse_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Damping `λ` (units of the Jacobian's singular values, m or 1).
    pub damping: f64,
    /// Largest joint change per step (rad or m).
    pub max_step: f64,
    /// Convergence: stop when the task error norm is below this.
    pub tolerance: f64,
}

impl Default for IkOptions {
    /// `λ = 0.001`, steps of at most 0.3 rad, tolerance 1e-10.
    fn default() -> Self {
        IkOptions { damping: 0.001, max_step: 0.3, tolerance: 1e-10 }
    }
}

/// The task linearised at one configuration, what every function here starts from: the forward
/// kinematics, the control point's pose, the task Jacobian `J` (packed task rows) and `J Jᵀ`.
/// The branch escape keeps the one of its solution ahead between ticks (`control/branch.rs`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Linearised {
    kin: Kinematics,
    rotation: Mat3,
    position: Vec3,
    tj: TaskJacobian,
    /// `J Jᵀ` (the leading `m × m` block; zero past it).
    jjt: Mat6,
}

impl Default for Linearised {
    /// [`Linearised::empty`].
    fn default() -> Self {
        Linearised::empty()
    }
}

impl Linearised {
    /// Storage for [`Linearised::fill`].
    #[inline]
    pub(crate) fn empty() -> Linearised {
        Linearised {
            kin: Kinematics::empty(),
            rotation: Mat3::identity(),
            position: Vec3::zeros(),
            tj: TaskJacobian { m: 0, rows: [0; 6], j: Jac::zeros(), full: Jac::zeros() },
            jjt: Mat6::zeros(),
        }
    }

    /// At `q`, written over `lin` (≈ 2 kB: each field filled in place, and no value returned
    /// through the stack, which would be copied).
    #[inline]
    pub(crate) fn fill(&mut self, model: &Model, q: &JVec) {
        crate::dynamics::tick_kinematics_into(model, q, &mut self.kin);
        (self.rotation, self.position) = self.kin.point_frame(model, &Point::control_point(model));
        task_jacobian_into(model, &self.kin, &mut self.tj);
        // (The packed rows past m are zero, and so is the block past m × m.) Over the arm's own
        // columns where it has six or fewer: the padding's zero columns would add exact zeros
        // after the same terms, so the product is bit for bit the padded one.
        self.jjt = if model.dof() <= 6 {
            let j6 = self.tj.j.fixed_columns::<6>(0);
            j6 * j6.transpose()
        } else {
            self.tj.j * self.tj.j.transpose()
        };
    }

    /// The Cholesky factor of `J Jᵀ + λ² I` on the task rows (its solves pass the entries past
    /// them through); `None` if it is not positive definite (`λ = 0` at a singular configuration).
    #[inline]
    fn factor(&self, lambda: f64) -> Option<SmallCholesky<6>> {
        SmallCholesky::factor_shifted(&self.jjt, self.tj.m, lambda * lambda)
    }

    /// The task error `[p* − p; δΦ(R, R*)]` packed to the task rows.
    #[inline]
    fn error(&self, position: &Vec3, rotation: &Mat3) -> Vec6 {
        let dp = position - self.position;
        let dphi = orientation_error(&self.rotation, rotation);
        self.tj.pack(&Vec6::new(dp.x, dp.y, dp.z, dphi.x, dphi.y, dphi.z))
    }

    /// The damped least-squares step toward the pose, `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`, or with a
    /// `bias` `d`, `d + Jᵀ (J Jᵀ + λ² I)⁻¹ (e − J d)` (the least-squares step nearest `q + d`),
    /// scaled down to `max_step`; zero where the damped Gram matrix cannot be factorised.
    /// Returns the step and the norm of `e`.
    #[inline]
    pub(crate) fn step(&self, position: &Vec3, rotation: &Mat3, bias: Option<&JVec>, opts: &IkOptions) -> (JVec, f64) {
        let e = self.error(position, rotation);
        let err = e.norm();
        let Some(c) = self.factor(opts.damping) else {
            return (JVec::zeros(), err);
        };
        let j = &self.tj.j;
        let mut dq = match bias {
            None => j.transpose() * c.solve(&e),
            Some(d) => d + j.transpose() * c.solve(&(e - j * d)),
        };
        let big = dq.amax();
        if big > opts.max_step {
            dq *= opts.max_step / big;
        }
        (dq, err)
    }

    /// `det J` of a square task ([`crate::singularity::task_determinant`]).
    #[inline]
    pub(crate) fn task_determinant(&self, model: &Model) -> Option<f64> {
        crate::singularity::task_determinant(model, &self.tj)
    }

    /// `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ`, `q̈ = Jᵀ (J Jᵀ + λ² I)⁻¹ (ẍ − J̇ q̇)` (zero where the damped
    /// Gram matrix cannot be factorised).
    #[inline]
    fn differential(&self, model: &Model, twist: &Vec6, accel: &Vec6, lambda: f64) -> (JVec, JVec) {
        let Some(c) = self.factor(lambda) else {
            return (JVec::zeros(), JVec::zeros());
        };
        let jt = self.tj.j.transpose();
        let qd = jt * c.solve(&self.tj.pack(twist));
        let bias = crate::kinematics::bias_acceleration(model, &self.kin, &qd, &Point::control_point(model));
        let qdd = jt * c.solve(&self.tj.pack(&(accel - bias)));
        (qd, qdd)
    }
}

/// The damped least-squares step at `q` and the task error norm there ([`Linearised::step`]).
#[inline]
fn step_at(model: &Model, q: &JVec, position: &Vec3, rotation: &Mat3, bias: Option<&JVec>, opts: &IkOptions) -> (JVec, f64) {
    let mut lin = Linearised::empty();
    lin.fill(model, q);
    lin.step(position, rotation, bias, opts)
}

/// One damped least-squares step from `q` toward the pose `(position, rotation)` of the control
/// point; returns the new configuration and the task error norm *before* the step.
///
/// ```
/// use sroc::inverse_kinematics::{inverse_kinematics_step, IkOptions};
/// use sroc::kinematics::{forward_kinematics, Point};
/// let puma = sroc::model::robots::puma560();
/// let goal = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let (r, p) = forward_kinematics(&puma, &goal).point_frame(&puma, &Point::control_point(&puma));
/// let start = puma.joint_vector("q", &[0.32, -0.48, 0.41, 0.68, 1.12, -0.41]).unwrap();
/// let (q1, e0) = inverse_kinematics_step(&puma, &start, &p, &r, &IkOptions::default());
/// let (_, e1) = inverse_kinematics_step(&puma, &q1, &p, &r, &IkOptions::default());
/// assert!(e1 < 0.1 * e0); // Gauss–Newton near a regular solution
/// ```
pub fn inverse_kinematics_step(model: &Model, q: &JVec, position: &Vec3, rotation: &Mat3, opts: &IkOptions) -> (JVec, f64) {
    let (dq, err) = step_at(model, q, position, rotation, None, opts);
    (q + dq, err)
}

/// [`inverse_kinematics_step`] biased toward a configuration `toward`: the least-squares step
/// nearest `q + μ (toward − q)` (`μ ∈ [0, 1]`). Where the pose has a unique solution the bias
/// vanishes at convergence; where it has a continuum (a singular pose, a redundant arm) the
/// iteration settles at the solution nearest `toward`.
///
/// ```
/// use sroc::inverse_kinematics::{inverse_kinematics_step_toward, IkOptions};
/// use sroc::kinematics::{forward_kinematics, Point};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap(); // wrist lock: q4 + q6 may change freely
/// let (r, p) = forward_kinematics(&puma, &q).point_frame(&puma, &Point::control_point(&puma));
/// let toward = puma.joint_vector("q", &[0.0, 0.0, 0.0, 0.5, 0.0, -0.5]).unwrap();
/// let mut x = q;
/// for _ in 0..100 {
///     x = inverse_kinematics_step_toward(&puma, &x, &p, &r, &toward, 0.2, &IkOptions::default()).0;
/// }
/// assert!((x - toward).amax() < 1e-6); // the same pose, turned as asked
/// ```
pub fn inverse_kinematics_step_toward(
    model: &Model,
    q: &JVec,
    position: &Vec3,
    rotation: &Mat3,
    toward: &JVec,
    mu: f64,
    opts: &IkOptions,
) -> (JVec, f64) {
    let d = (toward - q) * mu.clamp(0.0, 1.0);
    let (dq, err) = step_at(model, q, position, rotation, Some(&d), opts);
    (q + dq, err)
}

/// Result of [`inverse_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// The configuration reached.
    pub q: JVec,
    /// Task error norm at `q` (m and rad mixed, task rows only).
    pub error: f64,
    /// Steps taken.
    pub iterations: usize,
}

/// Up to `iterations` steps of [`inverse_kinematics_step`] from `seed`; stops early at
/// `opts.tolerance`. Converges to the solution branch the seed lies in.
///
/// ```
/// use sroc::inverse_kinematics::{inverse_kinematics, IkOptions};
/// use sroc::kinematics::{forward_kinematics, Point};
/// let puma = sroc::model::robots::puma560();
/// let goal = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let (r, p) = forward_kinematics(&puma, &goal).point_frame(&puma, &Point::control_point(&puma));
/// let seed = puma.joint_vector("q", &[0.2, -0.4, 0.3, 0.9, 0.9, -0.2]).unwrap();
/// let sol = inverse_kinematics(&puma, &seed, &p, &r, 50, &IkOptions::default());
/// assert!(sol.error < 1e-9 && (sol.q - goal).amax() < 1e-7);
/// ```
pub fn inverse_kinematics(model: &Model, seed: &JVec, position: &Vec3, rotation: &Mat3, iterations: usize, opts: &IkOptions) -> IkSolution {
    let mut q = *seed;
    for i in 0..iterations {
        let (dq, err) = step_at(model, &q, position, rotation, None, opts);
        if err <= opts.tolerance || !dq.iter().all(|x| x.is_finite()) {
            return IkSolution { q, error: err, iterations: i };
        }
        q += dq;
    }
    let (_, err) = step_at(model, &q, position, rotation, None, opts);
    IkSolution { q, error: err, iterations }
}

/// The joint velocity and acceleration that realise the task twist `ẋ` and acceleration `ẍ` of
/// the control point at `q` (damped least squares, task rows only):
/// `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ`, `q̈ = Jᵀ (J Jᵀ + λ² I)⁻¹ (ẍ − J̇ q̇)`.
///
/// ```
/// use sroc::inverse_kinematics::{differential_inverse_kinematics, IkOptions};
/// use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let qd = puma.joint_vector("qd", &[0.1, -0.2, 0.3, 0.1, 0.2, -0.1]).unwrap();
/// let kin = forward_kinematics(&puma, &q);
/// let twist = jacobian(&puma, &kin, &Point::control_point(&puma), Expressed::Base) * qd;
/// let (v, _) = differential_inverse_kinematics(&puma, &q, &twist, &sroc::spatial::Vec6::zeros(), &IkOptions { damping: 0.0, ..Default::default() });
/// assert!((v - qd).amax() < 1e-9);
/// ```
pub fn differential_inverse_kinematics(model: &Model, q: &JVec, twist: &Vec6, accel: &Vec6, opts: &IkOptions) -> (JVec, JVec) {
    let mut lin = Linearised::empty();
    lin.fill(model, q);
    lin.differential(model, twist, accel, opts.damping)
}

/// One tick of tracking a moving pose: the biased step of [`inverse_kinematics_step_toward`]
/// and the differential kinematics of [`differential_inverse_kinematics`] (with damping
/// `diff_damping`), both at `q` from one forward-kinematics pass (the velocity and acceleration
/// are those of the solution the step starts from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// The configuration after the step.
    pub q: JVec,
    /// `q̇ = J⁺ ẋ` at the step's start.
    pub qd: JVec,
    /// `q̈ = J⁺ (ẍ − J̇ q̇)` at the step's start.
    pub qdd: JVec,
}

/// See [`Tracking`]. `toward`, `mu` as in [`inverse_kinematics_step_toward`].
///
/// ```
/// use sroc::inverse_kinematics::*;
/// use sroc::kinematics::{forward_kinematics, Point};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let (r, p) = forward_kinematics(&puma, &q).point_frame(&puma, &Point::control_point(&puma));
/// let zero = sroc::spatial::Vec6::zeros();
/// let t = inverse_kinematics_track(&puma, &q, &p, &r, &zero, &zero, &q, 0.0, &IkOptions::default(), 0.01);
/// assert!((t.q - q).amax() < 1e-12 && t.qd.amax() < 1e-12); // at rest on the solution
/// ```
#[allow(clippy::too_many_arguments)]
pub fn inverse_kinematics_track(
    model: &Model,
    q: &JVec,
    position: &Vec3,
    rotation: &Mat3,
    twist: &Vec6,
    accel: &Vec6,
    toward: &JVec,
    mu: f64,
    opts: &IkOptions,
    diff_damping: f64,
) -> Tracking {
    let mut lin = Linearised::empty();
    lin.fill(model, q);
    track_linearised(model, &lin, q, position, rotation, twist, accel, toward, mu, opts, diff_damping)
}

/// [`inverse_kinematics_track`] from the task already linearised at `q` (`lin`).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn track_linearised(
    model: &Model,
    lin: &Linearised,
    q: &JVec,
    position: &Vec3,
    rotation: &Mat3,
    twist: &Vec6,
    accel: &Vec6,
    toward: &JVec,
    mu: f64,
    opts: &IkOptions,
    diff_damping: f64,
) -> Tracking {
    let d = (toward - q) * mu.clamp(0.0, 1.0);
    let (dq, _) = lin.step(position, rotation, Some(&d), opts);
    let (qd, qdd) = lin.differential(model, twist, accel, diff_damping);
    Tracking { q: q + dq, qd, qdd }
}

//! The configuration branch of a type II escape, and the joint-space target the null motion
//! tracks.
//!
//! At a type II singularity the null motion only turns the lost direction, and it can turn it in
//! either sense; which sense is right depends on where the task is going, not on the measured
//! state (which, exactly at the singularity, says nothing: sensor noise would pick the sense).
//! The branch tracker decides from the reference ahead, then tracks the inverse-kinematics
//! solution of the reference on that branch:
//!
//! 1. **Decision** (when the singularity starts taking part): with `n` the unit joint motion
//!    that a positive push on the associated joint `q_S` produces in the null space of the
//!    collapsed task, the previewed pose `X_H` (the pose `H` seconds ahead,
//!    [`crate::control::Preview`]) is solved by damped least squares
//!    ([`crate::inverse_kinematics`]) from the two seeds `q ± δ n` (`δ` = [`SEED_OFFSET`]),
//!    giving `q*_H₊` and `q*_H₋`. The one nearer the measured `q` (joint distance) is chosen,
//!    unless the two are equally far within [`SYMMETRY_MARGIN`] (the reference does not tell them
//!    apart, e.g. a command purely along the lost direction from exact alignment): then the
//!    positive sense `q*_H₊` is taken, so that the choice never depends on noise.
//! 2. **Commitment** (hysteresis): `q*_H` is moved one damped least-squares step toward the new
//!    previewed pose every tick, so it stays on its branch until no type II singularity takes part
//!    any more, unless it gets out of reach: where some joint of `q*_H` is farther from the
//!    measured `q` than [`FEASIBLE_FRACTION`] of its velocity limit times the horizon (the
//!    branch ahead itself swings, as when a region entered early sees only the near side of a
//!    crossing that misses the singular pose), the decision is taken again from the measured `q`.
//! 3. **Target.** `q*`, the solution of the *current* reference pose reached from `q*_H` at the
//!    decision and then continued from tick to tick, with its velocity and acceleration from the
//!    differential kinematics, `q̇* = J⁺ ẋ_d`, `q̈* = J⁺ (ẍ_d − J̇ q̇*)` at `q*` (damped,
//!    [`crate::inverse_kinematics::differential_inverse_kinematics`]). At an exactly singular
//!    pose the solutions form a continuum along the null motion, and the one reached from `q*_H`
//!    is already turned toward where the previewed motion needs it; near, not at, a singularity
//!    the solution is unique and `q*` follows it. Where following it would need more than
//!    [`FEASIBLE_FRACTION`] of the acceleration the torque headroom gives a joint, or of its velocity limit (the current
//!    pose's solution swings to the other wrist branch faster than the arm can: a crossing that
//!    misses the singular pose), the target **jumps** to `q*_H` without feed-forward for the rest
//!    of the visit: the arm passes the singular region on the branch of the pose ahead, taking
//!    the error along the lost direction instead of a flip it cannot make.
//!
//! 4. **Crossing near, not through, the singularity.** When the current pose's solution (from
//!    `q*_H`, step 3) lies on the arm's side of the locus and `q*_H` on the other (the measure
//!    `s(q)` of the singularity has opposite signs: a catalog factor, or on the SVD source of a
//!    square task `det J`, `SideMeasure`), the reference passes the locus within the
//!    horizon without reaching it: that solution is the one that swings to the other branch
//!    faster than the arm can, and following it first only turns the null motion the wrong way.
//!    The target becomes `q* = q_c + f (q*_H − q_c)`, `f = (1 − |s| / |s_c|)^p`
//!    ([`CROSSING_POWER`]), with `q_c`, `s_c` the configuration and the measure when the crossing
//!    was seen, without feed-forward: the null motion, which moves the task along the removed
//!    direction in proportion to `|s|`, is concentrated where the arm nears the locus; from the
//!    locus on, the target is `q*_H`. (On the UR5 wrist crossing of `scenarios/`, the reference
//!    passes 0.0046 rad from `q5 = 0`: the peak orientation error falls from 8.4 to 4.6 mrad.)
//!
//! The null motion then tracks the target within the null space of the collapsed task:
//! `τ₀ = A (q̈* + k_B (q* − q) + D_B (q̇* − q̇))`, projected by `N_Cᵀ` and scaled into the torque
//! headroom by the controller.

use super::TaskReference;
use crate::inverse_kinematics::{
    inverse_kinematics, inverse_kinematics_step, inverse_kinematics_track, track_linearised, IkOptions, Linearised,
};
use crate::model::{Model, SingularityDecl};
use crate::singularity::measure_value_at;
use crate::spatial::{JVec, Mat3, Vec3};

/// Offset of the two decision seeds along the null motion (rad of joint-space distance).
pub const SEED_OFFSET: f64 = 0.2;
/// Joint-space distance (rad) below which the two candidate branches count as equally far.
pub const SYMMETRY_MARGIN: f64 = 0.05;
/// Fraction of a joint's available acceleration (headroom torque over its inertia), and of its
/// velocity limit, that the target's feed-forward may demand before the target jumps to the
/// branch ahead.
pub const FEASIBLE_FRACTION: f64 = 0.5;
/// Exponent of the crossing schedule `f = (1 − |s| / |s_c|)^p` (module docs, 4): 2 puts three
/// quarters of the null motion in the half of the approach nearest the locus.
pub const CROSSING_POWER: i32 = 2;
/// Inverse-kinematics steps of the decision and of the first target, per solve.
const DECISION_STEPS: usize = 30;
/// Pull `μ` of each tracking step toward `q*_H` (it selects, where the current pose's
/// solutions form a continuum, the one nearest the branch ahead).
const TRACKING_BIAS: f64 = 0.2;

/// The target while the arm approaches a locus the reference passes near (module docs, 4):
/// `q* = q_c + f (q*_H − q_c)`, `f = (1 − |s| / |s_c|)²`, with `q_c`, `s_c` the configuration and
/// the measure when the crossing was seen.
fn crossing_target(seen: &(JVec, f64), s_now: f64, q_ahead: &JVec) -> BranchTarget {
    let (q_seen, s_seen) = seen;
    let f = (1.0 - (s_now.abs() / s_seen.abs()).min(1.0)).powi(CROSSING_POWER);
    BranchTarget { q: q_seen + (q_ahead - q_seen) * f, qd: JVec::zeros(), qdd: JVec::zeros() }
}

/// What the null motion tracks: a configuration with its velocity and acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BranchTarget {
    /// `q*`.
    pub(crate) q: JVec,
    /// `q̇*` (zero after a jump).
    pub(crate) qd: JVec,
    /// `q̈*` (zero after a jump).
    pub(crate) qdd: JVec,
}

/// A signed measure of the tracked singularity: its sign tells the side of the locus.
#[derive(Debug, Clone, Copy)]
pub(crate) enum SideMeasure<'a> {
    /// A catalog entry's factor `s_k(q)`.
    Catalog(&'a SingularityDecl),
    /// `det J` of a square task Jacobian (the SVD source, `m = n`): it changes sign where a
    /// simple singularity's locus is crossed, as `σ_min`, which is never negative, cannot.
    Determinant,
}

impl SideMeasure<'_> {
    /// The measure at `q` (`0` where it cannot be computed). `det J` is taken from the task
    /// linearised at `q`, filled into `lin` (which the caller can then reuse at `q`).
    fn at(&self, model: &Model, q: &JVec, lin: &mut Linearised) -> f64 {
        match self {
            SideMeasure::Catalog(decl) => measure_value_at(model, q, decl),
            SideMeasure::Determinant => {
                lin.fill(model, q);
                lin.task_determinant(model).unwrap_or(0.0)
            }
        }
    }

    /// Whether [`SideMeasure::at`] fills its linearisation.
    fn linearises(&self) -> bool {
        matches!(self, SideMeasure::Determinant)
    }
}

/// The singularity whose branch is tracked, with its signed measure at the measured state: the
/// side of its locus the arm is on. A redundant arm's SVD source has no signed measure
/// (`det(J Jᵀ) ≥ 0`, `σ_min ≥ 0`), and so no side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Side<'a> {
    pub(crate) measure: SideMeasure<'a>,
    pub(crate) now: f64,
}

/// The committed branch (none while no type II singularity takes part).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct BranchTracker {
    /// `q*_H`, the solution of the pose ahead.
    ahead: Option<JVec>,
    /// Storage for the task linearised at `q*_H` by the side test (`det J`), filled in place
    /// from tick to tick: the next tick's step toward the pose ahead starts from it.
    ahead_lin: Linearised,
    /// Whether `ahead_lin` is that of the current `q*_H`.
    ahead_lin_fresh: bool,
    /// `q*`, the solution of the current pose.
    now: Option<JVec>,
    /// Whether the target jumped to `q*_H` in this visit.
    jumped: bool,
    /// A crossing ahead: the configuration and the measure when it was seen, until the arm
    /// reaches the locus.
    crossing: Option<(JVec, f64)>,
}

impl BranchTracker {
    /// Forgets the branch (no type II singularity takes part). The linearisation's storage is
    /// kept, only marked stale: this runs on every tick outside a type II visit, and writing a
    /// fresh 2-kB `Linearised` there would cost every such tick.
    pub(crate) fn reset(&mut self) {
        let BranchTracker { ahead, ahead_lin: _, ahead_lin_fresh, now, jumped, crossing } = self;
        (*ahead, *ahead_lin_fresh, *now, *jumped, *crossing) = (None, false, None, false, None);
    }

    /// The target of this tick (see the module docs). `null_dir` is the null motion of a
    /// positive push on the associated joint; `accel_available` the acceleration each joint can
    /// reach within the torque headroom. `None` if the null motion is degenerate or the solves
    /// fail (the controller then applies no branch term).
    pub(crate) fn update(
        &mut self,
        model: &Model,
        q: &JVec,
        reference: &TaskReference,
        null_dir: &JVec,
        accel_available: &JVec,
        side: Option<Side>,
    ) -> Option<BranchTarget> {
        let opts = IkOptions::default();
        let (pa, ra) = &reference.pose_ahead();
        // How far ahead the pose ahead is (0 without a preview: then it is the current pose, and
        // the branch is never re-decided).
        let horizon = reference.preview.as_ref().map_or(0.0, |p| p.horizon);
        let mut q_ahead = match self.ahead {
            // Linearised at `t` by the last tick's side test, or not.
            Some(t) if self.ahead_lin_fresh => t + self.ahead_lin.step(pa, ra, None, &opts).0,
            Some(t) => inverse_kinematics_step(model, &t, pa, ra, &opts).0,
            None => decide(model, q, pa, ra, null_dir, &opts)?,
        };
        if self.ahead.is_some() && self.crossing.is_none() && horizon > 0.0 {
            // Re-decision (module docs, 2): the continued solution ahead is out of reach within
            // the horizon.
            let reachable = model
                .joints()
                .iter()
                .enumerate()
                .all(|(i, j)| (q_ahead[i] - q[i]).abs() <= FEASIBLE_FRACTION * j.limits.velocity * horizon);
            if !reachable {
                q_ahead = decide(model, q, pa, ra, null_dir, &opts)?;
                self.now = None;
                self.jumped = false;
            }
        }
        if !q_ahead.iter().all(|x| x.is_finite()) {
            self.reset();
            return None;
        }
        self.ahead = Some(q_ahead);
        self.ahead_lin_fresh = false;
        if let (Some(seen), Some(side)) = (self.crossing, side) {
            if side.now * seen.1 > 0.0 {
                return Some(crossing_target(&seen, side.now, &q_ahead));
            }
            // The arm reached the locus: the branch ahead from here on.
            self.crossing = None;
        }
        if !self.jumped {
            // One pass at the committed solution: the tracking step toward the current pose and
            // the differential kinematics there (from the decision: solved from `q*_H` first).
            let start = match self.now {
                Some(t) => t,
                None => inverse_kinematics(model, &q_ahead, &reference.position, &reference.rotation, DECISION_STEPS, &opts).q,
            };
            // The task linearised at `start` where the side test needed it (`det J`), for the
            // tracking step below.
            let mut start_lin: Option<Linearised> = None;
            if let Some(side) = side {
                // The current pose's solution lies across the locus from the solution ahead
                // (and the arm with it): the reference passes near the singularity, not through
                // it, and that solution is the one that swings to the other branch faster than
                // the arm can. The target goes to the branch ahead instead, the null motion's
                // share concentrated where the arm reaches the locus (see `crossing_target`).
                let s_ahead = side.measure.at(model, &q_ahead, &mut self.ahead_lin);
                self.ahead_lin_fresh = side.measure.linearises();
                // The measure at `start`, its linearisation kept where the measure made one.
                let mut s_start = || {
                    let mut lin = Linearised::empty();
                    let s = side.measure.at(model, &start, &mut lin);
                    if side.measure.linearises() {
                        start_lin = Some(lin);
                    }
                    s
                };
                if s_ahead * side.now < 0.0 && s_ahead * s_start() < 0.0 {
                    self.jumped = true;
                    self.now = None;
                    let seen = (*q, side.now);
                    self.crossing = Some(seen);
                    return Some(crossing_target(&seen, side.now, &q_ahead));
                }
            }
            let r = reference;
            let t = match &start_lin {
                Some(lin) => {
                    track_linearised(model, lin, &start, &r.position, &r.rotation, &r.twist, &r.accel, &q_ahead, TRACKING_BIAS, &opts, 0.01)
                }
                None => inverse_kinematics_track(
                    model,
                    &start,
                    &r.position,
                    &r.rotation,
                    &r.twist,
                    &r.accel,
                    &q_ahead,
                    TRACKING_BIAS,
                    &opts,
                    0.01,
                ),
            };
            let (q_now, qd, qdd) = (start, t.qd, t.qdd);
            if q_now.iter().chain(t.q.iter()).all(|x| x.is_finite()) {
                let feasible = model.joints().iter().enumerate().all(|(i, j)| {
                    qdd[i].abs() <= FEASIBLE_FRACTION * accel_available[i] && qd[i].abs() <= FEASIBLE_FRACTION * j.limits.velocity
                });
                if feasible && qd.iter().chain(qdd.iter()).all(|x| x.is_finite()) {
                    self.now = Some(t.q);
                    return Some(BranchTarget { q: q_now, qd, qdd });
                }
            }
            self.jumped = true;
            self.now = None;
        }
        Some(BranchTarget { q: q_ahead, qd: JVec::zeros(), qdd: JVec::zeros() })
    }
}

/// The solution of the pose `ahead` chosen by the decision rule of the module docs, from the
/// measured `q` and the null motion `null_dir`; `None` if the null motion is degenerate.
pub(crate) fn solve_ahead(model: &Model, q: &JVec, ahead: &(Vec3, Mat3), null_dir: &JVec) -> Option<JVec> {
    decide(model, q, &ahead.0, &ahead.1, null_dir, &IkOptions::default())
}

/// The decision of the module docs; `None` if the null motion is degenerate.
fn decide(model: &Model, q: &JVec, position: &Vec3, rotation: &Mat3, null_dir: &JVec, opts: &IkOptions) -> Option<JVec> {
    let norm = null_dir.norm();
    if !(norm > 1e-12) {
        return None;
    }
    let n = null_dir / norm;
    let plus = inverse_kinematics(model, &(q + n * SEED_OFFSET), position, rotation, DECISION_STEPS, opts);
    let minus = inverse_kinematics(model, &(q - n * SEED_OFFSET), position, rotation, DECISION_STEPS, opts);
    let (dp, dm) = ((plus.q - q).norm(), (minus.q - q).norm());
    Some(if dm + SYMMETRY_MARGIN < dp { minus.q } else { plus.q })
}

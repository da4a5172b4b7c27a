//! `sr-osc` / `sr-osc-svd`: the paper's singularity-robust operational space controller
//! (Oetomo & Ang, §5–§7).
//!
//! Outside every region it is `osc`. Inside, with `S` a basis of the task directions retained
//! after removing the lost ones (catalog singular frames, or the SVD's `u_k` with `σ_k < σ0`):
//!
//! `τ = J_Cᵀ Λ_C Sᵀ(ẍ* − J̇ q̇) + b + g + N_Cᵀ τ₀`,  `J_C = Sᵀ J`,  `Λ_C = (J_C A⁻¹ J_Cᵀ)⁻¹`,
//!
//! `τ₀ = A (−Σ_k (1 − β_k) ∇v₀_k − D q̇ max_k(1 − β_k) + w_B (q̈* + k_B (q* − q) + D_B (q̇* − q̇))
//!        + q̈_L + (1 − max_k(1 − β_k)) q̈_P)`,
//!
//! blended over the subsets of blending directions (`τ = Σ_R w_R τ(R removed)`, see the module
//! docs of [`crate::control`]). The potentials `v₀` (type I, and type II under
//! [`Escape::Angle`]) are those of the module docs; the branch term (type II under
//! [`Escape::Branch`], weight `w_B` the largest `1 − β_k` of the type II directions) is that of
//! `control/branch.rs`; `q̈_L` (joint-limit potential) and `q̈_P` (posture of a redundant arm)
//! those of `control/joint_space.rs`. With the momentum observer (`control/observer.rs`) `b + g`
//! is `b + g − r` throughout. The software workspace limit clips the reference at
//! boundary singularities first; the command bound (`control/bound.rs`) and the joint-limit
//! acceleration bounds scale the result last.

use super::bound::{bound, Limit};
use super::branch::{solve_ahead, BranchTracker, Side, SideMeasure};
use super::hold::Compensation;
use super::joint_space::{
    acceleration_bounds, any_joint_limited, fit_between, limit_accel, saturate_in_null_space, step_into_bounds, LimitHandling,
    PostureTracker, Saturation,
};
use super::potential::{potential_gradient, reference_beyond_fold, sigma_min_gradient, svd_type};
use super::region::{
    apply_svd_workspace_limit, lost_directions, region_weight, sigma_min_pair, split_svd_directions, svd_threshold, BandShape, CatalogEval,
    Partition, RegionTracker,
};
use super::task::{
    base_diagnostics, factor_a, finite_or, health_of, operational_space_conditioned, retained_basis, task_torque, torque_output,
    OperationalSpace, Projection, TaskOnly, TickData,
};
use super::{
    Controller, DirectionSource, ErrorSplit, Escape, Health, JointState, NullMotion, OptionsError, Output, SrOscOptions, TaskReference,
};
use crate::kinematics::forward_kinematics;
use crate::linalg::{SigmaMinTracker, SmallCholesky, Svd};
use crate::model::{Model, SingularityType};
use crate::singularity::{measure_value, task_determinant};
use crate::spatial::{JVec, MAX_DOF};

/// `sr-osc` / `sr-osc-svd`: the paper's singularity-robust operational space controller.
///
/// Its memory is what the algorithm must keep between ticks: the region state of a
/// `RegionTracker` (the turning sense of each type II singularity under the angle potential,
/// the side of each boundary singularity), the committed escape branch (`BranchTracker`) and
/// the posture of a redundant arm (`PostureTracker`); plus its workspaces, filled in place each
/// tick.
///
/// ```
/// use sroc::control::{Controller, JointState, SrOsc, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap(); // exact wrist lock
/// let out = SrOsc::default().tick(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q));
/// assert_eq!(out.diagnostics.task_rank, 5); // the lost rotation about x4 is removed
/// assert!(out.command.iter().all(|t| t.is_finite()));
/// ```
#[derive(Debug, Clone, Default)]
pub struct SrOsc {
    /// Options.
    pub options: SrOscOptions,
    region: RegionTracker,
    branch: BranchTracker,
    posture: PostureTracker,
    /// Workspace: the tick's intermediate results, written in place each tick.
    ws: TickData,
    /// Workspace: the fully collapsed operational space of the tick, where its null space is read
    /// (some direction lost, or a joint-space objective).
    os_all: OperationalSpace,
    /// Workspace: the operational space of the whole task, where nothing reads its null space
    /// (outside every region, no joint-space objective: only `Λ` and the condition are read).
    os_task: OperationalSpace<TaskOnly>,
    /// SVD source: the warm start of `σ_min` (cost only, not the command; see `SigmaMinTracker`).
    sigma_min: SigmaMinTracker,
    /// Workspace, SVD source: the tick's SVD of the task Jacobian (or the stand-in where `σ_min`
    /// is clear of the region; `region::tracked_svd`).
    svd: Svd,
    /// The momentum observer's estimate and the hold prediction's last acceleration (with
    /// [`super::Observer::Momentum`], [`super::Zoh::Predict`]).
    compensation: Compensation,
}

impl SrOsc {
    /// A controller with the given options (not validated: see [`SrOsc::try_new`]).
    pub fn new(options: SrOscOptions) -> Self {
        SrOsc {
            options,
            region: RegionTracker::default(),
            branch: BranchTracker::default(),
            posture: PostureTracker::default(),
            ws: TickData::default(),
            os_all: OperationalSpace::default(),
            os_task: OperationalSpace::default(),
            sigma_min: SigmaMinTracker::default(),
            svd: Svd::default(),
            compensation: Compensation::default(),
        }
    }
    /// A controller with the given options, validated.
    ///
    /// ```
    /// use sroc::control::{NullMotion, SrOsc, SrOscOptions};
    /// let bad = SrOscOptions { null_motion: NullMotion::On { gain: -1.0, damping: 10.0 }, ..Default::default() };
    /// assert_eq!(SrOsc::try_new(bad).unwrap_err().key(), "null_gain");
    /// ```
    pub fn try_new(options: SrOscOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(SrOsc::new(options))
    }
    /// `sr-osc-svd`: lost directions from the SVD (generic robots).
    pub fn svd(sigma0: f64) -> Self {
        SrOsc::new(SrOscOptions { source: DirectionSource::Svd { sigma0 }, ..SrOscOptions::default() })
    }
}

impl Controller for SrOsc {
    fn name(&self) -> &'static str {
        match self.options.source {
            DirectionSource::Catalog => "sr-osc",
            DirectionSource::Svd { .. } => "sr-osc-svd",
        }
    }
    fn preview_horizon(&self) -> Option<f64> {
        match self.options.escape {
            Escape::Branch { horizon, .. } => Some(horizon),
            Escape::Angle => None,
        }
    }
    fn coulomb_estimate(&self) -> Option<JVec> {
        self.compensation.coulomb_estimate()
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = &self.options;
        let b = self.compensation.begin(model, state, reference, &o.gains, (o.observer, o.zoh), &mut self.ws);
        let a = factor_a(&self.ws, model.dof());
        let out = self.filled_tick(model, b.state(), b.reference(), a.as_ref());
        self.compensation.finish(b, model, &self.ws, a.as_ref(), out)
    }
}

impl SrOsc {
    /// The tick on the workspace's dynamics (filled by [`Compensation::begin`] at `state` and
    /// `reference`, corrected by the observer), with the Cholesky factor `a` of its `A`
    /// (`None`: not positive definite).
    fn filled_tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference, a: Option<&SmallCholesky<MAX_DOF>>) -> Output {
        let SrOsc { options: o, region, branch, posture, ws: td, os_all, os_task, sigma_min, svd, .. } = self;
        let mut cat = CatalogEval::new(model, &td.kin);
        region.update_sides(model, &cat, o.workspace_limit);
        let svd_mode = !matches!(o.source, DirectionSource::Catalog) || model.singularities().is_empty();
        let sigma0 = svd_threshold(o.source);
        let sm = if svd_mode {
            let sm = sigma_min_pair(model, td, sigma0, sigma_min, svd);
            region.recheck_reach_svd(model, state, reference, sm.as_ref(), sigma0, o.workspace_limit);
            sm
        } else {
            region.recheck_and_limit(model, td, state, reference, &o.gains, o.workspace_limit, BandShape::EaseOut, &mut cat);
            None
        };
        // The run-time type of σ_min's pair (SVD source), read by the workspace limit, the error
        // split and the escape below.
        let sm_type = sm.as_ref().map(svd_type);
        // The error before the workspace limit clips it, for the fold test of the σ_min potential.
        let unclipped_error = td.error;
        let sv = svd_mode.then_some(&*svd);
        match (&sm, svd_mode) {
            // A reference within reach across the σ_min dip (a tangential pass): no limit.
            // A type II loss is no reach boundary (null motion turns the lost direction, it does
            // not change σ_min): no limit either.
            (Some(sm), _) if !region.ahead_within_reach() && sm_type == Some(SingularityType::I) => {
                apply_svd_workspace_limit(td, &o.gains, o.workspace_limit, sigma0, sm)
            }
            (Some(_), _) | (None, false) => {}
            // No σ_min pair: the catalog's limit, without a side re-decision.
            (None, true) => {
                let approaches = region.approaches(model, &td.kin, &mut cat, &state.qd, &o.gains, o.workspace_limit);
                region.apply_workspace_limit(model, td, &approaches, &o.gains, o.workspace_limit, BandShape::EaseOut, &mut cat);
            }
        }
        let mut d = base_diagnostics(td);
        let Some(chol) = a else {
            d.health = Health::Singular;
            return torque_output(finite_or(td.dynamics.nle, JVec::zeros(), &mut d), d);
        };
        let mut lost = lost_directions(model, td, o.transition, o.error_split, sigma0, &mut cat, sv, &mut d);
        if let (Some(SingularityType::II), Some(sv), ErrorSplit::Length { length }) = (sm_type, sv, o.error_split) {
            // SVD source: the split acts on a type II loss (a type I one keeps `u_min`).
            split_svd_directions(td, length, sv, &mut lost);
        }
        region.forget_departed(&lost);
        // Joint-space objectives in the null space: the limit potential, and for a redundant arm
        // the posture, weighted by the share the singularities leave it.
        let mut joint_accel = JVec::zeros();
        let mut near_limit = false;
        // A model without any finite position or velocity limit has neither a limit potential
        // nor a hard bound: both are skipped.
        let limits = match o.joint.limits {
            LimitHandling::On { .. } if any_joint_limited(model) => o.joint.limits,
            _ => LimitHandling::Off,
        };
        if let LimitHandling::On { gain, damping } = limits {
            let (a, any) = limit_accel(model, &state.q, &state.qd, gain, damping);
            joint_accel += a;
            near_limit = any;
        }
        let redundant = model.dof() > td.task.m;
        if redundant {
            if let Some(target) = posture.target(model, &state.q, o.joint.posture) {
                let share = 1.0 - lost.as_slice().iter().map(|l| 1.0 - l.beta).fold(0.0, f64::max);
                let (kp, kd) = o.joint.posture_gains;
                joint_accel += ((target - state.q) * kp - state.qd * kd) * share;
            }
        }
        // What reads the null space: the escape from a lost direction, the joint-space objectives.
        let has_lost = !lost.is_empty() || near_limit || redundant;
        let parts = lost.partition();
        // The subset removing every blending direction is also the space the null motion is
        // designed in, so it is built first and reused. Where nothing reads its null space
        // (nothing lost, so it is the whole task, and no joint-space objective), it is built
        // without it (`TaskOnly`).
        let mut regularised = false;
        let all_mask = parts.all_mask();
        let (w_all, null_space) = if has_lost {
            (subset_space(td, chol, &parts, all_mask, os_all, &mut regularised), Some(&*os_all))
        } else {
            (subset_space(td, chol, &parts, all_mask, os_task, &mut regularised), None)
        };
        // τ₀ = A (−Σ (1−β_k) ∇v₀_k − D q̇ + w_B (k_B (q* − q) − D_B q̇)), only when some direction is
        // (partly) removed; the branch term w_B(…) for type II directions under `Escape::Branch`.
        let mut tau0 = JVec::zeros();
        let branch_escape = matches!(o.escape, Escape::Branch { .. });
        if let NullMotion::On { gain, damping } = o.null_motion {
            if !lost.is_empty() {
                let mut grad = JVec::zeros();
                let mut wmax = 0.0f64;
                // The type II direction taking the largest part: its weight and null motion.
                let mut branch_part: Option<(f64, JVec, Option<usize>)> = None;
                let null_push = |joint: usize| -> Option<JVec> {
                    let os_all = null_space.filter(|os| os.ok)?;
                    let mut push = JVec::zeros();
                    push[joint] = 1.0;
                    Some(chol.solve(&os_all.project_null(&(td.dynamics.a * push))))
                };
                for l in lost.as_slice() {
                    let w = 1.0 - l.beta;
                    let Some(k) = l.catalog else { continue };
                    let decl = &model.singularities()[k];
                    if decl.kind == SingularityType::II && branch_escape {
                        if branch_part.map_or(true, |(wb, _, _)| w > wb) {
                            branch_part = null_push(decl.associated_joint).map(|n| (w, n, Some(k)));
                        }
                        continue;
                    }
                    if decl.kind == SingularityType::I && decl.boundary && region.ahead_within_reach() {
                        // The reference stays within reach across a boundary singularity (a
                        // tangential pass): the task carries the arm through, and an escape
                        // would only push it off the reference.
                        continue;
                    }
                    wmax = wmax.max(w);
                    if decl.kind == SingularityType::I && region.side_undecided(k) {
                        // Met on the manifold itself: the side comes from the reference ahead.
                        if let Some(sol) =
                            null_push(decl.associated_joint).and_then(|n| solve_ahead(model, &state.q, &reference.pose_ahead(), &n))
                        {
                            region.decide_side(k, measure_value(model, &forward_kinematics(model, &sol), decl));
                        }
                        if region.side_undecided(k) {
                            continue;
                        }
                    }
                    region.decide_sense(model, &cat, td, l, null_push);
                    let sense = region.potential_sense(model, k);
                    grad += potential_gradient(model, td, k, &mut cat, &l.dir_base, gain, sense) * w;
                }
                // SVD source: the run-time type test on σ_min's pair decides between the type II
                // branch escape and the type I potential that drives σ_min back up to σ0.
                if let Some(sm) = &sm {
                    let w = 1.0 - region_weight(o.transition, sm.sigma, sigma0);
                    if w > 0.0 {
                        if branch_escape && sm_type == Some(SingularityType::II) {
                            if branch_part.map_or(true, |(wb, _, _)| w > wb) {
                                branch_part = Some((w, sm.v, None));
                            }
                        } else if !region.ahead_within_reach() {
                            // Type I, reference out of reach: drive σ_min back up to σ0 (within
                            // reach the task carries the arm through, as for the catalog), unless
                            // the reference is beyond the fold, where the task holds the arm
                            // stretched toward it (the null motion is damped only).
                            wmax = wmax.max(w);
                            let beyond_fold = reference_beyond_fold(model, td, sm, &unclipped_error, sigma0);
                            d.beyond_fold = beyond_fold;
                            if let Some(anchor) = region.fold_anchor(beyond_fold, state) {
                                // At rest beyond the fold: hold that posture in the null space.
                                let (kp, _) = o.joint.posture_gains;
                                grad -= (anchor - state.q) * (kp * w);
                            } else if !beyond_fold {
                                if let Some(g) = sigma_min_gradient(sm, sigma0, w, gain) {
                                    grad += g;
                                }
                            }
                        }
                    }
                }
                let mut accel = -(grad + state.qd * (damping * wmax));
                match (branch_part, o.escape) {
                    (Some((w, null_dir, k)), Escape::Branch { gain: kb, damping: db, .. }) => {
                        let mut available = JVec::zeros();
                        for (i, j) in model.joints().iter().enumerate() {
                            available[i] = o.headroom * j.limits.torque / td.dynamics.a[(i, i)];
                        }
                        let side = match k {
                            Some(k) => Some(Side { measure: SideMeasure::Catalog(&model.singularities()[k]), now: cat.values[k] }),
                            // SVD source: `det J` tells the side where the task is square.
                            None => task_determinant(model, &td.task).map(|now| Side { measure: SideMeasure::Determinant, now }),
                        };
                        if let Some(t) = branch.update(model, &state.q, reference, &null_dir, &available, side) {
                            accel += (t.qdd + (t.q - state.q) * kb + (t.qd - state.qd) * db) * w;
                        }
                    }
                    _ => branch.reset(),
                }
                tau0 = td.dynamics.a * accel;
            } else {
                branch.reset();
            }
        }
        if !d.beyond_fold {
            // Not beyond the fold this tick: the posture held there is forgotten.
            region.fold_anchor(false, state);
        }
        if near_limit || redundant {
            tau0 += td.dynamics.a * joint_accel;
        }
        let mut blend = Blend { removed: d.removed, task_rank: d.task_rank, ..Blend::default() };
        if all_mask > 0 {
            let mut os = OperationalSpace::default();
            for mask in 0..all_mask {
                let w = subset_space(td, chol, &parts, mask, &mut os, &mut regularised);
                blend.add(td, &os, w, |os| os.project_null(&tau0));
            }
        }
        match null_space {
            Some(os) => blend.add(td, os, w_all, |os| os.project_null(&tau0)),
            None => blend.add(td, os_task, w_all, |_| JVec::zeros()),
        }
        d.blend = lost.blend();
        d.regularised = regularised;
        d.removed = blend.removed;
        d.task_rank = blend.task_rank;
        d.condition = blend.worst_cond;
        d.health = health_of(blend.all_ok, blend.worst_cond);
        let Blend { mut cmd, bias, mut null_applied, .. } = blend;
        // Within the torque limits: the task scaled along its direction, the null-space torque
        // within the headroom the task leaves (one scale on every joint, so it stays in the null
        // space).
        // Hard joint limits: the task acceleration, then the null part, scaled so that every
        // joint's acceleration stays within the bounds of its position and velocity limits.
        let mut limit_scale = 1.0;
        if matches!(limits, LimitHandling::On { .. }) {
            let (lo, hi) = acceleration_bounds(model, &state.q, &state.qd);
            if lo.iter().chain(hi.iter()).any(|x| x.is_finite()) {
                let (q0, qt, qn) = (chol.solve(&bias), chol.solve(&cmd), accel_of(chol, &null_applied));
                // Saturation in the null space first: the joints past their bounds held at them,
                // the tracked task (of the space built this tick: the fully collapsed one, or the
                // whole task) kept by the others where they are enough.
                let (jc, rank, ok) = match null_space {
                    Some(os) => (os.jc(), os.rank(), os.ok),
                    None => (os_task.jc(), os_task.rank(), os_task.ok),
                };
                let sns =
                    if ok { saturate_in_null_space(jc, rank, model.dof(), &(q0 + qt + qn), &lo, &hi) } else { Saturation::Infeasible };
                if let Saturation::Saturated(qdd) = sns {
                    // The whole acceleration, null part included, as one command.
                    d.limit_saturated = true;
                    cmd = td.dynamics.a * (qdd - q0);
                    null_applied = JVec::zeros();
                } else {
                    limit_scale = fit_between(&q0, &qt, &lo, &hi, model.dof());
                    cmd *= limit_scale;
                    null_applied *= fit_between(&(q0 + qt * limit_scale), &qn, &lo, &hi, model.dof());
                    // A joint the rest of the command drives past its bound (momentum into a
                    // limit) gets the torque that brings its acceleration to the bound.
                    let qdd = q0 + qt * limit_scale + accel_of(chol, &null_applied);
                    // SVD source: that brake along v_min where one step along it brings every
                    // joint within its bounds (it changes the pose along u_min alone, the
                    // direction the singularity makes expensive), else joint by joint.
                    let along_v = sm.as_ref().and_then(|sm| step_into_bounds(&qdd, &sm.v, &lo, &hi, model.dof()).map(|t| sm.v * t));
                    let fix = along_v.unwrap_or_else(|| {
                        let mut f = JVec::zeros();
                        for i in 0..model.dof() {
                            f[i] = qdd[i].max(lo[i]).min(hi[i]) - qdd[i];
                        }
                        f
                    });
                    if fix.iter().any(|x| *x != 0.0) {
                        d.limit_braking = true;
                        cmd += td.dynamics.a * fix;
                    }
                }
            }
        }
        d.limit_scale = limit_scale;
        d.near_limit = near_limit;
        let b = bound(model, Limit::Torque, &(td.dynamics.nle + bias), &cmd, &null_applied, o.headroom);
        d.task_scale = b.task_scale;
        d.null_scale = b.null_scale;
        d.clamped = b.clamped;
        d.null_command = null_applied * b.null_scale;
        let cmd = finite_or(b.command, td.dynamics.nle, &mut d);
        torque_output(cmd, d)
    }
}

/// `A⁻¹ τ` from the Cholesky factor of `A`, without the solve where `τ` is exactly `+0` (the
/// null-space torque where nothing is projected: outside every region, no joint-space
/// objective). The same value either way: the factor is finite with positive pivots, so the
/// substitutions map `+0` to `+0`.
fn accel_of(chol: &SmallCholesky<MAX_DOF>, tau: &JVec) -> JVec {
    if tau.iter().all(|x| x.to_bits() == 0) {
        JVec::zeros()
    } else {
        chol.solve(tau)
    }
}

/// Builds the operational space of the subset `mask` of the lost directions `parts` (see
/// [`Partition::subset`]) in `os`, of either [`Projection`]; returns the subset's weight, and
/// sets `regularised` where `Λ_C⁻¹` had to be.
fn subset_space<P: Projection>(
    td: &TickData,
    chol: &SmallCholesky<MAX_DOF>,
    parts: &Partition,
    mask: usize,
    os: &mut OperationalSpace<P>,
    regularised: &mut bool,
) -> f64 {
    let (removed, w) = parts.subset(mask);
    let (sb, r) = retained_basis(td.task.m, removed.as_slice());
    if operational_space_conditioned(os, td, chol, &sb, r) {
        *regularised = true;
    }
    w
}

/// The blend `τ = Σ_R w_R τ(R removed)` over the subsets of blending directions: the task
/// torques, their velocity-product parts and the null-space torques, weighted; the worst
/// condition and whether every space was factorised; the rank of the subset with the largest
/// weight.
#[derive(Debug, Clone, Copy)]
struct Blend {
    cmd: JVec,
    bias: JVec,
    null_applied: JVec,
    worst_cond: f64,
    all_ok: bool,
    top_weight: f64,
    removed: usize,
    task_rank: usize,
}

impl Default for Blend {
    /// Nothing added yet.
    fn default() -> Self {
        Blend {
            cmd: JVec::zeros(),
            bias: JVec::zeros(),
            null_applied: JVec::zeros(),
            worst_cond: 1.0,
            all_ok: true,
            top_weight: -1.0,
            removed: 0,
            task_rank: 0,
        }
    }
}

impl Blend {
    /// Adds the space `os` of weight `w` (nothing if `w ≤ 0`; only its condition and rank if it
    /// is not factorised), its null-space torque given by `null` (`N_Cᵀ τ₀`, or zero where
    /// nothing is projected).
    fn add<P: Projection>(&mut self, td: &TickData, os: &OperationalSpace<P>, w: f64, null: impl FnOnce(&OperationalSpace<P>) -> JVec) {
        if w <= 0.0 {
            return;
        }
        self.all_ok &= os.ok;
        self.worst_cond = self.worst_cond.max(os.condition);
        if w > self.top_weight {
            self.top_weight = w;
            self.removed = td.task.m - os.r;
            self.task_rank = os.r;
        }
        if !os.ok {
            return;
        }
        self.null_applied += null(os) * w;
        let t = task_torque(td, os);
        self.cmd += t.accel * w;
        self.bias += t.bias * w;
    }
}

//! Velocity-level (resolved-rate) controllers for position-controlled arms: the commanded task
//! velocity `ẋ* = ẋ_d + (K_p/K_v) e` is resolved into joint velocities.
//!
//! * `sr-rmrc`: the singularity-robust region logic of `sr-osc` at velocity level,
//!   `q̇ = J_C⁺ Sᵀ ẋ* + (I − J_C⁺ J_C) q̇₀`, `J_C = Sᵀ J`, `J_C⁺ = J_Cᵀ (J_C J_Cᵀ)⁻¹`,
//!   `q̇₀ = −Σ_k (1 − β_k) ∇v₀_k` (gain `k_N` in 1/s), blended over the subsets of blending
//!   directions like `sr-osc`;
//! * `dls-rmrc`: damped least squares, `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ*` (Nakamura–Hanafusa, Wampler).
//!
//! Both commands are kinematic: their ticks fill a `TickData<KinematicOnly>` (no `A`, no
//! `b + g`: no CRBA, no RNEA), and nothing on their path (region logic, potentials, branch
//! escape, velocity bound) reads the joint-space dynamics.

use super::bound::{bound, Limit};
use super::branch::{BranchTracker, Side, SideMeasure};
use super::potential::{potential_gradient, svd_type};
use super::region::{lost_directions, smallest_pair_of, split_svd_directions, tracked_svd, BandShape, CatalogEval, RegionTracker};
use super::task::{base_diagnostics, finite_or, health_of, retained_basis, velocity_output, KinematicOnly, TickData};
use super::{
    Controller, ErrorSplit, Escape, Gains, JointState, NullMotion, OptionsError, Output, RmrcOptions, TaskReference, DEFAULT_SIGMA0,
};
use crate::linalg::{SigmaMinTracker, SmallCholesky, Svd};
use crate::model::{Model, SingularityType};
use crate::spatial::{JVec, Mat6, Vec6};

/// `sr-rmrc`: resolved-rate control with the region logic of `sr-osc`:
/// `q̇ = J_C⁺ ẋ*_C + (I − J_C⁺ J_C) q̇₀`, `J_C⁺ = J_Cᵀ (J_C J_Cᵀ)⁻¹`, `q̇₀ = −Σ(1−β_k)∇v₀_k`.
///
/// ```
/// use sroc::control::{CommandKind, Controller, JointState, SrRmrc, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap();
/// let out = SrRmrc::default().tick(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q));
/// assert_eq!(out.kind, CommandKind::Velocity);
/// assert_eq!(out.diagnostics.task_rank, 5);
/// ```
#[derive(Debug, Clone, Default)]
pub struct SrRmrc {
    /// Options.
    pub options: RmrcOptions,
    region: RegionTracker,
    branch: BranchTracker,
    /// The branch escape's last commanded null velocity (ramped, see [`NULL_VELOCITY_STEP`]).
    escape_velocity: JVec,
    /// Robots without a catalog: the warm start of `σ_min` (cost only, not the command).
    sigma_min: SigmaMinTracker,
    /// Workspace, robots without a catalog: the tick's SVD (`region::tracked_svd`).
    svd: Svd,
    /// Workspace: the tick's kinematic quantities, written in place each tick.
    ws: TickData<KinematicOnly>,
}

impl SrRmrc {
    /// A controller with the given options (not validated: see [`SrRmrc::try_new`]).
    pub fn new(options: RmrcOptions) -> Self {
        SrRmrc {
            options,
            region: RegionTracker::default(),
            branch: BranchTracker::default(),
            escape_velocity: JVec::zeros(),
            sigma_min: SigmaMinTracker::default(),
            svd: Svd::default(),
            ws: TickData::default(),
        }
    }
    /// A controller with the given options, validated.
    pub fn try_new(options: RmrcOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(SrRmrc::new(options))
    }
}

/// `dls-rmrc`: damped least squares `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ*`, `λ²` scheduled on `σ_min(J)`
/// from a [`SigmaMinTracker`] (its warm start, the last tick's `u_min`, is the only state: it
/// changes the cost of a tick, not its command beyond rounding; [`DlsRmrc::reset`] forgets it).
///
/// ```
/// use sroc::control::{Controller, DlsRmrc, JointState, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap();
/// let out = DlsRmrc::default().tick(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q));
/// assert!(out.command.norm() < 1e-12); // holding: nothing to resolve
/// ```
#[derive(Debug, Clone, Default)]
pub struct DlsRmrc {
    /// Options.
    pub options: RmrcOptions,
    sigma_min: SigmaMinTracker,
    /// Workspace: the tick's kinematic quantities, written in place each tick.
    ws: TickData<KinematicOnly>,
}

impl DlsRmrc {
    /// A controller with the given options, validated.
    pub fn new(options: RmrcOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(DlsRmrc { options, sigma_min: SigmaMinTracker::default(), ws: TickData::default() })
    }
    /// Forgets the warm start of `σ_min`: the next tick computes it by a full SVD.
    pub fn reset(&mut self) {
        self.sigma_min.reset();
    }
}

/// Largest change (rad/s) of the branch escape's null velocity in one tick (50 rad/s² at 1 kHz).
const NULL_VELOCITY_STEP: f64 = 0.05;
/// The joint acceleration (rad/s²) the branch escape assumes the joint servos of a
/// velocity-commanded arm can follow (its feasibility test, see `control::branch`).
const SERVO_ACCELERATION: f64 = 100.0;

/// The [`TickData`] of a velocity-level tick, filled in the controller's workspace `ws`: its
/// kinematic part only ([`KinematicOnly`]), since nothing a resolved-rate command is made of
/// reads `A`, `b + g` or `J̇ q̇` (the simulator's joint servo behind a velocity command computes
/// its own).
fn velocity_tick_data<'a>(
    model: &Model,
    state: &JointState,
    reference: &TaskReference,
    gains: &Gains,
    ws: &'a mut TickData<KinematicOnly>,
) -> &'a mut TickData<KinematicOnly> {
    ws.fill(model, state, reference, gains);
    ws
}

/// One resolved-rate solve in the retained basis `s` (`r` columns).
struct RateSolve {
    /// `q̇ = J_Cᵀ (J_C J_Cᵀ + λ² I)⁻¹ Sᵀ x`.
    qd: JVec,
    /// `(I − J_C⁺ J_C) v₀`: the part of `v₀` that moves no retained task direction.
    null: JVec,
    /// Condition estimate of `J_C J_Cᵀ + λ² I`.
    condition: f64,
    /// Whether it was factorised (otherwise `qd` and `null` are zero).
    ok: bool,
}

/// Solves `q̇ = J_Cᵀ (J_C J_Cᵀ + λ² I)⁻¹ Sᵀ x` and projects `v₀` onto the null space of `J_C`,
/// `(I − J_C⁺ J_C) v₀` (undamped `J_C⁺` when `λ = 0`).
fn rmrc_solve(td: &TickData<KinematicOnly>, s: &Mat6, r: usize, damping_sq: f64, x: &Vec6, v0: &JVec) -> RateSolve {
    let jc = s.tr_mul(&td.task.j);
    let mut g = jc * jc.transpose();
    for k in 0..6 {
        if k < r {
            g[(k, k)] += damping_sq;
        } else {
            for l in 0..6 {
                g[(k, l)] = 0.0;
                g[(l, k)] = 0.0;
            }
            g[(k, k)] = 1.0;
        }
    }
    let xc = s.tr_mul(x);
    match SmallCholesky::factor(&g, r) {
        Some(c) => {
            let condition = c.condition_estimate();
            let qd = jc.transpose() * c.solve(&xc);
            let pv = jc.transpose() * c.solve(&(jc * v0));
            RateSolve { qd, null: v0 - pv, condition, ok: true }
        }
        None => RateSolve { qd: JVec::zeros(), null: JVec::zeros(), condition: f64::INFINITY, ok: false },
    }
}

impl Controller for SrRmrc {
    fn name(&self) -> &'static str {
        "sr-rmrc"
    }
    fn preview_horizon(&self) -> Option<f64> {
        match self.options.escape {
            Escape::Branch { horizon, .. } => Some(horizon),
            Escape::Angle => None,
        }
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let SrRmrc { options, region, branch, escape_velocity, sigma_min, svd, ws } = self;
        let o = &*options;
        let td = velocity_tick_data(model, state, reference, &o.gains, ws);
        let mut cat = CatalogEval::new(model, &td.kin);
        region.update_sides(model, &cat, o.workspace_limit);
        region.recheck_and_limit(model, td, state, reference, &o.gains, o.workspace_limit, BandShape::Smoothstep, &mut cat);
        let mut d = base_diagnostics(td);
        // Robots without a catalog: lost directions from the SVD, skipped where the warm-started
        // σ_min is clear of the region (the full SVD only near it; `tracked_svd`).
        let sv = if model.singularities().is_empty() {
            tracked_svd(model, td, DEFAULT_SIGMA0, sigma_min, svd);
            Some(&*svd)
        } else {
            None
        };
        let mut lost = lost_directions(model, td, o.transition, o.error_split, DEFAULT_SIGMA0, &mut cat, sv, &mut d);
        if let (Some(sv), ErrorSplit::Length { length }) = (sv, o.error_split) {
            // SVD source: the split acts where the run-time type test finds σ_min's pair of
            // type II, as in `sr-osc` (a type I loss keeps `u_min`).
            if !lost.as_slice().is_empty() && smallest_pair_of(model, td, sv).as_ref().map(svd_type) == Some(SingularityType::II) {
                split_svd_directions(td, length, sv, &mut lost);
            }
        }
        region.forget_departed(&lost);
        let mut v0 = JVec::zeros();
        if let NullMotion::On { gain, .. } = o.null_motion {
            let mut all = [Vec6::zeros(); super::MAX_SINGULARITIES];
            for (i, l) in lost.as_slice().iter().enumerate() {
                all[i] = l.dir;
            }
            let (s_all, r_all) = retained_basis(td.task.m, &all[..lost.as_slice().len()]);
            let null_push = |joint: usize| {
                let mut push = JVec::zeros();
                push[joint] = 1.0;
                let sol = rmrc_solve(td, &s_all, r_all, 0.0, &Vec6::zeros(), &push);
                sol.ok.then_some(sol.null)
            };
            let mut branch_part: Option<(f64, JVec, usize)> = None;
            for l in lost.as_slice() {
                let Some(k) = l.catalog else { continue };
                let w = 1.0 - l.beta;
                let decl = &model.singularities()[k];
                if decl.kind == SingularityType::II && matches!(o.escape, Escape::Branch { .. }) {
                    if branch_part.map_or(true, |(wb, _, _)| w > wb) {
                        branch_part = null_push(decl.associated_joint).map(|n| (w, n, k));
                    }
                    continue;
                }
                region.decide_sense(model, &cat, td, l, null_push);
                let sense = region.potential_sense(model, k);
                v0 -= potential_gradient(model, td, k, &mut cat, &l.dir_base, gain, sense) * w;
            }
            match (branch_part, o.escape) {
                (Some((w, null_dir, k)), Escape::Branch { gain: kb, .. }) => {
                    // A velocity-commanded arm: no torque bound to respect, but its joint servos
                    // follow at most SERVO_ACCELERATION.
                    let available = JVec::repeat(SERVO_ACCELERATION);
                    let decl = &model.singularities()[k];
                    let side = Some(Side { measure: SideMeasure::Catalog(decl), now: cat.values[k] });
                    if let Some(t) = branch.update(model, &state.q, reference, &null_dir, &available, side) {
                        // Ramp from the last commanded escape velocity, so that the joint
                        // servo behind the command is never asked for a step.
                        let mut step = (t.qd + (t.q - state.q) * kb) * w - *escape_velocity;
                        let big = step.amax();
                        if big > NULL_VELOCITY_STEP {
                            step *= NULL_VELOCITY_STEP / big;
                        }
                        *escape_velocity += step;
                        v0 += *escape_velocity;
                    }
                }
                _ => {
                    branch.reset();
                    *escape_velocity = JVec::zeros();
                }
            }
        } else {
            branch.reset();
            *escape_velocity = JVec::zeros();
        }
        let x = td.pack(&td.velocity_command);
        let parts = lost.partition();
        let mut cmd = JVec::zeros();
        let mut nullv = JVec::zeros();
        let (mut worst, mut ok_all) = (1.0f64, true);
        let mut top_weight = -1.0;
        for mask in 0..=parts.all_mask() {
            let (removed, w) = parts.subset(mask);
            let (s, r) = retained_basis(td.task.m, removed.as_slice());
            let sol = rmrc_solve(td, &s, r, 0.0, &x, &v0);
            worst = worst.max(sol.condition);
            ok_all &= sol.ok;
            if w > top_weight {
                top_weight = w;
                d.removed = td.task.m - r;
                d.task_rank = r;
            }
            cmd += sol.qd * w;
            nullv += sol.null * w;
        }
        d.condition = worst;
        d.health = health_of(ok_all, worst);
        let b = bound(model, Limit::Velocity, &JVec::zeros(), &cmd, &nullv, 1.0);
        d.task_scale = b.task_scale;
        d.null_scale = b.null_scale;
        d.clamped = b.clamped;
        d.null_command = nullv * b.null_scale;
        let cmd = b.command;
        d.blend = lost.blend();
        let cmd = finite_or(cmd, JVec::zeros(), &mut d);
        velocity_output(cmd, d)
    }
}

impl Controller for DlsRmrc {
    fn name(&self) -> &'static str {
        "dls-rmrc"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let DlsRmrc { options, sigma_min, ws } = self;
        let td = velocity_tick_data(model, state, reference, &options.gains, ws);
        let mut d = base_diagnostics(td);
        let sig = sigma_min.track(&td.task.j, td.task.m, model.dof()).sigma();
        d.sigma_min = sig;
        let (s, r) = retained_basis(td.task.m, &[]);
        let x = td.pack(&td.velocity_command);
        let sol = rmrc_solve(td, &s, r, options.damping.lambda_sq(sig), &x, &JVec::zeros());
        d.condition = sol.condition;
        d.health = health_of(sol.ok, sol.condition);
        let b = bound(model, Limit::Velocity, &JVec::zeros(), &sol.qd, &JVec::zeros(), 1.0);
        d.task_scale = b.task_scale;
        d.clamped = b.clamped;
        let cmd = finite_or(b.command, JVec::zeros(), &mut d);
        velocity_output(cmd, d)
    }
}

//! `sr-osc` / `sr-osc-svd`: the paper's singularity-robust operational space controller
//! (Oetomo & Ang, §5–§7).
//!
//! Outside every region it is `osc`. Inside, with `S` a basis of the task directions retained
//! after removing the lost ones (catalog singular frames, or the SVD's `u_k` with `σ_k < σ0`):
//!
//! `τ = J_Cᵀ Λ_C Sᵀ(ẍ* − J̇ q̇) + b + g + N_Cᵀ τ₀`,  `J_C = Sᵀ J`,  `Λ_C = (J_C A⁻¹ J_Cᵀ)⁻¹`,
//!
//! `τ₀ = −A (Σ_k (1 − β_k) ∇v₀_k + D q̇ max_k(1 − β_k))`,
//!
//! blended over the subsets of blending directions (`τ = Σ_R w_R τ(R removed)`, see the module
//! docs of [`crate::control`]). The potentials `v₀` are those of the module docs; the software
//! workspace limit clips the reference at boundary singularities first.

use super::potential::{potential_gradient, sigma_min_gradient};
use super::region::{apply_svd_workspace_limit, lost_directions, region_weight, sigma_min_pair, svd_threshold, CatalogEval, RegionTracker};
use super::task::{
    base_diagnostics, factor_a, finite_or, health_of, operational_space_into, retained_basis, task_torque, torque_output, OperationalSpace,
    TickData,
};
use super::{Controller, DirectionSource, Health, JointState, NullMotion, OptionsError, Output, SrOscOptions, TaskReference};
use crate::model::Model;
use crate::spatial::JVec;

/// `sr-osc` / `sr-osc-svd`: the paper's singularity-robust operational space controller.
///
/// Its only memory is the region state of a `RegionTracker` (the turning sense chosen for
/// each type II singularity while it takes part, so that the choice made near alignment is kept;
/// the side of each boundary singularity), plus its workspaces, filled in place each tick.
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
    /// Workspace: the tick's intermediate results, written in place each tick.
    ws: TickData,
    /// Workspace: the fully collapsed operational space of the tick.
    os_all: OperationalSpace,
}

impl SrOsc {
    /// A controller with the given options (not validated: see [`SrOsc::try_new`]).
    pub fn new(options: SrOscOptions) -> Self {
        SrOsc { options, region: RegionTracker::default(), ws: TickData::default(), os_all: OperationalSpace::default() }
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
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = self.options;
        let SrOsc { region, ws: td, os_all, .. } = self;
        td.fill(model, state, reference, &o.gains);
        let mut cat = CatalogEval::new(model, &td.kin);
        region.update_sides(model, &cat, o.workspace_limit);
        let svd_mode = !matches!(o.source, DirectionSource::Catalog) || model.singularities().is_empty();
        let sigma0 = svd_threshold(&o);
        let (sv, sm) = if svd_mode {
            let (sv, sm) = sigma_min_pair(model, td);
            (Some(sv), sm)
        } else {
            (None, None)
        };
        if let Some(sm) = &sm {
            apply_svd_workspace_limit(td, &o.gains, o.workspace_limit, sigma0, sm);
        } else {
            region.apply_workspace_limit(model, td, &o.gains, o.workspace_limit, &mut cat);
        }
        let mut d = base_diagnostics(td);
        let Some(chol) = factor_a(td, model.dof()) else {
            d.health = Health::Singular;
            return torque_output(finite_or(td.nle, JVec::zeros(), &mut d), d);
        };
        let lost = lost_directions(model, td, &o, &mut cat, sv.as_ref(), &mut d);
        region.forget_departed(&lost);
        let parts = lost.partition();
        // The subset removing every blending direction is also the space the null motion is
        // designed in, so it is built first and reused.
        let subset_space = |mask: usize, os: &mut OperationalSpace| -> f64 {
            let (removed, w) = parts.subset(mask);
            let (sb, r) = retained_basis(td.task.m, removed.as_slice());
            operational_space_into(os, td, &chol, &sb, r, 0.0);
            w
        };
        let all_mask = parts.all_mask();
        let w_all = subset_space(all_mask, os_all);
        let os_all: &OperationalSpace = os_all;
        // τ₀ = −A (Σ (1−β_k) ∇v₀_k + D q̇), only when some direction is (partly) removed.
        let mut tau0 = JVec::zeros();
        if let NullMotion::On { gain, damping } = o.null_motion {
            if !lost.is_empty() {
                let mut grad = JVec::zeros();
                let mut wmax = 0.0f64;
                for l in lost.as_slice() {
                    let w = 1.0 - l.beta;
                    wmax = wmax.max(w);
                    if let Some(k) = l.catalog {
                        region.decide_sense(model, &cat, td, l, |joint| {
                            if !os_all.ok {
                                return None;
                            }
                            let mut push = JVec::zeros();
                            push[joint] = 1.0;
                            Some(chol.solve(&os_all.project_null(&(td.a * push))))
                        });
                        let sense = region.potential_sense(model, k);
                        grad += potential_gradient(model, td, k, &mut cat, &l.dir_base, gain, sense) * w;
                    }
                }
                // SVD source: drive σ_min back up to σ0 (the type I potential on σ_min).
                if let Some(sm) = &sm {
                    let w = 1.0 - region_weight(o.transition, sm.sigma, sigma0);
                    if let Some(g) = sigma_min_gradient(sm, sigma0, w, gain) {
                        grad += g;
                    }
                }
                tau0 = -(td.a * (grad + state.qd * (damping * wmax)));
            }
        }
        let mut cmd = JVec::zeros();
        let mut null_applied = JVec::zeros();
        let (mut worst_cond, mut all_ok) = (1.0f64, true);
        let mut top_weight = -1.0;
        let has_lost = !lost.is_empty();
        let mut accumulate = |os: &OperationalSpace, w: f64| {
            if w <= 0.0 {
                return;
            }
            all_ok &= os.ok;
            worst_cond = worst_cond.max(os.condition);
            if w > top_weight {
                top_weight = w;
                d.removed = td.task.m - os.r;
                d.task_rank = os.r;
            }
            if !os.ok {
                return;
            }
            let nt = if has_lost { os.project_null(&tau0) } else { JVec::zeros() };
            null_applied += nt * w;
            cmd += (task_torque(td, os) + nt) * w;
        };
        if all_mask > 0 {
            let mut os = OperationalSpace::default();
            for mask in 0..all_mask {
                let w = subset_space(mask, &mut os);
                accumulate(&os, w);
            }
        }
        accumulate(os_all, w_all);
        cmd += td.nle;
        d.blend = lost.blend();
        d.condition = worst_cond;
        d.health = health_of(all_ok, worst_cond);
        d.null_command = null_applied;
        let cmd = finite_or(cmd, td.nle, &mut d);
        torque_output(cmd, d)
    }
}

//! `osc-dls`: operational space with a damped inverse (damped least squares in the metric of
//! `A⁻¹`),
//!
//! `τ = Jᵀ Λ_λ (ẍ* − J̇ q̇) + b + g`,  `Λ_λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`,
//!
//! with `λ` constant or adaptive in `σ_min` ([`super::Damping`]): `λ² = λ_max² (1 − (σ_min/ε)²)` for
//! `σ_min < ε`, else 0 (Nakamura–Hanafusa, Maciejewski–Klein). The paper's baseline.
//!
//! `σ_min` (of `J`) comes from a [`SigmaMinTracker`]: a full SVD on the first tick, then a
//! certified inverse iteration warm-started from the last tick's `u_min` (same value to
//! rounding, about a sixth of the cost of the SVD).

use super::osc::{full_task_tick, FullTaskMemory};
use super::{Controller, JointState, OptionsError, OscDlsOptions, Output, TaskReference};
use crate::linalg::SigmaMinTracker;
use crate::model::Model;

/// `osc-dls`: operational space with a damped inverse `Λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`.
///
/// ```
/// use sroc::control::{Controller, Damping, JointState, OscDls, OscDlsOptions, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap(); // wrist lock: damping keeps Λ finite
/// let mut ctl = OscDls::new(OscDlsOptions { damping: Damping::Constant(0.05), ..Default::default() }).unwrap();
/// let out = ctl.tick(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q));
/// assert!(out.diagnostics.condition < 1e8);
/// ```
///
/// Its state is the warm start of `σ_min` (the last tick's `u_min`: it changes the cost of a
/// tick, not its command, beyond rounding), the memory of the observer and of the hold
/// compensation when they are on, and a workspace; [`OscDls::reset`] forgets all of it.
#[derive(Debug, Clone, Default)]
pub struct OscDls {
    /// Options.
    pub options: OscDlsOptions,
    sigma_min: SigmaMinTracker,
    memory: FullTaskMemory,
}

impl OscDls {
    /// A controller with the given options, validated.
    pub fn new(options: OscDlsOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(OscDls { options, sigma_min: SigmaMinTracker::default(), memory: FullTaskMemory::default() })
    }
    /// Forgets the warm start of `σ_min` (the next tick computes it by a full SVD), the
    /// observer's estimate and the hold prediction's last acceleration.
    pub fn reset(&mut self) {
        self.sigma_min.reset();
        self.memory.compensation.reset();
    }
}

impl Controller for OscDls {
    fn name(&self) -> &'static str {
        "osc-dls"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = self.options;
        full_task_tick(model, state, reference, &o.gains, Some((&o.damping, &mut self.sigma_min)), (o.observer, o.zoh), &mut self.memory)
    }
    fn coulomb_estimate(&self) -> Option<crate::spatial::JVec> {
        self.memory.compensation.coulomb_estimate()
    }
}

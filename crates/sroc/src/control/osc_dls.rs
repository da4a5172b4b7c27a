//! `osc-dls`: operational space with a damped inverse (damped least squares in the metric of
//! `A⁻¹`),
//!
//! `τ = Jᵀ Λ_λ (ẍ* − J̇ q̇) + b + g`,  `Λ_λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`,
//!
//! with `λ` constant or adaptive in `σ_min` ([`super::Damping`]): `λ² = λ_max² (1 − (σ_min/ε)²)` for
//! `σ_min < ε`, else 0 (Nakamura–Hanafusa, Maciejewski–Klein). The paper's baseline.

use super::osc::full_task_tick;
use super::{Controller, JointState, OptionsError, OscDlsOptions, Output, TaskReference};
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
#[derive(Debug, Clone, Default)]
pub struct OscDls {
    /// Options.
    pub options: OscDlsOptions,
}

impl OscDls {
    /// A controller with the given options, validated.
    pub fn new(options: OscDlsOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(OscDls { options })
    }
}

impl Controller for OscDls {
    fn name(&self) -> &'static str {
        "osc-dls"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        full_task_tick(model, state, reference, &self.options.gains, Some(&self.options.damping))
    }
}

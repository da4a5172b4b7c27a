//! `osc`: Khatib's operational space formulation on the full task (eq. 9–12),
//!
//! `τ = Jᵀ Λ (ẍ* − J̇ q̇) + b + g`,  `Λ = (J A⁻¹ Jᵀ)⁻¹`,
//!
//! and the tick it shares with `osc-dls` (`Λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`, [`super::OscDls`]); with the
//! momentum observer ([`super::Observer`]) `b + g` is `b + g − r`.

use super::bound::{bound, Limit};
use super::hold::Compensation;
use super::task::{
    base_diagnostics, factor_a, finite_or, health_of, operational_space_into, retained_basis, task_torque, torque_output, OperationalSpace,
    TaskOnly, TickData,
};
use super::{Controller, Damping, Gains, Health, JointState, Observer, OptionsError, OscOptions, Output, TaskReference, Zoh};
use crate::linalg::{SigmaMinTracker, SmallCholesky};
use crate::model::Model;
use crate::spatial::{JVec, MAX_DOF};

/// `osc`: Khatib's operational space formulation with the full task Jacobian. Near a
/// singularity `Λ` blows up: the diagnostics report `IllConditioned` (condition > 1e8) and, if
/// `Λ⁻¹` cannot be factorised, `Singular` with the command falling back to `b + g`.
///
/// ```
/// use sroc::control::{Controller, Health, JointState, Osc, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.pose("qz").unwrap(); // wrist lock: Λ does not exist
/// let out = Osc::default().tick(&puma, &JointState { q, qd: sroc::JVec::zeros() }, &TaskReference::hold(&puma, &q));
/// assert_ne!(out.diagnostics.health, Health::Ok);
/// assert!(out.command.iter().all(|t| t.is_finite()));
/// ```
#[derive(Debug, Clone, Default)]
pub struct Osc {
    /// Options.
    pub options: OscOptions,
    memory: FullTaskMemory,
}

impl Osc {
    /// A controller with the given options, validated.
    pub fn new(options: OscOptions) -> Result<Self, OptionsError> {
        options.validate()?;
        Ok(Osc { options, memory: FullTaskMemory::default() })
    }
}

impl Controller for Osc {
    fn name(&self) -> &'static str {
        "osc"
    }
    fn tick(&mut self, model: &Model, state: &JointState, reference: &TaskReference) -> Output {
        let o = self.options;
        full_task_tick(model, state, reference, &o.gains, None, (o.observer, o.zoh), &mut self.memory)
    }
    fn coulomb_estimate(&self) -> Option<JVec> {
        self.memory.compensation.coulomb_estimate()
    }
}

/// The operational-space tick on the full task, shared by `osc` (`damping = None`) and
/// `osc-dls`: `τ = Jᵀ Λ (ẍ* − J̇ q̇) + b + g` with `Λ = (J A⁻¹ Jᵀ + λ² I)⁻¹`. `osc-dls` passes its
/// schedule with the tracker of `σ_min` it keeps ([`SigmaMinTracker`]). With the zero-order-hold
/// compensation ([`Zoh`]) the tick runs on the state and reference predicted for the middle of
/// the hold.
pub(crate) fn full_task_tick(
    model: &Model,
    state: &JointState,
    reference: &TaskReference,
    gains: &Gains,
    damping: Option<(&Damping, &mut SigmaMinTracker)>,
    kinds: (Observer, Zoh),
    memory: &mut FullTaskMemory,
) -> Output {
    let FullTaskMemory { compensation, td, os } = memory;
    let b = compensation.begin(model, state, reference, gains, kinds, td);
    let a = factor_a(td, model.dof());
    let out = full_task_command(model, td, a.as_ref(), os, damping);
    compensation.finish(b, model, td, a.as_ref(), out)
}

/// What the full-task tick keeps between ticks: the observer's estimate and the hold
/// prediction's last acceleration ([`Compensation`]), and its workspace (the tick data and the
/// operational space, written in place each tick, so that no tick moves its kilobytes of
/// intermediate results).
#[derive(Debug, Clone, Default)]
pub(crate) struct FullTaskMemory {
    pub(crate) compensation: Compensation,
    td: TickData,
    /// Only the task part: the full-task tick reads no null space.
    os: OperationalSpace<TaskOnly>,
}

fn full_task_command(
    model: &Model,
    td: &TickData,
    a: Option<&SmallCholesky<MAX_DOF>>,
    os: &mut OperationalSpace<TaskOnly>,
    damping: Option<(&Damping, &mut SigmaMinTracker)>,
) -> Output {
    let mut d = base_diagnostics(td);
    let Some(chol) = a else {
        d.health = Health::Singular;
        return torque_output(finite_or(td.dynamics.nle, JVec::zeros(), &mut d), d);
    };
    let lambda_sq = match damping {
        None => 0.0,
        Some((schedule, tracker)) => {
            let sig = tracker.track(&td.task.j, td.task.m, model.dof()).sigma();
            d.sigma_min = sig;
            schedule.lambda_sq(sig)
        }
    };
    let (s, r) = retained_basis(td.task.m, &[]);
    operational_space_into(os, td, chol, &s, r, lambda_sq);
    d.condition = os.condition;
    d.health = health_of(os.ok, os.condition);
    let (task, bias) = if os.ok {
        let t = task_torque(td, os);
        (t.accel, t.bias)
    } else {
        (JVec::zeros(), JVec::zeros())
    };
    let b = bound(model, Limit::Torque, &(td.dynamics.nle + bias), &task, &JVec::zeros(), 1.0);
    d.task_scale = b.task_scale;
    d.clamped = b.clamped;
    let cmd = finite_or(b.command, td.dynamics.nle, &mut d);
    torque_output(cmd, d)
}

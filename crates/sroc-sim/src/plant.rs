//! The simulated robot: forward dynamics of a (possibly perturbed) model, integrated with RK4
//! or semi-implicit Euler.

use sroc::dynamics::{forward_dynamics, DynamicsError, ForwardDynamics};
use sroc::model::{Model, ModelError};
use sroc::spatial::{JVec, Vec3, MAX_DOF};

/// Numerical integrator of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta (4 forward-dynamics evaluations per step).
    Rk4,
    /// Semi-implicit (symplectic) Euler: `q̇ ← q̇ + h q̈(q, q̇)`, `q ← q + h q̇` (1 evaluation).
    SemiImplicitEuler,
}

/// How the plant differs from the controller's model.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Factor on every link mass.
    pub mass_scale: f64,
    /// Factor on every link inertia tensor.
    pub inertia_scale: f64,
    /// Offset added to the centre of mass of every link with mass (link frame, m).
    pub com_offset: Vec3,
    /// Extra link-side viscous friction per joint (N·m·s/rad), added to the model's.
    pub extra_viscous: Vec<f64>,
    /// Coulomb friction per joint (N·m), which the controller's model does not know: the plant
    /// feels `−τ_c tanh(q̇ / v_c)` with `v_c` = [`COULOMB_VELOCITY`] (a smooth Coulomb law, so that
    /// the integrators stay accurate through velocity reversals).
    pub coulomb: Vec<f64>,
}

/// Velocity scale of the smoothed Coulomb friction (rad/s): 76 % of `τ_c` at `v_c`, 99.9 % at
/// `4 v_c`.
pub const COULOMB_VELOCITY: f64 = 0.01;

impl Default for Perturbation {
    fn default() -> Self {
        Perturbation { mass_scale: 1.0, inertia_scale: 1.0, com_offset: Vec3::zeros(), extra_viscous: Vec::new(), coulomb: Vec::new() }
    }
}

impl Perturbation {
    /// The plant model: `model` with this perturbation applied (validated).
    pub fn apply(&self, model: &Model) -> Result<Model, ModelError> {
        model.with_dynamics(|i, inl, b| {
            inl.mass *= self.mass_scale;
            inl.inertia *= self.inertia_scale;
            if inl.mass > 0.0 {
                inl.com += self.com_offset;
            }
            *b += self.extra_viscous.get(i).copied().unwrap_or(0.0);
        })
    }
}

impl Plant {
    /// A plant at rest at `q` with no Coulomb friction.
    pub fn new(model: Model, q: JVec, integrator: Integrator) -> Self {
        Plant { model, q, qd: JVec::zeros(), integrator, coulomb: JVec::zeros() }
    }
}

/// Plant state and model.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The plant's model.
    pub model: Model,
    /// Joint positions.
    pub q: JVec,
    /// Joint velocities.
    pub qd: JVec,
    /// Integrator.
    pub integrator: Integrator,
    /// Coulomb friction per joint (N·m; see [`Perturbation::coulomb`]); zeros for none.
    pub coulomb: JVec,
}

impl Plant {
    /// Advances by `h` seconds under constant torque `tau`; returns `q̈` at the start of the
    /// step. Semi-implicit Euler makes one forward-dynamics evaluation
    /// ([`sroc::dynamics::forward_dynamics`]: CRBA + Cholesky), RK4 four ([`ForwardDynamics`]:
    /// the joint angles' sines and cosines once, at the step's start, the later stages' by angle
    /// addition, [`ForwardDynamics::eval_shifted`]).
    /// No heap allocation.
    pub fn step(&mut self, tau: &JVec, h: f64) -> Result<JVec, DynamicsError> {
        let m = &self.model;
        let n = m.dof().min(MAX_DOF);
        let c = &self.coulomb;
        // Decided once per step, not per evaluation.
        let coulomb = c.iter().any(|x| *x != 0.0);
        let with_coulomb = |qd: &JVec| {
            let mut t = *tau;
            for i in 0..n {
                t[i] -= c[i] * (qd[i] / COULOMB_VELOCITY).tanh();
            }
            t
        };
        if self.integrator == Integrator::SemiImplicitEuler {
            let (q, qd) = (self.q, self.qd);
            // One call site (the kernel is inlined: two would double the step's code).
            let t = if coulomb { with_coulomb(&qd) } else { *tau };
            let a1 = forward_dynamics(m, &q, &qd, &t)?;
            self.qd = qd + a1 * h;
            self.q = q + self.qd * h;
            return Ok(a1);
        }
        // RK4: four evaluations, the joint angles' sines and cosines computed once, at q; the
        // later stages, at q + δ with δ = q̇ h/2, v₂ h/2, v₃ h, take theirs by angle addition
        // (`ForwardDynamics::eval_shifted`: the same to rounding, a fraction of the cost).
        let fd = ForwardDynamics::new(m);
        let torque = |qd: &JVec| if coulomb { with_coulomb(qd) } else { *tau };
        let (q, qd) = (self.q, self.qd);
        let at = fd.angles(&q);
        let a1 = fd.eval_at(&at, &qd, &torque(&qd))?;
        let v2 = qd + a1 * (h / 2.0);
        let a2 = fd.eval_shifted(&at, &(qd * (h / 2.0)), &v2, &torque(&v2))?;
        let v3 = qd + a2 * (h / 2.0);
        let a3 = fd.eval_shifted(&at, &(v2 * (h / 2.0)), &v3, &torque(&v3))?;
        let v4 = qd + a3 * h;
        let a4 = fd.eval_shifted(&at, &(v3 * h), &v4, &torque(&v4))?;
        self.q = q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        self.qd = qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        Ok(a1)
    }
}

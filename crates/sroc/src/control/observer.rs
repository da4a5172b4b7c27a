//! `observer = "momentum"`: a generalized-momentum disturbance observer in the torque
//! controllers (De Luca & Mattone, ICRA 2003; De Luca, Albu-Schäffer, Haddadin & Hirzinger,
//! IROS 2006), and the compensation of what it observes.
//!
//! With `p = A(q) q̇` the generalized momentum and `τ_d` whatever the model does not explain
//! (its mass, inertia and centre-of-mass errors, friction, a payload), the arm obeys
//! `A q̈ + b + g = τ + τ_d` (here and below `b` includes the model's viscous friction `B q̇`, as
//! the tick's [`super::TickData::nle`] does), and since `Ȧ = C + Cᵀ`,
//!
//! `ṗ = τ + Ȧ q̇ − (b + g) + τ_d`.
//!
//! The observer `r = K_O (p − p(0) − ∫ (τ + Ȧ q̇ − (b + g) + r) dt)` then obeys `ṙ = K_O (τ_d − r)`:
//! `r` follows `τ_d` as a first-order filter of bandwidth `K_O` (1/s), from the measured `q`,
//! `q̇` and the commanded torque alone (no acceleration). The controller then uses `b + g − r`
//! wherever it uses `b + g` (the command `τ = J_Cᵀ Λ_C … + b + g − r + N_Cᵀ τ₀`, and the
//! unscaled part of the command bound, so that the compensation stays within the torque
//! limits), and reports `r` in [`super::Diagnostics::disturbance`].
//!
//! Discretely, with the control period `T` ([`ObserverOptions::period`]), the integral over
//! `[t_{k−1}, t_k]` is taken by the trapezoidal rule, so that its error is `O(T²)` per tick (the
//! rectangle rule's `O(T)` bias, `T/2 · d/dt (Ȧ q̇ − b − g)`, is a fake disturbance the
//! compensation then injects: on a Panda wrist crossing at 1 kHz it doubled the tracking error):
//! `∫ Ȧ q̇ dt ≈ (A_k − A_{k−1}) (q̇_k + q̇_{k−1}) / 2`, `∫ (b + g) dt ≈ T (n_k + n_{k−1}) / 2`.
//! `τ` is the previous command clipped to the torque limits (what the drives can apply over the
//! interval under a zero-order hold, so that saturation is not mistaken for a disturbance and
//! wound up). `A`, `b + g` are those the tick computes anyway: the observer costs a few vector
//! operations. It starts at the first tick (`r = 0`) and restarts when anything it computes is
//! not finite.
//!
//! # Coulomb friction estimate (`friction = "coulomb"`, [`FrictionEstimate::Coulomb`])
//!
//! The observer alone cannot cancel friction near rest. There a Coulomb law is a stiff damper
//! (`τ_c tanh(q̇ / v_c)` has slope `c = τ_c / v_c` at `q̇ = 0`), and the first-order lag leaves
//! `c q̇ − c q̇ / (1 + s/K_O) ≈ (c / K_O) q̈`: an apparent inertia `c / K_O`, which on a light
//! wrist is many times the joint's own (measured on a Panda: 0.12 kg·m² against 0.007–0.055), so
//! the posture and null-space loops, designed on the model's `A`, ring for seconds after a move.
//! A faster observer is bounded by the delay. The estimate instead models the friction
//! (a classic adaptive friction compensation: Canudas de Wit, Olsson, Åström & Lischinsky, IEEE
//! TAC 1995; Slotine & Li, *Applied Nonlinear Control*, 1991, §9): the controller's `b + g` gains
//! `F̂ᵢ φᵢ`, `φᵢ = tanh(q̇ᵢ / v_c)`, with no lag, and the magnitude `F̂ᵢ ≥ 0` is adapted from what
//! the observer still sees:
//!
//! `F̂ᵢ ← clamp(F̂ᵢ − γ T (rᵢ − r̄ᵢ)(φᵢ − φ̄ᵢ), 0, F_max,i)`,
//!
//! where `r̄`, `φ̄` are first-order low-passes at `ω_f` (`x̄ ← x̄ + ω_f T (x − x̄)`), so that the
//! regressor and the residual are high-passed. Without the high-pass a slowly varying model
//! error (a heavier link's gravity, a shifted centre of mass) that happens to correlate with the
//! sign of `q̇` during a move is taken for friction (on the Panda crossing a 20 % mass error
//! then left 2.8e-3 rad of drift); friction's signature is the step of `r` at a velocity
//! reversal, which the high-pass keeps. The velocity scale `v_c` is the one modelling choice:
//! the friction's transition velocity, known from an identification or left at the default
//! (`docs/algorithm.md` §5.3 gives the drift for plants whose scale is 0.3× and 3× the model's).
//!
//! The order is enforced by the types: [`MomentumObserver::correct`] (after the tick's dynamics,
//! before their use) returns the [`Correction`] that [`MomentumObserver::finish`] consumes with
//! the tick's output; both run inside `control/hold.rs`'s `Compensation`, shared by every
//! torque controller.

use super::task::TickData;
use super::{OptionsError, Output};
use crate::model::Model;
use crate::spatial::{JMat, JVec};

/// Options of the momentum observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverOptions {
    /// Bandwidth `K_O` (1/s).
    pub gain: f64,
    /// Control period `T` (s): the time between two ticks.
    pub period: f64,
    /// Online Coulomb friction estimate (module docs; default off).
    pub friction: FrictionEstimate,
}

impl Default for ObserverOptions {
    /// `K_O = 200` 1/s (a 5 ms time constant), `T = 1 ms`, no friction estimate.
    fn default() -> Self {
        ObserverOptions { gain: 200.0, period: 1e-3, friction: FrictionEstimate::Off }
    }
}

/// Whether the observer also estimates Coulomb friction (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FrictionEstimate {
    /// Friction is one more disturbance for `r`.
    #[default]
    Off,
    /// `F̂ᵢ tanh(q̇ᵢ / v_c)` added to the model's `b + g`, `F̂` adapted online.
    Coulomb(CoulombEstimate),
}

/// Options of the Coulomb friction estimate: `τ_f,i = F̂ᵢ tanh(q̇ᵢ / v_c)`,
/// `F̂ᵢ ← clamp(F̂ᵢ − γ T (rᵢ − r̄ᵢ)(φᵢ − φ̄ᵢ), 0, F_max,i)` (module docs).
///
/// ```
/// use sroc::control::{CoulombEstimate, FrictionEstimate, ObserverOptions};
/// let o = ObserverOptions { friction: FrictionEstimate::Coulomb(CoulombEstimate::default()), ..Default::default() };
/// assert!(o.validate().is_ok());
/// let bad = CoulombEstimate { velocity: 0.0, ..Default::default() };
/// let e = ObserverOptions { friction: FrictionEstimate::Coulomb(bad), ..o }.validate().unwrap_err();
/// assert_eq!(e.key(), "friction_velocity");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoulombEstimate {
    /// Transition velocity `v_c` of the friction law (rad/s or m/s).
    pub velocity: f64,
    /// Adaptation rate `γ` (1/s: the estimate's change per second per unit of residual).
    pub rate: f64,
    /// Corner `ω_f` of the high-pass on the residual and the regressor (rad/s).
    pub high_pass: f64,
    /// Bound `F_max,i` as a fraction of joint `i`'s torque limit.
    pub max_fraction: f64,
    /// Bound `F_max,i` of a joint without a torque limit (N·m or N).
    pub max_unlimited: f64,
}

impl Default for CoulombEstimate {
    /// `v_c = 0.01` rad/s, `γ = 200` 1/s, `ω_f = 20` rad/s, `F_max` 5 % of the torque limit
    /// (1 N·m without one).
    fn default() -> Self {
        CoulombEstimate { velocity: 0.01, rate: 200.0, high_pass: 20.0, max_fraction: 0.05, max_unlimited: 1.0 }
    }
}

impl ObserverOptions {
    /// `T > 0` and `0 < K_O ≤ 1 / T` (the discrete filter stays monotone).
    ///
    /// ```
    /// use sroc::control::ObserverOptions;
    /// assert!(ObserverOptions::default().validate().is_ok());
    /// let e = ObserverOptions { gain: 5000.0, ..Default::default() }.validate().unwrap_err();
    /// assert_eq!(e.key(), "observer_gain");
    /// ```
    pub fn validate(&self) -> Result<(), OptionsError> {
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(super::options::invalid("observer_period", format!("a period > 0 s, got {}", self.period)));
        }
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain * self.period <= 1.0) {
            return Err(super::options::invalid(
                "observer_gain",
                format!("0 < K_O ≤ 1 / period = {} 1/s, got {}", 1.0 / self.period, self.gain),
            ));
        }
        if let FrictionEstimate::Coulomb(c) = self.friction {
            let positive = |key: &'static str, x: f64| {
                if x.is_finite() && x > 0.0 {
                    Ok(())
                } else {
                    Err(super::options::invalid(key, format!("a finite value > 0, got {x}")))
                }
            };
            positive("friction_velocity", c.velocity)?;
            if !(c.rate.is_finite() && c.rate >= 0.0) {
                return Err(super::options::invalid("friction_rate", format!("a finite value ≥ 0, got {}", c.rate)));
            }
            if !(c.high_pass.is_finite() && c.high_pass > 0.0 && c.high_pass * self.period <= 1.0) {
                return Err(super::options::invalid(
                    "friction_high_pass",
                    format!("0 < ω_f ≤ 1 / period = {} rad/s, got {}", 1.0 / self.period, c.high_pass),
                ));
            }
            if !(c.max_fraction.is_finite() && (0.0..=1.0).contains(&c.max_fraction)) {
                return Err(super::options::invalid(
                    "friction_max",
                    format!("a fraction of the torque limit in [0, 1], got {}", c.max_fraction),
                ));
            }
            if !(c.max_unlimited.is_finite() && c.max_unlimited >= 0.0) {
                return Err(super::options::invalid("friction_max_unlimited", format!("a finite value ≥ 0, got {}", c.max_unlimited)));
            }
        }
        Ok(())
    }
}

/// Disturbance observation of a torque controller: none (default), or the momentum observer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Observer {
    /// The model's `b + g` as it is.
    #[default]
    Off,
    /// The momentum observer's estimate compensated (module docs).
    Momentum(ObserverOptions),
}

impl Observer {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match self {
            Observer::Off => Ok(()),
            Observer::Momentum(o) => o.validate(),
        }
    }
}

/// What the observer keeps between ticks.
#[derive(Debug, Clone, Copy)]
struct ObserverState {
    /// `A_{k−1}`.
    a_prev: JMat,
    /// `q̇_{k−1}`.
    qd_prev: JVec,
    /// `(b + g)_{k−1}`.
    nle_prev: JVec,
    /// `p(0) + ∫ (τ + Ȧ q̇ − (b + g) + r) dt`.
    integral: JVec,
    /// The estimate `r`.
    r: JVec,
    /// The last command, clipped to the torque limits.
    tau: JVec,
    /// The one before.
    tau_prev: JVec,
    /// The friction estimate's state (`None` without it).
    friction: Option<FrictionState>,
}

/// The Coulomb estimate `F̂` and the low-passes `r̄`, `φ̄` of the residual and the regressor.
#[derive(Debug, Clone, Copy, Default)]
struct FrictionState {
    f_hat: JVec,
    r_low: JVec,
    phi_low: JVec,
}

/// `φᵢ = tanh(q̇ᵢ / v_c)` over the model's joints.
fn regressor(model: &Model, c: &CoulombEstimate, qd: &JVec) -> JVec {
    let mut phi = JVec::zeros();
    for i in 0..model.dof().min(qd.len()) {
        phi[i] = (qd[i] / c.velocity).tanh();
    }
    phi
}

impl FrictionState {
    /// One adaptation step from the residual `r` at regressor `phi` (module docs).
    fn adapt(&mut self, model: &Model, c: &CoulombEstimate, period: f64, r: &JVec, phi: &JVec) {
        let w = c.high_pass * period;
        for (i, j) in model.joints().iter().enumerate() {
            let bound = if j.limits.torque.is_finite() { c.max_fraction * j.limits.torque } else { c.max_unlimited };
            let dphi = phi[i] - self.phi_low[i];
            let step = c.rate * period * (r[i] - self.r_low[i]) * dphi;
            self.f_hat[i] = (self.f_hat[i] - step).clamp(0.0, bound);
            self.r_low[i] += w * (r[i] - self.r_low[i]);
            self.phi_low[i] += w * (phi[i] - self.phi_low[i]);
        }
    }
}

/// The momentum observer's memory in a torque controller (module docs).
///
/// ```
/// use sroc::control::{Controller, JointState, Observer, ObserverOptions, Osc, OscOptions, TaskReference};
/// let puma = sroc::model::robots::puma560();
/// // The plant is 20 % heavier than the model: the observer sees the extra gravity torque.
/// let plant = puma.with_dynamics(|_, inl, _| inl.mass *= 1.2).unwrap();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// let observer = Observer::Momentum(ObserverOptions::default());
/// let mut c = Osc::new(OscOptions { observer, ..Default::default() }).unwrap();
/// let reference = TaskReference::hold(&puma, &q);
/// let mut state = JointState { q, qd: sroc::JVec::zeros() };
/// let dt = 1e-3;
/// for _ in 0..2000 {
///     let out = c.tick(&puma, &state, &reference);
///     let qdd = sroc::dynamics::forward_dynamics(&plant, &state.q, &state.qd, &out.command).unwrap();
///     state.qd += qdd * dt;
///     state.q += state.qd * dt;
/// }
/// let out = c.tick(&puma, &state, &reference);
/// let extra = sroc::dynamics::gravity_torque(&plant, &state.q) - sroc::dynamics::gravity_torque(&puma, &state.q);
/// assert!((out.diagnostics.disturbance + extra).amax() < 0.02 * extra.amax());
/// assert!((state.q - q).amax() < 1e-5); // held, not sagging under the unmodelled weight
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct MomentumObserver {
    state: Option<ObserverState>,
}

/// The estimate of this tick, to be handed back to [`MomentumObserver::finish`] with the tick's
/// output.
#[must_use = "the tick's command must be recorded with MomentumObserver::finish"]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Correction {
    /// The whole estimated disturbance, for the diagnostics: `r`, less the friction model's
    /// torque `F̂ φ` with the estimate.
    disturbance: JVec,
}

impl MomentumObserver {
    /// Forgets the estimate (the next tick starts the observer again).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// The Coulomb friction magnitudes `F̂` learnt so far (N·m or N per joint), if the observer
    /// runs with [`FrictionEstimate::Coulomb`] and has ticked.
    pub fn coulomb_estimate(&self) -> Option<JVec> {
        self.state.as_ref().and_then(|s| s.friction.as_ref()).map(|f| f.f_hat)
    }

    /// Updates the estimate `r` from the tick's `A`, `b + g` (in `td`) and `q̇`, and replaces
    /// `td`'s `b + g` by `b + g + F̂ φ − r` (`F̂ φ` the friction estimate's torque, zero without
    /// it; `F̂` then adapted from `r`). Without the observer: nothing.
    ///
    /// `h` is the zero-order-hold prediction's horizon ([`super::Zoh::horizon`], 0 without it):
    /// the states are then predicted `h` into each hold with the command before, so the
    /// momentum between two of them gained `(T + h) τ_{k−1} − h τ_{k−2}` from the drives, which
    /// the integral takes instead of `T τ_{k−1}` (otherwise the predicted momentum would drift
    /// from the integral by `h (τ_{k−1} − τ_0)`, whose rate `h τ̇` it would take for a
    /// disturbance).
    pub(crate) fn correct(&mut self, model: &Model, observer: Observer, td: &mut TickData, qd: &JVec, h: f64) -> Correction {
        let Observer::Momentum(o) = observer else { return Correction { disturbance: JVec::zeros() } };
        // The friction model with the last estimate, part of the model's `b + g` from here on
        // (the observer's integral included).
        let coulomb = match o.friction {
            FrictionEstimate::Coulomb(c) => Some((c, regressor(model, &c, qd))),
            FrictionEstimate::Off => None,
        };
        let mut friction = JVec::zeros();
        if let (Some((_, phi)), Some(f)) = (&coulomb, self.state.as_ref().and_then(|s| s.friction.as_ref())) {
            friction = f.f_hat.component_mul(phi);
            if !friction.iter().all(|x| x.is_finite()) {
                // A non-finite velocity: the model's `b + g` is left as it is, and the observer
                // starts again.
                self.state = None;
                return Correction { disturbance: JVec::zeros() };
            }
            td.dynamics.nle += friction;
        }
        let p = td.dynamics.a * qd;
        let r = match self.state.as_mut() {
            None => {
                // `tau` stands for the command before the first: the one under which the arm
                // would not accelerate, `b + g`, which is what a zero-order-hold prediction
                // without memory assumed (it only matters with one, `h > 0`).
                self.state = Some(ObserverState {
                    a_prev: td.dynamics.a,
                    qd_prev: *qd,
                    nle_prev: td.dynamics.nle,
                    integral: p,
                    r: JVec::zeros(),
                    tau: td.dynamics.nle,
                    tau_prev: td.dynamics.nle,
                    friction: coulomb.map(|(_, phi)| FrictionState { phi_low: phi, ..FrictionState::default() }),
                });
                JVec::zeros()
            }
            Some(s) => {
                // Trapezoidal rule over [t_{k−1}, t_k] (module docs).
                let adot_qd_dt = (td.dynamics.a - s.a_prev) * ((qd + s.qd_prev) * 0.5);
                let held = s.tau * (o.period + h) - s.tau_prev * h;
                s.integral += adot_qd_dt + held + (s.r - (td.dynamics.nle + s.nle_prev) * 0.5) * o.period;
                s.r = (p - s.integral) * o.gain;
                s.a_prev = td.dynamics.a;
                s.qd_prev = *qd;
                s.nle_prev = td.dynamics.nle;
                // The state has the estimate exactly when the options have it (set at the first
                // tick, and the options are the controller's own).
                if let (Some((c, phi)), Some(f)) = (&coulomb, s.friction.as_mut()) {
                    f.adapt(model, c, o.period, &s.r, phi);
                }
                s.r
            }
        };
        if !r.iter().all(|x| x.is_finite()) {
            // The model's `b + g` without the friction model as well: the observer starts again.
            td.dynamics.nle -= friction;
            self.state = None;
            return Correction { disturbance: JVec::zeros() };
        }
        td.dynamics.nle -= r;
        Correction { disturbance: if coulomb.is_some() { r - friction } else { r } }
    }

    /// Records the tick's command (clipped to the torque limits) for the next update, and the
    /// estimate in the diagnostics.
    pub(crate) fn finish(&mut self, c: Correction, model: &Model, mut out: Output) -> Output {
        if let Some(s) = self.state.as_mut() {
            s.tau_prev = s.tau;
            for (i, j) in model.joints().iter().enumerate() {
                s.tau[i] = out.command[i].clamp(-j.limits.torque, j.limits.torque);
            }
        }
        out.diagnostics.disturbance = c.disturbance;
        out
    }
}

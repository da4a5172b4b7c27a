//! `zoh = "predict"`: compensation of the zero-order hold in the torque controllers.
//!
//! A digital torque controller samples the state at `t_k` and the drives hold its command
//! `τ_k` over `[t_k, t_k + T]`. A command computed for the state at `t_k` is then, on average
//! over the hold, half a period late: as the arm moves, `A(q)`, `J(q)`, `b + g` and the task
//! error drift away from the values the command was computed for, and the task acceleration
//! the arm actually gets differs from `ẍ*` by `O(T)`. That is a tracking floor proportional to
//! the period (on a Panda wrist crossing at 1 kHz: 7.1 µm, 0.25 ms: 1.8 µm) that no gain
//! removes. The classical remedy (the hold treated as a delay of `T/2`, e.g. Franklin, Powell &
//! Workman, *Digital Control of Dynamic Systems*) is to compute the command for the middle of
//! the hold, `t_k + h` with `h = T/2`:
//!
//! - the state there is predicted from the measurement and the model's acceleration under the
//!   previous command, `q̈ = A⁻¹ (τ_{k−1} − b − g)` (with the observer, `b + g − r`),
//!   `q̂ = q + q̇ h + ½ q̈ h²`, `q̂̇ = q̇ + q̈ h`;
//! - the reference is extrapolated to the same instant from its own derivatives, `p̂_d = p_d +
//!   v_d h + ½ a_d h²`, `R̂_d = Exp((ω_d h + ½ α_d h²)^) R_d` (base frame), `ẋ̂_d = ẋ_d + ẍ_d h`.
//!
//! The tick then runs unchanged on the predicted state and reference. Errors left: `O(T²)`
//! (the same Panda crossing, sr-osc: 7.1 µm → 0.29 µm). The acceleration comes from the model, not
//! from differentiating the measured velocity, so encoder noise is not amplified; the
//! prediction does not know about a transport delay (a delay of `d` ticks is still `d T`
//! late). The momentum observer, which then sees predicted momenta, integrates the held
//! torque accordingly (`control/observer.rs`).
//!
//! Every torque controller runs its tick inside a [`Compensation`]: `begin` predicts, fills the
//! tick data there and applies the observer's correction; `finish` records the command for
//! both (the prediction reuses the tick's factor of `A`). The order is enforced by the types:
//! `begin` returns the [`Begun`] token (the state and reference the tick must use) that
//! `finish` consumes.

use super::observer::Correction;
use super::task::TickData;
use super::{Gains, JointState, MomentumObserver, Observer, OptionsError, Output, TaskReference};
use crate::linalg::SmallCholesky;
use crate::model::Model;
use crate::spatial::{JVec, Vec3, MAX_DOF};
use std::borrow::Cow;

/// Options of the zero-order-hold compensation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZohOptions {
    /// Control period `T` (s): the time the command is held; the command is computed for
    /// `T/2` after the measurement.
    pub period: f64,
}

impl Default for ZohOptions {
    /// `T = 1 ms`.
    fn default() -> Self {
        ZohOptions { period: 1e-3 }
    }
}

/// Zero-order-hold compensation of a torque controller: none (default), or the command
/// computed for the predicted state at the middle of the hold (module docs).
///
/// ```
/// use sroc::control::{Zoh, ZohOptions};
/// assert!(Zoh::Predict(ZohOptions { period: 1e-3 }).validate().is_ok());
/// let e = Zoh::Predict(ZohOptions { period: 0.0 }).validate().unwrap_err();
/// assert_eq!(e.key(), "zoh_period");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Zoh {
    /// The command is computed for the sampled state (a plain digital controller).
    #[default]
    Off,
    /// The command is computed for the middle of the hold.
    Predict(ZohOptions),
}

impl Zoh {
    /// Checks the options: `0 < T ≤ 0.1` s.
    pub fn validate(&self) -> Result<(), OptionsError> {
        match self {
            Zoh::Off => Ok(()),
            Zoh::Predict(o) if o.period.is_finite() && o.period > 0.0 && o.period <= 0.1 => Ok(()),
            Zoh::Predict(o) => Err(super::options::invalid("zoh_period", format!("a period in (0, 0.1] s, got {}", o.period))),
        }
    }
    /// How far ahead of the measurement the command is computed, `h = T/2` (s); 0 when off.
    pub fn horizon(&self) -> f64 {
        match self {
            Zoh::Off => 0.0,
            Zoh::Predict(o) => 0.5 * o.period,
        }
    }
}

/// The state and reference a tick uses, from `ZohPredictor::predict`. Borrows the measurement
/// and the reference when off (no copy on the plain tick's path).
#[derive(Debug, Clone)]
struct Prediction<'a> {
    /// The state the tick uses (predicted, or the measurement when off).
    state: Cow<'a, JointState>,
    /// The reference the tick uses (extrapolated, or as given when off).
    reference: Cow<'a, TaskReference>,
    /// `h` (s).
    h: f64,
}

/// The zero-order-hold predictor's memory: the model's joint acceleration under the last
/// command (module docs).
///
/// ```
/// use sroc::control::{Controller, JointState, Osc, OscOptions, TaskReference, Zoh, ZohOptions};
/// let puma = sroc::model::robots::puma560();
/// let q0 = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 1.1, -0.4]).unwrap();
/// // Track a point moving at 0.2 m/s; the torque is held for T = 1 ms, the plant integrates
/// // in 20 steps per tick.
/// let run = |zoh: Zoh| -> f64 {
///     let mut c = Osc::new(OscOptions { zoh, ..Default::default() }).unwrap();
///     let mut s = JointState { q: q0, qd: sroc::JVec::zeros() };
///     let start = TaskReference::hold(&puma, &q0);
///     let v = sroc::spatial::Vec3::new(0.0, 0.2, 0.0);
///     let mut worst = 0.0f64;
///     for k in 0..400 {
///         let t = k as f64 * 1e-3;
///         let ramp = (t / 0.05).min(1.0); // reach 0.2 m/s within 50 ms
///         let mut r = start;
///         r.position += v * (if t < 0.05 { 0.5 * t * t / 0.05 } else { t - 0.025 });
///         r.twist = sroc::spatial::Vec6::new(0.0, 0.2 * ramp, 0.0, 0.0, 0.0, 0.0);
///         r.accel = sroc::spatial::Vec6::new(0.0, if t < 0.05 { 4.0 } else { 0.0 }, 0.0, 0.0, 0.0, 0.0);
///         let err = (TaskReference::hold(&puma, &s.q).position - r.position).norm();
///         if t > 0.25 {
///             worst = worst.max(err);
///         }
///         let tau = c.tick(&puma, &s, &r).command;
///         for _ in 0..20 {
///             let qdd = sroc::dynamics::forward_dynamics(&puma, &s.q, &s.qd, &tau).unwrap();
///             s.qd += qdd * 5e-5;
///             s.q += s.qd * 5e-5;
///         }
///     }
///     worst
/// };
/// let (off, on) = (run(Zoh::Off), run(Zoh::Predict(ZohOptions { period: 1e-3 })));
/// assert!(on < off / 3.0, "{on} {off}"); // the half-period lag of the hold is gone
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct ZohPredictor {
    qdd: Option<JVec>,
}

impl ZohPredictor {
    /// Forgets the last acceleration (the next prediction uses the velocity alone).
    pub fn reset(&mut self) {
        self.qdd = None;
    }

    /// The state and reference at the middle of the hold (module docs); the measurement and
    /// the reference as given when `zoh` is off.
    fn predict<'a>(&self, zoh: Zoh, state: &'a JointState, reference: &'a TaskReference) -> Prediction<'a> {
        let h = zoh.horizon();
        if h == 0.0 {
            return Prediction { state: Cow::Borrowed(state), reference: Cow::Borrowed(reference), h };
        }
        let qdd = self.qdd.unwrap_or_else(JVec::zeros);
        let predicted = JointState { q: state.q + state.qd * h + qdd * (0.5 * h * h), qd: state.qd + qdd * h };
        let mut r = *reference;
        let (v, a) = (reference.twist.fixed_rows::<3>(0).into_owned(), reference.accel.fixed_rows::<3>(0).into_owned());
        let (w, alpha) = (reference.twist.fixed_rows::<3>(3).into_owned(), reference.accel.fixed_rows::<3>(3).into_owned());
        r.position += v * h + a * (0.5 * h * h);
        let turn: Vec3 = w * h + alpha * (0.5 * h * h);
        r.rotation = nalgebra::Rotation3::new(turn).matrix() * reference.rotation;
        r.twist += reference.accel * h;
        Prediction { state: Cow::Owned(predicted), reference: Cow::Owned(r), h }
    }

    /// Records the model's acceleration under the tick's command (clipped to the torque
    /// limits), `q̈ = A⁻¹ (τ − b − g)` from the tick's factor of `A` and (corrected) `b + g`, for
    /// the next prediction. Nothing when off; forgets it when it is not finite or `A` could not
    /// be factored.
    fn finish(&mut self, p: Prediction, model: &Model, td: &TickData, a: Option<&SmallCholesky<MAX_DOF>>, out: &Output) {
        if p.h == 0.0 {
            return;
        }
        let mut rhs = JVec::zeros();
        for (i, j) in model.joints().iter().enumerate() {
            rhs[i] = out.command[i].clamp(-j.limits.torque, j.limits.torque) - td.dynamics.nle[i];
        }
        self.qdd = a.map(|c| c.solve(&rhs)).filter(|x| x.iter().all(|v| v.is_finite()));
    }
}

/// What every torque controller keeps around its tick: the momentum observer's estimate and
/// the hold prediction's last acceleration (module docs).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Compensation {
    observer: MomentumObserver,
    predictor: ZohPredictor,
}

impl Compensation {
    /// The observer's Coulomb friction estimate ([`MomentumObserver::coulomb_estimate`]).
    pub(crate) fn coulomb_estimate(&self) -> Option<crate::spatial::JVec> {
        self.observer.coulomb_estimate()
    }
}

/// The state and reference a torque tick must use, from
/// [`Compensation::begin`], to be handed back to [`Compensation::finish`] with its output.
#[must_use = "the tick's command must be recorded with Compensation::finish"]
pub(crate) struct Begun<'a> {
    prediction: Prediction<'a>,
    correction: Correction,
}

impl Begun<'_> {
    /// The state the tick uses (predicted for the middle of the hold, or the measurement).
    pub(crate) fn state(&self) -> &JointState {
        &self.prediction.state
    }
    /// The reference the tick uses.
    pub(crate) fn reference(&self) -> &TaskReference {
        &self.prediction.reference
    }
}

impl Compensation {
    /// Forgets the observer's estimate and the last acceleration.
    pub(crate) fn reset(&mut self) {
        self.observer.reset();
        self.predictor.reset();
    }

    /// Predicts the state and reference (`zoh`), fills `td` there and replaces its `b + g` by
    /// the observer's `b + g − r` (`observer`).
    pub(crate) fn begin<'a>(
        &mut self,
        model: &Model,
        state: &'a JointState,
        reference: &'a TaskReference,
        gains: &Gains,
        (observer, zoh): (Observer, Zoh),
        td: &mut TickData,
    ) -> Begun<'a> {
        let prediction = self.predictor.predict(zoh, state, reference);
        td.fill(model, &prediction.state, &prediction.reference, gains);
        let correction = self.observer.correct(model, observer, td, &prediction.state.qd, prediction.h);
        Begun { prediction, correction }
    }

    /// Records the tick's command for the observer and the prediction (with `a`, the tick's
    /// Cholesky factor of `A`, `task::factor_a`, not computed again), and the estimate in the
    /// diagnostics.
    pub(crate) fn finish(&mut self, b: Begun, model: &Model, td: &TickData, a: Option<&SmallCholesky<MAX_DOF>>, out: Output) -> Output {
        let out = self.observer.finish(b.correction, model, out);
        self.predictor.finish(b.prediction, model, td, a, &out);
        out
    }
}

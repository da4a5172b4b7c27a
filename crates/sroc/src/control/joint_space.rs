//! Joint-space objectives of the singularity-robust controllers: the joint limits (a potential
//! in the null space and hard acceleration bounds on the command) and, for redundant arms, a
//! posture held in the null space.
//!
//! # Joint limits
//!
//! * **Null-space potential** (gradient projection, Liégeois 1977): within a band `ρ_i` of a
//!   limit, `v_L = ½ k_L Σ_i d_i²` with `d_i` the depth into the band
//!   (`q_i − (q_max,i − ρ_i)` above, `(q_min,i + ρ_i) − q_i` below), so that
//!   `−∇v_L` pushes the joint out of the band through whatever null space the task leaves,
//!   with joint damping `D_L q̇_i` on the joints inside their band. `ρ_i = min(0.1 (q_max − q_min),
//!   0.3 rad)`.
//! * **Hard bounds** (the acceleration form of the bounds of Flacco, De Luca & Khatib,
//!   "Control of redundant robots under hard joint constraints: saturation in the null space",
//!   IEEE T-RO 31(3), 2015): over a horizon `T`,
//!   `q̈_i ≤ min((v_max,i − q̇_i)/T, (q_max,i − q_i − 2 q̇_i T)/T²)` and symmetrically from below.
//!   Applied at equality every tick, the position bound makes the distance `Δ` to the limit obey
//!   `Δ̈ + (2/T) Δ̇ + Δ/T² = 0`: critically damped, so a joint driven at its limit stops there.
//!   The form used before, `2 (Δ − q̇ T)/T²` (the limit reached at `T` under constant
//!   acceleration), gives `Δ̈ + (2/T) Δ̇ + 2Δ/T² = 0`, damping ratio `1/√2`, and overshoots: the Panda's q7,
//!   arriving at 2 rad/s, passed its limit by 7.9 mrad.
//! * **Saturation in the null space** (SNS, the same paper's algorithm at acceleration level,
//!   [`saturate_in_null_space`]): when the command's joint acceleration `q̈` breaks a bound, the
//!   joint breaking it most is set to its bound, `δ_S = q̈_S,bound − q̈_S`, and the other joints
//!   take `δ_F = −J_Fᵀ (J_F J_Fᵀ)⁻¹ J_S δ_S`, the least change that keeps the tracked task
//!   acceleration `J_C q̈` (`J_C` the collapsed task Jacobian, `J_F`, `J_S` its free and saturated
//!   columns); repeated while a free joint breaks its bound and `J_F` keeps full row rank. The
//!   task is then kept exactly, and the joint held at its limit, where the task allows it: a
//!   redundant arm, or a 6-joint arm inside a region. Where it does not, the command bound
//!   ([`super::bound`]) scales the task acceleration down until every joint's acceleration is
//!   within them; a joint whose bound the rest of the command already breaks (momentum into a
//!   limit) gets the torque that brings its acceleration to the bound. With the SVD source that
//!   brake is one step `t v_min` of the joint acceleration ([`step_into_bounds`], the least
//!   `|t|` that brings every joint within its bounds, where one exists): it changes the task
//!   acceleration along `u_min` alone (`J v_min = σ_min u_min`), the direction a nearby
//!   singularity makes expensive, where the joint-by-joint brake disturbs every task direction
//!   (UR5 elbow reach, the elbow at its speed limit on the way into the fold: peak orientation
//!   error 1.18° → 0.703°, osc-dls 0.69° at 2.6× the speed limit).
//!
//! # Posture (redundant arms, `n > m`)
//!
//! `q̈₀ = k_P (q_P − q) − D_P q̇` in the null space of the task, `q_P` the configuration at the
//! first tick ([`Posture::HoldStart`]), a given one, or the centre of the joint ranges. It ranks
//! below the singularity null motion: its weight is `1 − max_k (1 − β_k)`, zero where a
//! singularity is fully collapsed.

use crate::model::Model;
use crate::spatial::{JVec, Jac, Mat6, MAX_DOF};

/// Horizon `T` of the hard joint-limit bounds (s).
pub const LIMIT_HORIZON: f64 = 0.05;
/// Largest limit band `ρ` (rad or m) and its fraction of the range.
const BAND_MAX: f64 = 0.3;
const BAND_FRACTION: f64 = 0.1;

/// The posture a redundant arm holds in the null space of its task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Posture {
    /// No posture task (the self-motion is free).
    Off,
    /// The configuration at the first tick.
    HoldStart,
    /// The centre of each joint's range (joints without limits: the start).
    Centre,
    /// A given configuration.
    Fixed(JVec),
}

/// Joint-space objectives (options of `sr-osc`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointObjectives {
    /// Joint limits honoured (null-space potential and hard bounds) or ignored.
    pub limits: LimitHandling,
    /// The posture of a redundant arm.
    pub posture: Posture,
    /// Posture stiffness `k_P` (1/s²) and damping `D_P` (1/s).
    pub posture_gains: (f64, f64),
}

/// Whether the joint limits are honoured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimitHandling {
    /// Ignored.
    Off,
    /// Null-space potential with stiffness `k_L` (1/s²) and damping `D_L` (1/s), and hard bounds.
    On {
        /// `k_L`.
        gain: f64,
        /// `D_L`.
        damping: f64,
    },
}

impl Default for JointObjectives {
    /// Limits on (`k_L = 400 /s²`, `D_L = 40 /s`), posture held from the start (`k_P = 100 /s²`,
    /// `D_P = 20 /s`).
    fn default() -> Self {
        JointObjectives {
            limits: LimitHandling::On { gain: 400.0, damping: 40.0 },
            posture: Posture::HoldStart,
            posture_gains: (100.0, 20.0),
        }
    }
}

impl JointObjectives {
    /// Gains finite and `≥ 0`; a fixed posture finite.
    pub fn validate(&self) -> Result<(), super::OptionsError> {
        let bad = |key: &'static str, x: f64| super::OptionsError::Invalid { key, message: format!("a finite value ≥ 0, got {x}") };
        if let LimitHandling::On { gain, damping } = self.limits {
            for (k, x) in [("limit_gain", gain), ("limit_damping", damping)] {
                if !(x.is_finite() && x >= 0.0) {
                    return Err(bad(k, x));
                }
            }
        }
        for (k, x) in [("posture_gain", self.posture_gains.0), ("posture_damping", self.posture_gains.1)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(bad(k, x));
            }
        }
        if let Posture::Fixed(q) = self.posture {
            if !q.iter().all(|x| x.is_finite()) {
                return Err(super::OptionsError::Invalid { key: "posture_q", message: "finite joint values".into() });
            }
        }
        Ok(())
    }
}

/// The posture target, fixed at the first tick where it depends on the state.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PostureTracker {
    target: Option<JVec>,
}

impl PostureTracker {
    /// The posture `q_P` for `objectives` (`None`: no posture task).
    pub(crate) fn target(&mut self, model: &Model, q: &JVec, posture: Posture) -> Option<JVec> {
        match posture {
            Posture::Off => None,
            Posture::Fixed(t) => Some(t),
            Posture::HoldStart => Some(*self.target.get_or_insert(*q)),
            Posture::Centre => {
                let start = *self.target.get_or_insert(*q);
                let mut t = start;
                for (i, j) in model.joints().iter().enumerate() {
                    if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                        t[i] = 0.5 * (j.limits.lower + j.limits.upper);
                    }
                }
                Some(t)
            }
        }
    }
}

/// The limit band `ρ_i` of joint `i` (`∞`-free: 0 for a joint without both limits).
fn band(lower: f64, upper: f64) -> f64 {
    if lower.is_finite() && upper.is_finite() {
        (BAND_FRACTION * (upper - lower)).min(BAND_MAX)
    } else {
        BAND_MAX
    }
}

/// Whether any joint has a finite position or velocity limit (without one, [`limit_accel`] is
/// zero and every bound of [`acceleration_bounds`] infinite).
pub(crate) fn any_joint_limited(model: &Model) -> bool {
    model.joints().iter().any(|j| j.limits.lower.is_finite() || j.limits.upper.is_finite() || j.limits.velocity.is_finite())
}

/// The null-space acceleration of the limit potential, `−∇v_L − D_L q̇` on the joints within their
/// band (zero elsewhere), and whether any joint is within its band.
pub(crate) fn limit_accel(model: &Model, q: &JVec, qd: &JVec, gain: f64, damping: f64) -> (JVec, bool) {
    let mut a = JVec::zeros();
    let mut any = false;
    for (i, j) in model.joints().iter().enumerate() {
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        let rho = band(lo, hi);
        let depth = if hi.is_finite() && q[i] > hi - rho {
            q[i] - (hi - rho)
        } else if lo.is_finite() && q[i] < lo + rho {
            q[i] - (lo + rho)
        } else {
            continue;
        };
        any = true;
        a[i] = -gain * depth - damping * qd[i];
    }
    (a, any)
}

/// The hard acceleration bounds `(q̈_min, q̈_max)` of the module docs (`∓∞` where unlimited;
/// `q̈_min ≤ q̈_max` always).
pub(crate) fn acceleration_bounds(model: &Model, q: &JVec, qd: &JVec) -> (JVec, JVec) {
    let t = LIMIT_HORIZON;
    let mut lo = JVec::repeat(f64::NEG_INFINITY);
    let mut hi = JVec::repeat(f64::INFINITY);
    for (i, j) in model.joints().iter().enumerate() {
        let l = &j.limits;
        let (mut a_hi, mut a_lo) = (f64::INFINITY, f64::NEG_INFINITY);
        if l.velocity.is_finite() {
            a_hi = a_hi.min((l.velocity - qd[i]) / t);
            a_lo = a_lo.max((-l.velocity - qd[i]) / t);
        }
        if l.upper.is_finite() {
            a_hi = a_hi.min((l.upper - q[i] - 2.0 * qd[i] * t) / (t * t));
        }
        if l.lower.is_finite() {
            a_lo = a_lo.max((l.lower - q[i] - 2.0 * qd[i] * t) / (t * t));
        }
        // Beyond a limit already (or too fast to stop within it) the two bounds can cross: take
        // their midpoint, the nearest consistent value.
        if a_lo > a_hi {
            let mid = 0.5 * (a_lo + a_hi);
            (a_lo, a_hi) = (mid, mid);
        }
        lo[i] = a_lo;
        hi[i] = a_hi;
    }
    (lo, hi)
}

/// The largest `α ∈ [0, 1]` with `lo_i ≤ base_i + α add_i ≤ hi_i` on the first `n` joints that
/// `base` satisfies (joints `base` already violates are left to the caller).
pub(crate) fn fit_between(base: &JVec, add: &JVec, lo: &JVec, hi: &JVec, n: usize) -> f64 {
    let mut alpha = 1.0f64;
    for i in 0..n {
        let (b, a) = (base[i], add[i]);
        if b > hi[i] || b < lo[i] {
            continue;
        }
        if a > 0.0 && hi[i].is_finite() {
            alpha = alpha.min((hi[i] - b) / a);
        } else if a < 0.0 && lo[i].is_finite() {
            alpha = alpha.min((lo[i] - b) / a);
        }
    }
    alpha.max(0.0)
}

/// The step `t` of least magnitude with `lo ≤ x + t v ≤ hi` on the first `n` joints (`None`
/// if there is none; `Some(0)` if `x` is within already).
pub(crate) fn step_into_bounds(x: &JVec, v: &JVec, lo: &JVec, hi: &JVec, n: usize) -> Option<f64> {
    let (mut t_lo, mut t_hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..n {
        if v[i].abs() > 1e-12 {
            let (a, b) = ((lo[i] - x[i]) / v[i], (hi[i] - x[i]) / v[i]);
            t_lo = t_lo.max(a.min(b));
            t_hi = t_hi.min(a.max(b));
        } else if x[i] < lo[i] || x[i] > hi[i] {
            return None;
        }
    }
    if t_lo > t_hi {
        None
    } else if t_lo > 0.0 {
        Some(t_lo)
    } else if t_hi < 0.0 {
        Some(t_hi)
    } else {
        Some(0.0)
    }
}

/// How far `x` is outside `[lo, hi]` (0 within).
fn excess(x: f64, lo: f64, hi: f64) -> f64 {
    (x - hi).max(lo - x).max(0.0)
}

/// What [`saturate_in_null_space`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Saturation {
    /// Every joint is within its bounds: nothing to change.
    Within,
    /// The changed `q̈`: the joints past their bounds held at them, the task acceleration kept.
    Saturated(JVec),
    /// The free columns lost full row rank before every joint was within its bounds.
    Infeasible,
}

/// Saturation in the null space (module docs): `q̈` changed so that every one of the first `n`
/// joints is within `[lo, hi]` while the task acceleration `J_C q̈` (`jc`, its first `r` rows;
/// the others are ignored) is kept.
///
/// Each round saturates the free joint that exceeds its bound most and solves
/// `δ_F = −J_Fᵀ (J_F J_Fᵀ)⁻¹ J_S δ_S` (a Cholesky of the `r × r` matrix; the rows past `r` are
/// padded with the identity). At most `n` rounds, no heap allocation.
pub(crate) fn saturate_in_null_space(jc: &Jac, r: usize, n: usize, qdd: &JVec, lo: &JVec, hi: &JVec) -> Saturation {
    let n = n.min(MAX_DOF);
    let r = r.min(6);
    let mut jr = *jc;
    for t in r..6 {
        jr.row_mut(t).fill(0.0);
    }
    let mut saturated = [false; MAX_DOF];
    let mut out = *qdd;
    for k in 0..=n {
        let worst = (0..n)
            .filter(|&i| !saturated[i])
            .map(|i| (i, excess(out[i], lo[i], hi[i])))
            .filter(|&(_, e)| e > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = worst else {
            return if k == 0 { Saturation::Within } else { Saturation::Saturated(out) };
        };
        saturated[i] = true;
        if n - (k + 1) < r {
            return Saturation::Infeasible;
        }
        // δ_S on the saturated joints (from the command asked for), J_S δ_S on the task rows.
        let mut delta = JVec::zeros();
        let mut jf = jr;
        for (j, _) in saturated.iter().enumerate().take(n).filter(|(_, s)| **s) {
            delta[j] = qdd[j].max(lo[j]).min(hi[j]) - qdd[j];
            jf.column_mut(j).fill(0.0);
        }
        let mut m: Mat6 = jf * jf.transpose();
        for t in r..6 {
            m[(t, t)] = 1.0;
        }
        let Some(chol) = m.cholesky() else {
            return Saturation::Infeasible;
        };
        out = qdd + delta - jf.transpose() * chol.solve(&(jr * delta));
        if !out.iter().all(|x| x.is_finite()) {
            return Saturation::Infeasible;
        }
    }
    Saturation::Infeasible
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_stop_a_joint_before_its_limit() {
        let m = crate::model::robots::puma560_std();
        let j = &m.joints()[1].limits;
        assert!(j.upper.is_finite());
        // Moving up at 1 rad/s, 1 cm below the limit: the bound decelerates.
        let mut q = JVec::zeros();
        let mut qd = JVec::zeros();
        q[1] = j.upper - 0.01;
        qd[1] = 1.0;
        let (_, hi) = acceleration_bounds(&m, &q, &qd);
        assert!(hi[1] < 0.0);
        let (a, any) = limit_accel(&m, &q, &qd, 400.0, 40.0);
        assert!(any && a[1] < 0.0);
        // Far from the limits: no bound, no potential.
        q[1] = 0.5 * (j.upper + j.lower);
        qd[1] = 0.0;
        let (a, any) = limit_accel(&m, &q, &qd, 400.0, 40.0);
        assert!(!any && a == JVec::zeros());
        // Only torque limits: nothing to honour.
        assert!(any_joint_limited(&m) && !any_joint_limited(&crate::model::robots::puma560()));
    }

    #[test]
    fn bounds_never_cross_even_beyond_the_limits() {
        use crate::model::{Dh, DhConvention, Inertial, JointSpec, Limits, ModelBuilder};
        let link = || {
            JointSpec::revolute(DhConvention::Standard, Dh { a: 0.5, ..Dh::default() })
                .with_inertial(Inertial::from_components(1.0, [-0.25, 0.0, 0.0], [1e-3, 0.02, 0.02, 0.0, 0.0, 0.0]))
                .with_limits(Limits { lower: -1.0, upper: 1.0, velocity: 2.0, torque: 50.0 })
        };
        let m = ModelBuilder::new("limited").joint(link()).joint(link()).build().unwrap();
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let q = m.joint_vector("q", &[3.0 * next(), 3.0 * next()]).unwrap();
            let qd = m.joint_vector("qd", &[10.0 * next(), 10.0 * next()]).unwrap();
            let (lo, hi) = acceleration_bounds(&m, &q, &qd);
            for i in 0..2 {
                assert!(lo[i] <= hi[i], "q {q} qd {qd}: [{}, {}]", lo[i], hi[i]);
            }
        }
    }

    #[test]
    fn saturation_in_the_null_space_keeps_the_task_and_the_bounds() {
        // A 6 × 7 task Jacobian (a fixed pseudo-random one, well conditioned) and an acceleration
        // that breaks joint 7's upper bound.
        let mut jc = Jac::zeros();
        let mut x = 0.3f64;
        for t in 0..6 {
            for i in 0..7 {
                x = (x * 9301.0 + 49297.0) % 233280.0;
                jc[(t, i)] = x / 233280.0 - 0.5 + if t == i { 1.0 } else { 0.0 };
            }
        }
        let mut qdd = JVec::zeros();
        for i in 0..7 {
            qdd[i] = 0.5 * (i as f64) - 1.0;
        }
        qdd[6] = 9.0;
        let lo = JVec::repeat(-10.0);
        let mut hi = JVec::repeat(10.0);
        hi[6] = 2.0;
        let Saturation::Saturated(out) = saturate_in_null_space(&jc, 6, 7, &qdd, &lo, &hi) else {
            panic!("one joint saturated, six left for six rows");
        };
        assert!((out[6] - 2.0).abs() < 1e-12, "{out}");
        assert!((jc * out - jc * qdd).norm() < 1e-10 * (jc * qdd).norm());
        for i in 0..7 {
            assert!(out[i] >= lo[i] - 1e-12 && out[i] <= hi[i] + 1e-12, "{i}: {out}");
        }
        // Within the bounds already: unchanged.
        hi[6] = 10.0;
        assert_eq!(saturate_in_null_space(&jc, 6, 7, &qdd, &lo, &hi), Saturation::Within);
        // Six joints for six rows: no joint to spare.
        let mut hi6 = JVec::repeat(5.0);
        hi6[5] = 0.0;
        let mut q6 = qdd;
        q6[6] = 0.0;
        q6[5] = 3.0;
        assert_eq!(saturate_in_null_space(&jc, 6, 6, &q6, &lo, &hi6), Saturation::Infeasible);
        // Five task rows (a collapsed task): six joints leave one to spare.
        // (The sixth row of `jc` is then ignored: it must not change the result.)
        let Saturation::Saturated(five) = saturate_in_null_space(&jc, 5, 6, &q6, &lo, &hi6) else {
            panic!("five rows, one joint saturated, five left");
        };
        let mut jc5 = jc;
        jc5.row_mut(5).fill(7.0);
        assert_eq!(saturate_in_null_space(&jc5, 5, 6, &q6, &lo, &hi6), Saturation::Saturated(five));
        assert!((five[5] - hi6[5]).abs() < 1e-12);
        assert!(((jc * five).rows(0, 5) - (jc * q6).rows(0, 5)).norm() < 1e-10);
    }

    #[test]
    fn fit_between_keeps_bounds() {
        let base = JVec::from_element(0.0);
        let mut add = JVec::zeros();
        add[0] = 10.0;
        let lo = JVec::repeat(-1.0);
        let hi = JVec::repeat(2.0);
        assert!((fit_between(&base, &add, &lo, &hi, 1) - 0.2).abs() < 1e-15);
    }

    #[test]
    fn the_least_step_along_v_into_the_bounds() {
        let j = |v: &[f64]| JVec::from_iterator(v.iter().copied().chain(std::iter::repeat(0.0)).take(crate::spatial::MAX_DOF));
        let (lo, hi) = (j(&[-1.0, -1.0, -1.0]), j(&[1.0, 1.0, 1.0]));
        // Within already: no step.
        assert_eq!(step_into_bounds(&j(&[0.5, 0.0, 0.0]), &j(&[1.0, 0.0, 0.0]), &lo, &hi, 3), Some(0.0));
        // Joint 2 at 3 along v = (0, 2, 1): t = −1 brings it to 1 and joint 3 to −1.
        assert_eq!(step_into_bounds(&j(&[0.0, 3.0, 0.0]), &j(&[0.0, 2.0, 1.0]), &lo, &hi, 3), Some(-1.0));
        // ... and with joint 3 at −0.5 no step reaches both.
        assert_eq!(step_into_bounds(&j(&[0.0, 3.0, -0.5]), &j(&[0.0, 2.0, 1.0]), &lo, &hi, 3), None);
        // A joint out of bounds that v does not move: none.
        assert_eq!(step_into_bounds(&j(&[2.0, 0.0, 0.0]), &j(&[0.0, 1.0, 0.0]), &lo, &hi, 3), None);
        // Unbounded joints never constrain the step.
        let inf = j(&[f64::INFINITY; 3]);
        assert_eq!(
            step_into_bounds(&j(&[0.0, 3.0, 0.0]), &j(&[0.0, 1.0, 5.0]), &(-inf), &j(&[f64::INFINITY, 1.0, f64::INFINITY]), 3),
            Some(-2.0)
        );
    }
}

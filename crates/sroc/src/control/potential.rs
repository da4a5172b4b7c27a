//! The null potentials `v₀` of the singularity-robust controllers and their gradients (eq.
//! 13–15; see the module docs of [`crate::control`]): type I (drive `s` back to the region
//! boundary on the side the arm came from), type II (turn the lost direction perpendicular to
//! the commanded motion), and the `σ_min` potential of the SVD direction source.

use super::region::{CatalogEval, SigmaMin};
use super::task::{Level, TickData};
use crate::kinematics::{bias_acceleration, forward_kinematics, Point};
use crate::model::{LostDirection, Model, SingularityType};
use crate::singularity::direction_base;
use crate::spatial::{JVec, Vec3, Vec6};

/// Angle (rad) between the lost direction and the commanded motion below which a type II null
/// motion turns in its chosen sense rather than by the local gradient.
const PHI_DECIDED: f64 = 0.05;

/// Chooses the sense in which a type II null motion turns the lost direction `d`: the one in
/// which the null motion itself moves the control point along the commanded motion.
///
/// `dq` is the joint motion that a positive push on the associated joint produces in the null
/// space of the collapsed task; `J dq` then lies along the lost direction (it is all the null
/// motion can do to the task) and `sign((J dq)·d · f·d)` is the helpful sense. Returns `None`
/// when undecidable (exactly singular, or no commanded motion along `d`).
pub(crate) fn turning_sense<D: Level>(td: &TickData<D>, d6: &Vec6, dq: &JVec) -> Option<f64> {
    let along = d6.dot(&(td.task.full * dq));
    let command = d6.dot(&td.velocity_command);
    if along.abs() > 1e-9 * (1.0 + dq.norm()) && command.abs() > 1e-9 {
        Some((along * command).signum())
    } else {
        None
    }
}

/// Gradient `∇v₀` of one catalog singularity's null potential (see the module docs); `sense`
/// (±1) is the turning sense of a type II null motion near alignment.
pub(crate) fn potential_gradient<D: Level>(
    model: &Model,
    td: &TickData<D>,
    k: usize,
    cat: &mut CatalogEval,
    d6: &Vec6,
    gain: f64,
    sense: f64,
) -> JVec {
    let decl = &model.singularities()[k];
    match decl.kind {
        SingularityType::I => {
            // `sense` is the side the arm came from: drive s back to sense · s0.
            let s = cat.values[k];
            let s0 = decl.threshold;
            let target = sense * s0;
            let g = cat.gradient(model, &td.kin, k);
            let g2 = g.norm_squared();
            if g2 < 1e-18 {
                return JVec::zeros();
            }
            // (s − s_t)/|∇s| is the joint-space distance to the target level set (rad): the
            // gain acts on it as a stiffness, independent of the units and scale of s.
            g * (gain * (s - target) / g2)
        }
        SingularityType::II => {
            let d6 = *d6;
            let rotational = d6.fixed_rows::<3>(3).norm() > d6.fixed_rows::<3>(0).norm();
            let pick = |v: &Vec6| -> Vec3 {
                if rotational {
                    v.fixed_rows::<3>(3).into_owned()
                } else {
                    v.fixed_rows::<3>(0).into_owned()
                }
            };
            let f = pick(&td.velocity_command);
            let fnorm = f.norm();
            if fnorm < 1e-9 {
                return JVec::zeros();
            }
            let fh = f / fnorm;
            let d = pick(&d6);
            let js = decl.associated_joint;
            // ∂d/∂q_S: analytic for a direction fixed in a frame that joint S moves.
            let dd = match decl.direction {
                LostDirection::InFrame(_) => {
                    let (r, _) = td.kin.joint_frame(js);
                    r.column(2).cross(&d)
                }
                _ => {
                    let h = 1e-6;
                    let mut qp = *td.kin.q();
                    qp[js] += h;
                    let dp = pick(&direction_base(model, &forward_kinematics(model, &qp), decl));
                    (dp - d) / h
                }
            };
            let sign = if d.dot(&fh) < 0.0 { -1.0 } else { 1.0 };
            let (d, dd) = (d * sign, dd * sign);
            let c = d.dot(&fh).clamp(0.0, 1.0);
            let phi = c.acos();
            let sphi = phi.sin();
            // Near alignment the geometric sign of ∂φ/∂q_S is meaningless (φ has a cone point at
            // 0): turn in the sense chosen by the controller (see `turning_sense`).
            let dphi = if phi > PHI_DECIDED { -fh.dot(&dd) / sphi } else { sense * (dd - fh * fh.dot(&dd)).norm() };
            // Fade in with the commanded motion's magnitude (φ is meaningless when f ≈ 0).
            let w = (fnorm / 1e-3).min(1.0);
            let mut g = JVec::zeros();
            g[js] = w * gain * (phi - std::f64::consts::FRAC_PI_2) * dphi;
            g
        }
    }
}

/// `∇v₀` of the `σ_min` potential of the SVD source, `v₀ = ½ k_N ((σ_min − σ0)/|∇σ_min|)²`
/// weighted by `w = 1 − β(σ_min)`: drives `σ_min` back up to `σ0` (the type I potential on
/// `σ_min`). Zero where the gradient vanishes.
pub(crate) fn sigma_min_gradient(sm: &SigmaMin, sigma0: f64, w: f64, gain: f64) -> Option<JVec> {
    let g2 = sm.grad.norm_squared();
    if w > 0.0 && g2 > 1e-18 {
        Some(sm.grad * (w * gain * (sm.sigma - sigma0) / g2))
    } else {
        None
    }
}

/// Whether the reference lies beyond the fold of the workspace at the smallest singular pair
/// (the SVD source's counterpart of a boundary singularity with the reference out of reach).
///
/// Along the null motion `q(s) = q + s v_min`, the pose moves along `u_min` by
/// `σ_min s + ½ c s²` with the curvature `c = u_minᵀ J̇(v_min) v_min` (the bias acceleration at
/// `q̇ = v_min`). The error's component `e_u = u_minᵀ e` can be taken up by that motion only if
/// `σ_min s + ½ c s² = e_u` has a real root, `σ_min² + 2 c e_u ≥ 0`. Beyond the fold it has none
/// (an elbow stretched toward a reference out of reach: every motion along `±v_min` folds the
/// arm away from it), and driving `σ_min` back up to `σ0` would only pull the arm off the pose
/// the task can still reach; so the `σ_min` potential stands aside while
/// `−2 c e_u > σ_min² + (FOLD_MARGIN σ0)²`, the margin keeping a reference held on the locus
/// (`e_u` of the order of the sensor noise) with its escape.
pub(crate) fn reference_beyond_fold<D: Level>(model: &Model, td: &TickData<D>, sm: &SigmaMin, error: &Vec6, sigma0: f64) -> bool {
    let c = sm.u6.dot(&bias_acceleration(model, &td.kin, &sm.v, &Point::control_point(model)));
    let e_u = sm.u6.dot(error);
    -2.0 * c * e_u > sm.sigma * sm.sigma + (FOLD_MARGIN * sigma0).powi(2)
}

/// The margin of [`reference_beyond_fold`], as a fraction of `σ0`.
const FOLD_MARGIN: f64 = 0.5;

/// Null motions whose rate of change of the measure is below this fraction of its gradient's
/// norm leave the singular manifold only at second order (type II), as in
/// [`crate::singularity::classify`].
pub(crate) const TYPE_TEST_RATE: f64 = 0.05;

/// The run-time type test of the SVD source: the null motion of the collapsed task at `σ_min` is
/// `v_min` (the collapsed task drops `u_min`, and `J v_min = σ_min u_min`); it escapes (type I)
/// when `|∇σ_min · v_min| > 0.05 |∇σ_min|`, else it only turns `u_min` (type II).
pub(crate) fn svd_type(sm: &SigmaMin) -> SingularityType {
    let g = sm.grad.norm();
    if g > 0.0 && sm.grad.dot(&sm.v).abs() > TYPE_TEST_RATE * g * sm.v.norm() {
        SingularityType::I
    } else {
        SingularityType::II
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::region::sigma_min_pair;
    use crate::control::{Gains, JointState, TaskReference};
    use crate::linalg::{SigmaMinTracker, Svd};
    use crate::model::robots;
    use crate::spatial::Vec3;

    /// The planar arm (links 0.5 and 0.4 m) near its stretched elbow (`q2 = 0.01`, reach
    /// 0.9 m): a reference 5 cm further out along the arm is beyond the fold, one 5 cm further in
    /// is not (folding the elbow reaches it), and neither is a hold of the pose (no error), nor,
    /// with the elbow bent (`q2 = 0.6`, reach 0.860 m), a reference 2 cm further out (within
    /// reach: stretching the elbow takes it).
    #[test]
    fn a_reference_past_the_stretched_elbow_is_beyond_the_fold() {
        let m = robots::planar2();
        let beyond = |q2: f64, radial: f64| {
            let q = m.joint_vector("q", &[0.2, q2]).unwrap();
            let state = JointState { q, qd: JVec::zeros() };
            let mut r = TaskReference::hold(&m, &q);
            let p = r.position;
            r.position = p + Vec3::new(p.x, p.y, 0.0).normalize() * radial;
            let mut td = TickData::<crate::control::task::KinematicOnly>::default();
            td.fill(&m, &state, &r, &Gains::default());
            let (mut tracker, mut sv) = (SigmaMinTracker::default(), Svd::default());
            let sm = sigma_min_pair(&m, &td, 0.02, &mut tracker, &mut sv).unwrap();
            reference_beyond_fold(&m, &td, &sm, &td.error, 0.02)
        };
        assert!(beyond(0.01, 0.05));
        assert!(beyond(-0.01, 0.05), "either side of the locus");
        assert!(!beyond(0.01, -0.05));
        assert!(!beyond(0.01, 0.0));
        assert!(!beyond(0.01, 1e-5), "within the margin");
        assert!(!beyond(0.6, 0.02));
    }
}

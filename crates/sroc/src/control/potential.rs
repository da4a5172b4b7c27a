//! The null potentials `v₀` of the singularity-robust controllers and their gradients (eq.
//! 13–15; see the module docs of [`crate::control`]): type I (drive `s` back to the region
//! boundary on the side the arm came from), type II (turn the lost direction perpendicular to
//! the commanded motion), and the `σ_min` potential of the SVD direction source.

use super::region::{CatalogEval, SigmaMin};
use super::task::{Level, TickData};
use crate::kinematics::forward_kinematics;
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

//! The configuration branch of a type II escape.
//!
//! At a type II singularity the null motion only turns the lost direction, and it can turn it in
//! either sense; which sense is right depends on where the task is going, not on the measured
//! state (which, exactly at the singularity, says nothing: sensor noise would pick the sense).
//! The branch tracker decides from the reference ahead:
//!
//! 1. **Decision** (when the singularity starts taking part): with `n` the unit joint motion
//!    that a positive push on the associated joint `q_S` produces in the null space of the
//!    collapsed task, the previewed pose `X_H` is solved by damped least squares
//!    ([`crate::inverse_kinematics`]) from the two seeds `q ± δ n` (`δ` = [`SEED_OFFSET`]),
//!    giving `q*₊` and `q*₋`. If they are the same solution, or if one is nearer the measured
//!    `q` by more than [`SYMMETRY_MARGIN`] (joint distance), the nearer is chosen; otherwise the
//!    two branches are equally far (the reference does not tell them apart, e.g. a command purely
//!    along the lost direction from exact alignment) and the positive sense `q*₊` is taken, so
//!    that the choice never depends on noise.
//! 2. **Commitment** (hysteresis): the chosen `q*` is then tracked by one warm-started step per
//!    tick toward the moving preview, so it stays on its branch, until no type II singularity
//!    takes part any more.
//!
//! The null motion drives the arm toward `q*` within the null space of the collapsed task,
//! `τ₀ = A (k_B (q* − q) − D_B q̇)` (projected by `N_Cᵀ`), so it turns the lost direction to where
//! the previewed pose needs it, before the commanded motion along it arrives.

use crate::inverse_kinematics::{inverse_kinematics, inverse_kinematics_step, IkOptions};
use crate::model::Model;
use crate::spatial::{JVec, Mat3, Vec3};

/// Offset of the two decision seeds along the null motion (rad of joint-space distance).
pub const SEED_OFFSET: f64 = 0.2;
/// Joint-space distance (rad) below which the two candidate branches count as equally far.
pub const SYMMETRY_MARGIN: f64 = 0.05;
/// Inverse-kinematics steps of the decision, per seed.
const DECISION_STEPS: usize = 30;

/// The committed branch target `q*` (none while no type II singularity takes part).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct BranchTracker {
    target: Option<JVec>,
}

impl BranchTracker {
    /// Forgets the branch (no type II singularity takes part).
    pub(crate) fn reset(&mut self) {
        self.target = None;
    }

    /// The branch target for the pose ahead `(position, rotation)`: decided now if none is
    /// committed (`null_dir`: the null motion of a positive push on the associated joint),
    /// else the committed target moved one step toward the pose.
    pub(crate) fn target(&mut self, model: &Model, q: &JVec, position: &Vec3, rotation: &Mat3, null_dir: &JVec) -> Option<JVec> {
        let opts = IkOptions::default();
        let next = match self.target {
            Some(t) => inverse_kinematics_step(model, &t, position, rotation, &opts).0,
            None => decide(model, q, position, rotation, null_dir, &opts)?,
        };
        if !next.iter().all(|x| x.is_finite()) {
            self.target = None;
            return None;
        }
        self.target = Some(next);
        self.target
    }
}

/// The decision of the module docs; `None` if the null motion is degenerate.
fn decide(model: &Model, q: &JVec, position: &Vec3, rotation: &Mat3, null_dir: &JVec, opts: &IkOptions) -> Option<JVec> {
    let norm = null_dir.norm();
    if !(norm > 1e-12) {
        return None;
    }
    let n = null_dir / norm;
    let plus = inverse_kinematics(model, &(q + n * SEED_OFFSET), position, rotation, DECISION_STEPS, opts);
    let minus = inverse_kinematics(model, &(q - n * SEED_OFFSET), position, rotation, DECISION_STEPS, opts);
    let (dp, dm) = ((plus.q - q).norm(), (minus.q - q).norm());
    let chosen = if dm + SYMMETRY_MARGIN < dp { minus.q } else { plus.q };
    Some(chosen)
}

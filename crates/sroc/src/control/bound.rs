//! The command bound every controller applies last: the command never exceeds the model's
//! limits (torques for torque controllers, joint velocities for velocity controllers).
//!
//! With `c₀` the part of the command that is not scaled (`b + g` for a torque controller,
//! nothing for a velocity controller), `c_T` the task part and `c_N` the null-space part, the
//! command is
//!
//! `c = c₀ + α c_T + β c_N`,
//!
//! `α ∈ [0, 1]` the largest scale with `|c₀ + α c_T| ≤ c_max` on every joint (the task
//! acceleration scaled down along its own direction, so that the task moves as close to the
//! reference as the limits allow), then `β ∈ [0, 1]` the largest with
//! `|c₀ + α c_T + β c_N| ≤ h c_max` (`h` the headroom fraction the null motion may fill). Where
//! `c₀` alone exceeds a limit (gravity beyond a joint's torque), that joint is clamped and the
//! tick reported. Both scales are reported in [`super::Diagnostics`].

use crate::model::Model;
use crate::spatial::JVec;

/// The bounded command and its scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounded {
    pub(crate) command: JVec,
    /// `α`.
    pub(crate) task_scale: f64,
    /// `β`.
    pub(crate) null_scale: f64,
    /// `c₀` alone exceeded a limit: those joints were clamped.
    pub(crate) clamped: bool,
}

/// The largest `α ∈ [0, 1]` with `|base_i + α add_i| ≤ limit_i` on the first `n` joints (0
/// where `base` alone violates a limit that `add` would widen).
pub(crate) fn fit_scale(base: &JVec, add: &JVec, limit: &JVec, n: usize) -> f64 {
    let mut alpha = 1.0f64;
    for i in 0..n {
        let (b, a, l) = (base[i], add[i], limit[i]);
        let room = if a > 0.0 {
            (l - b) / a
        } else if a < 0.0 {
            (l + b) / -a
        } else {
            continue;
        };
        alpha = alpha.min(room.max(0.0));
    }
    alpha
}

/// Which limit of the model bounds a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Limit {
    /// Joint torques (N·m).
    Torque,
    /// Joint velocities (rad/s).
    Velocity,
}

/// The model's limits of that kind (`∞` past `n` and for unlimited joints).
pub(crate) fn limits(model: &Model, kind: Limit) -> JVec {
    let mut l = JVec::repeat(f64::INFINITY);
    for (i, j) in model.joints().iter().enumerate() {
        l[i] = match kind {
            Limit::Torque => j.limits.torque,
            Limit::Velocity => j.limits.velocity,
        };
    }
    l
}

/// `c₀ + α c_T + β c_N` within the limits (see the module docs).
pub(crate) fn bound(model: &Model, kind: Limit, base: &JVec, task: &JVec, null: &JVec, headroom: f64) -> Bounded {
    let n = model.dof();
    let lim = limits(model, kind);
    let task_scale = fit_scale(base, task, &lim, n);
    let with_task = base + task * task_scale;
    // No null-space part (every joint 0): nothing to fit, `fit_scale` would give 1.
    let null_scale = if null.iter().all(|x| *x == 0.0) { 1.0 } else { fit_scale(&with_task, null, &(lim * headroom), n) };
    let mut command = with_task + null * null_scale;
    let mut clamped = false;
    for i in 0..n {
        let c = command[i].clamp(-lim[i], lim[i]);
        clamped |= c != command[i];
        command[i] = c;
    }
    Bounded { command, task_scale, null_scale, clamped }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_keep_direction_and_limits() {
        let m = crate::model::robots::puma560();
        let base = JVec::zeros();
        let mut task = JVec::zeros();
        task[1] = 400.0; // twice the shoulder limit of 186.4 N·m
        task[2] = 10.0;
        let b = bound(&m, Limit::Torque, &base, &task, &JVec::zeros(), 0.9);
        assert!((b.task_scale - 186.4 / 400.0).abs() < 1e-12);
        assert!((b.command[2] / b.command[1] - 10.0 / 400.0).abs() < 1e-15); // direction kept
        assert!(!b.clamped);
        let mut null = JVec::zeros();
        null[3] = 100.0;
        let b = bound(&m, Limit::Torque, &base, &JVec::zeros(), &null, 0.5);
        assert!((b.command[3] - 0.5 * m.joints()[3].limits.torque).abs() < 1e-12);
        let mut g = JVec::zeros();
        g[1] = 1000.0; // gravity beyond the limit: clamped
        let b = bound(&m, Limit::Torque, &g, &task, &null, 0.9);
        assert!(b.clamped && b.command[1] <= 186.4 && b.task_scale == 0.0);
    }
}

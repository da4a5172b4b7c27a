//! Properties of an identified singularity: threshold, type, associated joint, boundary.

use super::locus::{LocusPoint, SampleBox, SplitMix64};
use crate::inverse_kinematics::{inverse_kinematics, IkOptions};
use crate::kinematics::{forward_kinematics, Point};
use crate::model::{Model, SingularityDecl, SingularityType};
use crate::singularity::{classify, direction_base};
use crate::spatial::{JVec, Mat3, Vec3, Vec6};

/// The median of `v` (NaN if empty).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

/// The numerical type test ([`classify`]) at each point: `(votes for I, votes for II, escape
/// rates, turn rates)`.
pub(crate) fn types(model: &Model, d: &SingularityDecl, pts: &[LocusPoint]) -> (usize, usize, Vec<f64>, Vec<f64>) {
    let (mut i, mut ii, mut esc, mut turn) = (0, 0, Vec::new(), Vec::new());
    for p in pts {
        let c = classify(model, &p.q, d, 1e-6);
        match c.kind {
            SingularityType::I => i += 1,
            SingularityType::II => ii += 1,
        }
        esc.push(c.escape_rate);
        turn.push(c.turn_rate);
    }
    (i, ii, esc, turn)
}

/// How fast the declared lost direction turns under a unit motion of joint `j` at `q` (central
/// difference, sign-aligned).
pub(crate) fn turn_rate(model: &Model, d: &SingularityDecl, q: &JVec, j: usize) -> f64 {
    let h = 1e-6;
    let (mut qp, mut qm) = (*q, *q);
    qp[j] += h;
    qm[j] -= h;
    let a = direction_base(model, &forward_kinematics(model, &qp), d);
    let mut b = direction_base(model, &forward_kinematics(model, &qm), d);
    if a.dot(&b) < 0.0 {
        b = -b;
    }
    (a - b).norm() / (2.0 * h)
}

/// The associated joint and the evidence: per joint the mean null-motion weight `‖P_N e_j‖`
/// and mean turn rate of the lost direction. The joints that *act on* the singularity are those
/// whose motion changes `s` (the locus depends on them) or turns the lost direction (rate >
/// 1e-3); the others only compensate in the null motion. Type II: among the acting joints the
/// factor does not depend on (the null motion keeps `s = 0` and turns the direction), the one
/// taking the largest part in the null motion; type I: among all acting joints, the one taking
/// the largest part in the null motion; if none qualifies, the joint taking the largest part.
/// Ties within 1e-6 relative go to the lower joint.
pub(crate) fn associated_joint(
    model: &Model,
    d: &SingularityDecl,
    pts: &[LocusPoint],
    kind: SingularityType,
    support: u32,
) -> (usize, Vec<f64>, Vec<f64>) {
    let n = model.dof();
    let c = pts.len().max(1) as f64;
    let weight: Vec<f64> = (0..n).map(|j| pts.iter().map(|p| p.null_weight(j)).sum::<f64>() / c).collect();
    let turn: Vec<f64> = (0..n).map(|j| pts.iter().map(|p| turn_rate(model, d, &p.q, j)).sum::<f64>() / c).collect();
    let pick = |allowed: &dyn Fn(usize) -> bool| -> Option<usize> {
        let best = (0..n).filter(|j| allowed(*j)).map(|j| weight[j]).fold(f64::NEG_INFINITY, f64::max);
        if !(best > 1e-9) {
            return None;
        }
        (0..n).find(|j| allowed(*j) && weight[*j] >= best * (1.0 - 1e-6))
    };
    let on_s = |j: usize| support & (1 << j) != 0;
    let joint = match kind {
        SingularityType::II => pick(&|j| !on_s(j) && turn[j] > 1e-3),
        SingularityType::I => pick(&|j| on_s(j) || turn[j] > 1e-3),
    }
    .or_else(|| pick(&|_| true))
    .unwrap_or(0);
    (joint, weight, turn)
}

/// Reachability of the two senses along the lost direction at one locus point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reach {
    /// The pose displaced by `+ε u` was reached within the branch (a solution within 0.5 rad
    /// of the point).
    pub plus: bool,
    /// The pose displaced by `−ε u` was reached within the branch.
    pub minus: bool,
    /// `+ε u` was reached by any configuration.
    pub global_plus: bool,
    /// `−ε u` was reached by any configuration.
    pub global_minus: bool,
}

/// The rotation `exp([ω]×)` (Rodrigues).
fn exp_rot(w: &Vec3) -> Mat3 {
    if w.norm() < 1e-15 {
        return Mat3::identity();
    }
    nalgebra::Rotation3::from_scaled_axis(*w).into_inner()
}

/// Whether the poses `x* ± ε u` (position `p* ± ε u_v`, rotation `exp(±ε [u_ω]×) R*`,
/// `ε = 0.01`) next to the locus point are reachable by damped least-squares IK
/// ([`inverse_kinematics`], 400 steps of at most 0.05 rad, error < 1e-9): within the branch
/// from the point and 8 seeds within 0.05 rad of it, accepting solutions whose joints the locus
/// depends on are within 0.5 rad of the point's (the self-motion along the locus is free); globally, also from 16 random seeds of the box (`seed` fixes the seeds).
pub(crate) fn reach(model: &Model, bx: &SampleBox, p: &LocusPoint, seed: u64) -> Reach {
    let kin = forward_kinematics(model, &p.q);
    let (r0, p0) = kin.point_frame(model, &Point::control_point(model));
    let eps = 0.01;
    let u: Vec6 = p.lost;
    let mut rng = SplitMix64::new(seed);
    let mut near = vec![p.q];
    for _ in 0..8 {
        let mut s = p.q;
        for j in 0..model.dof() {
            s[j] += 0.1 * (rng.uniform() - 0.5);
        }
        near.push(s);
    }
    let far: Vec<JVec> = (0..16).map(|_| bx.sample(&mut rng)).collect();
    let opts = IkOptions { damping: 1e-3, max_step: 0.05, tolerance: 1e-10 };
    let solve = |sense: f64, s: &JVec| {
        let target_p = p0 + Vec3::new(u[0], u[1], u[2]) * (sense * eps);
        let target_r = exp_rot(&(Vec3::new(u[3], u[4], u[5]) * (sense * eps))) * r0;
        let sol = inverse_kinematics(model, s, &target_p, &target_r, 400, &opts);
        (sol.error < 1e-9).then_some(sol.q)
    };
    // Within the branch: the joints the locus depends on stay within 0.5 rad (the self-motion
    // along the locus, e.g. a wrist turning round at wrist lock, is free).
    let local = |sense: f64| {
        near.iter()
            .any(|s| solve(sense, s).is_some_and(|q| (0..model.dof()).all(|j| p.support & (1 << j) == 0 || (q[j] - p.q[j]).abs() <= 0.5)))
    };
    let (plus, minus) = (local(1.0), local(-1.0));
    let global = |sense: f64, here: bool| here || near.iter().chain(&far).any(|s| solve(sense, s).is_some());
    Reach { plus, minus, global_plus: global(1.0, plus), global_minus: global(-1.0, minus) }
}

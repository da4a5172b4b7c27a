//! The lost direction of a locus as a catalog [`LostDirection`]: a vector fixed in a frame, the
//! least-reachable translation of a sub-chain, the radial direction toward the control point,
//! or the SVD's.

use super::factor::{frames, probe};
use super::locus::LocusPoint;
use crate::kinematics::{forward_kinematics, Point};
use crate::model::{FrameId, LostDirection, Measure, Model, SingularityDecl};
use crate::singularity::direction_base;
use crate::spatial::{twist_rotation, Mat6, Vec3, Vec6};

/// `min |dᵀ u|` (or the constancy in a frame) at or above this is exact.
pub(crate) const EXACT: f64 = 1.0 - 1e-9;

/// Which part of the lost direction a "fixed in a frame" candidate describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The whole left singular vector `u = [u_v; u_ω]`.
    Whole,
    /// `[0; u_ω/|u_ω|]`: the rotation that cannot be made while the control point is held
    /// still (the paper's wrist lock: rotation about `x4`).
    Rotation,
    /// `[u_v/|u_v|; 0]`: the translation that cannot be made while the orientation is held.
    Translation,
}

/// One candidate direction and how well it matches the lost direction `u` on the locus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionCandidate {
    /// The direction.
    pub direction: LostDirection,
    /// Its frame (for [`LostDirection::InFrame`], the frame it is fixed in).
    pub frame: FrameId,
    /// For a vector fixed in a frame, the part of `u` it stands for.
    pub part: Part,
    /// For a vector fixed in a frame: `min_i |dᵀ wᵢ|`, how constant that part of `u` is in the
    /// frame (1: exactly constant); 1 for the other kinds.
    pub fixed: f64,
    /// `min_i |dᵢᵀ uᵢ|` over the locus points (1: `d` is the SVD's lost direction; 0: `d` lies in
    /// the range of `J` somewhere, so removing it would not remove the loss).
    pub min_cos: f64,
    /// The mean of `|dᵢᵀ uᵢ|`.
    pub mean_cos: f64,
}

impl DirectionCandidate {
    /// Whether it is an exact description of the lost direction: the whole of `u` exactly
    /// constant in its frame, or a part of it (then `d` is outside the range of `J`, and
    /// removing it removes the loss, as long as `|dᵀu|` stays away from 0: at least 0.1 over the
    /// points scored), or a computed kind equal to `u` on the locus.
    pub fn is_exact(&self) -> bool {
        match self.direction {
            LostDirection::InFrame(_) | LostDirection::ScrewInFrame(_) => self.fixed >= EXACT && self.min_cos > 1e-6,
            LostDirection::Svd => false,
            _ => self.min_cos >= EXACT,
        }
    }
}

/// The vector fixed in frame `f` that best matches a part of the lost directions `uᵢ`: with
/// `wᵢ = diag(ᶠRᵢᵀ, ᶠRᵢᵀ) pᵢ` (`pᵢ` the part of `uᵢ`, unit, in frame `f`), the principal
/// eigenvector `d` of `Σ wᵢ wᵢᵀ` (sign-free), entries below `1e-9` set to zero, renormalised,
/// largest entry positive. `None` if the part vanishes somewhere.
///
/// `at_origin`: the parts of `u` referred to the frame's origin `o` instead of the control
/// point `p`, as a screw: `u` pairs with a twist `[v_p; ω]` as `u_v·v_p + u_ω·ω`, and with
/// `v_p = v_o + ω × (p − o)` that is `u_v·v_o + m_o·ω`, `m_o = u_ω + (p − o) × u_v`; the
/// candidate is then a [`LostDirection::ScrewInFrame`] with parts `[u_v; m_o]` or `[0; m_o]`
/// (the rotation about `o` that cannot be made).
fn in_frame(model: &Model, pts: &[LocusPoint], f: FrameId, part: Part, at_origin: bool) -> Option<DirectionCandidate> {
    let mut s = Mat6::zeros();
    let mut ws = Vec::with_capacity(pts.len());
    let cp = Point::control_point(model);
    for p in pts {
        let kin = forward_kinematics(model, &p.q);
        let (r, o) = kin.frame(model, f);
        let pc = kin.point_frame(model, &cp).1;
        let u = p.lost;
        let (uv, mut uw) = (Vec3::new(u[0], u[1], u[2]), Vec3::new(u[3], u[4], u[5]));
        if at_origin {
            uw += (pc - o).cross(&uv);
        }
        let mut x = match part {
            Part::Whole => Vec6::new(uv.x, uv.y, uv.z, uw.x, uw.y, uw.z),
            Part::Rotation => Vec6::new(0.0, 0.0, 0.0, uw.x, uw.y, uw.z),
            Part::Translation => Vec6::new(uv.x, uv.y, uv.z, 0.0, 0.0, 0.0),
        };
        let nx = x.norm();
        if nx < 1e-6 {
            return None;
        }
        x /= nx;
        let w = twist_rotation(&r.transpose()) * x;
        s += w * w.transpose();
        ws.push((w, r, o, pc));
    }
    let e = s.symmetric_eigen();
    let k = e.eigenvalues.imax();
    let mut d: Vec6 = e.eigenvectors.column(k).into_owned();
    d.iter_mut().for_each(|x| {
        if x.abs() < 1e-9 {
            *x = 0.0
        }
    });
    d /= d.norm();
    if d[d.iamax()] < 0.0 {
        d = -d;
    }
    d.iter_mut().for_each(|x| *x += 0.0); // no negative zeros
    let (mut fixed, mut lo, mut sum) = (1.0f64, 1.0f64, 0.0);
    for ((w, r, o, pc), p) in ws.iter().zip(pts) {
        fixed = fixed.min(d.dot(w).abs());
        let mut t = twist_rotation(r) * d;
        if at_origin {
            let om = Vec3::new(t[3], t[4], t[5]);
            let vp = Vec3::new(t[0], t[1], t[2]) + om.cross(&(pc - o));
            t = Vec6::new(vp.x, vp.y, vp.z, om.x, om.y, om.z);
            t /= t.norm();
        }
        let c = t.dot(&p.lost).abs();
        lo = lo.min(c);
        sum += c;
    }
    Some(DirectionCandidate {
        direction: if at_origin { LostDirection::ScrewInFrame(d) } else { LostDirection::InFrame(d) },
        frame: f,
        part,
        fixed,
        min_cos: lo,
        mean_cos: sum / pts.len().max(1) as f64,
    })
}

/// The frame a factor is measured in: the parent link frame of a joint sine's joint (the base
/// for joint 1), a coordinate's frame; the base otherwise.
pub(crate) fn factor_frame(m: Option<&Measure>) -> FrameId {
    match m {
        Some(Measure::JointSine { joint: 0, .. }) | None => FrameId::Base,
        Some(Measure::JointSine { joint, .. }) => FrameId::Link(*joint),
        Some(Measure::PointCoordinate { frame, .. } | Measure::LinkPointCoordinate { frame, .. }) => *frame,
        Some(_) => FrameId::Base,
    }
}

/// Scores of every candidate direction on the locus points, and the one chosen: the first
/// exact one ([`DirectionCandidate::is_exact`]) in the order: the whole lost direction fixed
/// in a frame (base, link frames 1…n, flange); the least-reachable translation of the first
/// `k` joints (`k = 3 … min(n, 6)`); the radial direction toward the control point (from each
/// frame); the lost rotation with the position held, or the lost translation with the
/// orientation held, fixed in a frame (of the two, the one carrying more of `u`: the larger
/// mean `|dᵀu|`); for a joint-sine factor, the lost direction referred to the origin of a
/// frame on that joint's axis, as a screw fixed in the frame, whole, then its rotation part
/// (the rotation about a wrist centre that cannot be made when the control point is a tool
/// frame); otherwise [`LostDirection::Svd`]. A part must carry at least a tenth of `u` on
/// average (mean `|dᵀu| ≥ 0.1`). For a type II singularity (`type_ii`) the parts the null
/// motion turns come first: by definition its null motion only turns the lost direction, so a
/// description that the null motion leaves fixed cannot be steered by it. A direction fixed in
/// a frame keeps that frame; the others take the frame the factor is measured in
/// ([`factor_frame`]).
pub(crate) fn choose(
    model: &Model,
    pts: &[LocusPoint],
    factor: Option<&Measure>,
    type_ii: bool,
) -> (DirectionCandidate, Vec<DirectionCandidate>) {
    let n = model.dof();
    let ff = factor_frame(factor);
    let mut all = Vec::new();
    let score = |dir: LostDirection, frame: FrameId| -> DirectionCandidate {
        let decl = SingularityDecl { direction: dir, ..probe(Measure::SigmaMin) };
        let (mut lo, mut sum) = (1.0f64, 0.0);
        for p in pts {
            let c = direction_base(model, &forward_kinematics(model, &p.q), &decl).dot(&p.lost).abs();
            lo = lo.min(c);
            sum += c;
        }
        DirectionCandidate { direction: dir, frame, part: Part::Whole, fixed: 1.0, min_cos: lo, mean_cos: sum / pts.len().max(1) as f64 }
    };
    for part in [Part::Whole, Part::Rotation, Part::Translation] {
        for f in frames(model) {
            if let Some(c) = in_frame(model, pts, f, part, false) {
                all.push(c);
            }
        }
    }
    // Screws about the origins of frames on the axis of a joint sine's joint.
    if let Some(Measure::JointSine { joint, .. }) = factor {
        for f in frames(model) {
            let on_axis = pts.iter().all(|p| {
                let kin = forward_kinematics(model, &p.q);
                let (r, o) = kin.joint_frame(*joint);
                let z = r.column(2).into_owned();
                let x = kin.frame(model, f).1 - o;
                (x - z * z.dot(&x)).norm() < 1e-9
            });
            if !on_axis {
                continue;
            }
            for part in [Part::Whole, Part::Rotation] {
                if let Some(c) = in_frame(model, pts, f, part, true) {
                    all.push(c);
                }
            }
        }
    }
    if model.task_axes().0[..3].iter().all(|x| *x) {
        for k in 3..=n.min(6) {
            all.push(score(LostDirection::LinearBlock { joints: k }, ff));
        }
    }
    for f in frames(model) {
        all.push(score(LostDirection::TowardControlPoint { from: f }, ff));
    }
    let exact = |c: &&DirectionCandidate| c.is_exact() && (c.part == Part::Whole || c.mean_cos >= 0.1);
    let at_p = |c: &&DirectionCandidate| matches!(c.direction, LostDirection::InFrame(_));
    let screw = |c: &&DirectionCandidate| matches!(c.direction, LostDirection::ScrewInFrame(_));
    let whole = all.iter().filter(at_p).filter(|c| c.part == Part::Whole).find(exact);
    let block = all.iter().filter(|c| matches!(c.direction, LostDirection::LinearBlock { .. })).find(exact);
    let toward = all.iter().filter(|c| matches!(c.direction, LostDirection::TowardControlPoint { .. })).find(exact);
    let parts = |p: Part| all.iter().filter(at_p).filter(move |c| c.part == p).find(exact).copied();
    let decoupled = match (parts(Part::Rotation), parts(Part::Translation)) {
        (Some(r), Some(t)) => {
            let (tr, tt) = if type_ii { (null_turn(model, pts, &r) > 1e-3, null_turn(model, pts, &t) > 1e-3) } else { (true, true) };
            Some(match (tr, tt) {
                (true, false) => r,
                (false, true) => t,
                _ if t.mean_cos > r.mean_cos => t,
                _ => r,
            })
        }
        (r, t) => r.or(t),
    };
    let screw_whole = all.iter().filter(screw).filter(|c| c.part == Part::Whole).find(exact).copied();
    let screw_rot = all.iter().filter(screw).filter(|c| c.part == Part::Rotation).find(exact).copied();
    let chosen = whole.or(block).or(toward).copied().or(decoupled).or(screw_whole).or(screw_rot).unwrap_or(DirectionCandidate {
        direction: LostDirection::Svd,
        frame: ff,
        part: Part::Whole,
        fixed: 1.0,
        min_cos: 1.0,
        mean_cos: 1.0,
    });
    let chosen = match chosen.direction {
        LostDirection::InFrame(_) | LostDirection::ScrewInFrame(_) => chosen,
        _ => DirectionCandidate { frame: ff, ..chosen },
    };
    (chosen, all)
}

/// How fast the null motions turn a candidate direction: the mean over the points of the
/// largest `|d(q + h v) − d(q − h v)| / 2h` over the null motions `v`.
fn null_turn(model: &Model, pts: &[LocusPoint], c: &DirectionCandidate) -> f64 {
    let decl = SingularityDecl { direction: c.direction, frame: c.frame, ..probe(Measure::SigmaMin) };
    let h = 1e-6;
    let mut sum = 0.0;
    for p in pts {
        let mut best = 0.0f64;
        for v in &p.null[..p.null_count] {
            let a = direction_base(model, &forward_kinematics(model, &(p.q + v * h)), &decl);
            let mut b = direction_base(model, &forward_kinematics(model, &(p.q - v * h)), &decl);
            if a.dot(&b) < 0.0 {
                b = -b;
            }
            best = best.max((a - b).norm() / (2.0 * h));
        }
        sum += best;
    }
    sum / pts.len().max(1) as f64
}

/// Whether a chosen direction is a rotation: a rotation part, or a whole vector whose rotation
/// dominates at the control point; the computed translational kinds are not; for the SVD's, the
/// locus' lost directions on average.
pub(crate) fn is_rotational(c: &DirectionCandidate, pts: &[LocusPoint]) -> bool {
    match (c.direction, c.part) {
        (_, Part::Rotation) => true,
        (_, Part::Translation) => false,
        (LostDirection::InFrame(v), _) => v.fixed_rows::<3>(3).norm() > v.fixed_rows::<3>(0).norm(),
        (LostDirection::LinearBlock { .. } | LostDirection::TowardControlPoint { .. }, _) => false,
        _ => {
            pts.iter().map(|p| p.lost.fixed_rows::<3>(3).norm_squared()).sum::<f64>()
                > pts.iter().map(|p| p.lost.fixed_rows::<3>(0).norm_squared()).sum::<f64>()
        }
    }
}

/// The best vector fixed in a frame among `all` (largest constancy, then the lower frame).
pub(crate) fn best_in_frame(all: &[DirectionCandidate]) -> Option<DirectionCandidate> {
    all.iter().filter(|c| matches!(c.direction, LostDirection::InFrame(_) | LostDirection::ScrewInFrame(_))).fold(
        None,
        |b: Option<DirectionCandidate>, c| match b {
            Some(b) if !(c.fixed > b.fixed + 1e-9) => Some(b),
            _ => Some(*c),
        },
    )
}

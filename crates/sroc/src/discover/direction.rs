//! The lost direction of a locus as a catalog [`LostDirection`]: a vector fixed in a frame, the
//! least-reachable translation of a sub-chain, the radial direction toward the control point,
//! or the SVD's.

use super::factor::{frames, probe};
use super::locus::LocusPoint;
use crate::kinematics::forward_kinematics;
use crate::model::{FrameId, LostDirection, Model, SingularityDecl};
use crate::singularity::direction_base;
use crate::spatial::{twist_rotation, Mat6, Vec6};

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
    /// Whether it is an exact description of the lost direction: a part of `u` exactly constant
    /// in its frame (then `d` is outside the range of `J` wherever `u` has that part,
    /// `min |dᵀu| > 1e-6`, so removing `d` removes the loss), or a computed kind equal to `u` on
    /// the locus.
    pub fn is_exact(&self) -> bool {
        match self.direction {
            LostDirection::InFrame(_) => self.fixed >= EXACT && self.min_cos > 1e-6,
            LostDirection::Svd => false,
            _ => self.min_cos >= EXACT,
        }
    }
}

/// The vector fixed in frame `f` that best matches a part of the lost directions `uᵢ`: with
/// `wᵢ = diag(ᶠRᵢᵀ, ᶠRᵢᵀ) pᵢ` (`pᵢ` the part of `uᵢ`, unit, in frame `f`), the principal
/// eigenvector `d` of `Σ wᵢ wᵢᵀ` (sign-free), entries below `1e-9` set to zero, renormalised,
/// largest entry positive. `None` if the part vanishes somewhere.
fn in_frame(model: &Model, pts: &[LocusPoint], f: FrameId, part: Part) -> Option<DirectionCandidate> {
    let mut s = Mat6::zeros();
    let mut ws = Vec::with_capacity(pts.len());
    for p in pts {
        let u = p.lost;
        let mut x = match part {
            Part::Whole => u,
            Part::Rotation => Vec6::new(0.0, 0.0, 0.0, u[3], u[4], u[5]),
            Part::Translation => Vec6::new(u[0], u[1], u[2], 0.0, 0.0, 0.0),
        };
        let nx = x.norm();
        if nx < 1e-6 {
            return None;
        }
        x /= nx;
        let r = forward_kinematics(model, &p.q).frame(model, f).0;
        let w = twist_rotation(&r.transpose()) * x;
        s += w * w.transpose();
        ws.push((w, r));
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
    for ((w, r), p) in ws.iter().zip(pts) {
        fixed = fixed.min(d.dot(w).abs());
        let c = (twist_rotation(r) * d).dot(&p.lost).abs();
        lo = lo.min(c);
        sum += c;
    }
    Some(DirectionCandidate {
        direction: LostDirection::InFrame(d),
        frame: f,
        part,
        fixed,
        min_cos: lo,
        mean_cos: sum / pts.len().max(1) as f64,
    })
}

/// Scores of every candidate direction on the locus points, and the one chosen: the first
/// exact one ([`DirectionCandidate::is_exact`]) in the order: the whole lost direction fixed
/// in a frame (base, link frames 1…n, flange); the least-reachable translation of the first
/// `k` joints (`k = 3 … min(n, 6)`); the radial direction toward the control point (from each
/// frame); the lost rotation with the position held, or the lost translation with the
/// orientation held, fixed in a frame (the one less orthogonal to `u` first); otherwise
/// [`LostDirection::Svd`]. A direction fixed in a frame keeps that frame; the others take
/// `factor_frame`, the frame the factor is measured in.
pub(crate) fn choose(model: &Model, pts: &[LocusPoint], factor_frame: FrameId) -> (DirectionCandidate, Vec<DirectionCandidate>) {
    let n = model.dof();
    let mut all = Vec::new();
    let score = |dir: LostDirection, frame: FrameId| -> DirectionCandidate {
        let decl = SingularityDecl { direction: dir, ..probe(crate::model::Measure::SigmaMin) };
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
            if let Some(c) = in_frame(model, pts, f, part) {
                all.push(c);
            }
        }
    }
    if model.task_axes().0[..3].iter().all(|x| *x) {
        for k in 3..=n.min(6) {
            all.push(score(LostDirection::LinearBlock { joints: k }, factor_frame));
        }
    }
    for f in frames(model) {
        all.push(score(LostDirection::TowardControlPoint { from: f }, factor_frame));
    }
    let exact = |c: &&DirectionCandidate| c.is_exact();
    let whole = all.iter().filter(|c| c.part == Part::Whole && matches!(c.direction, LostDirection::InFrame(_))).find(exact);
    let block = all.iter().filter(|c| matches!(c.direction, LostDirection::LinearBlock { .. })).find(exact);
    let toward = all.iter().filter(|c| matches!(c.direction, LostDirection::TowardControlPoint { .. })).find(exact);
    let parts = |p: Part| all.iter().filter(move |c| c.part == p).find(exact).copied();
    let decoupled = match (parts(Part::Rotation), parts(Part::Translation)) {
        (Some(r), Some(t)) => Some(if t.min_cos > r.min_cos { t } else { r }),
        (r, t) => r.or(t),
    };
    let chosen = whole.or(block).or(toward).copied().or(decoupled).unwrap_or(DirectionCandidate {
        direction: LostDirection::Svd,
        frame: factor_frame,
        part: Part::Whole,
        fixed: 1.0,
        min_cos: 1.0,
        mean_cos: 1.0,
    });
    let chosen = match chosen.direction {
        LostDirection::InFrame(_) => chosen,
        _ => DirectionCandidate { frame: factor_frame, ..chosen },
    };
    (chosen, all)
}

/// The best vector fixed in a frame among `all` (largest constancy, then the lower frame).
pub(crate) fn best_in_frame(all: &[DirectionCandidate]) -> Option<DirectionCandidate> {
    all.iter().filter(|c| matches!(c.direction, LostDirection::InFrame(_))).fold(None, |b: Option<DirectionCandidate>, c| match b {
        Some(b) if !(c.fixed > b.fixed + 1e-9) => Some(b),
        _ => Some(*c),
    })
}

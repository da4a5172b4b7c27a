//! Fitting a closed-form factor `s(q)` of one of the catalog's measure kinds to the points of a
//! locus.

use super::locus::LocusPoint;
use crate::kinematics::{forward_kinematics, Kinematics, Point};
use crate::model::{FrameId, LostDirection, Measure, Model, SingularityDecl, SingularityType};
use crate::singularity::{measure_gradient, measure_value};
use crate::spatial::{JVec, Vec3};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::{FRAC_PI_2, PI};

/// Largest joint-space distance `|s|/|∇s|` (rad) of a locus point from the fitted zero set for
/// the fit to count as exact.
pub(crate) const FIT_TOL: f64 = 1e-8;
/// Smallest `|cos|` between `∇s` and the locus' normal space at every point.
pub(crate) const ALIGN_TOL: f64 = 1e-6;

/// A candidate factor that vanishes on every point of a locus.
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub(crate) measure: Measure,
    /// Preference rank (lower first): joint sine, control-point coordinate, link-origin
    /// coordinate, with offset, fitted point, fitted point with offset.
    pub(crate) rank: u32,
    /// How the scale was chosen.
    pub(crate) scale_rule: String,
}

/// A declaration carrying `measure` (the other fields are placeholders), to evaluate it.
pub(crate) fn probe(measure: Measure) -> SingularityDecl {
    SingularityDecl {
        name: "probe".into(),
        measure,
        threshold: 1.0,
        frame: FrameId::Base,
        direction: LostDirection::Svd,
        associated_joint: 0,
        kind: SingularityType::I,
        boundary: false,
    }
}

/// The frames searched, in preference order: the base, link frames 1…n, the flange.
pub(crate) fn frames(model: &Model) -> Vec<FrameId> {
    let mut f = vec![FrameId::Base];
    f.extend((1..=model.dof()).map(FrameId::Link));
    f.push(FrameId::Flange);
    f
}

/// `(max |s|/|∇s|, min alignment, min |∇s|)` of a measure over the points.
pub(crate) fn evaluate(model: &Model, pts: &[LocusPoint], kins: &[Kinematics], measure: Measure) -> (f64, f64, f64) {
    let d = probe(measure);
    let (mut res, mut align, mut gmin) = (0.0f64, 1.0f64, f64::INFINITY);
    for (p, kin) in pts.iter().zip(kins) {
        let s = measure_value(model, kin, &d);
        let g = measure_gradient(model, kin, &d);
        let gn = g.norm();
        gmin = gmin.min(gn);
        if !(gn > 0.0) {
            return (f64::INFINITY, 0.0, 0.0);
        }
        res = res.max(s.abs() / gn);
        let stored = p.codim.min(2);
        let proj: f64 = (0..stored).map(|r| p.normal[r].dot(&g).powi(2)).sum::<f64>().sqrt();
        align = align.min(proj / gn);
    }
    (res, align, gmin)
}

/// `θ` wrapped into `(−π/2, π/2]`.
fn half_turn(theta: f64) -> f64 {
    let mut t = theta.rem_euclid(PI);
    if t > FRAC_PI_2 {
        t -= PI;
    }
    t
}

/// Every factor of the kinds below that vanishes on all `pts`, most preferred first.
///
/// * **Joint sine** `s = L sin(q_j + φ)` where the locus depends on joint `j` alone and `q_j`
///   is constant modulo π on it: `φ = −θ̄` with `θ̄` the circular mean of `2 q_j` halved,
///   wrapped into `(−π/2, π/2]`. The scale `L` makes `s` an angle (`L = 1`) when the lost
///   direction is a rotation, else a length: the distance from axis `j` to the first point,
///   among the control point and the origins of link frames `j … n` and the flange, whose
///   distance from the axis is constant over the locus (the lever arm that the joint swings
///   into line).
/// * **Coordinates** of a point `p` in a frame `f` along one of its axes:
///   `e_aᵀ ᶠRᵀ (p − o_f) [− c]`, with `p` the control point, the origin of a link frame, or a
///   point fixed in link frame `l` found by least squares: the rows
///   `[e_aᵀ ᶠRᵀ ˡR, −1] · [r; c] = −e_aᵀ ᶠRᵀ (o_l − o_f)` over the locus points, minimum-norm
///   solution (first with `c = 0`). Scale 1: `s` is a length in metres.
///
/// A candidate counts when `|s|/|∇s| < 1e-8` rad at every point, `∇s` is non-zero and lies in
/// the locus' normal space (`‖P_N ∇s‖ ≥ (1 − 1e-6) ‖∇s‖`).
pub(crate) fn fit(model: &Model, pts: &[LocusPoint]) -> Vec<Fitted> {
    let n = model.dof();
    let kins: Vec<Kinematics> = pts.iter().map(|p| forward_kinematics(model, &p.q)).collect();
    let mut out = Vec::new();
    let accept = |measure: Measure, rank: u32, scale_rule: String, out: &mut Vec<Fitted>| {
        let (residual, alignment, gmin) = evaluate(model, pts, &kins, measure);
        if residual < FIT_TOL && alignment > 1.0 - ALIGN_TOL && gmin > 1e-6 {
            out.push(Fitted { measure, rank, scale_rule });
        }
    };
    // Joint sines: every joint on which the locus depends whose value is constant modulo π.
    let support = pts.iter().fold(0u32, |a, p| a | p.support);
    for j in 0..n {
        if support & (1 << j) == 0 || (pts[0].codim == 1 && support != 1 << j) {
            continue;
        }
        let (mut a, mut b) = (0.0, 0.0);
        for p in pts {
            a += (2.0 * p.q[j]).cos();
            b += (2.0 * p.q[j]).sin();
        }
        let theta = 0.5 * b.atan2(a);
        let mut offset = half_turn(-theta);
        // A multiple of π/2 to within 1e-10 rad is that multiple (rounding noise of the locus).
        let quarter = (offset / FRAC_PI_2).round() * FRAC_PI_2;
        if (offset - quarter).abs() < 1e-10 {
            offset = quarter + 0.0;
        }
        // The scale is set with the lost direction ([`joint_sine_scale`]); the fit does not
        // depend on it.
        accept(Measure::JointSine { joint: j, offset, scale: 1.0 }, 0, String::new(), &mut out);
    }
    let frames = frames(model);
    let length = "1: s is a length (m)".to_string();
    // Coordinates of the control point.
    for &f in &frames {
        for axis in 0..3 {
            let c = coordinate_values(model, &kins, None, f, axis);
            if c.iter().all(|x| x.abs() < FIT_TOL) {
                accept(Measure::PointCoordinate { frame: f, axis, scale: 1.0 }, 1, length.clone(), &mut out);
            }
        }
    }
    // Coordinates of link-frame origins (without, then with a constant offset).
    for with_offset in [false, true] {
        for &f in &frames {
            for &l in &frames[1..] {
                if l == f {
                    continue;
                }
                for axis in 0..3 {
                    let c = coordinate_values(model, &kins, Some(l), f, axis);
                    let mean = c.iter().sum::<f64>() / c.len() as f64;
                    let offset = if with_offset { mean } else { 0.0 };
                    if with_offset && mean.abs() < FIT_TOL {
                        continue;
                    }
                    if c.iter().all(|x| (x - offset).abs() < FIT_TOL) {
                        let m = Measure::LinkPointCoordinate { link: l, point: Vec3::zeros(), frame: f, axis, offset, scale: 1.0 };
                        accept(m, 2 + with_offset as u32, length.clone(), &mut out);
                    }
                }
            }
        }
    }
    // Points fixed in a link, found by least squares.
    for with_offset in [false, true] {
        for (li, &l) in frames.iter().enumerate().skip(1) {
            for &f in &frames[..li] {
                for axis in 0..3 {
                    if let Some((point, offset)) = fit_point(model, &kins, l, f, axis, with_offset) {
                        let m = Measure::LinkPointCoordinate { link: l, point, frame: f, axis, offset, scale: 1.0 };
                        accept(m, 4 + with_offset as u32, length.clone(), &mut out);
                    }
                }
            }
        }
    }
    out.sort_by_key(|f| f.rank);
    out
}

/// Of the conditions `fits` (each vanishing on a codimension-2 locus), a most-preferred pair
/// whose gradients span the locus' normal space (the mean `|sin|` of the angle between their
/// gradients projected onto it at least 0.1 over the points); a single condition if no other
/// is independent of it.
pub(crate) fn independent(model: &Model, pts: &[LocusPoint], fits: &[Fitted]) -> Vec<Fitted> {
    let kins: Vec<Kinematics> = pts.iter().map(|p| forward_kinematics(model, &p.q)).collect();
    let planar = |m: Measure| -> Vec<[f64; 2]> {
        let d = probe(m);
        pts.iter()
            .zip(&kins)
            .map(|(p, kin)| {
                let g = measure_gradient(model, kin, &d);
                let a = [p.normal[0].dot(&g), p.normal[1].dot(&g)];
                let n = (a[0] * a[0] + a[1] * a[1]).sqrt().max(f64::MIN_POSITIVE);
                [a[0] / n, a[1] / n]
            })
            .collect()
    };
    let Some(first) = fits.first() else { return Vec::new() };
    let a = planar(first.measure);
    for f in &fits[1..] {
        let b = planar(f.measure);
        let sin = a.iter().zip(&b).map(|(x, y)| (x[0] * y[1] - x[1] * y[0]).abs()).sum::<f64>() / a.len().max(1) as f64;
        if sin >= 0.1 {
            return vec![first.clone(), f.clone()];
        }
    }
    vec![first.clone()]
}

/// Coordinates `e_aᵀ ᶠRᵀ (p − o_f)` at each point, `p` the control point (`None`) or the origin
/// of frame `l`.
fn coordinate_values(model: &Model, kins: &[Kinematics], l: Option<FrameId>, f: FrameId, axis: usize) -> Vec<f64> {
    kins.iter()
        .map(|kin| {
            let (rf, of) = kin.frame(model, f);
            let p = match l {
                None => kin.point_frame(model, &Point::control_point(model)).1,
                Some(l) => kin.frame(model, l).1,
            };
            (rf.transpose() * (p - of))[axis]
        })
        .collect()
}

/// The point `r` of link frame `l` (and constant `c`) whose coordinate along `axis` of frame
/// `f` equals `c` at every point, by minimum-norm least squares; `None` if the residual exceeds
/// the fit tolerance, the system is empty, or the point is more than 10 m away.
fn fit_point(model: &Model, kins: &[Kinematics], l: FrameId, f: FrameId, axis: usize, with_offset: bool) -> Option<(Vec3, f64)> {
    let cols = if with_offset { 4 } else { 3 };
    let mut a = DMatrix::<f64>::zeros(kins.len(), cols);
    let mut b = DVector::<f64>::zeros(kins.len());
    for (i, kin) in kins.iter().enumerate() {
        let (rf, of) = kin.frame(model, f);
        let (rl, ol) = kin.frame(model, l);
        let e = rf.column(axis).into_owned();
        let row = rl.transpose() * e;
        for c in 0..3 {
            a[(i, c)] = row[c];
        }
        if with_offset {
            a[(i, 3)] = -1.0;
        }
        b[i] = -e.dot(&(ol - of));
    }
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if !(smax > 1e-9) {
        return None;
    }
    let x = svd.solve(&b, 1e-9 * smax).ok()?;
    let r = &a * &x - &b;
    if r.amax() > FIT_TOL {
        return None;
    }
    let point = Vec3::new(x[0], x[1], x[2]);
    let offset = if with_offset { x[3] } else { 0.0 };
    if point.norm() > 10.0 || (with_offset && offset.abs() < FIT_TOL) {
        return None;
    }
    // Clean rounding noise: components below 1e-9 m are zero.
    let clean = |v: f64| if v.abs() < 1e-9 { 0.0 } else { v };
    Some((point.map(clean), clean(offset)))
}

/// The joint sine's scale `L`: 1 if the lost direction is a rotation (`s` is the sine of the
/// angle from the locus), else the lever arm ([`lever_arm`]); with the rule as text.
pub(crate) fn joint_sine_scale(model: &Model, pts: &[LocusPoint], j: usize, rotational: bool) -> (f64, String) {
    if rotational {
        return (1.0, "1: the lost direction is a rotation, s is the sine of the angle from the locus".to_string());
    }
    let kins: Vec<Kinematics> = pts.iter().map(|p| forward_kinematics(model, &p.q)).collect();
    lever_arm(model, &kins, j)
}

/// The joint sine's length scale for a translational lost direction: the distance from axis
/// `j` to the first of the control point and the origins of link frames `j + 1 …` (1-based
/// `j + 1` is the joint's own link frame) and the flange whose distance is constant (spread
/// below `1e-9` relative) and non-zero over the points; 1 if none is.
fn lever_arm(model: &Model, kins: &[Kinematics], j: usize) -> (f64, String) {
    let n = model.dof();
    let cp = Point::control_point(model);
    // The candidate points: `None` the control point, `Some(f)` the origin of frame `f`.
    let mut pts: Vec<(String, Option<FrameId>)> = vec![("the control point".into(), None)];
    pts.extend((j + 1..=n).map(|k| (format!("the origin of link frame {k}"), Some(FrameId::Link(k)))));
    pts.push(("the flange".into(), Some(FrameId::Flange)));
    let at = |kin: &Kinematics, f: &Option<FrameId>| match f {
        None => kin.point_frame(model, &cp).1,
        Some(f) => kin.frame(model, *f).1,
    };
    for (what, f) in &pts {
        let d: Vec<f64> = kins
            .iter()
            .map(|kin| {
                let (r, o) = kin.joint_frame(j);
                let z = r.column(2).into_owned();
                let x = at(kin, f) - o;
                (x - z * z.dot(&x)).norm()
            })
            .collect();
        let (lo, hi) = d.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
        if lo > 1e-6 && hi - lo <= 1e-9 * hi {
            // The mean, to 12 significant digits (rounding noise removed).
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let mean = format!("{mean:.11e}").parse().unwrap_or(mean);
            return (mean, format!("the distance from axis {} to {what} (m): s is a length", j + 1));
        }
    }
    (1.0, format!("1: no point keeps a constant distance from axis {} on the locus", j + 1))
}

/// Projects `q0` onto the common zero set of the factors `ds` (one, or two for a
/// codimension-2 locus) by Gauss–Newton, `δq = −G⁺ s` with the rows `G_k = ∇s_k` (for one
/// factor `q ← q − s ∇s/|∇s|²`), at most 0.25 rad per joint per step, 40 steps; `None` if it
/// does not reach `max_k |s_k|/|∇s_k| < 1e-13`.
pub(crate) fn project(model: &Model, ds: &[SingularityDecl], q0: &JVec) -> Option<JVec> {
    let mut q = *q0;
    let k = ds.len().min(2);
    for _ in 0..40 {
        let kin = forward_kinematics(model, &q);
        let s: Vec<f64> = ds[..k].iter().map(|d| measure_value(model, &kin, d)).collect();
        let g: Vec<JVec> = ds[..k].iter().map(|d| measure_gradient(model, &kin, d)).collect();
        if g.iter().any(|g| !(g.norm_squared() > 1e-24)) {
            return None;
        }
        if s.iter().zip(&g).all(|(s, g)| s.abs() / g.norm() < 1e-13) {
            return Some(q);
        }
        // Minimum-norm solution of G δq = −s through the k × k Gram matrix.
        let mut step = if k == 1 {
            g[0] * (-s[0] / g[0].norm_squared())
        } else {
            let (a, b, c) = (g[0].dot(&g[0]), g[0].dot(&g[1]), g[1].dot(&g[1]));
            let det = a * c - b * b;
            if !(det > 1e-12 * a * c) {
                return None;
            }
            let (l0, l1) = ((-s[0] * c + s[1] * b) / det, (-s[1] * a + s[0] * b) / det);
            g[0] * l0 + g[1] * l1
        };
        let big = step.amax();
        if big > 0.25 {
            step *= 0.25 / big;
        }
        q += step;
    }
    None
}

//! Region bookkeeping shared by every singularity-robust controller (`sr-osc`, `sr-osc-svd`,
//! `sr-rmrc`): the per-tick catalog evaluation, the lost directions with their blend weights, the
//! partition into always-removed and blending directions with the multilinear subset weights,
//! the software workspace limit, and the one piece of memory these controllers keep
//! ([`RegionTracker`]: the turning sense of each type II singularity and the side of each
//! boundary singularity the arm came from).
//!
//! # Blend weights
//!
//! `β_k = smoothstep((|s_k| − inner·s0_k) / ((1 − inner) s0_k))` (1 outside the region, 0 deep
//! inside; a step at `s0_k` for the hard switch). Directions with `β = 0` are always removed;
//! up to [`MAX_BLENDING`] directions with `0 < β < 1` blend: the command is
//! `Σ_R w_R · u(R removed)` over the subsets `R` of blending directions, with
//! `w_R = Π_{k∈R}(1−β_k) Π_{k∉R} β_k` (`Σ_R w_R = 1`). Further blending directions (a triple
//! blend) count as always removed.

use super::task::{Level, TickData};
use super::{Diagnostics, ErrorSplit, Gains, Transition, WorkspaceLimit, DEFAULT_SIGMA0, MAX_SINGULARITIES};
use crate::inverse_kinematics::{inverse_kinematics_step, IkOptions};
use crate::kinematics::{forward_kinematics, Kinematics};
use crate::linalg::{svd, SigmaMinTracker, SmallCholesky, SmallestSingular, Svd};
use crate::model::{Model, SingularityType};
use crate::singularity::{direction_base_with, measure_gradient, measure_value, singular_value_gradient};
use crate::spatial::{JVec, Jac, Vec6};

/// Largest number of directions blended at once (the others count as removed).
pub(crate) const MAX_BLENDING: usize = 2;

/// Largest slowing band of the SVD-based workspace limit, as a multiple of `σ0`: singular values
/// mix units and are small over much of the workspace, so the band is kept narrow.
const SVD_MARGIN: f64 = 1.0;

/// `3x² − 2x³` on `[0, 1]` (clamped): C¹, 0 at 0, 1 at 1.
/// How the software workspace limit scales the approach toward a boundary singularity over its
/// band, `γ(x)` with `x = (s − s0) / band ∈ [0, 1]` (`control::WorkspaceLimit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BandShape {
    /// `γ = x (2 − x)`: linear at the boundary, so the approach ends exponentially (the rest of
    /// the band is C¹ at `x = 1`). Used by `sr-osc`: with smoothstep's `γ ∝ x²` the distance to
    /// the boundary decays only as `1/t`, a creep a final hold measures (UR5 elbow reach past the
    /// boundary: 5.8e-4 rad of hold drift, 2.2e-7 with this shape).
    EaseOut,
    /// `γ = 3x² − 2x³` (smoothstep). Used by `sr-rmrc`, whose velocity command would reach the
    /// joint servos' limits sooner with the linear start (`wrist-unreachable`: 3× the saturated
    /// ticks, 0.016 → 0.49 mrad).
    Smoothstep,
}

impl BandShape {
    fn gamma(self, x: f64) -> f64 {
        match self {
            BandShape::EaseOut => {
                let x = x.clamp(0.0, 1.0);
                x * (2.0 - x)
            }
            BandShape::Smoothstep => smoothstep(x),
        }
    }
}

pub(crate) fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Per-tick evaluation of the declared catalog: every factor `s_k(q)` once, and a factor's lost
/// direction and gradient on first use, so the workspace limit, the region collapse and the null
/// potential never evaluate the same thing twice in a tick.
pub(crate) struct CatalogEval {
    pub(crate) values: [f64; MAX_SINGULARITIES],
    dirs: [Option<Vec6>; MAX_SINGULARITIES],
    grads: [Option<JVec>; MAX_SINGULARITIES],
    /// The slowing band of the workspace limit where it brakes an approach this tick (0 else):
    /// the lost direction is collapsed over it too, so that braking never asks the full task
    /// for the near-singular direction's huge `Λ`.
    pub(crate) braking: [f64; MAX_SINGULARITIES],
}

impl CatalogEval {
    pub(crate) fn new(model: &Model, kin: &Kinematics) -> Self {
        let mut values = [0.0; MAX_SINGULARITIES];
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            values[k] = measure_value(model, kin, decl);
        }
        CatalogEval { values, dirs: [None; MAX_SINGULARITIES], grads: [None; MAX_SINGULARITIES], braking: [0.0; MAX_SINGULARITIES] }
    }
    /// Lost direction of singularity `k`, base frame (`full`: the control point's base-frame
    /// Jacobian at `kin`, the tick's `task.full`).
    pub(crate) fn direction(&mut self, model: &Model, kin: &Kinematics, full: &Jac, k: usize) -> Vec6 {
        *self.dirs[k].get_or_insert_with(|| direction_base_with(model, kin, &model.singularities()[k], Some(full)))
    }
    /// `∇s_k`.
    pub(crate) fn gradient(&mut self, model: &Model, kin: &Kinematics, k: usize) -> JVec {
        *self.grads[k].get_or_insert_with(|| measure_gradient(model, kin, &model.singularities()[k]))
    }
}

/// One direction taking part in a tick: its direction (packed task coordinates) and weight.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lost {
    /// Packed task coordinates, unit.
    pub(crate) dir: Vec6,
    /// Base-frame `[v; ω]` direction (catalog entries).
    pub(crate) dir_base: Vec6,
    /// Weight of the fully controlled task (1 outside, 0 deep inside).
    pub(crate) beta: f64,
    /// The catalog entry, or `None` for an SVD direction.
    pub(crate) catalog: Option<usize>,
}

/// The lost directions of a tick (at most [`MAX_SINGULARITIES`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LostSet {
    items: [Lost; MAX_SINGULARITIES],
    len: usize,
}

impl LostSet {
    fn new() -> Self {
        let empty = Lost { dir: Vec6::zeros(), dir_base: Vec6::zeros(), beta: 1.0, catalog: None };
        LostSet { items: [empty; MAX_SINGULARITIES], len: 0 }
    }
    fn push(&mut self, l: Lost) {
        if self.len < MAX_SINGULARITIES {
            self.items[self.len] = l;
            self.len += 1;
        }
    }
    /// The directions, in catalog (or singular-value) order.
    pub(crate) fn as_slice(&self) -> &[Lost] {
        &self.items[..self.len]
    }
    /// Whether any direction is (partly) removed.
    pub(crate) fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Smallest `β` (1 when nothing is removed): [`Diagnostics::blend`].
    pub(crate) fn blend(&self) -> f64 {
        self.as_slice().iter().map(|l| l.beta).fold(1.0, f64::min)
    }
    /// The partition into always-removed and blending directions.
    #[inline]
    pub(crate) fn partition(&self) -> Partition {
        let mut p = Partition { always: [Vec6::zeros(); MAX_SINGULARITIES], na: 0, blending: [(Vec6::zeros(), 0.0); MAX_BLENDING], nb: 0 };
        for l in self.as_slice() {
            if l.beta <= 0.0 || p.nb == MAX_BLENDING {
                p.always[p.na] = l.dir;
                p.na += 1;
            } else {
                p.blending[p.nb] = (l.dir, l.beta);
                p.nb += 1;
            }
        }
        p
    }
}

/// Always-removed and blending directions of a tick, and the subsets of the multilinear blend
/// (see the module docs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Partition {
    always: [Vec6; MAX_SINGULARITIES],
    na: usize,
    blending: [(Vec6, f64); MAX_BLENDING],
    nb: usize,
}

/// The removed directions of one blend term, at most `MAX_SINGULARITIES + MAX_BLENDING`.
// The large variant is not boxed: no heap allocation in a tick.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Removed<'a> {
    /// No blending direction: the always-removed ones, borrowed from the partition.
    Always(&'a [Vec6]),
    /// The always-removed directions, then the term's blending ones.
    With {
        /// The directions (the first `len`).
        dirs: [Vec6; MAX_SINGULARITIES + MAX_BLENDING],
        /// Their number.
        len: usize,
    },
}

impl Removed<'_> {
    /// The directions.
    pub(crate) fn as_slice(&self) -> &[Vec6] {
        match self {
            Removed::Always(dirs) => dirs,
            Removed::With { dirs, len } => &dirs[..*len],
        }
    }
}

impl Partition {
    /// The mask of the subset removing every blending direction (the fully collapsed term, the
    /// space the null motion is designed in). Subsets are `0..=all_mask()`.
    pub(crate) fn all_mask(&self) -> usize {
        (1usize << self.nb) - 1
    }
    /// The removed directions of subset `mask` (always-removed ones, then the blending ones
    /// whose bit is set) and its weight `w_R`.
    #[inline]
    pub(crate) fn subset(&self, mask: usize) -> (Removed<'_>, f64) {
        let blending = &self.blending[..self.nb];
        let mut w = 1.0;
        for (b, (_, beta)) in blending.iter().enumerate() {
            if mask & (1 << b) != 0 {
                w *= 1.0 - beta;
            } else {
                w *= beta;
            }
        }
        if mask & self.all_mask() == 0 {
            return (Removed::Always(&self.always[..self.na]), w);
        }
        let mut dirs = [Vec6::zeros(); MAX_SINGULARITIES + MAX_BLENDING];
        dirs[..self.na].copy_from_slice(&self.always[..self.na]);
        let mut len = self.na;
        for (b, (dir, _)) in blending.iter().enumerate() {
            if mask & (1 << b) != 0 {
                dirs[len] = *dir;
                len += 1;
            }
        }
        (Removed::With { dirs, len }, w)
    }
}

/// Weight `β` of the fully controlled task at `|s|` for region threshold `s0` (1 outside, 0 deep
/// inside; see [`Transition`]).
pub(crate) fn region_weight(transition: Transition, abs_s: f64, s0: f64) -> f64 {
    match transition {
        Transition::Switch => {
            if abs_s <= s0 {
                0.0
            } else {
                1.0
            }
        }
        Transition::Blend { inner } => {
            let inner = inner.clamp(0.0, 0.999);
            smoothstep((abs_s - inner * s0) / ((1.0 - inner) * s0))
        }
    }
}

/// The SVD region threshold of a direction source (`σ0` of [`super::DirectionSource::Svd`],
/// else the default used when a robot declares no catalog).
pub(crate) fn svd_threshold(source: super::DirectionSource) -> f64 {
    match source {
        super::DirectionSource::Svd { sigma0 } => sigma0,
        super::DirectionSource::Catalog => DEFAULT_SIGMA0,
    }
}

/// Collects the lost directions and their weights `β`, from the catalog or (`sv` given) the SVD,
/// and marks the active catalog entries in `d`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn lost_directions<D: Level>(
    model: &Model,
    td: &TickData<D>,
    transition: Transition,
    split: ErrorSplit,
    sigma0: f64,
    cat: &mut CatalogEval,
    sv: Option<&Svd>,
    d: &mut Diagnostics,
) -> LostSet {
    let mut out = LostSet::new();
    let weight = |abs_s: f64, s0: f64| region_weight(transition, abs_s, s0);
    let Some(sv) = sv else {
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            let s = cat.values[k];
            d.active[k] = s.abs() <= decl.threshold;
            let beta = weight(s.abs(), decl.threshold + cat.braking[k]);
            if beta < 1.0 {
                let dir_base = cat.direction(model, &td.kin, &td.task.full, k);
                let dir = td.pack(&dir_base);
                if dir.norm() > 1e-9 {
                    out.push(Lost { dir: dir.normalize(), dir_base, beta, catalog: Some(k) });
                }
            }
        }
        if let ErrorSplit::Length { length } = split {
            split_error(model, td, length, &mut out);
        }
        return out;
    };
    d.sigma_min = sv.sigma_min();
    let column = |k: usize| {
        let mut u = Vec6::zeros();
        for t in 0..td.task.m {
            u[t] = sv.u[(t, k)];
        }
        u
    };
    for k in 0..td.task.m.min(model.dof()) {
        let beta = weight(sv.sigma[k], sigma0);
        if beta < 1.0 {
            let u = column(k);
            out.push(Lost { dir: u, dir_base: td.task.unpack(&u), beta, catalog: None });
        }
    }
    // More task rows than joints: never full rank; those directions are always lost.
    for k in model.dof()..td.task.m {
        let u = column(k);
        out.push(Lost { dir: u, dir_base: td.task.unpack(&u), beta: 0.0, catalog: None });
    }
    out
}

/// [`ErrorSplit::Length`]: each catalog direction's removed task direction becomes its projection
/// on `W⁻¹ N`, `N` the left singular vectors of the `k` smallest singular values of `J` (`k` the
/// number of directions lost), `W⁻¹ = diag(L² I₃, I₃)` on the task's linear and angular rows.
/// A direction whose projection is below a tenth of its length (the SVD's smallest pairs are not
/// yet the catalog's, far out in a wide region) keeps the catalog's direction, and so does a
/// boundary singularity's: the workspace limit clips the reference along its physical direction,
/// and the arm settles at the boundary (split there, the clipped error would go into
/// orientation: UR5 elbow reach 11.8 → 112 mrad with `L = 0.3 m`).
fn split_error<D: Level>(model: &Model, td: &TickData<D>, length: f64, out: &mut LostSet) {
    let (m, n, k) = (td.task.m, model.dof(), out.len);
    let boundary = |l: &Lost| l.catalog.is_some_and(|c| model.singularities()[c].boundary);
    // No SVD where every lost direction keeps its physical one.
    if k == 0 || k > m || out.items[..k].iter().all(boundary) {
        return;
    }
    split_onto(td, length, &svd(&td.task.j, m, n), out, boundary);
}

/// [`ErrorSplit::Length`] on the SVD source's directions (`sv` the task Jacobian's SVD): each
/// lost `u_k` becomes its projection on `W⁻¹ N`, i.e. for one lost direction
/// `W⁻¹ u_min / |W⁻¹ u_min|`. The controller applies it where the run-time type test finds the
/// smallest pair of type II (the wrist-like losses the split is for); a type I loss keeps
/// `u_min`, as a catalog's boundary singularity keeps its physical direction.
pub(crate) fn split_svd_directions<D: Level>(td: &TickData<D>, length: f64, sv: &Svd, out: &mut LostSet) {
    if out.len > 0 && out.len <= td.task.m {
        split_onto(td, length, sv, out, |_| false);
    }
}

/// The projection of [`split_error`] and [`split_svd_directions`]: the directions `keep` does
/// not hold become their normalised projections on `W⁻¹ N` (`N` the last `k` left singular
/// vectors of `sv`, `k = out.len`).
fn split_onto<D: Level>(td: &TickData<D>, length: f64, sv: &Svd, out: &mut LostSet, keep: impl Fn(&Lost) -> bool) {
    let (m, k) = (td.task.m, out.len);
    // Orthonormal basis of W⁻¹ N by Gram–Schmidt (at most MAX_SINGULARITIES vectors).
    let mut basis = [Vec6::zeros(); MAX_SINGULARITIES];
    let mut r = 0;
    for c in (m - k)..m {
        let mut b = Vec6::zeros();
        for t in 0..m {
            let w = if td.task.rows[t] < 3 { length * length } else { 1.0 };
            b[t] = w * sv.u[(t, c)];
        }
        for e in &basis[..r] {
            b -= e * e.dot(&b);
        }
        let nb = b.norm();
        if nb > 1e-12 && nb.is_finite() {
            basis[r] = b / nb;
            r += 1;
        }
    }
    for l in &mut out.items[..k] {
        if keep(l) {
            continue;
        }
        let mut p = Vec6::zeros();
        for e in &basis[..r] {
            p += e * e.dot(&l.dir);
        }
        let np = p.norm();
        if np > 0.1 && np.is_finite() {
            l.dir = p / np;
        }
    }
}

/// The smallest singular pair of the task Jacobian and the gradient of `σ_min`, for the SVD
/// direction source (robots without a catalog): what the SVD-based workspace limit and null
/// potential need.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SigmaMin {
    pub(crate) sigma: f64,
    /// `u` as a base-frame `[v; ω]` 6-vector.
    pub(crate) u6: Vec6,
    pub(crate) v: JVec,
    /// `∇σ_min`; zero (not computed) when `σ_min ≥ SVD_CLEAR · σ0`, where no consumer reads it.
    pub(crate) grad: JVec,
}

/// `σ_min ≥ SVD_CLEAR · σ0` is clear of every SVD region (`σ_k < σ0`) and of the SVD workspace
/// limit's band (`σ_min < (1 + margin) σ0`, margin at most [`SVD_MARGIN`]), with room for the
/// tracker's certified accuracy (relative `< 10⁻⁶`).
const SVD_CLEAR: f64 = (1.0 + SVD_MARGIN) * 1.01;

/// The SVD of the task Jacobian and its smallest pair (with `∇σ_min`).
///
/// `σ_min` comes from the controller's [`SigmaMinTracker`] first. Where it is clear of the
/// regions and the band (`σ_min ≥ SVD_CLEAR · σ0`) that is all a tick needs: no direction is
/// lost, the workspace limit and the null potential do not act, so neither the full SVD nor
/// `∇σ_min` is computed, and the returned `Svd` is a stand-in holding `σ_min` alone (every `σ_k`
/// set to it, identity `U`, `V`), which gives [`lost_directions`] exactly what the full SVD
/// would: no direction, and `σ_min` for the diagnostics. Near or inside a region (`σ_min` below
/// `SVD_CLEAR · σ0`), where the warm path certifies that every other singular value is clear
/// ([`SigmaMinTracker::track_isolated`]: one direction lost), the stand-in holds the pair in its
/// last column and that bound for the others, which is all its readers take (the weights, the
/// lost column, the pair): the SVD's result to rounding. Otherwise (two or more singular values
/// below the bound, a failed certificate) the full SVD, warm-started from the last full SVD's
/// `U` ([`SigmaMinTracker::full_svd`], `linalg::svd_from`): the cold SVD's result to rounding,
/// in one or two Jacobi sweeps instead of six or more.
pub(crate) fn sigma_min_pair<D: Level>(
    model: &Model,
    td: &TickData<D>,
    sigma0: f64,
    tracker: &mut SigmaMinTracker,
    sv: &mut Svd,
) -> Option<SigmaMin> {
    if let TrackedSvd::Clear(pair) = tracked_svd(model, td, sigma0, tracker, sv) {
        return Some(pair);
    }
    smallest_pair_of(model, td, sv)
}

/// The smallest pair of a full (or isolated, [`tracked_svd`]) `Svd` of the task Jacobian, with
/// `∇σ_min`; `None` where the task has more rows than the arm has joints (or none).
pub(crate) fn smallest_pair_of<D: Level>(model: &Model, td: &TickData<D>, sv: &Svd) -> Option<SigmaMin> {
    let m = td.task.m;
    if m > model.dof() || m == 0 {
        return None;
    }
    let k = m - 1;
    let mut u = Vec6::zeros();
    for t in 0..m {
        u[t] = sv.u[(t, k)];
    }
    let u6 = td.task.unpack(&u);
    let v = sv.v.column(k).into_owned();
    Some(SigmaMin { sigma: sv.sigma[k], u6, v, grad: singular_value_gradient(model, &td.kin, &u6, &v) })
}

/// What [`tracked_svd`] found (the `Svd` it wrote: the stand-in, or the full SVD).
pub(crate) enum TrackedSvd {
    /// `σ_min ≥ SVD_CLEAR · σ0`: the pair (no gradient); the `Svd` written is the stand-in.
    Clear(SigmaMin),
    /// The full SVD (near or inside a region).
    Full,
}

/// The SVD a tick needs, written into `sv`, as in [`sigma_min_pair`] but without `∇σ_min`
/// (what the velocity-level `sr-rmrc` reads: the lost directions only).
pub(crate) fn tracked_svd<D: Level>(
    model: &Model,
    td: &TickData<D>,
    sigma0: f64,
    tracker: &mut SigmaMinTracker,
    sv: &mut Svd,
) -> TrackedSvd {
    let (m, n) = (td.task.m, model.dof());
    let clear = SVD_CLEAR * sigma0;
    if !tracker.last_sigma().is_some_and(|s| s < clear) {
        match tracker.track(&td.task.j, m, n) {
            SmallestSingular::Full(full) => {
                *sv = full;
                return TrackedSvd::Full;
            }
            SmallestSingular::Warm { sigma, u } if sigma >= clear => {
                *sv = Svd { m, n, ..Svd::default() };
                for k in 0..m {
                    sv.sigma[k] = sigma;
                }
                let v = td.task.j.transpose() * u / sigma;
                return TrackedSvd::Clear(SigmaMin { sigma, u6: td.task.unpack(&u), v, grad: JVec::zeros() });
            }
            // Near or inside: as below.
            SmallestSingular::Warm { .. } => {}
        }
    }
    // Near or inside a region with one direction lost: the smallest pair alone, where the
    // warm path certifies every other singular value clear (`≥ SVD_CLEAR · σ0`, so that no
    // other direction is lost and the weights see 1), else the full SVD.
    match tracker.track_isolated(&td.task.j, m, n, clear) {
        Some((sigma, u)) => write_isolated(td, n, sigma, &u, clear, sv),
        None => tracker.full_svd_into(&td.task.j, m, n, sv),
    }
    TrackedSvd::Full
}

/// The stand-in `Svd` of an isolated smallest pair ([`tracked_svd`]): `σ_min`, `u_min` and
/// `v_min = Jᵀ u_min / σ_min` in the last column (`m − 1`), and the certified lower bound `clear`
/// for the other singular values. What its readers take from it: the weights `β` of every
/// column (1 above `σ0`), the lost column `m − 1`, and the pair; the other columns of `U` and
/// `V` are not singular vectors.
fn write_isolated<D: Level>(td: &TickData<D>, n: usize, sigma: f64, u: &Vec6, clear: f64, sv: &mut Svd) {
    let m = td.task.m;
    *sv = Svd { m, n, ..Svd::default() };
    let k = m - 1;
    for c in 0..k {
        sv.sigma[c] = clear;
    }
    sv.sigma[k] = sigma;
    sv.u.column_mut(k).copy_from(u);
    sv.v.column_mut(k).copy_from(&(td.task.j.transpose() * u / sigma));
}

/// Removes the share `1 − γ` of the component of `v` along `dir` when it is positive (motion
/// toward the singularity).
fn clip_toward(v: &mut Vec6, dir: &Vec6, gamma: f64) {
    let c = v.dot(dir);
    if c > 0.0 {
        *v -= dir * (c * (1.0 - gamma));
    }
}

/// Applies [`clip_toward`] to the reference's twist and acceleration and to the pose error.
fn clip_reference<D: Level>(td: &mut TickData<D>, dir: &Vec6, gamma: f64) {
    clip_toward(&mut td.reference.twist, dir, gamma);
    clip_toward(&mut td.reference.accel, dir, gamma);
    clip_toward(&mut td.error, dir, gamma);
}

/// The software workspace limit evaluates a boundary singularity's approach speed within
/// `s0 (1 + WATCH_BAND · max(margin, 1))` of it.
const WATCH_BAND: f64 = 25.0;
/// The braking distance of the workspace limit, in time constants `1/K_v` of the approach speed.
const BRAKE_TIME_CONSTANTS: f64 = 3.0;
/// The lost direction of a boundary singularity is collapsed over `BRAKE_COLLAPSE` times the
/// excess of the braking distance over the margin's band.
const BRAKE_COLLAPSE: f64 = 4.0;

/// Joint speed (rad/s, norm) below which an arm held beyond the fold counts as at rest
/// ([`RegionTracker::fold_anchor`]).
const FOLD_REST: f64 = 0.01;

/// Ticks between two steps of [`RegionTracker::recheck_sides`]'s solution of the pose ahead.
pub(crate) const RECHECK_TICKS: u32 = 4;
/// Task error norm below which that solution counts as converged (m and rad).
pub(crate) const RECHECK_TOLERANCE: f64 = 1e-6;

/// Fraction of `s0` within which a singularity first met inside its region has no side yet.
pub(crate) const UNDECIDED_SIDE: f64 = 0.5;

/// What [`RegionTracker::approach`] finds of a boundary singularity within the watch band.
#[derive(Debug, Clone, Copy)]
struct Approach {
    /// Signed distance `side · s_k`.
    s: f64,
    /// The region threshold `s0`.
    s0: f64,
    /// The slowing band above `s0`.
    band: f64,
    /// The approach speed `−side ∇s_k · q̇` (≥ 0).
    speed: f64,
}

/// The approach of each catalog singularity (`None`: not watched, see
/// [`RegionTracker::approach`]), evaluated once a tick for both [`RegionTracker::recheck_sides`]
/// and [`RegionTracker::apply_workspace_limit`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Approaches([Option<Approach>; MAX_SINGULARITIES]);

impl Approach {
    /// Whether the workspace limit acts: within the slowing band or inside the region.
    fn acts(&self) -> bool {
        self.s < self.s0 + self.band
    }
}

/// The slowest task damping `min K_v` (the velocity feedback that brakes an approach).
fn slowest_kv(gains: &Gains) -> f64 {
    gains.kv.iter().copied().fold(f64::INFINITY, f64::min).max(1e-9)
}

/// The state the singularity-robust controllers keep between ticks, one entry per catalog
/// singularity: the turning sense `σ = ±1` chosen for a type II null motion while it takes part
/// (0 = undecided), and the side (`±1`) of a boundary singularity the arm came from.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RegionTracker {
    sense: [f64; MAX_SINGULARITIES],
    side: [f64; MAX_SINGULARITIES],
    /// Ticks until the next step of [`RegionTracker::recheck_sides`].
    recheck_in: u32,
    /// Its continued solution `q*_H` of the pose ahead (while a boundary singularity is near).
    ahead: Option<JVec>,
    /// Whether the last check solved the pose ahead (the reference stays within reach).
    ahead_solved: bool,
    /// SVD source: whether `σ_min` has been above the SVD workspace limit's band since the
    /// start (an arm that starts within it has not come from outside).
    svd_was_clear: bool,
    /// SVD source, reference beyond the fold ([`super::potential::reference_beyond_fold`]): the
    /// posture at which the arm came to rest there, held in the null space of the collapsed task.
    fold_anchor: Option<JVec>,
}

impl RegionTracker {
    /// Start of a tick: records the side of every singularity the arm is well away from (beyond
    /// the slowing band of the workspace limit). A singularity first seen inside its region, on
    /// it within [`UNDECIDED_SIDE`]` · s0`, stays undecided (0) until the arm leaves that band
    /// or [`RegionTracker::decide_side`] decides it from the reference ahead: at the singular
    /// manifold itself both sides are the workspace, and only the task can say which it wants.
    pub(crate) fn update_sides(&mut self, model: &Model, cat: &CatalogEval, limit: WorkspaceLimit) {
        let margin = limit.margin();
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            let s = cat.values[k];
            let far = s.abs() >= (1.0 + margin) * decl.threshold;
            let left_band = self.side[k] == 0.0 && s.abs() >= UNDECIDED_SIDE * decl.threshold;
            if far || left_band {
                self.side[k] = if s < 0.0 { -1.0 } else { 1.0 };
            }
        }
    }

    /// The approach of boundary singularity `k` the workspace limit watches: `None` without a
    /// remembered side (the task may go either way) or beyond the watch band
    /// (`s ≥ s0 (1 + WATCH_BAND · max(margin, 1))`); else the signed distance `s` from the side the
    /// arm came from (negative once it has crossed), the approach speed `−side ∇s · q̇ ≥ 0` and the
    /// slowing band: the margin, or the distance the velocity feedback needs to brake the
    /// approach (`BRAKE_TIME_CONSTANTS` time constants `1/K_v` of it), if longer.
    #[allow(clippy::too_many_arguments)]
    fn approach(
        &self,
        model: &Model,
        kin: &Kinematics,
        cat: &mut CatalogEval,
        qd: &JVec,
        k: usize,
        margin: f64,
        kv: f64,
    ) -> Option<Approach> {
        let decl = &model.singularities()[k];
        if !decl.boundary || self.side[k] == 0.0 {
            return None;
        }
        let (s, s0) = (cat.values[k] * self.side[k], decl.threshold);
        if s >= s0 + WATCH_BAND * margin.max(1.0) * s0 {
            return None;
        }
        let speed = (-(cat.gradient(model, kin, k) * self.side[k]).dot(qd)).max(0.0);
        Some(Approach { s, s0, band: (margin * s0).max(BRAKE_TIME_CONSTANTS * speed / kv).max(1e-12), speed })
    }

    /// Re-decides the side of a boundary singularity the arm approaches when the reference crosses
    /// it. Within the slowing band of the workspace limit (`s < s0 (1 + margin)` on the remembered
    /// side, or closer than the braking distance of the approach) of any boundary type I
    /// singularity, the solution `q*_H` of the pose ahead is continued by two damped least-squares
    /// steps every [`RECHECK_TICKS`] ticks (from the measured `q` at first; a bounded cost per
    /// tick, no iteration to convergence inside one tick). Once `q*_H` solves the pose ahead
    /// (error below [`RECHECK_TOLERANCE`]) on the other side of singularity `k`
    /// (`s_k(q*_H) · side < −UNDECIDED_SIDE · s0`), the reference is reachable across the locus —
    /// the locus touches the workspace boundary only tangentially along this path, e.g. a wrist
    /// centre sweeping past the inner cylinder of the PUMA's head or the UR5's shoulder — and
    /// the side becomes the other one, so the workspace limit and the type I potential let the
    /// arm through instead of holding it on the side it came from. A reference beyond the reach
    /// has no solution and keeps the side.
    ///
    /// `approaches` are this tick's ([`RegionTracker::approaches`]); those of a re-decided side
    /// are evaluated again.
    #[allow(clippy::too_many_arguments)]
    fn recheck_sides(
        &mut self,
        model: &Model,
        kin: &Kinematics,
        state: &super::JointState,
        reference: &super::TaskReference,
        gains: &Gains,
        cat: &mut CatalogEval,
        limit: WorkspaceLimit,
        approaches: &mut Approaches,
    ) {
        let WorkspaceLimit::On { margin } = limit else { return };
        let mut near = [false; MAX_SINGULARITIES];
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            // Only where the workspace limit acts: within its slowing band, or inside the region.
            if decl.kind == SingularityType::I {
                near[k] = approaches.0[k].is_some_and(|a| a.acts());
            }
        }
        if !near.iter().any(|&n| n) {
            self.forget_ahead();
            return;
        }
        let Some(q1) = self.continue_ahead(model, state, reference) else { return };
        // `q1` solves the pose ahead: on which side of each approached singularity is it?
        let at = forward_kinematics(model, &q1);
        let kv = slowest_kv(gains);
        for (k, decl) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
            if near[k] && measure_value(model, &at, decl) * self.side[k] < -UNDECIDED_SIDE * decl.threshold {
                self.side[k] = -self.side[k];
                approaches.0[k] = self.approach(model, kin, cat, &state.qd, k, margin, kv);
            }
        }
    }

    /// The approach of every catalog singularity under `limit` (none watched when it is off).
    pub(crate) fn approaches(
        &self,
        model: &Model,
        kin: &Kinematics,
        cat: &mut CatalogEval,
        qd: &JVec,
        gains: &Gains,
        limit: WorkspaceLimit,
    ) -> Approaches {
        let mut out = Approaches([None; MAX_SINGULARITIES]);
        if let WorkspaceLimit::On { margin } = limit {
            let kv = slowest_kv(gains);
            for (k, a) in out.0.iter_mut().enumerate().take(model.singularities().len()) {
                *a = self.approach(model, kin, cat, qd, k, margin, kv);
            }
        }
        out
    }

    /// The catalog's side re-decision ([`RegionTracker::recheck_sides`]) and then its workspace
    /// limit ([`RegionTracker::apply_workspace_limit`]), on one evaluation of the approaches.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn recheck_and_limit<D: Level>(
        &mut self,
        model: &Model,
        td: &mut TickData<D>,
        state: &super::JointState,
        reference: &super::TaskReference,
        gains: &Gains,
        limit: WorkspaceLimit,
        shape: BandShape,
        cat: &mut CatalogEval,
    ) {
        let mut approaches = self.approaches(model, &td.kin, cat, &state.qd, gains, limit);
        self.recheck_sides(model, &td.kin, state, reference, gains, cat, limit, &mut approaches);
        self.apply_workspace_limit(model, td, &approaches, gains, limit, shape, cat);
    }

    /// Forgets the solution of the pose ahead (no boundary near: the next check starts again
    /// from the measured `q`).
    fn forget_ahead(&mut self) {
        self.ahead = None;
        self.ahead_solved = false;
        self.recheck_in = 0;
    }

    /// Continues the solution of the pose ahead by two damped least-squares steps every
    /// [`RECHECK_TICKS`] ticks (from the measured `q` at first) and returns the first step's
    /// result when the second shows it solves the pose (error below [`RECHECK_TOLERANCE`]).
    fn continue_ahead(&mut self, model: &Model, state: &super::JointState, reference: &super::TaskReference) -> Option<JVec> {
        if self.recheck_in > 0 {
            self.recheck_in -= 1;
            return None;
        }
        self.recheck_in = RECHECK_TICKS - 1;
        // Two steps: the first catches up with the pose ahead (it moved since the last check),
        // the second measures how well the first's result solves it.
        let (p, r) = reference.pose_ahead();
        let opts = IkOptions::default();
        let (q1, _) = inverse_kinematics_step(model, &self.ahead.unwrap_or(state.q), &p, &r, &opts);
        let (q2, error) = inverse_kinematics_step(model, &q1, &p, &r, &opts);
        if !q2.iter().all(|x| x.is_finite()) {
            self.ahead = None;
            self.ahead_solved = false;
            return None;
        }
        self.ahead = Some(q2);
        self.ahead_solved = error < RECHECK_TOLERANCE;
        self.ahead_solved.then_some(q1)
    }

    /// The SVD source's counterpart of [`RegionTracker::recheck_sides`]: within the band of the
    /// SVD workspace limit (`σ_min < (1 + margin) σ0`), entered while `σ_min` falls, the
    /// solution of the pose ahead is continued in the same way, so that
    /// [`RegionTracker::ahead_within_reach`] says whether the reference stays within reach. There is no side to re-decide (`σ_min ≥ 0`): while it
    /// does, the SVD workspace limit and the `σ_min` potential stand aside (`sr_osc.rs`), as
    /// the catalog's type I potential does on a tangential pass. A reference beyond the reach
    /// has no solution, and both stay.
    pub(crate) fn recheck_reach_svd(
        &mut self,
        model: &Model,
        state: &super::JointState,
        reference: &super::TaskReference,
        sm: Option<&SigmaMin>,
        sigma0: f64,
        limit: WorkspaceLimit,
    ) {
        // Entered from outside the band while the arm approaches (`σ̇_min = ∇σ_min · q̇ < 0`),
        // and kept through the band once the pose ahead is solved: an arm that starts within
        // the band, or leaves it without having been let through, keeps the potential that
        // drives it out (measurement noise on q̇ cannot make a start on the locus look like an
        // approach).
        let near = match (limit, sm) {
            (WorkspaceLimit::On { margin }, Some(sm)) => {
                let in_band = sm.sigma < (1.0 + margin.min(SVD_MARGIN)) * sigma0;
                self.svd_was_clear |= !in_band;
                in_band && self.svd_was_clear && (self.ahead_solved || sm.grad.dot(&state.qd) < 0.0)
            }
            _ => false,
        };
        if !near {
            self.forget_ahead();
            return;
        }
        let _ = self.continue_ahead(model, state, reference);
    }

    /// The posture held while the reference is beyond the fold (`beyond`): latched once the arm
    /// comes to rest there (`|q̇| < FOLD_REST`), forgotten as soon as it is not beyond.
    pub(crate) fn fold_anchor(&mut self, beyond: bool, state: &super::JointState) -> Option<JVec> {
        if !beyond {
            self.fold_anchor = None;
        } else if self.fold_anchor.is_none() && state.qd.norm() < FOLD_REST {
            self.fold_anchor = Some(state.q);
        }
        self.fold_anchor
    }

    /// Whether the last [`RegionTracker::recheck_sides`] (or [`RegionTracker::recheck_reach_svd`])
    /// solved the pose ahead: while a boundary singularity is near, the reference stays within
    /// reach.
    pub(crate) fn ahead_within_reach(&self) -> bool {
        self.ahead_solved
    }

    /// Whether the side of singularity `k` is still undecided.
    pub(crate) fn side_undecided(&self, k: usize) -> bool {
        self.side[k] == 0.0
    }

    /// Decides the side of an undecided singularity `k` as the sign of its factor at the
    /// solution `s_ahead` of the pose ahead (no change if that is exactly 0).
    pub(crate) fn decide_side(&mut self, k: usize, s_ahead: f64) {
        if self.side[k] == 0.0 && s_ahead != 0.0 {
            self.side[k] = s_ahead.signum();
        }
    }

    /// Forgets the turning sense of singularities no longer taking part.
    pub(crate) fn forget_departed(&mut self, lost: &LostSet) {
        for (k, sense) in self.sense.iter_mut().enumerate() {
            if !lost.as_slice().iter().any(|l| l.catalog == Some(k)) {
                *sense = 0.0;
            }
        }
    }

    /// Decides the turning sense of type II singularity `k` if it is undecided and decidable:
    /// `null_push()` gives the joint motion that a positive push on the associated joint
    /// produces in the null space of the collapsed task (`None` if that space cannot be
    /// formed); see [`super::potential::turning_sense`].
    pub(crate) fn decide_sense<D: Level>(
        &mut self,
        model: &Model,
        cat: &CatalogEval,
        td: &TickData<D>,
        l: &Lost,
        null_push: impl FnOnce(usize) -> Option<JVec>,
    ) {
        let Some(k) = l.catalog else { return };
        let decl = &model.singularities()[k];
        // Exactly singular (and at rest) the sense cannot be decided: skip the test.
        let decidable = cat.values[k].abs() > 1e-12 * decl.threshold;
        if decl.kind == SingularityType::II && self.sense[k] == 0.0 && decidable {
            if let Some(dq) = null_push(decl.associated_joint) {
                if let Some(sense) = super::potential::turning_sense(td, &l.dir_base, &dq) {
                    self.sense[k] = sense;
                }
            }
        }
    }

    /// The `sense` argument of the null potential of singularity `k`: the remembered side for
    /// type I, the chosen turning sense (positive until decided) for type II.
    pub(crate) fn potential_sense(&self, model: &Model, k: usize) -> f64 {
        match model.singularities()[k].kind {
            SingularityType::I => self.side[k],
            SingularityType::II if self.sense[k] != 0.0 => self.sense[k],
            SingularityType::II => 1.0,
        }
    }

    /// The software workspace limit of the catalog's boundary singularities (see
    /// [`WorkspaceLimit`]): clips the reference toward each one within its slowing band by
    /// `γ = shape(x)` and recomputes the commands (where it clipped: else they are those of the
    /// fill already). `approaches` are this tick's ([`RegionTracker::approaches`]).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn apply_workspace_limit<D: Level>(
        &self,
        model: &Model,
        td: &mut TickData<D>,
        approaches: &Approaches,
        gains: &Gains,
        limit: WorkspaceLimit,
        shape: BandShape,
        cat: &mut CatalogEval,
    ) {
        let WorkspaceLimit::On { margin } = limit else { return };
        let kv = slowest_kv(gains);
        let mut clipped = false;
        for k in 0..model.singularities().len().min(MAX_SINGULARITIES) {
            let Some(Approach { s, s0, band, speed: approach }) = approaches.0[k].filter(|a| a.acts()) else {
                continue;
            };
            let grad = cat.gradient(model, &td.kin, k) * self.side[k];
            let u6 = cat.direction(model, &td.kin, &td.task.full, k);
            let u = td.pack(&u6);
            if u.norm() < 1e-9 {
                continue;
            }
            let u = u.normalize();
            // J⁺ u = Jᵀ (J Jᵀ)⁻¹ u (packed task rows); skipped where J Jᵀ cannot be factorised.
            let j = &td.task.j;
            let g = j * j.transpose();
            let Some(c) = SmallCholesky::factor(&g, td.task.m) else { continue };
            let qd_u = j.transpose() * c.solve(&u);
            let mut toward = -(grad.dot(&qd_u)).signum();
            if toward == 0.0 {
                toward = 1.0;
            }
            let gamma = if s <= s0 { 0.0 } else { shape.gamma((s - s0) / band) };
            // An approach too fast for the margin's band is braked with the lost direction
            // collapsed over the excess of the braking distance too (the full task would ask the
            // near-singular direction's huge Λ for it, and saturate); continuous in the speed.
            cat.braking[k] = (BRAKE_TIME_CONSTANTS * approach / kv - margin * s0).max(0.0) * BRAKE_COLLAPSE;
            // `dir` approaches the singularity: scale the reference's components along it (desired
            // velocity, acceleration and the error) by γ, so that the velocity feedback brakes the
            // arm to rest at the boundary.
            clip_reference(td, &(u6 * toward), gamma);
            clipped = true;
        }
        if clipped {
            td.command(gains);
        }
    }
}

/// The [`WorkspaceLimit`] for the SVD source: the same clipping of the reference toward the
/// singularity, along `u_min`, with `σ_min` as the measure (band `σ0 ≤ σ_min ≤ (1 + margin) σ0`).
/// Moving along `+u_min` takes `q̇ = J⁺ u_min = v_min/σ_min`, so it approaches the singularity
/// when `∇σ_min · v_min < 0`.
pub(crate) fn apply_svd_workspace_limit<D: Level>(td: &mut TickData<D>, gains: &Gains, limit: WorkspaceLimit, sigma0: f64, sm: &SigmaMin) {
    let WorkspaceLimit::On { margin } = limit else { return };
    let margin = margin.min(SVD_MARGIN);
    if sm.sigma >= (1.0 + margin) * sigma0 {
        return;
    }
    let rate = sm.grad.dot(&sm.v);
    if rate == 0.0 {
        return;
    }
    let gamma = if sm.sigma <= sigma0 { 0.0 } else { smoothstep((sm.sigma - sigma0) / (margin.max(1e-9) * sigma0)) };
    clip_reference(td, &(sm.u6 * -rate.signum()), gamma);
    td.command(gains);
}

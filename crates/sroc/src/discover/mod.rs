//! Automatic discovery of a robot's singularity catalog (`sroc discover`): the closed-form
//! factors of the singularity measure (the paper's eq. 18–19), their regions, the singular
//! frames with the lost directions, the associated joints, the types and the boundary flags,
//! found numerically for any serial arm.
//!
//! This is an offline analysis, not a control kernel: unlike the rest of the crate it allocates
//! (`Vec`, `String`, `std::collections`). It does no I/O and starts no threads: the stages that
//! loop over many independent configurations go through an [`Executor`], which the command line
//! implements with rayon and a progress bar ([`Sequential`] runs them in order).
//!
//! # The method
//!
//! 1. **Sample** `N` configurations uniformly in the joint limits ([`SampleBox`]; one full turn
//!    for a revolute joint without limits or with limits a turn apart), reproducibly from a seed
//!    ([`SplitMix64`]). The median of `σ_min(J_t)` over them is the *typical* `σ̄`.
//! 2. **Converge onto the locus** from each sample by Newton's method on the smallest singular
//!    value, `q ← q − σ_min ∇σ_min / |∇σ_min|²` ([`converge`]), until `σ_min ≤ 1e-13 σ_max`.
//! 3. **Local geometry** at each locus point ([`analyse`]): the lost direction `u` (left singular
//!    vector of `σ_min`), the null motions `v_r` (a basis of `ker J_t`) and the normal space of
//!    the locus, the row space of `N`, `N_r = uᵀ (∂J/∂q) v_r`, since
//!    `σ_min(q + δq) = |N δq| + O(|δq|²)`. Its rank is the codimension (1 for a square Jacobian;
//!    generically 2 for a 7-joint arm on a 6-row task); the joints with a non-zero column are
//!    the joints the locus depends on. Points where the next singular value is also small
//!    (`< 1e-3 σ_max`: two loci meet) are left out.
//! 4. **Group** the points by codimension and joint set, largest group first; points a factor
//!    found earlier already explains (`|s|/|∇s| < 1e-7` rad) leave their group.
//! 5. **Fit a factor** `s(q)` of a catalog [`Measure`] kind that vanishes on every point of a
//!    codimension-1 group (`|s|/|∇s| < 1e-8` rad) with `∇s` along the locus normal: the sine of
//!    one joint plus an offset, a coordinate of the control point, of a link-frame origin or of
//!    a point fixed in a link (least squares) in a frame ([`Measure::LinkPointCoordinate`]),
//!    preferred in that order. The scale makes `s` an angle (`sin`, for a rotational lost
//!    direction) or a length (the lever arm the joint swings into line; a coordinate in metres).
//! 6. **Verify** that it vanishes nowhere else: fresh samples projected onto `s = 0` by Newton's
//!    method along `∇s` must all be singular there (`σ_min < 1e-9 σ_max`); a candidate with one
//!    regular projection (`σ_min > 1e-5 σ_max`) is rejected and the next one tried.
//! 7. **Threshold** `s0`: the value of `|s|` where the locus' own singular value rises to `f σ̄`
//!    (default `f = 0.25`), to first order in the distance `d` from the locus: with
//!    `σ ≈ |∇σ| d` and `|s| ≈ |∇s| d`, `s0 = f σ̄ |∇s| / |∇σ|` at each locus point (away from
//!    other loci), the median, rounded to three significant digits. Overridable per name.
//! 8. **Singular frame and lost direction** ([`LostDirection`]): the first exact match
//!    (`min |dᵀu| ≥ 1 − 1e-9` over the locus) among a vector fixed in a frame (base, link frames
//!    1…n, flange: the principal axis of `Σ wᵢ wᵢᵀ`, `wᵢ = diag(Rᵀ, Rᵀ) uᵢ`), the
//!    least-reachable translation of the first `k` joints, and the radial direction toward the
//!    control point; otherwise the SVD's (the best frame is still reported).
//! 9. **Type** by the numerical test [`crate::singularity::classify`] (majority over locus
//!    points); **associated joint**: for type II the joint the factor does not depend on whose
//!    motion turns the lost direction and that takes the largest part in the null motion
//!    (`‖P_ker e_j‖`), for type I the joint taking the largest part in the null motion;
//!    **boundary**: at locus points `q*`, whether exactly one of the poses `x* ± 0.01 u` is
//!    reachable within the configuration branch (damped least-squares IK from seeds within
//!    0.05 rad; solutions whose joints the locus depends on are within 0.5 rad of `q*`'s):
//!    outward motion along the lost direction impossible. Whether another branch reaches the outward pose is reported too.
//! 10. **Coverage**: fresh locus points (from new samples) explained by the catalog found.
//!
//! Codimension-2 loci (a redundant arm's) have no sign-changing scalar factor of these kinds;
//! they are reported with the simple conditions that vanish on them, not written as catalog
//! entries.
//!
//! ```
//! use sroc::discover::{discover, DiscoverOptions, Sequential};
//! let arm = sroc::model::robots::planar2();
//! let d = discover(&arm, &DiscoverOptions { samples: 200, ..Default::default() }, &Sequential).unwrap();
//! assert_eq!(d.singularities.len(), 1);
//! let elbow = &d.singularities[0];
//! assert_eq!(elbow.decl.name, "elbow");
//! assert!(matches!(elbow.decl.measure, sroc::model::Measure::JointSine { joint: 1, .. }));
//! assert_eq!((elbow.decl.kind, elbow.decl.boundary), (sroc::model::SingularityType::I, true));
//! ```

mod assess;
mod direction;
mod factor;
mod locus;

pub use direction::{DirectionCandidate, Part};
pub use locus::{analyse, converge, Converged, LocusPoint, SampleBox, SplitMix64};

use crate::kinematics::forward_kinematics;
use crate::model::{FrameId, LostDirection, Measure, Model, SingularityDecl, SingularityType, MAX_SINGULARITIES};
use crate::singularity::{measure_gradient, measure_value, measures};
use crate::spatial::JVec;
use std::collections::BTreeMap;

/// Options of [`discover`].
#[derive(Debug, Clone, PartialEq)]
pub struct DiscoverOptions {
    /// Random configurations sampled (default 2000).
    pub samples: usize,
    /// Seed of the sampling (default 1).
    pub seed: u64,
    /// Fresh samples projected onto each factor's zero set to verify it (default 200).
    pub verify_samples: usize,
    /// The threshold rule's fraction `f` of the typical `σ_min` (default 0.25).
    pub threshold_fraction: f64,
    /// Newton steps allowed to converge onto the locus (default 60).
    pub iterations: usize,
    /// Smallest number of locus points a group needs to be identified (default 8).
    pub min_points: usize,
    /// Locus points the boundary test uses per singularity (default 12).
    pub boundary_points: usize,
    /// Thresholds given by name, replacing the rule's value.
    pub thresholds: Vec<(String, f64)>,
}

impl Default for DiscoverOptions {
    fn default() -> Self {
        DiscoverOptions {
            samples: 2000,
            seed: 1,
            verify_samples: 200,
            threshold_fraction: 0.25,
            iterations: 60,
            min_points: 8,
            boundary_points: 12,
            thresholds: Vec::new(),
        }
    }
}

/// A rejected option or an override naming no discovered singularity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscoverError {
    /// An option's value is out of range.
    #[error("{option}: expected {expected}, got {got}")]
    Option {
        /// The option (`samples`, `threshold_fraction`, …).
        option: &'static str,
        /// What it must be.
        expected: &'static str,
        /// What it was.
        got: String,
    },
    /// A threshold override names no discovered singularity.
    #[error("thresholds: no discovered singularity is named '{name}' (found: {found})")]
    UnknownName {
        /// The name given.
        name: String,
        /// The names found, comma-separated.
        found: String,
    },
}

impl DiscoverOptions {
    /// Checks every option: `samples ≥ 10`, `verify_samples ≥ 1`, `0 < threshold_fraction < 1`,
    /// `iterations ≥ 1`, `min_points ≥ 3`, `boundary_points ≥ 1`, override thresholds finite
    /// and `> 0`.
    ///
    /// ```
    /// let o = sroc::discover::DiscoverOptions { samples: 3, ..Default::default() };
    /// assert_eq!(o.validate().unwrap_err().to_string(), "samples: expected at least 10, got 3");
    /// ```
    pub fn validate(&self) -> Result<(), DiscoverError> {
        let err = |option, expected, got: String| Err(DiscoverError::Option { option, expected, got });
        if self.samples < 10 {
            return err("samples", "at least 10", self.samples.to_string());
        }
        if self.verify_samples < 1 {
            return err("verify_samples", "at least 1", self.verify_samples.to_string());
        }
        if !(self.threshold_fraction > 0.0 && self.threshold_fraction < 1.0) {
            return err("threshold_fraction", "a fraction in (0, 1)", self.threshold_fraction.to_string());
        }
        if self.iterations < 1 {
            return err("iterations", "at least 1", self.iterations.to_string());
        }
        if self.min_points < 3 {
            return err("min_points", "at least 3", self.min_points.to_string());
        }
        if self.boundary_points < 1 {
            return err("boundary_points", "at least 1", self.boundary_points.to_string());
        }
        for (_, t) in &self.thresholds {
            if !(t.is_finite() && *t > 0.0) {
                return err("thresholds", "finite thresholds > 0", t.to_string());
            }
        }
        Ok(())
    }
}

/// A stage of [`discover`] that loops over independent items (for progress reporting).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Converging samples onto the locus.
    Converge,
    /// Projecting fresh samples onto a candidate factor's zero set.
    Verify,
    /// Testing reachability on both sides of locus points.
    Boundary,
    /// Converging fresh samples to check the catalog's coverage.
    Coverage,
}

impl Stage {
    /// A short label (`converge`, `verify`, `boundary`, `coverage`).
    pub fn label(self) -> &'static str {
        match self {
            Stage::Converge => "converge",
            Stage::Verify => "verify",
            Stage::Boundary => "boundary",
            Stage::Coverage => "coverage",
        }
    }
}

/// Runs `f` over independent items and returns the results in order: the command line runs
/// them on a thread pool with a progress bar, [`Sequential`] in a plain loop.
pub trait Executor {
    /// `items.iter().map(f).collect()`, in any order of evaluation.
    fn map<T: Sync, R: Send>(&self, stage: Stage, items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R>;
}

/// Runs every stage in a plain loop on the calling thread.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sequential;

impl Executor for Sequential {
    fn map<T: Sync, R: Send>(&self, _stage: Stage, items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
        items.iter().map(f).collect()
    }
}

/// A group of locus points: codimension, the joints it depends on (0-based), point count.
#[derive(Debug, Clone, PartialEq)]
pub struct LocusSummary {
    /// Codimension in joint space.
    pub codim: usize,
    /// The joints the locus depends on (0-based).
    pub joints: Vec<usize>,
    /// Locus points in the group (after removing those an earlier factor explains).
    pub points: usize,
    /// Whether the lost direction is mostly a rotation (`|u_ω| > |u_v|` on average).
    pub rotational: bool,
}

/// Fresh projections onto a factor's zero set and what `σ_min` was there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Fresh samples tried.
    pub tried: usize,
    /// Projections that converged inside the sampled box.
    pub projected: usize,
    /// Of those, singular (`σ_min < 1e-9 σ_max`).
    pub singular: usize,
    /// Regular (`σ_min > 1e-5 σ_max`): the factor vanishes where the arm is not singular.
    pub regular: usize,
    /// The largest `σ_min / σ_max` at a projection counted singular.
    pub max_relative_sigma: f64,
}

/// The factor found and its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct FactorReport {
    /// The formula, as text.
    pub description: String,
    /// Largest joint-space distance `|s|/|∇s|` (rad) of a locus point from `s = 0`.
    pub residual: f64,
    /// Smallest `|cos|` between `∇s` and the locus normal over the points.
    pub alignment: f64,
    /// How the scale was chosen.
    pub scale_rule: String,
    /// The other factors that also vanish on the locus (not chosen: less preferred or not
    /// verified), as text.
    pub alternatives: Vec<String>,
    /// The verification of the chosen factor.
    pub verification: Verification,
}

/// The threshold and the rule that gave it.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdReport {
    /// `s0`.
    pub value: f64,
    /// The rule, as text.
    pub rule: String,
    /// The rule's value before any override (NaN if no point gave one).
    pub rule_value: f64,
    /// Locus points the median was taken over.
    pub crossings: usize,
    /// Smallest and largest value over those points.
    pub range: (f64, f64),
    /// Whether the value was given by the user.
    pub overridden: bool,
}

/// The lost direction chosen and the candidates' scores.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionReport {
    /// Whether the chosen direction matches the SVD's lost direction exactly on the locus (a
    /// physical direction); false when it fell back to the SVD.
    pub exact: bool,
    /// `min |dᵀu|` of the chosen direction over the locus points (1 for the SVD's): how far
    /// from the range of `J` it stays (the collapsed task's conditioning scales with it).
    pub chosen_min_cos: f64,
    /// The best vector fixed in a frame (the frame the lost direction varies least in).
    pub best_in_frame: DirectionCandidate,
    /// Every candidate scored.
    pub candidates: Vec<DirectionCandidate>,
}

/// The type test's evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct TypeReport {
    /// Locus points classified type I / type II.
    pub votes: (usize, usize),
    /// Escape rate `max |∇s·δq|/|∇s|` over the null motions: min, median, max over the points.
    pub escape: (f64, f64, f64),
    /// Median turn rate of the lost direction under the null motions (rad/rad).
    pub turn: f64,
}

/// The associated joint's evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReport {
    /// Per joint: mean `‖P_ker e_j‖`, its part in the null motion.
    pub null_weight: Vec<f64>,
    /// Per joint: mean turn rate of the lost direction under a unit motion of the joint.
    pub turn_rate: Vec<f64>,
    /// The rule that chose it.
    pub rule: String,
}

/// The boundary test's evidence: at locus points, whether `x* ± 0.01 u` are reachable by a
/// configuration of the point's branch (the joints the locus depends on within 0.5 rad), and
/// by any configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryReport {
    /// Locus points tested.
    pub tested: usize,
    /// Points where exactly one of `x* ± ε u` was reached (outward motion impossible).
    pub one_sided: usize,
    /// Points where both were reached.
    pub both: usize,
    /// Points where neither was (inconclusive).
    pub neither: usize,
    /// Of the one-sided points, those where another configuration (IK from random seeds, any
    /// branch) reaches the outward pose: the locus bounds the workspace of its configuration
    /// branch, not the whole workspace.
    pub outward_elsewhere: usize,
}

/// One identified singularity: the catalog declaration and its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The declaration, as a robot file's `[[singularities]]` table writes it.
    pub decl: SingularityDecl,
    /// The locus group it was fitted to.
    pub locus: LocusSummary,
    /// The factor.
    pub factor: FactorReport,
    /// The threshold.
    pub threshold: ThresholdReport,
    /// The lost direction.
    pub direction: DirectionReport,
    /// The type.
    pub kind: TypeReport,
    /// The associated joint.
    pub joint: JointReport,
    /// The boundary flag.
    pub boundary: BoundaryReport,
}

/// A locus group without a catalog entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Unidentified {
    /// The group.
    pub locus: LocusSummary,
    /// Why no entry was written.
    pub reason: String,
    /// Simple conditions (catalog measure kinds) that vanish on every point of the group, as
    /// text: for a codimension-2 locus, two independent equations whose intersection it is (or
    /// the one found).
    pub conditions: Vec<String>,
    /// The same conditions as measures.
    pub condition_measures: Vec<Measure>,
    /// When as many independent conditions as the codimension were found: fresh samples
    /// projected onto their common zero set, and `σ_min` there.
    pub verification: Option<Verification>,
    /// The best vector fixed in a frame for its lost direction.
    pub best_direction: DirectionCandidate,
}

/// The catalog's coverage of fresh locus points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// Fresh samples converged.
    pub samples: usize,
    /// Locus points reached (not at an intersection of loci).
    pub points: usize,
    /// Points at which some catalog factor vanishes (`|s|/|∇s| < 1e-7` rad).
    pub explained: usize,
    /// The largest `σ_min/σ_max` at the fresh points (all should be ≈ 0).
    pub max_relative_sigma: f64,
}

/// What [`discover`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Discovery {
    /// The robot's name.
    pub robot: String,
    /// Joints `n`.
    pub dof: usize,
    /// Task rows `m`.
    pub task_rows: usize,
    /// The control point's name.
    pub control_point: String,
    /// The options used.
    pub options: DiscoverOptions,
    /// Samples that converged onto the locus inside the box.
    pub converged: usize,
    /// Of those, points where two loci meet (left out).
    pub intersections: usize,
    /// Points no catalog entry explains (in unidentified groups, or in groups too small).
    pub unexplained: usize,
    /// The typical `σ_min`: its median over the samples.
    pub typical_sigma: f64,
    /// The catalog found, in the order written (by the highest joint the locus depends on).
    pub singularities: Vec<Found>,
    /// Loci found but not written as catalog entries.
    pub unidentified: Vec<Unidentified>,
    /// The check on fresh locus points.
    pub coverage: Coverage,
}

impl Discovery {
    /// The catalog declarations, in order.
    pub fn catalog(&self) -> Vec<SingularityDecl> {
        self.singularities.iter().map(|f| f.decl.clone()).collect()
    }
}

/// A frame as users count it: `0` (base), `k`, `flange`.
pub fn frame_text(f: FrameId) -> String {
    match f {
        FrameId::Base => "0".into(),
        FrameId::Link(k) => k.to_string(),
        FrameId::Flange => "flange".into(),
    }
}

/// A measure as a formula (joints 1-based, frames as users count them).
///
/// ```
/// use sroc::model::Measure;
/// let m = Measure::JointSine { joint: 4, offset: 0.0, scale: 1.0 };
/// assert_eq!(sroc::discover::describe_measure(&m), "1 · sin(q5 + 0)");
/// ```
pub fn describe_measure(m: &Measure) -> String {
    const AX: [&str; 3] = ["x", "y", "z"];
    match *m {
        Measure::JointSine { joint, offset, scale } => format!("{} · sin(q{} + {})", sig(scale), joint + 1, sig(offset)),
        Measure::PointCoordinate { frame, axis, scale } => {
            format!("{} · {} of the control point in frame {}", sig(scale), AX[axis], frame_text(frame))
        }
        Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => {
            let what = if point.norm() == 0.0 {
                format!("the origin of frame {}", frame_text(link))
            } else {
                format!("the point [{}, {}, {}] of frame {}", sig(point.x), sig(point.y), sig(point.z), frame_text(link))
            };
            let off = if offset == 0.0 { String::new() } else { format!(" − {}", sig(offset)) };
            format!("{} · ({} of {what} in frame {}{off})", sig(scale), AX[axis], frame_text(frame))
        }
        Measure::TaskDeterminant => "det J_t".into(),
        Measure::SigmaMin => "σ_min(J_t)".into(),
    }
}

/// A lost direction as text.
pub fn describe_direction(d: &LostDirection, frame: FrameId) -> String {
    match d {
        LostDirection::InFrame(v) => {
            let names = ["vx", "vy", "vz", "wx", "wy", "wz"];
            let parts: Vec<String> = (0..6).filter(|k| v[*k] != 0.0).map(|k| format!("{} {}", sig(v[k]), names[k])).collect();
            format!("[{}] in frame {}", parts.join(" + "), frame_text(frame))
        }
        LostDirection::ScrewInFrame(v) => {
            let names = ["vx", "vy", "vz", "wx", "wy", "wz"];
            let parts: Vec<String> = (0..6).filter(|k| v[*k] != 0.0).map(|k| format!("{} {}", sig(v[k]), names[k])).collect();
            format!("[{}] about the origin of frame {}", parts.join(" + "), frame_text(frame))
        }
        LostDirection::TowardControlPoint { from } => format!("toward the control point from frame {}", frame_text(*from)),
        LostDirection::LinearBlock { joints } => format!("the translation joints 1–{joints} reach least"),
        LostDirection::Svd => "the SVD's last left singular vector".into(),
    }
}

/// Six significant digits, trailing zeros removed.
fn sig(x: f64) -> String {
    let s = format!("{:.6}", x);
    let s = if x != 0.0 && x.abs() < 1e-3 { format!("{:.3e}", x) } else { s };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `x` rounded to three significant digits (the nearest double to the decimal).
fn round3(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    format!("{x:.2e}").parse().unwrap_or(x)
}

/// Whether a factor explains a locus point (`|s|/|∇s| < 1e-7` rad).
fn explains(model: &Model, d: &SingularityDecl, q: &JVec) -> bool {
    let kin = forward_kinematics(model, q);
    let s = measure_value(model, &kin, d);
    let g = measure_gradient(model, &kin, d).norm();
    g > 0.0 && s.abs() / g < 1e-7
}

/// `n` evenly spread entries of `v` (all if fewer).
fn spread<T: Copy>(v: &[T], n: usize) -> Vec<T> {
    if v.len() <= n {
        return v.to_vec();
    }
    (0..n).map(|k| v[k * v.len() / n]).collect()
}

/// Discovers the singularity catalog of `model` (the method is in the [module docs](self)).
pub fn discover(model: &Model, opts: &DiscoverOptions, exec: &impl Executor) -> Result<Discovery, DiscoverError> {
    opts.validate()?;
    let bx = SampleBox::of(model);
    let mut rng = SplitMix64::new(opts.seed);
    let samples: Vec<JVec> = (0..opts.samples).map(|_| bx.sample(&mut rng)).collect();
    let conv = exec.map(Stage::Converge, &samples, &|q: &JVec| converge(model, &bx, q, opts.iterations));
    let mut starts: Vec<f64> = conv.iter().map(|c| c.start_sigma).filter(|s| s.is_finite()).collect();
    let typical_sigma = assess::median(&mut starts);
    let all: Vec<LocusPoint> = conv.iter().filter_map(|c| c.point).collect();
    let intersections = all.iter().filter(|p| p.is_intersection()).count();
    let good: Vec<LocusPoint> = all.iter().filter(|p| !p.is_intersection()).copied().collect();

    let mut groups: BTreeMap<(usize, u32), Vec<LocusPoint>> = BTreeMap::new();
    for p in &good {
        groups.entry((p.codim, p.support)).or_default().push(*p);
    }
    let mut groups: Vec<((usize, u32), Vec<LocusPoint>)> = groups.into_iter().collect();
    groups.sort_by(|a, b| b.1.len().cmp(&a.1.len()).then(a.0.cmp(&b.0)));

    #[allow(clippy::type_complexity)]
    let mut found: Vec<(SingularityDecl, LocusSummary, FactorReport, Vec<LocusPoint>, Vec<LocusPoint>)> = Vec::new();
    let mut unidentified = Vec::new();
    for (gi, ((codim, support), pts)) in groups.iter().enumerate() {
        let pts: Vec<LocusPoint> = pts.iter().filter(|p| !found.iter().any(|(d, ..)| explains(model, d, &p.q))).copied().collect();
        if pts.len() < opts.min_points {
            continue;
        }
        // Directions are scored at points away from other loci (the next singular value at
        // least half the typical σ_min), where the lost direction is this locus' own.
        let clean: Vec<LocusPoint> = pts.iter().filter(|p| p.sigma_next >= 0.5 * typical_sigma).copied().collect();
        let dir_pts = spread(if clean.len() >= 8 { &clean } else { &pts }, 64);
        let mut summary = LocusSummary {
            codim: *codim,
            joints: (0..model.dof()).filter(|j| support & (1 << j) != 0).collect(),
            points: pts.len(),
            rotational: false,
        };
        let fit_pts = spread(&pts, 64);
        let fits = factor::fit(model, &fit_pts);
        if *codim != 1 {
            let (dir, dir_all) = direction::choose(model, &dir_pts, None, false);
            summary.rotational = direction::is_rotational(&dir, &dir_pts);
            let best_direction = if dir.is_exact() { dir } else { direction::best_in_frame(&dir_all).unwrap_or(dir) };
            // Two independent conditions: verify that their common zero set is singular.
            let ind = factor::independent(model, &fit_pts, &fits);
            let verification = (ind.len() == *codim).then(|| {
                let ds: Vec<SingularityDecl> = ind.iter().map(|f| factor::probe(f.measure)).collect();
                verify(model, &bx, &ds, opts.verify_samples, opts.seed ^ (0xA5A5_0000 + gi as u64), exec)
            });
            unidentified.push(Unidentified {
                locus: summary,
                reason: format!(
                    "codimension {codim}: the singular set is where {codim} independent conditions hold, so no sign-changing scalar factor of the catalog's kinds vanishes exactly on it"
                ),
                conditions: ind.iter().map(|f| describe_measure(&f.measure)).collect(),
                condition_measures: ind.iter().map(|f| f.measure).collect(),
                verification,
                best_direction,
            });
            continue;
        }
        let mut chosen = None;
        let mut rejected = Vec::new();
        for f in &fits {
            let d = factor::probe(f.measure);
            // The fit used up to 64 points: check it on all of them.
            let kins: Vec<_> = pts.iter().map(|p| forward_kinematics(model, &p.q)).collect();
            let (residual, alignment, _) = factor::evaluate(model, &pts, &kins, f.measure);
            if !(residual < factor::FIT_TOL && alignment > 1.0 - factor::ALIGN_TOL) {
                rejected.push(format!("{} (fails on the full group: residual {residual:.1e})", describe_measure(&f.measure)));
                continue;
            }
            let v = verify(model, &bx, std::slice::from_ref(&d), opts.verify_samples, opts.seed ^ (0xA5A5_0000 + gi as u64), exec);
            if v.regular > 0 || v.singular == 0 {
                rejected.push(format!(
                    "{} (vanishes where the arm is regular: {} of {} projections)",
                    describe_measure(&f.measure),
                    v.regular,
                    v.projected
                ));
                continue;
            }
            chosen = Some((f.clone(), residual, alignment, v));
            break;
        }
        match chosen {
            Some((f, residual, alignment, verification)) => {
                let mut alternatives: Vec<String> = Vec::new();
                for a in fits.iter().filter(|o| o.measure != f.measure).map(|o| describe_measure(&o.measure)).chain(rejected) {
                    if !alternatives.contains(&a) && alternatives.len() < 4 {
                        alternatives.push(a);
                    }
                }
                let decl = factor::probe(f.measure);
                let report = FactorReport {
                    description: describe_measure(&f.measure),
                    residual,
                    alignment,
                    scale_rule: f.scale_rule.clone(),
                    alternatives,
                    verification,
                };
                found.push((decl, summary, report, pts, dir_pts));
            }
            None => unidentified.push(Unidentified {
                locus: summary,
                reason: if fits.is_empty() {
                    "no factor of the catalog's kinds vanishes on every point of the locus".into()
                } else {
                    format!("every fitted factor failed verification: {}", rejected.join("; "))
                },
                conditions: Vec::new(),
                condition_measures: Vec::new(),
                verification: None,
                best_direction: {
                    let (dir, dir_all) = direction::choose(model, &dir_pts, None, false);
                    if dir.is_exact() {
                        dir
                    } else {
                        direction::best_in_frame(&dir_all).unwrap_or(dir)
                    }
                },
            }),
        }
        if found.len() == MAX_SINGULARITIES {
            break;
        }
    }

    let mut singularities = Vec::new();
    for (gi, (probe_decl, locus, factor_report, pts, dir_pts)) in found.into_iter().enumerate() {
        singularities.push(identify(model, &bx, opts, typical_sigma, gi, probe_decl, locus, factor_report, &pts, &dir_pts, exec));
    }
    singularities.sort_by_key(|f| {
        let j = &f.locus.joints;
        (j.last().copied().unwrap_or(0), j.len(), j.first().copied().unwrap_or(0))
    });
    name_all(&mut singularities, model.dof());
    for (name, t) in &opts.thresholds {
        match singularities.iter_mut().find(|f| &f.decl.name == name) {
            Some(f) => {
                f.decl.threshold = *t;
                f.threshold.value = *t;
                f.threshold.overridden = true;
            }
            None => {
                return Err(DiscoverError::UnknownName {
                    name: name.clone(),
                    found: singularities.iter().map(|f| f.decl.name.as_str()).collect::<Vec<_>>().join(", "),
                })
            }
        }
    }
    let decls: Vec<SingularityDecl> = singularities.iter().map(|f| f.decl.clone()).collect();
    let explained_here = good.iter().filter(|p| decls.iter().any(|d| explains(model, &factor::probe(d.measure), &p.q))).count();
    let coverage = coverage(model, &bx, opts, &decls, exec);
    Ok(Discovery {
        robot: model.name().to_string(),
        dof: model.dof(),
        task_rows: model.task_axes().count(),
        control_point: model.control_point().name.clone(),
        options: opts.clone(),
        converged: all.len(),
        intersections,
        unexplained: good.len() - explained_here,
        typical_sigma,
        singularities,
        unidentified,
        coverage,
    })
}

/// Projects `count` fresh samples (from `seed`) onto the common zero set of the factors `d`
/// and classifies `σ_min` there.
fn verify(model: &Model, bx: &SampleBox, d: &[SingularityDecl], count: usize, seed: u64, exec: &impl Executor) -> Verification {
    let mut rng = SplitMix64::new(seed);
    let qs: Vec<JVec> = (0..count).map(|_| bx.sample(&mut rng)).collect();
    let res = exec.map(Stage::Verify, &qs, &|q: &JVec| {
        let p = factor::project(model, d, q)?;
        let p = bx.wrap(&p)?;
        let m = measures(model, &forward_kinematics(model, &p));
        Some(m.sigma_min / m.svd.sigma[0])
    });
    let mut v = Verification { tried: count, projected: 0, singular: 0, regular: 0, max_relative_sigma: 0.0 };
    for r in res.into_iter().flatten() {
        v.projected += 1;
        if r < 1e-9 {
            v.singular += 1;
            v.max_relative_sigma = v.max_relative_sigma.max(r);
        } else if r > 1e-5 {
            v.regular += 1;
        }
    }
    v
}

/// Type, lost direction, scale, threshold, associated joint and boundary flag of a verified
/// factor, in that order: the type test needs only the factor; a type II direction must be one
/// the null motion turns; the scale depends on whether the direction is a rotation; the
/// threshold is in the units of the scaled factor.
#[allow(clippy::too_many_arguments)]
fn identify(
    model: &Model,
    bx: &SampleBox,
    opts: &DiscoverOptions,
    typical_sigma: f64,
    gi: usize,
    probe_decl: SingularityDecl,
    mut locus: LocusSummary,
    mut factor_report: FactorReport,
    pts: &[LocusPoint],
    clean_pts: &[LocusPoint],
    exec: &impl Executor,
) -> Found {
    let support = locus.joints.iter().fold(0u32, |a, j| a | 1 << j);
    // Type, at points away from other loci (the next singular value at least half the typical
    // σ_min: near another locus the null motion is dominated by that locus' compensation).
    let type_pts = spread(clean_pts, 48);
    let (vi, vii, mut esc, _) = assess::types(model, &probe_decl, &type_pts);
    let kind_found = if vi >= vii { SingularityType::I } else { SingularityType::II };
    // Direction, given the factor and the type.
    let (chosen, candidates) = direction::choose(model, clean_pts, Some(&probe_decl.measure), kind_found == SingularityType::II);
    locus.rotational = direction::is_rotational(&chosen, clean_pts);
    // Scale: an angle for a rotation, a length otherwise.
    let measure = match probe_decl.measure {
        Measure::JointSine { joint, offset, .. } => {
            let (scale, rule) = factor::joint_sine_scale(model, pts, joint, locus.rotational);
            factor_report.scale_rule = rule;
            Measure::JointSine { joint, offset, scale }
        }
        m => m,
    };
    factor_report.description = describe_measure(&measure);
    let probe_decl = SingularityDecl { measure, ..probe_decl };
    // Threshold: where this locus' singular value reaches f σ̄, to first order in the distance
    // from the locus: σ ≈ rate · d and |s| ≈ |∇s| · d, so s0 = f σ̄ |∇s| / rate at each point
    // (points away from other loci), median.
    let target = opts.threshold_fraction * typical_sigma;
    let all_clean: Vec<&LocusPoint> = pts.iter().filter(|p| p.sigma_next >= 0.5 * typical_sigma).collect();
    let mut cross: Vec<f64> = all_clean
        .iter()
        .map(|p| target * measure_gradient(model, &forward_kinematics(model, &p.q), &probe_decl).norm() / p.rate)
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    let range = cross.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
    let rule_value = round3(assess::median(&mut cross));
    let value = if rule_value.is_finite() && rule_value > 0.0 { rule_value } else { 0.1 };
    let threshold = ThresholdReport {
        value,
        rule: format!(
            "s where this locus' singular value rises to {} × the typical σ_min ({:.4}), to first order off the locus (f σ̄ |∇s| / |∇σ|), median over locus points, 3 significant digits",
            opts.threshold_fraction, typical_sigma
        ),
        rule_value,
        crossings: cross.len(),
        range,
        overridden: false,
    };
    let best_in_frame = direction::best_in_frame(&candidates).unwrap_or(chosen);
    let exact = chosen.is_exact();
    let mut decl = SingularityDecl { threshold: value, frame: chosen.frame, direction: chosen.direction, kind: kind_found, ..probe_decl };
    // The turn rates of the chosen direction under the null motions.
    let (_, _, _, mut turn) = assess::types(model, &decl, &type_pts);
    let e_lo = esc.iter().copied().fold(f64::INFINITY, f64::min);
    let e_hi = esc.iter().copied().fold(0.0, f64::max);
    let kind = TypeReport { votes: (vi, vii), escape: (e_lo, assess::median(&mut esc), e_hi), turn: assess::median(&mut turn) };
    // Associated joint.
    let (joint, null_weight, turn_rate) = assess::associated_joint(model, &decl, &type_pts, decl.kind, support);
    decl.associated_joint = joint;
    let rule = match decl.kind {
        SingularityType::II => "type II: among the joints the factor does not depend on whose motion turns the lost direction, the one taking the largest part in the null motion",
        SingularityType::I => "type I: among the joints whose motion changes s or turns the lost direction, the one taking the largest part in the null motion",
    };
    // Boundary.
    let bpts = spread(clean_pts, opts.boundary_points);
    let seeds: Vec<(LocusPoint, u64)> =
        bpts.iter().enumerate().map(|(k, p)| (*p, opts.seed ^ (0xB0B0_0000 + (gi as u64) * 1000 + k as u64))).collect();
    let reach = exec.map(Stage::Boundary, &seeds, &|(p, s): &(LocusPoint, u64)| assess::reach(model, bx, p, *s));
    let mut boundary = BoundaryReport { tested: reach.len(), one_sided: 0, both: 0, neither: 0, outward_elsewhere: 0 };
    for r in &reach {
        match (r.plus, r.minus) {
            (true, true) => boundary.both += 1,
            (false, false) => boundary.neither += 1,
            _ => {
                boundary.one_sided += 1;
                if r.global_plus && r.global_minus {
                    boundary.outward_elsewhere += 1;
                }
            }
        }
    }
    decl.boundary = 2 * boundary.one_sided > boundary.tested;
    Found {
        decl,
        locus,
        factor: factor_report,
        threshold,
        direction: DirectionReport { exact, chosen_min_cos: chosen.min_cos, best_in_frame, candidates },
        kind,
        joint: JointReport { null_weight, turn_rate, rule: rule.into() },
        boundary,
    }
}

/// Names: `wrist` (a joint sine on one of the last three joints of an arm of six or more),
/// `elbow` (another joint sine), `shoulder` (a coordinate), else `singularity`; repeated names
/// get `-2`, `-3`, ….
fn name_all(found: &mut [Found], n: usize) {
    let mut used: Vec<String> = Vec::new();
    for f in found.iter_mut() {
        let base = match f.decl.measure {
            Measure::JointSine { joint, .. } if n >= 6 && joint + 3 >= n => "wrist",
            Measure::JointSine { .. } => "elbow",
            Measure::PointCoordinate { .. } | Measure::LinkPointCoordinate { .. } => "shoulder",
            _ => "singularity",
        };
        let mut name = base.to_string();
        let mut k = 2;
        while used.contains(&name) {
            name = format!("{base}-{k}");
            k += 1;
        }
        used.push(name.clone());
        f.decl.name = name;
    }
}

/// Converges fresh samples (a quarter of `samples`, at least 50, from another seed) and counts
/// the locus points the catalog explains.
fn coverage(model: &Model, bx: &SampleBox, opts: &DiscoverOptions, decls: &[SingularityDecl], exec: &impl Executor) -> Coverage {
    let mut rng = SplitMix64::new(opts.seed ^ 0xC0FF_EE00_0000_0000);
    let count = (opts.samples / 4).max(50);
    let qs: Vec<JVec> = (0..count).map(|_| bx.sample(&mut rng)).collect();
    let conv = exec.map(Stage::Coverage, &qs, &|q: &JVec| converge(model, bx, q, opts.iterations));
    let pts: Vec<LocusPoint> = conv.iter().filter_map(|c| c.point).filter(|p| !p.is_intersection()).collect();
    let explained = pts.iter().filter(|p| decls.iter().any(|d| explains(model, d, &p.q))).count();
    let max_relative_sigma = pts
        .iter()
        .map(|p| {
            let m = measures(model, &forward_kinematics(model, &p.q));
            m.sigma_min / m.svd.sigma[0]
        })
        .fold(0.0, f64::max);
    Coverage { samples: count, points: pts.len(), explained, max_relative_sigma }
}

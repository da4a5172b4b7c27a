//! Monte-Carlo robustness campaigns: the same scenario run under seeded random perturbations of
//! the plant and the sensors, per controller, with order statistics of the run metrics.
//!
//! # The perturbation class
//!
//! Each run draws, independently and uniformly within the [`Ranges`] (the `[campaign]` table of
//! a scenario overrides any of them):
//!
//! | perturbation | default range |
//! |---|---|
//! | encoder noise `σ_q`, `σ_q̇` | `[0, 1e-4]` rad, `[0, 1e-3]` rad/s |
//! | delay | `0 ..= 2` control ticks |
//! | link masses, inertias (one factor each) | `× [0.8, 1.2]` |
//! | centre-of-mass offset (every link) | a vector of length `≤ 0.01` m, uniform direction |
//! | extra viscous friction, joint `i` | `[0, 0.01 τ_max,i]` N·m·s/rad (`[0, 0.2]` without a torque limit) |
//! | Coulomb friction, joint `i` | `[0, 0.02 τ_max,i]` N·m (`[0, 0.4]` without a torque limit) |
//!
//! The scenario's own `[plant]` values are the starting point; the draws replace them. Run `k` of
//! a campaign with seed `s` uses the stream [`run_seed`]`(s, k)`, so the result does not depend
//! on how the runs are scheduled.

use crate::run::{simulate, SimError, Summary};
use crate::scenario::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use sroc::model::Model;

/// The `[campaign]` table of a scenario: the ranges the perturbations are drawn from.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ranges {
    /// Largest `σ_q` (rad).
    pub noise_q: f64,
    /// Largest `σ_q̇` (rad/s).
    pub noise_qd: f64,
    /// Largest delay (control ticks).
    pub delay_ticks: usize,
    /// Mass factor range `[lo, hi]`.
    pub mass_scale: [f64; 2],
    /// Inertia factor range `[lo, hi]`.
    pub inertia_scale: [f64; 2],
    /// Largest centre-of-mass offset (m).
    pub com_offset: f64,
    /// Largest extra viscous friction as a fraction of the torque limit (s/rad).
    pub viscous_fraction: f64,
    /// Largest Coulomb friction as a fraction of the torque limit.
    pub coulomb_fraction: f64,
}

impl Default for Ranges {
    fn default() -> Self {
        Ranges {
            noise_q: 1e-4,
            noise_qd: 1e-3,
            delay_ticks: 2,
            mass_scale: [0.8, 1.2],
            inertia_scale: [0.8, 1.2],
            com_offset: 0.01,
            viscous_fraction: 0.01,
            coulomb_fraction: 0.02,
        }
    }
}

/// Friction ranges for a joint without a torque limit (N·m·s/rad, N·m).
const UNLIMITED_VISCOUS: f64 = 0.2;
const UNLIMITED_COULOMB: f64 = 0.4;

impl Ranges {
    /// Every range finite, non-negative and ordered; `key` names the offending one
    /// (`campaign.<field>`).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, m: String| Err((format!("campaign.{k}"), m));
        for (k, v) in [
            ("noise_q", self.noise_q),
            ("noise_qd", self.noise_qd),
            ("com_offset", self.com_offset),
            ("viscous_fraction", self.viscous_fraction),
            ("coulomb_fraction", self.coulomb_fraction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, format!("a finite value ≥ 0, got {v}"));
            }
        }
        for (k, [lo, hi]) in [("mass_scale", self.mass_scale), ("inertia_scale", self.inertia_scale)] {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return bad(k, format!("[lo, hi] with 0 < lo ≤ hi, got [{lo}, {hi}]"));
            }
        }
        if self.delay_ticks > crate::run::MAX_DELAY_TICKS {
            return bad("delay_ticks", format!("at most {} ticks, got {}", crate::run::MAX_DELAY_TICKS, self.delay_ticks));
        }
        Ok(())
    }
}

/// One run's draw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Draw {
    /// `σ_q` (rad).
    pub noise_q: f64,
    /// `σ_q̇` (rad/s).
    pub noise_qd: f64,
    /// Delay (ticks).
    pub delay_ticks: usize,
    /// Mass factor.
    pub mass_scale: f64,
    /// Inertia factor.
    pub inertia_scale: f64,
    /// COM offset (m, link frames).
    pub com_offset: [f64; 3],
    /// Extra viscous friction per joint (N·m·s/rad).
    pub extra_viscous: Vec<f64>,
    /// Coulomb friction per joint (N·m).
    pub coulomb: Vec<f64>,
    /// Seed of the sensor noise.
    pub noise_seed: u64,
}

/// The seed of run `k` of a campaign seeded `seed` (splitmix64 of both).
pub fn run_seed(seed: u64, k: usize) -> u64 {
    let mut z = seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xorshift64* stream, uniform in `[0, 1)`.
struct Stream(u64);

impl Stream {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Draws run `k`'s perturbation for `model` (the controller's model: its torque limits scale
/// the friction ranges).
pub fn draw(ranges: &Ranges, model: &Model, seed: u64, k: usize) -> Draw {
    let mut r = Stream(run_seed(seed, k) | 1);
    let noise_q = r.between(0.0, ranges.noise_q);
    let noise_qd = r.between(0.0, ranges.noise_qd);
    let delay_ticks = ((r.uniform() * (ranges.delay_ticks + 1) as f64) as usize).min(ranges.delay_ticks);
    let mass_scale = r.between(ranges.mass_scale[0], ranges.mass_scale[1]);
    let inertia_scale = r.between(ranges.inertia_scale[0], ranges.inertia_scale[1]);
    // Uniform direction (normalised Gaussian by Box–Muller), uniform length.
    let mut g = [0.0; 3];
    for x in g.iter_mut() {
        let (u, v) = (r.uniform().max(1e-300), r.uniform());
        *x = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
    }
    let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-300);
    let len = r.between(0.0, ranges.com_offset);
    let com_offset = [g[0] / norm * len, g[1] / norm * len, g[2] / norm * len];
    let (mut extra_viscous, mut coulomb) = (Vec::new(), Vec::new());
    for j in model.joints() {
        let t = j.limits.torque;
        let (vmax, cmax) =
            if t.is_finite() { (ranges.viscous_fraction * t, ranges.coulomb_fraction * t) } else { (UNLIMITED_VISCOUS, UNLIMITED_COULOMB) };
        extra_viscous.push(r.between(0.0, vmax));
        coulomb.push(r.between(0.0, cmax));
    }
    let noise_seed = run_seed(seed ^ 0x5EED, k).max(1);
    Draw { noise_q, noise_qd, delay_ticks, mass_scale, inertia_scale, com_offset, extra_viscous, coulomb, noise_seed }
}

/// What a campaign run is: a controller of the registry, optionally with its null motion off.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Variant {
    /// Registered controller name.
    pub controller: String,
    /// Run with `null_motion = "off"` (the comparison the paper makes).
    pub null_off: bool,
}

impl Variant {
    /// `controller`, or `controller (null off)`.
    pub fn label(&self) -> String {
        if self.null_off {
            format!("{} (null off)", self.controller)
        } else {
            self.controller.clone()
        }
    }
}

/// The metrics of one run that a campaign keeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Diverged.
    pub diverged: bool,
    /// Any tick saturated.
    pub saturated: bool,
    /// Peak orientation error (rad).
    pub peak_orientation_rad: f64,
    /// Peak position error (m).
    pub peak_position_m: f64,
    /// Orientation error at the region exit (rad; 0 if it never left a region).
    pub exit_orientation_rad: f64,
    /// Peak angular acceleration in the 100 ms after a region exit (rad/s²; 0 if none).
    pub exit_spike_rad_s2: f64,
    /// Ticks at which some joint was outside its position limits ([`Summary::joint_limit_violations`]).
    pub limit_violations: usize,
    /// Largest distance of a joint outside its position limits (rad or m; 0 if none was).
    pub max_limit_excess_rad: f64,
    /// Largest `|q̇ᵢ| / q̇_max,i` ([`Summary::max_speed_ratio`]; 0 without velocity limits).
    pub max_speed_ratio: f64,
    /// Largest joint displacement during the final hold (rad; `None` without one).
    pub hold_drift_rad: Option<f64>,
}

impl From<&Summary> for RunMetrics {
    fn from(s: &Summary) -> Self {
        RunMetrics {
            diverged: s.diverged,
            saturated: s.saturated_fraction > 0.0,
            peak_orientation_rad: s.max_orientation_error_rad,
            peak_position_m: s.max_position_error_m,
            exit_orientation_rad: s.exit_error_rad.unwrap_or(0.0),
            exit_spike_rad_s2: s.exit_peak_angular_accel_rad_s2.unwrap_or(0.0),
            limit_violations: s.joint_limit_violations,
            max_limit_excess_rad: s.max_limit_excess_rad,
            max_speed_ratio: s.max_speed_ratio,
            hold_drift_rad: s.hold_drift_rad,
        }
    }
}

/// Why a campaign run could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The scenario (or the perturbed copy) is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The simulation refused its settings.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// The scenario with run `draw` applied to its `[plant]`.
pub fn perturbed(scenario: &Scenario, d: &Draw) -> Scenario {
    let mut s = scenario.clone();
    s.plant.noise_q = d.noise_q;
    s.plant.noise_qd = d.noise_qd;
    s.plant.delay_ticks = d.delay_ticks;
    s.plant.mass_scale = d.mass_scale;
    s.plant.inertia_scale = d.inertia_scale;
    s.plant.com_offset = d.com_offset;
    s.plant.extra_viscous = d.extra_viscous.clone();
    s.plant.coulomb = d.coulomb.clone();
    s.plant.seed = d.noise_seed;
    s
}

/// Runs one variant of the scenario (already perturbed, or nominal) and returns its metrics.
pub fn run_variant(scenario: &Scenario, v: &Variant) -> Result<RunMetrics, CampaignError> {
    let mut s = scenario.clone();
    if v.null_off {
        s.controller.null_motion = Some("off".into());
    }
    let mut sim = s.build(Some(&v.controller))?;
    let (_, summary) = simulate(&mut sim)?;
    Ok(RunMetrics::from(&summary))
}

/// Median, 95th percentile and maximum of a sample (nearest-rank; zeros for an empty one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
    /// The run with the maximum, numbered from 1 in the order of the draws (the first of equal
    /// maxima; `None` without a finite value): `sroc campaign --replay N` re-runs it with full
    /// outputs.
    pub worst_run: Option<usize>,
}

impl Stats {
    /// Of the finite values in `v`, given in the order of the runs (a run without a value:
    /// a non-finite entry, skipped).
    ///
    /// ```
    /// use sroc_sim::campaign::Stats;
    /// let s = Stats::of(&[3.0, f64::NAN, 7.0, 1.0, 7.0]);
    /// assert_eq!((s.median, s.max, s.worst_run), (3.0, 7.0, Some(3)));
    /// assert_eq!(Stats::of(&[f64::NAN]).worst_run, None);
    /// ```
    pub fn of(v: &[f64]) -> Stats {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if s.is_empty() {
            return Stats { median: 0.0, p95: 0.0, max: 0.0, worst_run: None };
        }
        s.sort_by(f64::total_cmp);
        let rank = |p: f64| s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
        let max = s[s.len() - 1];
        let worst_run = v.iter().position(|&x| x == max).map(|k| k + 1);
        Stats { median: rank(0.5), p95: rank(0.95), max, worst_run }
    }
}

/// The campaign's figures for one variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantReport {
    /// Runs.
    pub runs: usize,
    /// Runs that diverged.
    pub divergences: usize,
    /// Runs with any saturated tick.
    pub saturated_runs: usize,
    /// Peak orientation error (deg).
    pub peak_orientation_deg: Stats,
    /// Peak position error (mm).
    pub peak_position_mm: Stats,
    /// Orientation error at the region exit (deg).
    pub exit_orientation_deg: Stats,
    /// Peak angular acceleration after the exit (rad/s²).
    pub exit_spike_rad_s2: Stats,
    /// Runs with a joint outside its position limits at some tick.
    pub limit_violation_runs: usize,
    /// Largest distance outside a position limit, per run (rad or m).
    pub max_limit_excess_rad: Stats,
    /// Largest `|q̇ᵢ| / q̇_max,i`, per run (above 1: a velocity limit exceeded).
    pub max_speed_ratio: Stats,
    /// Largest joint displacement during the final hold, over the runs that have one (rad;
    /// `None` if none has).
    pub hold_drift_rad: Option<Stats>,
    /// For a variant with null motion: the share of runs in which the same run with the null
    /// motion off had a smaller peak orientation error.
    pub null_off_better_share: Option<f64>,
}

/// Summarises the runs of one variant (`null_off`: the same runs with null motion off, when
/// compared).
pub fn report(runs: &[RunMetrics], null_off: Option<&[RunMetrics]>) -> VariantReport {
    let col = |f: &dyn Fn(&RunMetrics) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    let deg = 180.0 / std::f64::consts::PI;
    VariantReport {
        runs: runs.len(),
        divergences: runs.iter().filter(|r| r.diverged).count(),
        saturated_runs: runs.iter().filter(|r| r.saturated).count(),
        peak_orientation_deg: Stats::of(&col(&|r| r.peak_orientation_rad * deg)),
        peak_position_mm: Stats::of(&col(&|r| r.peak_position_m * 1e3)),
        exit_orientation_deg: Stats::of(&col(&|r| r.exit_orientation_rad * deg)),
        exit_spike_rad_s2: Stats::of(&col(&|r| r.exit_spike_rad_s2)),
        limit_violation_runs: runs.iter().filter(|r| r.limit_violations > 0).count(),
        max_limit_excess_rad: Stats::of(&col(&|r| r.max_limit_excess_rad)),
        max_speed_ratio: Stats::of(&col(&|r| r.max_speed_ratio)),
        hold_drift_rad: runs.iter().any(|r| r.hold_drift_rad.is_some()).then(|| Stats::of(&col(&|r| r.hold_drift_rad.unwrap_or(f64::NAN)))),
        null_off_better_share: null_off.map(|off| {
            let better = runs.iter().zip(off).filter(|(on, off)| off.peak_orientation_rad < on.peak_orientation_rad).count();
            better as f64 / runs.len().max(1) as f64
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_deterministic_and_within_the_ranges() {
        let m = sroc::model::robots::puma560();
        let r = Ranges::default();
        for k in 0..200 {
            let d = draw(&r, &m, 7, k);
            assert_eq!(d, draw(&r, &m, 7, k));
            assert!(d.noise_q <= r.noise_q && d.noise_qd <= r.noise_qd && d.delay_ticks <= 2);
            assert!((0.8..=1.2).contains(&d.mass_scale) && (0.8..=1.2).contains(&d.inertia_scale));
            let len = d.com_offset.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(len <= 0.01 + 1e-15);
            for (i, j) in m.joints().iter().enumerate() {
                assert!(d.coulomb[i] <= 0.02 * j.limits.torque && d.extra_viscous[i] <= 0.01 * j.limits.torque);
            }
        }
        // Every delay value occurs.
        let delays: std::collections::BTreeSet<usize> = (0..200).map(|k| draw(&r, &m, 7, k).delay_ticks).collect();
        assert_eq!(delays.into_iter().collect::<Vec<_>>(), vec![0, 1, 2]);
        assert_ne!(draw(&r, &m, 7, 0), draw(&r, &m, 8, 0));
    }

    #[test]
    fn stats_use_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Stats::of(&v);
        assert_eq!((s.median, s.p95, s.max), (50.0, 95.0, 100.0));
        assert_eq!(Stats::of(&[f64::NAN, 2.0]).max, 2.0);
    }

    #[test]
    fn reports_count_limit_violations_speed_and_drift_per_run() {
        let run = |ticks: usize, excess: f64, speed: f64, drift: Option<f64>| RunMetrics {
            diverged: false,
            saturated: false,
            peak_orientation_rad: 0.0,
            peak_position_m: 0.0,
            exit_orientation_rad: 0.0,
            exit_spike_rad_s2: 0.0,
            limit_violations: ticks,
            max_limit_excess_rad: excess,
            max_speed_ratio: speed,
            hold_drift_rad: drift,
        };
        let runs = [run(0, 0.0, 0.5, Some(1e-6)), run(12, 0.003, 1.2, None), run(1, 1e-4, 0.7, Some(3e-6))];
        let r = report(&runs, None);
        assert_eq!(r.limit_violation_runs, 2);
        assert_eq!((r.max_limit_excess_rad.median, r.max_limit_excess_rad.max), (1e-4, 0.003));
        assert_eq!((r.max_speed_ratio.median, r.max_speed_ratio.max), (0.7, 1.2));
        // The drift over the two runs that hold (nearest rank: the median of two is the first).
        let d = r.hold_drift_rad.unwrap();
        assert_eq!((d.median, d.max), (1e-6, 3e-6));
        assert_eq!(report(&runs[1..2], None).hold_drift_rad, None);
    }
}

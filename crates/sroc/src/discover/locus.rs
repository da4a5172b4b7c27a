//! Sampling the configuration space and converging onto the singular locus; the local geometry
//! of the locus at a point (lost direction, null motions, normal space, the joints it depends
//! on).

use crate::kinematics::forward_kinematics;
use crate::linalg::svd;
use crate::model::{JointKind, Model};
use crate::singularity::{measures, singular_value_gradient};
use crate::spatial::{JVec, Jac, Vec6, MAX_DOF};
use std::f64::consts::{PI, TAU};

/// SplitMix64 (Steele, Lea & Flood 2014): a small, fast, seedable generator, so that a
/// discovery is reproducible from its seed without a dependency.
///
/// ```
/// let mut a = sroc::discover::SplitMix64::new(7);
/// let mut b = sroc::discover::SplitMix64::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.uniform();
/// assert!((0.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)` (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The region of joint space that is sampled: per joint an interval `[lo, hi]`. A revolute
/// joint whose limits span a full turn (or that has none) is *periodic*: sampled over one turn
/// (`[−π, π)` when the limits contain it, else from the lower limit), and a configuration is
/// wrapped into that turn; other joints are sampled within their limits (a prismatic joint
/// without limits over `[−1, 1]` m) and a configuration outside the limits is rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleBox {
    n: usize,
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
    periodic: [bool; MAX_DOF],
    bounded: [bool; MAX_DOF],
}

impl SampleBox {
    /// The box of a model, from its joint limits.
    pub fn of(model: &Model) -> SampleBox {
        let n = model.dof();
        let mut b = SampleBox { n, lo: [0.0; MAX_DOF], hi: [0.0; MAX_DOF], periodic: [false; MAX_DOF], bounded: [false; MAX_DOF] };
        for (i, j) in model.joints().iter().enumerate() {
            let (l, u) = (j.limits.lower, j.limits.upper);
            let finite = l.is_finite() && u.is_finite();
            match j.kind {
                JointKind::Revolute if !finite || u - l >= TAU - 1e-9 => {
                    let lo = if !finite || (l <= -PI && u >= PI) { -PI } else { l };
                    b.lo[i] = lo;
                    b.hi[i] = lo + TAU;
                    b.periodic[i] = true;
                }
                _ if finite => {
                    b.lo[i] = l;
                    b.hi[i] = u;
                    b.bounded[i] = true;
                }
                JointKind::Revolute => {
                    // One-sided limits: one turn from the finite end.
                    let lo = if l.is_finite() { l } else { u - TAU };
                    b.lo[i] = lo;
                    b.hi[i] = lo + TAU;
                    b.bounded[i] = true;
                }
                JointKind::Prismatic => {
                    b.lo[i] = if l.is_finite() { l } else { (u - 2.0).min(-1.0) };
                    b.hi[i] = if u.is_finite() { u } else { b.lo[i] + 2.0 };
                }
            }
        }
        b
    }
    /// A uniform sample of the box.
    pub fn sample(&self, rng: &mut SplitMix64) -> JVec {
        let mut q = JVec::zeros();
        for i in 0..self.n {
            q[i] = self.lo[i] + (self.hi[i] - self.lo[i]) * rng.uniform();
        }
        q
    }
    /// `q` with its periodic joints wrapped into the box, or `None` if a bounded joint is
    /// outside its limits (by more than `1e-9`).
    pub fn wrap(&self, q: &JVec) -> Option<JVec> {
        let mut out = *q;
        for i in 0..self.n {
            if self.periodic[i] {
                out[i] = self.lo[i] + (q[i] - self.lo[i]).rem_euclid(TAU);
            } else if self.bounded[i] && !(q[i] >= self.lo[i] - 1e-9 && q[i] <= self.hi[i] + 1e-9) {
                return None;
            }
        }
        Some(out)
    }
    /// Whether joint `i` is periodic (sampled over one full turn).
    pub fn periodic(&self, i: usize) -> bool {
        self.periodic[i]
    }
}

/// A configuration on the singular locus (`σ_min(J_t) = 0`) and the locus' local geometry there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocusPoint {
    /// The configuration (wrapped into the [`SampleBox`]).
    pub q: JVec,
    /// The lost task direction `u` (left singular vector of `σ_min`), base frame, unit
    /// `[v; ω]` with zeros outside the task rows.
    pub lost: Vec6,
    /// Null motions: an orthonormal basis of `ker J_t` (first `null_count`).
    pub null: [JVec; MAX_DOF],
    /// Dimension of `ker J_t` (`n − m + 1` at a rank loss of one).
    pub null_count: usize,
    /// Orthonormal basis of the locus' normal space in joint space (first `min(codim, 2)`).
    pub normal: [JVec; 2],
    /// Codimension of the locus (1: a hypersurface, as for a square Jacobian; 2 is generic for
    /// `m = n − 1`).
    pub codim: usize,
    /// Bit `j` set: the locus depends on joint `j` (the normal space has a component there).
    pub support: u32,
    /// The next-smallest singular value (small: two loci meet here).
    pub sigma_next: f64,
    /// The largest singular value.
    pub sigma_max: f64,
    /// How fast `σ_min` grows leaving the locus along its normal: the largest singular value of
    /// `N` (for a hypersurface `|∇σ_min|`, per rad of joint motion).
    pub rate: f64,
}

impl LocusPoint {
    /// Whether two loci meet here (the next-smallest singular value is below `1e-3 σ_max`): the
    /// local analysis is not trusted there.
    pub fn is_intersection(&self) -> bool {
        self.sigma_next < 1e-3 * self.sigma_max
    }
    /// The joints (0-based) the locus depends on.
    pub fn joints(&self) -> Vec<usize> {
        (0..MAX_DOF).filter(|j| self.support & (1 << j) != 0).collect()
    }
    /// `‖P_N e_j‖`: how much joint `j` takes part in the null motions (the norm of the
    /// projection of the unit joint vector onto `ker J_t`).
    pub fn null_weight(&self, j: usize) -> f64 {
        self.null[..self.null_count].iter().map(|v| v[j] * v[j]).sum::<f64>().sqrt()
    }
}

/// Outcome of [`converge`] from one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converged {
    /// `σ_min` at the sample (before any step): the typical value is the median of these.
    pub start_sigma: f64,
    /// The locus point reached, if the iteration converged inside the box.
    pub point: Option<LocusPoint>,
}

/// Index of `σ_min` among the singular values: `min(m, n) − 1`.
fn min_index(m: usize, n: usize) -> usize {
    m.min(n) - 1
}

/// Converges from `q0` onto the singular locus by Newton's method on the smallest singular
/// value: `q ← q − σ_min ∇σ_min / |∇σ_min|²` for a square Jacobian (the analytic gradient
/// [`singular_value_gradient`]), generally the Gauss–Newton step `δq = −N⁺ [σ_min, 0, …]ᵀ` with
/// the rows `N_r = uᵀ (∂J/∂q) v_r` over the singular vector of `σ_min` and the null motions
/// (at most 0.25 rad per joint per step); converged when `σ_min ≤ 1e-13 σ_max`. Returns the
/// point with its local analysis ([`analyse`]).
///
/// ```
/// use sroc::discover::{converge, SampleBox, SplitMix64};
/// let p = sroc::model::robots::puma560();
/// let b = SampleBox::of(&p);
/// let mut rng = SplitMix64::new(3);
/// let c = converge(&p, &b, &b.sample(&mut rng), 60);
/// let pt = c.point.expect("converges");
/// let m = sroc::singularity::measures(&p, &sroc::kinematics::forward_kinematics(&p, &pt.q));
/// assert!(m.sigma_min < 1e-12 && pt.codim == 1);
/// ```
pub fn converge(model: &Model, bx: &SampleBox, q0: &JVec, iterations: usize) -> Converged {
    let n = model.dof();
    let mut q = *q0;
    let mut start_sigma = f64::NAN;
    let mut done = false;
    for it in 0..iterations {
        let kin = forward_kinematics(model, &q);
        let ms = measures(model, &kin);
        let k = min_index(ms.task.m, n);
        let sigma = ms.svd.sigma[k];
        if it == 0 {
            start_sigma = sigma;
        }
        if sigma <= 1e-13 * ms.svd.sigma[0] {
            done = true;
            break;
        }
        let u = ms.task.unpack(&ms.svd.u.column(k).into_owned());
        // Gauss–Newton on the reduced matrix uᵀ J [v_k … v_{n−1}] = [σ, 0, …]: its derivative
        // rows N_r = uᵀ (∂J/∂q) v_r; the minimum-norm step with N δq = −[σ, 0, …] lands on the
        // locus to first order, whatever its codimension (for a square Jacobian this is the
        // Newton step −σ ∇σ/|∇σ|²).
        let rows = (n - k).min(3);
        let mut nm = Jac::zeros();
        for r in 0..rows {
            let g = singular_value_gradient(model, &kin, &u, &ms.svd.v.column(k + r).into_owned());
            for c in 0..n {
                nm[(r, c)] = g[c];
            }
        }
        let ns = svd(&nm, rows, n);
        if !(ns.sigma[0] > 1e-12) {
            break;
        }
        // δq = −N⁺ [σ, 0, …]ᵀ = −Σ_c v_c (u_cᵀ e_0 σ) / σ_c.
        let mut step = JVec::zeros();
        for c in 0..rows.min(n) {
            if ns.sigma[c] > 1e-9 * ns.sigma[0] {
                step -= ns.v.column(c) * (ns.u[(0, c)] * sigma / ns.sigma[c]);
            }
        }
        let big = step.amax();
        if big > 0.25 {
            step *= 0.25 / big;
        }
        q += step;
        if !q.iter().all(|x| x.is_finite()) {
            break;
        }
    }
    let point = if done { bx.wrap(&q).and_then(|q| analyse(model, &q)) } else { None };
    Converged { start_sigma, point }
}

/// The local geometry at a configuration `q` on the locus: with `J_t = U Σ Vᵀ`, the lost
/// direction `u = U e_k` (`k = min(m, n) − 1`), the null motions (the columns of `V` from `k`),
/// and the normal space of the locus: to first order `σ_min(q + δq) = |N δq|` with the rows
/// `N_r = uᵀ (∂J/∂q) v_r` over the null motions `v_r` (the singular-value gradient of each),
/// so the normal space is the row space of `N` and its rank the codimension. `None` if `N`
/// vanishes (a degenerate point).
pub fn analyse(model: &Model, q: &JVec) -> Option<LocusPoint> {
    let n = model.dof();
    let kin = forward_kinematics(model, q);
    let ms = measures(model, &kin);
    let m = ms.task.m;
    let k = min_index(m, n);
    let lost = ms.task.unpack(&ms.svd.u.column(k).into_owned());
    let mut null = [JVec::zeros(); MAX_DOF];
    let null_count = n - k;
    for (r, c) in (k..n).enumerate() {
        null[r] = ms.svd.v.column(c).into_owned();
    }
    let mut nm = Jac::zeros();
    for r in 0..null_count.min(6) {
        let g = singular_value_gradient(model, &kin, &lost, &null[r]);
        for c in 0..n {
            nm[(r, c)] = g[c];
        }
    }
    let rows = null_count.min(6);
    let s = svd(&nm, rows, n);
    if !(s.sigma[0] > 1e-12) {
        return None;
    }
    let mut normal = [JVec::zeros(); 2];
    let mut codim = 0;
    for c in 0..rows.min(n) {
        if s.sigma[c] > 1e-6 * s.sigma[0] {
            if codim < 2 {
                normal[codim] = s.v.column(c).into_owned();
            }
            codim += 1;
        }
    }
    let mut support = 0u32;
    let stored = codim.min(2);
    let basis = &normal[..stored];
    let scale = basis.iter().map(|v| v.amax()).fold(0.0, f64::max);
    for j in 0..n {
        let w: f64 = basis.iter().map(|v| v[j] * v[j]).sum::<f64>().sqrt();
        if w > 1e-7 * scale {
            support |= 1 << j;
        }
    }
    Some(LocusPoint {
        q: *q,
        lost,
        null,
        null_count,
        normal,
        codim,
        support,
        sigma_next: if k > 0 { ms.svd.sigma[k - 1] } else { f64::INFINITY },
        sigma_max: ms.svd.sigma[0],
        rate: s.sigma[0],
    })
}

//! Singularity identification (paper §2 and §4; `docs/algorithm.md` §1).
//!
//! * Generic measures of the task Jacobian `J_t` (the rows of [`crate::model::TaskAxes`]):
//!   `s(q) = det J_t` (`m = n`) or `det(J_t J_tᵀ)` (`m < n`), Yoshikawa manipulability
//!   `w = √det(J_t J_tᵀ)`, smallest singular value, condition number, and the SVD
//!   `J_t = U Σ Vᵀ` with the degenerate task directions (columns of `U` whose `σ < tol`) and the
//!   joint motions that produce no task motion (columns of `V`): [`measures`].
//! * The robot's declared catalog ([`crate::model::catalog`]): each factor `s_k(q)`, its region
//!   `|s_k| ≤ s0_k`, and its lost direction in the base frame: [`region_state`].
//! * Type classification by a numerical test: [`classify`].
//!
//! Everything here is allocation-free.

use crate::kinematics::{forward_kinematics, jacobian, Expressed, Kinematics, Point};
use crate::linalg::{left_singular, smallest_left_singular_3, svd, Svd};
use crate::model::{FrameId, JointKind, LostDirection, Measure, Model, SingularityDecl, SingularityType, MAX_SINGULARITIES};
use crate::spatial::{twist_rotation, JVec, Jac, Vec3, Vec6, MAX_DOF};

/// The task Jacobian: the model's controlled rows of the control-point Jacobian (base frame),
/// packed into the first `m` rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskJacobian {
    /// Number of task rows `m`.
    pub m: usize,
    /// Which of the six `[v; ω]` rows each packed row is.
    pub rows: [usize; 6],
    /// The packed `m × n` matrix (rows `≥ m` zero).
    pub j: Jac,
    /// The full 6-row Jacobian, base frame.
    pub full: Jac,
}

/// Packs the task rows of the control-point Jacobian.
pub fn task_jacobian(model: &Model, kin: &Kinematics) -> TaskJacobian {
    let mut t = TaskJacobian { m: 0, rows: [0; 6], j: Jac::zeros(), full: Jac::zeros() };
    task_jacobian_into(model, kin, &mut t);
    t
}

/// [`task_jacobian`] written into `out` (no 800-byte value returned through the stack: the
/// controllers keep one as their workspace). With all six rows controlled, `J_t = J`.
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::robots, singularity::*};
/// let p = robots::puma560();
/// let kin = forward_kinematics(&p, &p.pose("qn").unwrap());
/// let mut t = task_jacobian(&p, &kin);
/// t.j.fill(7.0);
/// task_jacobian_into(&p, &kin, &mut t);
/// assert_eq!(t, task_jacobian(&p, &kin));
/// ```
pub fn task_jacobian_into(model: &Model, kin: &Kinematics, t: &mut TaskJacobian) {
    t.full = jacobian(model, kin, &Point::control_point(model), Expressed::Base);
    let axes = &model.task_axes().0;
    if axes.iter().all(|&a| a) {
        t.m = 6;
        t.rows = [0, 1, 2, 3, 4, 5];
        t.j = t.full;
        return;
    }
    t.m = 0;
    t.rows = [0; 6];
    t.j.fill(0.0);
    for (r, _) in axes.iter().enumerate().filter(|(_, &a)| a) {
        t.rows[t.m] = r;
        for c in 0..MAX_DOF {
            t.j[(t.m, c)] = t.full[(r, c)];
        }
        t.m += 1;
    }
}

impl TaskJacobian {
    /// A base-frame `[v; ω]` vector packed to the task rows (first `m` entries; zero past them).
    pub fn pack(&self, v: &Vec6) -> Vec6 {
        let mut out = Vec6::zeros();
        for k in 0..self.m {
            out[k] = v[self.rows[k]];
        }
        out
    }
    /// Embeds a packed task-space vector (first `m` entries) back into `[v; ω]` coordinates.
    pub fn unpack(&self, x: &Vec6) -> Vec6 {
        let mut out = Vec6::zeros();
        for k in 0..self.m {
            out[self.rows[k]] = x[k];
        }
        out
    }
}

/// Generic singularity measures of the task Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// `s(q) = det J_t` if `m = n`, else `det(J_t J_tᵀ)` (paper eq. 1–2).
    pub s: f64,
    /// Yoshikawa manipulability `√det(J_t J_tᵀ) = Π σᵢ`.
    pub manipulability: f64,
    /// Smallest singular value `σ_min`.
    pub sigma_min: f64,
    /// Condition number `σ_max / σ_min` (`∞` at a singularity).
    pub condition: f64,
    /// The SVD `J_t = U Σ Vᵀ`.
    pub svd: Svd,
    /// Task rows, as in [`TaskJacobian`].
    pub task: TaskJacobian,
}

/// Computes the generic measures at `kin`.
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::robots, singularity::measures};
/// let puma = robots::puma560();
/// let m = measures(&puma, &forward_kinematics(&puma, &puma.pose("qz").unwrap()));
/// assert!(m.s.abs() < 1e-12 && m.sigma_min < 1e-12); // q = 0 is in wrist lock
/// assert_eq!(m.svd.rank_loss(1e-6), 1);
/// ```
pub fn measures(model: &Model, kin: &Kinematics) -> Measures {
    let task = task_jacobian(model, kin);
    let n = model.dof();
    let s = svd(&task.j, task.m, n);
    let prod: f64 = (0..task.m).map(|k| s.sigma[k]).product();
    let det_sq = if n < task.m { 0.0 } else { prod * prod };
    let value = if task.m == n { square_det(&task.j, n) } else { det_sq };
    let sigma_min = s.sigma_min();
    Measures {
        s: value,
        manipulability: det_sq.sqrt(),
        sigma_min,
        condition: if sigma_min > 0.0 { s.sigma[0] / sigma_min } else { f64::INFINITY },
        svd: s,
        task,
    }
}

impl Measures {
    /// The degenerate task directions for tolerance `tol`: base-frame unit `[v; ω]` 6-vectors,
    /// the columns of `U` whose singular value is below `tol` (the first `count` entries).
    pub fn degenerate_directions(&self, tol: f64) -> ([Vec6; 6], usize) {
        let mut out = [Vec6::zeros(); 6];
        let mut c = 0;
        for k in 0..self.task.m {
            if self.svd.sigma[k] < tol {
                let mut u = Vec6::zeros();
                for r in 0..self.task.m {
                    u[r] = self.svd.u[(r, k)];
                }
                out[c] = self.task.unpack(&u);
                c += 1;
            }
        }
        (out, c)
    }
    /// Joint motions that produce no task motion at tolerance `tol`: columns of `V` for
    /// `σ < tol` and the `n − m` redundant ones (first `count` entries, unit vectors).
    pub fn null_motions(&self, tol: f64) -> ([JVec; MAX_DOF], usize) {
        let n = self.svd.n;
        let mut out = [JVec::zeros(); MAX_DOF];
        let mut c = 0;
        for k in 0..n {
            let zero = k >= self.task.m.min(n) || self.svd.sigma[k] < tol;
            if zero {
                out[c] = self.svd.v.column(k).into_owned();
                c += 1;
            }
        }
        (out, c)
    }
}

/// `det J_t` of a square task Jacobian (`m = n`), `None` otherwise: the signed measure of paper
/// eq. 1, which changes sign where the locus of a simple singularity is crossed.
///
/// ```
/// use sroc::singularity::{task_determinant, task_jacobian};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 0.1, -0.4]).unwrap();
/// let mut q2 = q;
/// q2[4] = -0.1; // the other side of the wrist lock q5 = 0
/// let det = |q| task_determinant(&puma, &task_jacobian(&puma, &sroc::kinematics::forward_kinematics(&puma, q))).unwrap();
/// assert!(det(&q) * det(&q2) < 0.0);
/// ```
pub fn task_determinant(model: &Model, task: &TaskJacobian) -> Option<f64> {
    (task.m == model.dof()).then(|| square_det(&task.j, task.m))
}

/// Determinant of the leading `n × n` block (`n ≤ 6`) by Gaussian elimination with partial
/// pivoting on a row-major copy, rows swapped whole. The size is a literal where it is 6 (every
/// 6-joint arm with a full task), so that the loops unroll and the indexing needs no checks; the
/// same operations in the same order either way.
fn square_det(j: &Jac, n: usize) -> f64 {
    if n == 6 {
        eliminate(j, 6)
    } else {
        eliminate(j, n.min(6))
    }
}

/// The elimination of [`square_det`].
#[inline(always)]
fn eliminate(j: &Jac, n: usize) -> f64 {
    let mut a = [[0.0f64; 6]; 6];
    for (r, row) in a.iter_mut().enumerate().take(n) {
        for (c, x) in row.iter_mut().enumerate().take(n) {
            *x = j[(r, c)];
        }
    }
    let mut det = 1.0;
    for k in 0..n {
        let mut p = k;
        for r in k + 1..n {
            if a[r][k].abs() > a[p][k].abs() {
                p = r;
            }
        }
        if a[p][k] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap(p, k);
            det = -det;
        }
        det *= a[k][k];
        let pivot = a[k];
        for row in a.iter_mut().take(n).skip(k + 1) {
            let f = row[k] / pivot[k];
            for c in k..n {
                row[c] -= f * pivot[c];
            }
        }
    }
    det
}

/// Gradient of a singular value of the task Jacobian: `∂σ/∂qᵢ = uᵀ (∂J/∂qᵢ) v` for the pair
/// `J v = σ u` (`u` as a base-frame `[v; ω]` 6-vector with zeros outside the task rows, `v` a
/// unit joint vector), from the closed-form derivative of the geometric Jacobian:
/// `(∂J/∂qᵢ) v = [ zᵢ × Σ_{j≥i} v_j J_{v,j} + (Σ_{j<i} v_j J_{ω,j}) × J_{v,i} ; zᵢ × Σ_{j≥i} v_j J_{ω,j} ]`
/// with `zᵢ` replaced by 0 for a prismatic joint `i`. Valid for a simple singular value.
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::robots, singularity::*};
/// let p = robots::puma560();
/// let q = p.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 0.2, -0.4]).unwrap();
/// let m = measures(&p, &forward_kinematics(&p, &q));
/// let k = 5;
/// let u = m.task.unpack(&m.svd.u.column(k).into_owned());
/// let g = singular_value_gradient(&p, &forward_kinematics(&p, &q), &u, &m.svd.v.column(k).into_owned());
/// let h = 1e-6;
/// for i in 0..6 {
///     let (mut qp, mut qm) = (q, q);
///     qp[i] += h;
///     qm[i] -= h;
///     let fd = (measures(&p, &forward_kinematics(&p, &qp)).sigma_min - measures(&p, &forward_kinematics(&p, &qm)).sigma_min) / (2.0 * h);
///     assert!((fd - g[i]).abs() < 1e-6, "joint {}: {fd} vs {}", i + 1, g[i]);
/// }
/// ```
pub fn singular_value_gradient(model: &Model, kin: &Kinematics, u: &Vec6, v: &JVec) -> JVec {
    let n = model.dof();
    let j = jacobian(model, kin, &Point::control_point(model), Expressed::Base);
    let col_v = |c: usize| Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
    let col_w = |c: usize| Vec3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
    // Suffix sums Σ_{j≥i} v_j J_{v,j}, Σ_{j≥i} v_j J_{ω,j}, and the running prefix Σ_{j<i} v_j J_{ω,j}.
    let mut suf_v = [Vec3::zeros(); MAX_DOF + 1];
    let mut suf_w = [Vec3::zeros(); MAX_DOF + 1];
    for c in (0..n).rev() {
        suf_v[c] = suf_v[c + 1] + col_v(c) * v[c];
        suf_w[c] = suf_w[c + 1] + col_w(c) * v[c];
    }
    let (uv, uw) = (Vec3::new(u[0], u[1], u[2]), Vec3::new(u[3], u[4], u[5]));
    let mut pre_w = Vec3::zeros();
    let mut g = JVec::zeros();
    for i in 0..n {
        let z = match model.joints()[i].kind {
            JointKind::Revolute => kin.joint_frame(i).0.column(2).into_owned(),
            JointKind::Prismatic => Vec3::zeros(),
        };
        let dv = z.cross(&suf_v[i]) + pre_w.cross(&col_v(i));
        let dw = z.cross(&suf_w[i]);
        g[i] = uv.dot(&dv) + uw.dot(&dw);
        pre_w += col_w(i) * v[i];
    }
    g
}

/// Value of a declared factor `s_k(q)` at a configuration: [`measure_value`] without the forward
/// kinematics where the factor is a function of one joint.
///
/// ```
/// use sroc::singularity::{measure_value, measure_value_at};
/// let puma = sroc::model::robots::puma560();
/// let q = puma.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 0.1, -0.4]).unwrap();
/// let kin = sroc::kinematics::forward_kinematics(&puma, &q);
/// for d in puma.singularities() {
///     assert!((measure_value_at(&puma, &q, d) - measure_value(&puma, &kin, d)).abs() < 1e-15);
/// }
/// ```
pub fn measure_value_at(model: &Model, q: &JVec, d: &SingularityDecl) -> f64 {
    match d.measure {
        Measure::JointSine { joint, offset, scale } => scale * (q[joint] + offset).sin(),
        _ => measure_value(model, &forward_kinematics(model, q), d),
    }
}

/// Value of a declared factor `s_k(q)`.
pub fn measure_value(model: &Model, kin: &Kinematics, d: &SingularityDecl) -> f64 {
    match d.measure {
        Measure::JointSine { joint, offset, scale } => scale * (kin.q()[joint] + offset).sin(),
        Measure::PointCoordinate { frame, axis, scale } => {
            let (rf, of) = kin.frame(model, frame);
            let (_, p) = kin.point_frame(model, &Point::control_point(model));
            scale * (rf.transpose() * (p - of))[axis]
        }
        Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => {
            let (rf, of) = kin.frame(model, frame);
            let (rl, ol) = kin.frame(model, link);
            scale * ((rf.transpose() * (ol + rl * point - of))[axis] - offset)
        }
        Measure::TaskDeterminant => measures(model, kin).s,
        Measure::SigmaMin => measures(model, kin).sigma_min,
    }
}

/// Index (0-based) of the last joint that moves frame `f` (`None` for the base).
fn last_joint(model: &Model, f: FrameId) -> Option<usize> {
    match f {
        FrameId::Base => None,
        FrameId::Link(k) => Some(k.clamp(1, model.dof()) - 1),
        FrameId::Flange => Some(model.dof() - 1),
    }
}

/// Gradient `∂s_k/∂q` of a declared factor (analytic for the closed forms, central differences
/// for the SVD-based ones).
///
/// For `PointCoordinate` in frame `f`: joints up to `f`'s move the point and the frame rigidly
/// together, so `∂s/∂qᵢ = scale · e_axisᵀ ᶠRᵀ (zᵢ × (p − oᵢ))` for revolute joints after `f`
/// (`e_axisᵀ ᶠRᵀ zᵢ` if prismatic) and zero before.
///
/// For `LinkPointCoordinate` (point `p` fixed in link frame `l`, coordinate in frame `f`): a
/// joint that moves both, or neither, leaves the coordinate unchanged; one that moves only `p`
/// gives `scale · e_axisᵀ ᶠRᵀ (zᵢ × (p − oᵢ))`, one that moves only `f` the negative of that.
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::*, singularity::*, spatial::Vec3};
/// let p = robots::puma560();
/// // The wrist centre (origin of frame 4) as a coordinate in frame 2: −(d4 c3 − a3 s3), the elbow.
/// let d = SingularityDecl {
///     measure: Measure::LinkPointCoordinate { link: FrameId::Link(4), point: Vec3::zeros(), frame: FrameId::Link(2), axis: 1, offset: 0.0, scale: -1.0 },
///     ..p.singularities()[0].clone()
/// };
/// let q = p.joint_vector("q", &[0.3, -0.5, 0.4, 0.7, 0.2, -0.4]).unwrap();
/// let kin = forward_kinematics(&p, &q);
/// assert!((measure_value(&p, &kin, &d) - measure_value(&p, &kin, &p.singularities()[0])).abs() < 1e-12);
/// let g = measure_gradient(&p, &kin, &d);
/// let h = 1e-6;
/// for i in 0..6 {
///     let (mut qp, mut qm) = (q, q);
///     qp[i] += h;
///     qm[i] -= h;
///     let fd = (measure_value(&p, &forward_kinematics(&p, &qp), &d) - measure_value(&p, &forward_kinematics(&p, &qm), &d)) / (2.0 * h);
///     assert!((fd - g[i]).abs() < 1e-8, "joint {}: {fd} vs {}", i + 1, g[i]);
/// }
/// ```
pub fn measure_gradient(model: &Model, kin: &Kinematics, d: &SingularityDecl) -> JVec {
    let mut g = JVec::zeros();
    match d.measure {
        Measure::JointSine { joint, offset, scale } => g[joint] = scale * (kin.q()[joint] + offset).cos(),
        Measure::PointCoordinate { frame, axis, scale } => {
            let (rf, _) = kin.frame(model, frame);
            let (_, p) = kin.point_frame(model, &Point::control_point(model));
            let first = match frame {
                FrameId::Base => 0,
                FrameId::Link(k) => k,
                FrameId::Flange => model.dof(),
            };
            let e = rf.column(axis).into_owned() * scale;
            for i in first..model.dof() {
                let (r, o) = kin.joint_frame(i);
                let z = r.column(2).into_owned();
                g[i] = match model.joints()[i].kind {
                    JointKind::Revolute => e.dot(&z.cross(&(p - o))),
                    JointKind::Prismatic => e.dot(&z),
                };
            }
        }
        Measure::LinkPointCoordinate { link, point, frame, axis, scale, .. } => {
            let (rf, _) = kin.frame(model, frame);
            let (rl, ol) = kin.frame(model, link);
            let p = ol + rl * point;
            let e = rf.column(axis).into_owned() * scale;
            let (lp, lf) = (last_joint(model, link), last_joint(model, frame));
            for i in 0..model.dof() {
                let moves = |last: Option<usize>| if last.is_some_and(|l| i <= l) { 1.0 } else { 0.0 };
                let sign = moves(lp) - moves(lf);
                if sign == 0.0 {
                    continue;
                }
                let (r, o) = kin.joint_frame(i);
                let z = r.column(2).into_owned();
                g[i] = sign
                    * match model.joints()[i].kind {
                        JointKind::Revolute => e.dot(&z.cross(&(p - o))),
                        JointKind::Prismatic => e.dot(&z),
                    };
            }
        }
        Measure::TaskDeterminant | Measure::SigmaMin => {
            let h = 1e-7;
            let q = *kin.q();
            for i in 0..model.dof() {
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let sp = measure_value(model, &forward_kinematics(model, &qp), d);
                let sm = measure_value(model, &forward_kinematics(model, &qm), d);
                g[i] = (sp - sm) / (2.0 * h);
            }
        }
    }
    g
}

/// The lost direction of a declared singularity as a unit `[v; ω]` 6-vector in the base frame.
pub fn direction_base(model: &Model, kin: &Kinematics, d: &SingularityDecl) -> Vec6 {
    direction_base_with(model, kin, d, None)
}

/// [`direction_base`] given, where the caller has it, the control point's base-frame Jacobian at
/// `kin` (a tick's `task.full`), which a [`LostDirection::LinearBlock`] direction then reads
/// instead of computing it again.
pub(crate) fn direction_base_with(model: &Model, kin: &Kinematics, d: &SingularityDecl, full: Option<&Jac>) -> Vec6 {
    match d.direction {
        LostDirection::InFrame(v) => twist_rotation(&kin.frame(model, d.frame).0) * v,
        LostDirection::ScrewInFrame(v) => {
            let (rf, of) = kin.frame(model, d.frame);
            let (_, p) = kin.point_frame(model, &Point::control_point(model));
            let w = rf * Vec3::new(v[3], v[4], v[5]);
            let vp = rf * Vec3::new(v[0], v[1], v[2]) + w.cross(&(p - of));
            let t = Vec6::new(vp.x, vp.y, vp.z, w.x, w.y, w.z);
            t / t.norm()
        }
        LostDirection::TowardControlPoint { from } => {
            let (rf, of) = kin.frame(model, from);
            let (_, p) = kin.point_frame(model, &Point::control_point(model));
            let z = rf.column(2).into_owned();
            let r = p - of;
            let radial = r - z * z.dot(&r);
            let u = if radial.norm() > 1e-12 { radial.normalize() } else { Vec3::x() };
            Vec6::new(u.x, u.y, u.z, 0.0, 0.0, 0.0)
        }
        LostDirection::LinearBlock { joints } => {
            let computed;
            let full = match full {
                Some(j) => j,
                None => {
                    computed = jacobian(model, kin, &Point::control_point(model), Expressed::Base);
                    &computed
                }
            };
            let block = full.fixed_rows::<3>(0).into_owned();
            if let Some(u) = smallest_left_singular_3(&block, joints) {
                return Vec6::new(u[0], u[1], u[2], 0.0, 0.0, 0.0);
            }
            // An ill-determined direction (the two smallest singular values within 10⁻⁶ of the
            // largest's square, e.g. fewer than two joints): the Jacobi SVD's complete basis.
            let mut b = Jac::zeros();
            b.fixed_view_mut::<3, MAX_DOF>(0, 0).copy_from(&block);
            let (u, _) = left_singular(&b, 3, joints);
            // Column 2 of U: the smallest singular value of the 3-row block (zero if joints < 3).
            let u = u.column(2);
            Vec6::new(u[0], u[1], u[2], 0.0, 0.0, 0.0)
        }
        LostDirection::Svd => {
            let m = measures(model, kin);
            let k = m.task.m.min(model.dof()) - 1;
            let mut u = Vec6::zeros();
            for r in 0..m.task.m {
                u[r] = m.svd.u[(r, k)];
            }
            m.task.unpack(&u)
        }
    }
}

/// State of one declared singularity at a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityState {
    /// Index into [`Model::singularities`].
    pub index: usize,
    /// `s_k(q)`.
    pub value: f64,
    /// `|s_k| ≤ s0_k`.
    pub active: bool,
    /// Lost direction, base frame, unit `[v; ω]`.
    pub direction_base: Vec6,
}

/// Region state: every declared singularity's value, activity and direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionState {
    /// Number of declared singularities (entries used).
    pub count: usize,
    /// Per-singularity state (first `count`).
    pub entries: [SingularityState; MAX_SINGULARITIES],
}

impl RegionState {
    /// The used entries.
    pub fn entries(&self) -> &[SingularityState] {
        &self.entries[..self.count]
    }
    /// Whether any singularity is active.
    pub fn any_active(&self) -> bool {
        self.entries().iter().any(|e| e.active)
    }
    /// Number of active singularities.
    pub fn active_count(&self) -> usize {
        self.entries().iter().filter(|e| e.active).count()
    }
}

/// Evaluates the catalog at `kin` (paper eq. 3: `D_k = { q : |s_k(q)| ≤ s0_k }`).
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::robots, singularity::region_state};
/// let puma = robots::puma560();
/// let st = region_state(&puma, &forward_kinematics(&puma, &puma.pose("qz").unwrap()));
/// let active: Vec<&str> = st.entries().iter().filter(|e| e.active)
///     .map(|e| puma.singularities()[e.index].name.as_str()).collect();
/// assert_eq!(active, ["wrist"]);
/// ```
pub fn region_state(model: &Model, kin: &Kinematics) -> RegionState {
    let empty = SingularityState { index: 0, value: 0.0, active: false, direction_base: Vec6::zeros() };
    let mut st = RegionState { count: 0, entries: [empty; MAX_SINGULARITIES] };
    for (k, d) in model.singularities().iter().enumerate().take(MAX_SINGULARITIES) {
        let value = measure_value(model, kin, d);
        st.entries[k] =
            SingularityState { index: k, value, active: value.abs() <= d.threshold, direction_base: direction_base(model, kin, d) };
        st.count = k + 1;
    }
    st
}

/// Whether the task Jacobian's smallest singular value is within `sigma0`: the singular region of
/// a robot without a catalog, as the singularity-robust controllers see it
/// ([`crate::control::DirectionSource::Svd`]).
///
/// ```
/// use sroc::{kinematics::forward_kinematics, model::robots, singularity::svd_region_active};
/// let puma = robots::puma560();
/// assert!(svd_region_active(&puma, &forward_kinematics(&puma, &puma.pose("qz").unwrap()), 0.02));
/// ```
pub fn svd_region_active(model: &Model, kin: &Kinematics, sigma0: f64) -> bool {
    measures(model, kin).sigma_min <= sigma0
}

/// Outcome of the numerical type test at a singular configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Classification {
    /// Type found.
    pub kind: SingularityType,
    /// Largest `|∇s_k · δq| / |∇s_k|` over the unit null motions `δq` of `J_t` (0: every null
    /// motion is tangent to the singular manifold; ≈ 1: some null motion crosses it).
    pub escape_rate: f64,
    /// Largest rate (rad per rad of null motion) at which the lost direction turns.
    pub turn_rate: f64,
    /// Number of null motions tested.
    pub null_motions: usize,
}

/// Classifies a singularity numerically at a configuration `q` where it holds: does null motion
/// (joint motion producing no task motion, from the SVD) carry the arm *out* of the singular
/// manifold `s_k = 0` (type I: the end effector can move through the singular direction), or
/// only along it, turning the lost direction (type II)?
///
/// `tol` is the singular-value tolerance for the null space. A null motion `δq` escapes when
/// `|∇s_k · δq| > 0.05 |∇s_k|`.
pub fn classify(model: &Model, q: &JVec, d: &SingularityDecl, tol: f64) -> Classification {
    let kin = forward_kinematics(model, q);
    let m = measures(model, &kin);
    let (null, count) = m.null_motions(tol);
    let grad = measure_gradient(model, &kin, d);
    let gn = grad.norm().max(f64::MIN_POSITIVE);
    let (mut escape, mut turn) = (0.0f64, 0.0f64);
    let h = 1e-5;
    for dq in null.iter().take(count) {
        escape = escape.max(grad.dot(dq).abs() / gn);
        let up = direction_base(model, &forward_kinematics(model, &(q + dq * h)), d);
        let um = direction_base(model, &forward_kinematics(model, &(q - dq * h)), d);
        turn = turn.max((up - um).norm() / (2.0 * h));
    }
    Classification {
        kind: if escape > 0.05 { SingularityType::I } else { SingularityType::II },
        escape_rate: escape,
        turn_rate: turn,
        null_motions: count,
    }
}

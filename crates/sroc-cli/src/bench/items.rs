//! What `sroc bench` times: the kernels on a pool of states, one plant step, and one tick of
//! every registered controller at labelled states (outside every region, inside each region of
//! the catalog, at a double singularity, in a blend band), and the timer itself.

use crate::CliError;
use sroc::control::{by_name, names, JointState, TaskReference, DEFAULT_SIGMA0};
use sroc::dynamics::{crba, forward_dynamics, nonlinear_effects, rnea};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Kinematics, Point};
use sroc::singularity::{measures, region_state, svd_region_active};
use sroc::spatial::Vec6;
use sroc::{JVec, Model};
use sroc_sim::plant::{Integrator, Plant};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The kernels, in report order. `step_rk4` / `step_euler` are one step of `sroc-sim`'s plant
/// (4 / 1 forward-dynamics evaluations) of [`STEP`] seconds.
pub const KERNELS: [&str; 10] = [
    "fk",
    "fk+jacobian",
    "jacobian",
    "bias_acceleration",
    "rnea",
    "crba",
    "nonlinear_effects",
    "forward_dynamics",
    "step_rk4",
    "step_euler",
];

/// Plant time step of the `step_*` items (s), as the MuJoCo anchor's `timestep`.
pub const STEP: f64 = 2e-4;

/// Size of the state pool the kernels cycle through (as the anchors).
pub const POOL: usize = 1024;

/// Shortest timed batch: batches of calls are grown until one takes at least this long.
pub const MIN_BATCH: Duration = Duration::from_micros(20);

/// The pool of pseudo-random states the kernels cycle through: `q`, `q̇`, `q̈` (also used as `τ`)
/// uniform in [−3, 3] from a seeded 64-bit LCG, the protocol of the criterion benches and the
/// anchors.
pub struct Pool {
    q: Vec<JVec>,
    qd: Vec<JVec>,
    qdd: Vec<JVec>,
    kin: Vec<Kinematics>,
}

/// Knuth's MMIX LCG; the top 53 bits give a uniform f64 in [0, 1).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

impl Pool {
    /// The pool for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let mut rng = Lcg(1);
        let mut v = || {
            let mut x = JVec::zeros();
            for i in 0..n {
                x[i] = rng.uniform(-3.0, 3.0);
            }
            x
        };
        let (mut q, mut qd, mut qdd) = (Vec::with_capacity(POOL), Vec::with_capacity(POOL), Vec::with_capacity(POOL));
        for _ in 0..POOL {
            q.push(v());
            qd.push(v());
            qdd.push(v());
        }
        let kin = q.iter().map(|q| forward_kinematics(model, q)).collect();
        Pool { q, qd, qdd, kin }
    }
}

/// A state at which the ticks are timed.
#[derive(Debug, Clone)]
pub struct BenchState {
    /// `outside`, `inside:<region>`, `double:<a>+<b>` or `blend:<region>`.
    pub label: String,
    /// Joint positions.
    pub q: JVec,
    /// Names of the active regions (`svd` for the SVD region of a robot without a catalog).
    pub active: Vec<String>,
    /// Blend weight of the fully controlled term in `sr-osc`'s tick at this state (1 outside,
    /// 0 deep inside).
    pub blend: f64,
}

/// Joint velocity of every tick state (rad/s, each joint).
const TICK_QD: f64 = 0.1;

/// The reference of every tick: hold the pose at `q`, with a small feed-forward twist.
fn reference(model: &Model, q: &JVec) -> TaskReference {
    let mut r = TaskReference::hold(model, q);
    r.twist = Vec6::new(0.02, 0.01, 0.0, 0.1, 0.0, 0.0);
    r
}

fn tick_state(model: &Model, q: &JVec) -> JointState {
    let mut qd = JVec::zeros();
    for i in 0..model.dof() {
        qd[i] = TICK_QD;
    }
    JointState { q: *q, qd }
}

/// Active regions at `q` (catalog indices; for a robot without a catalog, `[0]` when the SVD
/// region `σ_min < σ0` is active) and `σ_min`.
fn active_at(model: &Model, q: &JVec) -> (Vec<usize>, f64) {
    let kin = forward_kinematics(model, q);
    let sigma = measures(model, &kin).sigma_min;
    if model.singularities().is_empty() {
        return (if svd_region_active(model, &kin, DEFAULT_SIGMA0) { vec![0] } else { vec![] }, sigma);
    }
    let st = region_state(model, &kin);
    (st.entries().iter().filter(|e| e.active).map(|e| e.index).collect(), sigma)
}

fn region_names(model: &Model) -> Vec<String> {
    if model.singularities().is_empty() {
        vec!["svd".into()]
    } else {
        model.singularities().iter().map(|s| s.name.clone()).collect()
    }
}

/// The tick states, found by a seeded search over the robot's poses then random states within
/// its joint limits (and [−3, 3]): `outside` (no region active, `σ_min > 0.1`), then for each
/// region `inside:<name>` (that region alone active, deep inside: `sr-osc`'s blend weight 0,
/// else the first with it alone active), `double:<a>+<b>` (two or more regions active, if one
/// is found) and `blend:<name>` (one region active, blend weight in (0.05, 0.95), if found).
pub fn find_states(model: &Model) -> Result<Vec<BenchState>, CliError> {
    let n = model.dof();
    let names = region_names(model);
    let mut rng = Lcg(0x5eed);
    let mut candidates: Vec<JVec> = model.poses().iter().filter_map(|p| model.joint_vector("pose", &p.q).ok()).collect();
    for _ in 0..20_000 {
        let mut q = JVec::zeros();
        for (i, j) in model.joints().iter().enumerate().take(n) {
            let (lo, hi) = (j.limits.lower.max(-3.0), j.limits.upper.min(3.0));
            q[i] = if lo < hi { rng.uniform(lo, hi) } else { rng.uniform(-3.0, 3.0) };
        }
        candidates.push(q);
    }
    let mut outside = None;
    let mut deep: Vec<Option<BenchState>> = vec![None; names.len()];
    let mut first: Vec<Option<BenchState>> = vec![None; names.len()];
    let (mut double, mut blend) = (None, None);
    for q in candidates {
        let (active, sigma) = active_at(model, &q);
        if active.is_empty() {
            if outside.is_none() && sigma > 0.1 {
                outside = Some(BenchState { label: "outside".into(), q, active: vec![], blend: 1.0 });
            }
            continue;
        }
        if !(sigma > 1e-9) {
            continue;
        }
        let labels: Vec<String> = active.iter().map(|&k| names[k].clone()).collect();
        // A fresh controller each time: no memory of the previous candidate.
        let beta = by_name("sr-osc")?.tick(model, &tick_state(model, &q), &reference(model, &q)).diagnostics.blend;
        let st = |label: String| BenchState { label, q, active: labels.clone(), blend: beta };
        if active.len() >= 2 {
            if double.is_none() {
                double = Some(st(format!("double:{}", labels.join("+"))));
            }
            continue;
        }
        let k = active[0];
        if first[k].is_none() {
            first[k] = Some(st(format!("inside:{}", names[k])));
        }
        if deep[k].is_none() && beta == 0.0 {
            deep[k] = Some(st(format!("inside:{}", names[k])));
        }
        if blend.is_none() && beta > 0.05 && beta < 0.95 {
            blend = Some(st(format!("blend:{}", names[k])));
        }
        if outside.is_some() && double.is_some() && blend.is_some() && deep.iter().all(Option::is_some) {
            break;
        }
    }
    let mut v = Vec::new();
    v.push(outside.ok_or_else(|| CliError::Other(format!("{}: no state outside every region found", model.name())))?);
    for (d, f) in deep.into_iter().zip(first) {
        if let Some(s) = d.or(f) {
            v.push(s);
        }
    }
    v.extend(double);
    v.extend(blend);
    Ok(v)
}

/// Kind of an item.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A kernel on the state pool.
    Kernel,
    /// One controller tick at one state.
    Tick,
}

/// One timed item.
#[derive(Debug, Clone)]
pub struct Spec {
    /// `fk`, …, `tick:<controller>:<state label>`.
    pub name: String,
    /// Kernel or tick.
    pub kind: Kind,
    /// For a tick: the controller and the state.
    pub tick: Option<(&'static str, BenchState)>,
}

/// Every item: the kernels, then one tick of every controller at every state.
pub fn specs(states: &[BenchState]) -> Vec<Spec> {
    let mut v: Vec<Spec> = KERNELS.iter().map(|k| Spec { name: (*k).into(), kind: Kind::Kernel, tick: None }).collect();
    for s in states {
        for c in names() {
            v.push(Spec { name: format!("tick:{c}:{}", s.label), kind: Kind::Tick, tick: Some((c, s.clone())) });
        }
    }
    v
}

/// Runs `n` calls of one item.
pub type Runner<'a> = Box<dyn FnMut(u64) + 'a>;

/// The runner of `spec`: a closure executing `n` calls (every result through `black_box`).
pub fn runner<'a>(model: &'a Model, pool: &'a Pool, spec: &Spec) -> Result<Runner<'a>, CliError> {
    macro_rules! cycle {
        (|$k:ident| $body:expr) => {{
            let mut $k = 0usize;
            Box::new(move |n: u64| {
                for _ in 0..n {
                    $k = ($k + 1) & (POOL - 1);
                    black_box($body);
                }
            })
        }};
    }
    if let Some((c, st)) = &spec.tick {
        let mut ctl = by_name(c)?;
        let js = tick_state(model, &st.q);
        let r = reference(model, &st.q);
        return Ok(Box::new(move |n: u64| {
            for _ in 0..n {
                black_box(ctl.tick(model, black_box(&js), &r));
            }
        }));
    }
    let p = pool;
    let pt = Point::control_point(model);
    let step = |integrator: Integrator| -> Runner<'a> {
        let mut plant = Plant::new(model.clone(), JVec::zeros(), integrator);
        cycle!(|k| {
            plant.q = p.q[k];
            plant.qd = p.qd[k];
            plant.step(black_box(&p.qdd[k]), STEP).is_ok()
        })
    };
    Ok(match spec.name.as_str() {
        "fk" => cycle!(|k| forward_kinematics(model, black_box(&p.q[k]))),
        "fk+jacobian" => cycle!(|k| {
            let kin = forward_kinematics(model, black_box(&p.q[k]));
            jacobian(model, &kin, &pt, Expressed::Base)
        }),
        "jacobian" => cycle!(|k| jacobian(model, black_box(&p.kin[k]), &pt, Expressed::Base)),
        "bias_acceleration" => cycle!(|k| bias_acceleration(model, black_box(&p.kin[k]), black_box(&p.qd[k]), &pt)),
        "rnea" => cycle!(|k| rnea(model, black_box(&p.q[k]), black_box(&p.qd[k]), black_box(&p.qdd[k]))),
        "crba" => cycle!(|k| crba(model, black_box(&p.q[k]))),
        "nonlinear_effects" => cycle!(|k| nonlinear_effects(model, black_box(&p.q[k]), black_box(&p.qd[k]))),
        "forward_dynamics" => cycle!(|k| forward_dynamics(model, black_box(&p.q[k]), black_box(&p.qd[k]), black_box(&p.qdd[k])).is_ok()),
        "step_rk4" => step(Integrator::Rk4),
        "step_euler" => step(Integrator::SemiImplicitEuler),
        other => return Err(CliError::Input(format!("no bench item '{other}'"))),
    })
}

/// Wall-time samples of one item: ns per call of each timed batch.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Calls per batch (0 until calibrated).
    pub batch: u64,
    /// ns per call, one entry per batch.
    pub ns: Vec<f64>,
}

impl Samples {
    /// Times batches of `run` for at least `budget` (and at least 5 batches), after calibrating
    /// the batch size on first use (doubled until a batch takes [`MIN_BATCH`]) and one warm-up
    /// batch.
    pub fn add(&mut self, run: &mut Runner, budget: Duration) {
        if self.batch == 0 {
            let mut batch = 1u64;
            loop {
                let t = Instant::now();
                run(batch);
                if t.elapsed() >= MIN_BATCH || batch >= 1 << 24 {
                    break;
                }
                batch *= 2;
            }
            self.batch = batch;
        }
        run(self.batch);
        let start = Instant::now();
        let mut k = 0;
        while start.elapsed() < budget || k < 5 {
            let t = Instant::now();
            run(self.batch);
            self.ns.push(t.elapsed().as_nanos() as f64 / self.batch as f64);
            k += 1;
        }
    }

    /// `(min, median, max)` ns per call.
    pub fn stats(&self) -> (f64, f64, f64) {
        let mut v = self.ns.clone();
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 2], v[v.len() - 1])
    }
}

//! Controllers (`sroc.Controller` and, in the Python layer, one subclass per registered
//! controller), `TaskReference` with its `Preview`, and the `Diagnostics` of a tick.
//!
//! Options: Python keyword arguments map one to one onto the keys of
//! [`sroc::control::ControllerSpec`], so the core's option structs stay the one source of
//! options, ranges and defaults; [`controller_options`] reads the defaults back from them for the
//! generated help.

use crate::convert::{out_jvec, read_jvec, rotation as rotation_matrix, value_error, vec3, vec6, OptionsError};
use crate::robot::Robot;
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sroc::control::{
    self, BoxedController, CommandKind, ControllerSpec, Damping, DirectionSource, Entry, Escape, Health, JointState, LimitHandling,
    NullMotion, PerAxis, Posture, Transition, WorkspaceLimit,
};
use sroc::spatial::{Mat3, Vec3, Vec6};
use sroc::Model;
use std::sync::{Arc, Mutex};

/// The registered controller names.
#[pyfunction]
pub fn controller_names() -> Vec<&'static str> {
    control::names().collect()
}

/// One line on what controller ``name`` is, and ``"torque"`` or ``"velocity"``.
#[pyfunction]
pub fn controller_summary(name: &str) -> PyResult<(&'static str, &'static str)> {
    let e = Entry::find(name).map_err(options_error)?;
    Ok((e.summary, kind_name(e.kind)))
}

fn kind_name(k: CommandKind) -> &'static str {
    match k {
        CommandKind::Torque => "torque",
        CommandKind::Velocity => "velocity",
    }
}

fn options_error(e: control::OptionsError) -> PyErr {
    OptionsError::new_err(e.to_string())
}

/// Every key of [`ControllerSpec`] but `name`, with what it means. The exhaustive destructuring
/// in [`spec_keys`] makes a new `ControllerSpec` field a compile error here until it is listed.
const KEYS: [(&str, &str); 37] = [
    ("kp", "task stiffness K_p (1/s²), one value or six [x y z rx ry rz]"),
    ("kv", "task damping K_v (1/s), one value or six"),
    ("null_motion", "\"on\" / \"off\": null-space motion inside a region"),
    ("null_gain", "null potential gain k_N (1/s² torque level, 1/s velocity level)"),
    ("null_damping", "null joint damping D (1/s, torque level)"),
    ("transition", "\"blend\" / \"switch\" at the region boundary"),
    ("blend_inner", "fraction of s0 where the task is fully collapsed (blend)"),
    ("damping", "\"adaptive\" / \"constant\" damping schedule"),
    ("lambda", "damping λ (constant) or λ_max (adaptive)"),
    ("epsilon", "adaptive threshold ε on σ_min"),
    ("sigma0", "SVD region threshold σ0 (sr-osc-svd)"),
    ("workspace_limit", "\"on\" / \"off\": software workspace limit |s| ≥ s0 at boundary singularities"),
    ("workspace_margin", "slowing band above s0, as a multiple of s0"),
    ("escape", "\"branch\" / \"angle\": type II null motion"),
    ("escape_gain", "stiffness k_B toward the previewed branch"),
    ("escape_damping", "joint damping D_B of the branch escape (torque level)"),
    ("preview", "preview horizon of the branch escape (s)"),
    ("headroom", "fraction of the torque limits the null torque may fill"),
    ("limits", "\"on\" / \"off\": joint limits honoured (null-space potential, hard bounds)"),
    ("limit_gain", "stiffness k_L of the joint-limit potential (1/s²)"),
    ("limit_damping", "damping D_L of the joint-limit potential (1/s)"),
    ("posture", "\"hold\" / \"centre\" / \"off\": posture of a redundant arm"),
    ("posture_q", "a fixed posture, one value per joint"),
    ("posture_gain", "posture stiffness k_P (1/s²)"),
    ("posture_damping", "posture damping D_P (1/s)"),
    ("observer", "\"off\" / \"momentum\": disturbance observer and compensation (torque controllers)"),
    ("observer_gain", "observer bandwidth K_O (1/s)"),
    ("observer_period", "control period the observer integrates over (s), default 0.001"),
    ("friction", "\"off\" / \"coulomb\": the observer's online Coulomb friction estimate F̂ tanh(q̇/v_c) (needs observer=\"momentum\")"),
    ("friction_velocity", "transition velocity v_c of the friction estimate (rad/s)"),
    ("friction_rate", "adaptation rate γ of the friction estimate (1/s)"),
    ("friction_high_pass", "corner ω_f of the friction estimate's high-pass (rad/s)"),
    ("friction_max", "bound of the friction estimate, as a fraction of the torque limit"),
    ("zoh", "\"off\" / \"predict\": command computed for the middle of the zero-order hold (torque controllers)"),
    ("zoh_period", "control period the command is held for (s), default 0.001"),
    ("error_length", "characteristic length L (m) splitting a lost direction's error between position and orientation (sr-osc and sr-rmrc: on catalog directions, and on SVD regions where the loss is of type II; default: the physical direction, u_min on SVD regions)"),
    ("name", "controller name (given by the class)"),
];

#[allow(dead_code)]
fn spec_keys(s: ControllerSpec) {
    let ControllerSpec {
        name: _,
        kp: _,
        kv: _,
        null_motion: _,
        null_gain: _,
        null_damping: _,
        transition: _,
        blend_inner: _,
        damping: _,
        lambda: _,
        epsilon: _,
        sigma0: _,
        workspace_limit: _,
        workspace_margin: _,
        escape: _,
        escape_gain: _,
        escape_damping: _,
        preview: _,
        headroom: _,
        limits: _,
        limit_gain: _,
        limit_damping: _,
        posture: _,
        posture_q: _,
        posture_gain: _,
        posture_damping: _,
        observer: _,
        observer_gain: _,
        observer_period: _,
        friction: _,
        friction_velocity: _,
        friction_rate: _,
        friction_high_pass: _,
        friction_max: _,
        zoh: _,
        zoh_period: _,
        error_length: _,
    } = s;
}

fn known_keys() -> String {
    KEYS[..KEYS.len() - 1].iter().map(|k| k.0).collect::<Vec<_>>().join(", ")
}

/// Builds a [`ControllerSpec`] from keyword arguments (unknown keys and wrong types are
/// `sroc.OptionsError`s naming the key; ranges are checked by the core).
pub fn spec(name: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerSpec> {
    let mut s = ControllerSpec { name: name.to_string(), ..ControllerSpec::default() };
    let Some(options) = options else { return Ok(s) };
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        let num = || v.extract::<f64>().map_err(|_| OptionsError::new_err(format!("{key}: expected a number, got {}", repr(&v))));
        let text = || v.extract::<String>().map_err(|_| OptionsError::new_err(format!("{key}: expected a string, got {}", repr(&v))));
        let axes = || -> PyResult<PerAxis> {
            if let Ok(x) = v.extract::<f64>() {
                return Ok(PerAxis::Scalar(x));
            }
            v.extract::<[f64; 6]>()
                .map(PerAxis::Axes)
                .map_err(|_| OptionsError::new_err(format!("{key}: expected a number or six [x y z rx ry rz], got {}", repr(&v))))
        };
        match key.as_str() {
            "kp" => s.kp = Some(axes()?),
            "kv" => s.kv = Some(axes()?),
            "null_motion" => s.null_motion = Some(text()?),
            "null_gain" => s.null_gain = Some(num()?),
            "null_damping" => s.null_damping = Some(num()?),
            "transition" => s.transition = Some(text()?),
            "blend_inner" => s.blend_inner = Some(num()?),
            "damping" => s.damping = Some(text()?),
            "lambda" | "lambda_" => s.lambda = Some(num()?),
            "epsilon" => s.epsilon = Some(num()?),
            "sigma0" => s.sigma0 = Some(num()?),
            "workspace_limit" => s.workspace_limit = Some(text()?),
            "workspace_margin" => s.workspace_margin = Some(num()?),
            "escape" => s.escape = Some(text()?),
            "escape_gain" => s.escape_gain = Some(num()?),
            "escape_damping" => s.escape_damping = Some(num()?),
            "preview" => s.preview = Some(num()?),
            "headroom" => s.headroom = Some(num()?),
            "limits" => s.limits = Some(text()?),
            "limit_gain" => s.limit_gain = Some(num()?),
            "limit_damping" => s.limit_damping = Some(num()?),
            "posture" => s.posture = Some(text()?),
            "posture_q" => {
                s.posture_q = Some(
                    v.extract::<Vec<f64>>()
                        .map_err(|_| OptionsError::new_err(format!("{key}: expected a list of numbers, got {}", repr(&v))))?,
                )
            }
            "posture_gain" => s.posture_gain = Some(num()?),
            "posture_damping" => s.posture_damping = Some(num()?),
            "observer" => s.observer = Some(text()?),
            "observer_gain" => s.observer_gain = Some(num()?),
            "observer_period" => s.observer_period = Some(num()?),
            "friction" => s.friction = Some(text()?),
            "friction_velocity" => s.friction_velocity = Some(num()?),
            "friction_rate" => s.friction_rate = Some(num()?),
            "friction_high_pass" => s.friction_high_pass = Some(num()?),
            "friction_max" => s.friction_max = Some(num()?),
            "zoh" => s.zoh = Some(text()?),
            "zoh_period" => s.zoh_period = Some(num()?),
            "error_length" => s.error_length = Some(num()?),
            _ => return Err(OptionsError::new_err(format!("unknown option '{key}'; known: {}", known_keys()))),
        }
    }
    Ok(s)
}

fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
}

fn per_axis(v: &Vec6) -> String {
    if v.iter().all(|x| *x == v[0]) {
        format!("{}", v[0])
    } else {
        format!("{:?}", v.as_slice())
    }
}

/// The options controller ``name`` uses, as ``(key, default, meaning)``: the defaults are read
/// from the core's option structs (through the same `ControllerSpec` resolution that builds
/// the controller), so they cannot drift from what the controller does.
#[pyfunction]
pub fn controller_options(name: &str) -> PyResult<Vec<(&'static str, String, &'static str)>> {
    let e = Entry::find(name).map_err(options_error)?;
    let s = ControllerSpec { name: e.name.into(), ..ControllerSpec::default() };
    let mut out: Vec<(&'static str, String)> = Vec::new();
    let on = |b: bool| if b { "\"on\"" } else { "\"off\"" }.to_string();
    let null = |out: &mut Vec<(&'static str, String)>, nm: NullMotion, damping: bool| {
        let (g, d) = match (nm, NullMotion::default()) {
            (NullMotion::On { gain, damping }, _) | (NullMotion::Off, NullMotion::On { gain, damping }) => (gain, damping),
            (NullMotion::Off, NullMotion::Off) => (0.0, 0.0),
        };
        out.push(("null_motion", on(matches!(nm, NullMotion::On { .. }))));
        out.push(("null_gain", format!("{g}")));
        if damping {
            out.push(("null_damping", format!("{d}")));
        }
    };
    let transition = |out: &mut Vec<(&'static str, String)>, t: Transition| match t {
        Transition::Blend { inner } => {
            out.push(("transition", "\"blend\"".into()));
            out.push(("blend_inner", format!("{inner}")));
        }
        Transition::Switch => out.push(("transition", "\"switch\"".into())),
    };
    let damping = |out: &mut Vec<(&'static str, String)>, d: Damping| match d {
        Damping::Adaptive { lambda_max, epsilon } => {
            out.push(("damping", "\"adaptive\"".into()));
            out.push(("lambda", format!("{lambda_max}")));
            out.push(("epsilon", format!("{epsilon}")));
        }
        Damping::Constant(l) => {
            out.push(("damping", "\"constant\"".into()));
            out.push(("lambda", format!("{l}")));
        }
    };
    let workspace = |out: &mut Vec<(&'static str, String)>, w: WorkspaceLimit| match w {
        WorkspaceLimit::On { margin } => {
            out.push(("workspace_limit", on(true)));
            out.push(("workspace_margin", format!("{margin}")));
        }
        WorkspaceLimit::Off => out.push(("workspace_limit", on(false))),
    };
    let error_split = |out: &mut Vec<(&'static str, String)>, e: control::ErrorSplit| match e {
        control::ErrorSplit::Length { length } => out.push(("error_length", format!("{length}"))),
        control::ErrorSplit::Source => out.push(("error_length", "(physical direction)".into())),
    };
    let escape = |out: &mut Vec<(&'static str, String)>, x: Escape, damping: bool| match x {
        Escape::Branch { gain, damping: d, horizon } => {
            out.push(("escape", "\"branch\"".into()));
            out.push(("escape_gain", format!("{gain}")));
            if damping {
                out.push(("escape_damping", format!("{d}")));
            }
            out.push(("preview", format!("{horizon}")));
        }
        Escape::Angle => out.push(("escape", "\"angle\"".into())),
    };
    match e.name {
        "osc" => {
            let o = s.osc_options().map_err(options_error)?;
            out.push(("kp", per_axis(&o.gains.kp)));
            out.push(("kv", per_axis(&o.gains.kv)));
        }
        "osc-dls" => {
            let o = s.osc_dls_options().map_err(options_error)?;
            out.push(("kp", per_axis(&o.gains.kp)));
            out.push(("kv", per_axis(&o.gains.kv)));
            damping(&mut out, o.damping);
        }
        "sr-osc" | "sr-osc-svd" => {
            let svd = e.name == "sr-osc-svd";
            let src = if svd { DirectionSource::Svd { sigma0: 0.0 } } else { DirectionSource::Catalog };
            let o = s.sr_osc_options(src).map_err(options_error)?;
            out.push(("kp", per_axis(&o.gains.kp)));
            out.push(("kv", per_axis(&o.gains.kv)));
            null(&mut out, o.null_motion, true);
            transition(&mut out, o.transition);
            if let DirectionSource::Svd { sigma0 } = o.source {
                out.push(("sigma0", format!("{sigma0}")));
            }
            workspace(&mut out, o.workspace_limit);
            escape(&mut out, o.escape, true);
            out.push(("headroom", format!("{}", o.headroom)));
            match o.joint.limits {
                LimitHandling::On { gain, damping } => {
                    out.push(("limits", on(true)));
                    out.push(("limit_gain", format!("{gain}")));
                    out.push(("limit_damping", format!("{damping}")));
                }
                LimitHandling::Off => out.push(("limits", on(false))),
            }
            out.push((
                "posture",
                match o.joint.posture {
                    Posture::HoldStart | Posture::Fixed(_) => "\"hold\"",
                    Posture::Centre => "\"centre\"",
                    Posture::Off => "\"off\"",
                }
                .into(),
            ));
            out.push(("posture_gain", format!("{}", o.joint.posture_gains.0)));
            out.push(("posture_damping", format!("{}", o.joint.posture_gains.1)));
            error_split(&mut out, o.error_split);
        }
        "sr-rmrc" => {
            let o = s.rmrc_options().map_err(options_error)?;
            out.push(("kp", per_axis(&o.gains.kp)));
            out.push(("kv", per_axis(&o.gains.kv)));
            null(&mut out, o.null_motion, false);
            transition(&mut out, o.transition);
            workspace(&mut out, o.workspace_limit);
            escape(&mut out, o.escape, false);
            error_split(&mut out, o.error_split);
        }
        "dls-rmrc" => {
            let o = s.rmrc_options().map_err(options_error)?;
            out.push(("kp", per_axis(&o.gains.kp)));
            out.push(("kv", per_axis(&o.gains.kv)));
            damping(&mut out, o.damping);
        }
        _ => {
            // A controller registered after these bindings were written: every key applies.
            for (k, _) in &KEYS[..KEYS.len() - 1] {
                out.push((k, "(controller default)".into()));
            }
        }
    }
    if e.kind == CommandKind::Torque {
        match s.observer().map_err(options_error)? {
            control::Observer::Momentum(o) => {
                out.push(("observer", "\"momentum\"".into()));
                out.push(("observer_gain", format!("{}", o.gain)));
                out.push(("observer_period", format!("{}", o.period)));
                match o.friction {
                    control::FrictionEstimate::Coulomb(c) => {
                        out.push(("friction", "\"coulomb\"".into()));
                        out.push(("friction_velocity", format!("{}", c.velocity)));
                        out.push(("friction_rate", format!("{}", c.rate)));
                        out.push(("friction_high_pass", format!("{}", c.high_pass)));
                        out.push(("friction_max", format!("{}", c.max_fraction)));
                    }
                    control::FrictionEstimate::Off => out.push(("friction", "\"off\"".into())),
                }
            }
            control::Observer::Off => out.push(("observer", "\"off\"".into())),
        }
        match s.zoh().map_err(options_error)? {
            control::Zoh::Predict(o) => {
                out.push(("zoh", "\"predict\"".into()));
                out.push(("zoh_period", format!("{}", o.period)));
            }
            control::Zoh::Off => out.push(("zoh", "\"off\"".into())),
        }
    }
    Ok(out.into_iter().map(|(k, v)| (k, v, KEYS.iter().find(|x| x.0 == k).map_or("", |x| x.1))).collect())
}

/// A task-space controller bound to a robot. ``Controller(robot, name, **options)`` builds the
/// registered controller ``name`` (``sroc.controller_names()``); the classes ``sroc.SrOsc``,
/// ``sroc.OscDls``, … do the same with their name fixed and list their options in ``help()``.
///
/// ``tick(q, qd, reference)`` returns ``(command, diagnostics)``: joint torques (N·m) or, for the
/// velocity-level controllers, joint velocities (rad/s), and a ``Diagnostics``;
/// ``tick_command(q, qd, reference)`` only the command (the leanest call). A controller
/// keeps the state the algorithm needs between ticks (turning sense, committed escape branch);
/// ``reset()`` forgets it.
#[pyclass(module = "sroc", subclass, frozen)]
pub struct Controller {
    robot: Py<Robot>,
    model: Arc<Model>,
    spec: ControllerSpec,
    kind: CommandKind,
    inner: Mutex<BoxedController>,
}

impl Controller {
    /// A controller from a validated spec on `robot`.
    pub fn build(robot: Py<Robot>, model: Arc<Model>, spec: ControllerSpec) -> PyResult<Self> {
        let entry = Entry::find(&spec.name).map_err(options_error)?;
        let inner = control::from_spec(&spec).map_err(options_error)?;
        Ok(Controller { robot, model, spec, kind: entry.kind, inner: Mutex::new(inner) })
    }
    /// The registered name.
    pub fn spec_name(&self) -> &str {
        &self.spec.name
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (robot, name, **options))]
    fn new(robot: Bound<'_, Robot>, name: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let model = robot.get().model.clone();
        Controller::build(robot.unbind(), model, spec(name, options)?)
    }

    /// One control tick at the measured state ``(q, qd)`` toward ``reference``; returns
    /// ``(command, diagnostics)`` (``command``: shape ``(n,)``, always finite). ``q`` and ``qd``
    /// are read fastest as float64 arrays (lists work too); the reference is used as it is
    /// (validated when it was built).
    fn tick<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        reference: &Bound<'py, TaskReference>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Diagnostics)> {
        let m = &*self.model;
        let state = JointState { q: read_jvec(m, "q", q)?, qd: read_jvec(m, "qd", qd)? };
        let out = self.inner.lock().expect("a controller tick never panics").tick(m, &state, &reference.get().r);
        Ok((out_jvec(py, &out.command, m.dof()), Diagnostics { d: out.diagnostics, kind: out.kind, model: self.model.clone() }))
    }

    /// ``tick`` without the diagnostics: only the command (shape ``(n,)``), the leanest call of
    /// a control loop. (No ``out=``: writing into a caller's array goes through numpy's borrow
    /// checking, which costs more than allocating the 6-element result.)
    fn tick_command<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        reference: &Bound<'py, TaskReference>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = &*self.model;
        let state = JointState { q: read_jvec(m, "q", q)?, qd: read_jvec(m, "qd", qd)? };
        let cmd = self.inner.lock().expect("a controller tick never panics").tick(m, &state, &reference.get().r).command;
        Ok(out_jvec(py, &cmd, m.dof()))
    }

    /// Benchmark support (``bench/bench.py``), not API: the Rust tick at ``(q, qd, reference)``
    /// timed in-process over ``calls`` ticks, in ns per tick (what a Python ``tick`` costs on
    /// top of this is the bindings' overhead).
    fn _bench_tick(
        &self,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        reference: &Bound<'_, TaskReference>,
        calls: usize,
    ) -> PyResult<f64> {
        let m = &*self.model;
        let state = JointState { q: read_jvec(m, "q", q)?, qd: read_jvec(m, "qd", qd)? };
        let r = &reference.get().r;
        let mut c = self.inner.lock().expect("a controller tick never panics");
        let t = std::time::Instant::now();
        for _ in 0..calls {
            std::hint::black_box(c.tick(m, std::hint::black_box(&state), r));
        }
        Ok(t.elapsed().as_nanos() as f64 / calls.max(1) as f64)
    }

    /// Forgets the state kept between ticks (a new controller with the same options).
    fn reset(&self) -> PyResult<()> {
        *self.inner.lock().expect("not poisoned") = control::from_spec(&self.spec).map_err(options_error)?;
        Ok(())
    }

    /// Registered name (``"sr-osc"``, …).
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }
    /// ``"torque"`` or ``"velocity"``.
    #[getter]
    fn kind(&self) -> &'static str {
        kind_name(self.kind)
    }
    /// The robot it controls.
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }
    /// How far ahead (s) the controller wants the reference previewed
    /// (``TaskReference.preview``), or ``None``.
    #[getter]
    fn preview_horizon(&self) -> Option<f64> {
        self.inner.lock().expect("not poisoned").preview_horizon()
    }
    /// The Coulomb friction magnitudes (N·m per joint) the momentum observer has learnt
    /// (``friction="coulomb"``), or ``None`` without that estimate or before the first tick.
    #[getter]
    fn coulomb_estimate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let f = self.inner.lock().expect("not poisoned").coulomb_estimate()?;
        Some(out_jvec(py, &f, self.model.dof()))
    }
    /// The options given (not the defaults: see ``help()`` or ``sroc.controller_options``).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let s = &self.spec;
        let ax = |p: &PerAxis| match p {
            PerAxis::Scalar(x) => vec![*x],
            PerAxis::Axes(a) => a.to_vec(),
        };
        if let Some(v) = &s.kp {
            d.set_item("kp", ax(v))?;
        }
        if let Some(v) = &s.kv {
            d.set_item("kv", ax(v))?;
        }
        for (k, v) in [
            ("null_motion", &s.null_motion),
            ("transition", &s.transition),
            ("damping", &s.damping),
            ("workspace_limit", &s.workspace_limit),
            ("escape", &s.escape),
            ("limits", &s.limits),
            ("posture", &s.posture),
            ("observer", &s.observer),
            ("friction", &s.friction),
            ("zoh", &s.zoh),
        ] {
            if let Some(v) = v {
                d.set_item(k, v)?;
            }
        }
        if let Some(v) = &s.posture_q {
            d.set_item("posture_q", v.clone())?;
        }
        for (k, v) in [
            ("null_gain", s.null_gain),
            ("null_damping", s.null_damping),
            ("blend_inner", s.blend_inner),
            ("lambda", s.lambda),
            ("epsilon", s.epsilon),
            ("sigma0", s.sigma0),
            ("workspace_margin", s.workspace_margin),
            ("escape_gain", s.escape_gain),
            ("escape_damping", s.escape_damping),
            ("preview", s.preview),
            ("headroom", s.headroom),
            ("limit_gain", s.limit_gain),
            ("limit_damping", s.limit_damping),
            ("posture_gain", s.posture_gain),
            ("posture_damping", s.posture_damping),
            ("observer_gain", s.observer_gain),
            ("observer_period", s.observer_period),
            ("friction_velocity", s.friction_velocity),
            ("friction_rate", s.friction_rate),
            ("friction_high_pass", s.friction_high_pass),
            ("friction_max", s.friction_max),
            ("zoh_period", s.zoh_period),
            ("error_length", s.error_length),
        ] {
            if let Some(v) = v {
                d.set_item(k, v)?;
            }
        }
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Controller('{}', robot='{}', options={})", self.spec.name, self.model.name(), self.options(py)?.repr()?))
    }
}

/// The desired pose of the control point a horizon ahead of a ``TaskReference``.
#[pyclass(module = "sroc", frozen)]
#[derive(Clone)]
pub struct Preview {
    pub p: control::Preview,
}

#[pymethods]
impl Preview {
    /// ``Preview(horizon, position, rotation)``: the desired position (3,) and rotation (3×3)
    /// ``horizon`` seconds ahead.
    #[new]
    fn new(horizon: f64, position: &Bound<'_, PyAny>, rotation: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !(horizon.is_finite() && horizon >= 0.0) {
            return Err(value_error("horizon", format!("expected a finite time ≥ 0 s, got {horizon}")));
        }
        Ok(Preview {
            p: control::Preview { horizon, position: vec3("position", position)?, rotation: rotation_matrix("rotation", rotation)? },
        })
    }
    /// Horizon (s).
    #[getter]
    fn horizon(&self) -> f64 {
        self.p.horizon
    }
    /// Desired position then (m).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.position.as_slice())
    }
    /// Desired rotation then (3×3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        crate::convert::out_mat(py, &self.p.rotation, 3, 3)
    }
    fn __repr__(&self) -> String {
        format!("Preview(horizon={}, position={:?})", self.p.horizon, self.p.position.as_slice())
    }
}

/// Desired motion of the control point (base frame): position (m), rotation, twist
/// ``[v; ω]`` (m/s, rad/s), acceleration (m/s², rad/s²) and optionally a ``Preview`` of the pose
/// ahead (used by controllers whose ``preview_horizon`` is not ``None``).
#[pyclass(module = "sroc", frozen)]
#[derive(Clone)]
pub struct TaskReference {
    pub r: control::TaskReference,
}

#[pymethods]
impl TaskReference {
    /// ``TaskReference(position, rotation, velocity=None, acceleration=None, preview=None)``;
    /// velocity and acceleration default to zero.
    #[new]
    #[pyo3(signature = (position, rotation, velocity=None, acceleration=None, preview=None))]
    fn new(
        position: &Bound<'_, PyAny>,
        rotation: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        preview: Option<PyRef<'_, Preview>>,
    ) -> PyResult<Self> {
        let r = rotation_matrix("rotation", rotation)?;
        reference(vec3("position", position)?, r, velocity, acceleration, preview)
    }

    /// From a 4×4 homogeneous pose ``[[R, p], [0, 0, 0, 1]]``.
    #[staticmethod]
    #[pyo3(signature = (pose, velocity=None, acceleration=None, preview=None))]
    fn from_pose(
        pose: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        preview: Option<PyRef<'_, Preview>>,
    ) -> PyResult<Self> {
        let (p, r) = crate::convert::pose("pose", pose)?;
        reference(p, r, velocity, acceleration, preview)
    }

    /// Hold the control point's pose at configuration ``q`` (zero twist and acceleration).
    #[staticmethod]
    fn hold(robot: PyRef<'_, Robot>, q: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = &*robot.model;
        Ok(TaskReference { r: control::TaskReference::hold(m, &read_jvec(m, "q", q)?) })
    }

    /// A copy with ``preview`` (a ``Preview`` or ``None``).
    #[pyo3(signature = (preview))]
    fn with_preview(&self, preview: Option<PyRef<'_, Preview>>) -> Self {
        TaskReference { r: control::TaskReference { preview: preview.map(|p| p.p), ..self.r } }
    }

    /// Desired position (m).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.r.position.as_slice())
    }
    /// Desired rotation (3×3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        crate::convert::out_mat(py, &self.r.rotation, 3, 3)
    }
    /// Desired pose (4×4).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let mut out = vec![0.0; 16];
        crate::convert::fill_pose(&self.r.rotation, &self.r.position, &mut out);
        crate::convert::out_buf(py, &[4, 4], out)
    }
    /// Desired twist ``[v; ω]``.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.r.twist.as_slice())
    }
    /// Desired acceleration ``[a; α]``.
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.r.accel.as_slice())
    }
    /// The pose ahead, or ``None``.
    #[getter]
    fn preview(&self) -> Option<Preview> {
        self.r.preview.map(|p| Preview { p })
    }
    fn __repr__(&self) -> String {
        format!(
            "TaskReference(position={:?}, velocity={:?}, preview={})",
            self.r.position.as_slice(),
            self.r.twist.as_slice(),
            if self.r.preview.is_some() { "yes" } else { "None" }
        )
    }
}

fn reference(
    position: Vec3,
    rotation: Mat3,
    velocity: Option<&Bound<'_, PyAny>>,
    acceleration: Option<&Bound<'_, PyAny>>,
    preview: Option<PyRef<'_, Preview>>,
) -> PyResult<TaskReference> {
    let twist = match velocity {
        Some(v) => vec6("velocity", v)?,
        None => Vec6::zeros(),
    };
    let accel = match acceleration {
        Some(a) => vec6("acceleration", a)?,
        None => Vec6::zeros(),
    };
    Ok(TaskReference { r: control::TaskReference { position, rotation, twist, accel, preview: preview.map(|p| p.p) } })
}

/// What a tick reports besides its command. Cheap to create (the fields are computed when read;
/// the objects come from a free list); ``Controller.tick_command`` skips it altogether.
#[pyclass(module = "sroc", frozen, freelist = 16)]
pub struct Diagnostics {
    pub d: control::Diagnostics,
    pub kind: CommandKind,
    pub model: Arc<Model>,
}

pub fn health_name(h: Health) -> &'static str {
    match h {
        Health::Ok => "ok",
        Health::IllConditioned => "ill-conditioned",
        Health::Singular => "singular",
    }
}

#[pymethods]
impl Diagnostics {
    /// Names of the declared singularities active at this tick.
    #[getter]
    fn active(&self) -> Vec<String> {
        self.model.singularities().iter().enumerate().filter(|(k, _)| self.d.active[*k]).map(|(_, s)| s.name.clone()).collect()
    }
    /// Number of task directions removed.
    #[getter]
    fn removed(&self) -> usize {
        self.d.removed
    }
    /// Task rank used (``m − removed``).
    #[getter]
    fn task_rank(&self) -> usize {
        self.d.task_rank
    }
    /// The null-space part of the command (torque N·m or velocity rad/s, like the command).
    #[getter]
    fn null_command<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out_jvec(py, &self.d.null_command, self.model.dof())
    }
    /// The disturbance torque (N·m) the momentum observer estimates and the command compensates
    /// (zeros unless the controller was built with ``observer="momentum"``).
    #[getter]
    fn disturbance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out_jvec(py, &self.d.disturbance, self.model.dof())
    }
    /// Condition number estimate of the matrix the controller inverts.
    #[getter]
    fn condition(&self) -> f64 {
        self.d.condition
    }
    /// Smallest singular value of the task Jacobian (``nan`` where not computed).
    #[getter]
    fn sigma_min(&self) -> f64 {
        self.d.sigma_min
    }
    /// Blend weight of the fully controlled term (1 outside every region).
    #[getter]
    fn blend(&self) -> f64 {
        self.d.blend
    }
    /// The reference lies beyond the fold of the workspace at the smallest singular pair: out
    /// of reach across a type I singularity, the arm held in the fold (``sr-osc`` with SVD
    /// regions).
    #[getter]
    fn beyond_fold(&self) -> bool {
        self.d.beyond_fold
    }
    /// Position error ``p_d − p`` (m).
    #[getter]
    fn position_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.d.position_error.as_slice())
    }
    /// Orientation error ``δΦ`` (eq. 25).
    #[getter]
    fn orientation_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.d.orientation_error.as_slice())
    }
    /// ``"ok"``, ``"ill-conditioned"`` or ``"singular"``.
    #[getter]
    fn health(&self) -> &'static str {
        health_name(self.d.health)
    }
    /// ``"torque"`` or ``"velocity"``: what the command is.
    #[getter]
    fn kind(&self) -> &'static str {
        kind_name(self.kind)
    }
    fn __repr__(&self) -> String {
        format!(
            "Diagnostics(active={:?}, task_rank={}, health='{}', condition={:e})",
            self.active(),
            self.d.task_rank,
            health_name(self.d.health),
            self.d.condition
        )
    }
}

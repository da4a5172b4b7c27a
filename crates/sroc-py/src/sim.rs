//! Scenarios from Python: `sroc.simulate` (sroc's own closed loop), and `sroc.Scenario` with
//! `sroc.Recorder` for loops closed elsewhere (a MuJoCo plant): the scenario's robot,
//! controller, reference trajectory (with the preview a controller asks for) and rates, and the
//! same per-tick records and `summary.json` fields as `sroc simulate`.

use crate::control::{Controller, Diagnostics, TaskReference};
use crate::convert::{out_buf, out_jvec, read_jvec, value_error, ScenarioError};
use crate::robot::Robot;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyModule};
use sroc::control::Health;
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::MAX_SINGULARITIES;
use sroc::JVec;
use sroc_sim::plant::Integrator;
use sroc_sim::run::{task_orientation_error, task_position_error, Saturation};
use sroc_sim::trajectory::Trajectory;
use sroc_sim::{Record, Simulation, Summary};
use std::path::Path;
use std::sync::{Arc, Mutex};

fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn path_string(p: &Bound<'_, PyAny>) -> PyResult<String> {
    match p.extract::<String>() {
        Ok(s) => Ok(s),
        Err(_) => p.str()?.extract(),
    }
}

fn load(path: &str, controller: Option<&str>) -> PyResult<(sroc_sim::Scenario, Simulation)> {
    let sc = sroc_sim::Scenario::load(Path::new(path)).map_err(scenario_error)?;
    let sim = sc.build(controller).map_err(scenario_error)?;
    Ok((sc, sim))
}

/// `summary.json`'s fields as a dict: the summary, then `scenario` and `robot` (as `sroc
/// simulate` writes them).
fn summary_dict<'py>(py: Python<'py>, summary: &Summary, scenario: &str, robot: &str) -> PyResult<Bound<'py, PyDict>> {
    let text = serde_json::to_string(summary).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let d = PyModule::import(py, "json")?.call_method1("loads", (text,))?.cast_into::<PyDict>()?;
    d.set_item("scenario", scenario)?;
    d.set_item("robot", robot)?;
    Ok(d)
}

fn health_code(h: Health) -> i64 {
    match h {
        Health::Ok => 0,
        Health::IllConditioned => 1,
        Health::Singular => 2,
    }
}

/// The per-tick records as arrays (one row per control tick).
fn timeseries<'py>(py: Python<'py>, sim: &Simulation, rec: &[Record]) -> PyResult<Bound<'py, PyDict>> {
    let n = sim.model.dof();
    let k = rec.len();
    let d = PyDict::new(py);
    let scalar = |f: &dyn Fn(&Record) -> f64| PyArray1::from_vec(py, rec.iter().map(f).collect());
    let joints = |f: &dyn Fn(&Record) -> JVec| out_buf(py, &[k, n], rec.iter().flat_map(|r| f(r).as_slice()[..n].to_vec()).collect());
    let v3 = |f: &dyn Fn(&Record) -> sroc::spatial::Vec3| out_buf(py, &[k, 3], rec.iter().flat_map(|r| f(r).as_slice().to_vec()).collect());
    let m3 = |f: &dyn Fn(&Record) -> sroc::spatial::Mat3| {
        out_buf(py, &[k, 3, 3], rec.iter().flat_map(|r| f(r).transpose().as_slice().to_vec()).collect())
    };
    d.set_item("t", scalar(&|r| r.t))?;
    d.set_item("q", joints(&|r| r.q))?;
    d.set_item("qd", joints(&|r| r.qd))?;
    d.set_item("tau", joints(&|r| r.tau))?;
    d.set_item("position", v3(&|r| r.position))?;
    d.set_item("position_desired", v3(&|r| r.position_desired))?;
    d.set_item("rotation", m3(&|r| r.rotation))?;
    d.set_item("rotation_desired", m3(&|r| r.rotation_desired))?;
    d.set_item("position_error", scalar(&|r| r.position_error))?;
    d.set_item("orientation_error", scalar(&|r| r.orientation_error))?;
    let ns = sim.model.singularities().len().min(MAX_SINGULARITIES);
    let active: Vec<bool> = rec.iter().flat_map(|r| r.active[..ns].to_vec()).collect();
    d.set_item("active", PyArray1::from_vec(py, active).reshape([k, ns])?)?;
    d.set_item("singularity_names", sim.model.singularities().iter().map(|s| s.name.clone()).collect::<Vec<_>>())?;
    d.set_item("in_region", PyArray1::from_vec(py, rec.iter().map(|r| r.in_region).collect()))?;
    d.set_item("task_rank", PyArray1::from_vec(py, rec.iter().map(|r| r.task_rank as i64).collect()))?;
    d.set_item("health", PyArray1::from_vec(py, rec.iter().map(|r| health_code(r.health)).collect()))?;
    d.set_item("linear_accel", scalar(&|r| r.linear_accel))?;
    d.set_item("angular_accel", scalar(&|r| r.angular_accel))?;
    Ok(d)
}

/// Runs a scenario file with sroc's own plant (the loop of ``sroc simulate``), with the GIL
/// released. Returns ``(summary, timeseries)``: the ``summary.json`` fields as a dict, and a
/// dict of arrays with one row per control tick: ``t``, ``q``, ``qd``, ``tau`` (applied),
/// ``position``/``position_desired`` (k×3), ``rotation``/``rotation_desired`` (k×3×3),
/// ``position_error``, ``orientation_error``, ``active`` (k×s bool, columns
/// ``singularity_names``), ``in_region``, ``task_rank``, ``health`` (0 ok, 1 ill-conditioned,
/// 2 singular), ``linear_accel``, ``angular_accel``. ``controller`` overrides the scenario's
/// controller (its options kept).
#[pyfunction]
#[pyo3(signature = (path, controller=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    controller: Option<&str>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let path = path_string(path)?;
    let (sc, mut sim) = load(&path, controller)?;
    let (records, summary) = py.detach(|| sroc_sim::simulate(&mut sim)).map_err(|e| scenario_error(format!("{}: {e}", sc.origin)))?;
    Ok((summary_dict(py, &summary, &sc.name, sim.model.name())?, timeseries(py, &sim, &records)?))
}

/// A scenario file, validated: its robot, initial state, reference trajectory, controller and
/// rates, for closing the loop in another simulator (see ``examples/mujoco/``).
#[pyclass(module = "sroc", frozen)]
pub struct Scenario {
    scenario: sroc_sim::Scenario,
    robot: Py<Robot>,
    plant_robot: Py<Robot>,
    q0: JVec,
    trajectory: Trajectory,
    control_dt: f64,
    plant_dt: f64,
    duration: f64,
    integrator: &'static str,
    saturation: &'static str,
    noise: (f64, f64),
    delay_ticks: usize,
    coulomb: JVec,
    dof: usize,
    path: String,
}

#[pymethods]
impl Scenario {
    /// Reads and validates a scenario file (``sroc.ScenarioError`` naming the key otherwise).
    #[staticmethod]
    fn load(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let path = path_string(path)?;
        let (sc, sim) = load(&path, None)?;
        let Simulation { model, plant, trajectory, duration, control_dt, plant_dt, saturation, noise, delay_ticks, .. } = sim;
        Ok(Scenario {
            dof: model.dof(),
            robot: Py::new(py, Robot { model: Arc::new(model) })?,
            q0: plant.q,
            integrator: match plant.integrator {
                Integrator::Rk4 => "rk4",
                Integrator::SemiImplicitEuler => "semi-implicit-euler",
            },
            coulomb: plant.coulomb,
            plant_robot: Py::new(py, Robot { model: Arc::new(plant.model) })?,
            trajectory,
            control_dt,
            plant_dt,
            duration,
            saturation: match saturation {
                Saturation::AtLimits => "limits",
                Saturation::None => "none",
            },
            noise: (noise.q_std, noise.qd_std),
            delay_ticks,
            scenario: sc,
            path,
        })
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }
    /// Free text.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.description
    }
    /// The controller's robot model.
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }
    /// The plant's model (the robot with the scenario's ``[plant]`` perturbations).
    #[getter]
    fn plant_robot(&self, py: Python<'_>) -> Py<Robot> {
        self.plant_robot.clone_ref(py)
    }
    /// Initial joint positions (the plant starts at rest there).
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out_jvec(py, &self.q0, self.dof)
    }
    /// Simulated time (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.duration
    }
    /// Control period (s).
    #[getter]
    fn control_dt(&self) -> f64 {
        self.control_dt
    }
    /// Plant step (s).
    #[getter]
    fn plant_dt(&self) -> f64 {
        self.plant_dt
    }
    /// Plant steps per control tick.
    #[getter]
    fn substeps(&self) -> usize {
        (self.control_dt / self.plant_dt).round() as usize
    }
    /// Control ticks after the initial one (the run has ``ticks + 1`` records).
    #[getter]
    fn ticks(&self) -> usize {
        (self.duration / self.control_dt).round() as usize
    }
    /// ``"rk4"`` or ``"semi-implicit-euler"``.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.integrator
    }
    /// ``"limits"`` (torques clamped to the robot's limits) or ``"none"``.
    #[getter]
    fn saturation(&self) -> &'static str {
        self.saturation
    }
    /// Measurement noise standard deviations ``(q, qd)``.
    #[getter]
    fn noise(&self) -> (f64, f64) {
        self.noise
    }
    /// Ticks of delay between measurement and actuation.
    #[getter]
    fn delay_ticks(&self) -> usize {
        self.delay_ticks
    }
    /// Coulomb friction of the plant per joint (N·m).
    #[getter]
    fn coulomb<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out_jvec(py, &self.coulomb, self.dof)
    }
    /// The scenario's controller name.
    #[getter]
    fn controller_name(&self) -> &str {
        &self.scenario.controller.name
    }
    /// Time intervals ``(t0, t1)`` of the hold segments.
    #[getter]
    fn holds(&self) -> Vec<(f64, f64)> {
        self.trajectory.holds().to_vec()
    }

    /// The scenario's controller (or ``name`` with the scenario's options) on its robot.
    #[pyo3(signature = (name=None))]
    fn controller(&self, py: Python<'_>, name: Option<&str>) -> PyResult<Controller> {
        // Validated through the scenario (errors name `controller.<key>`), built by the core.
        self.scenario.controller(name).map_err(scenario_error)?;
        let mut spec = self.scenario.controller.clone();
        if let Some(n) = name {
            spec.name = n.to_string();
        }
        let model = self.robot.bind(py).get().model.clone();
        Controller::build(self.robot.clone_ref(py), model, spec)
    }

    /// The reference at time ``t`` (s; clamped to the trajectory), with the pose ``preview``
    /// seconds ahead as its ``Preview`` (pass the controller's ``preview_horizon``; ``None``: no
    /// preview).
    #[pyo3(signature = (t, preview=None))]
    fn reference(&self, py: Python<'_>, t: f64, preview: Option<f64>) -> PyResult<TaskReference> {
        if !t.is_finite() {
            return Err(value_error("t", format!("expected a finite time, got {t}")));
        }
        if let Some(h) = preview {
            if !(h.is_finite() && h >= 0.0) {
                return Err(value_error("preview", format!("expected a finite horizon ≥ 0 s, got {h}")));
            }
        }
        let m = &self.robot.bind(py).get().model;
        Ok(TaskReference { r: self.trajectory.reference_with_preview(m, t, preview) })
    }

    /// A ``Recorder`` of ticks for ``controller`` (a ``Controller`` or a registered name;
    /// default: the scenario's), summarised like ``sroc simulate``'s runs.
    #[pyo3(signature = (controller=None))]
    fn recorder(&self, controller: Option<&Bound<'_, PyAny>>) -> PyResult<Recorder> {
        let name: Option<String> = match controller {
            None => None,
            Some(c) => match c.cast::<Controller>() {
                Ok(c) => Some(c.get().spec_name().to_string()),
                Err(_) => Some(c.extract::<String>()?),
            },
        };
        let (_, sim) = load(&self.path, name.as_deref())?;
        Ok(Recorder { inner: Mutex::new(RecorderState { sim, records: Vec::new(), saturated: 0 }), scenario: self.scenario.name.clone() })
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario('{}', robot='{}', controller='{}', duration={} s)",
            self.scenario.name, self.scenario.robot, self.scenario.controller.name, self.duration
        )
    }
}

struct RecorderState {
    sim: Simulation,
    records: Vec<Record>,
    saturated: usize,
}

/// Per-tick records of a loop closed outside sroc, kept as ``sroc simulate`` keeps its own:
/// ``add()`` once per control tick with the plant's state, the applied torque and the tick's
/// reference and diagnostics; then ``summary()`` (the ``summary.json`` fields, computed by the
/// same code) and ``timeseries()`` (the arrays of ``sroc.simulate``).
#[pyclass(module = "sroc", frozen)]
pub struct Recorder {
    inner: Mutex<RecorderState>,
    scenario: String,
}

#[pymethods]
impl Recorder {
    /// Records one control tick at time ``t``: plant state ``q``, ``qd``; the applied torque
    /// ``tau``; the plant's acceleration ``qdd`` under it (for the control point's acceleration;
    /// ``None``: recorded as 0); the tick's ``reference`` and ``diagnostics``; ``saturated`` if
    /// a torque was clamped.
    #[pyo3(signature = (t, q, qd, tau, reference, diagnostics, qdd=None, saturated=false))]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &self,
        t: f64,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
        reference: PyRef<'_, TaskReference>,
        diagnostics: PyRef<'_, Diagnostics>,
        qdd: Option<&Bound<'_, PyAny>>,
        saturated: bool,
    ) -> PyResult<()> {
        let mut st = self.inner.lock().expect("not poisoned");
        let st = &mut *st;
        let (model, plant) = (&st.sim.model, &st.sim.plant.model);
        let (q, qd, tau) = (read_jvec(plant, "q", q)?, read_jvec(plant, "qd", qd)?, read_jvec(plant, "tau", tau)?);
        let cp = Point::control_point(model);
        let kin = forward_kinematics(plant, &q);
        let (r, p) = kin.point_frame(plant, &cp);
        let (active, in_region) = sroc_sim::run::regions(model, &kin);
        let (linear_accel, angular_accel) = match qdd {
            Some(a) => {
                let a = read_jvec(plant, "qdd", a)?;
                let x = jacobian(plant, &kin, &cp, Expressed::Base) * a + bias_acceleration(plant, &kin, &qd, &cp);
                (x.fixed_rows::<3>(0).norm(), x.fixed_rows::<3>(3).norm())
            }
            None => (0.0, 0.0),
        };
        let axes = model.task_axes();
        let refr = &reference.r;
        st.records.push(Record {
            t,
            q,
            qd,
            tau,
            position: p,
            position_desired: refr.position,
            rotation: r,
            rotation_desired: refr.rotation,
            position_error: task_position_error(&axes, &(refr.position - p)),
            orientation_error: task_orientation_error(&axes, &r, &refr.rotation),
            active,
            in_region,
            health: diagnostics.d.health,
            task_rank: diagnostics.d.task_rank,
            linear_accel,
            angular_accel,
        });
        st.saturated += saturated as usize;
        Ok(())
    }

    /// The ``summary.json`` fields of the recorded ticks (``diagnosis``: why the loop stopped
    /// early, if it did).
    #[pyo3(signature = (diagnosis=None))]
    fn summary<'py>(&self, py: Python<'py>, diagnosis: Option<String>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.inner.lock().expect("not poisoned");
        let s = st.sim.summarise(&st.records, diagnosis, st.saturated);
        summary_dict(py, &s, &self.scenario, st.sim.model.name())
    }

    /// The recorded ticks as arrays (the ``timeseries`` of ``sroc.simulate``).
    fn timeseries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.inner.lock().expect("not poisoned");
        timeseries(py, &st.sim, &st.records)
    }

    fn __len__(&self) -> usize {
        self.inner.lock().expect("not poisoned").records.len()
    }
}

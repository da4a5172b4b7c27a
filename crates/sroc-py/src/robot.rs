//! `sroc.Robot`: a validated model (shared, immutable) and what sroc computes on it. Every
//! state function takes one state (`q` of shape `(n,)`) or a batch (`(m, n)`, one state per
//! row); a batch runs with the GIL released, in parallel over the rows (rayon).

use crate::convert::{
    batch_view, fill_mat, fill_pose, joint_arg, model_error, out_array, out_buf, out_jvec, out_mat, out_small, read_jvec, row, value_error,
    Arg, DynamicsError, Input, RobotFileError,
};
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;
use sroc::dynamics::{coriolis_torque, crba, forward_dynamics, gravity_torque, nonlinear_effects, rnea};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{FrameId, JointKind, LostDirection, Measure, SingularityType};
use sroc::singularity::{classify, measures, region_state};
use sroc::{JVec, Model, MAX_DOF};
use std::sync::Arc;

/// Loads a robot by built-in name, shipped robot-file name or file, its chain cut at `base` /
/// `tip` (URDF link names; see `sroc_io::ChainSelection`).
pub fn resolve(name_or_file: &str, tip: Option<&str>, base: Option<&str>) -> Result<Model, sroc_io::IoError> {
    let chain = sroc_io::ChainSelection { base: base.map(str::to_string), tip: tip.map(str::to_string) };
    sroc_io::resolve_robot_with(name_or_file, &chain)
}

/// Names of the built-in robots.
#[pyfunction]
pub fn builtin_robots() -> Vec<&'static str> {
    sroc::model::robots::NAMES.to_vec()
}

/// A serial robot: an immutable, validated model shared by every controller and thread.
///
/// Load one with ``Robot.load("puma560")`` (built-in names: ``sroc.builtin_robots()``) or
/// ``Robot.load("robots/puma560.toml")`` / ``Robot.load("arm.urdf", tip="tool0")``.
///
/// State functions take ``q`` (and ``qd``, ``qdd``, ``tau``) as float64 arrays of shape ``(n,)``
/// for one state or ``(m, n)`` for ``m`` states (one per row; the batch runs in parallel with the
/// GIL released) and return new arrays. SI units and radians; 6-vectors are ``[v; ω]``; poses
/// and Jacobians are in the base frame at the robot's control point unless ``frame`` says
/// otherwise (``"base"``, ``"flange"``, ``"control_point"`` or a 1-based link frame number).
#[pyclass(module = "sroc", frozen)]
pub struct Robot {
    pub model: Arc<Model>,
}

#[derive(Debug)]
enum Failure {
    Input(String),
    Dynamics(String),
}

impl Failure {
    fn err(self) -> PyErr {
        match self {
            Failure::Input(m) => crate::convert::ModelError::new_err(m),
            Failure::Dynamics(m) => DynamicsError::new_err(m),
        }
    }
}

fn frame_point(model: &Model, frame: Option<&Bound<'_, PyAny>>) -> PyResult<Point> {
    let Some(f) = frame else { return Ok(Point::control_point(model)) };
    if let Ok(s) = f.extract::<String>() {
        return match s.as_str() {
            "control_point" => Ok(Point::control_point(model)),
            "base" => Ok(Point::origin(FrameId::Base)),
            "flange" => Ok(Point::origin(FrameId::Flange)),
            _ => Err(value_error("frame", format!("expected \"control_point\", \"base\", \"flange\" or a link frame number, got \"{s}\""))),
        };
    }
    let k: usize = f.extract().map_err(|_| value_error("frame", "expected a string or a link frame number (1-based, 0 = base)"))?;
    Ok(Point::origin(model.link_frame(k).map_err(model_error)?))
}

/// Rows per parallel task of a batch (a few tens of microseconds of work).
const BLOCK: usize = 128;

/// What a state function computes per state: from the joint-space inputs `x` into one or two
/// row-major result blocks (the second empty when there is one result).
type Kernel<'a> = dyn Fn(&[JVec; 3], &mut [f64], &mut [f64]) -> Result<(), Failure> + Sync + 'a;

impl Robot {
    pub fn new(model: Model) -> Self {
        Robot { model: Arc::new(model) }
    }

    /// Evaluates `f` at one state or over a batch. `args` are the joint-space inputs (name,
    /// object), `shapes` the shape of each result for one state (one or two), `outs` the
    /// caller's `out=` arrays (name, object) if any. A single state reads its inputs by the
    /// fast path and copies its results out of a stack buffer; a batch borrows its inputs,
    /// allocates each result once (or writes into `out=`), and fills it with the GIL released,
    /// blocks of rows in parallel.
    fn eval<'py>(
        &self,
        py: Python<'py>,
        args: &[(&str, &Bound<'py, PyAny>)],
        shapes: &[&[usize]],
        outs: [Option<(&str, &Bound<'py, PyAny>)>; 2],
        f: &Kernel<'_>,
    ) -> PyResult<[Option<Bound<'py, PyAny>>; 2]> {
        let m = &*self.model;
        let size = |k: usize| shapes.get(k).map_or(0, |s| s.iter().product::<usize>());
        let (s0, s1) = (size(0), size(1));
        let mut one = [JVec::zeros(); 3];
        let mut many: [Option<Input<'py>>; 3] = [None, None, None];
        for (k, (what, ob)) in args.iter().enumerate() {
            match joint_arg(m, what, ob)? {
                Arg::One(v) => one[k] = v,
                Arg::Many(a) => many[k] = Some(a),
            }
            if many[k].is_some() != many[0].is_some() {
                return Err(value_error(what, format!("expected the same number of dimensions as {}", args[0].0)));
            }
        }
        let mut results: [Option<Bound<'py, PyAny>>; 2] = [None, None];
        let Some(first) = &many[0] else {
            let mut b0 = [0.0; MAX_DOF * MAX_DOF];
            let mut b1 = [0.0; 6 * MAX_DOF];
            f(&one, &mut b0[..s0], &mut b1[..s1]).map_err(Failure::err)?;
            for (k, data) in [&b0[..s0], &b1[..s1]].into_iter().enumerate().take(shapes.len()) {
                results[k] = Some(match outs[k] {
                    Some((what, ob)) => {
                        out_array(what, ob, shapes[k])?.as_slice_mut().expect("C-contiguous").copy_from_slice(data);
                        ob.clone()
                    }
                    None => out_small(py, shapes[k], data).into_any(),
                });
            }
            return Ok(results);
        };
        let rows = first.shape()[0];
        let dyn_views: Vec<_> = many.iter().flatten().map(|a| a.as_array()).collect();
        let mut views: Vec<ArrayView2<'_, f64>> = Vec::with_capacity(args.len());
        for (k, v) in dyn_views.iter().enumerate() {
            views.push(batch_view(m, args[k].0, v, (k > 0).then_some(rows))?);
        }
        let names: Vec<&str> = args.iter().map(|a| a.0).collect();
        let mut guards = Vec::with_capacity(2);
        for (k, shape) in shapes.iter().enumerate() {
            let mut full = vec![rows];
            full.extend_from_slice(shape);
            let guard = match outs[k] {
                Some((what, ob)) => out_array(what, ob, &full)?,
                None => {
                    let a = PyArrayDyn::<f64>::zeros(py, full, false);
                    results[k] = Some(a.clone().into_any());
                    a.try_readwrite().expect("a new array is writeable")
                }
            };
            if let Some((_, ob)) = outs[k] {
                results[k] = Some(ob.clone());
            }
            guards.push(guard);
        }
        let mut slices = guards.iter_mut().map(|g| g.as_slice_mut().expect("C-contiguous"));
        let o0 = slices.next().expect("one result at least");
        let o1 = slices.next().unwrap_or_default();
        py.detach(|| fill(m, &names, &views, rows, (s0, o0), (s1, o1), f)).map_err(Failure::err)?;
        Ok(results)
    }

    /// [`Robot::eval`] of a function with one result.
    fn eval1<'py>(
        &self,
        py: Python<'py>,
        args: &[(&str, &Bound<'py, PyAny>)],
        shape: &[usize],
        out: Option<&Bound<'py, PyAny>>,
        f: impl Fn(&[JVec; 3], &mut [f64]) -> Result<(), Failure> + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        let [r, _] = self.eval(py, args, &[shape], [out.map(|o| ("out", o)), None], &|x, o, _| f(x, o))?;
        Ok(r.expect("one result"))
    }
}

/// Fills the batch results: `rows` states, blocks of [`BLOCK`] rows in parallel.
fn fill(
    m: &Model,
    names: &[&str],
    views: &[ArrayView2<'_, f64>],
    rows: usize,
    (s0, mut o0): (usize, &mut [f64]),
    (s1, mut o1): (usize, &mut [f64]),
    f: &Kernel<'_>,
) -> Result<(), Failure> {
    let block = |start: usize, count: usize, o0: &mut [f64], o1: &mut [f64]| -> Result<(), Failure> {
        let mut x = [JVec::zeros(); 3];
        for i in 0..count {
            let r = start + i;
            for (k, v) in views.iter().enumerate() {
                x[k] = row(m, names[k], v, r).map_err(Failure::Input)?;
            }
            f(&x, &mut o0[i * s0..(i + 1) * s0], &mut o1[i * s1..(i + 1) * s1]).map_err(|e| match e {
                Failure::Dynamics(s) => Failure::Dynamics(format!("row {r}: {s}")),
                other => other,
            })?;
        }
        Ok(())
    };
    if rows <= BLOCK {
        return block(0, rows, o0, o1);
    }
    let mut blocks = Vec::with_capacity(rows.div_ceil(BLOCK));
    for start in (0..rows).step_by(BLOCK) {
        let count = BLOCK.min(rows - start);
        let (h0, t0) = std::mem::take(&mut o0).split_at_mut(count * s0);
        let (h1, t1) = std::mem::take(&mut o1).split_at_mut(count * s1);
        (o0, o1) = (t0, t1);
        blocks.push((start, count, h0, h1));
    }
    blocks.into_par_iter().try_for_each(|(start, count, h0, h1)| block(start, count, h0, h1))
}

#[pymethods]
impl Robot {
    /// Loads a robot: a built-in name (``sroc.builtin_robots()``), a TOML robot file or a URDF.
    /// ``tip`` (and ``base``) name the URDF links that end (and start) the controlled chain
    /// (joints past the tip, e.g. fingers, are locked as payload; default: the
    /// file's own control point, for a URDF the end of its serial chain).
    #[staticmethod]
    #[pyo3(signature = (name_or_path, tip=None, base=None))]
    fn load(name_or_path: &Bound<'_, PyAny>, tip: Option<&str>, base: Option<&str>) -> PyResult<Robot> {
        let s: String = match name_or_path.extract::<String>() {
            Ok(s) => s,
            Err(_) => name_or_path.str()?.extract()?, // pathlib.Path
        };
        resolve(&s, tip, base).map(Robot::new).map_err(|e| RobotFileError::new_err(e.to_string()))
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }
    /// Number of joints ``n``.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }
    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }
    /// ``"revolute"`` or ``"prismatic"`` per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.model
            .joints()
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            })
            .collect()
    }
    /// Position, velocity and torque limits (``inf`` where there is none).
    #[getter]
    fn limits(&self) -> Limits {
        let j = self.model.joints();
        let col = |f: fn(&sroc::model::Limits) -> f64| j.iter().map(|j| f(&j.limits)).collect::<Vec<_>>();
        Limits { lower: col(|l| l.lower), upper: col(|l| l.upper), velocity: col(|l| l.velocity), torque: col(|l| l.torque) }
    }
    /// Link-side armature ``G² J_m`` per joint (added to the diagonal of ``A(q)``).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model.joints().iter().map(|j| j.armature()).collect())
    }
    /// Link-side viscous friction coefficient ``B`` per joint (friction torque ``−B q̇``).
    #[getter]
    fn viscous<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model.joints().iter().map(|j| j.viscous).collect())
    }
    /// Gravity acceleration in the base frame (m/s²).
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.gravity().as_slice())
    }
    /// Name of the control point.
    #[getter]
    fn control_point(&self) -> String {
        self.model.control_point().name.clone()
    }
    /// Controlled task directions, from ``["vx", "vy", "vz", "wx", "wy", "wz"]``.
    #[getter]
    fn task_axes(&self) -> Vec<&'static str> {
        let names = ["vx", "vy", "vz", "wx", "wy", "wz"];
        (0..6).filter(|k| self.model.task_axes().0[*k]).map(|k| names[k]).collect()
    }
    /// Named poses: ``{name: q}``.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in self.model.poses() {
            d.set_item(&p.name, PyArray1::from_slice(py, &p.q))?;
        }
        Ok(d)
    }
    /// The named pose ``name`` (``sroc.ModelError`` listing the known ones otherwise).
    fn pose<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.model.pose(name).map_err(model_error)?;
        Ok(out_jvec(py, &q, self.model.dof()))
    }
    /// The declared singularity catalog (empty: the SVD identifies singular directions).
    #[getter]
    fn catalog(&self) -> Vec<SingularityDecl> {
        self.model.singularities().iter().map(SingularityDecl::from).collect()
    }

    /// Pose ``[[R, p], [0, 0, 0, 1]]`` (4×4, base frame) of the control point, or of ``frame``;
    /// ``(m, 4, 4)`` for a batch. ``out``: an array of the result's shape to write into (float64,
    /// C-contiguous), returned.
    #[pyo3(signature = (q, frame=None, *, out=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let pt = frame_point(m, frame)?;
        self.eval1(py, &[("q", q)], &[4, 4], out, |x, out| {
            let (r, p) = forward_kinematics(m, &x[0]).point_frame(m, &pt);
            fill_pose(&r, &p, out);
            Ok(())
        })
    }

    /// Geometric Jacobian (6×n, rows ``[v; ω]``) of the control point, or of ``frame``'s origin,
    /// in the base frame (``local=True``: in the point's own frame); ``(m, 6, n)`` for a batch.
    /// ``out``: as for ``fk``.
    #[pyo3(signature = (q, frame=None, local=false, *, out=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        local: bool,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        let pt = frame_point(m, frame)?;
        let ex = if local { Expressed::Local } else { Expressed::Base };
        self.eval1(py, &[("q", q)], &[6, n], out, |x, out| {
            let j = jacobian(m, &forward_kinematics(m, &x[0]), &pt, ex);
            fill_mat(&j, 6, n, out);
            Ok(())
        })
    }

    /// ``(fk(q, frame), jacobian(q, frame, local))`` from one forward-kinematics pass per state:
    /// ``(4×4, 6×n)``, or ``((m, 4, 4), (m, 6, n))`` for a batch (GIL released, rows in
    /// parallel, each result allocated once). Equal to the separate calls bit for bit.
    /// ``out``: a tuple ``(T, J)`` of arrays of the results' shapes to write into, returned.
    #[pyo3(signature = (q, frame=None, local=false, *, out=None))]
    fn fk_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        local: bool,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let m = &*self.model;
        let n = m.dof();
        let pt = frame_point(m, frame)?;
        let ex = if local { Expressed::Local } else { Expressed::Base };
        let pair = match out {
            None => None,
            Some(o) => {
                let t = o.cast::<PyTuple>().ok().filter(|t| t.len() == 2).ok_or_else(|| {
                    value_error("out", format!("expected a tuple (T, J) of two float64 arrays, got {}", crate::convert::describe(o)))
                })?;
                Some((t.get_item(0)?, t.get_item(1)?))
            }
        };
        let outs = match &pair {
            None => [None, None],
            Some((t, j)) => [Some(("out[0]", t)), Some(("out[1]", j))],
        };
        let [t, j] = self.eval(py, &[("q", q)], &[&[4, 4], &[6, n]], outs, &|x, t, j| {
            let kin = forward_kinematics(m, &x[0]);
            let (r, p) = kin.point_frame(m, &pt);
            fill_pose(&r, &p, t);
            fill_mat(&jacobian(m, &kin, &pt, ex), 6, n, j);
            Ok(())
        })?;
        Ok((t.expect("two results"), j.expect("two results")))
    }

    /// Joint-space inertia ``A(q)`` (n×n, armature included). ``out``: as for ``fk``.
    #[pyo3(signature = (q, *, out=None))]
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q)], &[n, n], out, |x, out| {
            fill_mat(&crba(m, &x[0]), n, n, out);
            Ok(())
        })
    }

    /// Gravity torque ``g(q)`` (n). ``out``: as for ``fk``.
    #[pyo3(signature = (q, *, out=None))]
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q)], &[n], out, |x, out| {
            out.copy_from_slice(&gravity_torque(m, &x[0]).as_slice()[..n]);
            Ok(())
        })
    }

    /// Coriolis and centrifugal torque ``b(q, q̇)`` (n). ``out``: as for ``fk``.
    #[pyo3(signature = (q, qd, *, out=None))]
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q), ("qd", qd)], &[n], out, |x, out| {
            out.copy_from_slice(&coriolis_torque(m, &x[0], &x[1]).as_slice()[..n]);
            Ok(())
        })
    }

    /// ``b(q, q̇) + g(q)`` (n). ``out``: as for ``fk``.
    #[pyo3(signature = (q, qd, *, out=None))]
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q), ("qd", qd)], &[n], out, |x, out| {
            out.copy_from_slice(&nonlinear_effects(m, &x[0], &x[1]).as_slice()[..n]);
            Ok(())
        })
    }

    /// Inverse dynamics ``τ = A(q) q̈ + b(q, q̇) + g(q)`` (n; friction not included). ``out``: as
    /// for ``fk``.
    #[pyo3(signature = (q, qd, qdd, *, out=None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q), ("qd", qd), ("qdd", qdd)], &[n], out, |x, out| {
            out.copy_from_slice(&rnea(m, &x[0], &x[1], &x[2]).as_slice()[..n]);
            Ok(())
        })
    }

    /// Forward dynamics ``q̈ = A⁻¹(τ − b − g − B q̇)`` (n; viscous friction included). ``out``:
    /// as for ``fk``.
    #[pyo3(signature = (q, qd, tau, *, out=None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &*self.model;
        let n = m.dof();
        self.eval1(py, &[("q", q), ("qd", qd), ("tau", tau)], &[n], out, |x, out| {
            let a = forward_dynamics(m, &x[0], &x[1], &x[2]).map_err(|e| Failure::Dynamics(e.to_string()))?;
            out.copy_from_slice(&a.as_slice()[..n]);
            Ok(())
        })
    }

    /// Generic singularity measures of the task Jacobian at one configuration.
    fn measures(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<Measures> {
        let m = &*self.model;
        let q = read_jvec(m, "q", q)?;
        let ms = measures(m, &forward_kinematics(m, &q));
        let (t, n) = (ms.task.m, m.dof());
        let names = ["vx", "vy", "vz", "wx", "wy", "wz"];
        Ok(Measures {
            s: ms.s,
            manipulability: ms.manipulability,
            sigma_min: ms.sigma_min,
            condition: ms.condition,
            singular_values: PyArray1::from_slice(py, &ms.svd.sigma.as_slice()[..t.min(n)]).into_any().unbind(),
            u: out_mat(py, &ms.svd.u, t, t).into_any().unbind(),
            v: out_mat(py, &ms.svd.v, n, n).into_any().unbind(),
            task_jacobian: out_mat(py, &ms.task.j, t, n).into_any().unbind(),
            task_rows: ms.task.rows[..t].iter().map(|k| names[*k].to_string()).collect(),
        })
    }

    /// Everything ``sroc singularities`` reports at one configuration: the measures, the lost
    /// task directions and null motions at singular-value tolerance ``tol``, and each declared
    /// singularity's value, region, lost direction and (when it holds exactly) numerical type.
    #[pyo3(signature = (q, tol=1e-6))]
    fn singularities(&self, py: Python<'_>, q: &Bound<'_, PyAny>, tol: f64) -> PyResult<Singularities> {
        let m = &*self.model;
        let n = m.dof();
        if !(tol.is_finite() && tol > 0.0) {
            return Err(value_error("tol", format!("expected a finite positive singular-value tolerance, got {tol}")));
        }
        let q = read_jvec(m, "q", q)?;
        let kin = forward_kinematics(m, &q);
        let ms = measures(m, &kin);
        let st = region_state(m, &kin);
        let (dirs, nd) = ms.degenerate_directions(tol);
        let (nulls, nn) = ms.null_motions(tol);
        let mut d = Vec::with_capacity(nd * 6);
        for x in &dirs[..nd] {
            d.extend_from_slice(x.as_slice());
        }
        let mut v = Vec::with_capacity(nn * n);
        for x in &nulls[..nn] {
            v.extend_from_slice(&x.as_slice()[..n]);
        }
        let entries = st
            .entries()
            .iter()
            .map(|e| {
                let decl = &m.singularities()[e.index];
                let exact = e.value.abs() < 1e-6 * (1.0 + decl.threshold);
                let c = exact.then(|| classify(m, &q, decl, tol));
                SingularityEntry {
                    name: decl.name.clone(),
                    r#type: type_name(decl.kind),
                    boundary: decl.boundary,
                    measure: e.value,
                    threshold: decl.threshold,
                    active: e.active,
                    direction: PyArray1::from_slice(py, e.direction_base.as_slice()).into_any().unbind(),
                    frame: frame_name(decl.frame),
                    associated_joint: decl.associated_joint + 1,
                    classified_type: c.map(|c| type_name(c.kind)),
                    escape_rate: c.map(|c| c.escape_rate),
                    turn_rate: c.map(|c| c.turn_rate),
                }
            })
            .collect::<Vec<_>>();
        let t = ms.task.m;
        Ok(Singularities {
            measure_kind: if t == n { "det J_t" } else { "det(J_t J_t^T)" },
            measure: ms.s,
            manipulability: ms.manipulability,
            sigma_min: ms.sigma_min,
            condition: ms.condition,
            singular_values: PyArray1::from_slice(py, &ms.svd.sigma.as_slice()[..t.min(n)]).into_any().unbind(),
            rank_loss: ms.svd.rank_loss(tol),
            lost_directions: out_buf(py, &[nd, 6], d).into_any().unbind(),
            null_motions: out_buf(py, &[nn, n], v).into_any().unbind(),
            catalog: if m.singularities().is_empty() { "svd" } else { "declared" },
            entries: PyList::new(py, entries)?.unbind(),
            tol,
        })
    }

    /// The robot as a MuJoCo model (MJCF text, as ``sroc export mjcf`` writes it): bodies in
    /// sroc's joint frames (``qpos = q``), armature, damping, inertials, torque-limited motors
    /// (``ctrl`` = joint torque), sites ``control_point`` and ``flange``; contacts disabled.
    #[pyo3(signature = (timestep=2e-4, integrator="RK4", visual=true))]
    fn to_mjcf(&self, timestep: f64, integrator: &str, visual: bool) -> PyResult<String> {
        let o = sroc_io::mjcf::MjcfOptions { timestep, integrator: integrator.to_string(), visual };
        sroc_io::mjcf::to_mjcf(&self.model, &o).map_err(|e| crate::convert::SrocError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot('{}', dof={}, control_point='{}', singularities=[{}])",
            self.model.name(),
            self.model.dof(),
            self.model.control_point().name,
            self.model.singularities().iter().map(|d| format!("'{}'", d.name)).collect::<Vec<_>>().join(", ")
        )
    }
}

fn type_name(t: SingularityType) -> &'static str {
    match t {
        SingularityType::I => "I",
        SingularityType::II => "II",
    }
}

fn frame_name(f: FrameId) -> String {
    match f {
        FrameId::Base => "0".into(),
        FrameId::Link(k) => k.to_string(),
        FrameId::Flange => "flange".into(),
    }
}

/// Joint limits, one entry per joint (``inf`` where there is none).
#[pyclass(module = "sroc", frozen, get_all)]
pub struct Limits {
    /// Lower position limits (rad or m).
    pub lower: Vec<f64>,
    /// Upper position limits.
    pub upper: Vec<f64>,
    /// Velocity limits ``|q̇| ≤ velocity``.
    pub velocity: Vec<f64>,
    /// Torque limits ``|τ| ≤ torque``.
    pub torque: Vec<f64>,
}

#[pymethods]
impl Limits {
    fn __repr__(&self) -> String {
        format!("Limits(lower={:?}, upper={:?}, velocity={:?}, torque={:?})", self.lower, self.upper, self.velocity, self.torque)
    }
}

/// One declared singularity of a robot's catalog.
#[pyclass(module = "sroc", frozen, get_all)]
pub struct SingularityDecl {
    /// Name (``elbow``, ``head``, ``wrist``).
    pub name: String,
    /// ``"I"`` or ``"II"`` (the paper's §4).
    pub r#type: &'static str,
    /// On the workspace boundary (a software workspace limit applies).
    pub boundary: bool,
    /// Region threshold ``s0``: active when ``|s(q)| ≤ s0``.
    pub threshold: f64,
    /// Singular frame: ``"0"`` (base), ``"k"`` (link frame k) or ``"flange"``.
    pub frame: String,
    /// Associated joint, 1-based.
    pub associated_joint: usize,
    /// The closed-form factor ``s(q)``, in words.
    pub measure: String,
    /// The lost direction, in words.
    pub direction: String,
}

impl From<&sroc::model::SingularityDecl> for SingularityDecl {
    fn from(d: &sroc::model::SingularityDecl) -> Self {
        let measure = match d.measure {
            Measure::JointSine { joint, offset, scale } => format!("{scale} * sin(q{} + {offset})", joint + 1),
            Measure::PointCoordinate { frame, axis, scale } => {
                format!("{scale} * {} of the control point in frame {}", ["x", "y", "z"][axis], frame_name(frame))
            }
            Measure::LinkPointCoordinate { link, point, frame, axis, offset, scale } => format!(
                "{scale} * ({} of the point {:?} of frame {} in frame {} - {offset})",
                ["x", "y", "z"][axis],
                point.as_slice(),
                frame_name(link),
                frame_name(frame)
            ),
            Measure::TaskDeterminant => "det J_t".into(),
            Measure::SigmaMin => "sigma_min".into(),
        };
        let direction = match d.direction {
            LostDirection::InFrame(v) => format!("{:?} in frame {}", v.as_slice(), frame_name(d.frame)),
            LostDirection::ScrewInFrame(v) => format!("{:?} in frame {} about its origin", v.as_slice(), frame_name(d.frame)),
            LostDirection::TowardControlPoint { from } => format!("toward the control point from frame {}", frame_name(from)),
            LostDirection::LinearBlock { joints } => format!("the translation joints 1..{joints} reach least"),
            LostDirection::Svd => "the last left singular vector".into(),
        };
        SingularityDecl {
            name: d.name.clone(),
            r#type: type_name(d.kind),
            boundary: d.boundary,
            threshold: d.threshold,
            frame: frame_name(d.frame),
            associated_joint: d.associated_joint + 1,
            measure,
            direction,
        }
    }
}

#[pymethods]
impl SingularityDecl {
    fn __repr__(&self) -> String {
        format!("SingularityDecl('{}', type={}, threshold={}, s(q) = {})", self.name, self.r#type, self.threshold, self.measure)
    }
}

/// Generic singularity measures of the task Jacobian ``J_t`` (the controlled rows).
#[pyclass(module = "sroc", frozen, get_all)]
pub struct Measures {
    /// ``det J_t`` (square task) or ``det(J_t J_tᵀ)``.
    pub s: f64,
    /// Yoshikawa manipulability ``√det(J_t J_tᵀ)``.
    pub manipulability: f64,
    /// Smallest singular value.
    pub sigma_min: f64,
    /// Condition number (``inf`` at a singularity).
    pub condition: f64,
    /// Singular values, descending.
    pub singular_values: Py<PyAny>,
    /// Left singular vectors ``U`` (m×m, columns; rows in task-row order).
    pub u: Py<PyAny>,
    /// Right singular vectors ``V`` (n×n, columns).
    pub v: Py<PyAny>,
    /// The task Jacobian ``J_t`` (m×n).
    pub task_jacobian: Py<PyAny>,
    /// Which rows of ``[vx vy vz wx wy wz]`` the task has.
    pub task_rows: Vec<String>,
}

#[pymethods]
impl Measures {
    fn __repr__(&self) -> String {
        format!(
            "Measures(s={:e}, manipulability={:e}, sigma_min={:e}, condition={:e})",
            self.s, self.manipulability, self.sigma_min, self.condition
        )
    }
}

/// The singularity report at one configuration (the fields of ``sroc singularities --json``).
#[pyclass(module = "sroc", frozen, get_all)]
pub struct Singularities {
    /// ``"det J_t"`` or ``"det(J_t J_t^T)"``.
    pub measure_kind: &'static str,
    /// Its value.
    pub measure: f64,
    /// Manipulability.
    pub manipulability: f64,
    /// Smallest singular value.
    pub sigma_min: f64,
    /// Condition number (``inf`` at a singularity).
    pub condition: f64,
    /// Singular values, descending.
    pub singular_values: Py<PyAny>,
    /// Number of singular values below ``tol``.
    pub rank_loss: usize,
    /// Lost task directions (k×6, base frame, unit ``[v; ω]``).
    pub lost_directions: Py<PyAny>,
    /// Joint motions that produce no task motion (k×n, unit).
    pub null_motions: Py<PyAny>,
    /// ``"declared"`` (the robot's catalog) or ``"svd"`` (none declared).
    pub catalog: &'static str,
    /// One ``SingularityEntry`` per declared singularity.
    pub entries: Py<PyList>,
    /// The singular-value tolerance used.
    pub tol: f64,
}

#[pymethods]
impl Singularities {
    /// Names of the declared singularities whose region the configuration is in.
    #[getter]
    fn active(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        let mut out = Vec::new();
        for e in self.entries.bind(py).iter() {
            let e = e.cast_into::<SingularityEntry>()?;
            if e.get().active {
                out.push(e.get().name.clone());
            }
        }
        Ok(out)
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Singularities({}={:e}, sigma_min={:e}, rank_loss={}, active={:?})",
            self.measure_kind,
            self.measure,
            self.sigma_min,
            self.rank_loss,
            self.active(py)?
        ))
    }
}

/// One declared singularity evaluated at a configuration.
#[pyclass(module = "sroc", frozen, get_all)]
pub struct SingularityEntry {
    /// Name.
    pub name: String,
    /// Declared type, ``"I"`` or ``"II"``.
    pub r#type: &'static str,
    /// On the workspace boundary.
    pub boundary: bool,
    /// ``s_k(q)``.
    pub measure: f64,
    /// ``s0_k``.
    pub threshold: f64,
    /// ``|s_k| ≤ s0_k``.
    pub active: bool,
    /// Lost direction, base frame, unit ``[v; ω]`` (6,).
    pub direction: Py<PyAny>,
    /// Singular frame (``"0"``, ``"k"`` or ``"flange"``).
    pub frame: String,
    /// Associated joint (1-based).
    pub associated_joint: usize,
    /// Type found by the numerical test (only where the singularity holds exactly), else ``None``.
    pub classified_type: Option<&'static str>,
    /// Escape rate of the numerical test.
    pub escape_rate: Option<f64>,
    /// Turn rate of the numerical test.
    pub turn_rate: Option<f64>,
}

#[pymethods]
impl SingularityEntry {
    fn __repr__(&self) -> String {
        format!("SingularityEntry('{}', measure={:e}, threshold={}, active={})", self.name, self.measure, self.threshold, self.active)
    }
}

//! numpy in and out: every array argument is read as float64, its shape checked, and joint
//! vectors validated by [`Model::joint_vector`] (length, finiteness), whose message is the
//! Python error's.
//!
//! Fast paths (the per-call cost of a 1 kHz loop): a single joint vector given as a 1-D float64
//! array is read element by element ([`fast_jvec`]: no borrow registry, no temporary), a list or
//! tuple of numbers directly; a batch (2-D float64 array) is borrowed, not copied. Anything else
//! array-like is converted once by `numpy.asarray`. Single results are new arrays copied from a
//! stack buffer; batch results are written in place into arrays allocated once (`numpy.zeros`:
//! the zero pages are mapped lazily, so nothing is written twice) or into the caller's `out=`
//! arrays ([`out_array`]).

use numpy::ndarray::{ArrayView2, ArrayViewD, Axis, Ix2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods, PyReadwriteArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use sroc::spatial::{Mat3, Vec3};
use sroc::{JVec, Model, MAX_DOF};

create_exception!(sroc, SrocError, PyValueError, "Base class of sroc's errors (a ValueError); the message is the library's.");
create_exception!(
    sroc,
    ModelError,
    SrocError,
    "A robot model or a joint-space vector is invalid (length, non-finite entry, unknown pose)."
);
create_exception!(sroc, OptionsError, SrocError, "A controller option is unknown or out of range, or the controller name is unknown.");
create_exception!(
    sroc,
    RobotFileError,
    SrocError,
    "A robot file (TOML, URDF) cannot be read or is invalid; the message names the file and key."
);
create_exception!(sroc, ScenarioError, SrocError, "A scenario file cannot be read or is invalid; the message names the file and key.");
create_exception!(sroc, DynamicsError, SrocError, "The dynamics failed (e.g. a joint-space inertia that is not positive definite).");

/// Any array-like argument, read as float64.
pub type Input<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// A [`sroc::ModelError`] as a Python `sroc.ModelError`.
pub fn model_error(e: sroc::ModelError) -> PyErr {
    ModelError::new_err(e.to_string())
}

/// A `ValueError` naming the argument.
pub fn value_error(what: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{what}: {message}"))
}

/// `(4, 4)`, `(6,)`: a shape as Python writes it.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}

/// What an argument is, for error messages: `an array of dtype float32 and shape (3,)`, `a str`.
pub fn describe(ob: &Bound<'_, PyAny>) -> String {
    if let Ok(a) = ob.cast::<PyUntypedArray>() {
        let dtype = a.dtype().str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
        return format!("an array of dtype {dtype} and shape {}", shape_str(a.shape()));
    }
    let name = ob.get_type().name().map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
    format!("a {name}")
}

/// Any array-like argument as float64 (`numpy.asarray` unless it is a float64 array already);
/// a failed conversion is a `ValueError` naming the argument.
pub fn input<'py>(what: &str, ob: &Bound<'py, PyAny>) -> PyResult<Input<'py>> {
    ob.extract::<Input<'py>>().map_err(|e| {
        let e = e.value(ob.py()).to_string();
        value_error(what, format!("expected an array of numbers (read as float64), got {}: {e}", describe(ob)))
    })
}

/// The fast reading of one joint vector: a 1-D float64 array (any strides) read element by
/// element, or a list or tuple of numbers; `None` for anything else (then [`input`] converts
/// it, and reports shape errors). Validated like [`jvec`].
pub fn fast_jvec(model: &Model, what: &str, ob: &Bound<'_, PyAny>) -> Option<PyResult<JVec>> {
    let mut buf = [0.0; MAX_DOF];
    let len;
    if let Ok(a) = ob.cast::<PyArray1<f64>>() {
        len = a.len();
        if len > MAX_DOF {
            return None;
        }
        for (i, b) in buf[..len].iter_mut().enumerate() {
            *b = a.get_owned(i)?;
        }
    } else if let Ok(l) = ob.cast::<PyList>() {
        len = l.len();
        if len > MAX_DOF {
            return None;
        }
        for (b, x) in buf.iter_mut().zip(l.iter()) {
            *b = x.extract::<f64>().ok()?;
        }
    } else if let Ok(t) = ob.cast::<PyTuple>() {
        len = t.len();
        if len > MAX_DOF {
            return None;
        }
        for (b, x) in buf.iter_mut().zip(t.iter()) {
            *b = x.extract::<f64>().ok()?;
        }
    } else {
        return None;
    }
    Some(model.joint_vector(what, &buf[..len]).map_err(model_error))
}

/// One joint vector from any array-like argument ([`fast_jvec`], else [`input`] and [`jvec`]).
pub fn read_jvec(model: &Model, what: &str, ob: &Bound<'_, PyAny>) -> PyResult<JVec> {
    match fast_jvec(model, what, ob) {
        Some(r) => r,
        None => jvec(model, what, &input(what, ob)?),
    }
}

/// A joint-space argument: one state or a batch (2-D, borrowed).
pub enum Arg<'py> {
    One(JVec),
    Many(Input<'py>),
}

/// A joint-space argument of shape `(n,)` or `(m, n)`; anything else is an error naming it.
pub fn joint_arg<'py>(model: &Model, what: &str, ob: &Bound<'py, PyAny>) -> PyResult<Arg<'py>> {
    if let Some(r) = fast_jvec(model, what, ob) {
        return r.map(Arg::One);
    }
    let a = input(what, ob)?;
    match a.ndim() {
        1 => jvec(model, what, &a).map(Arg::One),
        2 => Ok(Arg::Many(a)),
        _ => Err(value_error(what, format!("expected shape ({n},) or (m, {n}) (one state per row), got {:?}", a.shape(), n = model.dof()))),
    }
}

/// The caller's `out=` array: float64, exactly `shape`, C-contiguous, writeable and not shared
/// with an input (each a `ValueError` naming it). Borrowed for writing until the guard drops.
pub fn out_array<'py>(what: &str, ob: &Bound<'py, PyAny>, shape: &[usize]) -> PyResult<PyReadwriteArrayDyn<'py, f64>> {
    let Ok(a) = ob.cast::<PyArrayDyn<f64>>() else {
        return Err(value_error(what, format!("expected a float64 array of shape {}, got {}", shape_str(shape), describe(ob))));
    };
    if a.shape() != shape {
        return Err(value_error(what, format!("expected shape {}, got {}", shape_str(shape), shape_str(a.shape()))));
    }
    if !a.is_c_contiguous() {
        return Err(value_error(what, "expected a C-contiguous array (e.g. numpy.empty(shape)), got a strided view"));
    }
    a.try_readwrite().map_err(|e| value_error(what, format!("cannot write into it: {e} (read-only, or the same memory as an input)")))
}

/// A new array of `shape` copied from the row-major `data` (a single state's result).
pub fn out_small<'py>(py: Python<'py>, shape: &[usize], data: &[f64]) -> Bound<'py, PyArrayDyn<f64>> {
    use numpy::ToPyArray;
    ArrayViewD::from_shape(shape, data).expect("buffer length matches shape").to_pyarray(py)
}

/// A joint vector (1-D, one finite value per joint).
pub fn jvec(model: &Model, what: &str, a: &Input<'_>) -> PyResult<JVec> {
    let v = a.as_array();
    if v.ndim() != 1 {
        return Err(value_error(what, format!("expected a 1-D array of {} joint values, got shape {:?}", model.dof(), v.shape())));
    }
    match v.as_slice() {
        Some(s) => model.joint_vector(what, s),
        None => model.joint_vector(what, &v.iter().copied().collect::<Vec<_>>()),
    }
    .map_err(model_error)
}

/// The 2-D view of a batch argument with `rows` rows of `n` joint values each.
pub fn batch_view<'a>(model: &Model, what: &str, a: &'a ArrayViewD<'a, f64>, rows: Option<usize>) -> PyResult<ArrayView2<'a, f64>> {
    let n = model.dof();
    let v =
        a.view().into_dimensionality::<Ix2>().map_err(|_| value_error(what, format!("expected shape (m, {n}), got {:?}", a.shape())))?;
    if v.ncols() != n || rows.is_some_and(|r| r != v.nrows()) {
        let m = rows.map_or("m".to_string(), |r| r.to_string());
        return Err(value_error(what, format!("expected shape ({m}, {n}) (one state per row), got {:?}", v.shape())));
    }
    Ok(v)
}

/// Row `i` of a batch as a validated joint vector (read in place when the row is contiguous);
/// errors name the row.
pub fn row(model: &Model, what: &str, v: &ArrayView2<'_, f64>, i: usize) -> Result<JVec, String> {
    let r = v.index_axis(Axis(0), i);
    match r.as_slice() {
        Some(s) => model.joint_vector(what, s),
        None => {
            let mut buf = [0.0; MAX_DOF];
            for (b, x) in buf.iter_mut().zip(r.iter()) {
                *b = *x;
            }
            model.joint_vector(what, &buf[..model.dof()])
        }
    }
    .map_err(|e| format!("row {i}: {e}"))
}

/// A small fixed-shape argument (`(3,)`, `(6,)`, `(3, 3)`, `(4, 4)`) row-major: a float64
/// array of that shape is read element by element, anything else through [`input`]. `Err`
/// carries the shape it had instead, for the caller's message.
fn small(what: &str, ob: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<Result<[f64; 16], Vec<usize>>> {
    let mut buf = [0.0; 16];
    if let Ok(a) = ob.cast::<PyArray1<f64>>() {
        if a.shape() == shape {
            for (i, b) in buf[..shape[0]].iter_mut().enumerate() {
                *b = a.get_owned(i).expect("in bounds");
            }
            return Ok(Ok(buf));
        }
    } else if let Ok(a) = ob.cast::<PyArray2<f64>>() {
        if a.shape() == shape {
            let c = shape[1];
            for (k, b) in buf[..shape[0] * c].iter_mut().enumerate() {
                *b = a.get_owned([k / c, k % c]).expect("in bounds");
            }
            return Ok(Ok(buf));
        }
    }
    let a = input(what, ob)?;
    let v = a.as_array();
    if v.shape() != shape {
        return Ok(Err(v.shape().to_vec()));
    }
    for (b, x) in buf.iter_mut().zip(v.iter()) {
        *b = *x;
    }
    Ok(Ok(buf))
}

/// A 3-vector.
pub fn vec3(what: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    let v = small(what, a, &[3])?.map_err(|s| value_error(what, format!("expected shape (3,), got {s:?}")))?;
    let out = Vec3::from_column_slice(&v[..3]);
    finite(what, out.as_slice())?;
    Ok(out)
}

/// A 6-vector `[linear; angular]`.
pub fn vec6(what: &str, a: &Bound<'_, PyAny>) -> PyResult<sroc::spatial::Vec6> {
    let v = small(what, a, &[6])?.map_err(|s| value_error(what, format!("expected shape (6,) [vx vy vz wx wy wz], got {s:?}")))?;
    let out = sroc::spatial::Vec6::from_column_slice(&v[..6]);
    finite(what, out.as_slice())?;
    Ok(out)
}

fn finite(what: &str, v: &[f64]) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(value_error(what, format!("entry {i}: expected a finite number, got {}", v[i]))),
        None => Ok(()),
    }
}

/// A rotation matrix (3×3, orthonormal with determinant +1 to 1e-6).
pub fn rotation(what: &str, a: &Bound<'_, PyAny>) -> PyResult<Mat3> {
    let v = small(what, a, &[3, 3])?.map_err(|s| value_error(what, format!("expected a 3×3 rotation matrix, got shape {s:?}")))?;
    let r = Mat3::from_row_slice(&v[..9]);
    finite(what, r.transpose().as_slice())?;
    let err = (r.transpose() * r - Mat3::identity()).amax();
    if !(err < 1e-6 && r.determinant() > 0.0) {
        return Err(value_error(what, format!("expected a rotation matrix (RᵀR = I to 1e-6, det R = +1), got |RᵀR − I| = {err:.3e}")));
    }
    Ok(r)
}

/// A 4×4 homogeneous pose `[[R, p], [0, 0, 0, 1]]`.
pub fn pose(what: &str, a: &Bound<'_, PyAny>) -> PyResult<(Vec3, Mat3)> {
    let v = small(what, a, &[4, 4])?.map_err(|s| value_error(what, format!("expected a 4×4 homogeneous transform, got shape {s:?}")))?;
    let at = |i: usize, j: usize| v[4 * i + j];
    let p = Vec3::new(at(0, 3), at(1, 3), at(2, 3));
    finite(what, p.as_slice())?;
    let r = Mat3::from_fn(at);
    let bottom = [at(3, 0), at(3, 1), at(3, 2), at(3, 3)];
    if bottom != [0.0, 0.0, 0.0, 1.0] {
        return Err(value_error(what, format!("expected the last row [0, 0, 0, 1], got {bottom:?}")));
    }
    let err = (r.transpose() * r - Mat3::identity()).amax();
    if !(err < 1e-6 && r.determinant() > 0.0) {
        return Err(value_error(what, format!("expected a rotation block (RᵀR = I to 1e-6, det R = +1), got |RᵀR − I| = {err:.3e}")));
    }
    Ok((p, r))
}

/// The first `n` entries of a joint vector as a new array.
pub fn out_jvec<'py>(py: Python<'py>, v: &JVec, n: usize) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &v.as_slice()[..n])
}

/// A new array of `shape` from a row-major buffer (moved, not copied).
pub fn out_buf<'py>(py: Python<'py>, shape: &[usize], data: Vec<f64>) -> Bound<'py, PyArrayDyn<f64>> {
    numpy::ndarray::ArrayD::from_shape_vec(shape, data).expect("buffer length matches shape").into_pyarray(py)
}

/// The leading `rows × cols` block of a matrix as a new 2-D array.
pub fn out_mat<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArrayDyn<f64>> {
    let mut data = Vec::with_capacity(rows * cols);
    write_mat(m, rows, cols, &mut data);
    out_buf(py, &[rows, cols], data)
}

/// Appends the leading `rows × cols` block of `m`, row-major.
pub fn write_mat<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>, rows: usize, cols: usize, out: &mut Vec<f64>) {
    for r in 0..rows {
        for c in 0..cols {
            out.push(m[(r, c)]);
        }
    }
}

/// Writes the leading `rows × cols` block of `m` row-major into `out` (`rows · cols` long).
pub fn fill_mat<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>, rows: usize, cols: usize, out: &mut [f64]) {
    for r in 0..rows {
        for c in 0..cols {
            out[r * cols + c] = m[(r, c)];
        }
    }
}

/// A homogeneous 4×4 transform, row-major, into `out` (16 long).
pub fn fill_pose(r: &Mat3, p: &Vec3, out: &mut [f64]) {
    for i in 0..3 {
        for j in 0..3 {
            out[4 * i + j] = r[(i, j)];
        }
        out[4 * i + 3] = p[i];
    }
    out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

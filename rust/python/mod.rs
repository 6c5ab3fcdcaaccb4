//! PyO3 bindings: the only code that knows about Python. Thin wrappers over
//! [`crate::simulation::Simulation`], [`crate::params::Params`] and
//! [`crate::cluster::cluster_labels`]; argument checking of array shapes and dtypes happens in
//! `python/rsph/_simulation.py`, every value check in the core ([`crate::params`]).

use crate::dim::{Dim, Dims, Vector, VectorOf, D2};
use crate::error::{ConfigError as CoreConfigError, Diverged, DivergenceKind};
use crate::guard;
use crate::kernel::Kernel;
use crate::math::{Real, Vec2, Vec3};
use crate::outflow::Outflow;
use crate::params::{real_arg, KernelKind, ParamType, ParamValue, Params, Rule};
use crate::physics::damping::DampingZone;
use crate::simulation::{InitialState, Simulation};
use crate::state::{FieldValues, FluidState};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike2, PyReadonlyArray1,
    PyReadonlyArray2,
};
use pyo3::exceptions::{PyAttributeError, PyKeyError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::time::Duration;

// `__module__` is "rsph._core", where the classes live, so they pickle (process pools, Dask).
pyo3::create_exception!(
    rsph._core,
    ConfigError,
    PyValueError,
    "Bad input, raised before any work starts."
);
pyo3::create_exception!(
    rsph._core,
    SimulationDiverged,
    PyRuntimeError,
    "A run that blew up: attributes step, time, particle, reason."
);
pyo3::create_exception!(
    rsph._core,
    InternalError,
    PyRuntimeError,
    "A bug in rsph: a Rust panic, caught and raised as an ordinary exception with its message. \
     The Simulation it happened in refuses further steps."
);

/// Runs `f`, turning a Rust panic into [`InternalError`] (a `PanicException` would be a
/// `BaseException`, which `except Exception` does not catch).
fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "(no message)".to_string());
            Err(InternalError::new_err(format!(
                "internal error (Rust panic): {msg}; please report it with the input that caused it"
            )))
        }
    }
}

fn config_err(e: CoreConfigError) -> PyErr {
    ConfigError::new_err(e.to_string())
}

fn diverged_err(py: Python<'_>, d: &Diverged) -> PyErr {
    let err = SimulationDiverged::new_err(d.to_string());
    let value = err.value(py);
    let reason = match &d.kind {
        DivergenceKind::NonFinite { field } => format!("non-finite {field}"),
        DivergenceKind::DensityRatio { .. } => "density ratio".to_string(),
        DivergenceKind::LeftDomain { .. } => "left domain".to_string(),
    };
    let particle: Option<usize> = (d.particle != usize::MAX).then_some(d.particle);
    let _ = value.setattr("step", d.step);
    let _ = value.setattr("time", d.time);
    let _ = value.setattr("particle", particle);
    let _ = value.setattr("reason", reason);
    err
}

/// The rows of an `(N, D)` array as vectors of dimension `D` (callers check the shape first).
fn to_vecs<const N: usize>(a: &PyReadonlyArray2<'_, f64>) -> Vec<VectorOf<N>>
where
    Dims<N>: Dim,
{
    let v = a.as_array();
    if v.ncols() != N {
        // callers check the shape first (`checked_points`, `rsph.Simulation`); never index out
        return Vec::new();
    }
    (0..v.nrows())
        .map(|i| VectorOf::<N>::from_fn(|c| v[[i, c]]))
        .collect()
}

fn to_vec(a: &Option<PyReadonlyArray1<'_, f64>>) -> Vec<Real> {
    a.as_ref()
        .map(|a| a.as_array().to_vec())
        .unwrap_or_default()
}

/// An `(N, D)` float64 array of `D`-vectors.
fn vec_array<'py, V: Vector>(py: Python<'py>, v: &[V]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v
        .iter()
        .flat_map(|p| (0..V::DIM).map(|c| p.component(c)))
        .collect();
    Array2::from_shape_vec((v.len(), V::DIM), flat)
        .expect("shape matches length")
        .into_pyarray(py)
}

/// Points of 2 or 3 coordinates: the input arrays of the functions that work in both
/// dimensions.
enum Points {
    D2(Vec<Vec2>),
    D3(Vec<Vec3>),
}

/// An `(N, 2)` or `(N, 3)` float64 array from any array-like (lists, float32, int64, …), or a
/// [`ConfigError`] naming `name`.
fn checked_points(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Points> {
    let arr = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|_| {
            let shape = obj
                .getattr("shape")
                .map(|s| s.to_string())
                .unwrap_or_else(|_| obj.get_type().to_string());
            ConfigError::new_err(format!(
                "{name}: must be an (N, 2) or (N, 3) array of real numbers, got {shape}"
            ))
        })?;
    let v = arr.as_array();
    match v.ncols() {
        2 => Ok(Points::D2(
            (0..v.nrows())
                .map(|i| Vec2::new(v[[i, 0]], v[[i, 1]]))
                .collect(),
        )),
        3 => Ok(Points::D3(
            (0..v.nrows())
                .map(|i| Vec3::new(v[[i, 0]], v[[i, 1]], v[[i, 2]]))
                .collect(),
        )),
        c => Err(ConfigError::new_err(format!(
            "{name}: must have shape (N, 2) or (N, 3), got ({}, {c})",
            v.nrows()
        ))),
    }
}

/// [`checked_points`] in the dimension `N` of a simulation: the error names `name`, the shape
/// and the dimension.
fn checked_points_of<const N: usize>(
    name: &str,
    obj: &Bound<'_, PyAny>,
) -> PyResult<Vec<VectorOf<N>>>
where
    Dims<N>: Dim,
{
    let wrong = |cols: usize, rows: usize| {
        ConfigError::new_err(format!(
            "{name}: must have shape (K, {N}) for this {N}D simulation, got ({rows}, {cols})"
        ))
    };
    let pts = checked_points(name, obj)?;
    let (cols, rows) = match &pts {
        Points::D2(v) => (2, v.len()),
        Points::D3(v) => (3, v.len()),
    };
    if cols != N {
        return Err(wrong(cols, rows));
    }
    Ok(match pts {
        Points::D2(v) => v.iter().map(|p| VectorOf::<N>::from_fn(|c| p[c])).collect(),
        Points::D3(v) => v.iter().map(|p| VectorOf::<N>::from_fn(|c| p[c])).collect(),
    })
}

/// A non-negative integer argument, or a [`ConfigError`] naming it (instead of a bare
/// `OverflowError` for `2**64` or `TypeError` for `1.5`).
fn checked_u64(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    let bad = |what: String| {
        ConfigError::new_err(format!(
            "{name}: got {what}; must be an integer in [0, {}]",
            u64::MAX
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad(format!("{obj}")));
    }
    if obj.is_instance_of::<pyo3::types::PyInt>() {
        return obj.extract::<u64>().map_err(|_| bad(format!("{obj}")));
    }
    match obj.call_method0("__index__") {
        // numpy integers and other integer-like objects
        Ok(i) if i.is_instance_of::<pyo3::types::PyInt>() => {
            i.extract::<u64>().map_err(|_| bad(format!("{i}")))
        }
        _ => Err(bad(format!(
            "{} of type {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default(),
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))),
    }
}

/// A Python object as a [`ParamValue`] (no schema knowledge here: the types and rules are
/// checked by [`Params::set`] and [`Params::validate`]).
fn param_value(obj: &Bound<'_, PyAny>) -> ParamValue {
    if obj.is_none() {
        return ParamValue::None;
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return ParamValue::Bool(b.is_true());
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return ParamValue::Int(i);
        }
    }
    if obj.is_instance_of::<PyFloat>() {
        if let Ok(x) = obj.extract::<f64>() {
            return ParamValue::Float(x);
        }
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return ParamValue::Str(s.to_string());
    }
    if let Ok(seq) = obj.cast::<PyList>() {
        return ParamValue::List(seq.iter().map(|x| param_value(&x)).collect());
    }
    if let Ok(seq) = obj.cast::<PyTuple>() {
        return ParamValue::List(seq.iter().map(|x| param_value(&x)).collect());
    }
    // numpy arrays and scalars: `tolist()` gives Python lists, ints, floats or bools
    if let Ok(plain) = obj.call_method0("tolist") {
        let is_plain = plain.is_instance_of::<PyList>()
            || plain.is_instance_of::<PyInt>()
            || plain.is_instance_of::<PyFloat>();
        if is_plain && !plain.is(obj) {
            return param_value(&plain);
        }
    }
    let repr = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<object>".into());
    ParamValue::Other(repr)
}

/// A [`ParamValue`] as a Python object (sequences as tuples).
fn py_value<'py>(py: Python<'py>, v: &ParamValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        ParamValue::None | ParamValue::Other(_) => py.None().into_bound(py),
        ParamValue::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        ParamValue::Int(i) => i.into_pyobject(py)?.into_any(),
        ParamValue::Float(x) => x.into_pyobject(py)?.into_any(),
        ParamValue::Str(s) => PyString::new(py, s).into_any(),
        ParamValue::List(items) => {
            let items: Vec<Bound<'py, PyAny>> = items
                .iter()
                .map(|x| py_value(py, x))
                .collect::<PyResult<_>>()?;
            PyTuple::new(py, items)?.into_any()
        }
    })
}

/// `params` with the keyword arguments `kwargs` set, then validated.
fn with_kwargs(mut params: Params, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let name: String = key.extract()?;
            params
                .set(&name, &param_value(&value))
                .map_err(config_err)?;
        }
    }
    params.validate().map_err(config_err)?;
    Ok(params)
}

/// Solver parameters, validated: every parameter of `parameter_schema()` as a keyword
/// (defaults from the schema), read back as attributes. Immutable; `replace(**kw)` makes a
/// changed copy.
#[pyclass(name = "SolverParams", module = "rsph._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySolverParams {
    inner: Params,
}

#[pymethods]
impl PySolverParams {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: with_kwargs(Params::default(), kwargs)?,
        })
    }

    /// A copy with the given parameters changed (validated again).
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: with_kwargs(self.inner.clone(), kwargs)?,
        })
    }

    /// Every parameter by name, in schema order (sequences as tuples).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in Params::NAMES {
            let v = self.inner.get(name).expect("a declared name");
            d.set_item(*name, py_value(py, &v)?)?;
        }
        Ok(d)
    }

    /// The acoustic CFL number in use: `cfl`, or the integrator's own when `cfl` is None.
    #[getter]
    fn acoustic_cfl(&self) -> f64 {
        self.inner.acoustic_cfl()
    }

    /// The force CFL number in use: `cfl_force`, or the integrator's own when it is None.
    #[getter]
    fn force_cfl(&self) -> f64 {
        self.inner.force_cfl()
    }

    /// Right-hand-side evaluations per step of the integrator.
    #[getter]
    fn evaluations_per_step(&self) -> usize {
        self.inner.integrator.evaluations()
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.inner.get(name) {
            Some(v) => py_value(py, &v),
            None => Err(PyAttributeError::new_err(format!(
                "SolverParams has no parameter {name:?}"
            ))),
        }
    }

    /// Pickling: `SolverParams(**to_dict())`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let rebuild = slf.get_type().getattr("_from_dict")?;
        Ok((rebuild, (slf.get().to_dict(slf.py())?,)))
    }

    /// `SolverParams(**d)` (for pickling).
    #[staticmethod]
    fn _from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        Self::new(Some(d))
    }

    fn __dir__(&self) -> Vec<&'static str> {
        Params::NAMES.to_vec()
    }

    /// `SolverParams(dx=0.01, ...)`, each value as Python writes it.
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let mut items = Vec::with_capacity(Params::NAMES.len());
        for name in Params::NAMES {
            let v = py_value(py, &self.inner.get(name).expect("a declared name"))?;
            items.push(format!("{name}={}", v.repr()?));
        }
        Ok(format!("SolverParams({})", items.join(", ")))
    }
}

/// The parameter schema: one dict per solver parameter (`name`, `type`, `default`, `unit`,
/// `allowed`, `choices`, `group`, `doc`), in declaration order (`rust/params.rs`).
#[pyfunction]
fn parameter_schema(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    Params::schema()
        .into_iter()
        .map(|row| {
            let d = PyDict::new(py);
            d.set_item("name", row.name)?;
            d.set_item("type", row.type_name)?;
            d.set_item("default", py_value(py, &row.default)?)?;
            d.set_item("unit", row.unit)?;
            d.set_item("allowed", row.allowed)?;
            d.set_item("choices", PyTuple::new(py, row.choices)?)?;
            d.set_item("group", row.group.name())?;
            d.set_item("doc", row.doc)?;
            Ok(d)
        })
        .collect()
}

/// Signed distance of `points` (K, 2) or (K, 3) from a wall face (a line in 2D, a plane in
/// 3D) through `face_point` with unit `normal` into the fluid, `(r − r_face)·n`: the one
/// implementation ([`DampingZone::distance`]) that the damping zones and the metrics use.
#[pyfunction]
fn wall_face_distance<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    face_point: Vec<f64>,
    normal: Vec<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    fn distances<const N: usize>(
        pts: &[VectorOf<N>],
        face_point: &[f64],
        normal: &[f64],
    ) -> PyResult<Vec<f64>>
    where
        Dims<N>: Dim,
    {
        if face_point.len() != N || normal.len() != N {
            return Err(ConfigError::new_err(format!(
                "face_point, normal: got {} and {} numbers; the points are {N}D, give {N} each",
                face_point.len(),
                normal.len()
            )));
        }
        let zone = DampingZone::<N> {
            face_point: VectorOf::<N>::from_fn(|c| face_point[c]),
            normal: VectorOf::<N>::from_fn(|c| normal[c]),
            thickness: 0.0,
            beta: 0.0,
        };
        Ok(pts.iter().map(|&p| zone.distance(p)).collect())
    }
    let d = match checked_points("points", points)? {
        Points::D2(v) => distances::<2>(&v, &face_point, &normal)?,
        Points::D3(v) => distances::<3>(&v, &face_point, &normal)?,
    };
    Ok(d.into_pyarray(py))
}

/// Python names of the registered per-particle fields ([`crate::state`]; the same in 2D
/// and 3D).
fn field_names() -> Vec<&'static str> {
    FluidState::<2>::INFO.iter().map(|f| f.python).collect()
}

/// The solver in its dimension (taken from the shape of `fluid_positions`).
enum Sim {
    D2(Simulation<2>),
    D3(Simulation<3>),
}

/// `$body` with `$s` bound to the simulation of either dimension (one generic
/// implementation, two instances).
macro_rules! with_sim {
    ($sim:expr, $s:ident => $body:expr) => {
        match $sim {
            Sim::D2($s) => $body,
            Sim::D3($s) => $body,
        }
    };
}

/// The compiled δ-SPH simulation, 2D or 3D (the dimension is the number of columns of
/// `fluid_positions`). Use `rsph.Simulation`, which checks arrays first.
#[pyclass(name = "Simulation", module = "rsph._core")]
pub struct PySimulation {
    inner: Sim,
    /// Set when a Rust panic interrupted a step: the state may be inconsistent.
    poisoned: Option<String>,
}

/// [`PySimulation::probe`] in dimension `N`.
fn probe_sim<'py, const N: usize>(
    py: Python<'py>,
    sim: &Simulation<N>,
    points: &Bound<'py, PyAny>,
) -> PyResult<ProbeArrays<'py>>
where
    Dims<N>: Dim,
{
    let pts = checked_points_of::<N>("points", points)?;
    if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
        return Err(ConfigError::new_err(format!(
            "points: row {i} is not finite"
        )));
    }
    let res = guarded(|| Ok(py.detach(|| sim.probe(&pts))))?;
    let vel: Vec<_> = res.iter().map(|r| r.0).collect();
    let p: Vec<f64> = res.iter().map(|r| r.1).collect();
    Ok((vec_array(py, &vel), p.into_pyarray(py)))
}

/// The solver state a caller passes in, in dimension `N` (arrays already shape-checked).
#[allow(clippy::too_many_arguments)]
fn build<const N: usize>(
    py: Python<'_>,
    fluid_positions: &PyReadonlyArray2<'_, f64>,
    wall_positions: &PyReadonlyArray2<'_, f64>,
    params: Params,
    fluid_velocities: &Option<PyReadonlyArray2<'_, f64>>,
    fluid_pressure: &Option<PyReadonlyArray1<'_, f64>>,
    fluid_masses: &Option<PyReadonlyArray1<'_, f64>>,
    fluid_densities: &Option<PyReadonlyArray1<'_, f64>>,
    history: &History,
) -> PyResult<Simulation<N>>
where
    Dims<N>: Dim,
{
    let outflow = match &history.outflow {
        None => Outflow::<N>::default(),
        Some(o) => {
            if o.momentum.len() != N {
                return Err(ConfigError::new_err(format!(
                    "outflow['momentum']: got {} numbers; must be {N} (the particles are {N}D)",
                    o.momentum.len()
                )));
            }
            Outflow {
                count: o.count,
                mass: o.mass,
                momentum: VectorOf::<N>::from_fn(|a| o.momentum[a]),
                kinetic: o.kinetic,
                potential: o.potential,
                compressible: o.compressible,
            }
        }
    };
    let walls = if wall_positions.as_array().nrows() == 0 {
        Vec::new()
    } else {
        to_vecs::<N>(wall_positions)
    };
    let init = InitialState::<N> {
        fluid_positions: to_vecs::<N>(fluid_positions),
        wall_positions: walls,
        fluid_velocities: fluid_velocities
            .as_ref()
            .map(to_vecs::<N>)
            .unwrap_or_default(),
        fluid_pressure: to_vec(fluid_pressure),
        fluid_masses: to_vec(fluid_masses),
        fluid_densities: to_vec(fluid_densities),
        fluid_ids: history.fluid_ids.clone(),
        outflow,
        max_speed: history.max_speed,
    };
    guarded(|| {
        py.detach(|| Simulation::<N>::new(init, params))
            .map_err(config_err)
    })
}

/// What a restart carries besides the particle arrays: the original ids, the outflow ledger
/// and the largest speed so far.
struct History {
    fluid_ids: Vec<u64>,
    outflow: Option<RawOutflow>,
    max_speed: Real,
}

/// An outflow ledger as Python gives it (momentum of any length; checked by `build`).
struct RawOutflow {
    count: u64,
    mass: Real,
    momentum: Vec<Real>,
    kinetic: Real,
    potential: Real,
    compressible: Real,
}

/// The outflow ledger from the dict [`PySimulation::outflow`] returns.
fn outflow_from_dict(d: &Bound<'_, PyDict>) -> PyResult<RawOutflow> {
    let real = |key: &str| -> PyResult<Real> {
        let v = d
            .get_item(key)?
            .ok_or_else(|| ConfigError::new_err(format!("outflow: has no entry '{key}'")))?;
        real_arg(&format!("outflow['{key}']"), &param_value(&v), Rule::Any).map_err(config_err)
    };
    let count = d
        .get_item("count")?
        .ok_or_else(|| ConfigError::new_err("outflow: has no entry 'count'"))?;
    let momentum: Vec<Real> = d
        .get_item("momentum")?
        .ok_or_else(|| ConfigError::new_err("outflow: has no entry 'momentum'"))?
        .extract()
        .map_err(|_| ConfigError::new_err("outflow['momentum']: must be a sequence of numbers"))?;
    Ok(RawOutflow {
        count: checked_u64("outflow['count']", &count)?,
        mass: real("mass")?,
        momentum,
        kinetic: real("kinetic")?,
        potential: real("potential")?,
        compressible: real("compressible")?,
    })
}

fn outflow_dict<'py, const N: usize>(
    py: Python<'py>,
    o: &Outflow<N>,
) -> PyResult<Bound<'py, PyDict>>
where
    Dims<N>: Dim,
{
    let d = PyDict::new(py);
    d.set_item("count", o.count)?;
    d.set_item("mass", o.mass)?;
    d.set_item(
        "momentum",
        (0..N).map(|a| o.momentum[a]).collect::<Vec<_>>(),
    )?;
    d.set_item("kinetic", o.kinetic)?;
    d.set_item("potential", o.potential)?;
    d.set_item("compressible", o.compressible)?;
    Ok(d)
}

impl PySimulation {
    fn limits(&self) -> guard::StepLimits {
        with_sim!(&self.inner, sim => {
            let p = sim.params();
            guard::StepLimits {
                h: sim.h(),
                c0: p.c0,
                cfl: p.acoustic_cfl(),
                cfl_force: p.force_cfl(),
                gravity: p.gravity.norm(),
            }
        })
    }

    fn check_usable(&self) -> PyResult<()> {
        match &self.poisoned {
            Some(msg) => Err(InternalError::new_err(format!(
                "this Simulation is unusable after an internal error ({msg}); build a new one"
            ))),
            None => Ok(()),
        }
    }

    /// Runs a stepping closure under [`guarded`]; a panic poisons the simulation.
    fn stepping(&mut self, f: impl FnOnce(&mut Sim) -> PyResult<()>) -> PyResult<()> {
        self.check_usable()?;
        let inner = &mut self.inner;
        let result = guarded(|| f(inner));
        if let Err(e) = &result {
            Python::attach(|py| {
                if e.is_instance_of::<InternalError>(py) {
                    self.poisoned = Some(e.to_string());
                }
            });
        }
        result
    }

    fn time_and_dt(&self) -> (f64, f64) {
        with_sim!(&self.inner, s => (s.time(), s.dt()))
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (
        fluid_positions, wall_positions, params, *, fluid_velocities=None, fluid_pressure=None,
        fluid_masses=None, fluid_densities=None, fluid_ids=None, outflow=None, max_speed=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        fluid_positions: PyReadonlyArray2<'_, f64>,
        wall_positions: PyReadonlyArray2<'_, f64>,
        params: &PySolverParams,
        fluid_velocities: Option<PyReadonlyArray2<'_, f64>>,
        fluid_pressure: Option<PyReadonlyArray1<'_, f64>>,
        fluid_masses: Option<PyReadonlyArray1<'_, f64>>,
        fluid_densities: Option<PyReadonlyArray1<'_, f64>>,
        fluid_ids: Option<PyReadonlyArray1<'_, i64>>,
        outflow: Option<Bound<'_, PyDict>>,
        max_speed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let fluid_ids = match &fluid_ids {
            None => Vec::new(),
            Some(a) => {
                let a = a.as_array();
                if let Some(k) = a.iter().position(|&i| i < 0) {
                    return Err(ConfigError::new_err(format!(
                        "fluid_ids: entry {k} is {}; ids are >= 0",
                        a[k]
                    )));
                }
                a.iter().map(|&i| i as u64).collect()
            }
        };
        let max_speed = match max_speed {
            None => 0.0,
            Some(v) => {
                real_arg("max_speed", &param_value(v), Rule::NonNegative).map_err(config_err)?
            }
        };
        let history = History {
            fluid_ids,
            outflow: outflow.as_ref().map(outflow_from_dict).transpose()?,
            max_speed,
        };
        let dim = fluid_positions.as_array().ncols();
        if dim != 2 && dim != 3 {
            return Err(ConfigError::new_err(format!(
                "fluid_positions: must have shape (N, 2) or (N, 3), got {:?}",
                fluid_positions.as_array().shape()
            )));
        }
        let walls = wall_positions.as_array();
        if walls.nrows() > 0 && walls.ncols() != dim {
            return Err(ConfigError::new_err(format!(
                "wall_positions: got shape {:?}; must have {dim} columns like fluid_positions",
                walls.shape()
            )));
        }
        if let Some(v) = &fluid_velocities {
            if v.as_array().ncols() != dim {
                return Err(ConfigError::new_err(format!(
                    "fluid_velocities: got shape {:?}; must have {dim} columns like fluid_positions",
                    v.as_array().shape()
                )));
            }
        }
        let params = params.inner.clone();
        let args = (
            &fluid_velocities,
            &fluid_pressure,
            &fluid_masses,
            &fluid_densities,
        );
        let inner = if dim == 2 {
            Sim::D2(build::<2>(
                py,
                &fluid_positions,
                &wall_positions,
                params,
                args.0,
                args.1,
                args.2,
                args.3,
                &history,
            )?)
        } else {
            Sim::D3(build::<3>(
                py,
                &fluid_positions,
                &wall_positions,
                params,
                args.0,
                args.1,
                args.2,
                args.3,
                &history,
            )?)
        };
        Ok(Self {
            inner,
            poisoned: None,
        })
    }

    /// Spatial dimension: 2 or 3.
    #[getter]
    fn dim(&self) -> usize {
        match self.inner {
            Sim::D2(_) => 2,
            Sim::D3(_) => 3,
        }
    }

    /// The parameters in use.
    #[getter]
    fn params(&self) -> PySolverParams {
        PySolverParams {
            inner: with_sim!(&self.inner, s => s.params().clone()),
        }
    }

    /// Step while `time < t_end`, releasing the GIL; checks for Ctrl-C every 0.2 s. Refuses
    /// a `t_end` that needs more than 1e9 steps, or a clock that cannot advance.
    fn run(&mut self, py: Python<'_>, t_end: &Bound<'_, PyAny>) -> PyResult<()> {
        let t_end = real_arg("t_end", &param_value(t_end), Rule::Any).map_err(config_err)?;
        let (time, dt) = self.time_and_dt();
        guard::check_horizon(time, dt, t_end, self.limits()).map_err(config_err)?;
        self.stepping(|sim| loop {
            let done = with_sim!(&mut *sim, s => py
                .detach(|| s.run_until(t_end, Some(Duration::from_millis(200)))))
            .map_err(|d| diverged_err(py, &d))?;
            py.check_signals()?;
            if done {
                return Ok(());
            }
        })
    }

    /// Check that a run to `t_end` can be done (at most 1e9 steps at the current step, a
    /// clock that advances); raises `ConfigError` with the estimate otherwise.
    fn check_horizon(&self, t_end: &Bound<'_, PyAny>) -> PyResult<()> {
        let t_end = real_arg("t_end", &param_value(t_end), Rule::Any).map_err(config_err)?;
        let (time, dt) = self.time_and_dt();
        guard::check_horizon(time, dt, t_end, self.limits()).map_err(config_err)
    }

    /// Take `n` steps (default 1), releasing the GIL; checks for Ctrl-C every 0.2 s. Refuses
    /// more than 1e9 steps, or a clock that cannot advance.
    #[pyo3(signature = (n=None))]
    fn step(&mut self, py: Python<'_>, n: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let n = match n {
            None => 1,
            Some(n) => u64::from_value("n", &param_value(n)).map_err(config_err)?,
        };
        let (time, dt) = self.time_and_dt();
        guard::check_steps(time, dt, n).map_err(config_err)?;
        self.stepping(|sim| {
            let mut left = n;
            while left > 0 {
                let chunk = left.min(64);
                with_sim!(&mut *sim, s => py.detach(|| s.step_n(chunk)))
                    .map_err(|d| diverged_err(py, &d))?;
                py.check_signals()?;
                left -= chunk;
            }
            Ok(())
        })
    }

    #[getter]
    fn time(&self) -> f64 {
        with_sim!(&self.inner, s => s.time())
    }
    #[getter]
    fn n_steps(&self) -> u64 {
        with_sim!(&self.inner, s => s.n_steps())
    }
    #[getter]
    fn dt(&self) -> f64 {
        with_sim!(&self.inner, s => s.dt())
    }
    #[getter]
    fn h(&self) -> f64 {
        with_sim!(&self.inner, s => s.h())
    }
    #[getter]
    fn threads(&self) -> usize {
        with_sim!(&self.inner, s => s.threads())
    }
    /// `(xmin, ymin, xmax, ymax)` in 2D, `(xmin, ymin, zmin, xmax, ymax, zmax)` in 3D.
    #[getter]
    fn domain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let d = with_sim!(&self.inner, s => s.domain().to_vec());
        PyTuple::new(py, d)
    }
    #[getter]
    fn n_fluid(&self) -> usize {
        with_sim!(&self.inner, s => s.masses().len())
    }
    #[getter]
    fn n_wall(&self) -> usize {
        with_sim!(&self.inner, s => s.wall_positions().len())
    }
    #[getter]
    fn pressure<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_sim!(&self.inner, s => s.pressures()).into_pyarray(py)
    }
    /// Names of the per-particle fields (the registry of `rust/state.rs`), each readable as
    /// an attribute or with `field(name)`: a copy in particle-id order.
    #[classattr]
    #[allow(non_snake_case)]
    fn FIELDS(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
        PyTuple::new(py, field_names())
    }
    /// The registered per-particle field `name` (one of `FIELDS`) in particle-id order: a
    /// copy, `(N,)` for a scalar field, `(N, D)` for a vector field.
    fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        with_sim!(&self.inner, sim => match sim.field(name) {
            Some(FieldValues::Scalar(v)) => Ok(v.into_pyarray(py).into_any()),
            Some(FieldValues::Vector(v)) => Ok(vec_array(py, &v).into_any()),
            None => Err(PyKeyError::new_err(format!(
                "no per-particle field '{name}'; the fields are {}",
                field_names().join(", ")
            ))),
        })
    }
    /// The registered fields as attributes (`sim.positions`, `sim.density`, ...).
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if field_names().contains(&name) {
            return self.field(py, name);
        }
        Err(PyAttributeError::new_err(format!(
            "'Simulation' object has no attribute '{name}'"
        )))
    }
    #[getter]
    fn wall_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        with_sim!(&self.inner, s => vec_array(py, s.wall_positions()))
    }
    #[getter]
    fn wall_pressure<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_sim!(&self.inner, s => s.wall_pressure().to_vec()).into_pyarray(py)
    }
    #[getter]
    fn renormalised<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        with_sim!(&self.inner, s => s.renormalised()).into_pyarray(py)
    }

    /// Free-surface detection at the current state (Marrone et al. 2010):
    /// `(free_surface (N,) bool, normal (N, D), lambda (N,))` in particle-id order.
    fn free_surface<'py>(&mut self, py: Python<'py>) -> FreeSurfaceArrays<'py> {
        with_sim!(&mut self.inner, sim => {
            let pts = py.detach(|| sim.free_surface());
            let flag: Vec<bool> = pts.iter().map(|p| p.free_surface).collect();
            let normal: Vec<_> = pts.iter().map(|p| p.normal).collect();
            let lambda: Vec<f64> = pts.iter().map(|p| p.lambda).collect();
            (
                flag.into_pyarray(py),
                vec_array(py, &normal),
                lambda.into_pyarray(py),
            )
        })
    }

    /// Probe `(K, D)` points: `(velocity (K, D), pressure (K,))`, NaN where no fluid is near.
    fn probe<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<ProbeArrays<'py>> {
        with_sim!(&self.inner, sim => probe_sim(py, sim, points))
    }

    /// Original id of every fluid particle in the simulation, in id order (int64; `0..N`
    /// until particles leave through an open face).
    #[getter]
    fn particle_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        with_sim!(&self.inner, s => s.particle_ids().iter().map(|&i| i as i64).collect::<Vec<_>>())
            .into_pyarray(py)
    }

    /// What left through the open faces so far: `count`, `mass`, `momentum` (D numbers),
    /// `kinetic`, `potential`, `compressible` (cumulative; units as the energies).
    #[getter]
    fn outflow<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        with_sim!(&self.inner, s => outflow_dict(py, &s.outflow()))
    }

    /// Largest speed at the end of any step so far [m/s].
    #[getter]
    fn max_speed(&self) -> f64 {
        with_sim!(&self.inner, s => s.max_speed())
    }

    /// Largest Mach number `max |u| / c0` so far.
    #[getter]
    fn max_mach(&self) -> f64 {
        with_sim!(&self.inner, s => s.max_mach())
    }

    /// Energies [J per metre depth in 2D, J in 3D].
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (k, p, c) = with_sim!(&self.inner, s => s.energies());
        let d = PyDict::new(py);
        d.set_item("kinetic", k)?;
        d.set_item("potential", p)?;
        d.set_item("compressible", c)?;
        Ok(d)
    }

    /// Accumulated wall time per stage [s].
    fn stage_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = with_sim!(&self.inner, s => s.stage_times());
        let d = PyDict::new(py);
        d.set_item("neighbors", t.neighbors)?;
        d.set_item("walls", t.walls)?;
        d.set_item("gradient", t.gradient)?;
        d.set_item("forces", t.forces)?;
        d.set_item("integration", t.integration)?;
        Ok(d)
    }

    /// `(rebuilds, reuses)` of the Verlet neighbour lists so far.
    fn neighbor_list_stats(&self) -> (u64, u64) {
        with_sim!(&self.inner, s => s.neighbor_list_stats())
    }

    /// Approximate heap bytes held by the solver.
    fn heap_bytes(&self) -> usize {
        with_sim!(&self.inner, s => s.heap_bytes())
    }

    /// The neighbour loop in use: `"avx512"`, `"avx2"` or `"scalar"`.
    #[getter]
    fn simd(&self) -> &'static str {
        with_sim!(&self.inner, s => s.isa().name())
    }

    /// Runs the neighbour loop `name` (`"avx512"`, `"avx2"`, `"scalar"`) from the next step
    /// on; speed only (every loop gives bitwise the same results). Refuses one this CPU lacks.
    fn set_simd(&mut self, name: &str) -> PyResult<()> {
        let isa = crate::lanes::Isa::parse(name).ok_or_else(|| {
            ConfigError::new_err(format!(
                "simd: got '{name}'; allowed values are 'avx512', 'avx2' and 'scalar'"
            ))
        })?;
        with_sim!(&mut self.inner, s => s.set_isa(isa)).map_err(config_err)
    }

    /// Restore time and step count after a restart (state arrays come through the constructor).
    fn set_clock(&mut self, time: &Bound<'_, PyAny>, n_steps: &Bound<'_, PyAny>) -> PyResult<()> {
        let n_steps = checked_u64("n_steps", n_steps)?;
        let time = real_arg("time", &param_value(time), Rule::NonNegative).map_err(config_err)?;
        with_sim!(&mut self.inner, s => s.set_clock(time, n_steps));
        Ok(())
    }
}

/// Cluster label of every point; points closer than `radius` are linked. `positions` is any
/// `(N, 2)` or `(N, 3)` array-like of real numbers (converted to float64).
#[pyfunction]
fn cluster_labels<'py>(
    py: Python<'py>,
    positions: &Bound<'py, PyAny>,
    radius: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<u32>>> {
    let radius: f64 = radius.extract().map_err(|_| {
        ConfigError::new_err(format!(
            "radius: got {}; must be a finite number > 0",
            radius.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let pts = checked_points("positions", positions)?;
    let labels = guarded(|| {
        py.detach(|| match &pts {
            Points::D2(p) => crate::cluster::cluster_labels(p, radius),
            Points::D3(p) => crate::cluster::cluster_labels(p, radius),
        })
        .map_err(config_err)
    })?;
    Ok(labels.into_pyarray(py))
}

/// Velocity `(K, D)` and pressure `(K,)` arrays of a probe.
type ProbeArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// The kernel named `name` (a `kernel` value of the schema), or the schema's own refusal.
fn kernel_arg(name: &str) -> PyResult<KernelKind> {
    KernelKind::from_value("kernel", &ParamValue::Str(name.into())).map_err(config_err)
}

/// [`probe_particles`] in dimension `N` (shapes already checked).
#[allow(clippy::too_many_arguments)]
fn probe_particles_of<'py, const N: usize>(
    py: Python<'py>,
    positions: &PyReadonlyArray2<'py, f64>,
    velocities: &PyReadonlyArray2<'py, f64>,
    rho: Vec<f64>,
    m: Vec<f64>,
    points: &PyReadonlyArray2<'py, f64>,
    h: f64,
    eos: crate::physics::equation_of_state::LinearEos,
    kind: KernelKind,
    domain: Option<Vec<f64>>,
    periodic: Option<Vec<bool>>,
) -> PyResult<ProbeArrays<'py>>
where
    Dims<N>: Dim,
{
    let axes: [bool; N] = match &periodic {
        None => [false; N],
        Some(a) if a.len() == N => std::array::from_fn(|c| a[c]),
        Some(a) => {
            return Err(ConfigError::new_err(format!(
                "periodic: got {} flags; must be {N} (one per axis of the {N}D positions)",
                a.len()
            )))
        }
    };
    let images = if axes.iter().any(|&a| a) {
        let Some(d) = domain else {
            return Err(ConfigError::new_err(
                "periodic: a periodic axis needs the run's domain (its width is the period); pass domain",
            ));
        };
        if d.len() != 2 * N || d.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::new_err(format!(
                "domain: got {d:?}; must be {} finite numbers [lo..., hi...]",
                2 * N
            )));
        }
        let lo = VectorOf::<N>::from_fn(|c| d[c]);
        let hi = VectorOf::<N>::from_fn(|c| d[N + c]);
        crate::periodic::Periodic::new(axes, crate::dim::Bounds::new(lo, hi), 2.0 * h, &[])
            .map_err(config_err)?
    } else {
        None
    };
    let (pos, vel) = (to_vecs::<N>(positions), to_vecs::<N>(velocities));
    if let Some(i) = pos.iter().position(|p| !p.is_finite()) {
        return Err(ConfigError::new_err(format!(
            "positions: row {i} is not finite"
        )));
    }
    let pts = to_vecs::<N>(points);
    if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
        return Err(ConfigError::new_err(format!(
            "points: row {i} is not finite"
        )));
    }
    let res = py.detach(|| match kind {
        KernelKind::WendlandC2 => crate::probe::interpolate_id_ordered(
            &<crate::kernel::WendlandC2<Dims<N>> as Kernel<Dims<N>>>::new(h),
            eos,
            &pos,
            &vel,
            &rho,
            &m,
            &pts,
            images,
        ),
        KernelKind::WendlandC4 => crate::probe::interpolate_id_ordered(
            &<crate::kernel::WendlandC4<Dims<N>> as Kernel<Dims<N>>>::new(h),
            eos,
            &pos,
            &vel,
            &rho,
            &m,
            &pts,
            images,
        ),
    });
    let out_vel: Vec<_> = res.iter().map(|r| r.0).collect();
    let p: Vec<f64> = res.iter().map(|r| r.1).collect();
    Ok((vec_array(py, &out_vel), p.into_pyarray(py)))
}

/// SPH interpolation at `points` `(K, D)` over fluid particles given in id order (a saved
/// snapshot, `D` = 2 or 3): `(velocity (K, D), pressure (K,))`, NaN where dry. The same code
/// as the live probes of `Simulation.probe` (`rsph::probe`), so equal states give equal bits.
/// `periodic` (D flags) and `domain` (2D numbers, the run's): the periodic axes whose images
/// the sums see, as in the run.
#[pyfunction]
#[pyo3(signature = (positions, velocities, density, mass, points, *, h, c0, rho0, kernel = "wendland_c2", domain = None, periodic = None))]
#[allow(clippy::too_many_arguments)]
fn probe_particles<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    density: PyReadonlyArray1<'py, f64>,
    mass: PyReadonlyArray1<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    h: f64,
    c0: f64,
    rho0: f64,
    kernel: &str,
    domain: Option<Vec<f64>>,
    periodic: Option<Vec<bool>>,
) -> PyResult<ProbeArrays<'py>> {
    for (name, value) in [("h", h), ("c0", c0), ("rho0", rho0)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ConfigError::new_err(format!(
                "{name}: got {value}; must be a finite number > 0"
            )));
        }
    }
    let n = positions.as_array().nrows();
    let dim = positions.as_array().ncols();
    for (name, shape) in [
        ("positions", positions.as_array().shape().to_vec()),
        ("velocities", velocities.as_array().shape().to_vec()),
        ("points", points.as_array().shape().to_vec()),
    ] {
        if !(shape[1] == 2 || shape[1] == 3) {
            return Err(ConfigError::new_err(format!(
                "{name}: got shape {shape:?}; must be (N, 2)"
            )));
        }
        if shape[1] != dim {
            return Err(ConfigError::new_err(format!(
                "{name}: got shape {shape:?}; must be (N, {dim}) like positions"
            )));
        }
    }
    let lens = [
        ("velocities", velocities.as_array().nrows()),
        ("density", density.len()?),
        ("mass", mass.len()?),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(ConfigError::new_err(format!(
                "{name}: got {len} rows; must have one per particle ({n})"
            )));
        }
    }
    let rho = density.as_array().to_vec();
    let m = mass.as_array().to_vec();
    if let Some(i) = rho.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(ConfigError::new_err(format!(
            "density: row {i} is {}; must be finite and > 0",
            rho[i]
        )));
    }
    let kind = kernel_arg(kernel)?;
    let eos = crate::physics::equation_of_state::LinearEos { c0, rho0 };
    if dim == 2 {
        probe_particles_of::<2>(
            py,
            &positions,
            &velocities,
            rho,
            m,
            &points,
            h,
            eos,
            kind,
            domain,
            periodic,
        )
    } else {
        probe_particles_of::<3>(
            py,
            &positions,
            &velocities,
            rho,
            m,
            &points,
            h,
            eos,
            kind,
            domain,
            periodic,
        )
    }
}

/// Vorticity `(N,)` [1/s] of fluid particles given in id order (`rsph::probe::vorticity_id_ordered`;
/// 2D only: the scalar `∂v/∂x − ∂u/∂y`).
#[pyfunction]
#[pyo3(signature = (positions, velocities, density, mass, *, h, kernel = "wendland_c2"))]
fn vorticity_particles<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    density: PyReadonlyArray1<'py, f64>,
    mass: PyReadonlyArray1<'py, f64>,
    h: f64,
    kernel: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    if !(h.is_finite() && h > 0.0) {
        return Err(ConfigError::new_err(format!(
            "h: got {h}; must be a finite number > 0"
        )));
    }
    if positions.as_array().ncols() == 3 {
        return Err(ConfigError::new_err(
            "positions: got (N, 3); vorticity_particles is 2D only (the scalar vorticity \
             dv/dx - du/dy of planar flow)",
        ));
    }
    let n = positions.as_array().nrows();
    let shapes_ok = positions.as_array().ncols() == 2
        && velocities.as_array().ncols() == 2
        && velocities.as_array().nrows() == n
        && density.len()? == n
        && mass.len()? == n;
    if !shapes_ok {
        return Err(ConfigError::new_err(format!(
            "positions, velocities (N, 2), density, mass (N,): got {:?}, {:?}, {}, {}",
            positions.as_array().shape(),
            velocities.as_array().shape(),
            density.len()?,
            mass.len()?
        )));
    }
    let (pos, vel) = (to_vecs::<2>(&positions), to_vecs::<2>(&velocities));
    let rho = density.as_array().to_vec();
    let m = mass.as_array().to_vec();
    if let Some(i) = pos.iter().position(|p| !p.is_finite()) {
        return Err(ConfigError::new_err(format!(
            "positions: row {i} is not finite"
        )));
    }
    if let Some(i) = rho.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(ConfigError::new_err(format!(
            "density: row {i} is {}; must be finite and > 0",
            rho[i]
        )));
    }
    let kind = kernel_arg(kernel)?;
    let w = py.detach(|| match kind {
        KernelKind::WendlandC2 => crate::probe::vorticity_id_ordered(
            &crate::kernel::WendlandC2::new(h),
            &pos,
            &vel,
            &rho,
            &m,
        ),
        KernelKind::WendlandC4 => crate::probe::vorticity_id_ordered(
            &<crate::kernel::WendlandC4 as Kernel<D2>>::new(h),
            &pos,
            &vel,
            &rho,
            &m,
        ),
    });
    Ok(w.into_pyarray(py))
}

/// Raises the [`InternalError`] a Rust panic becomes (for the tests of that path).
#[pyfunction]
fn _panic_for_test(message: String) -> PyResult<()> {
    guarded(|| panic!("{message}"))
}

/// The neighbour loop simulations run by default (with `multiply_add = "separate"`, the
/// default): `"avx2"` or `"scalar"` (`"avx512"` only on request, `Simulation.set_simd`;
/// results are bitwise the same either way; see `rsph::lanes`).
#[pyfunction]
fn simd() -> &'static str {
    crate::lanes::Isa::detect().name()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PySimulation>()?;
    m.add_class::<PySolverParams>()?;
    m.add_function(wrap_pyfunction!(parameter_schema, m)?)?;
    m.add_function(wrap_pyfunction!(wall_face_distance, m)?)?;
    m.add_function(wrap_pyfunction!(cluster_labels, m)?)?;
    m.add_function(wrap_pyfunction!(simd, m)?)?;
    m.add_function(wrap_pyfunction!(probe_particles, m)?)?;
    m.add_function(wrap_pyfunction!(vorticity_particles, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("MAX_STEPS", guard::MAX_STEPS)?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SimulationDiverged", py.get_type::<SimulationDiverged>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// `(free_surface (N,), normal (N, D), lambda (N,))` of [`PySimulation::free_surface`].
type FreeSurfaceArrays<'py> = (
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

//! Bindings of the optimal-Q design (section 2.4, step 5): the core call, its report as a
//! dict, and the rebuild of an optimised Q from its denominator (its pickle).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use super::convert::real_vec;
use super::errors::InvalidValueError;
use super::lti::{optional_tf, system_tf, PyTransferFunction};
use super::qfilter::{spec_args, wrap, PyQFilter};
use crate::optimal::{self, Objective, OptimalSpec, Report, Requirements};
use crate::poly::Poly;
use crate::py::errors::to_py;
use crate::qfilter::{QFilter, QSpec, UnstableZeros};
use crate::tf::TransferFunction;

/// The report as a plain dict (``dobkit.optimal`` makes it a dataclass).
fn report_dict<'py>(py: Python<'py>, r: &Report) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("objective", r.objective)?;
    d.set_item("grid_objective", r.grid_objective)?;
    d.set_item("initial_objective", r.initial_objective)?;
    d.set_item("initial_feasible", r.initial_feasible)?;
    d.set_item("initial_prototype", r.initial.prototype)?;
    d.set_item("initial_cutoff", r.initial.cutoff)?;
    d.set_item("q_peak", (r.q_peak.gain, r.q_peak.omega))?;
    d.set_item(
        "one_minus_peak",
        (r.one_minus_peak.gain, r.one_minus_peak.omega),
    )?;
    let checks = PyList::empty(py);
    for c in &r.checks {
        let e = PyDict::new(py);
        e.set_item("kind", c.kind.name())?;
        e.set_item("omega", c.omega)?;
        e.set_item("bound", c.bound)?;
        e.set_item("value", c.value)?;
        e.set_item("holds", c.holds)?;
        e.set_item("active", c.active)?;
        checks.append(e)?;
    }
    d.set_item("checks", checks)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("refinements", r.refinements)?;
    d.set_item("grid_points", r.grid_points)?;
    d.set_item("converged", r.converged)?;
    d.set_item("certified", r.certified)?;
    Ok(d)
}

/// An optimised Q as a `QFilter` whose pickle rebuilds it from its denominator.
fn wrap_optimal<'py>(
    py: Python<'py>,
    plant: TransferFunction,
    spec: &QSpec,
    q: QFilter,
) -> PyResult<Bound<'py, PyQFilter>> {
    let unstable_zeros = match &spec.unstable_zeros {
        UnstableZeros::Auto => PyString::new(py, "auto").into_any(),
        UnstableZeros::Given(z) => PyArray1::from_slice(py, z).into_any(),
    };
    let args = PyTuple::new(
        py,
        [
            Bound::new(py, PyTransferFunction::wrap(plant))?.into_any(),
            spec.integrators.into_pyobject(py)?.into_any(),
            spec.relative_degree.into_pyobject(py)?.into_any(),
            unstable_zeros,
            spec.delay.into_pyobject(py)?.into_any(),
            PyArray1::from_vec(py, q.tf().den().coeffs().to_vec()).into_any(),
        ],
    )?;
    let f = py.import("dobkit._core")?.getattr("_q_with_denominator")?;
    let reduce = PyTuple::new(py, [f, args.into_any()])?.unbind();
    wrap(py, q, None, "optimal".to_string(), reduce)
}

fn structure_spec<'py>(
    integrators: &Bound<'py, PyAny>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    unstable_zeros: &Bound<'py, PyAny>,
    delay: &Bound<'py, PyAny>,
) -> PyResult<QSpec> {
    let none = integrators.py().None().into_bound(integrators.py());
    Ok(spec_args(
        None,
        integrators,
        relative_degree,
        &none,
        unstable_zeros,
        delay,
        None,
    )?
    .0)
}

/// The Q of the given structure with the denominator ``f`` (ascending, in ``s`` or
/// ``delta = (z - 1)/dt``, ``f[0] = 1``): how an optimised Q is unpickled.
#[pyfunction]
#[pyo3(name = "_q_with_denominator")]
pub(crate) fn q_with_denominator<'py>(
    plant: &Bound<'py, PyAny>,
    integrators: &Bound<'py, PyAny>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    unstable_zeros: &Bound<'py, PyAny>,
    delay: &Bound<'py, PyAny>,
    f: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyQFilter>> {
    let py = plant.py();
    let p = system_tf(plant)?;
    let spec = structure_spec(integrators, relative_degree, unstable_zeros, delay)?;
    let f = Poly::new(real_vec(f, "f")?).map_err(to_py)?;
    let q = optimal::q_with_denominator(&p, &spec, f).map_err(to_py)?;
    wrap_optimal(py, p, &spec, q)
}

/// The optimal-Q design; :func:`dobkit.optimal_q` is the documented entry point.
///
/// Returns ``(QFilter, report dict)``.
#[pyfunction]
#[pyo3(name = "_optimal_q")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn optimal_q<'py>(
    plant: &Bound<'py, PyAny>,
    integrators: &Bound<'py, PyAny>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    order: Option<usize>,
    unstable_zeros: &Bound<'py, PyAny>,
    delay: &Bound<'py, PyAny>,
    objective: &str,
    at: Vec<f64>,
    rejection: Vec<(f64, f64)>,
    roll_off: Vec<(f64, f64)>,
    q_peak: Option<f64>,
    one_minus_peak: Option<f64>,
    weight: Option<&Bound<'py, PyAny>>,
    noise: Vec<(f64, f64)>,
    slowest_pole: Option<f64>,
    grid: usize,
    max_iter: usize,
) -> PyResult<(Bound<'py, PyQFilter>, Bound<'py, PyDict>)> {
    let py = plant.py();
    let p = system_tf(plant)?;
    let qs = structure_spec(integrators, relative_degree, unstable_zeros, delay)?;
    let objective = match objective {
        "min_peaks" if at.is_empty() => Objective::MinPeaks,
        "min_peaks" => {
            return Err(InvalidValueError::new_err(
                "at= is the frequency list of objective='max_rejection'; min_peaks takes none",
            ))
        }
        "max_rejection" => Objective::MaxRejection(at),
        other => {
            return Err(InvalidValueError::new_err(format!(
                "objective must be 'min_peaks' or 'max_rejection', got {other:?}"
            )))
        }
    };
    let spec = OptimalSpec {
        integrators: qs.integrators,
        relative_degree: qs.relative_degree,
        order,
        unstable_zeros: qs.unstable_zeros.clone(),
        delay: qs.delay,
        objective,
        requirements: Requirements {
            rejection,
            roll_off,
            q_peak,
            one_minus_peak,
            weight: optional_tf(weight)?,
            noise,
            slowest_pole,
        },
        grid,
        max_iter,
    };
    let (q, report) = py.detach(|| optimal::optimal_q(&p, &spec)).map_err(to_py)?;
    Ok((wrap_optimal(py, p, &qs, q)?, report_dict(py, &report)?))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(optimal_q, m)?)?;
    m.add_function(wrap_pyfunction!(q_with_denominator, m)?)?;
    Ok(())
}

//! Bindings of robust stability over plant families (section 2.4, step 6): the affine family,
//! the edge-theorem verdict, the cutoff intervals and Shim & Jo's fast polynomial.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::convert::real_vec;
use super::def::with_dob;
use super::lti::{optional_tf, system_tf, PyTransferFunction};
use super::qfilter::spec_args;
use crate::poly::Poly;
use crate::py::errors::to_py;
use crate::robust::{self, PlantFamily, Plants};
use crate::tf::TransferFunction;

/// A plant family whose coefficients are affine in interval parameters:
/// ``N = N_0 + sum theta_i N_i``, ``D = D_0 + sum theta_i D_i``, ``lo_i <= theta_i <= hi_i``.
///
/// The core of :class:`dobkit.PlantFamily` (use that). ``num`` and ``den`` are lists of
/// ``m + 1`` descending coefficient arrays (the constant term first, then one per
/// parameter), ``bounds`` the ``m`` intervals, ``names`` the parameters' names.
#[pyclass(frozen, module = "dobkit._core", name = "AffineFamily")]
pub struct PyAffineFamily {
    inner: PlantFamily,
}

impl PyAffineFamily {
    pub(crate) fn inner(&self) -> &PlantFamily {
        &self.inner
    }
}

fn polys(list: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Poly>> {
    let mut out = Vec::new();
    for (k, item) in list.try_iter()?.enumerate() {
        let v = real_vec(&item?, &format!("{what}[{k}]"))?;
        out.push(Poly::from_descending(&v).map_err(to_py)?);
    }
    Ok(out)
}

/// A list of coefficient arrays.
type Arrays<'py> = Vec<Bound<'py, PyArray1<f64>>>;

#[pymethods]
impl PyAffineFamily {
    #[new]
    #[pyo3(signature = (num, den, bounds, names, dt = None))]
    fn new(
        num: &Bound<'_, PyAny>,
        den: &Bound<'_, PyAny>,
        bounds: Vec<(f64, f64)>,
        names: Vec<String>,
        dt: Option<f64>,
    ) -> PyResult<Self> {
        let inner = PlantFamily::new(polys(num, "num")?, polys(den, "den")?, bounds, names, dt)
            .map_err(to_py)?;
        Ok(Self { inner })
    }

    /// Independent interval coefficients (descending ``(low, high)`` pairs, equal ends for a
    /// fixed coefficient); the uncertain ones are named ``num[k]`` / ``den[k]``.
    #[staticmethod]
    #[pyo3(signature = (num, den, dt = None))]
    fn interval(num: Vec<(f64, f64)>, den: Vec<(f64, f64)>, dt: Option<f64>) -> PyResult<Self> {
        Ok(Self {
            inner: PlantFamily::interval(&num, &den, dt).map_err(to_py)?,
        })
    }

    /// The parameters' names.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// The parameters' intervals, shape ``(m, 2)``.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .inner
            .bounds()
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.n_params(), 2])
    }

    /// The centre of the box.
    #[getter]
    fn centre<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.centre())
    }

    /// Sampling time (coefficients in ``z``), or None.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt()
    }

    /// The relative degree, the same for every member.
    #[getter]
    fn relative_degree(&self) -> PyResult<i64> {
        self.inner.relative_degree().map_err(to_py)
    }

    /// The affine terms: ``(num, den)``, each a list of ``m + 1`` descending arrays.
    fn terms<'py>(&self, py: Python<'py>) -> (Arrays<'py>, Arrays<'py>) {
        let (n, d) = self.inner.terms();
        let conv = |v: &[Poly]| -> Arrays<'py> {
            v.iter()
                .map(|p| PyArray1::from_vec(py, p.to_descending()))
                .collect()
        };
        (conv(n), conv(d))
    }

    /// The member plant at the parameter values ``theta``.
    fn member(&self, theta: &Bound<'_, PyAny>) -> PyResult<PyTransferFunction> {
        let t = if self.inner.n_params() == 0 {
            Vec::new()
        } else {
            real_vec(theta, "theta")?
        };
        Ok(PyTransferFunction::wrap(
            self.inner.member(&t).map_err(to_py)?,
        ))
    }

    /// ``(min, max)`` over the box of the high-frequency gain ``lead N / lead D``.
    fn high_frequency_gain(&self) -> PyResult<(f64, f64)> {
        self.inner.high_frequency_gain().map_err(to_py)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let cls = py.import("dobkit._core")?.getattr("AffineFamily")?;
        let (n, d) = self.terms(py);
        let args = (
            PyList::new(py, n)?,
            PyList::new(py, d)?,
            self.inner.bounds().to_vec(),
            self.names(),
            self.inner.dt(),
        );
        Ok((cls, args.into_pyobject(py)?.into_any()))
    }

    fn __repr__(&self) -> String {
        let parts: Vec<String> = self
            .inner
            .names()
            .iter()
            .zip(self.inner.bounds())
            .map(|(n, (a, b))| format!("{n} in [{a}, {b}]"))
            .collect();
        format!("AffineFamily({})", parts.join(", "))
    }
}

/// Core of :func:`dobkit.robust_stability`: the edge-theorem verdict on ``family`` for the
/// loop of ``Q`` (and ``nominal`` for a Q that is not a QFilter) and the controller ``C``;
/// a dict with ``stable``, ``centre_stable``, ``margin``, ``omega``, ``critical``, ``worst``,
/// ``edges``.
#[pyfunction]
#[pyo3(name = "_robust_stability", signature = (family, Q, C = None, nominal = None, rtol = 1e-6))]
#[allow(non_snake_case)]
fn robust_stability<'py>(
    family: &Bound<'py, PyAffineFamily>,
    Q: Option<&Bound<'py, PyAny>>,
    C: Option<&Bound<'py, PyAny>>,
    nominal: Option<&Bound<'py, PyAny>>,
    rtol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let py = family.py();
    let c = optional_tf(C)?;
    let fam = family.get().inner();
    let v = with_dob(Q, nominal, |dob| {
        py.detach(|| robust::robust_stability(fam, dob, c.as_ref(), rtol))
            .map_err(to_py)
    })?;
    let d = PyDict::new(py);
    d.set_item("stable", v.stable)?;
    d.set_item("centre_stable", v.centre_stable)?;
    d.set_item("margin", v.margin)?;
    d.set_item("omega", v.omega)?;
    d.set_item("critical", PyArray1::from_vec(py, v.critical))?;
    d.set_item("worst", PyArray1::from_vec(py, v.worst))?;
    d.set_item("edges", v.edges)?;
    Ok(d)
}

/// Core of :func:`dobkit.stable_cutoffs`: ``plants`` an :class:`AffineFamily` or a list of
/// systems; the design keywords are :func:`design_q`'s.
#[pyfunction]
#[pyo3(name = "_stable_cutoffs", signature = (
    plant, plants, cutoffs, controller = None, rtol = 1e-6, *, integrators, relative_degree,
    prototype, unstable_zeros, delay
))]
#[allow(clippy::too_many_arguments)]
fn stable_cutoffs<'py>(
    plant: &Bound<'py, PyAny>,
    plants: &Bound<'py, PyAny>,
    cutoffs: &Bound<'py, PyAny>,
    controller: Option<&Bound<'py, PyAny>>,
    rtol: f64,
    integrators: &Bound<'py, PyAny>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    prototype: &Bound<'py, PyAny>,
    unstable_zeros: &Bound<'py, PyAny>,
    delay: &Bound<'py, PyAny>,
) -> PyResult<Vec<(f64, f64)>> {
    let py = plant.py();
    let p = system_tf(plant)?;
    let c = optional_tf(controller)?;
    let (spec, _) = spec_args(
        None,
        integrators,
        relative_degree,
        prototype,
        unstable_zeros,
        delay,
        None,
    )?;
    let grid = real_vec(cutoffs, "cutoffs")?;
    let members: Vec<TransferFunction>;
    let fam;
    let set = match plants.cast::<PyAffineFamily>() {
        Ok(f) => {
            fam = f.get().inner().clone();
            Plants::Family(&fam)
        }
        Err(_) => {
            members = plants
                .try_iter()?
                .map(|m| system_tf(&m?))
                .collect::<PyResult<_>>()?;
            Plants::Members(&members)
        }
    };
    py.detach(|| robust::stable_cutoffs(&p, &spec, &set, c.as_ref(), &grid, rtol))
        .map_err(to_py)
}

/// Core of :func:`dobkit.fast_polynomial`: ``(base, N_q, w0, stable_ratios, limits)`` with
/// ``p_f = base + gamma N_q`` (descending, in ``sigma = s / w0``).
#[pyfunction]
#[pyo3(name = "_fast_polynomial", signature = (Q))]
#[allow(non_snake_case, clippy::type_complexity)]
fn fast_polynomial<'py>(
    Q: &Bound<'py, PyAny>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    f64,
    Vec<(f64, f64)>,
    Option<(f64, f64)>,
)> {
    let py = Q.py();
    let q = system_tf(Q)?;
    let f = robust::fast::fast_polynomial(&q).map_err(to_py)?;
    Ok((
        PyArray1::from_vec(py, f.base.to_descending()),
        PyArray1::from_vec(py, f.nq.to_descending()),
        f.w0,
        f.stable_ratios().map_err(to_py)?,
        f.limits().map_err(to_py)?,
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAffineFamily>()?;
    m.add_function(wrap_pyfunction!(robust_stability, m)?)?;
    m.add_function(wrap_pyfunction!(stable_cutoffs, m)?)?;
    m.add_function(wrap_pyfunction!(fast_polynomial, m)?)?;
    Ok(())
}

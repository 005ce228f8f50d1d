//! `dobkit.Uido`: Johnson's observer in the paper's form (section 3).

use nalgebra::DMatrix;
use num_complex::Complex64;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyInt, PyString, PyTuple};

use super::convert::to_numpy;
use super::convert::{complex_points, int_arg, real_vec};
use super::errors::{DimensionError, InvalidValueError, UnstableError};
use super::lti::system_tf;
use super::lti::PyStateSpace;
use super::lti::PyTransferFunction;
use crate::poly::Poly;
use crate::uido::{self, Uido};

/// Unknown Input Disturbance Observer (section 3, Johnson).
///
/// Parameters
/// ----------
/// plant : system
///     Strictly proper nominal plant ``P_n = N/D`` (eq. 33), realised in the observer
///     canonical form of eqs. (34)-(38).
/// disturbance : int or array_like, default 1
///     ``k`` for the generator ``1/s^k``, or the descending coefficients of a monic generator
///     polynomial ``s^k + q_{k-1} s^{k-1} + ... + q_0`` (eqs. 31-32, 39), e.g.
///     ``[1, 0, w0**2]`` for a sinusoid at ``w0``.
/// bandwidth : float, optional
///     Observer bandwidth for the ``prototype`` (all ``n_p + k`` poles at ``-bandwidth``, or
///     Butterworth of that radius).
/// poles : array_like of complex, optional
///     Explicit ``n_p + k`` stable, conjugate-closed observer poles (instead of bandwidth).
/// prototype : {"binomial", "butterworth"}
///
/// Notes
/// -----
/// ``L`` (eq. 47) solves the Bezout form of eq. (51),
/// ``L_p G + N Xi = target - D G``, in time-scaled coordinates, and is verified by recomputing
/// ``det(sI - A_uido + L C_uido)``. ``H_yd``, ``H_ud``, ``Q`` come from the closed forms of
/// eqs. (54)-(59), not from a state-space conversion.
///
/// Raises
/// ------
/// ImproperError
///     A plant that is not strictly proper.
/// ObservabilityError
///     A generator eigenvalue equal to a plant zero (section 3.1.1).
/// InvalidValueError, DimensionError, UnstableError
///     Bad generator, bandwidth, pole count or unstable poles.
#[pyclass(frozen, module = "dobkit._core", name = "Uido")]
pub struct PyUido {
    pub(crate) inner: Uido,
    args: Py<PyTuple>,
    /// The observer poles as designed (roots of the target, exact): the equivalent DEF's.
    poles: Vec<Complex64>,
}

fn generator(obj: &Bound<'_, PyAny>) -> PyResult<Poly> {
    if obj.is_instance_of::<PyInt>() {
        let k = int_arg(obj, "disturbance")?;
        if k < 1 {
            return Err(InvalidValueError::new_err(format!(
                "disturbance: the generator order k must be >= 1, got {k}"
            )));
        }
        return Ok(Poly::monomial(crate::error::check_order(
            "disturbance (the generator order k)",
            k,
        )?));
    }
    let c = real_vec(obj, "disturbance")?;
    if c.len() < 2 || c[0] != 1.0 {
        return Err(InvalidValueError::new_err(format!(
            "disturbance: the generator polynomial must be monic of degree >= 1 (descending coefficients starting with 1), got {c:?}"
        )));
    }
    Ok(Poly::from_descending(&c)?)
}

#[pymethods]
impl PyUido {
    /// The nominal plant ``P_n = N / D`` the observer was designed for (eq. 33).
    #[getter]
    fn nominal(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.nominal()?))
    }

    #[new]
    #[pyo3(signature = (plant, *, disturbance = None, bandwidth = None, poles = None, prototype = "binomial"))]
    fn new(
        py: Python<'_>,
        plant: &Bound<'_, PyAny>,
        disturbance: Option<&Bound<'_, PyAny>>,
        bandwidth: Option<f64>,
        poles: Option<&Bound<'_, PyAny>>,
        prototype: &str,
    ) -> PyResult<Self> {
        let p = system_tf(plant)?;
        let one = 1i64.into_pyobject(py)?.into_any();
        let dist = disturbance.unwrap_or(&one);
        let g = generator(dist)?;
        let n = p.den().degree() + g.degree();
        let (target, design_poles) = match (bandwidth, poles) {
            (Some(w), None) => {
                let bw = match prototype {
                    "binomial" => false,
                    "butterworth" => true,
                    other => {
                        return Err(InvalidValueError::new_err(format!(
                            "prototype must be 'binomial' or 'butterworth', got {other:?}"
                        )))
                    }
                };
                let roots = uido::prototype_poles(n, w, bw)?;
                (Poly::from_roots(&roots)?, roots)
            }
            (None, Some(pl)) => {
                let pts = complex_points(pl, "poles")?;
                let roots: Vec<Complex64> = pts.as_array().iter().copied().collect();
                if roots.len() != n {
                    return Err(DimensionError::new_err(format!(
                        "poles: the UIDO has n_p + k = {n} poles, got {}",
                        roots.len()
                    )));
                }
                if let Some(bad) = roots.iter().find(|z| z.re.is_nan() || z.re >= 0.0) {
                    return Err(UnstableError::new_err(format!(
                        "observer poles must be in the open left half plane, got {bad}"
                    )));
                }
                (Poly::from_roots(&roots)?, roots)
            }
            _ => {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "Uido: give exactly one of bandwidth= or poles=",
                ))
            }
        };
        let inner = uido::uido(&p, &g, &target)?;
        // What was designed, not the caller's (mutable) objects: the pickle rebuilds from these.
        let deepcopy = py.import("copy")?.getattr("deepcopy")?;
        let args = PyTuple::new(
            py,
            [
                Bound::new(py, PyTransferFunction::wrap(p.clone()))?.into_any(),
                deepcopy.call1((dist,))?,
                bandwidth.into_pyobject(py)?.into_any(),
                match poles {
                    Some(pl) => deepcopy.call1((pl,))?,
                    None => py.None().into_bound(py),
                },
                PyString::new(py, prototype).into_any(),
            ],
        )?
        .unbind();
        Ok(Self {
            inner,
            args,
            poles: design_poles,
        })
    }

    /// ``A_uido`` (eq. 41).
    #[getter]
    #[allow(non_snake_case)]
    fn A<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.a)
    }
    /// ``B_uido`` (eq. 42).
    #[getter]
    #[allow(non_snake_case)]
    fn B<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.b)
    }
    /// ``C_uido`` (eq. 43).
    #[getter]
    #[allow(non_snake_case)]
    fn C<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.c)
    }
    /// ``K_uido = [0 C_d]`` (eq. 46).
    #[getter]
    #[allow(non_snake_case)]
    fn K<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.k)
    }
    /// ``L = [L_p; L_k]`` (eq. 47), a column.
    #[getter]
    #[allow(non_snake_case)]
    fn L<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = &self.inner.l;
        to_numpy(py, &DMatrix::from_column_slice(l.len(), 1, l.as_slice()))
    }
    /// ``Xi(s)`` of eqs. (51)-(52), descending coefficients.
    #[getter]
    #[allow(non_snake_case)]
    fn Xi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.xi().to_descending())
    }
    /// ``y -> d_hat`` (eqs. 44, 56): ``det(sI - A) Xi / det(sI - A_uido + L C_uido)``.
    #[getter]
    #[allow(non_snake_case)]
    fn H_yd(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.h_yd()?))
    }
    /// ``u -> d_hat`` (eqs. 45, 57): ``-N Xi / det(sI - A_uido + L C_uido)``.
    #[getter]
    #[allow(non_snake_case)]
    fn H_ud(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.h_ud()?))
    }
    /// ``Q_UIDO = -H_ud`` (eq. 59), relative degree ``rho_p + 1``.
    #[getter]
    #[allow(non_snake_case)]
    fn Q(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.q()?))
    }
    /// ``1 - Q_UIDO = det(sI - A + L_p C) det(sI - A_d) / Delta``: contains the generator.
    fn one_minus_q(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.one_minus_q()?))
    }
    /// ``det(sI - A_uido + L C_uido)`` (eq. 50), descending coefficients.
    fn char_poly<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.char_poly().to_descending())
    }
    /// The equivalent DEF (section 3.3, eqs. 60-61).
    ///
    /// For the generator ``1/s^k``: a :class:`QFilter` of the eq. (21) structure with
    /// ``N_u = N``, ``n_i = k``, ``rho_q = rho_p + 1`` and ``n_q = n_p + k``, whose poles are the
    /// UIDO's; it is the same filter as :attr:`Q`. For a general generator: ``Q_UIDO`` as a
    /// :class:`TransferFunction` of the eq. (62) structure (``1 - Q`` contains the generator
    /// polynomial, the numerator contains ``N``).
    fn to_def<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (n, d, g) = self.inner.polys();
        let k = g.degree();
        if g.coeffs()[..k].iter().any(|&c| c != 0.0) {
            return Ok(Bound::new(py, PyTransferFunction::wrap(self.inner.q()?))?.into_any());
        }
        let plant = crate::tf::TransferFunction::new(n.clone(), d.clone(), None)?;
        let zeros = if n.degree() > 0 {
            crate::qfilter::conjugate_closed(&n.roots()?, 1e-9)?
        } else {
            Vec::new()
        };
        let proto = PyArray1::from_vec(py, self.poles.clone()).into_any();
        let rho_p = (d.degree() - n.degree()) as i64;
        let q = super::qfilter::design_q_positional(
            &Bound::new(py, PyTransferFunction::wrap(plant))?.into_any(),
            None,
            &(k as i64).into_pyobject(py)?.into_any(),
            Some(&(rho_p + 1).into_pyobject(py)?.into_any()),
            &proto,
            &PyArray1::from_vec(py, zeros).into_any(),
        )?;
        Ok(q.into_any())
    }

    /// The observer as a :class:`StateSpace` with inputs ``(u, y)`` and outputs
    /// ``(d_hat, x_hat)`` (the plant-state estimate: the UIDO's second advantage, 3.1.1).
    fn observer_ss(&self) -> PyResult<PyStateSpace> {
        Ok(PyStateSpace::wrap(self.inner.observer_ss()?))
    }
    /// ``(plant, disturbance, bandwidth, poles, prototype)`` as given, for pickling and
    /// :func:`dobkit.interop` helpers.
    #[getter]
    fn _args<'py>(&self, py: Python<'py>) -> Bound<'py, PyTuple> {
        self.args.bind(py).clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.import("dobkit._core")?.getattr("_uido_from_args")?;
        PyTuple::new(py, [f, self.args.bind(py).clone().into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Uido(n_p={}, k={}, poles={})",
            self.inner.plant.n_states(),
            self.inner.polys().2.degree(),
            self.inner.a.nrows()
        )
    }
}

/// Rebuilds a :class:`Uido` from its constructor arguments (pickling).
#[pyfunction]
#[pyo3(name = "_uido_from_args")]
fn uido_from_args(
    py: Python<'_>,
    plant: &Bound<'_, PyAny>,
    disturbance: &Bound<'_, PyAny>,
    bandwidth: Option<f64>,
    poles: &Bound<'_, PyAny>,
    prototype: &str,
) -> PyResult<PyUido> {
    let poles = (!poles.is_none()).then_some(poles);
    PyUido::new(py, plant, Some(disturbance), bandwidth, poles, prototype)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyUido>()?;
    m.add_function(wrap_pyfunction!(uido_from_args, m)?)?;
    Ok(())
}

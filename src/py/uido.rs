//! `dobkit.Uido`: Johnson's observer in the paper's form (section 3).

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use super::convert::to_numpy;
use super::convert::{complex_points, int_arg, real_vec};
use super::errors::InvalidValueError;
use super::lti::system_tf;
use super::lti::PyStateSpace;
use super::lti::PyTransferFunction;
use super::qfilter::{wrap_design, PyQFilter};
use crate::poly::Poly;
use crate::py::errors::to_py;
use crate::uido::{self, Def, Uido, UidoPoles};

/// Unknown Input Disturbance Observer (section 3, Johnson).
///
/// Parameters
/// ----------
/// plant : system
///     Strictly proper nominal plant ``P_n = N/D`` (eq. 33), realised in the observer
///     canonical form of eqs. (34)-(38).
/// integrators : int, default 1
///     ``k`` for the disturbance generator ``1/s^k`` (eqs. 31-32, 39): the ``n_i`` of a DEF
///     (:func:`design_q`), the same quantity.
/// generator : array_like, optional
///     Instead of ``integrators``: the descending coefficients of a monic generator polynomial
///     ``s^k + q_{k-1} s^{k-1} + ... + q_0``, e.g. ``[1, 0, w0**2]`` for a sinusoid at ``w0``.
/// cutoff : float, optional
///     Observer bandwidth for the ``prototype`` (all ``n_p + k`` poles at ``-cutoff``, or
///     Butterworth of that radius), as :func:`design_q`'s ``cutoff``.
/// poles : array_like of complex, optional
///     Explicit ``n_p + k`` stable, conjugate-closed observer poles (instead of ``cutoff``).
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
///
/// Examples
/// --------
/// The UIDO of a mass with a ``1/s^2`` disturbance generator and all observer poles at -100:
///
/// >>> P_n = dobkit.tf([1], [2.0, 0, 0])
/// >>> U = dobkit.Uido(P_n, integrators=2, cutoff=100.0)
/// >>> U
/// Uido(n_p=2, integrators=2, order=4)
/// >>> U.L.ravel()
/// array([6.e+04, 4.e+02, 2.e+08, 8.e+06])
///
/// It is the DEF whose Q has ``rho_q = rho_p + 1`` (section 3.3):
///
/// >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0, relative_degree=3)
/// >>> U.Q.allclose(Q)
/// True
#[pyclass(frozen, module = "dobkit._core", name = "Uido")]
pub struct PyUido {
    pub(crate) inner: Uido,
    args: Py<PyTuple>,
}

/// The generator `s^k` of `integrators=k`.
fn integrator_generator(obj: &Bound<'_, PyAny>) -> PyResult<Poly> {
    let k = int_arg(obj, "integrators")?;
    if k < 1 {
        return Err(InvalidValueError::new_err(format!(
            "integrators: the generator order k must be >= 1, got {k}"
        )));
    }
    Ok(Poly::monomial(
        crate::error::check_order("integrators (the generator order k)", k).map_err(to_py)?,
    ))
}

/// A monic generator polynomial from descending coefficients.
fn generator_poly(obj: &Bound<'_, PyAny>) -> PyResult<Poly> {
    let c = real_vec(obj, "generator")?;
    if c.len() < 2 || c[0] != 1.0 {
        return Err(InvalidValueError::new_err(format!(
            "generator: the polynomial must be monic of degree >= 1 (descending coefficients starting with 1), got {c:?}"
        )));
    }
    Poly::from_descending(&c).map_err(to_py)
}

impl PyUido {
    /// The design, with the arguments its pickle rebuilds it from (the parsed values, not the
    /// caller's mutable objects).
    fn build(
        py: Python<'_>,
        plant: crate::tf::TransferFunction,
        generator: Poly,
        poles: UidoPoles,
    ) -> PyResult<Self> {
        let inner = uido::uido_with_poles(&plant, &generator, &poles).map_err(to_py)?;
        Self::with_args(py, inner, plant, &generator, &poles)
    }

    /// A designed UIDO with the arguments that rebuild it.
    fn with_args(
        py: Python<'_>,
        inner: Uido,
        plant: crate::tf::TransferFunction,
        generator: &Poly,
        poles: &UidoPoles,
    ) -> PyResult<Self> {
        let (cutoff, given, prototype) = match poles {
            UidoPoles::Prototype {
                bandwidth,
                butterworth,
            } => (
                Some(*bandwidth),
                py.None().into_bound(py),
                if *butterworth {
                    "butterworth"
                } else {
                    "binomial"
                },
            ),
            UidoPoles::Given(p) => (None, PyArray1::from_slice(py, p).into_any(), "binomial"),
        };
        let args = PyTuple::new(
            py,
            [
                Bound::new(py, PyTransferFunction::wrap(plant))?.into_any(),
                PyArray1::from_vec(py, generator.to_descending()).into_any(),
                cutoff.into_pyobject(py)?.into_any(),
                given,
                PyString::new(py, prototype).into_any(),
            ],
        )?
        .unbind();
        Ok(Self { inner, args })
    }
}

/// The observer poles of `cutoff=` with a prototype, or of `poles=`.
fn observer_poles(
    cutoff: Option<f64>,
    poles: Option<&Bound<'_, PyAny>>,
    prototype: &str,
) -> PyResult<UidoPoles> {
    match (cutoff, poles) {
        (Some(w), None) => Ok(UidoPoles::Prototype {
            bandwidth: w,
            butterworth: match prototype {
                "binomial" => false,
                "butterworth" => true,
                other => {
                    return Err(InvalidValueError::new_err(format!(
                        "prototype must be 'binomial' or 'butterworth', got {other:?}"
                    )))
                }
            },
        }),
        (None, Some(pl)) => {
            let pts = complex_points(pl, "poles")?;
            Ok(UidoPoles::Given(pts.as_array().iter().copied().collect()))
        }
        _ => Err(pyo3::exceptions::PyTypeError::new_err(
            "Uido: give exactly one of cutoff= or poles=",
        )),
    }
}

#[pymethods]
impl PyUido {
    /// The nominal plant ``P_n = N / D`` the observer was designed for (eq. 33).
    #[getter]
    fn nominal(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(
            self.inner.nominal().map_err(to_py)?,
        ))
    }

    #[new]
    #[pyo3(signature = (plant, *, integrators = None, generator = None, cutoff = None, poles = None, prototype = "binomial"))]
    fn new(
        py: Python<'_>,
        plant: &Bound<'_, PyAny>,
        integrators: Option<&Bound<'_, PyAny>>,
        generator: Option<&Bound<'_, PyAny>>,
        cutoff: Option<f64>,
        poles: Option<&Bound<'_, PyAny>>,
        prototype: &str,
    ) -> PyResult<Self> {
        let p = system_tf(plant)?;
        let g = match (integrators, generator) {
            (Some(_), Some(_)) => {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "Uido: give integrators= or generator=, not both",
                ))
            }
            (Some(k), None) => integrator_generator(k)?,
            (None, Some(g)) => generator_poly(g)?,
            (None, None) => Poly::monomial(1),
        };
        Self::build(py, p, g, observer_poles(cutoff, poles, prototype)?)
    }

    /// ``A_uido`` (eq. 41).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.a)
    }
    /// ``B_uido`` (eq. 42).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.b)
    }
    /// ``C_uido`` (eq. 43).
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.c)
    }
    /// ``K_uido = [0 C_d]`` (eq. 46).
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.k)
    }
    /// ``L = [L_p; L_k]`` (eq. 47), a column.
    #[getter(L)]
    fn l<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = &self.inner.l;
        to_numpy(py, &DMatrix::from_column_slice(l.len(), 1, l.as_slice()))
    }
    /// ``Xi(s)`` of eqs. (51)-(52), descending coefficients.
    #[getter(Xi)]
    fn xi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.xi().to_descending())
    }
    /// ``y -> d_hat`` (eqs. 44, 56): ``det(sI - A) Xi / det(sI - A_uido + L C_uido)``.
    #[getter(H_yd)]
    fn h_yd(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.h_yd().map_err(to_py)?))
    }
    /// ``u -> d_hat`` (eqs. 45, 57): ``-N Xi / det(sI - A_uido + L C_uido)``.
    #[getter(H_ud)]
    fn h_ud(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.h_ud().map_err(to_py)?))
    }
    /// ``Q_UIDO = -H_ud`` (eq. 59), relative degree ``rho_p + 1``.
    #[getter(Q)]
    fn q(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.q().map_err(to_py)?))
    }
    /// ``1 - Q_UIDO = det(sI - A + L_p C) det(sI - A_d) / Delta``: contains the generator.
    ///
    /// Examples
    /// --------
    /// >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    /// >>> U.one_minus_q().zeros_at_dc  # the generator 1/s^2
    /// 2
    fn one_minus_q(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(
            self.inner.one_minus_q().map_err(to_py)?,
        ))
    }
    /// ``det(sI - A_uido + L C_uido)`` (eq. 50), descending coefficients.
    ///
    /// Examples
    /// --------
    /// >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=1, cutoff=10.0)
    /// >>> U.char_poly()  # (s + 10)^3: all observer poles at -10
    /// array([   1.,   30.,  300., 1000.])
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
    ///
    /// Examples
    /// --------
    /// >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    /// >>> U = dobkit.Uido(P_n, integrators=2, cutoff=100.0)
    /// >>> Q = U.to_def()  # eqs. (60)-(61)
    /// >>> Q.allclose(U.Q), Q.relative_degree  # rho_q = rho_p + 1
    /// (True, 3)
    fn to_def<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.inner.to_def().map_err(to_py)? {
            Def::Q { plant, spec, q } => {
                wrap_design(py, plant, &spec, *q, "poles".into())?.into_any()
            }
            Def::Filter(g) => Bound::new(py, PyTransferFunction::wrap(g))?.into_any(),
        })
    }

    /// The UIDO that implements the DEF filter ``q`` on the nominal ``plant`` (section 3.3, the
    /// other direction of :meth:`to_def`), if one exists.
    ///
    /// A DEF is a UIDO exactly when its Q has the UIDO's structure (eqs. 59-61): relative
    /// degree ``rho_q = rho_p + 1`` (section 3.4.1), ``N_u = N`` (every plant zero in Q's
    /// numerator, section 3.4.2) and hence order ``n_q = n_p + n_i``. The UIDO then has the
    /// generator ``1/s^n_i`` and Q's poles as observer poles.
    ///
    /// Parameters
    /// ----------
    /// q : QFilter
    ///     From :func:`design_q`.
    /// plant : system
    ///     The nominal plant ``q`` was designed for.
    ///
    /// Returns
    /// -------
    /// Uido
    ///
    /// Raises
    /// ------
    /// InvalidValueError
    ///     Naming the condition that fails (relative degree, ``N_u``, another plant).
    ///
    /// Examples
    /// --------
    /// >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    /// >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0, relative_degree=3)
    /// >>> U = dobkit.Uido.from_def(Q, P_n)
    /// >>> U
    /// Uido(n_p=2, integrators=2, order=4)
    /// >>> U.Q.allclose(Q)  # the UIDO's Q is the DEF's (eqs. 59-61)
    /// True
    ///
    /// A Q with ``rho_q = rho_p`` (eq. 22's smallest) has no UIDO:
    ///
    /// >>> dobkit.Uido.from_def(dobkit.design_q(P_n, integrators=2, cutoff=100.0), P_n)
    /// Traceback (most recent call last):
    ///     ...
    /// dobkit.InvalidValueError: ...
    #[staticmethod]
    fn from_def(py: Python<'_>, q: &Bound<'_, PyAny>, plant: &Bound<'_, PyAny>) -> PyResult<Self> {
        let q = q.cast::<PyQFilter>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "q: expected a QFilter from design_q, got {}",
                q.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        let p = system_tf(plant)?;
        let inner = Uido::from_def(q.get().inner(), &p).map_err(to_py)?;
        let generator = Poly::monomial(q.get().inner().integrators());
        let poles = UidoPoles::Given(inner.poles().map_err(to_py)?);
        Self::with_args(py, inner, p, &generator, &poles)
    }

    /// The observer as a :class:`StateSpace` with inputs ``(u, y)`` and outputs
    /// ``(d_hat, x_hat)`` (the plant-state estimate: the UIDO's second advantage, 3.1.1).
    ///
    /// Examples
    /// --------
    /// >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=1, cutoff=10.0)
    /// >>> obs = U.observer_ss()
    /// >>> obs.ninputs, obs.noutputs  # (u, y) -> (d_hat, x_hat)
    /// (2, 3)
    fn observer_ss(&self) -> PyResult<PyStateSpace> {
        Ok(PyStateSpace::wrap(self.inner.observer_ss().map_err(to_py)?))
    }
    /// ``(plant, generator, cutoff, poles, prototype)`` as parsed: what the pickle rebuilds
    /// the design from.
    #[getter]
    fn _args<'py>(&self, py: Python<'py>) -> Bound<'py, PyTuple> {
        self.args.bind(py).clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.import("dobkit._core")?.getattr("_uido_from_args")?;
        PyTuple::new(py, [f, self.args.bind(py).clone().into_any()])
    }

    /// The gains and the equivalent Q (section 3.3) in LaTeX, for notebooks.
    fn _repr_latex_(&self) -> PyResult<String> {
        let l = &self.inner.l;
        let l = DMatrix::from_column_slice(l.len(), 1, l.as_slice());
        let q = self.inner.q().map_err(to_py)?;
        let num = super::format::poly(q.num(), "s", true);
        let den = super::format::poly(q.den(), "s", true);
        Ok(format!(
            "$$\\text{{UIDO}}\\ (n_p = {}, k = {}):\\quad L = {},\\quad Q = \\frac{{{num}}}{{{den}}}$$",
            self.inner.plant.n_states(),
            self.inner.polys().2.degree(),
            super::format::matrix_latex(&l)
        ))
    }

    /// The arguments' names: `integrators=k` for the generator `1/s^k`, any other generator
    /// by its coefficients; `order` is the observer's (`n_p + k`), a count, not its poles.
    fn __repr__(&self) -> String {
        let g = self.inner.polys().2;
        let k = g.degree();
        let generator = if g.coeffs()[..k].iter().all(|c| *c == 0.0) {
            format!("integrators={k}")
        } else {
            format!("generator={:?}", g.to_descending())
        };
        format!(
            "Uido(n_p={}, {generator}, order={})",
            self.inner.plant.n_states(),
            self.inner.a.nrows()
        )
    }
}

/// Rebuilds a :class:`Uido` from its parsed arguments (pickling).
#[pyfunction]
#[pyo3(name = "_uido_from_args")]
fn uido_from_args(
    py: Python<'_>,
    plant: &Bound<'_, PyAny>,
    generator: &Bound<'_, PyAny>,
    cutoff: Option<f64>,
    poles: &Bound<'_, PyAny>,
    prototype: &str,
) -> PyResult<PyUido> {
    let poles = (!poles.is_none()).then_some(poles);
    PyUido::build(
        py,
        system_tf(plant)?,
        generator_poly(generator)?,
        observer_poles(cutoff, poles, prototype)?,
    )
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyUido>()?;
    m.add_function(wrap_pyfunction!(uido_from_args, m)?)?;
    Ok(())
}

//! `dobkit.design_q` and `dobkit.QFilter` (a TransferFunction subclass with the design data).

use num_complex::Complex64;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use super::convert::{complex_points, order_arg};
use super::errors::InvalidValueError;
use super::lti::PyTransferFunction;
use crate::poly::Poly;
use crate::py::errors::to_py;
use crate::qfilter::{self, Prototype, QFilter, QSpec, UnstableZeros};
use crate::tf::TransferFunction;

/// A Q filter designed by :func:`design_q`: a :class:`TransferFunction` with the design
/// quantities of eqs. (18)-(22) as attributes.
///
/// Attributes
/// ----------
/// order : int
///     ``n_q = n_i + rho_q + n_u - 1`` (eq. 22).
/// relative_degree : int
///     ``rho_q`` (inherited from :class:`TransferFunction`).
/// integrators : int
///     ``n_i``, the integrators of ``1/(1 - Q)`` (eq. 19).
/// n_u : int
///     Degree of ``N_u`` (the plant zeros Q's numerator contains, eq. 20).
/// f : numpy.ndarray
///     ``f_1 .. f_nq`` of the denominator, ascending (``f[0]`` multiplies ``s``, or
///     ``delta = (z - 1)/dt`` for a discrete Q).
/// g : numpy.ndarray
///     ``g_1 .. g_nu`` of eq. (21).
/// cutoff : float or None
/// prototype : str
///     ``"binomial"``, ``"butterworth"``, ``"poles"`` or ``"denominator"``.
///
/// Examples
/// --------
/// >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
/// >>> Q.order, Q.relative_degree, Q.integrators, Q.n_u
/// (3, 2, 2, 0)
/// >>> Q.f  # f_1 .. f_3 of the binomial (s/100 + 1)^3
/// array([3.e-02, 3.e-04, 1.e-06])
/// >>> Q.num  # Q's numerator f_1 s + 1 gives 1 - Q two zeros at s = 0 (eq. 19)
/// array([0.03, 1.  ])
#[pyclass(frozen, extends = PyTransferFunction, module = "dobkit._core", name = "QFilter")]
pub struct PyQFilter {
    inner: QFilter,
    cutoff: Option<f64>,
    prototype: String,
    // (callable, args) that rebuild this filter: the design, or c2d of the continuous one
    reduce: Py<PyTuple>,
}

impl PyQFilter {
    pub(crate) fn inner(&self) -> &QFilter {
        &self.inner
    }
}

#[pymethods]
impl PyQFilter {
    /// The nominal plant ``P_n = N_u N_s / D`` this Q was designed for.
    #[getter]
    fn nominal(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(
            self.inner.nominal().map_err(to_py)?,
        ))
    }

    /// ``n_q`` (eq. 22).
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    /// ``n_i``: integrators of ``1/(1 - Q)`` (eq. 19).
    #[getter]
    fn integrators(&self) -> usize {
        self.inner.integrators()
    }
    /// ``n_u = deg N_u``.
    #[getter]
    fn n_u(&self) -> usize {
        self.inner.n_u()
    }
    /// ``f_1 .. f_nq``, ascending (``f[0]`` is the coefficient of ``s``; of
    /// ``delta = (z - 1)/dt`` for a discrete Q).
    #[getter]
    fn f<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.f())
    }
    /// ``g_1 .. g_nu`` of eq. (21), ascending (in ``delta`` for a discrete Q).
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.g())
    }
    /// Prototype cutoff in rad/s (``None`` for explicit poles).
    #[getter]
    fn cutoff(&self) -> Option<f64> {
        self.cutoff
    }
    /// ``"binomial"``, ``"butterworth"`` or ``"poles"``.
    #[getter]
    fn prototype(&self) -> &str {
        &self.prototype
    }
    /// The designed poles of Q (known exactly, never recomputed from coefficients), in
    /// the ``s`` plane, or the ``z`` plane for a discrete Q.
    #[getter]
    fn design_poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_vec(py, self.inner.plane_poles())
    }

    /// The computation delay ``d`` in samples that the design nominal ``P_n z^-d``
    /// includes (discrete designs; ``0`` otherwise).
    #[getter]
    fn delay(&self) -> usize {
        self.inner.delay()
    }
    /// ``N_u`` (descending, ``N_u(0) = 1``): the plant zeros in Q's numerator (a polynomial
    /// in ``delta`` with ``N_u`` = 1 at ``z = 1`` for a discrete Q).
    #[getter(N_u)]
    fn nu_coeffs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.nu_poly().to_descending())
    }

    /// ``1 - Q``: its numerator has exactly ``n_i`` zeros at ``s = 0`` (eq. 19), or the
    /// factor ``(z - 1)^n_i`` of a discrete Q (held exactly in the delta operator).
    ///
    /// Examples
    /// --------
    /// >>> Q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
    /// >>> S_dob = Q.one_minus_q()
    /// >>> S_dob.zeros_at_dc  # n_i zeros at s = 0 (eq. 19), exactly
    /// 2
    fn one_minus_q(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(
            self.inner.one_minus().map_err(to_py)?,
        ))
    }

    /// ``Q P_n^-1`` with ``N_u`` cancelled by construction: ``R D / (F N_s)`` where the
    /// numerator of Q is ``N_u R``. Proper (``rho_q >= rho_p``) and stable (``F``, ``N_s``
    /// stable), also for non-minimum-phase plants (section 2.3).
    ///
    /// Parameters
    /// ----------
    /// plant : system
    ///     The nominal plant Q was designed for: ``P_n`` as passed to :func:`design_q`, or
    ///     (a design with a computation delay ``d``) ``Q.nominal``, which is ``P_n z^-d``.
    ///     Either way the result is ``Q (P_n z^-d)^-1``.
    ///
    /// Examples
    /// --------
    /// A non-minimum-phase plant: ``Q P_n^-1`` cancels its RHP zero by construction (eq. 21).
    ///
    /// >>> P_n = dobkit.tf([-0.1, 1.0], [1.0, 1.0, 0.0])
    /// >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=50.0)
    /// >>> K = Q.QPn_inv(P_n)
    /// >>> K.is_proper(), K.is_stable()
    /// (True, True)
    #[pyo3(name = "QPn_inv")]
    fn qpn_inv(&self, plant: &Bound<'_, PyAny>) -> PyResult<PyTransferFunction> {
        let p = super::lti::system_tf(plant)?;
        Ok(PyTransferFunction::wrap(
            self.inner.q_pn_inv(&p).map_err(to_py)?,
        ))
    }

    fn __repr__(&self) -> String {
        let cutoff = self.cutoff.map_or("None".to_string(), |w| format!("{w:?}"));
        format!(
            "QFilter(order={}, relative_degree={}, integrators={}, n_u={}, prototype={:?}, cutoff={cutoff})",
            self.inner.order(),
            self.inner.relative_degree(),
            self.inner.integrators(),
            self.inner.n_u(),
            self.prototype,
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        Ok(slf.get().reduce.bind(slf.py()).clone())
    }
}

fn parse_prototype(obj: &Bound<'_, PyAny>) -> PyResult<(Prototype, String)> {
    if let Ok(g) = obj.cast::<PyTransferFunction>() {
        if let Some(dt) = g.get().inner.dt() {
            return Err(super::errors::TimebaseError::new_err(format!(
                "prototype: a transfer function prototype gives Q's denominator in the s plane, this one is discrete (dt={dt}); give z-plane poles as z_poles=, or a continuous prototype"
            )));
        }
        return Ok((
            Prototype::Denominator(g.get().inner.den().clone()),
            "denominator".into(),
        ));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return match s.to_str()? {
            "binomial" => Ok((Prototype::Binomial, "binomial".into())),
            "butterworth" => Ok((Prototype::Butterworth, "butterworth".into())),
            other => Err(InvalidValueError::new_err(format!(
                "prototype must be 'binomial', 'butterworth' or a list of poles, got {other:?}"
            ))),
        };
    }
    let pts = complex_points(obj, "prototype poles")?;
    Ok((
        Prototype::Poles(pts.as_array().iter().copied().collect()),
        "poles".into(),
    ))
}

fn parse_unstable(obj: &Bound<'_, PyAny>) -> PyResult<UnstableZeros> {
    if let Ok(s) = obj.cast::<PyString>() {
        return match s.to_str()? {
            "auto" => Ok(UnstableZeros::Auto),
            other => Err(InvalidValueError::new_err(format!(
                "unstable_zeros must be 'auto' or a list of plant zeros, got {other:?}"
            ))),
        };
    }
    let pts = complex_points(obj, "unstable_zeros")?;
    Ok(UnstableZeros::Given(
        pts.as_array().iter().copied().collect(),
    ))
}

/// The design choices of :func:`design_q` as a [`QSpec`] and the prototype's name.
pub(crate) fn spec_args(
    cutoff: Option<f64>,
    integrators: &Bound<'_, PyAny>,
    relative_degree: Option<&Bound<'_, PyAny>>,
    prototype: &Bound<'_, PyAny>,
    unstable_zeros: &Bound<'_, PyAny>,
    delay: &Bound<'_, PyAny>,
    z_poles: Option<&Bound<'_, PyAny>>,
) -> PyResult<(QSpec, String)> {
    let integrators = order_arg(integrators, "integrators")?;
    let relative_degree = relative_degree
        .map(|r| order_arg(r, "relative_degree"))
        .transpose()?;
    let (proto, name) = match z_poles {
        Some(z) => {
            if !prototype.is_none() {
                return Err(InvalidValueError::new_err(
                    "give either prototype or z_poles, not both",
                ));
            }
            let pts = complex_points(z, "z_poles")?;
            (
                Prototype::ZPoles(pts.as_array().iter().copied().collect()),
                "poles".to_string(),
            )
        }
        None if prototype.is_none() => (Prototype::Binomial, "binomial".to_string()),
        None => parse_prototype(prototype)?,
    };
    let spec = QSpec {
        cutoff,
        integrators,
        relative_degree,
        prototype: proto,
        unstable_zeros: parse_unstable(unstable_zeros)?,
        delay: order_arg(delay, "delay")?,
    };
    Ok((spec, name))
}

/// Positional form used by pickling; see :func:`design_q`.
#[pyfunction]
#[pyo3(name = "_design_q")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn design_q_positional<'py>(
    plant: &Bound<'py, PyAny>,
    cutoff: Option<f64>,
    integrators: &Bound<'py, PyAny>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    prototype: &Bound<'py, PyAny>,
    unstable_zeros: &Bound<'py, PyAny>,
    delay: &Bound<'py, PyAny>,
    z_poles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyQFilter>> {
    let py = plant.py();
    let p = super::lti::system_tf(plant)?;
    let (spec, name) = spec_args(
        cutoff,
        integrators,
        relative_degree,
        prototype,
        unstable_zeros,
        delay,
        z_poles,
    )?;
    let q = qfilter::design_q(&p, &spec).map_err(to_py)?;
    wrap_design(py, p, &spec, q, name)
}

/// A designed filter as a `QFilter`, with the arguments its pickle re-runs the design from:
/// what was designed (the plant as an immutable dobkit system, the parsed prototype and
/// zeros), not the caller's mutable objects.
pub(crate) fn wrap_design<'py>(
    py: Python<'py>,
    plant: TransferFunction,
    spec: &QSpec,
    q: QFilter,
    prototype_name: String,
) -> PyResult<Bound<'py, PyQFilter>> {
    let points = |v: &[Complex64]| PyArray1::from_slice(py, v).into_any();
    let none = py.None().into_bound(py);
    let prototype = match &spec.prototype {
        Prototype::Binomial => PyString::new(py, "binomial").into_any(),
        Prototype::Butterworth => PyString::new(py, "butterworth").into_any(),
        Prototype::Poles(p) => points(p),
        Prototype::ZPoles(_) => none.clone(),
        Prototype::Denominator(d) => Bound::new(
            py,
            PyTransferFunction::wrap(
                TransferFunction::new(Poly::constant(1.0), d.clone(), None).map_err(to_py)?,
            ),
        )?
        .into_any(),
    };
    let unstable_zeros = match &spec.unstable_zeros {
        UnstableZeros::Auto => PyString::new(py, "auto").into_any(),
        UnstableZeros::Given(z) => points(z),
    };
    let args = PyTuple::new(
        py,
        [
            Bound::new(py, PyTransferFunction::wrap(plant))?.into_any(),
            spec.cutoff.into_pyobject(py)?.into_any(),
            spec.integrators.into_pyobject(py)?.into_any(),
            spec.relative_degree.into_pyobject(py)?.into_any(),
            prototype,
            unstable_zeros,
            spec.delay.into_pyobject(py)?.into_any(),
            match &spec.prototype {
                Prototype::ZPoles(z) => points(z),
                _ => none,
            },
        ],
    )?;
    let f = py.import("dobkit._core")?.getattr("_design_q")?;
    let explicit = matches!(
        spec.prototype,
        Prototype::Poles(_) | Prototype::Denominator(_) | Prototype::ZPoles(_)
    );
    let cutoff = if explicit { None } else { spec.cutoff };
    let reduce = PyTuple::new(py, [f, args.into_any()])?.unbind();
    wrap(py, q, cutoff, prototype_name, reduce)
}

pub(crate) fn wrap<'py>(
    py: Python<'py>,
    q: QFilter,
    cutoff: Option<f64>,
    prototype: String,
    reduce: Py<PyTuple>,
) -> PyResult<Bound<'py, PyQFilter>> {
    let init = PyClassInitializer::from(PyTransferFunction::wrap(q.tf().clone())).add_subclass(
        PyQFilter {
            cutoff,
            inner: q,
            prototype,
            reduce,
        },
    );
    Bound::new(py, init)
}

/// `c2d` of a designed filter: the structure-keeping discrete QFilter ([`QFilter::c2d`]),
/// pickled as that same call.
pub(crate) fn c2d_q<'py>(
    q: &Bound<'py, PyQFilter>,
    ts: f64,
    method: crate::discrete::Method,
    call: Bound<'py, PyTuple>,
) -> PyResult<Bound<'py, PyQFilter>> {
    let py = q.py();
    let me = q.get();
    let inner = me.inner.c2d(ts, method).map_err(to_py)?;
    let f = py.import("dobkit._core")?.getattr("c2d")?;
    let reduce = PyTuple::new(py, [f, call.into_any()])?.unbind();
    wrap(py, inner, me.cutoff, me.prototype.clone(), reduce)
}

/// Designs the Q filter of a Disturbance Estimating Filter (eqs. 18, 21, 22).
///
/// Parameters
/// ----------
/// plant : system
///     Nominal plant ``P_n = N/D`` (eq. 20), proper; continuous, or discrete (``dt`` set, e.g.
///     the ZOH image from :func:`c2d`) for a digital DOB designed in the delta operator
///     ``delta = (z - 1)/dt`` (docs/digital.md).
/// cutoff : float
///     Prototype cutoff in rad/s (section 2.4, step 4); not needed with explicit poles. In a
///     discrete design the prototype's poles ``p`` are mapped exactly, ``z = exp(p dt)``.
/// integrators : int, default 1
///     ``n_i``: integrators of ``1/(1 - Q)``, the disturbance model ``1/s^n_i`` (eq. 19).
/// relative_degree : int, optional
///     ``rho_q >= rho_p``; default ``rho_p`` (section 2.4, step 2).
/// prototype : {"binomial", "butterworth"}, array_like of complex, or TransferFunction
///     Poles of Q: all at ``-cutoff``, Butterworth on the circle of radius ``cutoff``, an
///     explicit conjugate-closed list of ``n_q`` stable poles, or a transfer function whose
///     denominator (degree ``n_q``, any scaling) becomes Q's. Always in the ``s`` plane.
/// unstable_zeros : "auto" or array_like of complex
///     ``N_u``: by default every plant zero with ``Re >= 0`` (discrete: ``|z| >= 1``, which
///     takes in the ZOH sampling zeros such as ``z = -1`` of ``1/s^2``); or an explicit list
///     of plant zeros (``N_s`` must stay stable), in the plant's own plane.
/// delay : int, default 0
///     Computation delay ``d`` in samples (discrete designs): Q is designed for ``P_n z^-d``,
///     so ``rho_q >= rho_p + d`` and ``Q (P_n z^-d)^-1`` is causal.
/// z_poles : array_like of complex, optional
///     Explicit poles of a discrete Q in the ``z`` plane (inside the unit circle), instead
///     of ``prototype``.
///
/// Returns
/// -------
/// QFilter
///     Order ``n_q = n_i + rho_q + n_u - 1`` (eq. 22). The lowest ``n_i`` numerator
///     coefficients equal the denominator's (so ``1 - Q`` has ``s^n_i`` exactly); the
///     remaining ``g_1 .. g_nu`` make ``N_u`` divide the numerator (eq. 21), found from the
///     triangular system ``N_u R = F (mod s^n_i)``. With ``n_u = 0`` this is eq. (18). A
///     discrete Q is the same construction in ``delta``: ``1 - Q`` has ``(z - 1)^n_i``
///     exactly and ``Q(1) = 1`` exactly.
///
/// Raises
/// ------
/// InvalidValueError
///     ``rho_q < rho_p``, ``cutoff <= 0`` or not finite, ``integrators < 1``, zeros that are
///     not plant zeros.
/// UnstableError
///     An unstable zero left out of ``N_u`` (discrete: a zero on or outside the unit
///     circle); unstable prototype poles.
/// TimebaseError
///     ``delay`` or ``z_poles`` with a continuous plant.
/// ObservabilityError
///     A plant zero at ``s = 0`` in ``N_u`` with ``n_i >= 1``: it cancels an integrator (the
///     unobservable augmented plant of section 3.4.4).
/// ImproperError
///     An improper plant.
///
/// Examples
/// --------
/// The mass ``P_n = 1/(m s^2)`` has relative degree 2, so Q needs ``rho_q >= 2``; with
/// ``n_i = 2`` eq. (22) gives ``n_q = 3``:
///
/// >>> P_n = dobkit.tf([1], [2.0, 0, 0])
/// >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0)
/// >>> Q
/// QFilter(order=3, relative_degree=2, integrators=2, n_u=0, prototype="binomial", cutoff=100.0)
/// >>> (1 - Q).zeros_at_dc, (Q / P_n).is_proper()
/// (2, True)
///
/// A non-minimum-phase plant: the RHP zero goes into Q's numerator (``N_u``, eq. 20):
///
/// >>> P_n = dobkit.tf([-0.1, 1], [1, 1, 0])
/// >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=50.0)
/// >>> Q.n_u, Q.zeros()
/// (1, array([10.+0.j]))
/// >>> (Q / P_n).minreal().is_stable()  # Q P_n^-1 cancels the zero exactly
/// True
#[pyfunction]
#[pyo3(
    signature = (plant, *, cutoff = None, integrators = None, relative_degree = None, prototype = None, unstable_zeros = None, delay = None, z_poles = None),
    text_signature = "(plant, *, cutoff=None, integrators=1, relative_degree=None, prototype=None, unstable_zeros=None, delay=0, z_poles=None)"
)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn design_q<'py>(
    plant: &Bound<'py, PyAny>,
    cutoff: Option<f64>,
    integrators: Option<&Bound<'py, PyAny>>,
    relative_degree: Option<&Bound<'py, PyAny>>,
    prototype: Option<&Bound<'py, PyAny>>,
    unstable_zeros: Option<&Bound<'py, PyAny>>,
    delay: Option<&Bound<'py, PyAny>>,
    z_poles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyQFilter>> {
    let py = plant.py();
    let none = py.None().into_bound(py);
    let auto = PyString::new(py, "auto").into_any();
    let one = 1i64.into_pyobject(py)?.into_any();
    let zero = 0i64.into_pyobject(py)?.into_any();
    design_q_positional(
        plant,
        cutoff,
        integrators.unwrap_or(&one),
        relative_degree,
        prototype.unwrap_or(&none),
        unstable_zeros.unwrap_or(&auto),
        delay.unwrap_or(&zero),
        z_poles,
    )
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyQFilter>()?;
    m.add_function(wrap_pyfunction!(design_q, m)?)?;
    m.add_function(wrap_pyfunction!(design_q_positional, m)?)?;
    Ok(())
}

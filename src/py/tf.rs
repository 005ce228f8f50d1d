//! The methods of `dobkit.TransferFunction` (the class is in `lti.rs`), a frozen wrapper of
//! [`crate::tf::TransferFunction`].

use num_complex::Complex64;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyFloat, PyInt, PyTuple};

use super::convert::{complex_points, parse_form, response, sampling_time, Response};
use super::errors::{DimensionError, InvalidValueError};
use super::format;
use super::lti::{
    missing_attribute, signal_names, to_control, ControlNames, PyStateSpace, PyTransferFunction,
    System,
};
use crate::py::errors::to_py;
use crate::tf::{TransferFunction, Var};

impl PyTransferFunction {
    /// The right-hand operand of an arithmetic operator as a transfer function in `self`'s
    /// timebase, or `None` (-> `NotImplemented`) for types we do not know.
    fn operand(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<TransferFunction>> {
        if let Ok(tf) = other.cast::<PyTransferFunction>() {
            return Ok(Some(tf.get().inner.clone()));
        }
        if other.is_instance_of::<PyBool>() {
            return Ok(None);
        }
        if other.is_instance_of::<PyFloat>() || other.is_instance_of::<PyInt>() {
            let k: f64 = other.extract()?;
            return Ok(Some(
                TransferFunction::gain(k, self.inner.dt()).map_err(to_py)?,
            ));
        }
        // numpy reals, python-control transfer functions
        super::lti::operand(other, self.inner.dt())
    }

    fn binary(
        &self,
        other: &Bound<'_, PyAny>,
        op: impl FnOnce(&TransferFunction, &TransferFunction) -> crate::Result<TransferFunction>,
    ) -> PyResult<Py<PyAny>> {
        let py = other.py();
        match self.operand(other)? {
            None => Ok(py.NotImplemented()),
            Some(o) => Ok(Py::new(py, Self::wrap(op(&self.inner, &o).map_err(to_py)?))?.into_any()),
        }
    }

    fn var(&self) -> &'static str {
        match self.inner.var() {
            Var::S => "s",
            Var::Z => "z",
            Var::Delta => "delta",
        }
    }

    /// Descending z coefficients `(num, den)`: python-control's form.
    fn z_coeffs(&self) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let g = self.inner.to_z().map_err(to_py)?;
        Ok((g.num().to_descending(), g.den().to_descending()))
    }
}

#[pymethods]
impl PyTransferFunction {
    #[new]
    #[pyo3(signature = (num, den, dt = None, *, var = "z"))]
    fn new(
        num: &Bound<'_, PyAny>,
        den: &Bound<'_, PyAny>,
        dt: Option<&Bound<'_, PyAny>>,
        var: &str,
    ) -> PyResult<Self> {
        Ok(Self::wrap(super::lti::tf_from_coeffs_in(
            num,
            den,
            sampling_time(dt)?,
            var,
        )?))
    }

    // numpy must defer to our reflected operators (np.float64(2) * G).
    #[classattr]
    fn __array_ufunc__(py: Python<'_>) -> Py<PyAny> {
        py.None()
    }

    /// Numerator coefficients, descending powers of ``s`` or ``z`` (python-control's form).
    ///
    /// A discrete function kept in the delta operator (``var == "delta"``, e.g. a discrete
    /// :class:`QFilter`) converts here; fast-sampled filters lose accuracy in z
    /// coefficients, so read ``delta_num`` for the exact ones.
    #[getter]
    fn num<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.z_coeffs()?.0))
    }

    /// Denominator coefficients, descending powers of ``s`` or ``z`` (see ``num``).
    #[getter]
    fn den<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.z_coeffs()?.1))
    }

    /// ``"s"`` (continuous), ``"z"`` or ``"delta"``: the variable the coefficients are
    /// held in. ``delta = (z - 1)/dt`` keeps a fast-sampled filter's ``(z - 1)^k`` factors
    /// and unit DC gain exact (docs/digital.md).
    #[getter(var)]
    fn variable(&self) -> &'static str {
        self.var()
    }

    /// Numerator coefficients in descending powers of ``delta = (z - 1)/dt`` (discrete
    /// systems; a z-form function is converted exactly, each coefficient rounded once).
    #[getter]
    fn delta_num<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.to_delta().map_err(to_py)?.num().to_descending(),
        ))
    }

    /// Denominator coefficients in descending powers of ``delta = (z - 1)/dt``.
    #[getter]
    fn delta_den<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.to_delta().map_err(to_py)?.den().to_descending(),
        ))
    }

    /// The same discrete function held in the delta operator ``delta = (z - 1)/dt``.
    ///
    /// Raises
    /// ------
    /// TimebaseError
    ///     For a continuous-time function.
    ///
    /// Examples
    /// --------
    /// >>> Gz = dobkit.tf([0.1], [1.0, -0.9], 0.1)  # z coefficients
    /// >>> Gd = Gz.to_delta()
    /// >>> Gd.var, Gd.delta_den  # 0.1 / (z - 0.9) = 0.1 / (0.1 delta + 0.1)
    /// ('delta', array([0.1, 0.1]))
    fn to_delta(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.to_delta().map_err(to_py)?))
    }

    /// The same function held in z coefficients (continuous functions are returned as
    /// they are). Fast-sampled filters lose accuracy in this form.
    ///
    /// Examples
    /// --------
    /// >>> Gd = dobkit.c2d(dobkit.tf([1.0], [1.0, 1.0]), 0.1)  # held in delta
    /// >>> Gz = Gd.to_z()
    /// >>> Gz.var, bool(np.isclose(Gz.den[1] / Gz.den[0], -np.exp(-0.1), rtol=1e-15))
    /// ('z', True)
    fn to_z(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.to_z().map_err(to_py)?))
    }

    /// Sampling time in seconds, or ``None`` for continuous time.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt()
    }

    /// ``deg den - deg num``; ``None`` for the zero transfer function.
    #[getter]
    fn relative_degree(&self) -> Option<i64> {
        self.inner.relative_degree()
    }

    /// Exact zeros at the origin net of exact poles there: the power of the factor
    /// ``s`` (``z`` for discrete systems) in the coefficients as stored, negative for
    /// integrators; ``0`` for the zero transfer function. E.g. ``n_i`` for ``1 - Q`` of a
    /// designed continuous filter (eq. 19).
    #[getter]
    fn zeros_at_origin(&self) -> i64 {
        self.inner.zeros_at_origin()
    }

    /// Exact zeros at DC net of exact poles there: the power of ``s`` (continuous) or of
    /// ``z - 1`` (discrete) in the coefficients, negative for integrators. ``n_i`` for
    /// ``1 - Q`` of any designed filter, continuous or discrete (eq. 19). In the delta
    /// form this is exact; in z coefficients roots at ``z = 1`` are counted by synthetic
    /// division to rounding.
    #[getter]
    fn zeros_at_dc(&self) -> i64 {
        self.inner.zeros_at_dc()
    }

    /// Poles (roots of the denominator) as a complex array.
    ///
    /// Roots at ``s = 0`` are exact; others come from companion-matrix eigenvalues in
    /// frequency-normalised coordinates, Newton-polished. Repeated poles are intrinsically
    /// accurate to about ``eps**(1/multiplicity)``.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
    /// >>> G.poles()
    /// array([-2.+0.j, -1.+0.j])
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        Ok(PyArray1::from_vec(py, self.inner.poles().map_err(to_py)?))
    }

    /// Zeros (roots of the numerator) as a complex array; empty for the zero function.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
    /// >>> G.zeros()
    /// array([-2.+0.j])
    fn zeros<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        Ok(PyArray1::from_vec(py, self.inner.zeros().map_err(to_py)?))
    }

    /// DC gain as a limit (``s -> 0``, or ``z -> 1`` in discrete time).
    ///
    /// Common factors ``s**k`` cancel exactly first: ``s/s`` gives ``1.0`` where
    /// python-control gives ``nan``. Leftover integrators give ``+-inf``.
    ///
    /// Examples
    /// --------
    /// >>> dobkit.tf([2.0], [4.0, 1.0]).dcgain()
    /// 2.0
    /// >>> s = dobkit.tf("s")
    /// >>> (s / s).dcgain()  # the common s cancels exactly (python-control gives nan)
    /// 1.0
    fn dcgain(&self) -> f64 {
        self.inner.dcgain()
    }

    /// True when ``deg num <= deg den``.
    ///
    /// Examples
    /// --------
    /// >>> dobkit.tf([1.0, 0.0], [1.0, 1.0]).is_proper(), dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]).is_proper()
    /// (True, False)
    fn is_proper(&self) -> bool {
        self.inner.is_proper()
    }

    /// True when ``deg num < deg den``.
    ///
    /// Examples
    /// --------
    /// >>> dobkit.tf([1.0, 0.0], [1.0, 1.0]).is_strictly_proper()
    /// False
    fn is_strictly_proper(&self) -> bool {
        self.inner.is_strictly_proper()
    }

    /// True when every pole lies in the open left half plane (discrete: open unit disc).
    ///
    /// Examples
    /// --------
    /// >>> dobkit.tf([1.0], [1.0, 1.0]).is_stable(), dobkit.tf([1.0], [1.0, 0.0]).is_stable()
    /// (True, False)
    /// >>> dobkit.tf([1.0], [1.0, -0.5], 0.1).is_stable()  # |z| = 0.5 < 1
    /// True
    fn is_stable(&self) -> PyResult<bool> {
        self.inner.is_stable().map_err(to_py)
    }

    /// True for discrete-time systems.
    ///
    /// Examples
    /// --------
    /// >>> dobkit.tf([1.0], [1.0, 1.0]).is_discrete(), dobkit.tf([1.0], [1.0, 1.0], 0.1).is_discrete()
    /// (False, True)
    fn is_discrete(&self) -> bool {
        self.inner.is_discrete()
    }

    /// Evaluates the transfer function at complex point(s) ``s`` (or ``z``).
    ///
    /// Scalars give a Python complex, arrays a complex array of the same shape. Evaluation is
    /// overflow-free for large ``|s|`` (reversed polynomials in ``1/s``).
    #[pyo3(signature = (s, *rest))]
    fn __call__<'py>(
        &self,
        s: &Bound<'py, PyAny>,
        rest: &Bound<'py, PyTuple>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !rest.is_empty() {
            // control.ss(G) takes any callable for a nonlinear system's update function
            // f(t, x, u, params) and calls it later: say so there.
            return Err(PyTypeError::new_err(format!(
                "a TransferFunction is evaluated at one point s (or z), got {} arguments; \
                 python-control's ss(sys) reads a callable as a nonlinear update function: \
                 pass sys.to_control() to python-control",
                1 + rest.len()
            )));
        }
        let py = s.py();
        if s.is_instance_of::<PyFloat>()
            || s.is_instance_of::<PyInt>()
            || s.is_instance_of::<PyComplex>()
        {
            if s.is_instance_of::<PyBool>() {
                return Err(PyTypeError::new_err("s: expected a number, got a bool"));
            }
            let z: Complex64 = s.extract()?;
            if !(z.re.is_finite() && z.im.is_finite()) {
                return Err(InvalidValueError::new_err(format!(
                    "s must be finite, got {z}"
                )));
            }
            return Ok(self.inner.eval(z).into_pyobject(py)?.into_any());
        }
        let pts = complex_points(s, "s")?;
        let view = pts.as_array();
        let flat: Vec<Complex64> = view.iter().copied().collect();
        let vals = self.inner.eval_many(&flat);
        let shape = view.shape().to_vec();
        let arr = PyArray1::from_vec(py, vals);
        Ok(arr.reshape(shape)?.into_any())
    }

    /// Frequency response ``G(j omega)`` (discrete: ``G(exp(j omega dt))``) as ONE complex array.
    ///
    /// Unlike ``control.frequency_response`` this returns no ``(mag, phase, omega)`` triple:
    /// ``mag, phase, w = G.frequency_response(w)`` silently unpacks three complex values when
    /// ``len(w) == 3``. Use ``numpy.abs`` and ``numpy.angle`` of the result.
    ///
    /// Parameters
    /// ----------
    /// omega : array_like
    ///     Angular frequencies in rad/s, 1-D.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray
    ///     Complex response, one value per frequency; at a pole the correctly signed infinity
    ///     (``1/(2 s**2)`` at ``omega = 0`` is ``-inf + 0j``).
    ///
    /// Notes
    /// -----
    /// On the imaginary axis a real polynomial splits into even and odd parts in ``-omega**2``,
    /// so the response costs real arithmetic; above ``|omega| = 1`` the reversed polynomials are
    /// used, powers of ``s`` are applied with exact phase and a separate exponent, and complex
    /// division does not square the denominator, so nothing overflows or underflows unless the
    /// value itself does. The GIL is released for large inputs.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0], [0.01, 1.0])
    /// >>> h = G.frequency_response([1.0, 100.0, 1e4])
    /// >>> np.abs(h).round(6)
    /// array([0.99995 , 0.707107, 0.01    ])
    /// >>> float(np.degrees(np.angle(h[1])))  # -45 degrees at the cutoff
    /// -45.0
    fn frequency_response<'py>(&self, py: Python<'py>, omega: &Bound<'py, PyAny>) -> Response<'py> {
        response(py, omega, |w| self.inner.frequency_response(w))
    }

    /// Minimal realisation: cancels common factors of numerator and denominator.
    ///
    /// Powers of ``s`` cancel exactly (they are exact zeros of the coefficients). Other
    /// factors are found by a Euclidean gcd on frequency-normalised polynomials, in which a
    /// remainder counts as zero when its largest coefficient is at most ``tol`` times the
    /// dividend's (default ``1e-8``); the factor is verified by division before it is
    /// cancelled. The result has a monic denominator.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
    /// >>> G.minreal()
    /// TransferFunction([1.0], [1.0, 1.0])
    #[pyo3(signature = (tol = None))]
    fn minreal(&self, tol: Option<f64>) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.minreal(tol).map_err(to_py)?))
    }

    /// The same system with rounding-level leading numerator coefficients removed.
    ///
    /// A leading coefficient is removed while its size relative to the numerator, measured in
    /// the frequency scale of the denominator (``|n_m| w0^m / max_k |n_k| w0^k``), is at most
    /// ``tol``. Use it on systems from a state-space round trip (``control.ss2tf``), which
    /// leave e.g. ``(5.6e-17 s + 0.5)/s**2`` for ``0.5/s**2``; :func:`dobkit.tf` calls it
    /// with ``tol=``. Nothing else is ever dropped.
    ///
    /// Parameters
    /// ----------
    /// tol : float
    ///     In ``[0, 1e-6]``; ``1e-12`` is ample for double-precision round trips.
    ///
    /// Examples
    /// --------
    /// What ``control.ss2tf`` leaves where an exact zero belongs, and dobkit never drops silently:
    ///
    /// >>> G = dobkit.tf([3e-17, 0.0, 1.0], [1.0, 2.0, 1.0])
    /// >>> G.relative_degree, G.strip_leading(1e-12).relative_degree
    /// (0, 2)
    fn strip_leading(&self, tol: f64) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.strip_leading(tol).map_err(to_py)?))
    }

    /// Closed loop ``G / (1 - sign G H)`` with ``H = other`` in the feedback path.
    ///
    /// ``sign = -1`` (default) is negative feedback, as ``control.feedback``.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0], [1.0, 0.0])  # an integrator
    /// >>> G.feedback(2.0)  # G / (1 + 2 G)
    /// TransferFunction([1.0], [1.0, 2.0])
    #[pyo3(signature = (other = None, sign = -1.0), text_signature = "(self, /, other=None, sign=-1.0)")]
    fn feedback(&self, other: Option<&Bound<'_, PyAny>>, sign: f64) -> PyResult<Self> {
        let h = match other {
            None => TransferFunction::gain(1.0, self.inner.dt()).map_err(to_py)?,
            Some(o) => self.operand(o)?.ok_or_else(|| {
                PyTypeError::new_err("feedback: other must be a transfer function or a number")
            })?,
        };
        Ok(Self::wrap(self.inner.feedback(&h, sign).map_err(to_py)?))
    }

    /// True when ``other`` has the same coefficients after normalisation.
    ///
    /// Both are written in the frequency scale of ``self``'s denominator with monic
    /// denominators; numerator and denominator are then compared by
    /// ``max|a - b| <= atol + rtol * max(max|a|, max|b|)``. Degrees must agree.
    ///
    /// Examples
    /// --------
    /// >>> a = dobkit.tf([1.0], [0.01, 1.0])
    /// >>> b = dobkit.tf([100.0], [1.0, 100.0 + 1e-12])
    /// >>> a.allclose(b), a.allclose(dobkit.tf([1.0], [0.02, 1.0]))
    /// (True, False)
    #[pyo3(signature = (other, rtol = 1e-9, atol = 0.0))]
    fn allclose(&self, other: &Bound<'_, PyAny>, rtol: f64, atol: f64) -> PyResult<bool> {
        let o = self.operand(other)?.ok_or_else(|| {
            PyTypeError::new_err("allclose: other must be a transfer function or a number")
        })?;
        self.inner.allclose(&o, rtol, atol).map_err(to_py)
    }

    /// Relative coefficient error to ``other`` after the normalisation of :meth:`allclose`.
    ///
    /// Returns the larger, over numerator and denominator, of
    /// ``max|a - b| / max(max|a|, max|b|)``; ``inf`` when the degrees differ.
    ///
    /// Examples
    /// --------
    /// >>> a = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])
    /// >>> a.coefficient_error(dobkit.tf([2.0, 4.0], [2.0, 6.0, 4.0]))  # the same, scaled
    /// 0.0
    fn coefficient_error(&self, other: &Bound<'_, PyAny>) -> PyResult<f64> {
        let o = self.operand(other)?.ok_or_else(|| {
            PyTypeError::new_err("coefficient_error: other must be a transfer function or a number")
        })?;
        self.inner.coefficient_error(&o).map_err(to_py)
    }

    /// A state-space realisation with ``n = deg den`` states.
    ///
    /// Parameters
    /// ----------
    /// form : {"observer", "controller"}
    ///     ``"observer"`` is the observer canonical form of eqs. (34)-(38): ones on the
    ///     subdiagonal, ``-a_0 .. -a_{n-1}`` in the last column, ``B`` the numerator
    ///     coefficients of the strictly proper part, ``C = [0 ... 0 1]``. ``"controller"`` is
    ///     its dual. Coefficients are normalised to a monic denominator.
    ///
    /// Raises
    /// ------
    /// ImproperError
    ///     For an improper transfer function.
    ///
    /// Examples
    /// --------
    /// >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
    /// >>> S = G.to_ss()  # observer canonical form (eqs. 34-38)
    /// >>> S.A, S.C
    /// (array([[ 0., -2.],
    ///        [ 1., -3.]]), array([[0., 1.]]))
    /// >>> S.to_tf().allclose(G)
    /// True
    #[pyo3(signature = (form = "observer"))]
    fn to_ss(&self, form: &str) -> PyResult<PyStateSpace> {
        let f = parse_form(form)?;
        Ok(PyStateSpace::wrap(
            crate::ss::tf_to_ss(&self.inner, f).map_err(to_py)?,
        ))
    }

    /// A ``control.TransferFunction`` with the same coefficients and timebase.
    ///
    /// Parameters
    /// ----------
    /// inputs, outputs : str, optional
    ///     python-control's signal names (its defaults ``u[0]``, ``y[0]``), e.g. the paper's
    ///     ``inputs="d", outputs="y"`` for ``H_dy``.
    /// name : str, optional
    ///     The python-control system's name (for ``control.interconnect``).
    ///
    /// Examples
    /// --------
    /// >>> import control
    /// >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
    /// >>> q = Q.to_control(inputs="d", outputs="d_hat", name="Q")
    /// >>> isinstance(q, control.TransferFunction), q.input_labels, q.name
    /// (True, ['d'], 'Q')
    #[pyo3(signature = (*, inputs = None, outputs = None, name = None))]
    fn to_control<'py>(
        &self,
        py: Python<'py>,
        inputs: Option<&Bound<'py, PyAny>>,
        outputs: Option<&Bound<'py, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let names = ControlNames {
            inputs: signal_names(inputs, "inputs")?,
            outputs: signal_names(outputs, "outputs")?,
            states: None,
            name,
        };
        for (what, v) in [("inputs", &names.inputs), ("outputs", &names.outputs)] {
            if v.as_ref().is_some_and(|v| v.len() != 1) {
                return Err(DimensionError::new_err(format!(
                    "{what}: a transfer function has one, got {:?}",
                    v.as_deref().unwrap_or_default()
                )));
            }
        }
        to_control(py, &System::Tf(self.inner.clone()), names)
    }

    fn __getattr__(slf: &Bound<'_, Self>, name: &str) -> PyResult<Py<PyAny>> {
        Err(missing_attribute(&slf.get_type().name()?.to_string(), name))
    }

    fn __add__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| a.try_add(b))
    }

    fn __radd__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| b.try_add(a))
    }

    fn __sub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| a.try_sub(b))
    }

    fn __rsub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| b.try_sub(a))
    }

    fn __mul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| a.try_mul(b))
    }

    fn __rmul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| b.try_mul(a))
    }

    fn __truediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| a.try_div(b))
    }

    fn __rtruediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.binary(other, |a, b| b.try_div(a))
    }

    fn __neg__(&self) -> Self {
        Self::wrap(self.inner.neg())
    }

    fn __pos__(&self) -> Self {
        self.clone()
    }

    /// Integer powers; negative powers invert.
    fn __pow__(
        &self,
        exponent: &Bound<'_, PyAny>,
        modulo: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if modulo.is_some_and(|m| !m.is_none()) {
            return Err(PyTypeError::new_err(
                "pow() with a modulus is not defined for transfer functions",
            ));
        }
        if exponent.is_instance_of::<PyBool>() || !exponent.is_instance_of::<PyInt>() {
            return Err(PyTypeError::new_err(
                "transfer functions can only be raised to integer powers",
            ));
        }
        let k: i64 = exponent.extract().map_err(|_| {
            InvalidValueError::new_err("exponent out of range: |k| must be <= 1000")
        })?;
        if k.unsigned_abs() > 1000 {
            return Err(InvalidValueError::new_err(format!(
                "exponent out of range: |k| must be <= 1000, got {k}"
            )));
        }
        let base = if k < 0 {
            self.inner.inv().map_err(to_py)?
        } else {
            self.inner.clone()
        };
        let mut acc = TransferFunction::gain(1.0, self.inner.dt()).map_err(to_py)?;
        for _ in 0..k.unsigned_abs() {
            acc = acc.try_mul(&base).map_err(to_py)?;
        }
        Ok(Self::wrap(acc))
    }

    fn __repr__(&self) -> String {
        let n = format::list(&self.inner.num().to_descending());
        let d = format::list(&self.inner.den().to_descending());
        match (self.inner.dt(), self.inner.var()) {
            (None, _) => format!("TransferFunction({n}, {d})"),
            (Some(t), Var::Delta) => format!("TransferFunction({n}, {d}, dt={t:?}, var='delta')"),
            (Some(t), _) => format!("TransferFunction({n}, {d}, dt={t:?})"),
        }
    }

    fn __str__(&self) -> String {
        let n = format::poly(self.inner.num(), self.var(), false);
        let d = format::poly(self.inner.den(), self.var(), false);
        let width = n.len().max(d.len());
        let pad = |s: &str| format!("{}{s}", " ".repeat((width - s.len()) / 2));
        let mut out = format!("{}\n{}\n{}", pad(&n), "-".repeat(width), pad(&d));
        if let Some(t) = self.inner.dt() {
            out.push_str(&format!("\n\ndt = {t}"));
        }
        out
    }

    fn _repr_latex_(&self) -> String {
        let n = format::poly(self.inner.num(), self.var(), true);
        let d = format::poly(self.inner.den(), self.var(), true);
        match self.inner.dt() {
            None => format!("$$\\frac{{{n}}}{{{d}}}$$"),
            Some(t) => format!("$$\\frac{{{n}}}{{{d}}}\\quad (dt = {t})$$"),
        }
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let args = (
            me.inner.num().to_descending(),
            me.inner.den().to_descending(),
            me.inner.dt(),
        );
        let kind = slf.get_type().into_any();
        if me.inner.var() == Var::Delta {
            // keyword-only var: rebuild through functools.partial
            let kw = pyo3::types::PyDict::new(py);
            kw.set_item("var", "delta")?;
            let f = py
                .import("functools")?
                .getattr("partial")?
                .call((kind,), Some(&kw))?;
            return PyTuple::new(py, [f, args.into_pyobject(py)?.into_any()]);
        }
        PyTuple::new(
            py,
            [
                // the object's own class, so that a Python subclass unpickles as itself
                kind,
                args.into_pyobject(py)?.into_any(),
            ],
        )
    }
}

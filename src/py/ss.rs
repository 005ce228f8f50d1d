//! The methods of `dobkit.StateSpace` (the class is in `lti.rs`), `place_observer`, `c2d`:
//! thin wrappers of the core.

use nalgebra::DMatrix;
use num_complex::Complex64;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::convert::{real_matrix, real_vec, response, sampling_time, to_numpy, Response};
use super::errors::DimensionError;
use super::lti::{
    missing_attribute, signal_names, system, to_control, ControlNames, PyStateSpace,
    PyTransferFunction, System,
};
use crate::discrete::{self, Method};
use crate::poly::Poly;
use crate::py::errors::to_py;
use crate::ss::{self, StateSpace};

#[pymethods]
impl PyStateSpace {
    #[new]
    #[pyo3(signature = (A, B, C, D, dt = None, *, inputs = None, outputs = None))]
    #[allow(non_snake_case)]
    fn new(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        C: &Bound<'_, PyAny>,
        D: &Bound<'_, PyAny>,
        dt: Option<&Bound<'_, PyAny>>,
        inputs: Option<&Bound<'_, PyAny>>,
        outputs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let a = real_matrix(A, "A")?;
        let mut b = real_matrix(B, "B")?;
        let mut c = real_matrix(C, "C")?;
        let d = real_matrix(D, "D")?;
        // A 1-D B for a single input is a column, as users write it.
        if b.nrows() == 1 && a.nrows() > 1 && b.ncols() == a.nrows() {
            b = b.transpose();
        }
        if c.nrows() > 1 && c.ncols() == 1 && a.nrows() == 1 {
            c = c.transpose();
        }
        Self::labelled(
            StateSpace::new(a, b, c, d, sampling_time(dt)?).map_err(to_py)?,
            signal_names(inputs, "inputs")?,
            signal_names(outputs, "outputs")?,
        )
    }

    /// The inputs' names (python-control's ``u[i]`` unless given).
    #[getter]
    fn input_labels(&self) -> Vec<String> {
        labels(&self.inputs, self.inner.b().ncols(), "u")
    }

    /// The outputs' names (python-control's ``y[i]`` unless given).
    #[getter]
    fn output_labels(&self) -> Vec<String> {
        labels(&self.outputs, self.inner.c().nrows(), "y")
    }

    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, self.inner.a())
    }
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, self.inner.b())
    }
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, self.inner.c())
    }
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, self.inner.d())
    }
    /// Sampling time, ``None`` for continuous time.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt()
    }
    /// Number of states.
    #[getter]
    fn nstates(&self) -> usize {
        self.inner.n_states()
    }
    /// Number of inputs.
    #[getter]
    fn ninputs(&self) -> usize {
        self.inner.b().ncols()
    }
    /// Number of outputs.
    #[getter]
    fn noutputs(&self) -> usize {
        self.inner.c().nrows()
    }

    /// Eigenvalues of ``A`` (balanced, bounded Schur iteration).
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> np.sort_complex(S.poles())
    /// array([-2.+0.j, -1.+0.j])
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        Ok(PyArray1::from_vec(py, self.inner.poles().map_err(to_py)?))
    }

    /// Zeros of a SISO system: roots of the numerator of :meth:`to_tf`.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.zeros()  # 2 + s
    /// array([-2.+0.j])
    fn zeros<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        Ok(PyArray1::from_vec(py, self.inner.zeros().map_err(to_py)?))
    }

    /// Invariant zeros from the zero dynamics (no polynomial): the independent cross-check of
    /// :meth:`zeros`.
    ///
    /// ``D != 0``: eigenvalues of ``A - B D^-1 C``. ``D = 0`` with relative degree ``r``:
    /// eigenvalues of ``V^T P A V``, ``P = I - B (C A^(r-1) B)^-1 C A^(r-1)``, ``V`` an
    /// orthonormal basis of ``ker [C; ...; C A^(r-1)]`` — the finite spectrum of the Rosenbrock
    /// pencil (the zeros of eqs. 53-55) as a standard eigenproblem, time-scaled.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.invariant_zeros()  # the same zero without a polynomial
    /// array([-2.+0.j])
    fn invariant_zeros<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.invariant_zeros().map_err(to_py)?,
        ))
    }

    /// ``det(sI - A)`` as descending coefficients (monic).
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.char_poly()  # s^2 + 3 s + 2
    /// array([1., 3., 2.])
    fn char_poly<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.char_poly().map_err(to_py)?.to_descending(),
        ))
    }

    /// The transfer function of a SISO system, of order ``nstates`` (see the class notes).
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.to_tf()
    /// TransferFunction([1.0, 2.0], [1.0, 3.0, 2.0])
    fn to_tf(&self) -> PyResult<PyTransferFunction> {
        Ok(PyTransferFunction::wrap(self.inner.to_tf().map_err(to_py)?))
    }

    /// DC gain: ``D - C A^-1 B`` (continuous) or ``D + C (I - A)^-1 B`` (discrete), solved on
    /// the realisation; a pole at DC gives the transfer-function limit.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.dcgain()  # 2 / 2
    /// 1.0
    fn dcgain(&self) -> PyResult<f64> {
        self.inner.dcgain().map_err(to_py)
    }

    /// True when every pole is in the open left half plane (discrete: open unit disc).
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.is_stable()
    /// True
    fn is_stable(&self) -> PyResult<bool> {
        let poles = self.inner.poles().map_err(to_py)?;
        Ok(match self.inner.dt() {
            None => poles.iter().all(|p| p.re < 0.0),
            Some(_) => poles.iter().all(|p| p.norm() < 1.0),
        })
    }

    /// Observability matrix ``[C; C A; ...; C A^(n-1)]``.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.obsv()
    /// array([[ 2.,  1.],
    ///        [-2., -1.]])
    fn obsv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.obsv())
    }

    /// Controllability matrix ``[B, A B, ..., A^(n-1) B]``.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> S.ctrb()
    /// array([[ 0.,  1.],
    ///        [ 1., -3.]])
    fn ctrb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(py, &self.inner.ctrb())
    }

    /// The system in coordinates ``x = T z``: ``(T^-1 A T, T^-1 B, C T, D)``.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> T = np.array([[1.0, 1.0], [0.0, 1.0]])
    /// >>> S.similarity(T).to_tf().allclose(S.to_tf())  # the same system
    /// True
    #[allow(non_snake_case)]
    fn similarity(&self, T: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self::wrap(
            self.inner
                .similarity(&real_matrix(T, "T")?)
                .map_err(to_py)?,
        ))
    }

    /// Frequency response ``C (j omega I - A)^-1 B + D`` of a SISO system as one complex array
    /// (not python-control's ``(mag, phase, omega)``), by Gaussian elimination per frequency
    /// with Smith division (no underflow at ``omega = 1e-100``); discrete: at ``exp(j omega dt)``.
    ///
    /// Examples
    /// --------
    /// >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
    /// >>> h = S.frequency_response([0.0, 1.0])
    /// >>> bool(np.allclose(h, S.to_tf().frequency_response([0.0, 1.0]), rtol=1e-15))
    /// True
    fn frequency_response<'py>(&self, py: Python<'py>, omega: &Bound<'py, PyAny>) -> Response<'py> {
        response(py, omega, |w| self.inner.frequency_response(w))
    }

    /// A ``control.StateSpace`` with the same matrices, timebase and signal names.
    ///
    /// Parameters
    /// ----------
    /// inputs, outputs, states : str or sequence of str, optional
    ///     python-control's signal names; by default the system's own
    ///     (:attr:`input_labels`, :attr:`output_labels`: ``r, d, xi -> y, y_m, ...`` for
    ///     :meth:`dobkit.Loop.closed_loop`).
    /// name : str, optional
    ///     The python-control system's name (for ``control.interconnect``).
    ///
    /// Examples
    /// --------
    /// >>> P = dobkit.tf([1], [2.0, 0, 0])
    /// >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    /// >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
    /// >>> sys = loop.closed_loop().to_control(name="dob_loop")
    /// >>> sys.input_labels, sys.output_labels[:3]
    /// (['r', 'd', 'xi'], ['y', 'y_m', 'e'])
    #[pyo3(signature = (*, inputs = None, outputs = None, states = None, name = None))]
    fn to_control<'py>(
        &self,
        py: Python<'py>,
        inputs: Option<&Bound<'py, PyAny>>,
        outputs: Option<&Bound<'py, PyAny>>,
        states: Option<&Bound<'py, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // the names are checked against the dimensions here, as the constructor does
        let named = Self::labelled(
            self.inner.clone(),
            signal_names(inputs, "inputs")?.or_else(|| self.inputs.clone()),
            signal_names(outputs, "outputs")?.or_else(|| self.outputs.clone()),
        )?;
        let states = signal_names(states, "states")?;
        if let Some(v) = &states {
            if v.len() != self.inner.n_states() {
                return Err(DimensionError::new_err(format!(
                    "states: {} names for {} states",
                    v.len(),
                    self.inner.n_states()
                )));
            }
        }
        let names = ControlNames {
            inputs: named.inputs,
            outputs: named.outputs,
            states,
            name,
        };
        to_control(py, &System::Ss(self.inner.clone()), names)
    }

    fn __getattr__(&self, name: &str) -> PyResult<Py<PyAny>> {
        Err(missing_attribute("StateSpace", name))
    }

    /// The four matrices in LaTeX, for notebooks.
    fn _repr_latex_(&self) -> String {
        let m = super::format::matrix_latex;
        let s = &self.inner;
        let (x, dot) = match s.dt() {
            None => ("x", "\\dot x"),
            Some(_) => ("x_k", "x_{k+1}"),
        };
        let dt = s
            .dt()
            .map_or(String::new(), |t| format!(",\\quad dt = {t}"));
        format!(
            "$${dot} = {} {x} + {} u,\\quad y = {} {x} + {} u{dt}$$",
            m(s.a()),
            m(s.b()),
            m(s.c()),
            m(s.d())
        )
    }

    fn __repr__(&self) -> String {
        let fmt = |m: &DMatrix<f64>| {
            let rows: Vec<String> = (0..m.nrows())
                .map(|i| {
                    let r: Vec<String> = m.row(i).iter().map(|v| format!("{v:?}")).collect();
                    format!("[{}]", r.join(", "))
                })
                .collect();
            format!("[{}]", rows.join(", "))
        };
        let dt = self
            .inner
            .dt()
            .map_or(String::new(), |t| format!(", dt={t:?}"));
        format!(
            "StateSpace({}, {}, {}, {}{dt})",
            fmt(self.inner.a()),
            fmt(self.inner.b()),
            fmt(self.inner.c()),
            fmt(self.inner.d())
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let args = PyTuple::new(
            py,
            [
                to_numpy(py, me.inner.a())?.into_any(),
                to_numpy(py, me.inner.b())?.into_any(),
                to_numpy(py, me.inner.c())?.into_any(),
                to_numpy(py, me.inner.d())?.into_any(),
                me.inner.dt().into_pyobject(py)?.into_any(),
            ],
        )?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("inputs", me.inputs.clone())?;
        kwargs.set_item("outputs", me.outputs.clone())?;
        // (callable, args) with keywords: functools.partial pickles by reference
        let make = py
            .import("functools")?
            .getattr("partial")?
            .call((py.get_type::<Self>(),), Some(&kwargs))?;
        PyTuple::new(py, [make, args.into_any()])
    }
}

/// The names of `n` signals: the given ones, or python-control's `prefix[i]`.
fn labels(names: &Option<Vec<String>>, n: usize, prefix: &str) -> Vec<String> {
    names
        .clone()
        .unwrap_or_else(|| (0..n).map(|i| format!("{prefix}[{i}]")).collect())
}

/// Observer gain ``L`` with ``det(sI - A + L C)`` equal to the requested polynomial.
///
/// Parameters
/// ----------
/// A : array_like, (n, n)
/// C : array_like, (1, n)
///     One output.
/// poles : array_like of complex, optional
///     ``n`` desired poles, conjugate-closed; repeated poles are the normal case.
/// char_poly : array_like, optional
///     Desired characteristic polynomial, descending coefficients, degree ``n``.
///
/// Returns
/// -------
/// numpy.ndarray, (n, 1)
///
/// Notes
/// -----
/// In observer canonical form (eqs. 36, 38) ``det(sI - A + L C)`` is linear in ``L`` (the
/// structure of eq. 51), so ``L`` is a coefficient difference, exact for repeated poles where
/// ``control.place`` refuses them. Other pairs are transformed to that form in time-scaled
/// coordinates. The result is verified by recomputing ``det(sI - A + L C)``.
///
/// Raises
/// ------
/// ObservabilityError
///     Unobservable ``(A, C)``.
/// DimensionError
///     Wrong number of poles, or ``C`` with more than one row.
/// InvalidValueError
///     Complex poles without their conjugates, NaN/inf.
///
/// Examples
/// --------
/// A double integrator's observer with both poles at -10, ``det(sI - A + L C) = (s + 10)^2``:
///
/// >>> dobkit.place_observer([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]], poles=[-10, -10]).ravel()
/// array([ 20., 100.])
#[pyfunction]
#[pyo3(signature = (A, C, *, poles = None, char_poly = None))]
#[allow(non_snake_case)]
pub(crate) fn place_observer<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
    poles: Option<&Bound<'py, PyAny>>,
    char_poly: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = real_matrix(A, "A")?;
    let c = real_matrix(C, "C")?;
    let target = match (poles, char_poly) {
        (Some(p), None) => {
            let pts = super::convert::complex_points(p, "poles")?;
            let roots: Vec<Complex64> = pts.as_array().iter().copied().collect();
            if roots.len() != a.nrows() {
                return Err(super::errors::DimensionError::new_err(format!(
                    "poles: expected {} poles (the number of states), got {}",
                    a.nrows(),
                    roots.len()
                )));
            }
            Poly::from_roots(&roots).map_err(to_py)?
        }
        (None, Some(cp)) => Poly::from_descending(&real_vec(cp, "char_poly")?).map_err(to_py)?,
        _ => {
            return Err(PyTypeError::new_err(
                "place_observer: give exactly one of poles= or char_poly=",
            ))
        }
    };
    let l = ss::place_observer(&a, &c, &target).map_err(to_py)?;
    to_numpy(py, &DMatrix::from_column_slice(l.len(), 1, l.as_slice()))
}

/// Discretises a continuous-time system with sampling time ``Ts``.
///
/// Parameters
/// ----------
/// sys : StateSpace or TransferFunction (or anything ``dobkit.as_tf`` accepts)
/// Ts : float
///     Sampling time in seconds, > 0.
/// method : {"zoh", "tustin", "bilinear"}
///     ``"zoh"``: exact zero-order hold by the matrix exponential of ``[[A, B], [0, 0]] Ts``.
///     ``"tustin"``: bilinear transform (``"bilinear"``, python-control's alias, is the same).
/// prewarp : float, optional
///     Tustin only: the frequency (rad/s, below ``pi/Ts``) at which the discrete response
///     equals the continuous one.
/// prewarp_frequency : float, optional
///     python-control's name for ``prewarp`` (give one of them).
///
/// Returns
/// -------
/// StateSpace, TransferFunction or QFilter
///     The same kind as ``sys``. A transfer function comes back in the delta operator
///     (``var == "delta"``): its ZOH image computed without ``Phi - I``, its Tustin image by
///     substitution. A z polynomial cannot hold a fast-sampled image: the ZOH numerator of
///     ``1/s^3`` at ``Ts = 1.3e-8`` (``~4e-25``) comes back as 0 through a state-space round
///     trip, and an order-10 Q's ``Q(1)`` from its z coefficients is 0.845 at ``Ts = 1e-5``.
///     ``.num`` / ``.den`` still give z coefficients. Per-block ZOH of a designed Q also
///     leaves ``1 - Q`` one zero at ``z = 1`` instead of ``n_i``, in any form: a
///     :class:`QFilter` is therefore discretised as a design (see Notes).
///
/// Notes
/// -----
/// For a :class:`QFilter` designed in continuous time the result is the discrete QFilter
/// that keeps the structure of eqs. (18)-(22): ``1 - Q`` has ``(z - 1)^n_i`` exactly and
/// ``Q(1) = 1``, held in the delta operator ``delta = (z - 1)/Ts``. With ``"zoh"`` the design
/// is redone on the ZOH image of its nominal, its poles mapped exactly (``z = exp(p Ts)``),
/// the image's zeros on or outside the unit circle (ZOH sampling zeros) in ``N_u``: ``Q
/// P_n^-1`` is then the causal, stable block for the sampled plant. With ``"tustin"`` every
/// factor of eq. (21) is mapped, and ``Q P_n^-1`` is the Tustin image of the continuous
/// block.
///
/// Examples
/// --------
/// Exact ZOH of an integrator, held in the delta operator ``delta = (z - 1)/Ts``:
///
/// >>> G = dobkit.c2d(dobkit.tf([1], [1, 0]), 0.5)
/// >>> G.var, G.dt, G.num, G.den  # z coefficients: 0.5 / (z - 1)
/// ('delta', 0.5, array([0.5]), array([ 1., -1.]))
///
/// Tustin (``method="tustin"``) of the same integrator, ``(Ts/2) (z + 1)/(z - 1)``:
///
/// >>> G = dobkit.c2d(dobkit.tf([1], [1, 0]), 0.5, "tustin")
/// >>> G.num / G.den[0], G.den / G.den[0]
/// (array([0.25, 0.25]), array([ 1., -1.]))
///
/// A designed Q keeps its structure: ``Q(1) = 1`` and ``n_i`` zeros of ``1 - Q`` at ``z = 1``.
///
/// >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
/// >>> Qd = dobkit.c2d(Q, 1e-3)
/// >>> Qd
/// QFilter(order=3, relative_degree=1, integrators=2, n_u=1, prototype="binomial", cutoff=100.0)
/// >>> Qd.dcgain(), (1 - Qd).zeros_at_dc
/// (1.0, 2)
#[pyfunction]
#[pyo3(signature = (sys, Ts, method = "zoh", prewarp = None, *, prewarp_frequency = None))]
#[allow(non_snake_case)]
pub(crate) fn c2d<'py>(
    sys: &Bound<'py, PyAny>,
    Ts: f64,
    method: &str,
    prewarp: Option<f64>,
    prewarp_frequency: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = sys.py();
    let prewarp = match (prewarp, prewarp_frequency) {
        (Some(_), Some(_)) => {
            return Err(PyTypeError::new_err(
                "c2d: give prewarp or its python-control name prewarp_frequency, not both",
            ))
        }
        (p, q) => p.or(q),
    };
    let m = super::convert::parse_method(method, prewarp, "method")?;
    // the QFilter's design records the canonical name
    let method = match m {
        Method::Zoh => "zoh",
        Method::Tustin { .. } => "tustin",
    };
    if let Ok(q) = sys.cast::<super::qfilter::PyQFilter>() {
        let call = PyTuple::new(
            py,
            [
                sys.clone(),
                Ts.into_pyobject(py)?.into_any(),
                method.into_pyobject(py)?.into_any(),
                prewarp.into_pyobject(py)?.into_any(),
            ],
        )?;
        return Ok(super::qfilter::c2d_q(q, Ts, m, call)?.into_any());
    }
    if let Ok(s) = sys.cast::<PyStateSpace>() {
        let s = s.get();
        let out = discrete::c2d(&s.inner, Ts, m).map_err(to_py)?;
        // the same signals, sampled: the names stay (as python-control's c2d keeps them)
        let out = PyStateSpace::labelled(out, s.inputs.clone(), s.outputs.clone())?;
        return Ok(Py::new(py, out)?.into_bound(py).into_any());
    }
    let out = match system(sys, None)? {
        System::Ss(s) => Py::new(
            py,
            PyStateSpace::wrap(discrete::c2d(&s, Ts, m).map_err(to_py)?),
        )?
        .into_any(),
        System::Tf(g) => Py::new(
            py,
            PyTransferFunction::wrap(discrete::c2d_tf(&g, Ts, m).map_err(to_py)?),
        )?
        .into_any(),
    };
    Ok(out.into_bound(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(place_observer, m)?)?;
    m.add_function(wrap_pyfunction!(c2d, m)?)?;
    Ok(())
}

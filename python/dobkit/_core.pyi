"""Types of dobkit's Rust extension module."""

from collections.abc import Sequence
from typing import Any, Literal, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

from dobkit._types import JointValues, Operand, SystemLike

__version__: str
LOOP_SIGNALS: tuple[str, ...]
ROBOT_SIGNALS: tuple[str, ...]
__all__ = [
    "LOOP_SIGNALS",
    "ROBOT_SIGNALS",
    "AdaptivePassivityController",
    "AffineFamily",
    "ComputedTorqueController",
    "DimensionError",
    "DivisionByZeroError",
    "DobTrackingController",
    "DobkitError",
    "ImproperError",
    "InfeasibleError",
    "InvalidValueError",
    "LoopSystem",
    "NumericalError",
    "ObservabilityError",
    "PassivityController",
    "PdController",
    "QFilter",
    "RobotModel",
    "SerialChain",
    "SimSpec",
    "StateSpace",
    "TimebaseError",
    "TrackingController",
    "Trajectory",
    "TransferFunction",
    "TwoLinkArm",
    "Uido",
    "UnstableError",
    "__version__",
    "_controller_from_bytes",
    "_data_margins",
    "_design_q",
    "_dob_c",
    "_dob_estimate",
    "_dob_float_bound",
    "_dob_rust",
    "_fast_polynomial",
    "_fit_weight",
    "_frd_check",
    "_frd_loop",
    "_frd_summary",
    "_margins",
    "_max_cutoff_for_delay",
    "_merge_bodies",
    "_nyquist",
    "_optimal_q",
    "_q_with_denominator",
    "_robust_stability",
    "_serial_chain",
    "_stable_cutoffs",
    "_trajectory_from_bytes",
    "_uido_from_args",
    "_uncertainty",
    "as_system",
    "as_tf",
    "c2d",
    "check_nonlinear",
    "check_signal",
    "design_q",
    "dob_loop",
    "equivalent_passivity",
    "feedback_form",
    "hinf_norm",
    "peak_gain",
    "pid",
    "place_observer",
    "sample_signal",
    "simulate",
    "simulate_batch",
    "simulate_robots",
]

class DobkitError(ValueError):
    """Root of dobkit's errors (a ValueError).

    Examples
    --------
    Every dobkit error is one, and a ``ValueError``:

    >>> try:
    ...     dobkit.tf([1], [0.0])
    ... except dobkit.DobkitError as e:
    ...     print(type(e).__name__, isinstance(e, ValueError))
    InvalidValueError True
    """

class InvalidValueError(DobkitError):
    """A value outside its admissible set: NaN/inf, empty coefficients, zero denominator, dt <= 0, ...

    Examples
    --------
    >>> dobkit.tf([np.nan], [1.0, 1.0])
    Traceback (most recent call last):
        ...
    dobkit.InvalidValueError: numerator must be finite, got NaN at index 0
    """

class DimensionError(DobkitError):
    """Shapes or counts that do not fit: 2-D coefficients, MIMO systems where SISO is required, ...

    Examples
    --------
    >>> dobkit.tf([[1.0, 2.0]], [1.0, 1.0])
    Traceback (most recent call last):
        ...
    dobkit.DimensionError: numerator: expected a 1-D array, got shape [1, 2] (SISO only: ...)
    """

class ImproperError(DobkitError):
    """An improper transfer function where a proper one is required.

    Examples
    --------
    >>> dobkit.design_q(dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
    Traceback (most recent call last):
        ...
    dobkit.ImproperError: the nominal plant must be proper (eq. 20), ...
    """

class UnstableError(DobkitError):
    """An unstable system where a stable one is required.

    Examples
    --------
    >>> dobkit.hinf_norm(dobkit.tf([1.0], [1.0, -1.0]))
    Traceback (most recent call last):
        ...
    dobkit.UnstableError: the H-infinity norm needs a stable system; pole at 1+0i
    """

class ObservabilityError(DobkitError):
    """An unobservable pair where an observer is requested.

    Examples
    --------
    >>> dobkit.place_observer([[0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0]], poles=[-1.0, -1.0])
    Traceback (most recent call last):
        ...
    dobkit.ObservabilityError: the pair (A, C) is not observable: ...
    """

class NumericalError(DobkitError):
    """A computation that could not be carried out to the stated accuracy (overflow, failed verification).

    Examples
    --------
    >>> dobkit.tf([1.0], [1e-300, 1e300]) * dobkit.tf([1.0], [1e-300, 1e300])
    Traceback (most recent call last):
        ...
    dobkit.NumericalError: ...
    """

class DivisionByZeroError(DobkitError, ZeroDivisionError):
    """Division by the zero polynomial or the zero transfer function (also a ZeroDivisionError).

    Examples
    --------
    >>> try:
    ...     dobkit.tf([1.0], [1.0, 1.0]) / dobkit.tf([0.0], [1.0])
    ... except ZeroDivisionError as e:
    ...     print(type(e).__name__, e)
    DivisionByZeroError division by the zero transfer function
    """

class InfeasibleError(DobkitError):
    """Design requirements that no design found meets (or provably none can); the message names the requirement and by how much it is missed.

    Examples
    --------
    ``|1 - Q(j)| <= 0.01`` and ``|Q(100 j)| <= 0.01`` need ``tau^2 <= 0.0099`` and
    ``tau^2 >= 0.0101`` for an order-1 Q:

    >>> s = dobkit.tf("s")
    >>> dobkit.optimal_q(
    ...     1 / s, integrators=1, rejection=(1.0, 0.01), roll_off=(100.0, 0.01)
    ... )
    Traceback (most recent call last):
        ...
    dobkit.InfeasibleError: roll_off |Q(j 100)| <= 0.01 is not met by any order-1 Q ...
    """

class TimebaseError(DobkitError):
    """Mixing continuous and discrete systems, or two different sampling times.

    Examples
    --------
    >>> dobkit.tf([1.0], [1.0, 1.0]) * dobkit.tf([1.0], [1.0, 1.0], 0.1)
    Traceback (most recent call last):
        ...
    dobkit.TimebaseError: cannot combine systems with different timebases: continuous and dt=0.1
    """

@disjoint_base
class TransferFunction:
    """SISO transfer function ``num(s)/den(s)`` (continuous) or ``num(z)/den(z)`` (discrete).

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers, as ``numpy.polyval`` and ``control.tf``.
    dt : float or None, optional
        Sampling time in seconds for a discrete-time system; ``None`` or ``0`` for continuous
        time.
    var : {"z", "delta"}, default "z"
        Discrete time: the coefficients are in ``z``, or in the delta operator
        ``delta = (z - 1)/dt``, the form that keeps a fast-sampled filter exact (discrete
        :class:`QFilter` objects are held in it; docs/digital.md).

    Notes
    -----
    Coefficients are stored as given; only exact leading zeros are removed, never small ones
    (python-control strips coefficients below machine epsilon, which deletes the states of
    ``(tau s)^4 / (tau s + 1)^4`` at ``tau = 1e-4``). Arithmetic never cancels factors on its own;
    call :meth:`minreal` for that. The paper's filters, e.g. ``Q = 1/(tau s + 1)`` of Eq. (24),
    are built with ordinary algebra on these objects.

    Raises
    ------
    InvalidValueError
        NaN/inf or complex coefficients, empty arrays, an all-zero denominator, ``dt < 0``.
    DimensionError
        2-D coefficient arrays.
    TypeError
        Inputs that are not numbers.

    Examples
    --------
    >>> G = dobkit.tf([1], [0.01, 1])  # Q = 1/(tau s + 1), tau = 10 ms (eq. 24)
    >>> G
    TransferFunction([1.0], [0.01, 1.0])
    >>> G.poles(), G.dcgain()
    (array([-100.+0.j]), 1.0)
    >>> float(abs(G.frequency_response([100.0])[0]))  # -3 dB at 1/tau
    0.7071067811865476
    >>> s = dobkit.tf("s")
    >>> (1 / (0.01 * s + 1)).allclose(G)
    True
    """

    __array_ufunc__: None
    def __new__(
        cls,
        num: npt.ArrayLike,
        den: npt.ArrayLike,
        dt: float | None = None,
        *,
        var: Literal["z", "delta"] = "z",
    ) -> TransferFunction: ...
    @property
    def num(self) -> npt.NDArray[np.float64]:
        """Numerator coefficients, descending powers of ``s`` or ``z`` (python-control's form).

        A discrete function kept in the delta operator (``var == "delta"``, e.g. a discrete
        :class:`QFilter`) converts here; fast-sampled filters lose accuracy in z
        coefficients, so read ``delta_num`` for the exact ones.
        """
    @property
    def den(self) -> npt.NDArray[np.float64]:
        """Denominator coefficients, descending powers of ``s`` or ``z`` (see ``num``)."""
    @property
    def var(self) -> Literal["s", "z", "delta"]:
        """``"s"`` (continuous), ``"z"`` or ``"delta"``: the variable the coefficients are
        held in. ``delta = (z - 1)/dt`` keeps a fast-sampled filter's ``(z - 1)^k`` factors
        and unit DC gain exact (docs/digital.md).
        """
    @property
    def delta_num(self) -> npt.NDArray[np.float64]:
        """Numerator coefficients in descending powers of ``delta = (z - 1)/dt`` (discrete
        systems; a z-form function is converted exactly, each coefficient rounded once).
        """
    @property
    def delta_den(self) -> npt.NDArray[np.float64]:
        """Denominator coefficients in descending powers of ``delta = (z - 1)/dt``."""
    def to_delta(self) -> TransferFunction:
        """The same discrete function held in the delta operator ``delta = (z - 1)/dt``.

        Raises
        ------
        TimebaseError
            For a continuous-time function.

        Examples
        --------
        >>> Gz = dobkit.tf([0.1], [1.0, -0.9], 0.1)  # z coefficients
        >>> Gd = Gz.to_delta()
        >>> Gd.var, Gd.delta_den  # 0.1 / (z - 0.9) = 0.1 / (0.1 delta + 0.1)
        ('delta', array([0.1, 0.1]))
        """
    def to_z(self) -> TransferFunction:
        """The same function held in z coefficients (continuous functions are returned as
        they are). Fast-sampled filters lose accuracy in this form.

        Examples
        --------
        >>> Gd = dobkit.c2d(dobkit.tf([1.0], [1.0, 1.0]), 0.1)  # held in delta
        >>> Gz = Gd.to_z()
        >>> Gz.var, bool(np.isclose(Gz.den[1] / Gz.den[0], -np.exp(-0.1), rtol=1e-15))
        ('z', True)
        """
    @property
    def dt(self) -> float | None:
        """Sampling time in seconds, or ``None`` for continuous time."""
    @property
    def zeros_at_dc(self) -> int:
        """Exact zeros at DC net of exact poles there: the power of ``s`` (continuous) or of
        ``z - 1`` (discrete) in the coefficients, negative for integrators. ``n_i`` for
        ``1 - Q`` of any designed filter, continuous or discrete (eq. 19). In the delta
        form this is exact; in z coefficients roots at ``z = 1`` are counted by synthetic
        division to rounding.
        """
    @property
    def zeros_at_origin(self) -> int:
        """Exact zeros at the origin net of exact poles there: the power of the factor
        ``s`` (``z`` for discrete systems) in the coefficients as stored, negative for
        integrators; ``0`` for the zero transfer function. E.g. ``n_i`` for ``1 - Q`` of a
        designed continuous filter (eq. 19).
        """
    @property
    def relative_degree(self) -> int | None:
        """``deg den - deg num``; ``None`` for the zero transfer function."""
    def poles(self) -> npt.NDArray[np.complex128]:
        """Poles (roots of the denominator) as a complex array.

        Roots at ``s = 0`` are exact; others come from companion-matrix eigenvalues in
        frequency-normalised coordinates, Newton-polished. Repeated poles are intrinsically
        accurate to about ``eps**(1/multiplicity)``.

        Examples
        --------
        >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
        >>> G.poles()
        array([-2.+0.j, -1.+0.j])
        """
    def zeros(self) -> npt.NDArray[np.complex128]:
        """Zeros (roots of the numerator) as a complex array; empty for the zero function.

        Examples
        --------
        >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
        >>> G.zeros()
        array([-2.+0.j])
        """
    def dcgain(self) -> float:
        """DC gain as a limit (``s -> 0``, or ``z -> 1`` in discrete time).

        Common factors ``s**k`` cancel exactly first: ``s/s`` gives ``1.0`` where
        python-control gives ``nan``. Leftover integrators give ``+-inf``.

        Examples
        --------
        >>> dobkit.tf([2.0], [4.0, 1.0]).dcgain()
        2.0
        >>> s = dobkit.tf("s")
        >>> (s / s).dcgain()  # the common s cancels exactly (python-control gives nan)
        1.0
        """
    def is_proper(self) -> bool:
        """True when ``deg num <= deg den``.

        Examples
        --------
        >>> dobkit.tf([1.0, 0.0], [1.0, 1.0]).is_proper(), dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]).is_proper()
        (True, False)
        """
    def is_strictly_proper(self) -> bool:
        """True when ``deg num < deg den``.

        Examples
        --------
        >>> dobkit.tf([1.0, 0.0], [1.0, 1.0]).is_strictly_proper()
        False
        """
    def is_stable(self) -> bool:
        """True when every pole lies in the open left half plane (discrete: open unit disc).

        Examples
        --------
        >>> dobkit.tf([1.0], [1.0, 1.0]).is_stable(), dobkit.tf([1.0], [1.0, 0.0]).is_stable()
        (True, False)
        >>> dobkit.tf([1.0], [1.0, -0.5], 0.1).is_stable()  # |z| = 0.5 < 1
        True
        """
    def is_discrete(self) -> bool:
        """True for discrete-time systems.

        Examples
        --------
        >>> dobkit.tf([1.0], [1.0, 1.0]).is_discrete(), dobkit.tf([1.0], [1.0, 1.0], 0.1).is_discrete()
        (False, True)
        """
    @overload
    def __call__(self, s: complex, *rest: Any) -> complex: ...  # type: ignore[overload-overlap]
    @overload
    def __call__(self, s: npt.ArrayLike, *rest: Any) -> npt.NDArray[np.complex128]: ...
    def frequency_response(self, omega: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Frequency response ``G(j omega)`` (discrete: ``G(exp(j omega dt))``) as ONE complex array.

        Unlike ``control.frequency_response`` this returns no ``(mag, phase, omega)`` triple:
        ``mag, phase, w = G.frequency_response(w)`` silently unpacks three complex values when
        ``len(w) == 3``. Use ``numpy.abs`` and ``numpy.angle`` of the result.

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s, 1-D.

        Returns
        -------
        numpy.ndarray
            Complex response, one value per frequency; at a pole the correctly signed infinity
            (``1/(2 s**2)`` at ``omega = 0`` is ``-inf + 0j``).

        Notes
        -----
        On the imaginary axis a real polynomial splits into even and odd parts in ``-omega**2``,
        so the response costs real arithmetic; above ``|omega| = 1`` the reversed polynomials are
        used, powers of ``s`` are applied with exact phase and a separate exponent, and complex
        division does not square the denominator, so nothing overflows or underflows unless the
        value itself does. The GIL is released for large inputs.

        Examples
        --------
        >>> G = dobkit.tf([1.0], [0.01, 1.0])
        >>> h = G.frequency_response([1.0, 100.0, 1e4])
        >>> np.abs(h).round(6)
        array([0.99995 , 0.707107, 0.01    ])
        >>> float(np.degrees(np.angle(h[1])))  # -45 degrees at the cutoff
        -45.0
        """
    def minreal(self, tol: float | None = None) -> TransferFunction:
        """Minimal realisation: cancels common factors of numerator and denominator.

        Powers of ``s`` cancel exactly (they are exact zeros of the coefficients). Other
        factors are found by a Euclidean gcd on frequency-normalised polynomials, in which a
        remainder counts as zero when its largest coefficient is at most ``tol`` times the
        dividend's (default ``1e-8``); the factor is verified by division before it is
        cancelled. The result has a monic denominator.

        Examples
        --------
        >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
        >>> G.minreal()
        TransferFunction([1.0], [1.0, 1.0])
        """
    def strip_leading(self, tol: float) -> TransferFunction:
        """The same system with rounding-level leading numerator coefficients removed.

        A leading coefficient is removed while its size relative to the numerator, measured in
        the frequency scale of the denominator (``|n_m| w0^m / max_k |n_k| w0^k``), is at most
        ``tol``. Use it on systems from a state-space round trip (``control.ss2tf``), which
        leave e.g. ``(5.6e-17 s + 0.5)/s**2`` for ``0.5/s**2``; :func:`dobkit.tf` calls it
        with ``tol=``. Nothing else is ever dropped.

        Parameters
        ----------
        tol : float
            In ``[0, 1e-6]``; ``1e-12`` is ample for double-precision round trips.

        Examples
        --------
        What ``control.ss2tf`` leaves where an exact zero belongs, and dobkit never drops silently:

        >>> G = dobkit.tf([3e-17, 0.0, 1.0], [1.0, 2.0, 1.0])
        >>> G.relative_degree, G.strip_leading(1e-12).relative_degree
        (0, 2)
        """
    def feedback(self, other: Operand | None = None, sign: float = -1.0) -> TransferFunction:
        """Closed loop ``G / (1 - sign G H)`` with ``H = other`` in the feedback path.

        ``sign = -1`` (default) is negative feedback, as ``control.feedback``.

        Examples
        --------
        >>> G = dobkit.tf([1.0], [1.0, 0.0])  # an integrator
        >>> G.feedback(2.0)  # G / (1 + 2 G)
        TransferFunction([1.0], [1.0, 2.0])
        """
    def allclose(self, other: Operand, rtol: float = 1e-09, atol: float = 0.0) -> bool:
        """True when ``other`` has the same coefficients after normalisation.

        Both are written in the frequency scale of ``self``'s denominator with monic
        denominators; numerator and denominator are then compared by
        ``max|a - b| <= atol + rtol * max(max|a|, max|b|)``. Degrees must agree.

        Examples
        --------
        >>> a = dobkit.tf([1.0], [0.01, 1.0])
        >>> b = dobkit.tf([100.0], [1.0, 100.0 + 1e-12])
        >>> a.allclose(b), a.allclose(dobkit.tf([1.0], [0.02, 1.0]))
        (True, False)
        """
    def coefficient_error(self, other: Operand) -> float:
        """Relative coefficient error to ``other`` after the normalisation of :meth:`allclose`.

        Returns the larger, over numerator and denominator, of
        ``max|a - b| / max(max|a|, max|b|)``; ``inf`` when the degrees differ.

        Examples
        --------
        >>> a = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])
        >>> a.coefficient_error(dobkit.tf([2.0, 4.0], [2.0, 6.0, 4.0]))  # the same, scaled
        0.0
        """
    def to_ss(self, form: Literal["observer", "controller"] = "observer") -> StateSpace:
        """A state-space realisation with ``n = deg den`` states.

        Parameters
        ----------
        form : {"observer", "controller"}
            ``"observer"`` is the observer canonical form of eqs. (34)-(38): ones on the
            subdiagonal, ``-a_0 .. -a_{n-1}`` in the last column, ``B`` the numerator
            coefficients of the strictly proper part, ``C = [0 ... 0 1]``. ``"controller"`` is
            its dual. Coefficients are normalised to a monic denominator.

        Raises
        ------
        ImproperError
            For an improper transfer function.

        Examples
        --------
        >>> G = dobkit.tf([1.0, 2.0], [1.0, 3.0, 2.0])  # (s + 2) / ((s + 1)(s + 2))
        >>> S = G.to_ss()  # observer canonical form (eqs. 34-38)
        >>> S.A, S.C
        (array([[ 0., -2.],
               [ 1., -3.]]), array([[0., 1.]]))
        >>> S.to_tf().allclose(G)
        True
        """
    def to_control(
        self, *, inputs: str | None = None, outputs: str | None = None, name: str | None = None
    ) -> Any:
        """A ``control.TransferFunction`` with the same coefficients and timebase.

        Parameters
        ----------
        inputs, outputs : str, optional
            python-control's signal names (its defaults ``u[0]``, ``y[0]``), e.g. the paper's
            ``inputs="d", outputs="y"`` for ``H_dy``.
        name : str, optional
            The python-control system's name (for ``control.interconnect``).

        Examples
        --------
        >>> import control
        >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
        >>> q = Q.to_control(inputs="d", outputs="d_hat", name="Q")
        >>> isinstance(q, control.TransferFunction), q.input_labels, q.name
        (True, ['d'], 'Q')
        """
    def __add__(self, other: Operand, /) -> TransferFunction:
        """Return self+value."""
    def __radd__(self, other: Operand, /) -> TransferFunction:
        """Return value+self."""
    def __sub__(self, other: Operand, /) -> TransferFunction:
        """Return self-value."""
    def __rsub__(self, other: Operand, /) -> TransferFunction:
        """Return value-self."""
    def __mul__(self, other: Operand, /) -> TransferFunction:
        """Return self*value."""
    def __rmul__(self, other: Operand, /) -> TransferFunction:
        """Return value*self."""
    def __truediv__(self, other: Operand, /) -> TransferFunction:
        """Return self/value."""
    def __rtruediv__(self, other: Operand, /) -> TransferFunction:
        """Return value/self."""
    def __neg__(self) -> TransferFunction:
        """-self"""
    def __pos__(self) -> TransferFunction:
        """+self"""
    def __pow__(self, exponent: int, modulo: None = None, /) -> TransferFunction:
        """Return pow(self, value, mod)."""
    def __rpow__(self, other: Any, mod: Any = None, /) -> Any:
        """Return pow(value, self, mod)."""
    def _repr_latex_(self) -> str: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

def as_tf(sys: SystemLike, dt: float | None = None) -> TransferFunction:
    """Coerces a system description to a :class:`dobkit.TransferFunction`.

    Parameters
    ----------
    sys : TransferFunction, StateSpace, control.TransferFunction, control.StateSpace, (num, den) or real number
        A dobkit transfer function is returned as is. A SISO python-control transfer function
        is converted with its coefficients and timebase; state-space systems through
        dobkit's order-preserving ``StateSpace.to_tf``. A ``(num, den)`` pair holds
        descending coefficients. A real number is a static gain.
    dt : float or None, optional
        Timebase for ``(num, den)`` pairs and gains.

    Returns
    -------
    TransferFunction

    Raises
    ------
    DimensionError
        For MIMO systems ("SISO only").
    TypeError
        For anything else.

    Examples
    --------
    >>> dobkit.as_tf(([1], [1, 1]))
    TransferFunction([1.0], [1.0, 1.0])
    >>> dobkit.as_tf(2.5)
    TransferFunction([2.5], [1.0])
    """

def as_system(sys: SystemLike, dt: float | None = None) -> TransferFunction | StateSpace:
    """Like :func:`as_tf`, but state-space inputs (dobkit or python-control) stay state space.

    Returns
    -------
    StateSpace or TransferFunction

    Examples
    --------
    >>> dobkit.as_system(dobkit.ss(-1.0, 1.0, 1.0, 0.0))
    StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> dobkit.as_system(([1], [1, 1]))
    TransferFunction([1.0], [1.0, 1.0])
    """

def peak_gain(sys: SystemLike) -> tuple[float, float]:
    """Peak gain ``sup_omega |G(j omega)|`` of a SISO system, exactly to rounding.

    Parameters
    ----------
    sys : TransferFunction, control.TransferFunction or (num, den)
        Continuous or discrete (then the supremum over the unit circle, ``omega`` in
        ``[0, pi/dt]``). Stability is not required.

    Returns
    -------
    peak : float
    omega : float
        Where the supremum is attained, rad/s; ``inf`` when it is approached as
        ``omega -> inf``, ``0.0`` at DC.

    Raises
    ------
    UnstableError
        A pole on the imaginary axis (unit circle): the peak is infinite.
    NumericalError
        A pole so close to the axis (relative distance ~1e-14) that double precision cannot
        tell the peak; never a claim of instability for a stable system.
    ImproperError
        An improper system: the peak is infinite at ``omega -> inf``.

    Notes
    -----
    With ``x = omega**2``, ``|G|**2 = A(x)/B(x)`` for real polynomials, and an interior maximum is
    a real positive root of ``A' B - A B'``. Those roots are found at every scale (the Newton
    polygon splits roots decades apart, so a rounding-level ``1e-16 s**3`` numerator term
    cannot hide the peak); with DC and ``omega -> inf`` (``z = -1``) they are the candidates,
    each refined locally, and the answer is always an evaluated ``|G|``. A verification grid
    over the span of the pole and zero scales refines from any point above it. Discrete
    systems go through the bilinear image, whose coefficients are exact sums rounded once
    (Tustin ``(z + 1)**k`` factors give exact zeros). No grid can miss a narrow peak, as
    python-control's ``linfnorm`` and log grids do. This is the check of section 2.4, step 5:
    ``||Q||inf`` and ``||1 - Q||inf``.

    Examples
    --------
    A lightly damped resonance, ``1/(s^2 + 0.2 s + 1)``: its peak ``1/(2 zeta sqrt(1 - zeta^2))``
    at ``omega = sqrt(1 - 2 zeta^2)``, with no frequency grid.

    >>> zeta = 0.1
    >>> gain, omega = dobkit.peak_gain(dobkit.tf([1], [1, 2 * zeta, 1]))
    >>> bool(abs(gain - 1 / (2 * zeta * np.sqrt(1 - zeta**2))) < 1e-13)  # a few ulps
    True
    >>> bool(abs(omega - np.sqrt(1 - 2 * zeta**2)) < 1e-13)
    True
    """

def hinf_norm(sys: SystemLike) -> tuple[float, float]:
    """H-infinity norm of a stable SISO system: :func:`peak_gain` after a stability check.

    Returns
    -------
    peak : float
    omega : float

    Raises
    ------
    UnstableError
        For an unstable system, naming its rightmost pole.

    Examples
    --------
    >>> gain, omega = dobkit.hinf_norm(dobkit.tf([1], [1, 0.2, 1]))
    >>> round(gain, 12)
    5.025189076296
    >>> dobkit.hinf_norm(dobkit.tf([1], [1, -1]))  # not stable: no H-infinity norm
    Traceback (most recent call last):
        ...
    dobkit.UnstableError: ...
    """

@final
class StateSpace:
    """State-space system ``x' = A x + B u, y = C x + D u`` (discrete: ``x[k+1] = ...``).

    Parameters
    ----------
    A, B, C, D : array_like
        ``n x n``, ``n x m``, ``p x n``, ``p x m``. Scalars are 1x1, 1-D sequences one row (as
        ``numpy.atleast_2d``).
    dt : float or None, optional
        Sampling time; ``None`` or ``0`` for continuous time.
    inputs, outputs : str or sequence of str, optional
        Names of the inputs and outputs (python-control's ``inputs=``/``outputs=``), kept
        for :meth:`to_control`; by default python-control's ``u[i]``, ``y[i]``. :func:`c2d`
        and the conversion of a python-control state space keep them; operations that make
        a new system (a similarity transform, ``to_tf``) drop them.

    Notes
    -----
    SISO first: ``to_tf``, ``zeros``, ``frequency_response`` and ``dcgain`` need one input and
    one output. ``to_tf`` keeps all ``n`` states (python-control/slycot drop states of badly
    scaled systems, docs/numerics.md): the characteristic polynomial comes from a balanced Hessenberg
    form, the numerator from the determinant lemma, both time-scaled; the observer canonical
    form of eqs. (34)-(38) and the controller form are read back exactly.

    Raises
    ------
    DimensionError
        Non-square ``A`` or mismatched ``B``, ``C``, ``D``.
    InvalidValueError
        NaN/inf entries, ``dt < 0``.

    Examples
    --------
    >>> S = dobkit.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]])
    >>> S.to_tf()
    TransferFunction([2.0], [1.0, 1.0])
    >>> S.A.shape, S.is_stable()
    ((1, 1), True)
    """
    def __new__(
        cls,
        A: npt.ArrayLike,
        B: npt.ArrayLike,
        C: npt.ArrayLike,
        D: npt.ArrayLike,
        dt: float | None = None,
        *,
        inputs: str | Sequence[str] | None = None,
        outputs: str | Sequence[str] | None = None,
    ) -> StateSpace: ...
    @property
    def A(self) -> npt.NDArray[np.float64]: ...
    @property
    def B(self) -> npt.NDArray[np.float64]: ...
    @property
    def C(self) -> npt.NDArray[np.float64]: ...
    @property
    def D(self) -> npt.NDArray[np.float64]: ...
    @property
    def dt(self) -> float | None:
        """Sampling time, ``None`` for continuous time."""
    @property
    def nstates(self) -> int:
        """Number of states."""
    @property
    def ninputs(self) -> int:
        """Number of inputs."""
    @property
    def noutputs(self) -> int:
        """Number of outputs."""
    def poles(self) -> npt.NDArray[np.complex128]:
        """Eigenvalues of ``A`` (balanced, bounded Schur iteration).

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> np.sort_complex(S.poles())
        array([-2.+0.j, -1.+0.j])
        """
    def zeros(self) -> npt.NDArray[np.complex128]:
        """Zeros of a SISO system: roots of the numerator of :meth:`to_tf`.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.zeros()  # 2 + s
        array([-2.+0.j])
        """
    def invariant_zeros(self) -> npt.NDArray[np.complex128]:
        """Invariant zeros from the zero dynamics (no polynomial): the independent cross-check of
        :meth:`zeros`.

        ``D != 0``: eigenvalues of ``A - B D^-1 C``. ``D = 0`` with relative degree ``r``:
        eigenvalues of ``V^T P A V``, ``P = I - B (C A^(r-1) B)^-1 C A^(r-1)``, ``V`` an
        orthonormal basis of ``ker [C; ...; C A^(r-1)]`` — the finite spectrum of the Rosenbrock
        pencil (the zeros of eqs. 53-55) as a standard eigenproblem, time-scaled.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.invariant_zeros()  # the same zero without a polynomial
        array([-2.+0.j])
        """
    def char_poly(self) -> npt.NDArray[np.float64]:
        """``det(sI - A)`` as descending coefficients (monic).

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.char_poly()  # s^2 + 3 s + 2
        array([1., 3., 2.])
        """
    def to_tf(self) -> TransferFunction:
        """The transfer function of a SISO system, of order ``nstates`` (see the class notes).

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.to_tf()
        TransferFunction([1.0, 2.0], [1.0, 3.0, 2.0])
        """
    def dcgain(self) -> float:
        """DC gain: ``D - C A^-1 B`` (continuous) or ``D + C (I - A)^-1 B`` (discrete), solved on
        the realisation; a pole at DC gives the transfer-function limit.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.dcgain()  # 2 / 2
        1.0
        """
    def is_stable(self) -> bool:
        """True when every pole is in the open left half plane (discrete: open unit disc).

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.is_stable()
        True
        """
    def obsv(self) -> npt.NDArray[np.float64]:
        """Observability matrix ``[C; C A; ...; C A^(n-1)]``.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.obsv()
        array([[ 2.,  1.],
               [-2., -1.]])
        """
    def ctrb(self) -> npt.NDArray[np.float64]:
        """Controllability matrix ``[B, A B, ..., A^(n-1) B]``.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> S.ctrb()
        array([[ 0.,  1.],
               [ 1., -3.]])
        """
    def similarity(self, T: npt.ArrayLike) -> StateSpace:
        """The system in coordinates ``x = T z``: ``(T^-1 A T, T^-1 B, C T, D)``.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> T = np.array([[1.0, 1.0], [0.0, 1.0]])
        >>> S.similarity(T).to_tf().allclose(S.to_tf())  # the same system
        True
        """
    def frequency_response(self, omega: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Frequency response ``C (j omega I - A)^-1 B + D`` of a SISO system as one complex array
        (not python-control's ``(mag, phase, omega)``), by Gaussian elimination per frequency
        with Smith division (no underflow at ``omega = 1e-100``); discrete: at ``exp(j omega dt)``.

        Examples
        --------
        >>> S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[2.0, 1.0]], [[0.0]])
        >>> h = S.frequency_response([0.0, 1.0])
        >>> bool(np.allclose(h, S.to_tf().frequency_response([0.0, 1.0]), rtol=1e-15))
        True
        """
    @property
    def input_labels(self) -> list[str]:
        """The inputs' names (python-control's ``u[i]`` unless given)."""
    @property
    def output_labels(self) -> list[str]:
        """The outputs' names (python-control's ``y[i]`` unless given)."""
    def to_control(
        self,
        *,
        inputs: str | Sequence[str] | None = None,
        outputs: str | Sequence[str] | None = None,
        states: str | Sequence[str] | None = None,
        name: str | None = None,
    ) -> Any:
        """A ``control.StateSpace`` with the same matrices, timebase and signal names.

        Parameters
        ----------
        inputs, outputs, states : str or sequence of str, optional
            python-control's signal names; by default the system's own
            (:attr:`input_labels`, :attr:`output_labels`: ``r, d, xi -> y, y_m, ...`` for
            :meth:`dobkit.Loop.closed_loop`).
        name : str, optional
            The python-control system's name (for ``control.interconnect``).

        Examples
        --------
        >>> P = dobkit.tf([1], [2.0, 0, 0])
        >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
        >>> loop = dobkit.Loop(P, dob=Q, controller=dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3))
        >>> sys = loop.closed_loop().to_control(name="dob_loop")
        >>> sys.input_labels, sys.output_labels[:3]
        (['r', 'd', 'xi'], ['y', 'y_m', 'e'])
        """
    def __reduce__(self) -> tuple[Any, ...]: ...

def place_observer(
    A: npt.ArrayLike,
    C: npt.ArrayLike,
    *,
    poles: npt.ArrayLike | None = None,
    char_poly: npt.ArrayLike | None = None,
) -> npt.NDArray[np.float64]:
    """Observer gain ``L`` with ``det(sI - A + L C)`` equal to the requested polynomial.

    Parameters
    ----------
    A : array_like, (n, n)
    C : array_like, (1, n)
        One output.
    poles : array_like of complex, optional
        ``n`` desired poles, conjugate-closed; repeated poles are the normal case.
    char_poly : array_like, optional
        Desired characteristic polynomial, descending coefficients, degree ``n``.

    Returns
    -------
    numpy.ndarray, (n, 1)

    Notes
    -----
    In observer canonical form (eqs. 36, 38) ``det(sI - A + L C)`` is linear in ``L`` (the
    structure of eq. 51), so ``L`` is a coefficient difference, exact for repeated poles where
    ``control.place`` refuses them. Other pairs are transformed to that form in time-scaled
    coordinates. The result is verified by recomputing ``det(sI - A + L C)``.

    Raises
    ------
    ObservabilityError
        Unobservable ``(A, C)``.
    DimensionError
        Wrong number of poles, or ``C`` with more than one row.
    InvalidValueError
        Complex poles without their conjugates, NaN/inf.

    Examples
    --------
    A double integrator's observer with both poles at -10, ``det(sI - A + L C) = (s + 10)^2``:

    >>> dobkit.place_observer([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]], poles=[-10, -10]).ravel()
    array([ 20., 100.])
    """

@overload
def c2d(
    sys: QFilter,
    Ts: float,
    method: Literal["zoh", "tustin", "bilinear"] = "zoh",
    prewarp: float | None = None,
    *,
    prewarp_frequency: float | None = None,
) -> QFilter: ...
@overload
def c2d(
    sys: StateSpace,
    Ts: float,
    method: Literal["zoh", "tustin", "bilinear"] = "zoh",
    prewarp: float | None = None,
    *,
    prewarp_frequency: float | None = None,
) -> StateSpace: ...
@overload
def c2d(
    sys: TransferFunction,
    Ts: float,
    method: Literal["zoh", "tustin", "bilinear"] = "zoh",
    prewarp: float | None = None,
    *,
    prewarp_frequency: float | None = None,
) -> TransferFunction: ...
@overload
def c2d(
    sys: SystemLike,
    Ts: float,
    method: Literal["zoh", "tustin", "bilinear"] = "zoh",
    prewarp: float | None = None,
    *,
    prewarp_frequency: float | None = None,
) -> StateSpace | TransferFunction: ...

@final
class QFilter(TransferFunction):
    """A Q filter designed by :func:`design_q`: a :class:`TransferFunction` with the design
    quantities of eqs. (18)-(22) as attributes.

    Attributes
    ----------
    order : int
        ``n_q = n_i + rho_q + n_u - 1`` (eq. 22).
    relative_degree : int
        ``rho_q`` (inherited from :class:`TransferFunction`).
    integrators : int
        ``n_i``, the integrators of ``1/(1 - Q)`` (eq. 19).
    n_u : int
        Degree of ``N_u`` (the plant zeros Q's numerator contains, eq. 20).
    f : numpy.ndarray
        ``f_1 .. f_nq`` of the denominator, ascending (``f[0]`` multiplies ``s``, or
        ``delta = (z - 1)/dt`` for a discrete Q).
    g : numpy.ndarray
        ``g_1 .. g_nu`` of eq. (21).
    cutoff : float or None
    prototype : str
        ``"binomial"``, ``"butterworth"``, ``"poles"`` or ``"denominator"``.

    Examples
    --------
    >>> Q = dobkit.design_q(dobkit.tf([1], [2.0, 0, 0]), integrators=2, cutoff=100.0)
    >>> Q.order, Q.relative_degree, Q.integrators, Q.n_u
    (3, 2, 2, 0)
    >>> Q.f  # f_1 .. f_3 of the binomial (s/100 + 1)^3
    array([3.e-02, 3.e-04, 1.e-06])
    >>> Q.num  # Q's numerator f_1 s + 1 gives 1 - Q two zeros at s = 0 (eq. 19)
    array([0.03, 1.  ])
    """
    @property
    def nominal(self) -> TransferFunction:
        """The nominal plant ``P_n = N_u N_s / D`` this Q was designed for."""
    @property
    def order(self) -> int:
        """``n_q`` (eq. 22)."""
    @property
    @property
    def integrators(self) -> int:
        """``n_i``: integrators of ``1/(1 - Q)`` (eq. 19)."""
    @property
    def n_u(self) -> int:
        """``n_u = deg N_u``."""
    @property
    def f(self) -> npt.NDArray[np.float64]:
        """``f_1 .. f_nq``, ascending (``f[0]`` is the coefficient of ``s``; of
        ``delta = (z - 1)/dt`` for a discrete Q).
        """
    @property
    def g(self) -> npt.NDArray[np.float64]:
        """``g_1 .. g_nu`` of eq. (21), ascending (in ``delta`` for a discrete Q)."""
    @property
    def cutoff(self) -> float | None:
        """Prototype cutoff in rad/s (``None`` for explicit poles)."""
    @property
    def prototype(self) -> str:
        """``"binomial"``, ``"butterworth"`` or ``"poles"``."""
    @property
    def delay(self) -> int:
        """The computation delay ``d`` in samples that the design nominal ``P_n z^-d``
        includes (discrete designs; ``0`` otherwise).
        """
    @property
    def design_poles(self) -> npt.NDArray[np.complex128]:
        """The designed poles of Q (known exactly, never recomputed from coefficients), in
        the ``s`` plane, or the ``z`` plane for a discrete Q.
        """
    @property
    def N_u(self) -> npt.NDArray[np.float64]:
        """``N_u`` (descending, ``N_u(0) = 1``): the plant zeros in Q's numerator (a polynomial
        in ``delta`` with ``N_u`` = 1 at ``z = 1`` for a discrete Q).
        """
    def one_minus_q(self) -> TransferFunction:
        """``1 - Q``: its numerator has exactly ``n_i`` zeros at ``s = 0`` (eq. 19), or the
        factor ``(z - 1)^n_i`` of a discrete Q (held exactly in the delta operator).

        Examples
        --------
        >>> Q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
        >>> S_dob = Q.one_minus_q()
        >>> S_dob.zeros_at_dc  # n_i zeros at s = 0 (eq. 19), exactly
        2
        """
    def QPn_inv(self, plant: SystemLike) -> TransferFunction:
        """``Q P_n^-1`` with ``N_u`` cancelled by construction: ``R D / (F N_s)`` where the
        numerator of Q is ``N_u R``. Proper (``rho_q >= rho_p``) and stable (``F``, ``N_s``
        stable), also for non-minimum-phase plants (section 2.3).

        Parameters
        ----------
        plant : system
            The nominal plant Q was designed for: ``P_n`` as passed to :func:`design_q`, or
            (a design with a computation delay ``d``) ``Q.nominal``, which is ``P_n z^-d``.
            Either way the result is ``Q (P_n z^-d)^-1``.

        Examples
        --------
        A non-minimum-phase plant: ``Q P_n^-1`` cancels its RHP zero by construction (eq. 21).

        >>> P_n = dobkit.tf([-0.1, 1.0], [1.0, 1.0, 0.0])
        >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=50.0)
        >>> K = Q.QPn_inv(P_n)
        >>> K.is_proper(), K.is_stable()
        (True, True)
        """

def design_q(
    plant: SystemLike,
    *,
    cutoff: float | None = None,
    integrators: int = 1,
    relative_degree: int | None = None,
    prototype: Literal["binomial", "butterworth"] | npt.ArrayLike | TransferFunction | None = None,
    unstable_zeros: Literal["auto"] | npt.ArrayLike | None = None,
    delay: int = 0,
    z_poles: npt.ArrayLike | None = None,
) -> QFilter:
    """Designs the Q filter of a Disturbance Estimating Filter (eqs. 18, 21, 22).

    Parameters
    ----------
    plant : system
        Nominal plant ``P_n = N/D`` (eq. 20), proper; continuous, or discrete (``dt`` set, e.g.
        the ZOH image from :func:`c2d`) for a digital DOB designed in the delta operator
        ``delta = (z - 1)/dt`` (docs/digital.md).
    cutoff : float
        Prototype cutoff in rad/s (section 2.4, step 4); not needed with explicit poles. In a
        discrete design the prototype's poles ``p`` are mapped exactly, ``z = exp(p dt)``.
    integrators : int, default 1
        ``n_i``: integrators of ``1/(1 - Q)``, the disturbance model ``1/s^n_i`` (eq. 19).
    relative_degree : int, optional
        ``rho_q >= rho_p``; default ``rho_p`` (section 2.4, step 2).
    prototype : {"binomial", "butterworth"}, array_like of complex, or TransferFunction
        Poles of Q: all at ``-cutoff``, Butterworth on the circle of radius ``cutoff``, an
        explicit conjugate-closed list of ``n_q`` stable poles, or a transfer function whose
        denominator (degree ``n_q``, any scaling) becomes Q's. Always in the ``s`` plane.
    unstable_zeros : "auto" or array_like of complex
        ``N_u``: by default every plant zero with ``Re >= 0`` (discrete: ``|z| >= 1``, which
        takes in the ZOH sampling zeros such as ``z = -1`` of ``1/s^2``); or an explicit list
        of plant zeros (``N_s`` must stay stable), in the plant's own plane.
    delay : int, default 0
        Computation delay ``d`` in samples (discrete designs): Q is designed for ``P_n z^-d``,
        so ``rho_q >= rho_p + d`` and ``Q (P_n z^-d)^-1`` is causal.
    z_poles : array_like of complex, optional
        Explicit poles of a discrete Q in the ``z`` plane (inside the unit circle), instead
        of ``prototype``.

    Returns
    -------
    QFilter
        Order ``n_q = n_i + rho_q + n_u - 1`` (eq. 22). The lowest ``n_i`` numerator
        coefficients equal the denominator's (so ``1 - Q`` has ``s^n_i`` exactly); the
        remaining ``g_1 .. g_nu`` make ``N_u`` divide the numerator (eq. 21), found from the
        triangular system ``N_u R = F (mod s^n_i)``. With ``n_u = 0`` this is eq. (18). A
        discrete Q is the same construction in ``delta``: ``1 - Q`` has ``(z - 1)^n_i``
        exactly and ``Q(1) = 1`` exactly.

    Raises
    ------
    InvalidValueError
        ``rho_q < rho_p``, ``cutoff <= 0`` or not finite, ``integrators < 1``, zeros that are
        not plant zeros.
    UnstableError
        An unstable zero left out of ``N_u`` (discrete: a zero on or outside the unit
        circle); unstable prototype poles.
    TimebaseError
        ``delay`` or ``z_poles`` with a continuous plant.
    ObservabilityError
        A plant zero at ``s = 0`` in ``N_u`` with ``n_i >= 1``: it cancels an integrator (the
        unobservable augmented plant of section 3.4.4).
    ImproperError
        An improper plant.

    Examples
    --------
    The mass ``P_n = 1/(m s^2)`` has relative degree 2, so Q needs ``rho_q >= 2``; with
    ``n_i = 2`` eq. (22) gives ``n_q = 3``:

    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0)
    >>> Q
    QFilter(order=3, relative_degree=2, integrators=2, n_u=0, prototype="binomial", cutoff=100.0)
    >>> (1 - Q).zeros_at_dc, (Q / P_n).is_proper()
    (2, True)

    A non-minimum-phase plant: the RHP zero goes into Q's numerator (``N_u``, eq. 20):

    >>> P_n = dobkit.tf([-0.1, 1], [1, 1, 0])
    >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=50.0)
    >>> Q.n_u, Q.zeros()
    (1, array([10.+0.j]))
    >>> (Q / P_n).minreal().is_stable()  # Q P_n^-1 cancels the zero exactly
    True
    """

def _design_q(
    plant: SystemLike,
    cutoff: float | None,
    integrators: int,
    relative_degree: int | None,
    prototype: Any,
    unstable_zeros: Any,
    delay: int,
    z_poles: npt.ArrayLike | None,
) -> QFilter:
    """Positional form used by pickling; see :func:`design_q`."""

def dob_loop(
    P: SystemLike,
    Q: SystemLike,
    C: SystemLike | None = None,
    *,
    nominal: SystemLike | None = None,
    delay: int = 0,
) -> dict[str, Any]:
    """Closed-loop transfer functions of the DOB loop of Fig. 2 (Fig. 1 without a controller).

    Parameters
    ----------
    P : system
        The true plant (may differ from the nominal plant Q was designed for). For a
        sampled loop (a discrete Q or C) the discrete plant: its ZOH image ``c2d(P, Ts)``,
        times ``z**-d`` for a computation delay of ``d`` samples.
    Q : QFilter, system or None
        The DOB filter. A :class:`QFilter` is realised as ``Q P_n^-1 = R D_n / (F N_s)`` and
        ``Q`` on the plant it was designed for; any other proper Q needs ``nominal`` and its
        ``Q P_n^-1`` is made minimal by a gcd; None is the loop without DOB.
    C : system, optional
        Feedback controller, ``u_a = C (r - y_m)`` with ``y_m = y + xi``.
    nominal : system, optional
        ``P_n`` for a Q that is not a QFilter.
    delay : int, default 0
        A computation delay of that many samples at the plant input of a sampled loop: the
        command reaches ``P`` as ``z**-delay``, ``d`` enters after the delay line, so
        ``H_dy`` is ``y = P (z**-delay u + d)``'s.

    Returns
    -------
    dict
        ``"H_ry"`` (eq. 15; ``y/u_a`` of eq. 1 without ``C``), ``"H_dy"`` (eqs. 2, 16),
        ``"H_xiy"`` (eqs. 3, 17, sign for ``y_m = y + xi``: ``-T``), ``"S"`` (eq. 14 /
        ``S_c (1 - Q)``), ``"T"`` (eqs. 13, 17), all over the loop's characteristic polynomial,
        ``"char_poly"`` (descending coefficients, in ``s``, or in ``delta = (z - 1)/dt`` for a
        sampled loop), ``"dt"`` (``None`` in continuous time) and ``"L"``, the loop gain broken
        at the plant input ``P (C + Q P_n^-1) / (1 - Q)``, whose margins
        (:func:`dobkit.margins`) are the DOB loop's. Not minimal: call
        ``minreal()``.

    Raises
    ------
    TimebaseError
        Blocks in different timebases, e.g. a continuous plant with a discrete Q (pass the
        plant's ZOH image).

    Notes
    -----
    ``Delta = D_c (D_p (G - B) + N_p A) + N_p G N_c`` with ``Q P_n^-1 = A / G``, ``Q = B / G``;
    internal stability of the loop is ``Delta`` Hurwitz (a sampled loop: its roots, in
    delta, inside the image of the unit disc). The sampled loop is the same elimination at
    the sampling instants, every polynomial in delta (docs/digital.md).

    Examples
    --------
    >>> P = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    >>> loop = dobkit.dob_loop(P, Q, C)
    >>> sorted(loop)
    ['H_dy', 'H_ry', 'H_xiy', 'L', 'S', 'T', 'char_poly', 'dt']
    >>> bool(np.all(np.roots(loop["char_poly"][::-1]).real < 0))  # internally stable
    True
    >>> (loop["S"] + loop["T"]).minreal().allclose(dobkit.tf([1], [1]))  # S + T = 1
    True
    """

def feedback_form(Q: QFilter) -> tuple[TransferFunction, TransferFunction]:
    """The feedback form of Fig. 4 (section 2.5): ``(K, prefilter)`` with
    ``K = (1 - Q)^-1 Q P_n^-1`` (eqs. 26, 30) and the prefilter ``P_n Q^-1``.

    The integrators of ``1/(1 - Q)`` cancel exactly against the ``s`` factors of
    ``Q P_n^-1``; ``N_u`` cancels by construction. Requires ``rho_q = rho_p``.

    Raises
    ------
    InvalidValueError
        When ``rho_q != rho_p`` (the restructuring of Fig. 4 is then not possible).

    Examples
    --------
    ``Q = 1/(tau s + 1)`` on a mass ``1/(m s^2)`` gives eq. (24)'s feedback form:

    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=100.0, relative_degree=2)
    >>> F, H = dobkit.feedback_form(Q)
    >>> F.is_proper(), H.is_proper()
    (True, True)
    """

@final
class Uido:
    """Unknown Input Disturbance Observer (section 3, Johnson).

    Parameters
    ----------
    plant : system
        Strictly proper nominal plant ``P_n = N/D`` (eq. 33), realised in the observer
        canonical form of eqs. (34)-(38).
    integrators : int, default 1
        ``k`` for the disturbance generator ``1/s^k`` (eqs. 31-32, 39): the ``n_i`` of a DEF
        (:func:`design_q`), the same quantity.
    generator : array_like, optional
        Instead of ``integrators``: the descending coefficients of a monic generator polynomial
        ``s^k + q_{k-1} s^{k-1} + ... + q_0``, e.g. ``[1, 0, w0**2]`` for a sinusoid at ``w0``.
    cutoff : float, optional
        Observer bandwidth for the ``prototype`` (all ``n_p + k`` poles at ``-cutoff``, or
        Butterworth of that radius), as :func:`design_q`'s ``cutoff``.
    poles : array_like of complex, optional
        Explicit ``n_p + k`` stable, conjugate-closed observer poles (instead of ``cutoff``).
    prototype : {"binomial", "butterworth"}

    Notes
    -----
    ``L`` (eq. 47) solves the Bezout form of eq. (51),
    ``L_p G + N Xi = target - D G``, in time-scaled coordinates, and is verified by recomputing
    ``det(sI - A_uido + L C_uido)``. ``H_yd``, ``H_ud``, ``Q`` come from the closed forms of
    eqs. (54)-(59), not from a state-space conversion.

    Raises
    ------
    ImproperError
        A plant that is not strictly proper.
    ObservabilityError
        A generator eigenvalue equal to a plant zero (section 3.1.1).
    InvalidValueError, DimensionError, UnstableError
        Bad generator, bandwidth, pole count or unstable poles.

    Examples
    --------
    The UIDO of a mass with a ``1/s^2`` disturbance generator and all observer poles at -100:

    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> U = dobkit.Uido(P_n, integrators=2, cutoff=100.0)
    >>> U
    Uido(n_p=2, integrators=2, order=4)
    >>> U.L.ravel()
    array([6.e+04, 4.e+02, 2.e+08, 8.e+06])

    It is the DEF whose Q has ``rho_q = rho_p + 1`` (section 3.3):

    >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0, relative_degree=3)
    >>> U.Q.allclose(Q)
    True
    """
    def __new__(
        cls,
        plant: SystemLike,
        *,
        integrators: int | None = None,
        generator: npt.ArrayLike | None = None,
        cutoff: float | None = None,
        poles: npt.ArrayLike | None = None,
        prototype: Literal["binomial", "butterworth"] = "binomial",
    ) -> Uido: ...
    @property
    def nominal(self) -> TransferFunction:
        """The nominal plant ``P_n = N / D`` the observer was designed for (eq. 33)."""
    @property
    def A(self) -> npt.NDArray[np.float64]:
        """``A_uido`` (eq. 41)."""
    @property
    def B(self) -> npt.NDArray[np.float64]:
        """``B_uido`` (eq. 42)."""
    @property
    def C(self) -> npt.NDArray[np.float64]:
        """``C_uido`` (eq. 43)."""
    @property
    def K(self) -> npt.NDArray[np.float64]:
        """``K_uido = [0 C_d]`` (eq. 46)."""
    @property
    def L(self) -> npt.NDArray[np.float64]:
        """``L = [L_p; L_k]`` (eq. 47), a column."""
    @property
    def Xi(self) -> npt.NDArray[np.float64]:
        """``Xi(s)`` of eqs. (51)-(52), descending coefficients."""
    @property
    def H_yd(self) -> TransferFunction:
        """``y -> d_hat`` (eqs. 44, 56): ``det(sI - A) Xi / det(sI - A_uido + L C_uido)``."""
    @property
    def H_ud(self) -> TransferFunction:
        """``u -> d_hat`` (eqs. 45, 57): ``-N Xi / det(sI - A_uido + L C_uido)``."""
    @property
    def Q(self) -> TransferFunction:
        """``Q_UIDO = -H_ud`` (eq. 59), relative degree ``rho_p + 1``."""
    @property
    def _args(self) -> tuple[Any, ...]:
        """``(plant, generator, cutoff, poles, prototype)`` as parsed: what the pickle rebuilds
        the design from.
        """
    def one_minus_q(self) -> TransferFunction:
        """``1 - Q_UIDO = det(sI - A + L_p C) det(sI - A_d) / Delta``: contains the generator.

        Examples
        --------
        >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=2, cutoff=100.0)
        >>> U.one_minus_q().zeros_at_dc  # the generator 1/s^2
        2
        """
    def char_poly(self) -> npt.NDArray[np.float64]:
        """``det(sI - A_uido + L C_uido)`` (eq. 50), descending coefficients.

        Examples
        --------
        >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=1, cutoff=10.0)
        >>> U.char_poly()  # (s + 10)^3: all observer poles at -10
        array([   1.,   30.,  300., 1000.])
        """
    def to_def(self) -> QFilter | TransferFunction:
        """The equivalent DEF (section 3.3, eqs. 60-61).

        For the generator ``1/s^k``: a :class:`QFilter` of the eq. (21) structure with
        ``N_u = N``, ``n_i = k``, ``rho_q = rho_p + 1`` and ``n_q = n_p + k``, whose poles are the
        UIDO's; it is the same filter as :attr:`Q`. For a general generator: ``Q_UIDO`` as a
        :class:`TransferFunction` of the eq. (62) structure (``1 - Q`` contains the generator
        polynomial, the numerator contains ``N``).

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> U = dobkit.Uido(P_n, integrators=2, cutoff=100.0)
        >>> Q = U.to_def()  # eqs. (60)-(61)
        >>> Q.allclose(U.Q), Q.relative_degree  # rho_q = rho_p + 1
        (True, 3)
        """
    @staticmethod
    def from_def(q: QFilter, plant: SystemLike) -> Uido:
        """The UIDO that implements the DEF filter ``q`` on the nominal ``plant`` (section 3.3, the
        other direction of :meth:`to_def`), if one exists.

        A DEF is a UIDO exactly when its Q has the UIDO's structure (eqs. 59-61): relative
        degree ``rho_q = rho_p + 1`` (section 3.4.1), ``N_u = N`` (every plant zero in Q's
        numerator, section 3.4.2) and hence order ``n_q = n_p + n_i``. The UIDO then has the
        generator ``1/s^n_i`` and Q's poles as observer poles.

        Parameters
        ----------
        q : QFilter
            From :func:`design_q`.
        plant : system
            The nominal plant ``q`` was designed for.

        Returns
        -------
        Uido

        Raises
        ------
        InvalidValueError
            Naming the condition that fails (relative degree, ``N_u``, another plant).

        Examples
        --------
        >>> P_n = dobkit.tf([1], [2.0, 0, 0])
        >>> Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0, relative_degree=3)
        >>> U = dobkit.Uido.from_def(Q, P_n)
        >>> U
        Uido(n_p=2, integrators=2, order=4)
        >>> U.Q.allclose(Q)  # the UIDO's Q is the DEF's (eqs. 59-61)
        True

        A Q with ``rho_q = rho_p`` (eq. 22's smallest) has no UIDO:

        >>> dobkit.Uido.from_def(dobkit.design_q(P_n, integrators=2, cutoff=100.0), P_n)
        Traceback (most recent call last):
            ...
        dobkit.InvalidValueError: ...
        """
    def observer_ss(self) -> StateSpace:
        """The observer as a :class:`StateSpace` with inputs ``(u, y)`` and outputs
        ``(d_hat, x_hat)`` (the plant-state estimate: the UIDO's second advantage, 3.1.1).

        Examples
        --------
        >>> U = dobkit.Uido(dobkit.tf([1.0], [2.0, 0.0, 0.0]), integrators=1, cutoff=10.0)
        >>> obs = U.observer_ss()
        >>> obs.ninputs, obs.noutputs  # (u, y) -> (d_hat, x_hat)
        (2, 3)
        """
    def __reduce__(self) -> tuple[Any, ...]: ...

def _uido_from_args(
    plant: SystemLike, generator: Any, cutoff: float | None, poles: Any, prototype: str
) -> Uido:
    """Rebuilds a :class:`Uido` from its parsed arguments (pickling)."""

@disjoint_base
class RobotModel:
    """A rigid robot with the dynamics of eq. (63), ``M(q) qdd + C(q, qd) qd + G(q) = tau``: the
    base class of :class:`TwoLinkArm` and :class:`SerialChain`, which share these methods.
    Joint vectors have one finite entry per joint.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> q, qd, qdd = np.array([0.3, -0.2]), np.array([1.0, 0.5]), np.array([0.0, 2.0])
    >>> tau = arm.inverse_dynamics(q, qd, qdd)
    >>> np.allclose(arm.forward_dynamics(q, qd, tau), qdd)  # eq. (63) both ways
    True
    >>> M = arm.mass_matrix(q)
    >>> np.allclose(tau, M @ qdd + arm.coriolis_matrix(q, qd) @ qd + arm.gravity(q))
    True
    """
    @property
    def n_joints(self) -> int:
        """Number of joints."""
    def mass_matrix(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``M(q)`` (eq. 63; a serial chain's by composite rigid bodies).

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> M = arm.mass_matrix([0.3, -0.2])
        >>> bool(np.allclose(M, M.T)), bool(np.all(np.linalg.eigvalsh(M) > 0))
        (True, True)
        """
    def coriolis_matrix(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``C(q, qd)`` in the Christoffel form (eq. 63): ``Mdot = C + C^T``, so ``Mdot - 2 C`` is
        skew-symmetric (the property the passivity-based controller of section 4.4 relies on).

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> q, qd = [0.3, -0.2], [1.0, 0.5]
        >>> C = arm.coriolis_matrix(q, qd)
        >>> chain = arm.to_chain()
        >>> N = chain.mass_matrix_dot(q, qd) - 2 * C  # skew-symmetric (section 4.4)
        >>> bool(np.allclose(N, -N.T, atol=1e-15))
        True
        """
    def gravity(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``G(q)`` (eq. 63).

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> arm.gravity([0.0, 0.0])  # both links horizontal: (m1 lc1 + m2 l1 + m2 lc2) g, m2 lc2 g
        array([9.81  , 2.4525])
        """
    def inverse_dynamics(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """``M qdd + C qd + G``: the torque that produces ``qdd`` (eq. 63 with ``d = 0``; a serial
        chain's by recursive Newton-Euler).

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> q, qd, qdd = [0.3, -0.2], [1.0, 0.5], [0.0, 2.0]
        >>> tau = arm.inverse_dynamics(q, qd, qdd)
        >>> bool(np.allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-13))
        True
        """
    def forward_dynamics(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, tau: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """``qdd = M^-1 (tau - C qd - G)``.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> qdd = arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], arm.gravity([0.0, 0.0]))
        >>> bool(np.allclose(qdd, 0.0, atol=1e-15))  # gravity compensated: at rest
        True
        """

@final
class TwoLinkArm(RobotModel):
    """Planar two-link arm in closed form (section 4, eq. 63), gravity along ``-y``.

    Parameters
    ----------
    m, l, lc, inertia : pair of float
        Link masses (kg), lengths (m), centre-of-mass distances from the joint (m) and
        inertias about the centre of mass (kg m^2), all but ``lc`` > 0.
    g : float, default 9.81

    Notes
    -----
    ``q[0]`` is link 1's absolute angle from the x axis, ``q[1]`` link 2's angle relative to
    link 1. The Coriolis matrix is in the Christoffel form, so ``Mdot - 2 C`` is
    skew-symmetric (the property the passivity-based controller of section 4.4 relies on).

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> q2 = -0.2
    >>> M = arm.mass_matrix([0.3, q2])
    >>> m1, m2, l1, c1, c2, I1, I2 = 1.0, 1.0, 0.5, 0.25, 0.25, 0.02, 0.02
    >>> M11 = m1 * c1**2 + I1 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * np.cos(q2)) + I2
    >>> bool(np.isclose(M[0, 0], M11, rtol=1e-15))
    True
    >>> chain = arm.to_chain()  # the same arm as a SerialChain (RNEA, CRBA)
    >>> np.allclose(chain.mass_matrix([0.3, q2]), M, rtol=1e-14)
    True
    """
    def __new__(
        cls,
        m: npt.ArrayLike,
        l: npt.ArrayLike,
        lc: npt.ArrayLike,
        inertia: npt.ArrayLike,
        g: float = 9.81,
    ) -> TwoLinkArm: ...
    @property
    def m(self) -> tuple[float, float]: ...
    @property
    def l(self) -> tuple[float, float]: ...  # noqa: E743 - the paper's link length
    @property
    def lc(self) -> tuple[float, float]: ...
    @property
    def inertia(self) -> tuple[float, float]: ...
    @property
    def g(self) -> float: ...
    def to_chain(self) -> SerialChain:
        """The same arm as a :class:`SerialChain` (joints about z, links along x, gravity along
        -y; each link's inertia ``diag(I, I, I)``): equal dynamics, and how the arm is exported
        to MJCF.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> chain.n_joints, bool(np.allclose(chain.gravity([0.3, 0.1]), arm.gravity([0.3, 0.1])))
        (2, True)
        """
    def __reduce__(self) -> tuple[Any, ...]: ...

@final
class Trajectory:
    """A desired joint trajectory: ``traj(t) -> (q_d, qd_d, qdd_d)``.

    Build it with :meth:`sinusoid`, :meth:`quintic` or :meth:`sampled`.

    Examples
    --------
    >>> from dobkit import robots
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> q_d, qd_d, qdd_d = traj(0.0)
    >>> qd_d  # a w
    array([0.4, 0.3])
    >>> move = robots.Trajectory.quintic(q0=[0.0], q1=[1.0], t0=0.0, t1=2.0)
    >>> float(move(1.0)[0][0]), float(move(3.0)[0][0])  # half-way, then held
    (0.5, 1.0)
    """
    @staticmethod
    def sinusoid(
        c: JointValues, a: JointValues, w: JointValues, phi: JointValues | None = None
    ) -> Trajectory:
        """``q_d(t) = c + a sin(w t + phi)`` per joint (scalars apply to every joint).

        Examples
        --------
        >>> from dobkit import robots
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> q, qd, qdd = traj(np.pi / 4)
        >>> bool(np.allclose(q, [0.2 * np.sin(np.pi / 2), 0.1 * np.sin(3 * np.pi / 4)]))
        True
        """
    @staticmethod
    def quintic(q0: JointValues, q1: JointValues, t0: float, t1: float) -> Trajectory:
        """A rest-to-rest quintic move from ``q0`` at ``t0`` to ``q1`` at ``t1`` (zero velocity
        and acceleration at both ends), held outside ``[t0, t1]``.

        Examples
        --------
        >>> from dobkit import robots
        >>> move = robots.Trajectory.quintic(q0=[0.0], q1=[1.0], t0=0.0, t1=2.0)
        >>> [float(v[0]) for v in move(0.0)], float(move(1.0)[1][0])  # at rest, then 15/8 / T at mid
        ([0.0, 0.0, 0.0], 0.9375)
        """
    @staticmethod
    def sampled(
        q: JointValues,
        dt: float,
        t0: float = 0.0,
        qd: JointValues | None = None,
        qdd: JointValues | None = None,
    ) -> Trajectory:
        """Samples ``q`` of shape ``(n_joints, N)`` at ``t0 + k dt``, linearly interpolated;
        ``qd`` and ``qdd`` by second-order differences unless given (same shape).

        Examples
        --------
        >>> from dobkit import robots
        >>> t = np.arange(0.0, 1.0, 1e-3)
        >>> traj = robots.Trajectory.sampled(np.vstack([np.sin(t), t**2]), dt=1e-3)
        >>> q, qd, qdd = traj(0.5)
        >>> bool(np.allclose(q, [np.sin(0.5), 0.25])), bool(np.allclose(qd, [np.cos(0.5), 1.0], atol=1e-6))
        (True, True)
        """
    @property
    def n_joints(self) -> int:
        """Number of joints."""
    def __call__(
        self, t: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Call self as a function."""

@disjoint_base
class TrackingController:
    """The interface shared by the tracking controllers: ``reset(q0, qd0)``, then
    ``step(t, q, qd) -> tau`` once per sample, the desired trajectory evaluated at ``t``.

    Examples
    --------
    >>> from dobkit import robots
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> dob.reset([0.0, 0.0], [0.0, 0.0])
    >>> tau = dob.step(0.0, [0.0, 0.0], [0.0, 0.0])  # one sample's torque
    >>> tau.shape
    (2,)
    """
    @property
    def n_joints(self) -> int:
        """Number of joints."""
    @property
    def trajectory(self) -> Trajectory:
        """The desired trajectory."""
    @property
    def d_hat(self) -> npt.NDArray[np.float64]:
        """The DOB's last disturbance estimate (zeros without a DOB)."""
    @property
    def Kv(self) -> tuple[float, ...] | None:
        """``K_v`` of eq. (70); for the DOB its sampled velocity gain
        ``c = Mbar (1 - e^(-dt/tau)) / dt`` (``Mbar/tau`` of eq. 69 as ``dt -> 0``), the
        ``K_v`` of :func:`equivalent_passivity`; ``K_d`` for the adaptive controller; None for
        controllers without one.
        """
    @property
    def dt(self) -> float | None:
        """The sampling time of a controller with state (DOB, passivity), else None."""
    def fast_mode_gain(self, robot: RobotModel, q: JointValues | None = None) -> float | None:
        """The fast mode of the sampled loop on ``robot`` at ``q``.

        Over one sample the held torque holds ``-D qd``, so the velocity error is multiplied by
        ``I - dt M(q)^-1 D``, and the sampled loop is stable only for ``mu = max |lambda_i(dt
        M^-1 D)| < 2`` (keep a margin: this freezes ``q``). For the DOB and passivity
        controllers ``D = K + M_ff G``: ``K`` the velocity gains (:attr:`Kv`), ``G`` the
        tracking law's own gain on ``e_dot`` (``2 zeta lam`` of eq. 71, ``-a1`` of eq. 73's
        ``a0 e + a1 e_dot``) and ``M_ff`` the model's ``M_hat(q)``, or ``Mbar`` without a
        model; for the adaptive controller ``D = K_d + M_hat Lambda``. ``dt <= tau`` does not
        ensure it: strong coupling or ``Mbar`` above ``M``'s diagonal raise ``mu``.

        Parameters
        ----------
        robot : TwoLinkArm or SerialChain
            The (true) robot.
        q : array, optional
            Joint positions; the trajectory's start by default.

        Returns
        -------
        float or None
            ``mu``; None for controllers without a velocity feedback of their own (computed
            torque, PD).

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> dob = robots.DobTrackingController(
        ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
        ... )
        >>> mu = dob.fast_mode_gain(arm, [0.0, 0.0])
        >>> bool(0.0 < mu < 2.0)  # the sampled velocity loop is stable
        True
        """
    def reset(self, q0: JointValues, qd0: JointValues) -> None:
        """Starts a run at ``(q0, qd0)`` (DOB: ``qd_r = qd0``, no disturbance estimate).

        Examples
        --------
        >>> from dobkit import robots
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> dob = robots.DobTrackingController(
        ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
        ... )
        >>> dob.reset([0.0, 0.0], [0.4, 0.3])  # the state the run starts from
        >>> dob.step(0.0, [0.0, 0.0], [0.4, 0.3]).shape
        (2,)
        """
    def step(self, t: float, q: JointValues, qd: JointValues) -> npt.NDArray[np.float64]:
        """The torque for the sample at ``t`` (then the controller's state advances by ``dt``).

        Examples
        --------
        >>> from dobkit import robots
        >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
        >>> dob = robots.DobTrackingController(
        ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
        ... )
        >>> dob.reset([0.0, 0.0], [0.0, 0.0])
        >>> taus = [dob.step(k * 1e-3, [0.0, 0.0], [0.0, 0.0]) for k in range(3)]
        >>> len(taus), taus[0].shape
        (3, (2,))
        """

@final
class DobTrackingController(TrackingController):
    """The DOB-based robot tracking controller of sections 4.1-4.3.

    Parameters
    ----------
    mbar : float or array
        Diagonal ``Mbar`` (eq. 64), the constant part of the inertia, per joint.
    tau : float or array
        Time constants of the per-joint ``Q = 1/(tau s + 1)`` (eq. 67).
    zeta, lam : float or array
        Damping ``Z`` and bandwidth ``Lambda`` of the tracking law (eq. 71).
    trajectory : Trajectory
        The desired motion (its joint count sets the controller's).
    model : TwoLinkArm or SerialChain, optional
        Estimated model for the feedforward of eq. (66); ``None`` (default) is the Remark of
        section 4.4 (all nonlinear terms left to the DOB).
    dt : float
        Sampling time: the DOB filter is stepped by exact zero-order hold; ``dt <= tau`` is
        required (the filter must be sampled at least once per time constant). It is not
        enough for a stable sampled loop on a coupled robot: check
        :meth:`~TrackingController.fast_mode_gain` ``< 2`` along the motion.
    F1, F2 : transfer function or one per joint, optional
        Instead of ``zeta``, ``lam``: the general linear law of eq. (73),
        ``u_a = F1^-1(s) e + F2^-1(s) q_d`` (continuous time; ``F2`` defaults to ``1/s^2``,
        the feedforward ``qdd_d``). See Notes.

    Notes
    -----
    Eq. (73) as built (derived; the paper's "strictly proper and stable" is not met by eq.
    (71) itself, whose ``F2 = 1/s^2``): with the DOB working, ``(s^2 - F1^-1) e = (F2^-1 -
    s^2) q_d``, so with ``F1^-1 = n1/d1`` the roots of ``s^2 d1 - n1`` must be in the open
    left half plane. The same condition makes the passivity form of eq. (70) (which holds for
    any ``u_a``) give a bounded error, ``e = s d1/(s^2 d1 - n1) e_v + ...``; a law that fails
    it (e.g. ``F1^-1 = -k``, poles ``+-j sqrt(k)``) is refused, naming the pole. ``F1^-1`` may
    use ``e`` and ``e_dot`` (``F1`` of relative degree at most 1), ``F2^-1`` up to ``qdd_d``,
    and the poles of ``F2^-1`` must be stable. Eq. (71) is ``F1 = -1/(2 zeta lam s +
    lam^2)``, ``F2 = 1/s^2``. Sampled: the polynomial parts act on the sampled ``e``,
    ``e_dot`` and the exact ``q_d``, ``qd_d``, ``qdd_d``; the strictly proper rest is a filter
    stepped by zero-order hold, like the DOB filter.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> run = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
    >>> run["e"].shape  # (joints, samples)
    (2, 500)
    >>> bool(np.abs(run["e"]).max() < 0.03)
    True

    Eq. (71) written as eq. (73) gives the same run:

    >>> F1 = dobkit.tf([-1.0], [2 * 1.0 * 20.0, 20.0**2])  # -1 / (2 zeta lam s + lam^2)
    >>> general = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, F1=F1, trajectory=traj, dt=1e-3
    ... )
    >>> again = robots.simulate(arm, general, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(again["q"] - run["q"]).max() < 1e-12)
    True
    """
    def __new__(
        cls,
        mbar: JointValues,
        tau: JointValues,
        zeta: JointValues | None = None,
        lam: JointValues | None = None,
        trajectory: Trajectory | None = None,
        *,
        model: TwoLinkArm | SerialChain | None = None,
        dt: float,
        F1: SystemLike | Sequence[SystemLike] | None = None,
        F2: SystemLike | Sequence[SystemLike] | None = None,
    ) -> DobTrackingController: ...

@final
class PassivityController(TrackingController):
    """The passivity-based controller of eq. (70):
    ``u = M_hat qdd_r + C_hat qd_r + G_hat - K_v (qd - qd_r)``, ``qd_r' = qdd_r``.

    Build the one equal to a DOB controller with :func:`equivalent_passivity`; constructed
    directly, its integrator takes forward-Euler steps of ``dt``. ``qdd_r = u_a`` is the
    tracking law of eq. (71) (``zeta``, ``lam``) or of eq. (73) (``F1``, ``F2``, as for
    :class:`DobTrackingController`): the equivalence of section 4.4 holds for either.

    Examples
    --------
    The passivity controller equal to a DOB controller (section 4.4) tracks identically:

    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> passivity = robots.equivalent_passivity(dob)
    >>> a = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
    >>> b = robots.simulate(arm, passivity, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(a["q"] - b["q"]).max() < 1e-14)
    True
    """
    def __new__(
        cls,
        Kv: JointValues,
        zeta: JointValues | None = None,
        lam: JointValues | None = None,
        trajectory: Trajectory | None = None,
        *,
        mbar: JointValues,
        model: TwoLinkArm | SerialChain | None = None,
        dt: float,
        F1: SystemLike | Sequence[SystemLike] | None = None,
        F2: SystemLike | Sequence[SystemLike] | None = None,
    ) -> PassivityController: ...

@final
class ComputedTorqueController(TrackingController):
    """Computed torque without a DOB: ``u = M_hat u_a + C_hat qd + G_hat`` with the tracking law
    of eq. (71) (``zeta``, ``lam``) or eq. (73) (``F1``, ``F2`` and the sampling time ``dt``
    of their filters, as for :class:`DobTrackingController`) as ``u_a``: the baseline the DOB
    is measured against.

    Examples
    --------
    With the exact model, computed torque tracks to the sampling error:

    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> ctc = robots.ComputedTorqueController(zeta=1.0, lam=20.0, trajectory=traj, model=arm)
    >>> run = robots.simulate(arm, ctc, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(run["e"]).max() < 1e-5)
    True
    """
    def __new__(
        cls,
        zeta: JointValues | None = None,
        lam: JointValues | None = None,
        trajectory: Trajectory | None = None,
        *,
        model: TwoLinkArm | SerialChain,
        F1: SystemLike | Sequence[SystemLike] | None = None,
        F2: SystemLike | Sequence[SystemLike] | None = None,
        dt: float | None = None,
    ) -> ComputedTorqueController: ...

@final
class PdController(TrackingController):
    """Independent-joint PD ``u = K_p (q_d - q) + K_d (qd_d - qd)``, plus ``G_hat(q)`` when a
    model is given.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> pd = robots.PdController(kp=[100.0, 50.0], kd=[20.0, 10.0], trajectory=traj, model=arm)
    >>> run = robots.simulate(arm, pd, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(run["e"][:, -1]).max() < 0.01)
    True
    """
    def __new__(
        cls,
        kp: JointValues,
        kd: JointValues,
        trajectory: Trajectory,
        *,
        model: TwoLinkArm | SerialChain | None = None,
    ) -> PdController: ...

@final
class AdaptivePassivityController(TrackingController):
    """The adaptive passivity-based controller of Slotine and Li (ref. [8] of the paper): the
    extension of section 4.4, the passivity controller of eq. (70) with a parameter update law
    that estimates the inertial parameters of ``M(q)``, ``C(q, qd) qd`` and ``G(q)``.

    ``tau = Y(q, qd, qd_r, qdd_r) theta_hat + A qdd_r - K_d s`` and
    ``theta_hat' = -Gamma Y^T s``, with ``e = q - q_d``, ``qd_r = qd_d - Lambda e``,
    ``qdd_r = qdd_d - Lambda e_dot``, ``s = qd - qd_r``, ``Y`` the regressor of
    :meth:`SerialChain.regressor` and ``A`` the model's armature (known, not adapted).

    Parameters
    ----------
    model : SerialChain or TwoLinkArm
        The model: its kinematics, gravity and armature are taken as known, its inertial
        parameters (:meth:`SerialChain.parameters`) are the initial estimate ``theta_hat(0)``.
    lam : float or array
        ``Lambda`` per joint, 1/s: the error ``e`` converges like ``e_dot = -Lambda e`` on
        ``s = 0``.
    K_d : float or array
        The gain on ``s`` per joint, N m s/rad.
    Gamma : float, (10 n,) array or (10 n, 10 n) array
        The adaptation gain: a scalar times the identity, a diagonal, or a symmetric positive
        definite matrix, in the units of ``theta`` squared per (N m s).
    trajectory : Trajectory
        The desired motion.
    dt : float
        Sampling time: the torque is held over each step and the update integrates the held
        ``-Gamma Y^T s`` exactly, ``theta_hat += -dt Gamma Y^T s``.

    Notes
    -----
    With ``V = (s^T M s + theta_tilde^T Gamma^-1 theta_tilde) / 2`` and the skew-symmetry of
    ``Mdot - 2 C`` (the property the passivity argument of section 4.4 rests on),
    ``V' = -s^T K_d s``: ``s`` and so ``e`` converge to zero. ``theta_hat`` converges to the
    truth only in the directions the trajectory excites; ``Y theta_hat`` converges to the
    torque along it. Disturbances outside the model (friction, loads) are not estimated: the
    feedback fights them and they enter the parameter update, where the DOB controller
    estimates them (its tracking error does not change with a constant load; this one's
    does, by how much depends on how well the gravity terms can mimic the load).
    The sampled velocity feedback, ``-K_d qd`` and the ``-M_hat Lambda qd`` inside ``Y
    theta_hat``, has a fast mode (:meth:`~TrackingController.fast_mode_gain`: ``max |lambda_i|``
    of ``dt M^-1 (K_d + M_hat Lambda)``, about ``dt (lambda_max(M^-1 K_d) + Lambda)``), which
    must stay below 2.

    Examples
    --------
    The two-link arm with a model 30 % too light: the estimate learns the torque.

    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> chain = arm.to_chain()
    >>> guess = chain.from_parameters(0.7 * chain.parameters())
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.8, 0.6], w=[2.0, 3.1])
    >>> ctl = robots.AdaptivePassivityController(
    ...     model=guess, lam=10.0, K_d=5.0, Gamma=2.0, trajectory=traj, dt=1e-3
    ... )
    >>> run = robots.simulate(arm, ctl, t_final=20.0, dt=1e-3)
    >>> bool(np.abs(run["e"][:, -2000:]).max() < 0.1 * np.abs(run["e"][:, :2000]).max())
    True
    """
    def __new__(
        cls,
        model: TwoLinkArm | SerialChain,
        lam: JointValues,
        K_d: JointValues,
        Gamma: float | npt.ArrayLike,
        trajectory: Trajectory,
        *,
        dt: float,
    ) -> AdaptivePassivityController: ...
    @property
    def theta_hat(self) -> npt.NDArray[np.float64]:
        """The current parameter estimate ``theta_hat`` (``10 n``, the order of
        :meth:`SerialChain.parameters`); the model's parameters after
        :meth:`~TrackingController.reset`.
        """

    @property
    def model(self) -> SerialChain:
        """The model the controller started from (its parameters are ``theta_hat(0)``)."""

def equivalent_passivity(dob: DobTrackingController) -> PassivityController:
    """The passivity controller equal to ``dob`` (section 4.4), sampled: ``K_v`` the DOB's velocity
    gain ``Mbar (1 - e^(-dt/tau)) / dt`` (eq. 69's ``Mbar/tau`` as ``dt -> 0``), a forward-Euler
    ``qd_r`` integrator, and the initial ``qd_r`` that makes
    the two produce the same torques from the current state on.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> passivity = robots.equivalent_passivity(dob)
    >>> a = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
    >>> b = robots.simulate(arm, passivity, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(a["tau"] - b["tau"]).max() < 1e-12)
    True
    """

def simulate(
    robot: TwoLinkArm | SerialChain,
    controller: TrackingController,
    trajectory: Trajectory | None = None,
    *,
    t_final: float,
    dt: float,
    q0: JointValues | None = None,
    qd0: JointValues | None = None,
    constant: JointValues | None = None,
    coulomb: JointValues | None = None,
    viscous: JointValues | None = None,
    integrator: Literal["rk4", "semi_implicit_euler"] = "rk4",
    torque_limit: JointValues | None = None,
    signals: str | Sequence[str] | None = None,
    control: Literal["sampled", "continuous"] = "sampled",
) -> dict[str, npt.NDArray[np.float64]]:
    """Closed-loop run in Rust: the torque held over each step, the robot integrated by RK4 (or
    semi-implicit Euler).

    Parameters
    ----------
    robot : TwoLinkArm or SerialChain
        The true robot (model error: a controller model that differs from it).
    controller : TrackingController
        Copied and reset at ``(q0, qd0)`` (the trajectory's start by default).
    trajectory : Trajectory, optional
        Replaces the controller's trajectory.
    t_final, dt : float
    constant, coulomb, viscous : float or array, optional
        Disturbance torques on the robot ``d = constant + coulomb sign(qd) + viscous qd``
        (the robot gets ``u - d``: friction opposes the motion).
    integrator : {"rk4", "semi_implicit_euler"}
    torque_limit : float or array, optional
        Symmetric limits; the applied (clipped) torque is what ``tau`` records.
    signals : sequence of str, optional
        The signals to return, of ``("q", "qd", "tau", "e", "d_hat")`` (all by default); a
        large batch that needs only the tracking errors asks for ``("e",)``.
    control : {"sampled", "continuous"}
        ``"sampled"`` (default): the controller runs every ``dt``, its torque held over the
        step, as on a drive. ``"continuous"``: the controller unsampled, as in the paper's
        analysis: its state (DOB ``x_f`` with ``x_f' = (Mbar/tau) u_a``, ``qd_r``, an adaptive
        ``theta_hat``, the filters of eq. 73) is integrated with the robot's by RK4 and the
        torque is evaluated at every stage (the controller's own ``dt`` does not enter; no
        ``torque_limit``). The sampled runs converge to it at O(dt).

    Returns
    -------
    dobkit.robots.RobotResult
        ``t`` (N,), ``q``, ``qd``, ``tau``, ``e = q - q_d``, ``d_hat`` as ``(n_joints, N)``
        (those of ``signals``). The extension's own function returns them as a dict, which
        :func:`dobkit.robots.simulate` wraps.
        ``d_hat`` has Fig. 2's sign (the DOB's plant sees ``u + d_in``): a load ``d`` of eq.
        (63) is estimated as ``-d``. ``controller`` is a copy of the controller as the run left
        it (an adaptive controller's ``theta_hat``, a DOB's filter state); the controller given
        is not changed.

    Examples
    --------
    >>> from dobkit import robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> run = robots.simulate(arm, dob, t_final=0.5, dt=1e-3, coulomb=[0.5, 0.2])
    >>> sorted(run)
    ['d_hat', 'e', 'q', 'qd', 't', 'tau']
    >>> run["q"].shape, run["t"][:2]
    ((2, 500), array([0.   , 0.001]))
    """

def simulate_robots(
    robots: list[RobotModel],
    controllers: list[TrackingController],
    *,
    t_final: float,
    dt: float,
    q0: JointValues | None = None,
    qd0: JointValues | None = None,
    constant: JointValues | None = None,
    coulomb: JointValues | None = None,
    viscous: JointValues | None = None,
    integrator: Literal["rk4", "semi_implicit_euler"] = "rk4",
    torque_limit: JointValues | None = None,
    signals: str | Sequence[str] | None = None,
    threads: int | None = None,
    out: dict[str, npt.NDArray[np.float64]] | None = None,
    on_error: str = "raise",
    control: Literal["sampled", "continuous"] = "sampled",
) -> dict[str, Any]:
    """Many closed-loop runs in parallel in Rust (rayon, GIL released): one per
    ``(robot, controller)`` pair, the same options for all. Returns the arrays of
    :func:`simulate` stacked as ``(n_runs, n_joints, N)``; the numbers do not depend on
    ``threads``. ``out``, a dict of C-contiguous float64 ``(n_runs, n_joints, N)`` arrays
    (one per recorded signal, e.g. the result of an earlier batch), is written in place and
    returned: reused memory needs no fresh pages. ``on_error="nan"`` keeps the other runs when
    one fails: its arrays are NaN and ``status[i]`` names its error (``"ok"`` otherwise).
    """

@final
class LoopSystem:
    """The realised loop of Fig. 2 (internal: use :class:`dobkit.Loop`).

    Parameters
    ----------
    plant : system
        The true plant P (continuous, proper).
    dob : QFilter, Uido, (Q, nominal) or None
        A designed Q (realised as ``Q P_n^-1`` and ``Q`` over ``F N_s``), a UIDO (its observer
        state space, eqs. 41-47), or any proper Q with its nominal plant. A discrete Q runs as
        designed, in the delta operator, and makes the loop sampled at its ``dt``.
    controller : system or None
        ``u_a = C (r - y_m)``; without it ``u_a = r`` (Fig. 1). Discrete when the DOB is.
    """
    def __new__(
        cls,
        plant: SystemLike,
        dob: SystemLike | QFilter | Uido | None = None,
        controller: SystemLike | None = None,
    ) -> LoopSystem: ...
    @property
    def nstates(self) -> int:
        """Number of states of the whole loop (plant, controller, DOB)."""
    def closed_loop(self) -> StateSpace:
        """The LTI loop as one state space: inputs ``(r, d, xi)``, outputs
        ``(y, y_m, e, u_a, d_hat, u, u_p)``.
        """
    def simulate(self, spec: SimSpec) -> dict[str, npt.NDArray[np.float64]]:
        """Runs one simulation; returns a dict of the recorded signals (arrays on ``spec``'s ``t``)."""

@final
class SimSpec:
    """The inputs and options of one simulation (internal: built by :meth:`dobkit.Loop.simulate`)."""
    def __new__(
        cls,
        t: npt.ArrayLike,
        r: npt.ArrayLike | None = None,
        d: npt.ArrayLike | None = None,
        xi: npt.ArrayLike | None = None,
        *,
        friction: tuple[float, float, float | None] | None = None,
        cogging: list[tuple[float, float, float]] = ...,
        saturation: float | None = None,
        method: Literal["exact", "rk4"] | None = None,
        substeps: int = 1,
        hold: Literal["zoh", "foh"] = "zoh",
        dt: float | None = None,
        discretization: Literal["zoh", "tustin"] = "zoh",
        prewarp: float | None = None,
        x0: npt.ArrayLike | None = None,
        record: str | Sequence[str] | None = None,
        delay: float = 0.0,
    ) -> SimSpec: ...
    def __len__(self) -> int:
        """Return len(self)."""

def sample_signal(spec: Any, t: Any) -> npt.NDArray[np.float64]:
    """A time signal evaluated on ``t`` in Rust: ``spec`` is the tuple form of
    :mod:`dobkit.signals` (``("step", amplitude, t0)``, ``("ramp", slope, t0)``,
    ``("sine", amplitude, omega, phase)``, ``("chirp", amplitude, omega0, omega1, t1)``,
    ``("noise", rms, bandwidth, seed, components)``, ``("sum", [(gain, spec), ...])``).
    """

def check_signal(spec: Any) -> None:
    """Validates a signal spec without sampling it (raised at construction, before any work)."""

def check_nonlinear(
    friction: tuple[float, float, float | None] | None = None,
    cogging: tuple[float, float, float] | None = None,
    saturation: float | None = None,
) -> None:
    """Validates friction ``(coulomb, viscous, smoothing)``, cogging ``(amplitude, period, phase)``
    and a saturation limit.
    """

def simulate_batch(
    systems: list[LoopSystem],
    specs: list[SimSpec],
    threads: int | None = None,
    on_error: str = "raise",
) -> dict[str, Any]:
    """Runs many simulations in parallel (rayon, GIL released). ``systems`` and ``specs`` have the
    same length; all specs the same number of time points. Returns a dict of 2-D arrays
    ``(n_runs, len(t))`` for each recorded signal. Deterministic: each run is
    sequential, so the numbers do not depend on ``threads``.
    """

def pid(
    kp: float, ki: float = 0.0, kd: float = 0.0, *, tau_f: float | None = None
) -> TransferFunction:
    """The PID controller ``kp + ki/s + kd s/(tf s + 1)`` as one proper transfer function.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral and derivative gains.
    tau_f : float, optional
        Time constant of the derivative filter (required when ``kd != 0``: a pure derivative is
        improper).

    Returns
    -------
    TransferFunction
        With the factors ``s`` / ``(tau_f s + 1)`` cancelled exactly where a gain is zero.

    Examples
    --------
    >>> C = dobkit.pid(kp=2.0, ki=1.0)
    >>> C
    TransferFunction([2.0, 1.0], [1.0, 0.0])
    >>> dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3).is_proper()
    True
    """

@final
class SerialChain(RobotModel):
    """A serial chain of revolute joints from a parameter table (section 4, eq. 63).

    Parameters
    ----------
    pos : (n, 3) array
        Origin of each link frame in its parent's frame (the world for link 0), m.
    rot : (n, 3, 3) array
        Orientation of each link frame in its parent's frame at ``q = 0`` (rotation matrices).
    axis : (n, 3) array
        Joint axes in the link frames (normalised).
    mass : (n,) array
        Link masses, kg, > 0.
    com : (n, 3) array
        Centres of mass in the link frames, m.
    inertia : (n, 3, 3) array
        Inertia tensors about the centres of mass in the link frames, kg m^2: symmetric,
        positive definite, principal moments satisfying the triangle inequality.
    joint_pos : (n, 3) array, optional
        A point of each joint axis in its link frame (default the link origin).
    gravity : 3 floats, default (0, 0, -9.81)
        World gravity, MuJoCo's default.
    armature : (n,) array, optional
        Rotor inertia reflected to each joint, kg m^2, >= 0 (MuJoCo's ``armature``): added to
        the diagonal of ``M``, exact for a rotor on the joint's axis.
    damping, stiffness : (n,) array, optional
        Joint damping (N m s/rad) and spring stiffness (N m/rad), >= 0: the passive torques
        ``-damping qd - stiffness (q - spring_ref)`` (MuJoCo's ``qfrc_passive``), in the
        robot's forward and inverse dynamics but not in ``M``, ``C``, ``G``.
    spring_ref : (n,) array, optional
        The springs' rest angles, rad (MuJoCo's ``springref``).

    Notes
    -----
    Recursive Newton-Euler for ``inverse_dynamics``, composite rigid bodies for ``M``, and the
    Christoffel-form ``C`` from the exact derivatives of ``M`` (``Mdot = C + C^T``: the
    skew-symmetry of ``Mdot - 2 C`` the passivity argument of section 4.4 needs).

    Examples
    --------
    A pendulum: one link of 1 kg with its centre of mass 0.5 m below a y-axis joint.

    >>> from dobkit import robots
    >>> pendulum = robots.SerialChain(
    ...     pos=[[0.0, 0.0, 0.0]], rot=[np.eye(3)], axis=[[0.0, 1.0, 0.0]],
    ...     mass=[1.0], com=[[0.0, 0.0, -0.5]], inertia=[0.01 * np.eye(3)],
    ... )
    >>> pendulum
    SerialChain(n_joints=1, mass=[1.0])
    >>> float(pendulum.mass_matrix([0.3])[0, 0])  # I + m l^2
    0.26
    >>> bool(np.isclose(pendulum.gravity([0.3])[0], 1.0 * 9.81 * 0.5 * np.sin(0.3), rtol=1e-15))
    True
    """
    def __new__(
        cls,
        pos: npt.ArrayLike,
        rot: npt.ArrayLike,
        axis: npt.ArrayLike,
        mass: npt.ArrayLike,
        com: npt.ArrayLike,
        inertia: npt.ArrayLike,
        *,
        joint_pos: npt.ArrayLike | None = None,
        gravity: tuple[float, float, float] = ...,
        armature: npt.ArrayLike | None = None,
        damping: npt.ArrayLike | None = None,
        stiffness: npt.ArrayLike | None = None,
        spring_ref: npt.ArrayLike | None = None,
    ) -> SerialChain: ...
    @property
    def pos(self) -> npt.NDArray[np.float64]: ...
    @property
    def rot(self) -> npt.NDArray[np.float64]: ...
    @property
    def axis(self) -> npt.NDArray[np.float64]: ...
    @property
    def joint_pos(self) -> npt.NDArray[np.float64]: ...
    @property
    def mass(self) -> npt.NDArray[np.float64]: ...
    @property
    def com(self) -> npt.NDArray[np.float64]: ...
    @property
    def inertia(self) -> npt.NDArray[np.float64]: ...
    @property
    def armature(self) -> npt.NDArray[np.float64]:
        """Rotor inertia per joint, kg m^2 (added to ``M``'s diagonal)."""
    @property
    def damping(self) -> npt.NDArray[np.float64]:
        """Viscous damping per joint, N m s/rad (passive torque ``-damping qd``)."""
    @property
    def stiffness(self) -> npt.NDArray[np.float64]:
        """Spring stiffness per joint, N m/rad (passive torque ``-stiffness (q - spring_ref)``)."""
    @property
    def spring_ref(self) -> npt.NDArray[np.float64]:
        """The springs' rest angles, rad."""
    def passive(self, q: JointValues, qd: JointValues) -> npt.NDArray[np.float64]:
        """The joints' passive torques ``-damping qd - stiffness (q - spring_ref)``, MuJoCo's
        ``qfrc_passive``: in :meth:`~RobotModel.forward_dynamics` and
        :meth:`~RobotModel.inverse_dynamics`, not in
        ``M``, ``C`` or ``G`` (a controller's model leaves them to the DOB).

        Examples
        --------
        >>> from dobkit import robots
        >>> pendulum = robots.SerialChain(
        ...     pos=[[0.0, 0.0, 0.0]], rot=[np.eye(3)], axis=[[0.0, 1.0, 0.0]],
        ...     mass=[1.0], com=[[0.0, 0.0, -0.5]], inertia=[0.01 * np.eye(3)],
        ...     damping=[0.3], stiffness=[2.0], spring_ref=[0.1],
        ... )
        >>> pendulum.passive([0.3], [0.7])  # -0.3 * 0.7 - 2 * (0.3 - 0.1)
        array([-0.61])
        """
    @property
    def gravity_vector(self) -> tuple[float, float, float]: ...
    def mass_matrix_dot(self, q: JointValues, qd: JointValues) -> npt.NDArray[np.float64]:
        """``Mdot(q, qd) = sum_k dM/dq_k qd_k``, from the exact derivatives of ``M``.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> q, qd, h = np.array([0.3, -0.2]), np.array([1.0, 0.5]), 1e-6
        >>> fd = (chain.mass_matrix(q + h * qd) - chain.mass_matrix(q - h * qd)) / (2 * h)
        >>> bool(np.allclose(chain.mass_matrix_dot(q, qd), fd, atol=1e-9))
        True
        """
    def bias(self, q: JointValues, qd: JointValues) -> npt.NDArray[np.float64]:
        """``C(q, qd) qd + G(q)``: MuJoCo's ``qfrc_bias``.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> q, qd = [0.3, -0.2], [1.0, 0.5]
        >>> bias = chain.bias(q, qd)
        >>> bool(np.allclose(bias, chain.coriolis_matrix(q, qd) @ qd + chain.gravity(q), rtol=1e-13))
        True
        """
    def regressor(
        self, q: JointValues, qd: JointValues, qd_r: JointValues, qdd_r: JointValues
    ) -> npt.NDArray[np.float64]:
        """The joint-torque regressor ``Y(q, qd, qd_r, qdd_r)``, ``(n, 10 n)``: the dynamics of
        eq. (63) are linear in the links' inertial parameters (:meth:`parameters`), ``Y theta =
        M(q) qdd_r + C(q, qd) qd_r + G(q)`` with the Christoffel-form ``C`` of
        :meth:`~RobotModel.coriolis_matrix`: the Slotine-Li regressor of
        :class:`~dobkit.robots.AdaptivePassivityController`, and with ``qd_r = qd`` Pinocchio's
        ``computeJointTorqueRegressor``.

        Parameters
        ----------
        q, qd : (n,) array_like
            Joint positions and velocities.
        qd_r, qdd_r : (n,) array_like
            The reference velocity and acceleration (``qd`` and ``qdd`` for the inverse
            dynamics).

        Returns
        -------
        (n, 10 n) ndarray
            Column block ``i`` belongs to link ``i``'s ten parameters; it is zero in the rows
            of the joints after ``i``.

        Notes
        -----
        One Newton-Euler pass over the links, each link force ``f_i = I_i a_i + v_i x* I_i v_i``
        written as a 6 x 10 matrix times ``theta_i``. For ``qd_r != qd`` the velocity products
        are polarised, ``C(q, qd) qd_r = (h(qd + qd_r) - h(qd - qd_r)) / 4`` with ``h(x) =
        C(q, x) x``, exact because the Christoffel symbols are symmetric. The joint attributes
        (armature, damping, springs) are not link parameters and are not in ``Y``.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> q, qd, qd_r, qdd_r = [0.3, -0.2], [1.0, 0.5], [0.4, -0.6], [0.0, 2.0]
        >>> Y = chain.regressor(q, qd, qd_r, qdd_r)
        >>> Y.shape
        (2, 20)
        >>> rhs = chain.mass_matrix(q) @ qdd_r + chain.coriolis_matrix(q, qd) @ qd_r + chain.gravity(q)
        >>> bool(np.allclose(Y @ chain.parameters(), rhs, rtol=1e-13))
        True
        """

    def parameters(self) -> npt.NDArray[np.float64]:
        """The links' standard inertial parameters ``theta`` (length ``10 n``), in Pinocchio's
        order and frames: per link ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz,
        I_zz]`` in its joint frame (the link frame moved to ``joint_pos``; the link frame itself
        for URDF arms), ``c`` the centre of mass and ``I = I_c + m (|c|^2 1 - c c^T)`` the
        inertia about the joint point.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> theta = arm.to_chain().parameters()
        >>> theta.shape, float(theta[1]), float(theta[9])  # m lc, I + m lc^2 of link 0
        ((20,), 0.25, 0.0825)
        """

    def from_parameters(self, theta: JointValues) -> SerialChain:
        """The same chain (kinematics, gravity, joint attributes) with the inertial parameters
        ``theta`` of :meth:`parameters`: the inverse of ``parameters()``, e.g. to build a
        controller's model from estimated parameters.

        Parameters
        ----------
        theta : (10 n,) array_like
            Per link, a positive mass and a physically consistent inertia (positive definite
            about the centre of mass, triangle inequality); the errors name the link.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> heavier = robots.SerialChain.from_parameters(chain, 1.3 * chain.parameters())
        >>> heavier.mass, bool(np.allclose(heavier.com, chain.com))  # 30 % heavier, same centres
        (array([1.3, 1.3]), True)
        """

    def rollout(
        self, q0: JointValues, qd0: JointValues, tau: JointValues, dt: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Open-loop RK4 rollout, the torque ``tau[:, k]`` held over step ``k`` (as MuJoCo's
        ``ctrl`` with gear 1): returns ``(q, qd)``, each ``(n_joints, N + 1)``.

        Examples
        --------
        >>> from dobkit import robots
        >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        >>> chain = arm.to_chain()
        >>> tau = np.tile(chain.gravity([0.0, 0.0])[:, None], (1, 100))  # hold it still
        >>> q, qd = chain.rollout([0.0, 0.0], [0.0, 0.0], tau, 1e-3)
        >>> q.shape, bool(np.abs(q).max() < 1e-12)
        ((2, 101), True)
        """
    def __reduce__(self) -> tuple[Any, ...]: ...

def _serial_chain(args: tuple[Any, ...], kwargs: dict[str, Any]) -> SerialChain:
    """Rebuilds a pickled :class:`SerialChain` (``(args, kwargs)`` of its constructor)."""

def _merge_bodies(
    a: tuple[float, Any, Any], b: tuple[float, Any, Any]
) -> tuple[float, npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Two rigid bodies welded together (``(mass, com, inertia about com)`` each, one frame):
    masses added, inertias moved to the common centre by the parallel-axis theorem.
    """

def _trajectory_from_bytes(bytes: bytes) -> Trajectory:
    """Rebuilds a pickled :class:`Trajectory`."""

def _controller_from_bytes(bytes: bytes) -> TrackingController:
    """Rebuilds a pickled tracking controller of the right class, state included."""

def _dob_estimate(q: QFilter, y: npt.ArrayLike, u_prev: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``d_hat[k] = (Q P_n^-1) y[k] - (Q z) u_prev[k]`` of a discrete Q from zero state: the
    estimator the generated C code runs, in the same arithmetic. See
    :func:`dobkit.codegen.estimate`.
    """

def _dob_c(q: QFilter, name: str, real: str) -> tuple[str, str]:
    """``(header, source)`` of the C99 estimator; see :func:`dobkit.codegen.to_c`."""

def _dob_float_bound(q: QFilter, y: npt.ArrayLike, u_prev: npt.ArrayLike) -> float:
    """The derived bound on the single-precision code's deviation from the double estimator on
    these signals; see :func:`dobkit.codegen.float_error_bound`.
    """

def _dob_rust(q: QFilter) -> str:
    """The Rust ``no_std`` module of the estimator; see :func:`dobkit.codegen.to_rust`."""

def _margins(L: SystemLike) -> tuple[float, float, float, float, float, float, float, float]:
    """Stability margins of a loop gain ``L``, exact (from the crossing polynomials, no grid).

    Parameters
    ----------
    L : system
        The loop gain, proper, continuous or discrete; for the DOB loop the ``"L"`` of
        :func:`dob_loop` (broken at the plant input), or :meth:`Loop.margins`.

    Returns
    -------
    tuple
        ``(gain, gain_omega, phase, phase_omega, delay, delay_omega, modulus, modulus_omega)``:
        the gain margin ``1/|L|`` at the phase crossover where it is smallest, the phase margin
        in degrees at the gain crossover where it is smallest, the delay margin in seconds
        (smallest ``PM / w``; 0 when a phase margin is not positive) and the modulus margin
        ``min |1 + L|``, each with its frequency in rad/s (``inf`` and ``nan`` when there is no
        crossover). :func:`dobkit.margins` wraps it as a :class:`dobkit.Margins`.

    Raises
    ------
    ImproperError
        An improper loop gain.
    InvalidValueError
        The zero loop gain.
    """

def _max_cutoff_for_delay(
    plant: SystemLike,
    delay: float,
    controller: SystemLike | None,
    integrators: int,
    prototype: str,
    low: float,
    high: float,
    rtol: float,
) -> float | None:
    """Positional core of :func:`dobkit.max_cutoff_for_delay`: the nominal ``plant``, the
    ``delay`` in seconds, the controller (or None), ``integrators``, the prototype name
    (``"binomial"`` or ``"butterworth"``), the cutoff range and ``rtol``.
    """

@final
class AffineFamily:
    """A plant family whose coefficients are affine in interval parameters:
    ``N = N_0 + sum theta_i N_i``, ``D = D_0 + sum theta_i D_i``, ``lo_i <= theta_i <= hi_i``.

    The core of :class:`dobkit.PlantFamily` (use that). ``num`` and ``den`` are lists of
    ``m + 1`` descending coefficient arrays (the constant term first, then one per
    parameter), ``bounds`` the ``m`` intervals, ``names`` the parameters' names.
    """
    def __new__(
        cls,
        num: Sequence[npt.ArrayLike],
        den: Sequence[npt.ArrayLike],
        bounds: Sequence[tuple[float, float]],
        names: Sequence[str],
        dt: float | None = None,
    ) -> AffineFamily: ...
    @staticmethod
    def interval(
        num: Sequence[tuple[float, float]],
        den: Sequence[tuple[float, float]],
        dt: float | None = None,
    ) -> AffineFamily:
        """Independent interval coefficients (descending ``(low, high)`` pairs, equal ends for a
        fixed coefficient); the uncertain ones are named ``num[k]`` / ``den[k]``.
        """
    @property
    def names(self) -> list[str]:
        """The parameters' names."""
    @property
    def bounds(self) -> npt.NDArray[np.float64]:
        """The parameters' intervals, shape ``(m, 2)``."""
    @property
    def centre(self) -> npt.NDArray[np.float64]:
        """The centre of the box."""
    @property
    def dt(self) -> float | None:
        """Sampling time (coefficients in ``z``), or None."""
    @property
    def relative_degree(self) -> int:
        """The relative degree, the same for every member."""
    def terms(
        self,
    ) -> tuple[list[npt.NDArray[np.float64]], list[npt.NDArray[np.float64]]]:
        """The affine terms: ``(num, den)``, each a list of ``m + 1`` descending arrays."""
    def member(self, theta: npt.ArrayLike) -> TransferFunction:
        """The member plant at the parameter values ``theta``."""
    def high_frequency_gain(self) -> tuple[float, float]:
        """``(min, max)`` over the box of the high-frequency gain ``lead N / lead D``."""
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def _robust_stability(
    family: AffineFamily,
    Q: SystemLike | None,
    C: SystemLike | None = None,
    nominal: SystemLike | None = None,
    rtol: float = 1e-6,
) -> dict[str, Any]:
    """Core of :func:`dobkit.robust_stability`: the edge-theorem verdict on ``family`` for the
    loop of ``Q`` (and ``nominal`` for a Q that is not a QFilter) and the controller ``C``;
    a dict with ``stable``, ``centre_stable``, ``margin``, ``omega``, ``critical``, ``worst``,
    ``edges``.
    """

def _stable_cutoffs(
    plant: SystemLike,
    plants: AffineFamily | Sequence[SystemLike],
    cutoffs: npt.ArrayLike,
    controller: SystemLike | None = None,
    rtol: float = 1e-6,
    *,
    integrators: int,
    relative_degree: int | None,
    prototype: Any,
    unstable_zeros: Any,
    delay: int,
) -> list[tuple[float, float]]:
    """Core of :func:`dobkit.stable_cutoffs`: ``plants`` an :class:`AffineFamily` or a list of
    systems; the design keywords are :func:`design_q`'s.
    """

def _fast_polynomial(
    Q: SystemLike,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    float,
    list[tuple[float, float]],
    tuple[float, float] | None,
]:
    """Core of :func:`dobkit.fast_polynomial`: ``(base, N_q, w0, stable_ratios, limits)`` with
    ``p_f = base + gamma N_q`` (descending, in ``sigma = s / w0``).
    """

def _frd_check(omega: npt.NDArray[np.float64], h: npt.NDArray[np.complex128]) -> None:
    """Checks frequency data as :class:`dobkit.FrequencyData` does: at least 2 positive, strictly
    increasing frequencies, finite values (errors name the index).
    """

def _frd_loop(
    omega: npt.NDArray[np.float64],
    h: npt.NDArray[np.complex128],
    Q: SystemLike | None,
    C: SystemLike | None = None,
    nominal: SystemLike | None = None,
) -> dict[str, npt.NDArray[np.complex128]]:
    """Core of :func:`dobkit.frd_loop`: ``Q``, ``1 - Q`` (models) and ``S``, ``T``, ``L`` per
    measurement on the data frequencies, with the measured true plant ``h`` (one row per
    measurement).
    """

def _nyquist(
    omega: npt.NDArray[np.float64],
    h: npt.NDArray[np.complex128],
    Q: SystemLike | None,
    C: SystemLike | None,
    nominal: SystemLike | None,
    plant_unstable: int,
    plant_integrators: int | None,
) -> list[tuple[bool, int, int, int, int, bool]]:
    """Core of :func:`dobkit.nyquist_stability`: per measurement ``(stable, Z, P, integrators,
    encirclements, pole_at_zero)``.
    """

def _uncertainty(
    omega: npt.NDArray[np.float64], h: npt.NDArray[np.complex128], nominal: SystemLike
) -> npt.NDArray[np.float64]:
    """Core of :func:`dobkit.multiplicative_uncertainty`: ``|P / P_n - 1|`` per measurement."""

def _fit_weight(
    omega: npt.NDArray[np.float64], bound: npt.NDArray[np.float64], order: int
) -> tuple[TransferFunction, int]:
    """Core of :func:`dobkit.fit_weight`: ``(W, order)`` bounding ``bound`` at ``omega``."""

def _frd_summary(
    omega: npt.NDArray[np.float64],
    h: npt.NDArray[np.complex128],
    Q: SystemLike | None,
    C: SystemLike | None,
    nominal: SystemLike | None,
    pn: SystemLike,
) -> dict[str, npt.NDArray[np.float64]]:
    """Core of :func:`dobkit.frd_analysis`: per measurement the peaks of ``|S|``, ``|T|`` and
    ``|Delta T_n|`` on the data (``Delta = P / pn - 1``) with their frequencies, shape
    ``(n, 2)`` each, and the envelope ``max_k |Delta_k|``.
    """

def _data_margins(
    omega: npt.NDArray[np.float64], l: npt.NDArray[np.complex128]
) -> tuple[float, float, float, float, float, float, float, float]:
    """Core of :func:`dobkit.margins` on data: the eight margin numbers of a loop gain sampled
    as ``l`` on ``omega`` (crossovers interpolated between samples).
    """

def _optimal_q(
    plant: SystemLike,
    integrators: int,
    relative_degree: int | None,
    order: int | None,
    unstable_zeros: str | npt.ArrayLike,
    delay: int,
    objective: str,
    at: list[float],
    rejection: list[tuple[float, float]],
    roll_off: list[tuple[float, float]],
    q_peak: float | None,
    one_minus_peak: float | None,
    weight: SystemLike | None,
    noise: list[tuple[float, float]],
    slowest_pole: float | None,
    grid: int,
    max_iter: int,
) -> tuple[QFilter, dict[str, Any]]:
    """The optimal-Q design; :func:`dobkit.optimal_q` is the documented entry point.

    Returns ``(QFilter, report dict)``.
    """

def _q_with_denominator(
    plant: SystemLike,
    integrators: int,
    relative_degree: int | None,
    unstable_zeros: str | npt.ArrayLike,
    delay: int,
    f: npt.ArrayLike,
) -> QFilter:
    """The Q of the given structure with the denominator ``f`` (ascending, in ``s`` or
    ``delta = (z - 1)/dt``, ``f[0] = 1``): how an optimised Q is unpickled.
    """

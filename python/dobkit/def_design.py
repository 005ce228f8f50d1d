"""The DEF design procedure of section 2.4: ``design_def`` and ``DefDesign``.

The numerics (Q design, loop transfer functions, peaks, the feedback form) are Rust calls;
this module assembles them into the design object and its named checks.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

import numpy as np

from dobkit import _core
from dobkit._args import real, real_array
from dobkit._core import QFilter, TransferFunction, design_q, peak_gain
from dobkit._loop_stability import _char, _max_real, _stability_degree
from dobkit.exceptions import InvalidValueError
from dobkit.frd import as_frd, frd_analysis, frd_loop, is_frd, nyquist_stability
from dobkit.interop import as_tf
from dobkit.plotting import bode_plot
from dobkit.robust import PlantFamily, robust_stability

__all__ = ["Check", "DefDesign", "design_def", "stable_cutoffs"]


@dataclass(frozen=True)
class Check:
    """One design check: ``passed`` is ``value`` compared with ``limit`` as ``rule`` says.

    Examples
    --------
    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    >>> check = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C).checks()[0]
    >>> check
    Check(name='rho_q >= rho_p', value=2, limit=2, rule='>=', passed=True, note='')
    """

    name: str
    value: float
    limit: float
    rule: str
    passed: bool
    note: str = ""

    def __str__(self) -> str:
        mark = "pass" if self.passed else "FAIL"
        return f"[{mark}] {self.name}: {self.value:.6g} ({self.rule} {self.limit:.6g}) {self.note}"


def _bound(tf: TransferFunction) -> tuple[str, float]:
    """How ``_max_real`` is named and where stability ends: Re < 0, or |z| < 1."""
    return ("max |pole|", 1.0) if tf.dt is not None else ("max Re pole", 0.0)


class DefDesign:
    """A Disturbance Estimating Filter design: nominal plant, Q and (optionally) a controller.

    Built by :func:`design_def`. Attributes ``Q`` (a :class:`QFilter`), ``plant`` (P_n) and
    ``controller`` (C or None).

    Examples
    --------
    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
    >>> design.is_internally_stable()
    True
    >>> loop = design.closed_loop()
    >>> gain, omega = dobkit.peak_gain(loop["S"])  # the overall sensitivity's peak
    >>> bool(1.0 < gain < 2.0)
    True
    """

    def __init__(self, plant: Any, Q: QFilter, controller: Any = None) -> None:
        self.plant = as_tf(plant)
        self.Q = Q
        self.controller = None if controller is None else as_tf(controller)

    def __repr__(self) -> str:
        return f"DefDesign(Q={self.Q!r}, controller={'None' if self.controller is None else 'C'})"

    def _repr_html_(self) -> str:
        """The design and its checks (section 2.4) as a table, for notebooks."""
        rows = "".join(
            f"<tr><td>{'pass' if c.passed else '<b>FAIL</b>'}</td><td>{html.escape(c.name)}</td>"
            f"<td>{c.value:.6g}</td><td>{html.escape(c.rule)} {c.limit:.6g}</td>"
            f"<td>{html.escape(c.note)}</td></tr>"
            for c in self.checks()
        )
        return (
            f"<p><b>DefDesign</b>: {html.escape(repr(self.Q))}</p>"
            "<table><thead><tr><th></th><th>check</th><th>value</th><th>limit</th>"
            f"<th>note</th></tr></thead><tbody>{rows}</tbody></table>"
        )

    def _true(self, P: Any) -> Any:
        """The true plant of the loop: ``P``, or the nominal with Q's computation delay."""
        if P is not None:
            return P
        return self.Q.nominal if self.Q.delay else self.plant

    def closed_loop(self, P: Any = None) -> dict[str, Any]:
        """Transfer functions of Fig. 2 (Fig. 1 without controller) for the true plant ``P``.

        Eqs. (1)-(3) and (13)-(17) with ``y_m = y + xi`` (so ``H_xiy = -T``; the paper drops
        the sign). Default ``P = P_n`` (``P_n z^-d`` with a computation delay). Returns the
        dict of :func:`~dobkit.dob_loop` with every transfer function made minimal. For
        measured data ``P`` (:func:`dobkit.frd_loop`): the arrays ``"S"``, ``"T"``, ``"L"``
        per measurement on ``"omega"``, with the model's ``"Q"`` and ``"1 - Q"``.

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> loop = design.closed_loop()
        >>> (loop["S"] + loop["T"]).minreal().allclose(dobkit.tf([1.0], [1.0]))  # S + T = 1
        True
        >>> heavier = design.closed_loop(dobkit.tf([1.0], [3.0, 0.0, 0.0]))  # a true plant
        >>> bool(np.all(np.roots(heavier["char_poly"][::-1]).real < 0))
        True
        """
        if P is not None and is_frd(P):
            f = frd_loop(P, self.Q, self.controller)
            return {
                "omega": f.omega,
                "S": f.S,
                "T": f.T,
                "L": f.L,
                "Q": f.Q,
                "1 - Q": f.one_minus_q,
            }
        loop = _core.dob_loop(self._true(P), self.Q, self.controller)
        return {k: (v.minreal() if isinstance(v, TransferFunction) else v) for k, v in loop.items()}

    def is_internally_stable(self, P: Any = None) -> bool:
        """Stability of the whole loop from its characteristic polynomial (not one TF).

        A sampled design (discrete Q) needs a discrete ``P``, e.g. ``c2d(P, Ts)``; with a
        computation delay in the design, an explicit ``P`` (and every plant given to
        :meth:`robust_stability`) must include it, ``P z^-d``: only the default does. Measured
        data ``P`` get Nyquist's verdict on every measurement (:func:`dobkit.nyquist_stability`,
        a stable plant with its integrators read off the data).

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> design.is_internally_stable()
        True
        >>> design.is_internally_stable(dobkit.tf([1.0], [20.0, 0.0, 0.0]))  # ten times the mass
        False
        """
        if P is not None and is_frd(P):
            verdicts = nyquist_stability(
                P,
                self.Q,
                self.controller,
                unstable_poles=self._rhp_poles(),
                integrators=self._integrators(),
            )
            return all(v.stable for v in verdicts)
        return _char(_core.dob_loop(self._true(P), self.Q, self.controller)).is_stable()

    def _rhp_poles(self) -> int:
        """The nominal plant's poles in the open right half plane (what data cannot tell)."""
        poles = self.plant.poles()
        return int(np.sum(poles.real > 0)) if self.plant.dt is None else 0

    def _integrators(self) -> int:
        """The nominal plant's poles at ``s = 0``, taken as the measured plant's."""
        den = np.trim_zeros(np.asarray(self.plant.den, dtype=float), "f")
        return int(den.size - np.trim_zeros(den, "b").size)

    def feedback_form(self) -> tuple[TransferFunction, TransferFunction]:
        """``(K, prefilter)`` of Fig. 4: eqs. (26) and (30) for the paper's examples.

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> K, prefilter = design.feedback_form()  # Fig. 4
        >>> K.is_proper(), prefilter.is_proper()
        (True, True)
        """
        return _core.feedback_form(self.Q)

    def checks(
        self, *, max_q_peak: float = 2.0, max_s_peak: float = 2.0, min_separation: float = 2.0
    ) -> list[Check]:
        """The checks of section 2.4 as named :class:`Check` objects.

        Parameters
        ----------
        max_q_peak, max_s_peak : float
            Limits for ``||Q||inf`` / ``||T||inf`` and ``||1 - Q||inf`` / ``||S||inf``
            (default 2, i.e. 6 dB).
        min_separation : float
            With a controller, the factor by which the peak frequencies of ``1 - Q`` and
            ``S_c`` (and of ``Q`` and ``T_c``) must differ (section 2.2: they should not
            coincide).

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> [c.name for c in design.checks()][:3]
        ['rho_q >= rho_p', 'Q stable (max Re pole)', 'Q P_n^-1 proper (relative degree)']
        >>> all(c.passed for c in design.checks())
        True
        """
        Q, P = self.Q, self.plant
        rho_p = P.relative_degree or 0
        rho_q = Q.relative_degree or 0
        out = [Check("rho_q >= rho_p", rho_q, rho_p, ">=", rho_q >= rho_p)]
        # Q's poles as designed (exact), not roots recomputed off its denominator
        label, edge = _bound(Q)
        poles = Q.design_poles
        q_re = float(np.max(np.abs(poles) if Q.dt is not None else poles.real))
        out.append(Check(f"Q stable ({label})", q_re, edge, "<", q_re < edge))
        K = Q.QPn_inv(P)
        out.append(
            Check(
                "Q P_n^-1 proper (relative degree)", K.relative_degree or 0, 0, ">=", K.is_proper()
            )
        )
        out.append(Check(f"Q P_n^-1 stable ({label})", _max_real(K), edge, "<", K.is_stable()))
        S = Q.one_minus_q()
        exact_zeros = S.zeros_at_dc
        out.append(
            Check(
                "exact integrators of 1/(1 - Q)",
                exact_zeros,
                Q.integrators,
                "==",
                exact_zeros == Q.integrators,
                "zeros of 1 - Q at s = 0 (eq. 19)" if Q.dt is None else "zeros of 1 - Q at z = 1",
            )
        )
        q_peak, q_w = peak_gain(Q)
        s_peak, s_w = peak_gain(S)
        out.append(
            Check(
                "||Q||inf",
                q_peak,
                max_q_peak,
                "<=",
                q_peak <= max_q_peak,
                f"at omega = {q_w:.4g} rad/s",
            )
        )
        out.append(
            Check(
                "||1 - Q||inf",
                s_peak,
                max_s_peak,
                "<=",
                s_peak <= max_s_peak,
                f"at omega = {s_w:.4g} rad/s",
            )
        )
        if self.controller is not None:
            C = self.controller
            loop = self.closed_loop()
            cp = _char(loop)
            out.append(
                Check(
                    "internal stability (max {} root of the loop)".format(
                        "Re" if cp.dt is None else "|z|"
                    ),
                    _max_real(cp),
                    _bound(cp)[1],
                    "<",
                    cp.is_stable(),
                )
            )
            so, so_w = peak_gain(loop["S"])
            to, to_w = peak_gain(loop["T"])
            out.append(
                Check(
                    "||S||inf (overall)",
                    so,
                    max_s_peak,
                    "<=",
                    so <= max_s_peak,
                    f"at omega = {so_w:.4g} rad/s",
                )
            )
            out.append(
                Check(
                    "||T||inf (overall)",
                    to,
                    max_q_peak,
                    "<=",
                    to <= max_q_peak,
                    f"at omega = {to_w:.4g} rad/s",
                )
            )
            Sc = (1 + P * C) ** -1
            Tc = (P * C * Sc).minreal()
            _, sc_w = peak_gain(Sc.minreal())
            _, tc_w = peak_gain(Tc)
            for label, a, b in (("1 - Q vs S_c", s_w, sc_w), ("Q vs T_c", q_w, tc_w)):
                finite = [w for w in (a, b) if np.isfinite(w) and w > 0]
                ratio = max(finite) / min(finite) if len(finite) == 2 else np.inf
                out.append(
                    Check(
                        f"peak separation {label}",
                        ratio,
                        min_separation,
                        ">=",
                        ratio >= min_separation,
                        "ratio of the peak frequencies",
                    )
                )
        return out

    def loop_margin(self, P: Any = None) -> float:
        """Stability margin of the loop with true plant ``P``.

        ``-max Re`` of the roots of its characteristic polynomial, or for a sampled loop
        ``1 - max |z|`` (positive when internally stable).

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> margin = design.loop_margin()  # -max Re of the loop's roots
        >>> bool(margin > 0), bool(design.loop_margin(dobkit.tf([1.0], [2.0, 0.1, 0.0])) > 0)
        (True, True)
        """
        return _stability_degree(_core.dob_loop(self._true(P), self.Q, self.controller))

    def robust_stability(
        self,
        *,
        W: Any = None,
        plants: Any = None,
        parameters: dict[str, Any] | None = None,
        grid: int = 9,
        rtol: float = 1e-6,
    ) -> list[Check]:
        """Section 2.4, step 6: robust stability against model error.

        Parameters
        ----------
        W : system, optional
            Multiplicative uncertainty weight, ``P = P_n (1 + Delta W)`` with
            ``||Delta||inf <= 1``: small-gain test ``||W T||inf < 1`` with the overall ``T``
            (``Q`` without a controller).
        plants : PlantFamily, list of systems, or callable
            The true plants. A :class:`dobkit.PlantFamily` gets :func:`dobkit.robust_stability`:
            for interval and affine families a proof (edge theorem), whose check value is the
            stability margin (the box scaling that destabilises, > 1 passes). A list is
            checked member by member (the value is the worst loop margin ``-max Re``). A
            function of keyword parameters on the box ``parameters`` (``name -> (low, high)``)
            is :meth:`dobkit.PlantFamily.function` with ``grid`` points per parameter.
        rtol : float
            Relative tolerance of the family margin.

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> (check,) = design.robust_stability(W=dobkit.tf([0.3], [1.0]))  # 30 % model error
        >>> check.name, check.passed
        ('small gain ||W T||inf', True)
        """
        out: list[Check] = []
        if W is not None:
            T = self.closed_loop()["T"] if self.controller is not None else self.Q
            peak, w = peak_gain((as_tf(W) * T).minreal())
            out.append(
                Check(
                    "small gain ||W T||inf", peak, 1.0, "<", peak < 1.0, f"at omega = {w:.4g} rad/s"
                )
            )
        if plants is None:
            return out

        if is_frd(plants) or (
            isinstance(plants, list) and plants and all(is_frd(p) for p in plants)
        ):
            return out + self._frd_checks(plants)
        if callable(plants) and not isinstance(plants, PlantFamily):
            if not parameters:
                raise TypeError("a plant family given as a function needs parameters=")
            plants = PlantFamily.function(plants, grid=grid, **parameters)
        if isinstance(plants, PlantFamily):
            v = robust_stability(plants, self.Q, self.controller, rtol=rtol)
            worst = ", ".join(f"{k} = {x:.6g}" for k, x in v.worst.items())
            if v.certified:
                at = "DC" if v.omega == 0 else f"omega = {v.omega:.6g} rad/s"
                out.append(
                    Check(
                        "robust stability over the plant family (margin: box scaling)",
                        v.margin,
                        1.0,
                        ">",
                        v.stable,
                        f"{v.method}; worst member {worst}, boundary at {at}",
                    )
                )
            else:
                out.append(
                    Check(
                        "robust stability over the plant family (worst loop margin)",
                        v.loop_margin,
                        0.0,
                        ">",
                        v.stable,
                        f"{v.method}; worst member {worst}",
                    )
                )
            return out
        family = [({"index": i}, p) for i, p in enumerate(plants)]
        if not family:
            raise InvalidValueError("robust_stability: the plant family is empty")
        margins = [(self.loop_margin(p), label) for label, p in family]
        worst_m, where = min(margins, key=lambda m: m[0])
        out.append(
            Check(
                "robust stability over the plant list (worst loop margin)",
                worst_m,
                0.0,
                ">",
                worst_m > 0,
                f"worst plant {where}, {len(family)} plants",
            )
        )
        return out

    def _frd_checks(self, plants: Any) -> list[Check]:
        """Section 2.4 on measured data: Nyquist per measurement and ``|Delta T| < 1``."""
        data = as_frd(plants)
        verdicts = nyquist_stability(
            data,
            self.Q,
            self.controller,
            unstable_poles=self._rhp_poles(),
            integrators=self._integrators(),
        )
        bad = [k for k, v in enumerate(verdicts) if not v.stable]
        out = [
            Check(
                "Nyquist stability with the measured plant",
                float(len(bad)),
                0.0,
                "==",
                not bad,
                f"unstable measurements {bad}" if bad else f"{len(verdicts)} measurements",
            )
        ]
        a = frd_analysis(data, self.Q, self.controller, nominal=self.plant)
        k = int(np.argmax(a.robust[:, 0]))
        worst, at = float(a.robust[k, 0]), float(a.robust[k, 1])
        out.append(
            Check(
                "robust stability on the data max |Delta T|",
                worst,
                1.0,
                "<",
                worst < 1.0,
                f"measurement {k} at omega = {at:.4g} rad/s",
            )
        )
        return out

    def report(self) -> str:
        """The checks as a Markdown list.

        Examples
        --------
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> print(design.report().splitlines()[2])
        - [pass] rho_q >= rho_p: 2 (>= 2)
        """
        lines = [f"DEF design: {self.Q!r}", ""]
        lines += [f"- {c}" for c in self.checks()]
        return "\n".join(lines)

    def plot(self, omega: Any = None) -> Any:
        """Bode magnitude of Q, 1 - Q and, with a controller, the overall S and T.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> P_n = dobkit.tf([1.0], [2.0, 0.0, 0.0])
        >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
        >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
        >>> fig = design.plot()
        >>> fig.axes[0].get_legend_handles_labels()[1][:2]
        ['Q', '1 - Q']
        """
        systems: dict[str, Any] = {"Q": self.Q, "1 - Q": self.Q.one_minus_q()}
        if self.controller is not None:
            loop = self.closed_loop()
            systems.update({"S (overall)": loop["S"], "T (overall)": loop["T"]})
        return bode_plot(
            systems, omega, phase=False, mark_peaks=True, title="DEF design (section 2.4)"
        )


def design_def(
    plant: Any,
    *,
    cutoff: float | None = None,
    integrators: int = 1,
    relative_degree: int | None = None,
    prototype: Any = "binomial",
    unstable_zeros: Any = "auto",
    controller: Any = None,
    delay: int = 0,
) -> DefDesign:
    """The design procedure of section 2.4: Q by :func:`dobkit.design_q`, plus the checks.

    Parameters are those of :func:`dobkit.design_q`; ``controller`` is the feedback
    controller C of Fig. 2 (needed for the overall sensitivities and the separation checks).
    A discrete ``plant`` (the ZOH image) gives the sampled design, ``delay`` its computation
    delay in samples; the loop checks then run in z (docs/digital.md).

    Examples
    --------
    >>> P_n = dobkit.tf([1], [2.0, 0, 0])
    >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    >>> design = dobkit.design_def(P_n, cutoff=100.0, integrators=2, controller=C)
    >>> design.Q
    QFilter(order=3, relative_degree=2, integrators=2, n_u=0, prototype="binomial", cutoff=100.0)
    >>> failed = [c.name for c in design.checks() if not c.passed]
    >>> failed
    []
    """
    Q = design_q(
        plant,
        cutoff=cutoff,
        integrators=integrators,
        relative_degree=relative_degree,
        prototype=prototype,
        unstable_zeros=unstable_zeros,
        delay=delay,
    )
    return DefDesign(plant, Q, controller)


def stable_cutoffs(
    plant: Any,
    plants: Any,
    cutoffs: Any,
    *,
    controller: Any = None,
    rtol: float = 1e-6,
    **design: Any,
) -> list[tuple[float, float]]:
    """The intervals of Q cutoff that keep every plant of ``plants`` stable (section 2.4).

    Each cutoff is designed with :func:`design_def` on the nominal ``plant`` (``design`` are
    its keyword arguments: ``integrators``, ``relative_degree``, ``prototype``,
    ``unstable_zeros``, ``delay``) and checked for every true plant: a
    :class:`dobkit.PlantFamily` by the edge theorem (a proof), a list member by member.
    ``cutoffs`` (sorted) only seeds the search: every change of verdict between neighbours is
    bisected until the stable and the unstable cutoff are within ``rtol`` relative.

    Returns
    -------
    list of (float, float)
        The stable intervals ``(low, high)``; each end is a located boundary (its stable side),
        or the grid's end where the interval reaches it.

    Examples
    --------
    The DO-DAT example: the DOB with ``Q = 1/(s/w + 1)`` on ``P_n = (s^2 + s + 5)/(s + 1)^3``
    and ``C = 1/(s + 1)`` loses stability for ``beta < 0`` once the cutoff is high enough.

    >>> import numpy as np, dobkit
    >>> Pn = dobkit.tf([1, 1, 5], [1, 3, 3, 1])
    >>> F = dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=[1, 3, 3, 1])
    >>> C = dobkit.tf([1], [1, 1])
    >>> out = dobkit.stable_cutoffs(Pn, F, np.logspace(-1, 2, 13), controller=C)
    >>> [(round(a, 4), round(b, 4)) for a, b in out]
    [(1.5956, 4.8577)]
    """
    grid = np.sort(real_array(cutoffs, "cutoffs").ravel())
    if grid.size == 0:
        raise InvalidValueError("stable_cutoffs: cutoffs is empty")
    unknown = set(design) - {
        "integrators",
        "relative_degree",
        "prototype",
        "unstable_zeros",
        "delay",
    }
    if unknown:
        raise TypeError(f"stable_cutoffs: unexpected design keywords {sorted(unknown)}")
    if isinstance(plants, PlantFamily):
        if plants._core is not None:
            family: Any = plants._core
        else:
            import warnings

            warnings.warn(
                "stable_cutoffs: the family is not affine in its parameters; its members are "
                "sampled, not proven",
                stacklevel=2,
            )
            family = [p for _, p in plants.samples()]
    else:
        family = [as_tf(p) for p in plants]
        if not family:
            raise InvalidValueError("stable_cutoffs: the plant list is empty")
    out = _core._stable_cutoffs(
        plant,
        family,
        grid,
        controller,
        real(rtol, "rtol"),
        integrators=design.get("integrators", 1),
        relative_degree=design.get("relative_degree"),
        prototype=design.get("prototype", "binomial"),
        unstable_zeros=design.get("unstable_zeros", "auto"),
        delay=design.get("delay", 0),
    )
    return [(float(a), float(b)) for a, b in out]

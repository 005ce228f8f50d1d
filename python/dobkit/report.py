"""The main job: ``python -m dobkit report`` runs the paper's examples end to end.

Each capability contributes one section function ``(out_dir) -> Section``; :data:`SECTIONS`
lists them in paper order. The report folder holds ``report.md`` and the PNG figures.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import dobkit
from dobkit import TransferFunction

__all__ = [
    "Section",
    "SECTIONS",
    "run",
    "feedback_form_section",
    "peak_gain_section",
    "state_space_section",
    "def_design_section",
    "uido_section",
    "time_domain_section",
    "robot_section",
]

#: Time constants swept by the report, the whole scale range of docs/numerics.md.
TAUS = (1e-5, 1e-3, 1e-1, 1.0, 1e2)
#: Moving mass of the paper's examples, kg.
MASS = 2.0


@dataclass
class Section:
    """One section of the report: Markdown body, figure files and terminal summary lines."""

    title: str
    body: str
    figures: list[str] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    ok: bool = True


def _figure(**kw):
    """A figure the report owns (not registered with pyplot, so a caller's backend and open
    figures are left alone) and its one axis."""
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    return fig, fig.subplots()


def _save(fig, path: Path, figures: list[str]) -> None:
    """Writes ``fig`` and closes it (only it) if pyplot knows it."""
    fig.savefig(path, dpi=120)
    figures.append(path.name)
    import matplotlib.pyplot as plt

    if plt.fignum_exists(fig.number if hasattr(fig, "number") else -1):
        plt.close(fig)


def _eq24(tau: float, m: float) -> tuple[TransferFunction, TransferFunction]:
    s = dobkit.tf("s")
    return 1 / (tau * s + 1), 1 / (m * s)


def _eq29(tau: float, m: float) -> tuple[TransferFunction, TransferFunction]:
    s = dobkit.tf("s")
    ts = tau * s
    return (2 * ts + 1) / (ts**3 + 2 * ts**2 + 2 * ts + 1), 1 / (m * s**2)


def _feedback_block(Q: TransferFunction, Pn: TransferFunction) -> TransferFunction:
    """(1 - Q)^-1 Q Pn^-1 of Fig. 4, by plain algebra and an explicit minreal."""
    return ((1 - Q) ** -1 * Q * Pn**-1).minreal()


def feedback_form_section(out_dir: Path) -> Section:
    """Eqs. (24)-(30): the DOB of a moving mass in feedback form, over tau = 1e-5 .. 1e2."""
    m = MASS
    rows = []
    worst = 0.0
    for tau in TAUS:
        Q1, Pn1 = _eq24(tau, m)
        K1 = _feedback_block(Q1, Pn1)
        e26 = K1.coefficient_error(dobkit.tf([m / tau], [1.0]))
        H = (Pn1**-1 * Q1 * (1 - Q1) ** -1 * Pn1).feedback().minreal()  # eq. (27), P = P_n
        e27 = H.coefficient_error(Q1)
        Q2, Pn2 = _eq29(tau, m)
        K2 = _feedback_block(Q2, Pn2)
        e30 = K2.coefficient_error(dobkit.tf([2 * m * tau, m], [tau**3, 2 * tau**2]))
        worst = max(worst, e26, e27, e30)
        rows.append(
            f"| {tau:g} | {K1.num[0] / K1.den[0]:.6g} | {m / tau:.6g} | {e26:.1e} | {e27:.1e} "
            f"| {e30:.1e} | {K2.relative_degree} |"
        )
    ok = worst <= 1e-12

    figures = []
    try:
        from dobkit.plotting import bode_plot

        tau = 1e-3
        Q1, Pn1 = _eq24(tau, m)
        Q2, Pn2 = _eq29(tau, m)
        fig = bode_plot(
            {
                "Q, eq. (24)": Q1,
                "1 - Q, eq. (24)": 1 - Q1,
                "Q, eq. (29)": Q2,
                "1 - Q, eq. (29)": 1 - Q2,
            },
            title=f"DOB filters of section 2.5, tau = {tau:g} s",
        )
        _save(fig, out_dir / "bode_eq24_eq29.png", figures)
        fig = bode_plot(
            {
                "(1-Q)^-1 Q Pn^-1, eq. (26)": _feedback_block(Q1, Pn1),
                "(1-Q)^-1 Q Pn^-1, eq. (30)": _feedback_block(Q2, Pn2),
            },
            title=f"Feedback-form controllers (Fig. 4), m = {m:g} kg, tau = {tau:g} s",
        )
        _save(fig, out_dir / "bode_eq26_eq30.png", figures)
    except ImportError:
        pass

    header = (
        "| tau [s] | eq. 26 gain | m/tau | eq. 26 rel. error | eq. 27 rel. error "
        "| eq. 30 rel. error | rel. degree of eq. 30 |"
    )
    body = f"""\
A moving mass with velocity output, P_n = 1/(m s) (eq. 23), and the simplest DOB filter
Q = 1/(tau s + 1) (eq. 24); and the position output P_n = 1/(m s^2) (eq. 28) with the
third-order Q of eq. (29). The feedback-form block (1 - Q)^-1 Q P_n^-1 of Fig. 4 is computed
by plain transfer-function algebra followed by one `minreal()` (powers of s cancel exactly,
the rest by a verified gcd), and compared coefficient by coefficient (normalised) with the
paper's closed forms: the static gain m/tau (eq. 26) and the lead-lag
m (2 tau s + 1)/(tau^3 s + 2 tau^2) (eq. 30). Eq. (27): the inner loop of Fig. 4 with P = P_n
is Q itself. m = {m:g} kg.

{header}
| --- | --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Worst relative coefficient error over the sweep: {worst:.1e} (limit 1e-12):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"eqs. 26, 27, 30 over tau = {TAUS[0]:g} .. {TAUS[-1]:g} s: worst relative error "
        f"{worst:.1e} ({'pass' if ok else 'FAIL'})"
    ]
    return Section("Feedback form of the DOB (section 2.5, eqs. 24-30)", body, figures, summary, ok)


def peak_gain_section(out_dir: Path) -> Section:
    """Section 2.4, step 5: ||Q||inf and ||1 - Q||inf of the eq. (24) and eq. (29) filters."""
    rows = []
    spread = 0.0
    for name, make in (("eq. 24", _eq24), ("eq. 29", _eq29)):
        peaks = []
        for tau in TAUS:
            Q, _ = make(tau, MASS)
            pq, wq = dobkit.peak_gain(Q)
            ps, ws = dobkit.peak_gain(1 - Q)
            peaks.append((pq, ps))
            rows.append(
                f"| {name} | {tau:g} | {pq:.15g} | {wq * tau:.6g} | {ps:.15g} | {ws * tau:.6g} |"
            )
        # Q(tau s) depends on tau only through the frequency scale: the peaks must not move.
        ref = peaks[0]
        spread = max(
            spread, *(max(abs(a - ref[0]) / ref[0], abs(b - ref[1]) / ref[1]) for a, b in peaks)
        )
    ok = spread <= 1e-12
    header = "| filter | tau [s] | max abs Q | omega tau | max abs(1 - Q) | omega tau |"
    body = f"""\
The design checks of section 2.4 (step 5) need the exact peaks of Q and 1 - Q. dobkit takes
them from the stationary points of |G(jw)|^2 as a rational function of w^2 and evaluates |G|
there, so narrow peaks cannot be missed and small tau is no problem (`omega tau = inf` means the
supremum is approached as w -> inf). Since Q(s) is a function of tau s, the peak values must be
identical over the sweep and the peak frequencies must scale as 1/tau.

{header}
| --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Largest relative spread of the peak values over tau = {TAUS[0]:g} .. {TAUS[-1]:g} s:
{spread:.1e} (limit 1e-12): **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"peak gains of Q, 1 - Q (eqs. 24, 29): scale spread {spread:.1e} "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("Peak gains of Q and 1 - Q (section 2.4, step 5)", body, [], summary, ok)


def state_space_section(out_dir: Path) -> Section:
    """Eqs. (34)-(38) realisation of the eq. (29) Q and its exact ZOH discretisation."""
    rows = []
    worst_dc = 0.0
    worst_rt = 0.0
    for tau in TAUS:
        Q, _ = _eq29(tau, MASS)
        S = Q.to_ss("observer")  # eqs. (34)-(38)
        worst_rt = max(worst_rt, S.to_tf().coefficient_error(Q))
        for ratio in (0.01, 0.1, 1.0):
            Qd = dobkit.c2d(S, ratio * tau, "zoh")
            err = abs(Qd.dcgain() - 1.0)
            worst_dc = max(worst_dc, err)
            rows.append(f"| {tau:g} | {ratio * tau:g} | {S.nstates} | {err:.1e} |")
    ok = worst_dc <= 1e-12 and worst_rt <= 1e-15
    body = f"""\
Q of eq. (29) realised in the observer canonical form of eqs. (34)-(38) (`to_ss("observer")`),
read back exactly (worst coefficient error of the round trip {worst_rt:.1e}), and discretised by
exact zero-order hold (matrix exponential of the augmented [A B; 0 0] Ts, balanced). The
discrete DC gain C (I - Phi)^-1 Gamma must stay 1: a z-polynomial of the same filter loses it.

| tau [s] | Ts [s] | states | abs(DC gain - 1) |
| --- | --- | --- | --- |
{chr(10).join(rows)}

Worst: {worst_dc:.1e} (limit 1e-12): **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"eq. (29) Q in observer form, ZOH over Ts/tau = 0.01 .. 1: DC gain error {worst_dc:.1e} "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("State space and exact discretisation (eqs. 34-38)", body, [], summary, ok)


def _fmt(values) -> str:
    return "[" + ", ".join(f"{float(x):.6g}" for x in values) + "]"


def def_design_section(out_dir: Path) -> Section:
    """Section 2.4: Q design (eqs. 18, 21, 22) and checks for three plants (one NMP)."""
    s = dobkit.tf("s")
    m = MASS
    cases = [
        ("moving mass 1/(m s), Q of eq. 24", 1 / (m * s), dict(cutoff=1e3), 500.0 * (1 + 20 / s)),
        (
            "positioning stage 1/(m s^2), Q of eq. 29",
            1 / (m * s**2),
            dict(cutoff=1e3, integrators=2, prototype="butterworth"),
            2e4 * (s / 20 + 1) / (s / 2000 + 1),
        ),
        (
            "non-minimum-phase (1 - s)/((s + 1)(s + 2))",
            dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0]),
            dict(cutoff=0.3, integrators=1),
            dobkit.tf([0.3, 0.2], [1.0, 0.0]),
        ),
    ]
    blocks = []
    ok = True
    summary = []
    figures = []
    for title, plant, kw, controller in cases:
        D = dobkit.design_def(plant, controller=controller, **kw)
        Q = D.Q
        checks = D.checks()
        structural = [c for c in checks if not c.name.startswith(("||", "peak separation"))]
        ok &= all(c.passed for c in structural)
        lines = [
            f"### {title}",
            "",
            f"`{Q!r}`: f = {_fmt(Q.f)}, g = {_fmt(Q.g)}, N_u = {_fmt(Q.N_u)} (descending)",
            "",
        ]
        lines += [f"- {c}" for c in checks]
        blocks.append("\n".join(lines))
        n_fail = sum(not c.passed for c in checks)
        summary.append(
            f"{title}: n_q = {Q.order}, {len(checks) - n_fail}/{len(checks)} checks pass"
        )
    try:
        title, plant, kw, controller = cases[2]
        fig = dobkit.design_def(plant, controller=controller, **kw).plot()
        _save(fig, out_dir / "def_nonminimum_phase.png", figures)
    except ImportError:
        pass
    body = (
        "The design procedure of section 2.4 on built-in examples: `design_def` designs Q "
        "(eq. 22 order, eq. 21 numerator with the plant's unstable zeros in N_u) and reports "
        "the named checks. Structural checks (relative degree, stability of Q and Q P_n^-1, "
        "exact integrators, internal stability) must pass; the peak and separation checks are "
        "design feedback against the default 6 dB limits (a non-minimum-phase plant pays for "
        "its RHP zero in peaking, the waterbed of section 2.2).\n\n"
        + "\n\n".join(blocks)
        + f"\n\nStructural checks: **{'pass' if ok else 'FAIL'}**.\n"
    )
    return Section("DEF design procedure (section 2.4, eqs. 18-22)", body, figures, summary, ok)


def uido_section(out_dir: Path) -> Section:
    """Section 3: the UIDO of 1/(m s^2) and its exact equivalence with a DEF (eqs. 59-61)."""
    m = MASS
    plant = dobkit.tf([1.0], [m, 0.0, 0.0])
    rows = []
    worst_eq, worst_def, worst_l = 0.0, 0.0, 0.0
    for k in (1, 2, 3):
        for w in (1.0, 1e2, 1e4, 1e5):
            U = dobkit.Uido(plant, disturbance=k, bandwidth=w)
            Qb = dobkit.design_q(plant, cutoff=w, integrators=k, rel_degree=3)
            e_eq = U.Q.coefficient_error(Qb)
            e_def = U.to_def().coefficient_error(U.Q)
            worst_eq, worst_def = max(worst_eq, e_eq), max(worst_def, e_def)
            if k == 1:  # L = [3 w^2, 3 w, m w^3] (eq. 51 by hand)
                want = [3 * w * w, 3 * w, m * w**3]
                worst_l = max(
                    worst_l, max(abs(a - b) / b for a, b in zip(U.L.ravel(), want, strict=True))
                )
            rows.append(
                f"| {k} | {w:g} | {U.Q.relative_degree} | {Qb.order} | {e_eq:.1e} | {e_def:.1e} |"
            )
    w0 = 3.0
    Us = dobkit.Uido(plant, disturbance=[1.0, 0.0, w0**2], bandwidth=20.0)
    sin_err = abs(Us.one_minus_q()(1j * w0))
    ok = max(worst_eq, worst_def, worst_l) <= 1e-12 and sin_err <= 1e-12
    header = "| k | bandwidth [rad/s] | rel. degree of Q_UIDO | n_q | vs binomial eq. 18 | to_def |"
    body = f"""\
Johnson's observer for P_n = 1/(m s^2) with generators 1/s^k, all n_p + k observer poles at
-bandwidth. L solves the Bezout form of eq. (51); Q_UIDO = -H_ud (eq. 59) is compared with the
binomial Q of eq. (18) with n_q = n_p + k and rho_q = rho_p + 1 (section 3.3), and `to_def()`
(eqs. 60-61) with Q_UIDO. For k = 1 the gain has the closed form L = [3 w^2, 3 w, m w^3]:
worst relative error {worst_l:.1e}. A sinusoidal generator s^2 + w0^2 (eq. 62) gives
|1 - Q(j w0)| = {sin_err:.1e} at w0 = {w0:g} rad/s.

{header}
| --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Worst coefficient error {max(worst_eq, worst_def):.1e} (limit 1e-12):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"UIDO = DEF (eqs. 59-61), k = 1..3, bandwidth 1 .. 1e5: worst "
        f"{max(worst_eq, worst_def, worst_l):.1e} ({'pass' if ok else 'FAIL'})"
    ]
    return Section("UIDO and its equivalence with the DEF (section 3)", body, [], summary, ok)


def robot_section(out_dir: Path) -> Section:
    """Section 4: the DOB tracking controller of a two-link arm and its passivity equivalent."""
    from dobkit.robots import (
        ComputedTorqueController,
        DobTrackingController,
        SerialChain,
        Sinusoid,
        Trajectory,
        TwoLinkArm,
        equivalent_passivity,
        simulate,
    )

    true = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
    model = TwoLinkArm(m=(1.1, 0.9), l=(0.6, 0.45), lc=(0.28, 0.22), inertia=(0.05, 0.02))
    traj = Sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0), phi=(0.0, 0.5))
    dt = 1e-3
    friction = dict(coulomb=(0.5, 0.3), viscous=(0.2, 0.1))
    rows = []
    results = {}
    for label, tau, mdl in (
        ("DOB, tau = 10/20 ms, model feedforward", (0.01, 0.02), model),
        ("DOB, tau = 10/20 ms, no feedforward (Remark, 4.4)", (0.01, 0.02), None),
        ("slow DOB, tau = 2 s (almost no rejection)", (2.0, 2.0), model),
    ):
        ctl = DobTrackingController(
            mbar=(0.5, 0.1), tau=tau, zeta=0.9, lam=(20.0, 25.0), trajectory=traj, model=mdl, dt=dt
        )
        run = simulate(true, ctl, t_final=4.0, dt=dt, **friction)
        rms = float(np.sqrt(np.mean(run["e"][:, 1000:] ** 2)))
        results[label] = run
        rows.append(f"| {label} | {rms:.3e} | {float(np.abs(run['tau']).max()):.3g} |")
    ct = ComputedTorqueController(zeta=0.9, lam=(20.0, 25.0), trajectory=traj, model=model)
    ct_run = simulate(true, ct, t_final=4.0, dt=dt, **friction)
    ct_rms = float(np.sqrt(np.mean(ct_run["e"][:, 1000:] ** 2)))
    results["computed torque, same model, no DOB"] = ct_run
    rows.append(
        f"| computed torque, same model, no DOB | {ct_rms:.3e} | "
        f"{float(np.abs(ct_run['tau']).max()):.3g} |"
    )
    dob_rms = float(
        np.sqrt(np.mean(results["DOB, tau = 10/20 ms, model feedforward"]["e"][:, 1000:] ** 2))
    )

    # a 7-DOF chain: 20 % mass and inertia error, Coulomb + viscous friction on every joint
    def chain(scale: float) -> SerialChain:
        axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
        mass = np.linspace(3.0, 0.6, 7) * scale
        return SerialChain(
            np.tile([0.0, 0.0, 0.2], (7, 1)), np.tile(np.eye(3), (7, 1, 1)), axes, mass,
            np.tile([0.02, 0.0, 0.1], (7, 1)),
            np.array([np.diag([0.04, 0.035, 0.02]) * mi for mi in mass]),
        )  # fmt: skip

    true7, model7 = chain(1.0), chain(0.8)
    traj7 = Trajectory.sinusoid(c=np.linspace(-0.3, 0.3, 7), a=0.3, w=np.linspace(1.0, 2.5, 7))
    fr7 = dict(coulomb=0.3, viscous=0.1)
    runs7 = {
        "DOB (tau = 5 ms)": simulate(true7, DobTrackingController(
            mbar=0.05, tau=0.005, zeta=0.9, lam=15.0, trajectory=traj7, model=model7, dt=dt),
            t_final=4.0, dt=dt, **fr7),
        "computed torque": simulate(true7, ComputedTorqueController(
            zeta=0.9, lam=15.0, trajectory=traj7, model=model7), t_final=4.0, dt=dt, **fr7),
    }  # fmt: skip
    rms7 = {k: float(np.sqrt(np.mean(r["e"][:, 1000:] ** 2))) for k, r in runs7.items()}
    # Section 4.4: equivalence of the torques along a closed-loop run
    ctl = DobTrackingController(
        mbar=(0.5, 0.1),
        tau=(0.01, 0.02),
        zeta=0.9,
        lam=(20.0, 25.0),
        trajectory=traj,
        model=model,
        dt=dt,
    )
    run = results["DOB, tau = 10/20 ms, model feedforward"]
    q0, qd0, _ = traj(0.0)
    ctl.reset(q0, qd0)
    pas = equivalent_passivity(ctl)
    worst = 0.0
    for k in range(run["t"].size):
        q, qd = run["q"][:, k], run["qd"][:, k]
        a, b = ctl.step(k * dt, q, qd), pas.step(k * dt, q, qd)
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0))))
    cut2, cut7 = ct_rms / dob_rms, rms7["computed torque"] / rms7["DOB (tau = 5 ms)"]
    # the sampled loop's fast mode mu = lambda_max(M(q)^-1 K dt) along the motion (stable < 2)
    qs = [traj(t)[0] for t in np.linspace(0.0, 4.0, 201)]

    def mu_max(tau: tuple[float, float]) -> float:
        c = DobTrackingController(mbar=(0.5, 0.1), tau=tau, zeta=0.9, lam=(20.0, 25.0),
                                  trajectory=traj, model=model, dt=dt)  # fmt: skip
        return max(float(c.fast_mode_gain(true, q)) for q in qs)

    mu_used = mu_max((0.01, 0.02))
    tau_min = next(t for t in np.geomspace(dt, 10 * dt, 81) if mu_max((t, t)) < 2.0)
    ok = worst <= 1e-9 and cut2 >= 10 and cut7 >= 10 and mu_used < 2.0
    figures = []
    try:
        fig, ax = _figure(figsize=(7, 3.2))
        for label, r in results.items():
            ax.semilogy(r["t"], np.abs(r["e"][0]) + 1e-12, label=label, lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("|e_1| [rad]")
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        _save(fig, out_dir / "robot_tracking.png", figures)
    except ImportError:
        pass
    body = f"""\
A planar two-link arm (true masses 1.3/0.8 kg) tracks a sinusoid with the DOB controller of
sections 4.1-4.3: P_n = 1/(Mbar s), Q = 1/(tau s + 1) per joint (eq. 67), the feedforward of
eq. (66) from an estimated model with 15-25 % parameter errors, and the tracking law of eq. (71)
(Z = 0.9, Lambda = 20/25 rad/s), against Coulomb + viscous friction (0.5/0.3 N m, 0.2/0.1
N m s). Simulated in Rust: RK4 at 1 kHz with the torque held per step, 4 s.

| controller | RMS tracking error after 1 s [rad] | max abs torque [N m] |
| --- | --- | --- |
{chr(10).join(rows)}

With the same model and tracking law, the DOB cuts computed torque's error {cut2:.0f}x. On a
7-DOF serial chain (`SerialChain`, recursive Newton-Euler / composite rigid bodies, 20 % mass
and inertia error, 0.3 N m Coulomb + 0.1 N m s viscous friction per joint, Lambda = 15 rad/s):
RMS error {rms7["DOB (tau = 5 ms)"]:.3e} rad with the DOB (Mbar = 0.05, tau = 5 ms) against
{rms7["computed torque"]:.3e} rad with computed torque: {cut7:.0f}x (issue target: 10x).

Section 4.4: the passivity controller of eq. (70) built by `equivalent_passivity`
(sampled: K_v = Mbar (1 - e^(-dt/tau))/dt, which is eq. 69's Mbar/tau as dt -> 0, and a
forward-Euler qd_r; the DOB is designed on the ZOH-sampled nominal plant)
gives the same torques along the run: worst relative difference {worst:.1e} (limit 1e-9).
Sampling limit (derived here, not in the paper): over one sample the held torque's `-c qd`
multiplies the velocity error by `I - M(q)^-1 K dt` (K = diag(c)), so the sampled loop needs
`mu = lambda_max(M^-1 K dt) < 2` (`fast_mode_gain`). For the controller above mu <= {mu_used:.2f}
along the motion. With equal tau on both joints mu < 2 needs tau >= {tau_min * 1e3:.1f} ms
(mbar = 0.1 exceeds M_22 = 0.052, and the joints are coupled) although `dt <= tau` allows 1 ms;
mu freezes q, and in simulation the loop is clean only from about mu <= 1.75.
Checks (equivalence to 1e-9, DOB 10x below computed torque on both robots, mu < 2):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"robots: DOB = passivity to {worst:.1e}; DOB vs computed torque {cut2:.0f}x (2-link), "
        f"{cut7:.0f}x (7-DOF); sampled fast mode mu <= {mu_used:.2f} < 2 "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("DOB robot tracking control (section 4)", body, figures, summary, ok)


def _time_domain_runs() -> dict[str, object]:
    """The direct-drive examples of the time-domain section (shared with the notebook's story)."""
    from dobkit import signals as sg

    m = MASS
    P = dobkit.tf([1.0], [m, 0.0, 0.0])
    wc, zeta = 40.0, 0.7
    C = dobkit.pid(m * wc**2, 0.0, 2 * zeta * m * wc, tf=1e-3)
    Q = dobkit.design_q(P, cutoff=400.0, integrators=1)
    pd, dob = dobkit.Loop(P, controller=C), dobkit.Loop(P, dob=Q, controller=C)
    out: dict[str, object] = {"P": P, "C": C, "Q": Q, "pd": pd, "dob": dob}
    # Coulomb friction while tracking a 1 Hz sine: the friction part of the error
    t = np.linspace(0.0, 4.0, 40001)
    r, fc = sg.sine(0.02, omega=2 * np.pi), 1.0
    fric = sg.Friction(coulomb=fc)
    errs = {}
    for name, lp in (("pd", pd), ("dob", dob)):
        e = lp.simulate(t, r, fric, method="rk4").e - lp.simulate(t, r).e
        errs[name] = e
    keep = t >= 1.0
    rms = {k: float(np.sqrt(np.mean(v[keep] ** 2))) for k, v in errs.items()}
    k = np.arange(1, 4000, 2)
    amp = 4 * fc / (np.pi * k) / np.sqrt(2)  # RMS of each harmonic of fc sign(sin)
    pred = {
        name: float(np.sqrt(np.sum(np.abs(
            lp.transfer_functions()["H_dy"].frequency_response(2 * np.pi * k) * amp) ** 2)))
        for name, lp in (("pd", pd), ("dob", dob))
    }  # fmt: skip
    out.update(t=t, friction_errors=errs, friction_rms=rms, friction_pred=pred)
    # cogging at constant velocity: a pure tone at w = 2 pi v / period
    v, period, a_cog = 0.02, 4e-3, 0.05
    tc = np.linspace(0.0, 3.0, 30001)
    cog = sg.Cogging(amplitude=a_cog, period=period)
    amps = {}
    for name, lp in (("pd", pd), ("dob", dob)):
        e = lp.simulate(tc, sg.ramp(v), cog, method="rk4").e - lp.simulate(tc, sg.ramp(v)).e
        amps[name] = float(np.max(np.abs(e[tc >= 2.0])))
    w_cog = 2 * np.pi * v / period
    out.update(cogging_amp=amps, w_cog=w_cog, one_minus_q=float(abs(Q.one_minus()(1j * w_cog))))
    # DEF vs UIDO, continuous vs sampled, noise in the command
    U = dobkit.Uido(P, disturbance=1, bandwidth=400.0)
    tu = np.linspace(0.0, 0.5, 50001)
    du = sg.step(2.0, t0=0.2)
    yu = dobkit.Loop(P, dob=U, controller=C).simulate(tu, d=du).y
    yd = dobkit.Loop(P, dob=U.to_def(), controller=C).simulate(tu, d=du).y
    out["uido_def"] = float(np.max(np.abs(yu - yd)) / np.max(np.abs(yd)))
    yc = dob.simulate(tu, d=du).y
    peak = float(np.max(np.abs(yc)))
    out["sampled"] = {
        (ts, how): float(np.max(np.abs(dob.simulate(tu, d=du, Ts=ts, discretization=how).y - yc)))
        / peak
        for ts in (1e-3, 1e-4, 1e-5)
        for how in ("zoh", "tustin")
    }
    xi = sg.noise(1e-6, bandwidth=2e4, seed=7)
    tn = np.linspace(0.0, 1.0, 100001)
    out["noise_u_std"] = {name: float(np.std(lp.simulate(tn, xi=xi).u[tn > 0.2]))
                          for name, lp in (("pd", pd), ("dob", dob))}  # fmt: skip
    return out


def time_domain_section(out_dir: Path) -> Section:
    """The DOB loop of Fig. 2 in time: friction, cogging, UIDO vs DEF, sampled data, noise."""
    res = _time_domain_runs()
    rms, pred = res["friction_rms"], res["friction_pred"]
    measured, predicted = rms["dob"] / rms["pd"], pred["dob"] / pred["pd"]
    cog = res["cogging_amp"]
    cog_ratio, omq = cog["dob"] / cog["pd"], res["one_minus_q"]
    samp, noise = res["sampled"], res["noise_u_std"]
    zoh_vs_tustin = samp[(1e-4, "zoh")] / samp[(1e-4, "tustin")]
    samp_rows = [
        f"  | {ts:g} s | {samp[(ts, 'zoh')]:.2e} | {samp[(ts, 'tustin')]:.2e} |"
        for ts in (1e-3, 1e-4, 1e-5)
    ]
    ok = (
        abs(measured / predicted - 1) < 1e-2
        and abs(cog_ratio / omq - 1) < 2e-2
        and res["uido_def"] < 1e-9
        and samp[(1e-5, "zoh")] < samp[(1e-4, "zoh")] / 7
    )
    figures = []
    try:
        fig, ax = _figure(figsize=(7, 3.2))
        t = res["t"]
        for name, e in res["friction_errors"].items():
            ax.plot(t, 1e6 * e, lw=0.8, label={"pd": "PD", "dob": "PD + DOB"}[name])
        ax.set_xlabel("t [s]")
        ax.set_ylabel("friction part of e [um]")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        _save(fig, out_dir / "time_domain_friction.png", figures)
    except ImportError:
        pass
    body = f"""\
A direct-drive moving mass P = 1/(m s^2), m = {MASS:g} kg, with a PD controller (40 rad/s,
zeta = 0.7, derivative filter 1 ms) and a DOB with the binomial Q of eq. (18) (n_i = 1,
cutoff 400 rad/s), simulated by `dobkit.Loop` in Rust (exact discretisation for LTI runs, RK4 at
10 kHz with the nonlinear elements).

- **Coulomb friction** (1 N, exact sign) while tracking a 1 Hz sine: RMS of the friction part
  of the error {rms["pd"]:.3e} m with PD, {rms["dob"]:.3e} m with the DOB: a factor
  {1 / measured:.1f}. Eq. (16) predicts the ratio from |H_dy(j w)| = |P S_c (1 - Q)| over the odd
  harmonics of the square-wave friction force: {predicted:.5f} against {measured:.5f} simulated.
- **Cogging** (0.05 N, 4 mm pitch) at 20 mm/s, a tone at {res["w_cog"]:.1f} rad/s: steady-state
  error amplitude {cog["pd"]:.3e} m with PD, {cog["dob"]:.3e} m with the DOB; ratio
  {cog_ratio:.5f} against |1 - Q(j w)| = {omq:.5f} (P = P_n, so H_dy,DOB / H_dy,PD = 1 - Q).
- **UIDO = DEF** in time (section 3.3): the loop with `Uido(P, 1, 400)` and with its `to_def()`
  give the same y to {res["uido_def"]:.1e} (relative).
- **Sampled data**: controller and DOB discretised and run every Ts, plant continuous; the
  deviation from the continuous loop after a 2 N load step, relative to its peak:

  | Ts | zoh | tustin |
  | --- | --- | --- |
{chr(10).join(samp_rows)}

  Both are first order in Ts (the held command lags half a sample whatever the discretisation),
  but zoh is {zoh_vs_tustin:.0f}x worse at Ts = 1e-4 s: it treats the sampled y as held, and the
  DOB filter Q P_n^-1 = m s^2 Q at 400 rad/s differentiates it twice. A 1 kHz drive is too slow
  for this cutoff either way.
- **Measurement noise** (1 um RMS, band-limited to 2e4 rad/s): standard deviation of the command
  u {noise["pd"]:.3g} N with PD, {noise["dob"]:.3g} N with the DOB (the price of eq. 17's T).

Checks (friction ratio to 1 %, cogging ratio to 2 %, UIDO = DEF to 1e-9, zoh deviation down
7x or more from Ts = 1e-4 to 1e-5):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"time domain: friction error cut {1 / measured:.1f}x (predicted {1 / predicted:.1f}x), "
        f"cogging {cog_ratio:.4f} vs |1-Q| {omq:.4f} ({'pass' if ok else 'FAIL'})"
    ]
    return Section(
        "The DOB loop in the time domain (Fig. 2, section 2.3)", body, figures, summary, ok
    )


#: Report sections in paper order; each capability adds its own.
SECTIONS: list[Callable[[Path], Section]] = [
    def_design_section,
    feedback_form_section,
    peak_gain_section,
    state_space_section,
    time_domain_section,
    uido_section,
    robot_section,
]


def run(out_dir: str | Path = "dobkit-report") -> list[Section]:
    """Runs every section, writes ``out_dir/report.md`` and the figures, returns the sections."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    sections = [section(out) for section in SECTIONS]
    elapsed = time.perf_counter() - t0
    lines = [
        "# dobkit report",
        "",
        "Schrijver & van Dijk, *Disturbance Observers for Rigid Mechanical Systems: Equivalence, "
        "Stability, and Design*, ASME JDSMC 124 (2002), computed end to end with dobkit "
        f"{dobkit.__version__} on built-in defaults in {elapsed:.2f} s.",
        "",
    ]
    for sec in sections:
        lines += [f"## {sec.title}", "", sec.body, ""]
        lines += [f"![{name}]({name})" for name in sec.figures]
        lines.append("")
    (out / "report.md").write_text("\n".join(lines))
    return sections

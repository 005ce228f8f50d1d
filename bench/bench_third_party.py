"""What the reference tools get wrong on DOB filters, measured, with their versions.

These are python-control / scipy behaviours the tests used to assert; a test must not fail
because a third party fixed a bug (or pass because slycot happens to be installed), so they are
measured here and written into BENCHMARKS.md, where a version change shows as a changed line.
dobkit's side of each case is asserted in tests/ against independent truths.

    python -m pip install ".[bench]"
    python bench/bench_third_party.py
"""

from __future__ import annotations

import importlib.util
import warnings

import control as ct
import numpy as np

import dobkit


def versions() -> str:
    slycot = importlib.util.find_spec("slycot") is not None
    return (
        f"python-control {ct.__version__}, numpy {np.__version__}, "
        f"slycot {'installed' if slycot else 'not installed'}"
    )


def tf2ss_states() -> str:
    # S = (tau s)^4 / (tau s + 1)^4, a sensitivity 1 - Q of order 4
    rows = []
    for tau in (1e-5, 1e-4, 1e-3, 1.0):
        num = np.array([tau**4, 0, 0, 0, 0])
        den = np.poly([-1 / tau] * 4) * tau**4
        theirs = ct.tf2ss(ct.tf(num, den)).nstates
        ours = dobkit.tf(num, den).to_ss().nstates
        rows.append(f"tau={tau:g}: control.tf2ss {theirs} states, dobkit {ours}")
    return "; ".join(rows)


def minreal_order() -> str:
    s = ct.tf("s")
    rows = []
    for k in (3, 5, 8):
        G = (s + 1) ** k / (s + 1) ** (k + 1)
        theirs = len(ct.minreal(G, verbose=False).den[0][0]) - 1
        ours = dobkit.tf(G).minreal().den.size - 1
        rows.append(f"k={k}: control.minreal order {theirs}, dobkit {ours}")
    return "; ".join(rows)


def place_repeated() -> str:
    rows = []
    for order in (2, 4, 7):
        den = np.zeros(order + 1)
        den[0], den[-2], den[-1] = 1.0, 3.0, 2.0
        S = dobkit.tf([1.0], den).to_ss("observer")
        try:
            ct.place(S.A.T, S.C.T, [-10.0] * order)
            theirs = "placed"
        except Exception as exc:
            theirs = type(exc).__name__
        rows.append(f"n={order}: control.place {theirs}")
    return "; ".join(rows)


def dcgain_common_s() -> str:
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        theirs = ct.tf([1.0, 0.0], [1.0, 3.0, 0.0]).dcgain()
    ours = dobkit.tf([1.0, 0.0], [1.0, 3.0, 0.0]).dcgain()
    return f"s/(s (s+3)): control dcgain {theirs}, dobkit {ours!r} (exact 1/3)"


def mjspec_to_xml_digits() -> str:
    """MuJoCo's MJCF writer: a spec-built model saved as XML and read back."""
    import mujoco

    from dobkit import mujoco as dm
    from dobkit import robots

    rng = np.random.default_rng(0)
    n = 4
    rot = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n)]
    chain = robots.SerialChain(
        pos=rng.uniform(-0.2, 0.2, (n, 3)),
        rot=[r * np.sign(np.linalg.det(r)) for r in rot],
        axis=rng.normal(size=(n, 3)),
        mass=rng.uniform(0.5, 2.0, n),
        com=rng.uniform(-0.1, 0.1, (n, 3)),
        inertia=[np.diag(rng.uniform(0.01, 0.02, 3)) for _ in range(n)],
    )
    spec = dm.to_spec(chain)
    exact = spec.compile()
    saved = mujoco.MjModel.from_xml_string(spec.to_xml())
    ours = mujoco.MjModel.from_xml_string(dm.to_mjcf(chain))
    q = rng.uniform(-1, 1, n)

    def mass(model):
        data = mujoco.MjData(model)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        m = np.zeros((n, n))
        mujoco.mj_fullM(model, data, m)
        return m

    ref = mass(exact)
    err_saved = np.abs(mass(saved) - ref).max() / np.abs(ref).max()
    err_ours = np.abs(mass(ours) - ref).max() / np.abs(ref).max()
    return (
        f"mujoco {mujoco.__version__}: MjSpec.to_xml -> M(q) off by {err_saved:.1e} relative; "
        f"dobkit.mujoco.to_mjcf {err_ours:.1e}"
    )


def main() -> None:
    print(versions())
    print("tf -> ss of (tau s)^4/(tau s+1)^4:", tf2ss_states())
    print("minreal of (s+1)^k/(s+1)^(k+1):", minreal_order())
    print("pole placement, all poles at -10:", place_repeated())
    print("DC gain with a common factor s:", dcgain_common_s())
    print("MJCF written by MuJoCo (6 digits):", mjspec_to_xml_digits())


if __name__ == "__main__":
    main()

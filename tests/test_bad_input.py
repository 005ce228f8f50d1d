"""The garbage campaign: every public function and method, driven with hypothesis-generated
garbage, each case in a forked child process (with a memory limit and a timeout), so that a
crash (panic, abort, segfault), a hang or an out-of-memory abort is a reported failure, not a
dead test run.

What may escape a call: its result, a dobkit error, or TypeError. Anything else (ValueError,
AttributeError, OverflowError, PanicException, RecursionError, KeyError, ...) is a defect, and
so is a NaN inside a returned float or array from finite inputs. Each case either mutates one
or two arguments of a valid call (so the garbage reaches deep into the function) or replaces
every argument.

Bounded in CI: ``DOBKIT_GARBAGE_EXAMPLES`` examples per target (default 25); a long campaign
is ``DOBKIT_GARBAGE_EXAMPLES=2000 DOBKIT_GARBAGE_SEED=1 pytest tests/test_bad_input.py``. The
last part drives transfer functions and state space with hypothesis junk in-process.
"""

from __future__ import annotations

import math
import os
import pickle
import resource
import signal
import sys

import control as ct  # imported once here, not in every forked child
import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import dobkit
import dobkit.mujoco as dm
from dobkit import robots as R
from dobkit import signals as sg
from dobkit.exceptions import DobkitError

from helpers import planar_chain

matplotlib.use("Agg")
import matplotlib.pyplot

EXAMPLES = int(os.environ.get("DOBKIT_GARBAGE_EXAMPLES", "40"))
# A fixed example sequence in CI; DOBKIT_GARBAGE_SEED=n draws a different one.
SEED = os.environ.get("DOBKIT_GARBAGE_SEED")
TIMEOUT_S = 20
MEMORY = 4 << 30

# -- valid objects, the material garbage is made of -------------------------------------------

P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
Q = dobkit.design_q(P, cutoff=200.0)
C = dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
U = dobkit.Uido(P, cutoff=100.0)
D = dobkit.design_def(P, cutoff=100.0, controller=C)
SS = P.to_ss()
LOOP = dobkit.Loop(P, dob=Q, controller=C)
T = np.linspace(0.0, 0.01, 11)
ARM = R.TwoLinkArm(m=(1.0, 0.8), l=(0.5, 0.4), lc=(0.25, 0.2), inertia=(0.02, 0.01))
CHAIN = planar_chain()
TRAJ = R.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))


def dob_controller():
    return R.DobTrackingController(
        mbar=(0.3, 0.1), tau=0.01, zeta=0.9, lam=20.0, trajectory=TRAJ, dt=1e-3
    )


SCALARS = [
    0,
    1,
    -1,
    2,
    3,
    10**12,
    2**63,
    -(2**63),
    2**64,
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e-3,
    1e3,
    1e-300,
    5e-324,
    1e300,
    1.7e308,
    math.nan,
    math.inf,
    -math.inf,
    True,
    False,
    1 + 1j,
    np.float32(2.0),
    np.int64(3),
]
OTHERS = [
    None,
    "",
    "s",
    "zoh",
    "tustin",
    "binomial",
    "rk4",
    b"x",
    [],
    [1.0],
    [1.0, 2.0],
    [[1.0]],
    [1.0, "a"],
    [None],
    (1.0, 2.0),
    {},
    {"a": 1},
    object(),
    np.array([]),
    np.array(1.0),
    np.array([[1.0, 2.0], [3.0, 4.0]]),
    np.array([1 + 2j]),
    np.array(["a"]),
    np.array([math.nan]),
    np.zeros((2, 2, 2)),
    np.arange(3.0),
    P,
    Q,
    SS,
    U,
    LOOP,
    ARM,
    CHAIN,
    TRAJ,
    sg.step(1.0),
    lambda *a, **k: 1.0,
]


def garbage():
    floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
    arrays = st.lists(floats, min_size=0, max_size=6).map(np.array)
    return st.one_of(
        st.sampled_from(SCALARS),
        st.sampled_from(OTHERS),
        floats,
        st.integers(-(2**70), 2**70),
        arrays,
        st.lists(st.sampled_from(SCALARS), max_size=4),
    )


# -- targets: (callable, valid positional args, valid keyword args) ---------------------------


def targets():
    out = {
        "tf": (dobkit.tf, ([1.0], [1.0, 1.0]), {}),
        "ss": (dobkit.ss, ([[0.0]], [[1.0]], [[1.0]], [[0.0]]), {}),
        "c2d": (dobkit.c2d, (P + 1 / (dobkit.tf("s") + 1), 1e-3, "zoh"), {}),
        "peak_gain": (dobkit.peak_gain, (Q,), {}),
        "hinf_norm": (dobkit.hinf_norm, (1 - Q,), {}),
        "place_observer": (dobkit.place_observer, (U.A, U.C), {"poles": [-100.0] * 3}),
        "design_q": (
            dobkit.design_q,
            (P,),
            {"cutoff": 100.0, "integrators": 1, "relative_degree": 2, "prototype": "binomial"},
        ),
        "design_def": (dobkit.design_def, (P,), {"cutoff": 100.0, "controller": C}),
        "dob_loop": (dobkit.dob_loop, (P, Q, C), {}),
        "feedback_form": (dobkit.feedback_form, (Q,), {}),
        "stable_cutoffs": (dobkit.stable_cutoffs, (P, [P], [10.0, 100.0]), {"controller": C}),
        "Uido": (dobkit.Uido, (P,), {"integrators": 1, "cutoff": 100.0}),
        "equivalent_uido": (dobkit.equivalent_uido, (U.to_def(), P), {}),
        "Loop": (dobkit.Loop, (P,), {"dob": Q, "controller": C}),
        "Loop.simulate": (
            LOOP.simulate,
            (T,),
            {"r": 1.0, "d": 0.5, "Ts": None, "method": None, "saturation": None},
        ),
        "simulate_batch": (dobkit.simulate_batch, ([LOOP, LOOP], T), {"r": 1.0}),
        "pid": (dobkit.pid, (1.0, 2.0, 3.0), {"tf": 1e-3}),
        "as_tf": (dobkit.as_tf, (P,), {}),
        "as_system": (dobkit.as_system, (SS,), {}),
        "signals.step": (sg.step, (1.0, 0.0), {}),
        "signals.sine": (sg.sine, (1.0, 2.0, 0.0), {}),
        "signals.chirp": (sg.chirp, (1.0,), {"omega0": 1.0, "omega1": 10.0, "t1": 1.0}),
        "signals.noise": (sg.noise, (1.0,), {"bandwidth": 10.0, "seed": 1}),
        "signals.Friction": (sg.Friction, (), {"coulomb": 1.0}),
        "signals.Cogging": (sg.Cogging, (0.1,), {"period": 1e-3}),
        "TwoLinkArm": (R.TwoLinkArm, ((1.0, 0.8), (0.5, 0.4), (0.25, 0.2), (0.02, 0.01)), {}),
        "Trajectory.sinusoid": (R.Trajectory.sinusoid, ((0.1, -0.2), 0.3, (1.0, 2.0)), {}),
        "Trajectory.quintic": (R.Trajectory.quintic, ((0.0, 0.0), (1.0, 1.0), 0.0, 1.0), {}),
        "Trajectory.sampled": (R.Trajectory.sampled, (np.zeros((2, 5)), 1e-3), {}),
        "DobTrackingController": (
            R.DobTrackingController,
            ((0.3, 0.1), 0.01, 0.9, 20.0, TRAJ),
            {"dt": 1e-3},
        ),
        "PdController": (R.PdController, ((5.0, 5.0), (1.0, 1.0), TRAJ), {}),
        "robots.simulate": (R.simulate, (ARM, dob_controller()), {"t_final": 0.02, "dt": 1e-3}),
        "robots.simulate_batch": (
            R.simulate_batch,
            ([ARM], [dob_controller()]),
            {"t_final": 0.02, "dt": 1e-3},
        ),
        "controller.step": (dob_controller().step, (0.0, [0.1, 0.1], [0.0, 0.0]), {}),
        "controller.reset": (dob_controller().reset, ([0.1, 0.1], [0.0, 0.0]), {}),
        "chain.bias": (CHAIN.bias, ([0.1, 0.2], [0.0, 1.0]), {}),
        "chain.inverse_dynamics": (
            CHAIN.inverse_dynamics,
            ([0.1, 0.2], [0.0, 1.0], [1.0, 0.0]),
            {},
        ),
        "chain.mass_matrix": (CHAIN.mass_matrix, ([0.1, 0.2],), {}),
        "arm.forward_dynamics": (ARM.forward_dynamics, ([0.1, 0.2], [0.0, 1.0], [1.0, 0.0]), {}),
        "mujoco.to_mjcf": (dm.to_mjcf, (ARM,), {"timestep": 1e-3}),
        "mujoco.from_mujoco": (dm.from_mujoco, (dm.load(ARM)[0],), {}),
        "tf.frequency_response": (Q.frequency_response, ([1.0, 10.0],), {}),
        "tf.minreal": (Q.minreal, (), {"tol": 1e-8}),
        "tf.feedback": (P.feedback, (C,), {}),
        "tf.allclose": (P.allclose, (P,), {"rtol": 1e-9}),
        "tf.__call__": (P, (1j,), {}),
        "tf.__pow__": (P.__pow__, (2,), {}),
        "tf.__truediv__": (P.__truediv__, (Q,), {}),
        "tf.strip_leading": (P.strip_leading, (1e-12,), {}),
        "ss.frequency_response": (SS.frequency_response, ([1.0],), {}),
        "ss.similarity": (SS.similarity, (np.eye(2),), {}),
        "qfilter.QPn_inv": (Q.QPn_inv, (P,), {}),
        "DefDesign.robust_stability": (D.robust_stability, (), {"plants": [P]}),
        "DefDesign.closed_loop": (D.closed_loop, (), {"P": P}),
        "_design_q (pickles)": (
            dobkit._core._design_q,
            (P, 100.0, 1, None, "binomial", "auto"),
            {},
        ),
        "_controller_from_bytes": (
            dobkit._core._controller_from_bytes,
            (pickle.loads(pickle.dumps(dob_controller())).__reduce__()[1][0],),
            {},
        ),
    }
    return out


def everything_else(known):
    """Every other public callable: the ``__all__`` of dobkit and its modules, and the public
    methods of one object of each public class. They get garbage in every argument (no valid
    template), which still finds the panics and wrong error types at their doors.
    """
    import inspect

    import dobkit.plotting

    modules = {
        "dobkit": dobkit,
        "robots": R,
        "signals": sg,
        "mujoco": dm,
        "plotting": dobkit.plotting,
    }
    seen = {id(fn) for fn, _, _ in known.values()}
    out = {}
    for mod_name, mod in modules.items():
        for attr in mod.__all__:
            obj = getattr(mod, attr)
            if inspect.ismodule(obj) or (inspect.isclass(obj) and issubclass(obj, BaseException)):
                continue
            if callable(obj) and id(obj) not in seen:
                out[f"{mod_name}.{attr}"] = (obj, (), {})
                seen.add(id(obj))
    res = LOOP.simulate(T, r=1.0)
    instances = {
        "TransferFunction": P,
        "QFilter": Q,
        "StateSpace": SS,
        "Uido": U,
        "DefDesign": D,
        "Loop": LOOP,
        "SimResult": res,
        "TwoLinkArm": ARM,
        "SerialChain": CHAIN,
        "Trajectory": TRAJ,
        "DobTrackingController": dob_controller(),
        "PassivityController": R.equivalent_passivity(dob_controller()),
        "ComputedTorqueController": R.ComputedTorqueController(0.9, 20.0, TRAJ, model=ARM),
        "PdController": R.PdController((5.0, 5.0), (1.0, 1.0), TRAJ),
        "Signal": sg.step(1.0),
        "Friction": sg.Friction(coulomb=1.0),
    }
    for cls_name, obj in instances.items():
        for attr in dir(obj):
            if attr.startswith("_") and attr not in (
                "__call__",
                "__add__",
                "__sub__",
                "__mul__",
                "__truediv__",
                "__pow__",
            ):
                continue
            if attr in ("report",):  # writes files (tested in test_report.py)
                continue
            try:
                member = getattr(obj, attr)
            except Exception:
                continue
            if callable(member) and not inspect.isclass(member):
                key = f"{cls_name}.{attr}"
                if id(member) not in seen and key not in known:
                    out[key] = (member, (), {})
    return out


TARGETS = targets()
TEMPLATED = set(TARGETS)
TARGETS.update(everything_else(TARGETS))

OK = (dobkit.DobkitError, TypeError)


def verdict(fn, args, kwargs) -> str:
    """'ok' or the name of what escaped, run in this process (the forked child)."""
    try:
        out = fn(*args, **kwargs)
    except OK:
        return "ok"
    except BaseException as exc:
        return f"{type(exc).__module__}.{type(exc).__name__}: {str(exc)[:200]}"
    finite_in = all(_finite(a) for a in (*args, *kwargs.values()))
    if finite_in and not _finite(out):
        return f"NaN in the result {str(out)[:200]}"
    return "ok"


def _finite(v) -> bool:
    if isinstance(v, float):
        return not math.isnan(v)
    if isinstance(v, np.ndarray) and v.dtype.kind in "fc":
        return not np.isnan(v).any()
    if isinstance(v, (tuple, list)):
        return all(_finite(x) for x in v)
    return True


def in_child(fn, args, kwargs) -> str:
    """Runs ``verdict`` in a forked child: a crash, hang or abort becomes a verdict too."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        try:
            os.close(r)
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
            signal.alarm(TIMEOUT_S)
            os.write(w, verdict(fn, args, kwargs).encode()[:4000])
        finally:
            os._exit(0)
    os.close(w)
    with os.fdopen(r, "rb") as f:
        message = f.read().decode(errors="replace")
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        what = "hang (timeout)" if sig == signal.SIGALRM else f"killed by signal {sig}"
        return f"{what}; stderr is the child's"
    return message or "the child wrote nothing (crashed)"


@st.composite
def calls(draw, name):
    fn, args, kwargs = TARGETS[name]
    args, kwargs = list(args), dict(kwargs)
    slots = [("a", i) for i in range(len(args))] + [("k", k) for k in kwargs]
    mode = draw(st.sampled_from(["one", "two", "all"])) if slots else "all"
    if mode == "all":
        args = draw(st.lists(garbage(), max_size=max(len(args), 1) + 1))
        kwargs = {k: draw(garbage()) for k in kwargs if draw(st.booleans())}
    else:
        for _ in range(1 if mode == "one" else 2):
            kind, key = draw(st.sampled_from(slots))
            if kind == "a":
                args[key] = draw(garbage())
            else:
                kwargs[key] = draw(garbage())
    return fn, tuple(args), kwargs


@pytest.mark.parametrize("name", list(TARGETS))
def test_garbage_never_escapes_as_anything_but_a_dobkit_error_or_type_error(name):
    failures: list[str] = []

    examples = EXAMPLES if name in TEMPLATED else max(EXAMPLES // 2, 1)

    @settings(
        max_examples=examples,
        deadline=None,
        derandomize=SEED is None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(calls(name))
    def run(case):
        fn, args, kwargs = case
        v = in_child(fn, args, kwargs)
        if v != "ok":
            failures.append(f"{name}(*{args!r:.300}, **{kwargs!r:.300}) -> {v}")

    if SEED is not None:
        run = seed(int(SEED))(run)
    sys.stdout.flush()
    run()
    assert not failures, "\n".join(failures[:5])


# --- in-process: transfer functions and state space with hypothesis junk --------------------
# Faster than the campaign's children, so many more examples per run; a panic here would end
# the run (the campaign above is the net for those).

G1 = dobkit.tf([1.0], [1.0, 1.0])

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.binary(max_size=5),
)


arrays = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.int64, np.complex128, np.bool_, np.float32, np.uint8]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
)


junk = st.one_of(
    scalars,
    arrays,
    st.lists(scalars, max_size=5),
    st.lists(st.lists(st.floats(), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=2), scalars, max_size=2),
    st.tuples(scalars, scalars),
    st.just(G1),
    st.just(ct.tf([1.0], [1.0, 2.0])),
    st.just(object()),
)


ALLOWED = (DobkitError, TypeError)


def only_allowed(fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
    except BaseException as e:
        assert isinstance(e, ALLOWED), f"{type(e).__module__}.{type(e).__name__}: {e}"


@given(junk, junk, junk)
def test_constructors_with_garbage(num, den, dt):
    only_allowed(dobkit.TransferFunction, num, den, dt)
    only_allowed(dobkit.TransferFunction, num, den)
    only_allowed(dobkit.tf, num, den, dt=dt)
    only_allowed(dobkit.tf, num)
    only_allowed(dobkit.as_tf, num)


@given(junk)
def test_operators_and_methods_with_garbage(x):
    for op in (
        lambda: G1 + x,
        lambda: x + G1,
        lambda: G1 - x,
        lambda: x - G1,
        lambda: G1 * x,
        lambda: x * G1,
        lambda: G1 / x,
        lambda: x / G1,
        lambda: G1**x,
        lambda: G1(x),
        lambda: G1.frequency_response(x),
        lambda: G1.minreal(x),
        lambda: G1.feedback(x),
        lambda: G1.feedback(G1, x),
        lambda: G1.allclose(x),
        lambda: G1.coefficient_error(x),
    ):
        only_allowed(op)


@given(
    st.lists(st.floats(min_value=-1e300, max_value=1e300), min_size=1, max_size=8),
    st.lists(st.floats(min_value=-1e300, max_value=1e300), min_size=1, max_size=8),
    st.integers(-4, 4),
)
def test_extreme_but_finite_coefficients(num, den, k):
    # Finite input must never give a panic, a hang or a non-finite coefficient.
    try:
        H = dobkit.tf(num, den)
    except DobkitError:
        pass  # refused with a typed error: the answer to this input
    else:
        for op in (
            lambda: H * H,
            lambda: H + H,
            lambda: H**k,
            lambda: H.minreal(),
            lambda: H.poles(),
            lambda: H.zeros(),
            lambda: H.feedback(H),
            lambda: H.frequency_response([0.0, 1.0, 1e10]),
            lambda: H.dcgain(),
            lambda: H.is_stable(),
            lambda: pickle.loads(pickle.dumps(H)),
        ):
            try:
                out = op()
            except BaseException as e:
                assert isinstance(e, ALLOWED), f"{type(e).__name__}: {e}"
                continue
            if isinstance(out, dobkit.TransferFunction):
                assert np.all(np.isfinite(out.num)) and np.all(np.isfinite(out.den))


S = dobkit.tf([1.0, 2.0], [1.0, 3.0, 5.0]).to_ss()


@given(junk, junk, junk, junk)
def test_state_space_constructors_with_garbage(a, b, c, d):
    only_allowed(dobkit.StateSpace, a, b, c, d)
    only_allowed(dobkit.ss, a, b, c, d)
    only_allowed(dobkit.ss, a)
    only_allowed(dobkit.place_observer, a, b, poles=c)
    only_allowed(dobkit.place_observer, a, b, char_poly=d)


@given(junk, junk)
def test_state_space_functions_with_garbage(x, y):
    for op in (
        lambda: S.similarity(x),
        lambda: S.frequency_response(x),
        lambda: dobkit.c2d(x, 0.1),
        lambda: dobkit.c2d(S, x),
        lambda: dobkit.c2d(S, 0.1, method=x),
        lambda: dobkit.c2d(S, 0.1, "tustin", prewarp=x),
        lambda: dobkit.peak_gain(x),
        lambda: dobkit.hinf_norm(x),
        lambda: dobkit.tf([1.0], [1.0, 1.0]).to_ss(x),
        lambda: dobkit.place_observer(S.A, S.C, poles=x),
        lambda: dobkit.place_observer(S.A, x, char_poly=y),
    ):
        only_allowed(op)


@given(
    hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 5), st.integers(1, 5)),
        elements=st.floats(-1e200, 1e200),
    ),
    st.floats(1e-9, 1e3),
)
def test_extreme_state_space_never_panics(a, ts):
    n = a.shape[0]
    A = a[:, :n] if a.shape[1] >= n else np.pad(a, ((0, 0), (0, n - a.shape[1])))
    try:
        sys = dobkit.ss(A, np.ones((n, 1)), np.ones((1, n)), 0.0)
    except DobkitError:
        pass  # refused with a typed error: the answer to this input
    else:
        for op in (
            sys.to_tf,
            sys.poles,
            sys.zeros,
            sys.char_poly,
            sys.dcgain,
            lambda: sys.frequency_response([0.0, 1.0, 1e6]),
            lambda: dobkit.c2d(sys, ts),
            lambda: dobkit.c2d(sys, ts, "tustin"),
            lambda: dobkit.peak_gain(sys),
            lambda: dobkit.place_observer(A, np.ones((1, n)), poles=[-1.0] * n),
        ):
            only_allowed(op)

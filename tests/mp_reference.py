"""Reference peak gains in mpmath, independent of dobkit's method: |G| evaluated from the exact
binary coefficients on a log grid, every local maximum refined by golden-section search, plus
the values at DC and at infinity (z = -1). Shared by the tests and bench/bench_peak_gain.py
(so it must not import pytest).
"""

from __future__ import annotations

import math

import mpmath as mp

mp.mp.dps = 50


def golden_max(g, a, b, iterations):
    """The maximiser of a unimodal ``g`` on ``[a, b]`` by golden-section search."""
    phi = (mp.sqrt(5) - 1) / 2
    for _ in range(iterations):
        c1, c2 = b - phi * (b - a), a + phi * (b - a)
        if g(c1) >= g(c2):
            b = c2
        else:
            a = c1
    return (a + b) / 2


def mp_peak(num, den) -> tuple[mp.mpf, mp.mpf]:
    """Sup |G(jw)| in 50-digit arithmetic from the exact binary coefficients.

    Independent of dobkit's method: a 600-point log grid over +-4 decades around the poles in
    mpmath, every local maximum refined by golden-section search on log w to ~1e-40, plus the
    values at DC and at infinity. Valid for the smooth responses of Q and 1 - Q (no resonance
    narrower than the grid spacing; lightly damped modes are tested against closed forms).
    """
    n = [mp.mpf(float(c)) for c in num]
    d = [mp.mpf(float(c)) for c in den]
    w0 = (abs(d[-1] / d[0])) ** (mp.mpf(1) / (len(d) - 1))

    def g(logw):
        s = mp.mpc(0, mp.e**logw)
        return abs(mp.polyval(n, s) / mp.polyval(d, s))

    best = (abs(n[-1] / d[-1]), mp.mpf(0))
    if len(n) == len(d) and abs(n[0] / d[0]) > best[0]:
        best = (abs(n[0] / d[0]), mp.inf)
    lo, hi = mp.log(w0) - 4 * mp.log(10), mp.log(w0) + 4 * mp.log(10)
    xs = [lo + (hi - lo) * k / 599 for k in range(600)]
    vals = [g(x) for x in xs]
    for k in range(1, 599):
        if vals[k] >= vals[k - 1] and vals[k] >= vals[k + 1]:
            x = golden_max(g, xs[k - 1], xs[k + 1], 200)
            if g(x) > best[0]:
                best = (g(x), mp.e**x)
    return best


DPS = 30


def coefficients(g):
    """``(num, den, delta)``: a dobkit function's exact binary coefficients, descending, in
    its own variable (delta coefficients for a delta-form function).
    """
    if getattr(g, "var", "s") == "delta":
        return g.delta_num, g.delta_den, True
    return g.num, g.den, False


def mp_gain(num, den, omega, dt=None, delta=False):
    """|G| at one frequency, in mpmath from the exact binary coefficients (in delta =
    (z - 1)/dt when ``delta``).
    """
    with mp.workdps(DPS):
        n = [mp.mpf(float(c)) for c in num]
        d = [mp.mpf(float(c)) for c in den]
        s = mp.mpc(0, omega) if dt is None else mp.expj(mp.mpf(omega) * dt)
        if delta:
            s = (s - 1) / mp.mpf(dt)
        return float(abs(mp.polyval(n, s) / mp.polyval(d, s)))


def mp_sup(num, den, dt=None, points=200, delta=False):
    """(sup |G|, where) of the exact rational function with these binary coefficients: inf when
    the denominator vanishes exactly at DC or at z = -1. With ``delta`` the coefficients are
    in delta = (z - 1)/dt, and each point z is mapped to (z - 1)/dt in mpmath.
    """
    with mp.workdps(DPS):
        n = [mp.mpf(float(c)) for c in num]
        d = [mp.mpf(float(c)) for c in den]

        def var(z):
            return (z - 1) / mp.mpf(dt) if delta else z

        def ratio(z):
            v = var(z)
            return mp.polyval(n, v) / mp.polyval(d, v)

        edges = [0] if dt is None else [1, -1]
        if any(mp.polyval(d, var(z)) == 0 for z in edges):
            return math.inf, 0.0
        if dt is None:
            lo = -8.0
            hi = 8.0
            at = lambda x: mp.mpc(0, mp.mpf(10) ** x)  # noqa: E731
            ends = [(abs(n[-1] / d[-1]) if d[-1] != 0 else mp.inf, 0.0)]
            if len(n) == len(d):
                ends.append((abs(n[0] / d[0]), math.inf))
        else:
            lo, hi = -9.0, math.log10(math.pi)
            at = lambda x: mp.expjpi(mp.mpf(10) ** x / mp.pi)  # noqa: E731
            ends = [(abs(ratio(1)), 0.0), (abs(ratio(-1)), math.pi / dt)]

        def g(x):
            return abs(ratio(at(x)))

        xs = [lo + (hi - lo) * k / (points - 1) for k in range(points)]
        vals = [g(x) for x in xs]
        best = max(ends, key=lambda e: e[0])
        for k in range(points):
            left = vals[k - 1] if k > 0 else mp.mpf(-1)
            right = vals[k + 1] if k < points - 1 else mp.mpf(-1)
            if vals[k] >= left and vals[k] >= right:
                x = golden_max(g, xs[max(k - 1, 0)], xs[min(k + 1, points - 1)], 50)
                v = max(g(x), vals[k])
                if v > best[0]:
                    w = 10.0**x if dt is None else 10.0**x / dt
                    best = (v, w)
        return float(best[0]), best[1]


def mp_z_poly(delta_desc, dt):
    """``sum c_j ((z - 1)/dt)^j`` in 50 digits: descending delta coefficients (exact binary
    values) in, ascending z coefficients out.
    """
    ts = mp.mpf(dt)
    c = [mp.mpf(float(v)) for v in delta_desc[::-1]]
    out = [mp.mpf(0)] * len(c)
    for j, cj in enumerate(c):
        term = [mp.mpf(1)]  # (z - 1)^j, ascending
        for _ in range(j):
            term = [a - b for a, b in zip([mp.mpf(0), *term], [*term, mp.mpf(0)], strict=True)]
        for k, tk in enumerate(term):
            out[k] += cj * tk / ts**j
    return out


def mp_lfilter(num, den, x):
    """The direct-form recursion ``sum den_i o[k-n+i] = sum num_i x[k-n+i]`` in 50 digits
    (ascending z coefficients, ``len(num) <= len(den)``), from zero state.
    """
    n = len(den) - 1
    num = list(num) + [mp.mpf(0)] * (len(den) - len(num))
    xs = [mp.mpf(float(v)) for v in x]
    out = [mp.mpf(0)] * len(xs)
    for k in range(len(xs)):
        acc = sum(num[i] * xs[k - n + i] for i in range(n + 1) if k - n + i >= 0)
        acc -= sum(den[i] * out[k - n + i] for i in range(n) if k - n + i >= 0)
        out[k] = acc / den[n]
    return out


def mp_response(g, x):
    """A dobkit discrete transfer function driven by ``x``, in 50 digits from its exact
    coefficients (delta or z form).
    """
    with mp.workdps(50):
        if g.var == "delta":
            num, den = mp_z_poly(g.delta_num, g.dt), mp_z_poly(g.delta_den, g.dt)
        else:
            num = [mp.mpf(float(v)) for v in g.num[::-1]]
            den = [mp.mpf(float(v)) for v in g.den[::-1]]
        return [float(v) for v in mp_lfilter(num, den, x)]

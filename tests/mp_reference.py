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


def _mp_charpoly(a):
    """``det(wI - a)``, descending, by Faddeev-LeVerrier (exact enough at high precision)."""
    n = a.rows
    coeffs = [mp.mpf(1)]
    m = mp.zeros(n, n)
    for k in range(1, n + 1):
        m = a * m + coeffs[-1] * mp.eye(n)
        coeffs.append(-sum((a * m)[i, i] for i in range(n)) / k)
    return coeffs


def mp_zoh_w(num, den, ts, dps):
    """The exact ZOH image of ``num/den`` (descending, exact binary coefficients) in
    ``w = z - 1``, as descending ``(num_w, den_w)`` with ``den_w`` monic, at ``dps`` digits.

    Independent of dobkit's method: the observer form, ``exp([[A, B], [0, 0]] Ts)`` by
    mpmath's ``expm``, ``A_w = Phi - I``, ``B_w = Gamma``; the denominator ``det(wI - A_w)`` and
    the numerator ``det(wI - A_w + B_w C) - det(wI - A_w)`` (the determinant lemma) plus
    ``D det(wI - A_w)``, both by Faddeev-LeVerrier. At ``dps`` digits the cancellation in
    ``Phi - I`` and in the lemma costs nothing.
    """
    with mp.workdps(dps):
        d = [mp.mpf(float(c)) for c in den]
        nm = [mp.mpf(float(c)) for c in num]
        nm = [mp.mpf(0)] * (len(d) - len(nm)) + nm
        lead = d[0]
        d = [c / lead for c in d]
        nm = [c / lead for c in nm]
        n = len(d) - 1
        feed = nm[0]
        strict = [nm[i] - feed * d[i] for i in range(1, n + 1)]  # descending, degree n-1
        # observer form: x' = A x + B u, y = x_n... A with ones on the subdiagonal and
        # the last column -d (ascending), B = strict numerator (ascending), C = e_n
        a = mp.zeros(n, n)
        for i in range(1, n):
            a[i, i - 1] = 1
        for i in range(n):
            a[i, n - 1] = -d[n - i]
        b = mp.matrix([strict[n - 1 - i] for i in range(n)])
        aug = mp.zeros(n + 1, n + 1)
        t = mp.mpf(ts)
        for i in range(n):
            for j in range(n):
                aug[i, j] = a[i, j] * t
            aug[i, n] = b[i] * t
        e = mp.expm(aug)
        a_w = mp.zeros(n, n)
        b_w = mp.zeros(n, 1)
        for i in range(n):
            for j in range(n):
                a_w[i, j] = e[i, j] - (1 if i == j else 0)
            b_w[i, 0] = e[i, n]
        c = mp.zeros(1, n)
        c[0, n - 1] = 1
        den_w = _mp_charpoly(a_w)
        closed = _mp_charpoly(a_w - b_w * c)
        num_w = [closed[i] - den_w[i] + feed * den_w[i] for i in range(n + 1)]
        return num_w, den_w


def mp_margins(num, den, dt=None, delta=False, per_decade=200):
    """Stability margins of ``L = num/den`` (descending exact binary coefficients; in delta
    when ``delta``), independent of dobkit: a dense log grid of ``per_decade`` points per
    decade scanned for sign changes of ``|L| - 1`` and of ``Im L`` (``Re L < 0``), each
    refined by bisection in 30-digit mpmath, plus ``L(0)`` and (discrete) ``L(-1)`` when real
    negative. Smallest gain margin, smallest phase margin (degrees, in (-180, 180]) and
    smallest delay margin, each with its frequency; ``inf``/``nan`` where there is none.
    """
    import numpy as np

    nf, df = np.asarray(num, float), np.asarray(den, float)

    def point_f(w):
        if dt is None:
            return 1j * w
        z = np.exp(1j * w * dt)
        return (z - 1) / dt if delta else z

    with mp.workdps(DPS):
        num_mp = [mp.mpf(float(c)) for c in num]
        den_mp = [mp.mpf(float(c)) for c in den]

        def lm(w):
            w = mp.mpf(w)
            if dt is None:
                v = mp.mpc(0, w)
            else:
                z = mp.expj(w * mp.mpf(dt))
                v = (z - 1) / mp.mpf(dt) if delta else z
            return mp.polyval(num_mp, v) / mp.polyval(den_mp, v)

        if dt is None:
            mags = [abs(r) for r in np.concatenate([np.roots(nf), np.roots(df)]) if abs(r) > 0]
            lo = min(mags, default=1.0) * 1e-3
            hi = max(mags, default=1.0) * 1e3
        else:
            lo, hi = math.pi / dt * 1e-7, math.pi / dt
        count = int(math.log10(hi / lo) * per_decade) + 2
        w = np.geomspace(lo, hi, count)
        if dt is not None:
            w = w[:-1]  # z = -1 is taken on its own
        v = np.polyval(nf, point_f(w)) / np.polyval(df, point_f(w))

        def bisect(f, a, b):
            fa = f(a)
            for _ in range(90):
                m = mp.sqrt(a * b)
                fm = f(m)
                if (fm < 0) == (fa < 0):
                    a, fa = m, fm
                else:
                    b = m
            return mp.sqrt(a * b)

        out = {"gain": math.inf, "gain_omega": math.nan, "phase": math.inf}
        out.update(phase_omega=math.nan, delay=math.inf, delay_omega=math.nan)

        def phase_crossing(omega, value):
            if value.real < 0 and abs(value.imag) <= 1e-9 * abs(value) and value != 0:
                gm = float(1 / abs(value))
                if gm < out["gain"]:
                    out["gain"], out["gain_omega"] = gm, float(omega)

        g = np.abs(v) - 1
        for i in np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]:
            wc = bisect(lambda x: abs(lm(x)) - 1, mp.mpf(w[i]), mp.mpf(w[i + 1]))
            val = lm(wc)
            pm = float(180 + mp.degrees(mp.arg(val)))
            pm = pm - 360 if pm > 180 else pm
            if pm < out["phase"]:
                out["phase"], out["phase_omega"] = pm, float(wc)
            dm = float(mp.radians(pm) / wc) if pm > 0 else 0.0
            if dm < out["delay"]:
                out["delay"], out["delay_omega"] = dm, float(wc)
        h = v.imag
        for i in np.nonzero(np.sign(h[:-1]) * np.sign(h[1:]) < 0)[0]:
            wp = bisect(lambda x: lm(x).imag, mp.mpf(w[i]), mp.mpf(w[i + 1]))
            phase_crossing(wp, complex(lm(wp)))
        dc = mp.polyval(den_mp, 1 if dt is not None and not delta else 0)
        if dc != 0:
            phase_crossing(
                0.0, complex(mp.polyval(num_mp, 1 if dt is not None and not delta else 0) / dc)
            )
        if dt is not None:
            phase_crossing(math.pi / dt, complex(lm(mp.pi / mp.mpf(dt))))
        return out

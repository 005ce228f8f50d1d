"""Shared test helpers: exact conversions to sympy and python-control, random systems."""

from __future__ import annotations

import numpy as np
import sympy as sp

import dobkit

s_sym = sp.Symbol("s")


def to_sympy(g: dobkit.TransferFunction) -> sp.Expr:
    """The rational function with the exact binary values of dobkit's coefficients."""
    num = sum(sp.Rational(float(c)) * s_sym**k for k, c in enumerate(g.num[::-1]))
    den = sum(sp.Rational(float(c)) * s_sym**k for k, c in enumerate(g.den[::-1]))
    return num / den


def sympy_poly(coeffs_desc) -> sp.Expr:
    return sum(sp.Integer(int(c)) * s_sym**k for k, c in enumerate(list(coeffs_desc)[::-1]))


def stable_poly(rng: np.random.Generator, order: int, lo: float = 0.2, hi: float = 10.0):
    """Descending coefficients of a stable real polynomial with roots of magnitude lo..hi."""
    roots: list[complex] = []
    while len(roots) < order:
        if order - len(roots) >= 2 and rng.random() < 0.5:
            r = rng.uniform(lo, hi)
            ang = rng.uniform(0.1, 1.4)
            z = -r * np.cos(ang) + 1j * r * np.sin(ang)
            roots += [z, z.conjugate()]
        else:
            roots.append(-rng.uniform(lo, hi))
    return np.real(np.poly(roots)), roots

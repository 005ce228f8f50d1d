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


def planar_chain() -> dobkit.robots.SerialChain:
    """A small two-joint chain (z axes, links along x) for argument checks."""
    return dobkit.robots.SerialChain(
        pos=np.zeros((2, 3)),
        rot=np.array([np.eye(3)] * 2),
        axis=np.array([[0.0, 0.0, 1.0]] * 2),
        mass=[1.0, 1.0],
        com=np.array([[0.2, 0.0, 0.0]] * 2),
        inertia=np.array([np.eye(3) * 0.01] * 2),
    )

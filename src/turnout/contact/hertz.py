"""Hertz normal contact of two elastic bodies of the same material (elliptic contact patch).

Relative curvatures (Johnson, Contact Mechanics, §4.2): with principal curvatures along the
rolling direction x and lateral y, A = ½(1/R_wx + 1/R_rx), B = ½(1/R_wy + 1/R_ry) [1/m], convex
positive. For a wheel of rolling radius r at contact angle γ on a straight rail, 1/R_wx = cos γ/r
(the normal curvature of a body of revolution along its parallel) and 1/R_rx = 0; the lateral
ones are the profile curvatures. The patch's semi-axis along x is ``a``, along y is ``b``; the
longer one lies along the direction of the smaller curvature sum.

With A' = min(A, B), B' = max(A, B) and the eccentricity e of the patch (minor/major axis
k' = √(1 − e²)), K(e), E(e) the complete elliptic integrals, Johnson's eqs. (4.39)–(4.41) give

    B'/A' = (E/(1 − e²) − K)/(K − E),
    a_major³ = 3N·α/(2π A' E*),   α = (K − E)/e²,
    δ = A'·a_major²·K/α,   so  N = C_h δ^{3/2},  C_h = (2π/3)·E*·√(α/A')/K^{3/2},
    p0 = 3N/(2π a b),

E* = E/(2(1 − ν²)) = G/(1 − ν) for identical materials. e(B'/A') is solved once with scipy and
tabulated against ln(B'/A') for the compiled evaluation.
"""

from __future__ import annotations

import math
from functools import cache

import numba
import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipkm1

from turnout.errors import InputError
from turnout.validation import require_positive

RATIO_MAX = 1.0e4  # B'/A' beyond this is clamped (b/a ≈ 0.006; wheel–rail stays far below)
N_NODES = 2001
KP, ALPHA, KK = range(3)


def elastic_modulus(shear_modulus: float, poisson: float) -> float:
    """Contact modulus E* = E/(2(1 − ν²)) = G/(1 − ν) [Pa] of two bodies of one material."""
    shear_modulus = require_positive("shear_modulus", shear_modulus)
    if not 0.0 <= poisson < 0.5:
        raise InputError("poisson", poisson, "0 <= nu < 0.5")
    return shear_modulus / (1.0 - poisson)


def _ratio_of(p: float) -> float:
    """B'/A' of an ellipse with p = 1 − e² = (minor/major)²."""
    k, e = ellipkm1(p), ellipe(1.0 - p)
    return float((e / p - k) / (k - e))


def solve_eccentricity(ratio: float) -> tuple[float, float, float]:
    """(k' = b/a minor/major, α = (K − E)/e², K) for the curvature ratio B'/A' = ``ratio`` >= 1."""
    if ratio < 1.0:
        raise InputError("ratio", ratio, "B'/A' >= 1 (order the curvatures)")
    if ratio < 1.0 + 1e-5:  # below, e² < 1e-5 and the circle is exact to 1e-5
        return 1.0, math.pi / 4.0, math.pi / 2.0
    # solve in p = 1 − m = k'² on a log scale: p spans many decades for elongated patches
    x = brentq(lambda q: _ratio_of(math.exp(q)) - ratio, math.log(1e-14), -1e-6, xtol=1e-14)
    p = math.exp(x)
    m = 1.0 - p
    k = float(ellipkm1(p))
    alpha = (k - float(ellipe(m))) / m
    return math.sqrt(p), alpha, k


@cache
def hertz_table() -> tuple[np.ndarray, float]:
    """(table (N_NODES, 3) of k', α, K at u = ln(B'/A') = i·du, du) for :func:`hertz_kernel`."""
    du = math.log(RATIO_MAX) / (N_NODES - 1)
    table = np.array([solve_eccentricity(math.exp(i * du)) for i in range(N_NODES)])
    table.flags.writeable = False
    return table, du


@numba.njit(cache=True, nogil=True)
def _coefficients(table, du, A, B):
    """(A', k', α, K, major_along_x) with B'/A' clamped to RATIO_MAX."""
    a_small = max(min(A, B), max(A, B) / RATIO_MAX)
    u = min(math.log(max(A, B) / a_small) / du, table.shape[0] - 1.0)
    i = min(int(u), table.shape[0] - 2)
    f = u - i
    kp = table[i, KP] + f * (table[i + 1, KP] - table[i, KP])
    alpha = table[i, ALPHA] + f * (table[i + 1, ALPHA] - table[i, ALPHA])
    kk = table[i, KK] + f * (table[i + 1, KK] - table[i, KK])
    return a_small, kp, alpha, kk, A <= B


@numba.njit(cache=True, nogil=True)
def hertz_constant(table, du, A, B, estar):
    """C_h [N/m^1.5] in N = C_h δ^{3/2}, δ the normal approach; curvature sums A, B [1/m] > 0."""
    a_small, _, alpha, kk, _ = _coefficients(table, du, A, B)
    return 2.0 * math.pi / 3.0 * estar * math.sqrt(alpha / a_small) / kk**1.5


@numba.njit(cache=True, nogil=True)
def hertz_contact(table, du, A, B, estar, delta):
    """(N [N], a [m] along x, b [m] along y) at the normal approach δ [m] > 0.

    From δ = A'·a_major²·K/α directly: a_major = √(δα/(A'K)), N = (2π/3) E* A' a_major³/α.
    """
    a_small, kp, alpha, kk, major_x = _coefficients(table, du, A, B)
    major = math.sqrt(delta * alpha / (a_small * kk))
    load = 2.0 * math.pi / 3.0 * estar * a_small * major**3 / alpha
    if major_x:
        return load, major, kp * major
    return load, kp * major, major


@numba.njit(cache=True, nogil=True)
def hertz_patch(table, du, A, B, estar, load):
    """(a [m] along x, b [m] along y, δ [m], p0 [Pa]) of the patch carrying ``load`` N > 0."""
    a_small, kp, alpha, kk, major_x = _coefficients(table, du, A, B)
    major = (3.0 * load * alpha / (2.0 * math.pi * a_small * estar)) ** (1.0 / 3.0)
    minor = kp * major
    delta = a_small * major * major * kk / alpha
    p0 = 3.0 * load / (2.0 * math.pi * major * minor)
    if major_x:
        return major, minor, delta, p0
    return minor, major, delta, p0


def hertz(
    A: float, B: float, shear_modulus: float, poisson: float, load: float
) -> tuple[float, float, float, float]:
    """(a, b, δ, p0) [m, m, m, Pa] of a Hertz contact under ``load`` [N] (Python entry point)."""
    for name, value in (("A", A), ("B", B), ("load", load)):
        require_positive(name, value)
    table, du = hertz_table()
    a, b, delta, p0 = hertz_patch(table, du, A, B, elastic_modulus(shear_modulus, poisson), load)
    return float(a), float(b), float(delta), float(p0)

"""Kalker's creepage coefficients C11, C22, C23 of linear rolling-contact theory.

Values: J.J. Kalker, "Three-dimensional elastic bodies in rolling contact" (Kluwer, 1990),
Table E.3 (first published in Kalker's 1967 thesis), for ν = 0, 0.25, 0.5 and a/b = 0.1 … 1
(upper block) and b/a = 1 … 0.1 (lower block), a the semi-axis along the rolling direction. The
numbers were checked against the copy of that table in CONTACT (E.A.H. Vollebregt, eve70a/CONTACT,
src/m_hertz.f90, subroutine linrol). Between rows the coefficients are interpolated linearly in
g = min(a/b, b/a); in ν, 1/C is interpolated by the parabola through ν = 0, 0.25, 0.5 (1/C is
close to linear in ν, e.g. C11 → π²/(4(1 − ν)) for a ≪ b). Below g = 0.1 Kalker's asymptotic
expressions for g → 0 (same table) give the trend, scaled to meet the table at g = 0.1.

Linear theory, forces on the wheel (body 1) with creepages of wheel minus rail velocity:
Fx = −G a b C11 ξx,  Fy = −G a b (C22 ξy + √(ab) C23 φ).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# rows g = 0.1 … 1.0; columns (C11, C22, C23) × (ν = 0, 0.25, 0.5)
_A_LESS_B = np.array(
    [
        [2.51, 3.31, 4.85, 2.51, 2.52, 2.53, 0.334, 0.473, 0.731],
        [2.59, 3.37, 4.81, 2.59, 2.63, 2.66, 0.483, 0.603, 0.809],
        [2.68, 3.44, 4.80, 2.68, 2.75, 2.81, 0.607, 0.715, 0.889],
        [2.78, 3.53, 4.82, 2.78, 2.88, 2.98, 0.720, 0.823, 0.977],
        [2.88, 3.62, 4.83, 2.88, 3.01, 3.14, 0.827, 0.929, 1.07],
        [2.98, 3.72, 4.91, 2.98, 3.14, 3.31, 0.930, 1.03, 1.18],
        [3.09, 3.81, 4.97, 3.09, 3.28, 3.48, 1.03, 1.14, 1.29],
        [3.19, 3.91, 5.05, 3.19, 3.41, 3.65, 1.13, 1.25, 1.40],
        [3.29, 4.01, 5.12, 3.29, 3.54, 3.82, 1.23, 1.36, 1.51],
        [3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63],
    ]
)
_B_LESS_A = np.array(  # rows b/a = 0.1 … 1.0
    [
        [10.7, 11.7, 12.9, 10.7, 12.8, 16.0, 12.2, 14.6, 18.0],
        [6.96, 7.78, 8.82, 6.96, 8.14, 9.79, 5.72, 6.63, 7.89],
        [5.57, 6.34, 7.34, 5.57, 6.40, 7.51, 3.79, 4.32, 5.01],
        [4.84, 5.57, 6.57, 4.84, 5.48, 6.31, 2.88, 3.24, 3.70],
        [4.37, 5.10, 6.11, 4.37, 4.90, 5.56, 2.35, 2.62, 2.96],
        [4.06, 4.78, 5.80, 4.06, 4.50, 5.04, 2.01, 2.23, 2.50],
        [3.82, 4.54, 5.58, 3.82, 4.21, 4.67, 1.76, 1.95, 2.18],
        [3.65, 4.36, 5.42, 3.65, 3.99, 4.39, 1.58, 1.75, 1.94],
        [3.51, 4.22, 5.30, 3.51, 3.81, 4.16, 1.44, 1.59, 1.77],
        [3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63],
    ]
)
TABLE = np.stack((_A_LESS_B, _B_LESS_A))
TABLE.flags.writeable = False


@numba.njit(cache=True, nogil=True)
def _in_nu(c0, c1, c2, nu):
    """Parabola through (0, 1/c0), (0.25, 1/c1), (0.5, 1/c2) evaluated at ν, inverted."""
    inv = (
        (nu - 0.25) * (nu - 0.5) / 0.125 / c0
        - nu * (nu - 0.5) / 0.0625 / c1
        + nu * (nu - 0.25) / 0.125 / c2
    )
    return 1.0 / inv


@numba.njit(cache=True, nogil=True)
def _asymptotes(case, g, nu):
    """Kalker's g → 0 asymptotes of (C11, C22, C23); case 0: a ≪ b, case 1: b ≪ a."""
    if case == 0:
        c11 = math.pi**2 / (4.0 * (1.0 - nu))
        c22 = math.pi**2 / 4.0
        c23 = math.pi * math.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (math.log(16.0 / g) - 5.0))
        return c11, c22, c23
    lam = math.log(16.0 / g**2)
    c11 = 2.0 * math.pi / ((lam - 2.0 * nu) * g) * (1.0 + (3.0 - math.log(4.0)) / (lam - 2.0 * nu))
    den = (1.0 - nu) * lam + 2.0 * nu
    c22 = 2.0 * math.pi / g * (1.0 + (1.0 - nu) * (3.0 - math.log(4.0)) / den) / den
    c23 = 2.0 * math.pi / (3.0 * g**1.5 * ((1.0 - nu) * lam - 2.0 + 4.0 * nu))
    return c11, c22, c23


@numba.njit(cache=True, nogil=True)
def _interpolated(case, i, f, c, nu):
    """Coefficient c (0: C11, 1: C22, 2: C23) between rows i and i + 1 (weight f) at ν."""
    lo = TABLE[case, i]
    hi = TABLE[case, i + 1]
    j = 3 * c
    return _in_nu(
        lo[j] + f * (hi[j] - lo[j]),
        lo[j + 1] + f * (hi[j + 1] - lo[j + 1]),
        lo[j + 2] + f * (hi[j + 2] - lo[j + 2]),
        nu,
    )


@numba.njit(cache=True, nogil=True)
def kalker_coefficients(a_over_b, nu):
    """(C11, C22, C23) [-] for the semi-axis ratio a/b (a along rolling) and Poisson's ratio ν."""
    case = 0 if a_over_b <= 1.0 else 1
    g = a_over_b if case == 0 else 1.0 / a_over_b
    t = max(10.0 * g - 1.0, 0.0)  # row position 0 … 9
    i = min(int(t), 8)
    f = t - i
    c11 = c22 = c23 = 0.0
    for c in range(3):  # a loop index, not literals: one compiled specialisation, not three
        value = _interpolated(case, i, f, c, nu)
        if c == 0:
            c11 = value
        elif c == 1:
            c22 = value
        else:
            c23 = value
    if g < 0.1:
        # the asymptotes, scaled to meet the table at g = 0.1 (unscaled they miss it by <= 6 %)
        a11, a22, a23 = _asymptotes(case, g, nu)
        b11, b22, b23 = _asymptotes(case, 0.1, nu)
        return a11 / b11 * c11, a22 / b22 * c22, a23 / b23 * c23
    return c11, c22, c23


# C33 of the same table (Kalker 1990, Table E.3): rows g = 0.1 … 1.0, columns ν = 0, 0.25, 0.5;
# upper block a/b = g, lower block b/a = g. Cross-checked against a second published copy of the
# table (one with all four coefficients), whose C11, C22, C23 equal the ones above.
_C33 = np.array(
    [
        [
            [6.42, 8.28, 11.7],
            [3.46, 4.27, 5.66],
            [2.49, 2.96, 3.72],
            [2.02, 2.32, 2.77],
            [1.74, 1.93, 2.22],
            [1.56, 1.68, 1.86],
            [1.43, 1.50, 1.60],
            [1.34, 1.37, 1.42],
            [1.27, 1.27, 1.27],
            [1.21, 1.19, 1.16],
        ],
        [
            [0.795, 0.526, 0.228],
            [0.828, 0.601, 0.341],
            [0.868, 0.674, 0.446],
            [0.912, 0.747, 0.549],
            [0.958, 0.819, 0.650],
            [1.01, 0.892, 0.751],
            [1.05, 0.965, 0.852],
            [1.10, 1.04, 0.954],
            [1.16, 1.11, 1.06],
            [1.21, 1.19, 1.16],
        ],
    ]
)
_C33.flags.writeable = False


@numba.njit(cache=True, nogil=True)
def kalker_c33(a_over_b, nu):
    """Kalker's spin-moment coefficient C33 [-] (Mz = −G (ab)² C33 φ at small spin), interpolated
    as :func:`kalker_coefficients` (linearly in g = min(a/b, b/a), 1/C by a parabola in ν).

    Below g = 0.1: for a ≪ b Kalker's asymptote C33 ∝ 1/g (π²/(16(1 − ν) g)), scaled to meet
    the table; for b ≪ a the value at g = 0.1 (no asymptote is used there: an approximation).
    """
    case = 0 if a_over_b <= 1.0 else 1
    g = a_over_b if case == 0 else 1.0 / a_over_b
    t = max(10.0 * g - 1.0, 0.0)
    i = min(int(t), 8)
    f = t - i
    lo = _C33[case, i]
    hi = _C33[case, i + 1]
    c33 = _in_nu(
        lo[0] + f * (hi[0] - lo[0]), lo[1] + f * (hi[1] - lo[1]), lo[2] + f * (hi[2] - lo[2]), nu
    )
    if g < 0.1 and case == 0:
        c33 *= 0.1 / g
    return c33

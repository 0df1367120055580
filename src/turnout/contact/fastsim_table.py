"""FASTSIM's forces tabulated once, for time stepping: a compiled multilinear lookup.

Why a table: one direct :func:`~turnout.contact.fastsim.fastsim` call on the default grid costs
~16 µs, and a step of the vehicle has 8 wheels with up to 2 contacts each within ~30 µs; a
lookup costs ~0.2 µs (benchmarks/fastsim.py).

Normalisation (that of Kalker's simplified theory): with the creepage groups

    ux = G a b C11 ξx/(μN),  uy = G a b C22 ξy/(μN),  uφ = G a b √(ab) C23 φ/(μN),

FASTSIM's Fx/(μN), Fy/(μN) and Mz/(μN √(ab)) depend on (ux, uy, uφ) and a/b only: the
flexibilities turn the creepages into traction slopes 3ux μN/(8a²b), 3uy μN/(8a²b) and
4uφ μN/(πa³b), and the bound scales with μN/(ab); G, ν and the C's drop out (ν only enters
through the C's the caller passes). In the linear range Fx/(μN) = −ux, Fy/(μN) = −(uy + uφ).

Coordinates: the symmetries (ξx, ξy, φ) → (−ξx, ξy, φ): (−Fx, Fy, Mz) and (ξx, ξy, φ) → (ξx,
−ξy, −φ): (Fx, −Fy, −Mz) fold every point into ux, uy >= 0. There the creepage vector
u = (ux, uy, λuφ), the spin weighted by :func:`spin_weight`, is written as its length r = |u|
compressed to s = 1 − 1/√(1 + r) ∈ [0, 1] (s = 1 is infinite creepage, full sliding, tabulated
too; the square root because beyond saturation the forces approach full sliding only like
r^−½ … r^−1, near linear in s), its polar angle θ ∈ [0, π] from the +λuφ axis, on nodes that
crowd at the poles (θ = π(1 − cos πτ)/2, τ uniform), and its azimuth ψ ∈ [0, π/2] from +ux
towards +uy; a/b is an axis in log(a/b). Direction and magnitude axes, rather than three
creepage axes, because in saturation the forces depend on the direction of the creepage only,
which a compressed axis per component would distort. Outside the a/b range the lookup clamps
to its edge. Accuracy against direct FASTSIM on the same grid: see tests/contact/
test_fastsim.py (measured within 0.75 % of μN at 99 % of random points, the worst 3 %, where
the forces turn sharply with the share of spin in the creepage or at corners of FASTSIM's
curves, which the multilinear interpolation rounds).

Storage: the table (2.0 MB, built in ~7 s on a shared 2-core machine) is kept in the
``contact`` kind of :mod:`turnout.cache`, keyed by the traction bound, FASTSIM's grid, the
table's axes and :data:`TABLE_FORMAT`; the cache checks its checksum on every read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from turnout import cache
from turnout.contact.fastsim import (
    DEFAULT_CELLS,
    DEFAULT_STRIPS,
    ELLIPTIC,
    PARABOLIC,
    fastsim_slopes,
)
from turnout.errors import InputError
from turnout.validation import require_choice, require_positive_int

TABLE_FORMAT = 1
"""Layout version of the tabulated data: bump it when the axes or their meaning change."""

DEFAULT_AB_RANGE = (0.1, 10.0)
DEFAULT_N_AB = 13
DEFAULT_N_S = 33
DEFAULT_N_THETA = 49
DEFAULT_N_PSI = 13
_HUGE = 1.0e9  # the r of s = 1: full sliding to 1e-9 of μN


@numba.njit(cache=True, nogil=True)
def spin_weight(a_over_b):
    """λ(a/b): the weight of uφ against ux, uy in the table's creepage vector (ux, uy, λuφ).

    The spin's traction slopes, 4uφ μN/(πa³b) times y or x, against the translational
    3u μN/(8a²b) are (32/3π)(b/a) uφ ŷ in x and (32/3π) uφ x̂ in y (x̂ = x/a, ŷ = y/b): spin
    competes with ux, uy when λuφ ~ u. Weighted so, the forces turn over an O(1) angle of the
    creepage direction; unweighted, Mz at a/b = 0.1 changes sign within ±2° of pure lateral
    creepage, far below any practical angular grid.
    """
    return 32.0 / (3.0 * math.pi) * math.sqrt(1.0 + 1.0 / (a_over_b * a_over_b))


@numba.njit(cache=True, nogil=True)
def fastsim_normalised(ux, uy, uphi, a_over_b, bound, n_strips, n_cells):
    """FASTSIM's (Fx/(μN), Fy/(μN), Mz/(μN √(ab))) for the creepage groups (ux, uy, uφ) and the
    semi-axis ratio a/b (see the module doc)."""
    a = math.sqrt(a_over_b)  # any size will do; this one has √(ab) = 1
    b = 1.0 / a
    base = a * a * b
    return fastsim_slopes(
        3.0 * ux / (8.0 * base),
        3.0 * uy / (8.0 * base),
        4.0 * uphi / (math.pi * a * base),
        1.0,
        a,
        b,
        bound,
        n_strips,
        n_cells,
    )


@numba.njit(cache=True, nogil=True)
def _build(data, log_ab0, dlog_ab, bound, n_strips, n_cells):
    n_ab, n_s, n_theta, n_psi = data.shape[0], data.shape[1], data.shape[2], data.shape[3]
    dpsi = 0.5 * math.pi / (n_psi - 1)
    for q in range(n_ab):
        ab = math.exp(log_ab0 + q * dlog_ab)
        weight = spin_weight(ab)
        for i in range(n_s):
            s = i / (n_s - 1)
            r = _HUGE if i == n_s - 1 else 1.0 / ((1.0 - s) * (1.0 - s)) - 1.0
            for j in range(n_theta):
                theta = 0.5 * math.pi * (1.0 - math.cos(math.pi * j / (n_theta - 1)))
                st = math.sin(theta)
                ct = math.cos(theta)
                for k in range(n_psi):
                    if i == 0:
                        fx = fy = mz = 0.0
                    elif (j == 0 or j == n_theta - 1) and k > 0:  # a pole: ψ is void
                        fx = data[q, i, j, 0, 0]
                        fy = data[q, i, j, 0, 1]
                        mz = data[q, i, j, 0, 2]
                    else:
                        psi = k * dpsi
                        ux = r * st * math.cos(psi)
                        uy = r * st * math.sin(psi)
                        if j == 0 or j == n_theta - 1:
                            ux = uy = 0.0
                        fx, fy, mz = fastsim_normalised(
                            ux, uy, r * ct / weight, ab, bound, n_strips, n_cells
                        )
                    data[q, i, j, k, 0] = fx
                    data[q, i, j, k, 1] = fy
                    data[q, i, j, k, 2] = mz


@numba.njit(cache=True, nogil=True)
def _axis(value, n):
    """(cell index, weight) of ``value`` in grid units on an axis of n nodes, clamped."""
    v = min(max(value, 0.0), n - 1.0)
    i = min(int(v), n - 2)
    return i, v - i


@numba.njit(cache=True, nogil=True)
def lookup_normalised(data, log_ab0, dlog_ab, ux, uy, uphi, a_over_b):
    """Multilinear interpolation of the table ``data`` [n_ab, n_s, n_θ, n_ψ, 3] at (ux, uy, uφ,
    a/b): (Fx/(μN), Fy/(μN), Mz/(μN √(ab)))."""
    sign_x = 1.0
    if ux < 0.0:
        ux = -ux
        sign_x = -1.0
    sign_y = 1.0
    if uy < 0.0:
        uy = -uy
        uphi = -uphi
        sign_y = -1.0
    uphi *= spin_weight(a_over_b)
    r = math.sqrt(ux * ux + uy * uy + uphi * uphi)
    if r == 0.0:
        return 0.0, 0.0, 0.0
    n_ab, n_s, n_theta, n_psi = data.shape[0], data.shape[1], data.shape[2], data.shape[3]
    q, fq = _axis((math.log(a_over_b) - log_ab0) / dlog_ab, n_ab)
    i, fi = _axis((1.0 - 1.0 / math.sqrt(1.0 + r)) * (n_s - 1), n_s)
    # θ's nodes crowd at the poles (Chebyshev-like): a small translational creepage against a
    # large spin turns the forces within a few degrees of the uφ axis
    cos_theta = min(max(uphi / r, -1.0), 1.0)
    tau = math.acos(1.0 - 2.0 * math.acos(cos_theta) / math.pi) / math.pi
    j, fj = _axis(tau * (n_theta - 1), n_theta)
    k, fk = _axis(math.atan2(uy, ux) / (0.5 * math.pi) * (n_psi - 1), n_psi)
    fx = fy = mz = 0.0
    for corner in range(16):
        dq = corner & 1
        di = (corner >> 1) & 1
        dj = (corner >> 2) & 1
        dk = corner >> 3
        w = (
            (fq if dq else 1.0 - fq)
            * (fi if di else 1.0 - fi)
            * (fj if dj else 1.0 - fj)
            * (fk if dk else 1.0 - fk)
        )
        fx += w * data[q + dq, i + di, j + dj, k + dk, 0]
        fy += w * data[q + dq, i + di, j + dj, k + dk, 1]
        mz += w * data[q + dq, i + di, j + dj, k + dk, 2]
    return sign_x * fx, sign_y * fy, sign_y * mz


@numba.njit(cache=True, nogil=True)
def fastsim_tabulated(
    xi_x, xi_y, spin, load, a, b, mu, shear_modulus, c11, c22, c23, data, log_ab0, dlog_ab
):
    """(Fx, Fy) [N] and Mz [N m] on the wheel from the FASTSIM table; the arguments of
    :func:`turnout.contact.creep.polach` (same units and signs) followed by the table's
    :meth:`FastsimTable.kernel_args`."""
    if load <= 0.0 or mu <= 0.0:
        return 0.0, 0.0, 0.0
    mun = mu * load
    c = math.sqrt(a * b)
    gab = shear_modulus * a * b / mun
    fx, fy, mz = lookup_normalised(
        data, log_ab0, dlog_ab, gab * c11 * xi_x, gab * c22 * xi_y, gab * c * c23 * spin, a / b
    )
    return mun * fx, mun * fy, mun * c * mz


@dataclass(frozen=True, eq=False)
class FastsimTable:
    """FASTSIM's normalised forces on an (a/b, s, θ, ψ) grid (see the module doc).

    ``data`` [n_ab, n_s, n_θ, n_ψ, 3]: Fx/(μN), Fy/(μN), Mz/(μN √(ab)); log(a/b) of row q is
    ``log_ab0 + q·dlog_ab``. Evaluate with :meth:`forces` (Python) or pass :meth:`kernel_args`
    after the contact arguments of :func:`fastsim_tabulated` inside compiled code.
    """

    data: np.ndarray
    log_ab0: float
    dlog_ab: float
    bound: int
    n_strips: int
    n_cells: int

    @property
    def ab_range(self) -> tuple[float, float]:
        """Smallest and largest tabulated a/b."""
        n_ab = self.data.shape[0]
        return math.exp(self.log_ab0), math.exp(self.log_ab0 + (n_ab - 1) * self.dlog_ab)

    def kernel_args(self) -> tuple[np.ndarray, float, float]:
        """(data, log_ab0, dlog_ab): the table's trailing arguments of the compiled lookups."""
        return self.data, self.log_ab0, self.dlog_ab

    def forces(
        self,
        xi_x: float,
        xi_y: float,
        spin: float,
        load: float,
        a: float,
        b: float,
        mu: float,
        shear_modulus: float,
        c11: float,
        c22: float,
        c23: float,
    ) -> tuple[float, float, float]:
        """(Fx, Fy) [N], Mz [N m] on the wheel: :func:`fastsim_tabulated` from Python."""
        fx, fy, mz = fastsim_tabulated(
            float(xi_x), float(xi_y), float(spin), float(load), float(a), float(b), float(mu),
            float(shear_modulus), float(c11), float(c22), float(c23),
            self.data, self.log_ab0, self.dlog_ab,
        )  # fmt: skip
        return float(fx), float(fy), float(mz)


@dataclass(frozen=True)
class FastsimGrid:
    """What a FASTSIM table is built with: the traction ``bound``, FASTSIM's own grid
    (``n_strips`` × ``n_cells``), a/b over ``ab_range`` in ``n_ab`` log-uniform nodes and
    ``n_s`` × ``n_theta`` × ``n_psi`` creepage nodes (checked when made)."""

    bound: int = PARABOLIC
    n_strips: int = DEFAULT_STRIPS
    n_cells: int = DEFAULT_CELLS
    ab_range: tuple[float, float] = DEFAULT_AB_RANGE
    n_ab: int = DEFAULT_N_AB
    n_s: int = DEFAULT_N_S
    n_theta: int = DEFAULT_N_THETA
    n_psi: int = DEFAULT_N_PSI

    def __post_init__(self) -> None:
        require_choice("bound", self.bound, (PARABOLIC, ELLIPTIC))
        require_positive_int("n_strips", self.n_strips)
        require_positive_int("n_cells", self.n_cells)
        for name in ("n_ab", "n_s", "n_theta", "n_psi"):
            n = getattr(self, name)
            if require_positive_int(name, n) < 2:
                raise InputError(name, n, "at least 2 nodes")
        low, high = (float(v) for v in self.ab_range)
        if not 0.0 < low < high:
            raise InputError("ab_range", self.ab_range, "(low, high) with 0 < low < high")

    @property
    def log_ab0(self) -> float:
        return math.log(self.ab_range[0])

    @property
    def dlog_ab(self) -> float:
        return (math.log(self.ab_range[1]) - self.log_ab0) / (self.n_ab - 1)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (self.n_ab, self.n_s, self.n_theta, self.n_psi)


def build_fastsim_table(grid: FastsimGrid | None = None) -> FastsimTable:
    """Tabulate FASTSIM on ``grid`` (default :class:`FastsimGrid`: the parabolic bound)."""
    grid = grid or FastsimGrid()
    data = np.empty((*grid.shape, 3))
    _build(data, grid.log_ab0, grid.dlog_ab, grid.bound, grid.n_strips, grid.n_cells)
    data.flags.writeable = False
    return FastsimTable(data, grid.log_ab0, grid.dlog_ab, grid.bound, grid.n_strips, grid.n_cells)


def cached_fastsim_table(
    bound: int = PARABOLIC, grid: FastsimGrid | None = None, cache_dir: Path | None = None
) -> FastsimTable:
    """:func:`build_fastsim_table` kept in the ``contact`` kind of :mod:`turnout.cache` (or in
    ``cache_dir``): read back when the same table was built before, else built and stored.
    ``grid`` defaults to :class:`FastsimGrid` with ``bound``."""
    grid = grid or FastsimGrid(bound=bound)
    key = cache.digest(
        "fastsim-table",
        str(TABLE_FORMAT),
        cache.array_digest(
            (grid.bound, grid.n_strips, grid.n_cells, *grid.shape), (grid.log_ab0, grid.dlog_ab)
        ),
    )

    def decode(entry: cache.Entry) -> FastsimTable:
        data = entry.arrays["data"]
        if data.shape != (*grid.shape, 3):
            raise ValueError(f"a table of shape {data.shape}, not {(*grid.shape, 3)}")
        data.flags.writeable = False
        return FastsimTable(
            data, grid.log_ab0, grid.dlog_ab, grid.bound, grid.n_strips, grid.n_cells
        )

    stored = cache.load_as("contact", key, decode, cache_dir)
    if stored is not None:
        return stored
    table = build_fastsim_table(grid)
    meta = {
        "bound": grid.bound, "n_strips": grid.n_strips, "n_cells": grid.n_cells,
        "format": TABLE_FORMAT,
    }  # fmt: skip
    cache.store("contact", key, {"data": table.data}, meta=meta, folder=cache_dir)
    return table

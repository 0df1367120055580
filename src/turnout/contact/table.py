"""Precomputed contact geometry on a (Δy, φ) grid with a compiled bilinear lookup.

Why roll is a table axis and not folded into the vertical shift: on the conformal S1002/UIC60
tread the relative lateral curvature of the profiles is only ~0.2 1/m, so a roll of 1 mrad moves
the contact point by φ/(2B) ≈ 5 mm and changes the rolling radius and the contact angle; a
vertical shift cannot represent that. The vertical approach Δz, by contrast, only subtracts from
the separation (rigid profiles), so it needs no axis.

Lookup. For each candidate slot the fields of :mod:`turnout.contact.geometry` are interpolated
bilinearly over the grid corners where that slot is valid, with the weights renormalised; the
VALID field returns the summed weight of those corners (0…1). Callers multiply the slot's
contact force by it, which fades a valley that appears or disappears, or that changes slot at the
tread/flange split, over one grid cell instead of switching it on abruptly. Within a valley the
contact point can jump (the classic S1002/UIC60 jumps); the table then blends across one cell.
Outside the grid the lookup clamps to the edge and returns status 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from turnout import cache
from turnout.contact.geometry import N_FIELDS, VALID, candidates_kernel, default_split
from turnout.contact.sampling import SampledProfile
from turnout.errors import InputError
from turnout.validation import require_positive, require_positive_int


@numba.njit(cache=True, nogil=True)
def _build(w, r, wy0, wh, ry0, rh, dy0, ddy, n_dy, phi0, dphi, n_phi, split, data):
    work = np.empty(w.shape[1])
    out = np.empty((2, N_FIELDS))
    for p in range(n_phi):
        for i in range(n_dy):
            candidates_kernel(
                w[0], w[1], wy0, wh, r[0], r[1], r[2], ry0, rh,
                dy0 + i * ddy, phi0 + p * dphi, split, out, work,
            )  # fmt: skip
            for k in range(2):  # explicit copy: slice assignment costs seconds of compile time
                for f in range(N_FIELDS):
                    data[p, i, k, f] = out[k, f]


@numba.njit(cache=True, nogil=True)
def table_lookup(data, dy0, ddy, phi0, dphi, dy, phi, out):
    """Interpolate the table ``data`` (n_phi, n_dy, 2, N_FIELDS) at (dy [m], phi [rad]).

    Fills ``out`` (2, N_FIELDS); ``out[k, VALID]`` is the valid weight of slot k. Returns 0, or 1
    where (dy, phi) lay outside the grid and was clamped to its edge.
    """
    n_phi, n_dy = data.shape[0], data.shape[1]
    status = 0
    t = (dy - dy0) / ddy
    if t < 0.0 or t > n_dy - 1:
        status = 1
        t = min(max(t, 0.0), n_dy - 1.0)
    u = (phi - phi0) / dphi
    if u < 0.0 or u > n_phi - 1:
        status = 1
        u = min(max(u, 0.0), n_phi - 1.0)
    i = min(int(t), n_dy - 2)
    p = min(int(u), n_phi - 2)
    ft = t - i
    fu = u - p
    for k in range(2):
        weight = 0.0
        for f in range(N_FIELDS):
            out[k, f] = 0.0
        for corner in range(4):
            di = corner & 1
            dp = corner >> 1
            wgt = (ft if di else 1.0 - ft) * (fu if dp else 1.0 - fu)
            row = data[p + dp, i + di, k]
            if row[VALID] > 0.0 and wgt > 0.0:
                weight += wgt
                for f in range(VALID):
                    out[k, f] += wgt * row[f]
        if weight > 0.0:
            for f in range(VALID):
                out[k, f] /= weight
        else:
            for f in range(VALID):
                out[k, f] = math.nan
        out[k, VALID] = weight
    return status


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Contact candidates of one wheel/rail profile pair on a (Δy, φ) grid.

    ``data`` [n_phi, n_dy, 2, N_FIELDS]; Δy_i = dy0 + i·ddy [m], φ_p = phi0 + p·dphi [rad];
    ``split`` [m] the wheel's tread/flange split. Evaluate with :meth:`lookup` (Python) or pass
    :meth:`kernel_args` to :func:`table_lookup` inside compiled code.
    """

    data: np.ndarray
    dy0: float
    ddy: float
    phi0: float
    dphi: float
    split: float
    wheel_name: str
    rail_name: str

    @property
    def dy_range(self) -> tuple[float, float]:
        """First and last Δy of the grid [m]."""
        return self.dy0, self.dy0 + self.ddy * (self.data.shape[1] - 1)

    @property
    def phi_range(self) -> tuple[float, float]:
        """First and last φ of the grid [rad]."""
        return self.phi0, self.phi0 + self.dphi * (self.data.shape[0] - 1)

    def kernel_args(self) -> tuple[np.ndarray, float, float, float, float]:
        """(data, dy0, ddy, phi0, dphi): the table's arguments of :func:`table_lookup`."""
        return self.data, self.dy0, self.ddy, self.phi0, self.dphi

    def lookup(self, dy: float, phi: float = 0.0) -> tuple[np.ndarray, int]:
        """((2, N_FIELDS) candidates, status) at (dy [m], phi [rad]); see the module doc."""
        out = np.empty((2, N_FIELDS))
        status = table_lookup(*self.kernel_args(), float(dy), float(phi), out)
        return out, status


def build_table(
    wheel: SampledProfile,
    rail: SampledProfile,
    dy_range: tuple[float, float],
    phi_max: float = 0.02,
    ddy: float = 1.0e-4,
    n_phi: int = 41,
    split: float | None = None,
) -> ContactTable:
    """Tabulate the candidates for Δy in ``dy_range`` [m] every ``ddy`` and φ in ±``phi_max``.

    ``dy_range`` is in the geometry's Δy (wheel origin relative to rail origin); for a centred
    wheelset that is ``layout.wheel_offset − layout.rail_offset(rail)`` (−10.5 mm for the
    Manchester set-up), so ±20 mm about it reaches flange contact (+6.5 mm) and beyond.
    """
    low, high = (float(v) for v in dy_range)
    if not high > low:
        raise InputError("dy_range", dy_range, "(low, high) with high > low")
    ddy = require_positive("ddy", ddy)
    phi_max = require_positive("phi_max", phi_max)
    n_phi = require_positive_int("n_phi", n_phi)
    if n_phi < 2:
        raise InputError("n_phi", n_phi, "at least 2 roll values")
    n_dy = math.ceil((high - low) / ddy - 1e-9) + 1
    split = default_split(wheel) if split is None else float(split)
    dphi = 2.0 * phi_max / (n_phi - 1)
    data = np.empty((n_phi, n_dy, 2, N_FIELDS))
    w = np.stack((wheel.z, wheel.curvature))
    r = np.stack((rail.z, rail.slope, rail.curvature))
    _build(w, r, wheel.y0, wheel.h, rail.y0, rail.h, low, ddy, n_dy, -phi_max, dphi, n_phi,
           split, data)  # fmt: skip
    return ContactTable(data, low, ddy, -phi_max, dphi, split, wheel.name, rail.name)


def cached_table(
    wheel: SampledProfile,
    rail: SampledProfile,
    dy_range: tuple[float, float],
    phi_max: float = 0.02,
    ddy: float = 1.0e-4,
    n_phi: int = 41,
    split: float | None = None,
    cache_dir: Path | None = None,
) -> ContactTable:
    """:func:`build_table` with a disk cache keyed by the sampled profiles and the grid.

    A turnout run builds ~70 tables of the switch, crossing and check rail sections at ~0.1 s
    each, most of them the same in every run; they are read back (~5 ms) instead. The key is a
    digest of both profiles' sampled heights, slopes and curvatures and of the grid; with
    ``cache_dir`` None it is the ``contact`` folder of :mod:`turnout.cache` (under
    $TURNOUT_CACHE_DIR or ~/.cache/turnout), else that folder. A damaged entry is warned about
    and built again.
    """
    grid = (*dy_range, phi_max, ddy, n_phi, math.nan if split is None else split)
    key = cache.array_digest(
        *(a for p in (wheel, rail) for a in ((p.y0, p.h), p.z, p.slope, p.curvature)),
        grid,
    )

    def decode(entry: cache.Entry) -> ContactTable:
        n_dy = math.ceil((float(dy_range[1]) - float(dy_range[0])) / ddy - 1e-9) + 1
        shape = (n_phi, n_dy, 2, N_FIELDS)
        g, data = entry.arrays["grid"], entry.arrays["data"]
        if data.shape != shape or g.shape != (5,):  # not this grid's table: damaged
            raise ValueError(f"table {data.shape}, grid {g.shape}; expected {shape}, (5,)")
        return ContactTable(
            data, float(g[0]), float(g[1]), float(g[2]), float(g[3]), float(g[4]),
            wheel.name, rail.name,
        )  # fmt: skip

    stored = cache.load_as("contact", key, decode, cache_dir)
    if stored is not None:
        return stored
    table = build_table(wheel, rail, dy_range, phi_max, ddy, n_phi, split)
    grid_out = np.array([table.dy0, table.ddy, table.phi0, table.dphi, table.split])
    cache.store("contact", key, {"grid": grid_out, "data": table.data}, folder=cache_dir)
    return table

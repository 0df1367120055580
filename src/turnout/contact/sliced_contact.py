"""Wheel–rail contact on a rail whose cross-section varies along the track (:class:`RailSlices`).

Method. One :class:`~turnout.contact.table.ContactTable` per slice, all on the same (Δy, φ)
grid, built lazily with the same wheel and cached. At the wheel's track position x between
slices i and i + 1 (weight w of slice i + 1) the two tables are looked up at the wheel's pose and
their candidate fields are blended linearly, per slot k:

* both slots valid: field = (1 − w)·field_i + w·field_{i+1}, VALID = (1 − w)·v_i + w·v_{i+1};
* valid in one table only: that table's fields, VALID = its weight share (so a valley that
  appears between two slices fades in over the slice interval rather than switching on).

Approximation. This equals the contact of the profile :meth:`RailSlices.profile_at` (x) where
the contact point moves little between the two slices: the separation of a rigid pose is then
linear in the rail's height under the contact point, which both slice rules interpolate linearly
(exactly so for a vertical shift, e.g. a crossing nose rising 1:10). Where the lowest valley
jumps between slices (a wheel handing over from wing rail to nose), the blend averages two
different contact points. Measured against the direct search on ``profile_at(x)`` (S1002,
mid-slice positions, |φ| <= 10 mrad, 0.05 mm sampling, 0.1 mm Δy grid): cross_nose (vertical
shift) separation within 5 nm; wing_rail (1 mm lateral shift per slice) within 1.4 µm, median
0.35 µm; cross+wing (20–40 mm slice spacing, handover between the two heads) median 0.06 µm,
95th percentile 38 µm, worst 1.3 mm where the lowest valley switches head between the two
slices — there, slices closer together than the handover length are needed.

Compiled use. :meth:`SlicedContact.kernel_args` gives (positions, data, dy0, ddy, phi0, dphi,
htab, hdu, ftab, params, surfaces) with ``data`` (n_slices, n_phi, n_dy, 2, N_FIELDS) and the
slices' sampled surfaces for the Kik–Piotrowski normal contact (:mod:`~turnout.contact.kp_step`);
:func:`sliced_wheel_contact` takes them, then (side, speed, curvature, x, ws, rail, cand, total,
geo, work, kw) and fills ``cand`` (2, N_CAND) and ``total`` (N_TOTAL) exactly as
:func:`~turnout.contact.wheel_rail.wheel_contact`, whose physics
(:func:`~turnout.contact.wheel_rail.contact_forces`) it applies to the blended geometry.
Status: bit 1 (value 1) the pose was outside the tables' (Δy, φ) grid, bit 2 (value 2) x was
outside the slices' range and the end slice was used.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from turnout.contact.geometry import (
    GAMMA,
    N_FIELDS,
    VALID,
    Y_RAIL,
    Z_RAIL,
    candidates_array,
    default_split,
)
from turnout.contact.hertz import hertz_table
from turnout.contact.kp_step import KPSurfaces, kp_patches, kp_surfaces, kp_work, set_rail
from turnout.contact.model import Material, contact_params, tangential_data
from turnout.contact.profiles import Profile
from turnout.contact.sampling import SampledProfile, sample
from turnout.contact.slices import RailSlices
from turnout.contact.table import ContactTable, cached_table, table_lookup
from turnout.contact.wheel_rail import (
    CONFORMAL,
    N_CAND,
    N_RAIL,
    N_TOTAL,
    N_WS,
    NORMAL_KP,
    P_B,
    P_ESTAR,
    P_NORMAL,
    P_R0,
    P_YRAIL,
    RAIL_DY,
    RAIL_DZ,
    RAIL_PHI,
    T_STATUS,
    WS_PHI,
    WS_PSI,
    WS_Y,
    WS_Z,
    contact_forces,
    contact_frame,
)
from turnout.contact.wheelset import Layout, pose_kernel
from turnout.errors import InputError
from turnout.validation import require_positive


@numba.njit(cache=True, nogil=True)
def window_lookup(x_a, x_b, data_a, data_b, dy0, ddy, phi0, dphi, x, dy, phi, out, work):
    """Blended candidates (2, N_FIELDS) into ``out`` at ``x`` [m] between the slices at
    ``x_a`` < ``x_b`` with tables ``data_a``, ``data_b`` (x outside clamps to the nearer one;
    ``data_b`` unused where ``x_b`` <= ``x_a``: a single slice), pose (dy [m], phi [rad]);
    ``work`` (2, N_FIELDS) scratch. Returns the table status (bit 1: pose off the grid)."""
    status = table_lookup(data_a, dy0, ddy, phi0, dphi, dy, phi, out)
    if x_b <= x_a:
        return status
    w = min(max((x - x_a) / (x_b - x_a), 0.0), 1.0)
    if w == 0.0:
        return status
    status |= table_lookup(data_b, dy0, ddy, phi0, dphi, dy, phi, work)
    for k in range(2):
        blend_slot(out, work, k, w, out)
    return status


@numba.njit(cache=True, nogil=True)
def blend_slot(geo_a, geo_b, k, w, out):
    """Slot ``k`` of two slices' candidates ``geo_a``, ``geo_b`` (2, N_FIELDS) blended with the
    weight ``w`` of b into ``out[k]`` (``out`` may be ``geo_a``; ``geo_b`` unread where w <= 0):
    both valid, linearly; valid in one only, that one's fields; VALID the blended weight."""
    va = geo_a[k, VALID]
    if w <= 0.0:
        for f in range(N_FIELDS):
            out[k, f] = geo_a[k, f]
        return
    vb = geo_b[k, VALID]
    if va > 0.0 and vb > 0.0:
        for f in range(VALID):
            out[k, f] = (1.0 - w) * geo_a[k, f] + w * geo_b[k, f]
    elif vb > 0.0:
        for f in range(VALID):
            out[k, f] = geo_b[k, f]
    else:
        for f in range(VALID):
            out[k, f] = geo_a[k, f]
    out[k, VALID] = (1.0 - w) * va + w * vb


@numba.njit(cache=True, nogil=True)
def sliced_lookup(positions, data, dy0, ddy, phi0, dphi, x, dy, phi, out, work):
    """Blended candidates (2, N_FIELDS) into ``out`` at track position ``x`` [m] and pose
    (dy [m], phi [rad]); ``work`` (2, N_FIELDS) scratch. Returns the status (module doc)."""
    n = positions.size
    if n == 1:
        return table_lookup(data[0], dy0, ddy, phi0, dphi, dy, phi, out)
    status = 0
    if x < positions[0] or x > positions[n - 1]:
        status = 2
    i = np.searchsorted(positions, x, side="right") - 1
    i = min(max(i, 0), n - 2)
    return status | window_lookup(
        positions[i], positions[i + 1], data[i], data[i + 1], dy0, ddy, phi0, dphi, x, dy, phi,
        out, work,
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def sliced_wheel_contact(
    positions,
    data,
    dy0,
    ddy,
    phi0,
    dphi,
    htab,
    hdu,
    ftab,
    params,
    surfaces,
    side,
    speed,
    curvature,
    x,
    ws,
    rail,
    cand,
    total,
    geo,
    work,
    kw,
):
    """Contact of one wheel at track position ``x`` [m] on a sliced rail; fills ``cand``
    (2, N_CAND) and ``total`` (N_TOTAL) as :func:`wheel_contact`; returns the status.

    ``positions … surfaces``: :meth:`SlicedContact.kernel_args` (``surfaces``' rail rows are
    the slices); ``geo`` and ``work`` (2, N_FIELDS) scratch, ``kw`` the Kik–Piotrowski
    scratch (:func:`~turnout.contact.kp_step.kp_work`).
    """
    n = positions.size
    i = 0
    if n > 1:
        i = min(max(np.searchsorted(positions, x, side="right") - 1, 0), n - 2)
    j = min(i + 1, n - 1)
    status = window_wheel_contact(
        positions[i], positions[j], data[i], data[j], dy0, ddy, phi0, dphi, htab, hdu, ftab,
        params, surfaces, i, j, side, speed, curvature, x, ws, rail, cand, total, geo, work, kw,
    )  # fmt: skip
    if n > 1 and (x < positions[0] or x > positions[n - 1]):
        status |= 2
        total[T_STATUS] = status
    return status


@numba.njit(cache=True, nogil=True)
def window_wheel_contact(
    x_a, x_b, data_a, data_b, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, surfaces, ia, ib,
    side, speed, curvature, x, ws, rail, cand, total, geo, work, kw,
):  # fmt: skip
    """:func:`sliced_wheel_contact` between two slices given by their tables (the coupled
    loop's per-pair window, blended as :func:`window_lookup` does) and their rows ``ia``,
    ``ib`` in ``surfaces`` (:class:`~turnout.contact.kp_step.KPSurfaces`, read only for the
    Kik–Piotrowski normal contact); ``geo`` and ``work`` (2, N_FIELDS) scratch (``work``
    holds slice b's own candidates); returns the table status."""
    dy, dz, phi = pose_kernel(
        side, ws[WS_Y], ws[WS_Z], ws[WS_PHI], ws[WS_PSI], params[P_B], params[P_R0],
        params[P_YRAIL], rail[RAIL_DY], rail[RAIL_DZ], rail[RAIL_PHI],
    )  # fmt: skip
    # each slice's own candidates once (``kw.geo_a``; slice b's in ``work``), then each slot
    # blended where its contact lies
    geo_a, geo_b = kw.geo_a, work
    status = table_lookup(data_a, dy0, ddy, phi0, dphi, dy, phi, geo_a)
    two = x_b > x_a
    if two:
        status |= table_lookup(data_b, dy0, ddy, phi0, dphi, dy, phi, geo_b)
    w = min(max((x - x_a) / (x_b - x_a), 0.0), 1.0) if two else 0.0
    yaw = ws[WS_PSI]
    for k in range(2):
        kw.w[k] = w
        blend_slot(geo_a, geo_b, k, w, geo)
        if not two or yaw == 0.0 or geo[k, VALID] <= 0.0:
            continue
        # a yawed wheel's contact point lies x_c off the axle (module doc of wheel_rail): the
        # rail's section there, once (x_c changes by µm with the section's blend)
        lead = contact_frame(
            geo[k, GAMMA], math.tan(geo[k, GAMMA]), 0.0, geo[k, Y_RAIL], geo[k, Z_RAIL], side,
            params, ws, rail,
        )[6]  # fmt: skip
        kw.w[k] = min(max((x + lead - x_a) / (x_b - x_a), 0.0), 1.0)
        blend_slot(geo_a, geo_b, k, kw.w[k], geo)
    if params[P_NORMAL] == NORMAL_KP:
        kp_patches(
            geo, geo_a, geo_b, dz, dy, phi, yaw, params[P_R0], params[P_ESTAR],
            CONFORMAL / params[P_R0], surfaces, ia, ib, kw.w, kw,
        )  # fmt: skip
    contact_forces(
        geo, kw.patches, dz, htab, hdu, ftab, params, side, speed, curvature, ws, rail, cand,
        total,
    )  # fmt: skip
    total[T_STATUS] = status
    return status


class SlicedContact:
    """One wheel profile on a sliced rail, tabulated per slice on a common (Δy, φ) grid.

    ``dy_range`` [m] in the geometry's Δy (wheel origin relative to the rail profile origin);
    default ±``half_range`` about the centred wheelset's Δy = ``layout.wheel_offset −
    rail_offset``. ``rail_offset`` [m] (the rail profile origin's distance from the track
    centre) defaults to the layout's value for the first slice. Tables (every ``ddy`` in Δy,
    ``n_phi`` rolls in ±``phi_max``) are built on first use (~0.1–1 s each) and cached; memory
    is n_slices × n_phi × n_dy × 144 bytes (the defaults: 1.2 MB per slice).
    """

    def __init__(
        self,
        wheel: Profile | SampledProfile,
        slices: RailSlices,
        layout: Layout | None = None,
        material: Material | None = None,
        rail_offset: float | None = None,
        dy_range: tuple[float, float] | None = None,
        half_range: float = 0.02,
        ddy: float = 1.0e-4,
        phi_max: float = 0.02,
        n_phi: int = 21,
        spacing: float = 5.0e-5,
    ) -> None:
        if wheel.kind != "wheel":
            raise InputError("wheel", wheel.name, "a wheel profile")
        self.spacing = require_positive("spacing", spacing)
        self.wheel = wheel if isinstance(wheel, SampledProfile) else sample(wheel, spacing)
        self.slices = slices
        self.layout = layout or Layout()
        self.material = material or Material()
        self.rail_offset = (
            self.layout.rail_offset(slices.profiles[0]) if rail_offset is None else rail_offset
        )
        if dy_range is None:
            centre = self.layout.wheel_offset - self.rail_offset
            half = require_positive("half_range", half_range)
            dy_range = (centre - half, centre + half)
        self.dy_range = (float(dy_range[0]), float(dy_range[1]))
        self.ddy, self.phi_max, self.n_phi = ddy, phi_max, n_phi
        self.split = default_split(self.wheel)
        self._tables: dict[int, ContactTable] = {}
        self._sampled: dict[int, SampledProfile] = {}
        self._stacked: np.ndarray | None = None

    def sampled_rail(self, i: int) -> SampledProfile:
        """Slice ``i`` sampled every ``spacing`` (cached)."""
        if i not in self._sampled:
            self._sampled[i] = sample(self.slices.profiles[i], self.spacing)
        return self._sampled[i]

    def table(self, i: int) -> ContactTable:
        """The contact table of slice ``i`` (built on first use, cached)."""
        if not 0 <= i < len(self.slices):
            raise InputError("slice index", i, f"0 … {len(self.slices) - 1}")
        if i not in self._tables:
            self._tables[i] = cached_table(
                self.wheel, self.sampled_rail(i), self.dy_range, self.phi_max, self.ddy,
                self.n_phi, self.split,
            )  # fmt: skip
        return self._tables[i]

    @property
    def params(self) -> np.ndarray:
        """The ``params`` vector (P_* indices of :mod:`turnout.contact.wheel_rail`)."""
        return contact_params(self.material, self.layout, self.rail_offset)

    def stacked_tables(self) -> np.ndarray:
        """All slices' table data stacked, (n_slices, n_phi, n_dy, 2, N_FIELDS) (builds all)."""
        if self._stacked is None:
            self._stacked = np.ascontiguousarray(
                np.stack([self.table(i).data for i in range(len(self.slices))])
            )
        return self._stacked

    def samples(self) -> int:
        """The most samples of any slice's sampled profile (the KP surfaces' row length)."""
        return max(math.floor(p.width / self.spacing + 1e-9) + 1 for p in self.slices.profiles)

    def surfaces(self, rows: tuple[int, ...] | None = None) -> KPSurfaces:
        """The Kik–Piotrowski surfaces of the slices ``rows`` (all by default) in that order,
        empty (one unfilled row) when the material's normal model is Hertz."""
        if self.material.normal == "hertz":
            return kp_surfaces(self.wheel, self.split, 1, 1)
        rows = tuple(range(len(self.slices))) if rows is None else rows
        out = kp_surfaces(self.wheel, self.split, len(rows), self.samples())
        for r, i in enumerate(rows):
            set_rail(out, r, self.sampled_rail(i))
        return out

    def kernel_args(
        self,
    ) -> tuple[
        np.ndarray, np.ndarray, float, float, float, float, np.ndarray, float, np.ndarray,
        np.ndarray, KPSurfaces,
    ]:  # fmt: skip
        """(positions, data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, surfaces): the
        leading arguments of :func:`sliced_wheel_contact`."""
        data = self.stacked_tables()
        t = self.table(0)
        htab, hdu = hertz_table()
        return (
            np.ascontiguousarray(self.slices.positions), data, t.dy0, t.ddy, t.phi0, t.dphi,
            htab, hdu, tangential_data(self.material), self.params, self.surfaces(),
        )  # fmt: skip

    def _pair_data(self, x: float) -> tuple[np.ndarray, np.ndarray, KPSurfaces]:
        """Positions, data and surfaces of only the two slices around ``x`` (avoids building
        all)."""
        if len(self.slices) == 1:
            return self.slices.positions, self.table(0).data[None], self.surfaces((0,))
        i, _ = self.slices.interval(x)
        data = np.stack((self.table(i).data, self.table(i + 1).data))
        positions = np.ascontiguousarray(self.slices.positions[i : i + 2])
        return positions, data, self.surfaces((i, i + 1))

    def geometry(self, x: float, dy: float, phi: float = 0.0) -> tuple[np.ndarray, int]:
        """((2, N_FIELDS) blended candidates, status) at ``x`` [m], pose (dy [m], phi [rad])."""
        positions, data, _ = self._pair_data(x)
        t = self.table(0)
        out = np.empty((2, N_FIELDS))
        work = np.empty((2, N_FIELDS))
        status = sliced_lookup(
            positions, data, t.dy0, t.ddy, t.phi0, t.dphi, float(x), float(dy), float(phi),
            out, work,
        )  # fmt: skip
        if float(x) < self.slices.x_range[0] or float(x) > self.slices.x_range[1]:
            status |= 2
        return out, status

    def direct(
        self, x: float, dy: float, phi: float = 0.0, method: str | None = None
    ) -> np.ndarray:
        """(2, N_FIELDS) candidates of the direct search on ``slices.profile_at(x)``: the
        reference the blended tables approximate."""
        rail = sample(self.slices.profile_at(x, method), self.spacing)
        return candidates_array(self.wheel, rail, dy, phi, self.split)

    def evaluate(
        self,
        side: int,
        x: float,
        ws: np.ndarray,
        rail: np.ndarray | None = None,
        *,
        speed: float,
        curvature: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(cand (2, N_CAND), total (N_TOTAL)) of one wheel at track position ``x`` [m]; as
        :meth:`~turnout.contact.model.WheelRailContact.evaluate` (Python entry point)."""
        if side not in (1, -1):
            raise InputError("side", side, "+1 (right) or -1 (left)")
        require_positive("speed", speed)
        ws = np.asarray(ws, dtype=float)
        rail = np.zeros(N_RAIL) if rail is None else np.asarray(rail, dtype=float)
        if ws.shape != (N_WS,) or rail.shape != (N_RAIL,):
            raise InputError("ws, rail", (ws.shape, rail.shape), f"shapes ({N_WS},), ({N_RAIL},)")
        positions, data, surfaces = self._pair_data(x)
        t = self.table(0)
        htab, hdu = hertz_table()
        cand = np.empty((2, N_CAND))
        total = np.empty(N_TOTAL)
        sliced_wheel_contact(
            positions, data, t.dy0, t.ddy, t.phi0, t.dphi, htab, hdu,
            tangential_data(self.material), self.params, surfaces, side, speed,
            curvature, float(x), ws, rail, cand, total, np.empty((2, N_FIELDS)),
            np.empty((2, N_FIELDS)), kp_work(surfaces),
        )  # fmt: skip
        if float(x) < self.slices.x_range[0] or float(x) > self.slices.x_range[1]:
            total[T_STATUS] = int(total[T_STATUS]) | 2
        return cand, total

"""Contact tables of every rail body of a route, for the compiled wheel/rail-body pairs.

Each wheel has two *slots* (pairs), each holding a rail body within reach or none
(:class:`~turnout.simulation.rails.SideTable`), pair p = 2·wheel + slot. A pair's contact is
that of :func:`~turnout.contact.sliced_contact.window_wheel_contact` on its body's varying
cross-section, between the two slices around its x. All slices of all bodies have their table
in one store (``store[table_id]``), on one (Δy, φ) grid: Δy covers the centred wheel ±
``half_range`` widened by the bodies' offsets within the run's reach (a body at offset o lies o
further towards the field side: the wheel's Δy to its profile origin is o smaller). Tables are
built (or read from the disk cache) when a block of steps is about to reach them
(:meth:`ContactTables.prepare`); the store is allocated once and only the rows built are
touched, so memory grows with the tables actually used.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.hertz import hertz_table
from turnout.contact.kp_step import KPSurfaces, kp_surfaces, set_rail
from turnout.contact.model import Material, tangential_data
from turnout.contact.profiles import Profile
from turnout.contact.sliced_contact import SlicedContact
from turnout.contact.wheelset import Layout
from turnout.simulation.rails import RouteRails

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class ContactKernel(NamedTuple):
    """The tables as the compiled step reads them: ``store`` (n_tables, n_phi, n_dy, 2,
    N_FIELDS); body b's slices are ``slice_x`` [body_start[b] : body_start[b + 1]] with their
    tables ``table_id`` there (−1: not built yet); ``grid`` = (dy0, ddy, phi0, dphi); the Hertz
    table, the FASTSIM table's data and the contact's ``params``
    (:mod:`turnout.contact.wheel_rail`); the rail slices' sampled surfaces (rows as the
    tables', filled with them) for the Kik–Piotrowski normal contact (one empty row with
    Hertz)."""

    store: FloatArray
    slice_x: FloatArray
    body_start: IntArray
    table_id: IntArray
    grid: FloatArray
    htab: FloatArray
    hdu: float
    ftab: FloatArray
    params: FloatArray
    surfaces: KPSurfaces


class ContactTables:
    """Contact tables of every body of ``rails`` in one store (module docstring)."""

    def __init__(
        self,
        rails: RouteRails,
        wheel: Profile,
        layout: Layout,
        material: Material,
        offset_range: tuple[float, float] = (0.0, 0.0),
        half_range: float = 0.02,
        ddy: float = 1.0e-4,
        n_phi: int = 21,
    ) -> None:
        self.rails = rails
        centre = layout.wheel_offset - rails.rail_offset_m
        lo = centre - half_range - max(offset_range[1], 0.0)
        hi = centre + half_range - min(offset_range[0], 0.0)
        self.contacts = [
            SlicedContact(
                wheel,
                rails.slices(name),
                layout,
                material,
                rail_offset=rails.rail_offset_m,
                dy_range=(lo, hi),
                ddy=ddy,
                n_phi=n_phi,
            )
            for name in rails.names
        ]
        counts = [len(c.slices) for c in self.contacts]
        self.body_start = np.cumsum([0, *counts]).astype(np.int64)
        self.slice_x = np.concatenate([c.slices.positions for c in self.contacts])
        self.table_id = np.full(self.slice_x.size, -1, dtype=np.int64)
        first = self.contacts[0].table(0)
        # one row per slice: np.empty leaves the rows of unbuilt tables uncommitted
        self.store = np.empty((self.slice_x.size, *first.data.shape))
        c0 = self.contacts[0]
        self.surfaces = (
            kp_surfaces(
                c0.wheel, c0.split, self.slice_x.size, max(c.samples() for c in self.contacts)
            )
            if material.normal != "hertz"
            else kp_surfaces(c0.wheel, c0.split, 1, 1)
        )
        self._store_table(0, 0)
        htab, hdu = hertz_table()
        self._kernel = ContactKernel(
            self.store, self.slice_x, self.body_start, self.table_id,
            np.array([first.dy0, first.ddy, first.phi0, first.dphi]), htab, float(hdu),
            tangential_data(material), self.contacts[0].params, self.surfaces,
        )  # fmt: skip

    @property
    def kernel(self) -> ContactKernel:
        return self._kernel

    @property
    def tables_built(self) -> int:
        """How many slice tables are in the store."""
        return int((self.table_id >= 0).sum())

    def prepare(self, body: IntArray, x_min: FloatArray, x_max: FloatArray) -> None:
        """Build the tables of the slices around ``x_min`` … ``x_max`` on route bodies ``body``."""
        for b, lo, hi in zip(body.tolist(), x_min.tolist(), x_max.tolist(), strict=True):
            x = self.slice_x[self.body_start[b] : self.body_start[b + 1]]
            first = max(int(np.searchsorted(x, lo, side="right")) - 1, 0)
            last = min(int(np.searchsorted(x, hi, side="left")), x.size - 1)
            for i in range(first, last + 1):
                if self.table_id[self.body_start[b] + i] < 0:
                    self._store_table(b, i)

    def _store_table(self, body: int, i: int) -> None:
        row = int(self.body_start[body]) + i
        contact = self.contacts[body]
        self.store[row] = contact.table(i).data
        if contact.material.normal != "hertz":
            set_rail(self.surfaces, row, contact.sampled_rail(i))
        self.table_id[row] = row
        self.contacts[body]._tables.pop(i, None)  # the store holds it now


@numba.njit(cache=True, nogil=True)
def pair_window(ck, body, x, out_ids, out_x):
    """The two slices of route body ``body`` around ``x``: table ids into ``out_ids`` (2,) and
    positions into ``out_x`` (2,) (one slice: the same twice); returns False if a table is
    not built yet."""
    start, end = ck.body_start[body], ck.body_start[body + 1]
    if end - start == 1:
        out_ids[0] = out_ids[1] = ck.table_id[start]
        out_x[0] = out_x[1] = ck.slice_x[start]
        return out_ids[0] >= 0
    positions = ck.slice_x[start:end]
    i = np.searchsorted(positions, x, side="right") - 1
    i = min(max(i, 0), end - start - 2)
    out_ids[0] = ck.table_id[start + i]
    out_ids[1] = ck.table_id[start + i + 1]
    out_x[0] = positions[i]
    out_x[1] = positions[i + 1]
    return out_ids[0] >= 0 and out_ids[1] >= 0


__all__ = ["ContactKernel", "ContactTables", "pair_window"]

"""Assembled wheel–rail contact: profiles + layout + material → the compiled kernels' inputs.

>>> contact = manchester_contact()                         # doctest: +SKIP
>>> cand, total = contact.evaluate(1, state, speed=30.0)  # doctest: +SKIP

Inside a compiled simulation loop call :func:`turnout.contact.wheel_rail.wheels_contact` with
``*contact.kernel_args()`` followed by the per-step arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from turnout.contact.fastsim import ELLIPTIC, PARABOLIC
from turnout.contact.fastsim_table import FastsimTable, cached_fastsim_table
from turnout.contact.geometry import N_FIELDS
from turnout.contact.hertz import elastic_modulus, hertz_table
from turnout.contact.kik_piotrowski import MAX_PATCHES
from turnout.contact.kp_step import N_PATCH
from turnout.contact.profiles import Profile, manchester_rail, manchester_wheel
from turnout.contact.sampling import sample
from turnout.contact.table import ContactTable, build_table
from turnout.contact.wheel_rail import (
    N_CAND,
    N_PARAMS,
    N_RAIL,
    N_TOTAL,
    N_WS,
    NORMAL_HERTZ,
    NORMAL_KP,
    P_B,
    P_ESTAR,
    P_FS_DLOGAB,
    P_FS_LOGAB0,
    P_G,
    P_MU,
    P_NORMAL,
    P_NU,
    P_R0,
    P_TANGENTIAL,
    P_YRAIL,
    TANGENTIAL_FASTSIM,
    TANGENTIAL_POLACH,
    wheel_contact,
)
from turnout.contact.wheelset import Layout
from turnout.errors import InputError
from turnout.validation import require_choice, require_non_negative, require_positive

TANGENTIAL_MODELS = ("fastsim", "polach")
"""The tangential contact models (``[contact] tangential``): Kalker's FASTSIM, tabulated
(:mod:`turnout.contact.fastsim_table`, the default), or Polach's method
(:mod:`turnout.contact.creep`)."""
NORMAL_MODELS = {"hertz": NORMAL_HERTZ, "kik-piotrowski": NORMAL_KP}
"""The normal contact models (``[contact] normal``): a Hertzian ellipse on each candidate (the
default), or the Kik–Piotrowski patches of the profiles' separation near it
(:mod:`turnout.contact.kp_step`; non-Hertzian, several patches per candidate)."""
TRACTION_BOUNDS = {"parabolic": PARABOLIC, "elliptic": ELLIPTIC}
"""FASTSIM's traction bound (``[contact] traction_bound``): Kalker's parabolic one, or the
Hertzian (elliptic) pressure times μ."""


@dataclass(frozen=True)
class Material:
    """Steel on steel: shear modulus G [Pa], Poisson's ratio ν, friction coefficient μ; and the
    tangential model that turns creepage into force on this material (``tangential``, one of
    :data:`TANGENTIAL_MODELS`; ``traction_bound``, FASTSIM's, one of :data:`TRACTION_BOUNDS`);
    and the normal model (``normal``, one of :data:`NORMAL_MODELS`).

    Why FASTSIM by default: Polach's spin-enlarged creepage caps the resultant at 0.69 μN in
    full sliding at flange contact, where FASTSIM gives 0.99 μN and CONTACT's exact theory
    0.997 μN (``tests/contact/test_fastsim.py``): flange, check-rail and nose forces are where a
    turnout's forces are largest. Tabulated it costs 0.19 µs a contact (Polach 0.07 µs).
    """

    shear_modulus: float = 82.0e9
    poisson: float = 0.28
    friction: float = 0.3
    tangential: str = "fastsim"
    traction_bound: str = "parabolic"
    normal: str = "hertz"

    def __post_init__(self) -> None:
        require_positive("shear_modulus", self.shear_modulus)
        require_non_negative("friction", self.friction)
        elastic_modulus(self.shear_modulus, self.poisson)  # validates ν
        require_choice("tangential", self.tangential, TANGENTIAL_MODELS)
        require_choice("traction_bound", self.traction_bound, tuple(TRACTION_BOUNDS))
        require_choice("normal", self.normal, tuple(NORMAL_MODELS))


@lru_cache(maxsize=4)
def _fastsim_table(bound: int) -> FastsimTable:
    return cached_fastsim_table(bound)


def tangential_table(material: Material) -> FastsimTable | None:
    """The FASTSIM table of ``material``'s traction bound (built once, ~7 s, and cached), or
    None for Polach."""
    if material.tangential != "fastsim":
        return None
    return _fastsim_table(TRACTION_BOUNDS[material.traction_bound])


_NO_TABLE = np.zeros((1, 1, 1, 1, 3))


def tangential_data(material: Material) -> np.ndarray:
    """The ``ftab`` argument of the compiled contact: the FASTSIM table's data, or a
    placeholder of the same type for Polach (never read)."""
    table = tangential_table(material)
    return _NO_TABLE if table is None else table.data


def contact_params(material: Material, layout: Layout, rail_offset: float) -> np.ndarray:
    """The ``params`` vector of the compiled contact (P_* of :mod:`turnout.contact.wheel_rail`)."""
    p = np.zeros(N_PARAMS)
    p[P_G] = material.shear_modulus
    p[P_NU] = material.poisson
    p[P_ESTAR] = elastic_modulus(material.shear_modulus, material.poisson)
    p[P_MU] = material.friction
    p[P_R0] = layout.nominal_radius
    p[P_B] = layout.wheel_offset
    p[P_YRAIL] = rail_offset
    p[P_NORMAL] = NORMAL_MODELS[material.normal]
    table = tangential_table(material)
    p[P_TANGENTIAL] = TANGENTIAL_POLACH if table is None else TANGENTIAL_FASTSIM
    if table is not None:
        p[P_FS_LOGAB0], p[P_FS_DLOGAB] = table.log_ab0, table.dlog_ab
    return p


@dataclass(frozen=True, eq=False)
class WheelRailContact:
    """One wheel/rail profile pair tabulated for a wheelset layout (both sides share it)."""

    table: ContactTable
    layout: Layout
    rail_offset: float
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        if self.material.normal != "hertz":  # a table holds no separation to work on
            raise InputError(
                "material.normal", self.material.normal,
                "'hertz' for a WheelRailContact (the Kik–Piotrowski patches need the rail "
                "profiles: use SlicedContact)",
            )  # fmt: skip

    @property
    def params(self) -> np.ndarray:
        """The ``params`` vector of :func:`wheel_contact` (P_* indices)."""
        return contact_params(self.material, self.layout, self.rail_offset)

    @property
    def centred_dy(self) -> float:
        """Geometry Δy [m] of a centred wheelset: wheel offset − rail offset."""
        return self.layout.wheel_offset - self.rail_offset

    def kernel_args(
        self,
    ) -> tuple[np.ndarray, float, float, float, float, np.ndarray, float, np.ndarray, np.ndarray]:
        """(data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params): the leading arguments of
        :func:`wheel_contact` and :func:`wheels_contact`."""
        htab, hdu = hertz_table()
        return (*self.table.kernel_args(), htab, hdu, tangential_data(self.material), self.params)

    def evaluate(
        self,
        side: int,
        ws: np.ndarray,
        rail: np.ndarray | None = None,
        *,
        speed: float,
        curvature: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(cand (2, N_CAND), total (N_TOTAL)) of one wheel; ``ws`` (N_WS,), ``rail`` (N_RAIL,).

        Python entry point (a few µs of call overhead); units and signs in
        :mod:`turnout.contact.wheel_rail`.
        """
        if side not in (1, -1):
            raise InputError("side", side, "+1 (right) or -1 (left)")
        require_positive("speed", speed)
        ws = np.asarray(ws, dtype=float)
        rail = np.zeros(N_RAIL) if rail is None else np.asarray(rail, dtype=float)
        if ws.shape != (N_WS,) or rail.shape != (N_RAIL,):
            raise InputError("ws, rail", (ws.shape, rail.shape), f"shapes ({N_WS},), ({N_RAIL},)")
        cand = np.empty((2, N_CAND))
        total = np.empty(N_TOTAL)
        geo = np.empty((2, N_FIELDS))
        patches = np.empty((2, MAX_PATCHES, N_PATCH))
        wheel_contact(
            *self.kernel_args(), side, speed, curvature, ws, rail, cand, total, geo, patches
        )
        return cand, total


def build_contact(
    wheel: Profile,
    rail: Profile,
    layout: Layout | None = None,
    material: Material | None = None,
    half_range: float = 0.02,
    ddy: float = 5.0e-5,
    phi_max: float = 0.02,
    n_phi: int = 81,
    spacing: float = 5.0e-5,
) -> WheelRailContact:
    """Sample the profiles (every ``spacing`` m) and tabulate Δy over ±``half_range`` [m] about
    the centred wheelset's value every ``ddy`` [m], roll over ±``phi_max`` [rad] in ``n_phi``
    values. Defaults: 0.05 mm × 0.5 mrad, ~9 MB, ~1 s."""
    layout = layout or Layout()
    rail_offset = layout.rail_offset(rail)
    centre = layout.wheel_offset - rail_offset
    half_range = require_positive("half_range", half_range)
    table = build_table(
        sample(wheel, spacing),
        sample(rail, spacing),
        (centre - half_range, centre + half_range),
        phi_max,
        ddy,
        n_phi,
    )
    return WheelRailContact(table, layout, rail_offset, material or Material())


def manchester_contact(
    half_range: float = 0.02,
    ddy: float = 5.0e-5,
    phi_max: float = 0.02,
    n_phi: int = 81,
    spacing: float = 5.0e-5,
) -> WheelRailContact:
    """The Manchester benchmark set-up: S1002 on UIC60 1:40, gauge 1435 mm, μ 0.3, G 82 GPa,
    ν 0.28 (table options as :func:`build_contact`)."""
    return build_contact(
        manchester_wheel(),
        manchester_rail(),
        half_range=half_range,
        ddy=ddy,
        phi_max=phi_max,
        n_phi=n_phi,
        spacing=spacing,
    )

"""Wheelset on track: nominal layout, the wheel–rail pose per side, rigid rolling geometry.

Track axes: x forward, y to the RIGHT, z DOWN (right-handed); origin on the track centre line at
the level of the rail profiles' origins (the rail tops). ``side`` = +1 is the right wheel/rail,
−1 the left. The wheelset state is (y_ws, z_ws, φ_ws): lateral and vertical displacement [m] of
its centre from the nominal position (centre at height r0 above the rail tops, i.e. at z = −r0)
and its roll [rad] about +x (positive lowers the right wheel). The rail profile origin of side σ
rests at y = σ·y_rail; a rail state (dy, dz, φ) [m, m, rad] is its displacement in track axes.

Side-local axes (:mod:`turnout.contact.geometry`) are η = σ·y, ζ = z, so the left side is the
mirror image: a track roll φ is a local roll σ·φ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import brentq

from turnout.contact.geometry import SEP, VALID, Z_WHEEL, candidates_array
from turnout.contact.profiles import Profile
from turnout.contact.sampling import SampledProfile
from turnout.errors import InputError
from turnout.validation import require_non_negative, require_positive


@dataclass(frozen=True)
class Layout:
    """Nominal track and wheelset dimensions [m] (defaults: Manchester benchmark, 1435 gauge).

    ``flange_back`` is the lateral distance from the wheel profile's origin (the nominal running
    circle) to the back of its flange: 0.070 for S1002, whose flange back is at η = −70 mm.
    """

    gauge: float = 1.435
    gauge_depth: float = 0.014
    back_to_back: float = 1.360
    flange_back: float = 0.070
    nominal_radius: float = 0.46

    def __post_init__(self) -> None:
        for name in ("gauge", "back_to_back", "flange_back", "nominal_radius"):
            require_positive(name, getattr(self, name))
        require_non_negative("gauge_depth", self.gauge_depth)

    @property
    def wheel_offset(self) -> float:
        """Lateral distance b [m] of each wheel profile origin from the wheelset centre."""
        return 0.5 * self.back_to_back + self.flange_back

    def rail_offset(self, rail: Profile) -> float:
        """Lateral distance [m] of the rail profile origin from the track centre line."""
        return 0.5 * self.gauge - gauge_point(rail, self.gauge_depth)


def gauge_point(rail: Profile, depth: float = 0.014) -> float:
    """Side-local η [m] of the gauge point: gauge side, ``depth`` below the rail's top."""
    top = int(np.argmin(rail.z))
    level = rail.z[top] + depth
    z_side, y_side = rail.z[: top + 1][::-1], rail.y[: top + 1][::-1]
    below = np.nonzero(z_side >= level)[0]
    if below.size == 0:
        raise InputError("rail profile", rail.name, f"a gauge face reaching {depth} m below top")
    i = int(below[0])
    f = (level - z_side[i - 1]) / (z_side[i] - z_side[i - 1])
    return float(y_side[i - 1] + f * (y_side[i] - y_side[i - 1]))


@numba.njit(cache=True, nogil=True)
def pose_kernel(
    side, y_ws, z_ws, phi_ws, yaw_ws, wheel_offset, radius, rail_offset, rdy, rdz, rphi
):  # fmt: skip
    """Compiled :func:`local_pose`; the rail state is passed as three scalars."""
    c, s = math.cos(phi_ws), math.sin(phi_ws)
    # yawed about its centre, the wheel's origin is nearer the centre line by cos ψ (84 µm at
    # 15 mrad: the first touch 0.2 mm lower at the flange); to second order, as the silhouette
    py = y_ws + (side * wheel_offset * c - radius * s) * (1.0 - 0.5 * yaw_ws * yaw_ws)
    pz = z_ws - radius + side * wheel_offset * s + radius * c
    ey = side * (py - (side * rail_offset + rdy))
    ez = pz - rdz
    rl = side * rphi  # the rail's roll in side-local axes
    cr, sr = math.cos(rl), math.sin(rl)
    return cr * ey + sr * ez, -sr * ey + cr * ez, side * (phi_ws - rphi)


def local_pose(
    side: int,
    y_ws: float,
    z_ws: float,
    phi_ws: float,
    wheel_offset: float,
    radius: float,
    rail_offset: float,
    rail: tuple[float, float, float] = (0.0, 0.0, 0.0),
    yaw: float = 0.0,
) -> tuple[float, float, float]:
    """(Δy, Δz, φ) of the wheel profile in the rail profile's side-local axes [m, m, rad].

    Exact in the roll: the wheel origin (σ·b, r0) of the wheelset frame (b = ``wheel_offset``,
    r0 = ``radius``) is rotated by φ_ws, then by the yaw ψ [rad] about the vertical (which only
    scales its lateral offset, by cos ψ ≈ 1 − ψ²/2), and moved with the centre; the rail's own
    roll is undone. The yawed wheel's silhouette is
    :func:`~turnout.contact.geometry.yawed_candidate`.
    """
    if side not in (1, -1):
        raise InputError("side", side, "+1 (right) or -1 (left)")
    dy, dz, phi = pose_kernel(
        side, y_ws, z_ws, phi_ws, yaw, wheel_offset, radius, rail_offset, *rail
    )
    return float(dy), float(dz), float(phi)


@dataclass(frozen=True)
class RigidContact:
    """Wheelset resting on both rails without penetration (rigid, kinematic contact).

    z [m], phi [rad]: the wheelset centre's drop and roll; radius_right/left [m]: rolling radii;
    candidates_right/left: the (2, N_FIELDS) arrays of :mod:`turnout.contact.geometry`.
    """

    y: float
    z: float
    phi: float
    radius_right: float
    radius_left: float
    candidates_right: np.ndarray
    candidates_left: np.ndarray


def rigid_contact(
    wheel: SampledProfile,
    rail: SampledProfile,
    layout: Layout,
    rail_offset: float,
    y_ws: float,
    phi_max: float = 0.05,
) -> RigidContact:
    """Roll and drop at which the wheelset displaced by ``y_ws`` [m] touches both rails.

    For a roll φ each wheel alone would touch at a drop z_σ(φ); the roll where z_R = z_L is
    found by bracketing (z_R − z_L falls monotonically with φ, ≈ −2b per radian).
    """
    b, r0 = layout.wheel_offset, layout.nominal_radius

    def touch(side: int, phi: float) -> tuple[float, np.ndarray]:
        dy, dz, roll = local_pose(side, y_ws, 0.0, phi, b, r0, rail_offset)
        out = candidates_array(wheel, rail, dy, roll)
        sep = float(np.min(np.where(out[:, VALID] > 0.0, out[:, SEP], np.inf)))
        return sep - dz, out  # the drop that closes the gap (Δz grows one-for-one with z_ws)

    phi = brentq(lambda p: touch(1, p)[0] - touch(-1, p)[0], -phi_max, phi_max, xtol=1e-12)
    z_right, right = touch(1, phi)
    _, left = touch(-1, phi)

    def radius(out: np.ndarray) -> float:
        k = int(np.argmin(np.where(out[:, VALID] > 0.0, out[:, SEP], np.inf)))
        return r0 + float(out[k, Z_WHEEL])

    return RigidContact(y_ws, z_right, phi, radius(right), radius(left), right, left)


def rolling_radius_difference(
    wheel: SampledProfile,
    rail: SampledProfile,
    layout: Layout,
    rail_offset: float,
    y_values: np.ndarray,
) -> np.ndarray:
    """Δr(y) = r_right − r_left [m] of the rigid wheelset at lateral displacements ``y_values``."""
    return np.array(
        [
            (lambda c: c.radius_right - c.radius_left)(
                rigid_contact(wheel, rail, layout, rail_offset, float(y))
            )
            for y in y_values
        ]
    )


def equivalent_conicity(y_values: np.ndarray, delta_r: np.ndarray, amplitude: float) -> float:
    """Equivalent conicity [-] at ``amplitude`` [m] by harmonic linearisation of Δr(y)/2.

    tan γe = (1/(π ŷ)) ∫₀^{2π} ½Δr(ŷ sin θ) sin θ dθ: the describing function of the rolling
    radius difference, the first-harmonic conicity of a sinusoidal kinematic oscillation.
    ``y_values`` must cover ±amplitude.
    """
    amplitude = require_positive("amplitude", amplitude)
    if y_values.min() > -amplitude or y_values.max() < amplitude:
        raise InputError(
            "y_values", (y_values.min(), y_values.max()), "a range covering ±amplitude"
        )
    theta = np.linspace(0.0, 2.0 * np.pi, 4001)
    half = 0.5 * np.interp(amplitude * np.sin(theta), y_values, delta_r)
    return float(np.trapezoid(half * np.sin(theta), theta) / (np.pi * amplitude))

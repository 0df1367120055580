"""Contact geometry of ONE wheel profile on ONE rail profile (rigid profiles, 2-D).

Pose. Both profiles are in side-local axes (:mod:`turnout.contact.profiles`: η towards the field
side, ζ down). The wheel profile's origin sits at (Δy, Δz) in the rail profile's axes and the
wheel is rolled by φ about that origin, positive turning +η towards +ζ (the field side of the
wheel down). A wheel point (η_w, ζ_w) is then at

    η = Δy + cos φ·η_w − sin φ·ζ_w,     ζ = Δz + sin φ·η_w + cos φ·ζ_w.

For the right wheel φ is the roll of the wheelset about the track x axis relative to the rail;
for the left wheel it is minus that (mirror image); :mod:`turnout.contact.wheelset` converts.

Separation. d(η) = ζ_rail(η) − ζ_wheel(η) at Δz = 0: vertical gap [m], negative where the
profiles overlap. With the wheel lowered by Δz the gap is d − Δz, so the vertical penetration of
a candidate is Δz − d_min. Contact candidates are the local minima of d(η) — true valleys, never
the edge of a profile — refined by a parabola through the three lowest samples. The whole
function d(η) is :func:`separation` (compiled: :func:`separation_kernel`), which the
non-Hertzian :mod:`turnout.contact.kik_piotrowski` works on.

Two candidates at most. The wheel is split at ``split`` (a wheel η_w [m], by default where the
flange reaches 50°, :func:`default_split`): candidate 0 is the lowest valley whose wheel point
lies on the tread side (η_w ≥ split: tread and flange root), candidate 1 the lowest on the flange
side (the flank). A valley crossing the split changes slot, so the two slots never describe the
same valley: one-point contact is one valid slot, two-point contact two. Several rail bodies
(check rail, wing rail + nose) are separate calls whose results the caller combines.

Returned quantities per candidate (``FIELDS``): separation d_min [m] (negative = penetration),
lateral position on the rail η_r and on the wheel η_w [m], contact angle γ [rad] = −atan(dζ/dη)
of the rail surface at the contact (positive when the surface drops towards the gauge side: the
tread's ~0.03, the flange's ~1.2; the same formula on both sides because the axes are mirrored),
wheel profile height ζ_w at the contact [m] (rolling radius r = r0 + ζ_w), lateral curvatures of
wheel and rail [1/m], positive where that body is convex towards the other, the rail height ζ_r at
the contact [m], and a validity flag (1 valid, 0 absent).

Yaw (:func:`yawed_candidate`). The candidates are those of the wheel's cross-section in the
plane of the axle. A wheel yawed by ψ about the vertical touches the rail, which is prismatic
along x, with its silhouette projected along x. On the circle of radius r at wheel η_w the
touching point lies at the angle θ ahead of the lowest point where the wheel's normal has no x
component, sin θ = −r'(η_w)·tan ψ (r' = dζ_w/dη_w), at the lateral position η_w cos ψ +
r sin θ sin ψ and the depth r cos θ below the axle. At a 2-D candidate the wheel slope equals
the rail's, r' = −tan γ =: −T, so to second order in ψ the silhouette there is displaced by

    δη = ψ²(r T − η_w/2),     δζ = −r T² ψ²/2     (towards the field side; upwards),

and over the rail (slope −T) the separation changes by h = −T δη − δζ:

    Δd = ψ²(η_w T − r T²)/2.

At the flange (T ≈ 2.6) the silhouette is the fatter, Δd ≈ −360 µm at 15 mrad, of which the
pose's cos ψ (below) takes back ~200 µm: on the Manchester wheel/rail the first touch comes
182 µm earlier (higher) at 7 mm lateral shift, and 2 … 28 µm later on the tread and flange root
at 0–6.5 mm, where the pose's shift dominates. The minimum of the gap moves with the derivative
of h along the wheel, h' = ψ²[ζ_r''(r T − η_w/2) + T(1 + T²)/2] (the wheel's own curvature
cancels), by δη_w = −h'/d'' with d'' = (κ_w + κ_r)(1 + T²)^{3/2}:

    δη_w = −ψ²[κ_r(r T − η_w/2) + sin γ/2]/(κ_w + κ_r),

which moves the rail's contact point by Δη = δη + δη_w, the rolling radius by −T δη_w and the
contact angle by −κ_r Δη/cos γ (the rail's curvature under the moved point); the separation
changes only at fourth order. The axle coordinate η_w is the wheel's own: that the whole wheel
is nearer the wheelset centre by b(1 − cos ψ) is a lateral shift of the pose
(:func:`~turnout.contact.wheelset.pose_kernel`). The roll's cross terms (relative order φ tan γ,
~1 %) are neglected. Measured against the exact yawed surface (dense search over η_w and θ,
``tests/contact/test_yaw_geometry.py``), Manchester S1002/UIC60 0–7 mm, |ψ| <= 15 mrad, both
sides, roll 0 and 3 mrad: the first-touch height within 1.1 µm of changes up to 182 µm, the
contact point's lateral position within 41 µm, its lead within 33 µm and the rolling radius
within 27 µm (0.84 mm off at the flange without the meridian's move).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from turnout.contact.sampling import SampledProfile
from turnout.errors import InputError

SEP, Y_RAIL, Y_WHEEL, GAMMA, Z_WHEEL, CURV_WHEEL, CURV_RAIL, Z_RAIL, VALID = range(9)
N_FIELDS = 9
FIELDS = ("sep", "y_rail", "y_wheel", "gamma", "z_wheel", "curv_wheel", "curv_rail", "z_rail")


@numba.njit(cache=True, nogil=True)
def _interp(values, y0, h, y):
    """Linear interpolation of a uniform grid; NaN outside it."""
    t = (y - y0) / h
    if t < 0.0 or t > values.size - 1:
        return math.nan
    i = min(int(t), values.size - 2)
    f = t - i
    return values[i] + f * (values[i + 1] - values[i])


@numba.njit(cache=True, nogil=True)
def separation_kernel(wz, wy0, wh, rz, ry0, rh, dy, phi, work):
    """Separation d [m] of the pose (dy, phi) at every wheel sample into ``work`` (the wheel
    grid's size): ``work[j]`` is the gap below wheel point j, at rail η = dy + cos φ·η_w −
    sin φ·ζ_w; +inf where that point is not above the rail grid. Returns (j0, j1), the range of
    samples that were examined (all others are +inf)."""
    c = math.cos(phi)
    s = math.sin(phi)
    nw = wz.size
    # only wheel samples that can lie above the rail (|ζ_w| < 0.1 m bounds the roll's shift)
    margin = 0.1 * abs(s) + 2.0 * wh
    j0 = max(0, int(((ry0 - margin - dy) / c - wy0) / wh))
    j1 = min(nw, int(((ry0 + rh * (rz.size - 1) + margin - dy) / c - wy0) / wh) + 2)
    for j in range(nw):
        work[j] = math.inf
    for j in range(j0, j1):
        yw = wy0 + j * wh
        eta = dy + c * yw - s * wz[j]
        zr = _interp(rz, ry0, rh, eta)
        if not math.isnan(zr):
            work[j] = zr - (s * yw + c * wz[j])
    return j0, j1


@numba.njit(cache=True, nogil=True)
def candidates_kernel(wz, wcurv, wy0, wh, rz, rslope, rcurv, ry0, rh, dy, phi, split, out, work):
    """Fill ``out`` (2, N_FIELDS) with the two contact candidates of the pose (dy, phi).

    wz, wcurv: the wheel grid's heights and z-down curvatures, origin wy0, step wh; rz, rslope,
    rcurv, ry0, rh: the rail's; ``split`` [m] the tread/flange split on the wheel; ``work``
    scratch of the wheel grid's size. Returns the number of valid candidates.
    """
    c = math.cos(phi)
    s = math.sin(phi)
    nw = wz.size
    j0, j1 = separation_kernel(wz, wy0, wh, rz, ry0, rh, dy, phi, work)
    for k in range(2):
        for f in range(N_FIELDS):
            out[k, f] = math.nan
        out[k, SEP] = math.inf
        out[k, VALID] = 0.0
    for j in range(max(1, j0), min(nw - 1, j1)):
        dj = work[j]
        if math.isinf(work[j - 1]) or math.isinf(work[j + 1]):
            continue  # a profile's end is not a valley
        if not (dj <= work[j - 1] and dj < work[j + 1]):
            continue
        yw = wy0 + j * wh
        k = 0 if yw >= split else 1
        den = work[j - 1] - 2.0 * dj + work[j + 1]
        t = 0.5 * (work[j - 1] - work[j + 1]) / den if den > 0.0 else 0.0
        t = min(max(t, -0.5), 0.5)
        d = dj - 0.25 * (work[j - 1] - work[j + 1]) * t
        if d >= out[k, SEP]:
            continue
        yw = yw + t * wh
        zw = _interp(wz, wy0, wh, yw)
        eta = dy + c * yw - s * zw
        out[k, SEP] = d
        out[k, Y_RAIL] = eta
        out[k, Y_WHEEL] = yw
        out[k, GAMMA] = -math.atan(_interp(rslope, ry0, rh, eta))
        out[k, Z_WHEEL] = zw
        out[k, CURV_WHEEL] = -_interp(wcurv, wy0, wh, yw)  # wheel body lies above its surface
        out[k, CURV_RAIL] = _interp(rcurv, ry0, rh, eta)
        out[k, Z_RAIL] = _interp(rz, ry0, rh, eta)
        out[k, VALID] = 1.0
    return int(out[0, VALID] + out[1, VALID])


@numba.njit(cache=True, nogil=True)
def yawed_candidate(yaw, radius, y_wheel, tan_gamma, curv_wheel, curv_rail, curv_floor):
    """(Δd, Δη_r, Δζ_r, Δr, Δγ) of one 2-D candidate when the wheel is yawed by ``yaw`` ψ [rad].

    Second order in ψ (module doc, "Yaw"): change of the separation [m], of the rail's contact
    point η_r, ζ_r [m] (along the rail's surface, its curvature included), of the rolling
    radius [m] and of the contact angle [rad], from the candidate's ``radius`` r [m], wheel
    position ``y_wheel`` η_w [m], ``tan_gamma`` tan γ and lateral curvatures ``curv_wheel``,
    ``curv_rail`` [1/m]; their sum is floored at ``curv_floor`` [1/m] > 0, where the gap's
    valley is flat and the meridian's move unbounded.
    """
    t = tan_gamma
    sec = math.sqrt(1.0 + t * t)
    s2 = yaw * yaw
    lever = radius * t - 0.5 * y_wheel
    d_sep = 0.5 * s2 * (y_wheel * t - radius * t * t)
    relative = max(curv_wheel + curv_rail, curv_floor)
    du = -s2 * (curv_rail * lever + 0.5 * t / sec) / relative
    d_eta = s2 * lever + du
    d_zeta = (0.5 * curv_rail * sec**3 * d_eta - t) * d_eta
    return d_sep, d_eta, d_zeta, -t * du, -curv_rail * sec * d_eta


def default_split(wheel: SampledProfile, angle: float = math.radians(50.0)) -> float:
    """Wheel η_w [m] where, walking from the origin towards the flange, the slope first reaches
    ``angle`` (50°): tread and flange-root contact lie on the field side of it, flank contact
    beyond it (−36.2 mm on S1002, whose flank is at 70°). A split in the flange root at 30°
    would put S1002/UIC60's typical two-point contact, flange root (~40°) with flank (~70°),
    into one slot."""
    y = wheel.y
    steep = (y <= 0.0) & (-wheel.slope >= math.tan(angle))
    if not np.any(steep):
        raise InputError("wheel profile", wheel.name, f"a flange steeper than {angle:.3f} rad")
    return float(y[steep].max())


@dataclass(frozen=True)
class Candidate:
    """One contact candidate; lengths [m], angle [rad], curvatures [1/m] (see module doc)."""

    sep: float
    y_rail: float
    y_wheel: float
    gamma: float
    z_wheel: float
    curv_wheel: float
    curv_rail: float
    z_rail: float

    def rolling_radius(self, nominal_radius: float) -> float:
        """Wheel radius [m] at the contact: ``nominal_radius`` (at the profile origin) + ζ_w."""
        return nominal_radius + self.z_wheel


def candidates_array(
    wheel: SampledProfile,
    rail: SampledProfile,
    dy: float,
    phi: float,
    split: float | None = None,
) -> np.ndarray:
    """Raw (2, N_FIELDS) candidate array of the pose (dy [m], phi [rad]); see the module doc."""
    if wheel.kind != "wheel" or rail.kind != "rail":
        raise InputError("profiles", (wheel.kind, rail.kind), "a wheel and a rail, in that order")
    out = np.empty((2, N_FIELDS))
    work = np.empty(wheel.z.size)
    candidates_kernel(
        wheel.z,
        wheel.curvature,
        wheel.y0,
        wheel.h,
        rail.z,
        rail.slope,
        rail.curvature,
        rail.y0,
        rail.h,
        float(dy),
        float(phi),
        default_split(wheel) if split is None else float(split),
        out,
        work,
    )
    return out


def separation(
    wheel: SampledProfile, rail: SampledProfile, dy: float, phi: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(η [m], d [m], ζ_w [m]) at the wheel samples lying above the rail, η increasing.

    d(η) is the separation of the pose (dy, phi) at Δz = 0 (module docstring), ζ_w the wheel
    profile height of each sample (rolling radius r0 + ζ_w). With a roll the η are not evenly
    spaced: resample before handing them to a uniform-grid kernel.
    """
    if wheel.kind != "wheel" or rail.kind != "rail":
        raise InputError("profiles", (wheel.kind, rail.kind), "a wheel and a rail, in that order")
    work = np.empty(wheel.z.size)
    separation_kernel(
        wheel.z, wheel.y0, wheel.h, rail.z, rail.y0, rail.h, float(dy), float(phi), work
    )
    keep = np.isfinite(work)
    yw = wheel.y[keep]
    zw = wheel.z[keep]
    eta = float(dy) + math.cos(phi) * yw - math.sin(phi) * zw
    order = np.argsort(eta, kind="stable")
    return eta[order], work[keep][order], zw[order]


def contact_candidates(
    wheel: SampledProfile,
    rail: SampledProfile,
    dy: float,
    phi: float = 0.0,
    split: float | None = None,
) -> tuple[Candidate | None, Candidate | None]:
    """(tread candidate, flange candidate) of the pose; ``None`` where a slot has no valley.

    Direct evaluation (no table; ~10 µs compiled for the 0.05 mm S1002 grid): for rail profiles
    that vary along the track, pass the slice's (interpolated) :class:`SampledProfile`. ``dy``
    [m] and ``phi`` [rad] as in the module docstring; the separation is for Δz = 0.
    """
    out = candidates_array(wheel, rail, dy, phi, split)
    return tuple(  # type: ignore[return-value]
        Candidate(*(float(v) for v in out[k, :VALID])) if out[k, VALID] > 0.0 else None
        for k in range(2)
    )

"""The Kik–Piotrowski normal contact inside the time step: patches per candidate slot.

With ``[contact] normal = "kik-piotrowski"`` the compiled contact replaces each candidate's
Hertzian ellipse by the KP patches (:mod:`turnout.contact.kik_piotrowski`, [PK08]) of the wheel's
actual separation near that candidate, so that two close valleys merge into one patch (the
S1002/UIC60 tread at zero shift: one 17 mm wide patch, not an ellipse on the deepest valley) and
a conformal contact gets the width the profiles give it, not the Hertz formula's.

Per wheel and rail body, at the pose (Δy, φ) and the wheel's track position x:

* The separation d(η_w) is evaluated every ``stride`` wheel samples (0.2 mm at the default
  0.05 mm sampling) on a grid through the slot's table candidate (its deepest point exactly;
  the samples move continuously with the pose), in a window ±``half_window`` (20 mm) about it,
  cut at the tread/flange split so that each slot sees its own side of the wheel.
* On a sliced rail, between slices a and b (weight w of b), the two slices' separations are
  blended *aligned at their own candidates*: with Δ = η_w,b − η_w,a the candidates' wheel
  positions, d(η_w) = (1 − w)·d_a(η_w − w·Δ) + w·d_b(η_w + (1 − w)·Δ). Its valley then moves
  from one slice's contact point to the other's with the depth (1 − w)·d_a,min + w·d_b,min,
  exactly as the tables' blend of the candidates (:mod:`turnout.contact.sliced_contact`), so
  the KP and the Hertz contact see the same first touch. Why not the rail heights blended at
  fixed η (``RailSlices.profile_at``'s "lateral" rule): a crossing nose widens by 10 mm between
  two of our slices, and heights blended at fixed η smear its corners — the first touch of the
  centred wheel on the nose comes up to 326 µm off the design's (the aligned blend: 64 µm,
  the tables' own error; measured on the 1:15's nose, 46.95–47.6 m). A slot valid in one slice
  only takes that slice's separation and, as a Hertz candidate, a share of the load.
* The window is turned to the candidate's contact angle γ0 (the table's, the yaw's Δγ
  included): the normal gap is the vertical one times cos γ0, the distance along the surface
  the lateral one over cos γ0, the wheel's longitudinal radius r/cos γ0 — first order in the
  change of γ across the patch, exact for a tread and for a flank of constant slope. The yaw's
  change of the separation at the candidate (:func:`~turnout.contact.geometry.yawed_candidate`)
  shifts the whole window.
* :func:`~turnout.contact.kik_piotrowski.kp_kernel` gives up to two patches; each becomes one
  row of ``patches`` (slot, patch, PATCH_* fields): its load, equivalent ellipse, real approach,
  and the geometry at its load centroid (wheel and rail points, rolling-radius height, contact
  angle from the rail's slope there), which :func:`~turnout.contact.wheel_rail.contact_forces`
  turns into creepages and creep forces exactly as for a Hertzian candidate.

Cost: 8–18 µs a wheel evaluation against Hertz's 1.4–1.8 µs (``benchmarks/kp_step.py``), most
of it the patch's strip integrals (one complete elliptic integral pair a strip) and the window's
separation on two slices. Why the window is tied to the table's candidate: scanning the whole
wheel (2,700 samples) per evaluation costs ~25 µs a pair; the window, ~2 µs. A second valley
more than 20 mm from the deepest one is the other slot's (or no contact). A patch running into
the window's end or the split is truncated there (the kernel's patch ends at the last sample).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.geometry import (
    CURV_RAIL,
    CURV_WHEEL,
    GAMMA,
    N_FIELDS,
    SEP,
    VALID,
    Y_WHEEL,
    Z_WHEEL,
    yawed_candidate,
)
from turnout.contact.kik_piotrowski import (
    EPSILON,
    KP_A,
    KP_APPROACH,
    KP_B,
    KP_N,
    KP_VALID,
    KP_YC,
    MAX_PATCHES,
    N_KP,
    kp_kernel,
)
from turnout.contact.sampling import SampledProfile
from turnout.errors import InputError

FloatArray = NDArray[np.float64]

(PATCH_N, PATCH_A, PATCH_B, PATCH_DELTA, PATCH_YW, PATCH_YR, PATCH_ZW, PATCH_ZR, PATCH_GAMMA,
 PATCH_VALID) = range(10)  # fmt: skip
N_PATCH = 10
STRIDE = 4
"""Every 4th wheel sample: 0.2 mm at the 0.05 mm sampling (a 10 mm patch in 50 strips; the
load within 0.3 % of the 0.05 mm grid's on S1002/UIC60, ``tests/contact/test_kp_step.py``)."""
HALF_WINDOW_M = 0.02


class KPSurfaces(NamedTuple):
    """The profiles the compiled KP contact reads: the wheel's heights ``wheel_z`` on the grid
    η_w = ``wheel_y0`` + j·``wheel_h``, its tread/flange ``split`` [m] and the sampling
    ``stride``; the rail slices' heights and slopes ``rail_z``, ``rail_slope`` (n_slices, n_max;
    slice i's samples at ``rail_y0`` [i] + k·``rail_h``, ``rail_n`` [i] of them)."""

    wheel_z: FloatArray
    wheel_y0: float
    wheel_h: float
    split: float
    stride: int
    half_window: float
    rail_z: FloatArray
    rail_slope: FloatArray
    rail_y0: FloatArray
    rail_n: NDArray[np.int64]
    rail_h: float


class KPWork(NamedTuple):
    """Scratch of one wheel's evaluation on a pair of slices (reused: allocates nothing):
    :func:`kp_patches`' arrays and its output ``patches``, slice a's own candidates ``geo_a``
    (2, N_FIELDS), the slots' weights of slice b ``w`` (2,)."""

    values: FloatArray
    radius: FloatArray
    xl: FloatArray
    kp: FloatArray
    patches: FloatArray
    geo_a: FloatArray
    w: FloatArray


def kp_surfaces(
    wheel: SampledProfile,
    split: float,
    rails: int,
    samples: int,
    stride: int = STRIDE,
    half_window: float = HALF_WINDOW_M,
) -> KPSurfaces:
    """Surfaces for ``rails`` rail slices of at most ``samples`` samples each (rows empty until
    :func:`set_rail`; their memory is only committed when written), on ``wheel``'s grid."""
    if stride < 1:
        raise InputError("stride", stride, "a whole number ≥ 1")
    return KPSurfaces(
        np.ascontiguousarray(wheel.z), float(wheel.y0), float(wheel.h), float(split), int(stride),
        float(half_window), np.zeros((rails, samples)), np.zeros((rails, samples)),
        np.zeros(rails), np.zeros(rails, dtype=np.int64), float(wheel.h),
    )  # fmt: skip


def set_rail(surfaces: KPSurfaces, row: int, rail: SampledProfile) -> None:
    """Put the sampled rail slice ``rail`` into row ``row`` of ``surfaces``."""
    n = rail.z.size
    if not math.isclose(rail.h, surfaces.rail_h, rel_tol=1e-12):
        raise InputError("rail sampling", rail.h, f"the wheel's {surfaces.rail_h:g} m")
    if n > surfaces.rail_z.shape[1]:
        raise InputError("rail samples", n, f"at most {surfaces.rail_z.shape[1]}")
    surfaces.rail_z[row, :n] = rail.z
    surfaces.rail_slope[row, :n] = rail.slope
    surfaces.rail_y0[row] = rail.y0
    surfaces.rail_n[row] = n


def kp_work(surfaces: KPSurfaces) -> KPWork:
    """Scratch sized for ``surfaces``' window."""
    n = int(2.0 * surfaces.half_window / (surfaces.wheel_h * surfaces.stride)) + 3
    return KPWork(
        np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((MAX_PATCHES, N_KP)),
        np.zeros((2, MAX_PATCHES, N_PATCH)), np.zeros((2, N_FIELDS)), np.zeros(2),
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def _rail_at(z, n, y0, inv_h, eta):
    """Linear interpolation of one slice's first ``n`` samples (step 1/``inv_h``) at η; NaN
    outside."""
    t = (eta - y0) * inv_h
    if not 0.0 <= t <= n - 1:
        return math.nan
    i = min(int(t), n - 2)
    f = t - i
    return z[i] + f * (z[i + 1] - z[i])


@numba.njit(cache=True, nogil=True)
def _wheel_at(wz, y0, inv_h, yw):
    """The wheel's height at η_w (linear, clamped to the profile's ends)."""
    t = min(max((yw - y0) * inv_h, 0.0), wz.size - 1.0)
    i = min(int(t), wz.size - 2)
    return wz[i] + (t - i) * (wz[i + 1] - wz[i])


@numba.njit(cache=True, nogil=True)
def _mix(va, vb, w):
    """(1 − w)·va + w·vb, the one that exists where the other is NaN (or inf: no rail)."""
    if w <= 0.0 or not math.isfinite(vb):
        return va
    if w >= 1.0 or not math.isfinite(va):
        return vb
    return (1.0 - w) * va + w * vb


@numba.njit(cache=True, nogil=True)
def kp_patches(geo, geo_a, geo_b, dz, dy, phi, yaw, r0, estar, curv_floor, sf, ia, ib, ws2, kw):
    """The KP patches of both candidate slots of one pose into ``kw.patches`` (2, MAX_PATCHES,
    N_PATCH) (rows with PATCH_VALID 0 absent); ``geo`` (2, N_FIELDS): the blended candidates,
    ``geo_a``, ``geo_b`` each slice's own (``geo_b`` read only where a slot's weight > 0);
    ``dz`` [m] the wheel's vertical position, (``dy`` [m], ``phi`` [rad]) its pose; ``yaw`` ψ
    [rad]; ``r0`` nominal radius [m]; ``estar`` E* [Pa]; ``curv_floor`` as in
    :func:`~turnout.contact.wheel_rail.contact_forces`; ``sf`` :class:`KPSurfaces`; ``ia``,
    ``ib`` the two slices' rows in it and ``ws2`` (2,) each slot's weight of ``ib`` (module
    doc; a yawed wheel's slots lie at different x)."""
    patches = kw.patches
    for k in range(2):
        for p in range(MAX_PATCHES):
            for f in range(N_PATCH):
                patches[k, p, f] = 0.0
    c, s = math.cos(phi), math.sin(phi)
    wz = sf.wheel_z
    step = sf.wheel_h * sf.stride
    inv_wh = 1.0 / sf.wheel_h
    za, sa, na, y0a = sf.rail_z[ia], sf.rail_slope[ia], sf.rail_n[ia], sf.rail_y0[ia]
    zb, sb, nb, y0b = sf.rail_z[ib], sf.rail_slope[ib], sf.rail_n[ib], sf.rail_y0[ib]
    nmax = kw.values.size
    inv_h = 1.0 / sf.rail_h
    for k in range(2):
        if geo[k, VALID] <= 0.0:
            continue
        tan_rail = math.tan(geo[k, GAMMA])
        d_sep, _, _, _, d_gamma = yawed_candidate(
            yaw, r0 + geo[k, Z_WHEEL], geo[k, Y_WHEEL], tan_rail, geo[k, CURV_WHEEL],
            geo[k, CURV_RAIL], curv_floor,
        )  # fmt: skip
        if dz - geo[k, SEP] - d_sep <= 0.0:
            continue  # the slot's deepest valley (the table's) is not touched: nothing is
        # the two slices' separations aligned at their own candidates (module doc): slice a
        # is read at η_w − w·Δ, slice b at η_w + (1 − w)·Δ; a slot valid in one slice only
        # is that slice's
        wk, shift = 0.0, 0.0
        w = ws2[k]
        if w > 0.0:
            valid_a, valid_b = geo_a[k, VALID] > 0.0, geo_b[k, VALID] > 0.0
            if valid_a and valid_b:
                wk, shift = w, geo_b[k, Y_WHEEL] - geo_a[k, Y_WHEEL]
            elif valid_b:
                wk = 1.0
        cos0 = math.cos(geo[k, GAMMA] + d_gamma)
        # the window on the wheel grid, on this slot's side of the split
        lo = geo[k, Y_WHEEL] - sf.half_window
        hi = geo[k, Y_WHEEL] + sf.half_window
        if k == 0:
            lo = max(lo, sf.split)
        else:
            hi = min(hi, sf.split)
        # a grid through the candidate itself: the deepest sample is the tables' first touch
        # (a nose's ridge is a kink of the separation, which a fixed grid would miss by up to
        # its slope × half a step), and the samples move continuously with the pose
        centre = geo[k, Y_WHEEL]
        lo = max(lo, sf.wheel_y0)
        hi = min(hi, sf.wheel_y0 + (wz.size - 1) * sf.wheel_h)
        first = centre - math.floor((centre - lo) / step) * step
        n = min(int((hi - first) / step) + 1, nmax)
        if n < 3:
            continue
        vmin = math.inf
        for i in range(n):
            yw = first + i * step
            va = vb = math.inf
            if wk < 1.0:
                ya = yw - wk * shift
                zw = _wheel_at(wz, sf.wheel_y0, inv_wh, ya)
                zr = _rail_at(za, na, y0a, inv_h, dy + c * ya - s * zw)
                if not math.isnan(zr):
                    va = zr - (s * ya + c * zw)
            if wk > 0.0:
                yb = yw + (1.0 - wk) * shift
                zw = _wheel_at(wz, sf.wheel_y0, inv_wh, yb)
                zr = _rail_at(zb, nb, y0b, inv_h, dy + c * yb - s * zw)
                if not math.isnan(zr):
                    vb = zr - (s * yb + c * zw)
            v = _mix(va, vb, wk)
            kw.values[i] = v
            vmin = min(vmin, v)
        approach = dz - vmin - d_sep
        if not approach > 0.0:
            continue
        # the wheel's longitudinal radius in the normal plane, that of the candidate: across a
        # 20 mm tread patch r changes by ~0.2 %, x_l by half that
        kw.radius[0] = (r0 + geo[k, Z_WHEEL]) / cos0
        values = kw.values[:n]
        for i in range(n):
            values[i] = (values[i] - vmin) * cos0  # normal gap; inf stays inf
        h = step * c / cos0
        kp_kernel(values, 0.0, h, kw.radius[:1], estar, approach * cos0, EPSILON,
                  kw.values[:0], kw.xl[:n], kw.kp)  # fmt: skip
        for p in range(MAX_PATCHES):
            row = kw.kp[p]
            if row[KP_VALID] <= 0.0:
                continue
            out = patches[k, p]
            # the load centroid back on the wheel, then on each slice's rail
            yw = first + row[KP_YC] / h * step
            ya, yb = yw - wk * shift, yw + (1.0 - wk) * shift
            zwa = _wheel_at(wz, sf.wheel_y0, inv_wh, ya)
            zwb = _wheel_at(wz, sf.wheel_y0, inv_wh, yb)
            eta_a, eta_b = dy + c * ya - s * zwa, dy + c * yb - s * zwb
            za_c, zb_c = _rail_at(za, na, y0a, inv_h, eta_a), _rail_at(zb, nb, y0b, inv_h, eta_b)
            sa_c, sb_c = _rail_at(sa, na, y0a, inv_h, eta_a), _rail_at(sb, nb, y0b, inv_h, eta_b)
            out[PATCH_N] = row[KP_N]
            out[PATCH_A] = row[KP_A]
            out[PATCH_B] = row[KP_B]
            out[PATCH_DELTA] = row[KP_APPROACH]
            out[PATCH_YW] = (1.0 - wk) * ya + wk * yb
            out[PATCH_ZW] = (1.0 - wk) * zwa + wk * zwb
            out[PATCH_YR] = (1.0 - wk) * eta_a + wk * eta_b
            out[PATCH_ZR] = _mix(za_c, zb_c, wk)
            out[PATCH_GAMMA] = -math.atan(_mix(sa_c, sb_c, wk))
            out[PATCH_VALID] = 1.0


__all__ = [
    "HALF_WINDOW_M",
    "N_PATCH",
    "STRIDE",
    "KPSurfaces",
    "KPWork",
    "kp_patches",
    "kp_surfaces",
    "kp_work",
    "set_rail",
]

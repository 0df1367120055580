"""Per-wheel contact evaluation: pose → table → Hertz → creepages → FASTSIM or Polach → forces.

Conventions (see also :mod:`turnout.contact.wheelset` and :mod:`turnout.contact.creepage`):

* track axes x forward, y RIGHT, z DOWN; ``side`` σ = +1 right wheel, −1 left wheel;
* wheelset state ``ws`` (WS_* indices): y, z [m] displacement of the centre from nominal (centre
  at z = −r0), roll φ, yaw ψ [rad], velocities ẋ, ẏ, ż [m/s], roll and yaw rates [rad/s], rolling
  speed Ω [rad/s] (positive rolling forward);
* rail state ``rail`` (RAIL_* indices): displacement dy, dz [m] and roll [rad] of the rail
  profile's origin, and the rail's lateral and vertical velocity [m/s];
* ``params`` (P_* indices): G [Pa], ν, E* [Pa], μ, r0 [m], b = wheel profile offset [m], rail
  profile offset [m] (:class:`~turnout.contact.wheelset.Layout`), the tangential model
  (:data:`TANGENTIAL_POLACH`, :data:`TANGENTIAL_FASTSIM`) and the FASTSIM table's log(a/b)
  axis;
* outputs per candidate ``cand[k]`` (C_* indices): normal force N [N] (≥ 0, already multiplied
  by the table's validity weight), creep forces Fx, Fy [N] on the wheel in the contact frame
  (Fy along the lateral tangent (0, σ cos γ, −sin γ)), side-local contact angle γ [rad] (the
  rail's roll included), normal approach δ [m], semi-axes a, b [m], creepages ξx, ξy [-] and
  spin [1/m], contact point y, z in track axes [m], weight [-], rolling radius [m], and the
  contact point's x [m] relative to the wheelset centre (its lead, positive ahead, under yaw),
  the spin moment Mz [N m] on the wheel about the contact normal (side-local; 0 with Polach);
* totals ``total`` (T_* indices): force on the WHEELSET Fx, Fy, Fz [N] in track axes, moment on
  the wheelset about its centre Mx, My, Mz [N m] in track axes, force on the RAIL in track axes
  (= minus the wheelset's), and the rail-side convenience values Y [N] (lateral force on the
  rail, positive towards the field side, i.e. pushing the rail outwards) and Q [N] (vertical
  force on the rail, positive downwards), and the table status (1: pose outside the table).

The normal force acts on the wheel along −n with n = (0, σ sin γ, cos γ) the normal into the
rail; a flange contact (γ ≈ 1.2 rad) thus pushes the wheel towards the track centre.

Yaw. The table's candidates are those of the wheel's section in the axle plane; under the yaw ψ
each is corrected to the yawed wheel's silhouette to second order in ψ (separation, contact
point, rolling radius and contact angle: :func:`~turnout.contact.geometry.yawed_candidate`;
the cos ψ of the wheel's lateral offset is in the pose). The contact point then lies off the
axle's vertical plane: on a surface of revolution the radius to it lies in the plane of the
axle a ∝ (−ψ, 1, φ) and the normal n, so r = (x_c, r_y, r_z) from the wheelset centre satisfies
r·(a × n) = 0 (:func:`~turnout.contact.creepage.contact_lead`):

    x_c = ψ (σ r_z sin γ − r_y cos γ) / (cos γ − σ φ sin γ)   ≈ −ψ r_y + σ ψ r_z tan γ,

behind the axle on the tread (−ψ r_y), ahead of it at a flange whose wheel yaws into the rail
(+9 mm at 15 mrad). x_c enters the creepages (ξy = −σψ/cos γ for a freely rolling yawed wheel,
:mod:`turnout.contact.creepage`) and the moments, M = r × F: My gets −x_c·Fz and Mz +x_c·Fy
(the flange force's lead is what steers a yawed wheelset). The spin moment of FASTSIM, Mz
about the side-local normal (0, sin γ, cos γ), adds (0, Mz sin γ, σ Mz cos γ) in track axes (a
pseudo-vector: mirrored for the left wheel). On a sliced rail the candidate is that of the
rail's section at x + x_c (:func:`~turnout.contact.sliced_contact.window_wheel_contact`: ±11 mm
at 15 mrad, 80 µm of height on a nose rising 1:125). Contact damping and the rail's roll rate
in the creepages are neglected; near-conformal contacts (B < A/20) are clamped, see
``CONFORMAL``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from turnout.contact.creep import polach
from turnout.contact.creepage import contact_lead, wheel_creepages
from turnout.contact.fastsim_table import fastsim_tabulated
from turnout.contact.geometry import (
    CURV_RAIL,
    CURV_WHEEL,
    GAMMA,
    N_FIELDS,
    SEP,
    VALID,
    Y_RAIL,
    Y_WHEEL,
    Z_RAIL,
    Z_WHEEL,
    yawed_candidate,
)
from turnout.contact.hertz import hertz_contact
from turnout.contact.kalker import kalker_coefficients
from turnout.contact.kik_piotrowski import MAX_PATCHES
from turnout.contact.kp_step import (
    N_PATCH,
    PATCH_A,
    PATCH_B,
    PATCH_DELTA,
    PATCH_GAMMA,
    PATCH_N,
    PATCH_VALID,
    PATCH_YR,
    PATCH_ZR,
    PATCH_ZW,
)
from turnout.contact.table import table_lookup
from turnout.contact.wheelset import pose_kernel

(P_G, P_NU, P_ESTAR, P_MU, P_R0, P_B, P_YRAIL, P_TANGENTIAL, P_FS_LOGAB0, P_FS_DLOGAB,
 P_NORMAL) = range(11)  # fmt: skip
N_PARAMS = 11
TANGENTIAL_POLACH, TANGENTIAL_FASTSIM = 0.0, 1.0
NORMAL_HERTZ, NORMAL_KP = 0.0, 1.0
"""``params[P_NORMAL]``: Hertz on each candidate, or the Kik–Piotrowski patches
(:mod:`turnout.contact.kp_step`)."""
"""``params[P_TANGENTIAL]``: the tangential model (the FASTSIM table's axis of log(a/b) in
``params[P_FS_LOGAB0]``, ``params[P_FS_DLOGAB]``, its data the ``ftab`` argument)."""
WS_Y, WS_Z, WS_PHI, WS_PSI, WS_VX, WS_VY, WS_VZ, WS_VPHI, WS_VPSI, WS_OMEGA = range(10)
N_WS = 10
RAIL_DY, RAIL_DZ, RAIL_PHI, RAIL_VY, RAIL_VZ = range(5)
N_RAIL = 5
(C_N, C_FX, C_FY, C_GAMMA, C_DELTA, C_A, C_B, C_XIX, C_XIY, C_SPIN, C_Y, C_Z, C_WEIGHT,
 C_RADIUS, C_X, C_MZ) = range(16)  # fmt: skip
N_CAND = 16
(T_FX, T_FY, T_FZ, T_MX, T_MY, T_MZ, T_RX, T_RY, T_RZ, T_Y, T_Q, T_STATUS) = range(12)  # fmt: skip
N_TOTAL = 12
# Lateral relative curvature floor, B >= CONFORMAL·A. Towards conformal contact (B → 0) the Hertz
# patch widens without bound and its stiffness N/δ^{3/2} grows like B^{-1/4}; real patches are
# then non-Hertzian and limited by the profile widths. At B = A/20 a 55 kN patch is already
# ~40 mm wide. On S1002/UIC60 99.9 % of the tabulated contacts have B/A > 0.19 (0.35 centred).
CONFORMAL = 0.05


@numba.njit(cache=True, nogil=True)
def wheel_contact(
    data,
    dy0,
    ddy,
    phi0,
    dphi,
    htab,
    hdu,
    ftab,
    params,
    side,
    speed,
    curvature,
    ws,
    rail,
    cand,
    total,
    geo,
    patches,
):
    """Contact of one wheel; fills ``cand`` (2, N_CAND) and ``total`` (N_TOTAL), returns status.

    ``data … dphi``: :meth:`ContactTable.kernel_args`; ``htab, hdu``: :func:`hertz_table`;
    ``ftab``: the FASTSIM table's data (:func:`turnout.contact.model.tangential_data`);
    ``geo`` (2, N_FIELDS) and ``patches`` (2, MAX_PATCHES, N_PATCH) scratch. ``speed`` V [m/s]
    > 0, ``curvature`` κ [1/m] (right > 0). Hertz only: a table alone holds no separation for
    the Kik–Piotrowski patches (those are :mod:`turnout.contact.sliced_contact`'s).
    """
    if params[P_NORMAL] != NORMAL_HERTZ:
        raise ValueError("wheel_contact is Hertz only (params[P_NORMAL])")
    dy, dz, phi = pose_kernel(
        side, ws[WS_Y], ws[WS_Z], ws[WS_PHI], ws[WS_PSI], params[P_B], params[P_R0],
        params[P_YRAIL], rail[RAIL_DY], rail[RAIL_DZ], rail[RAIL_PHI],
    )  # fmt: skip
    status = table_lookup(data, dy0, ddy, phi0, dphi, dy, phi, geo)
    contact_forces(
        geo, patches, dz, htab, hdu, ftab, params, side, speed, curvature, ws, rail, cand, total
    )
    total[T_STATUS] = status
    return status


@numba.njit(cache=True, nogil=True)
def contact_forces(
    geo, patches, dz, htab, hdu, ftab, params, side, speed, curvature, ws, rail, cand, total
):  # fmt: skip
    """The physics of :func:`wheel_contact` on the candidates ``geo`` (2, N_FIELDS) of the
    wheel's pose (its vertical position ``dz`` [m] relative to the rail profile): the normal
    problem (Hertz on each candidate, or with ``params[P_NORMAL]`` = :data:`NORMAL_KP` the
    Kik–Piotrowski ``patches`` (2, MAX_PATCHES, N_PATCH) of
    :func:`~turnout.contact.kp_step.kp_patches`, unread otherwise), creepages, Polach or
    tabulated FASTSIM (``params[P_TANGENTIAL]``, with its spin moment); fills ``cand`` and
    ``total`` (status 0). Each of a slot's KP patches gets its own creepages and creep forces;
    ``cand`` holds the deepest one's, with the slot's total load and load-weighted rolling
    radius."""
    r0 = params[P_R0]
    yaw = ws[WS_PSI]
    curv_floor = CONFORMAL / r0  # ≈ the Hertz floor on B, bounding the meridian's move
    kp = params[P_NORMAL] == NORMAL_KP
    for f in range(N_TOTAL):
        total[f] = 0.0
    for k in range(2):
        for f in range(N_CAND):
            cand[k, f] = 0.0
        weight = geo[k, VALID]
        cand[k, C_WEIGHT] = weight
        if weight <= 0.0:
            continue
        tan_rail = math.tan(geo[k, GAMMA])
        radius = r0 + geo[k, Z_WHEEL]
        # the yawed wheel's silhouette
        d_sep, d_eta, d_zeta, d_radius, d_gamma = yawed_candidate(
            yaw, radius, geo[k, Y_WHEEL], tan_rail, geo[k, CURV_WHEEL], geo[k, CURV_RAIL],
            curv_floor,
        )  # fmt: skip
        frame = contact_frame(
            geo[k, GAMMA], tan_rail, d_gamma, geo[k, Y_RAIL] + d_eta, geo[k, Z_RAIL] + d_zeta,
            side, params, ws, rail,
        )  # fmt: skip
        _set_point(cand[k], frame, radius + d_radius, side)
        if kp:
            first = True
            for p in range(patches.shape[1]):
                row = patches[k, p]
                if row[PATCH_VALID] <= 0.0:
                    continue
                frame = contact_frame(
                    row[PATCH_GAMMA], math.tan(row[PATCH_GAMMA]), d_gamma, row[PATCH_YR] + d_eta,
                    row[PATCH_ZR] + d_zeta, side, params, ws, rail,
                )  # fmt: skip
                _patch_forces(
                    frame, r0 + row[PATCH_ZW] + d_radius, row[PATCH_N], row[PATCH_A],
                    row[PATCH_B], weight, row[PATCH_DELTA], first, ftab, params, side, speed,
                    curvature, ws, rail, cand[k], total,
                )  # fmt: skip
                first = False
            continue
        # vertical overlap → normal approach
        delta = (dz - geo[k, SEP] - d_sep) * frame[3]
        if delta <= 0.0:
            continue
        A = 0.5 * frame[1] / radius
        B = max(0.5 * (geo[k, CURV_WHEEL] + geo[k, CURV_RAIL]), CONFORMAL * A)
        load, a, b = hertz_contact(htab, hdu, A, B, params[P_ESTAR], delta)
        _patch_forces(
            frame, radius + d_radius, load, a, b, weight, delta, True, ftab, params, side, speed,
            curvature, ws, rail, cand[k], total,
        )  # fmt: skip
    total[T_RX] = -total[T_FX]
    total[T_RY] = -total[T_FY]
    total[T_RZ] = -total[T_FZ]


@numba.njit(cache=True, nogil=True)
def contact_frame(gamma_rail, tan_rail, d_gamma, y_rail, z_rail, side, params, ws, rail):
    """(γ, cos γ, sin γ, cos γ_r, η, ζ, x_c, arm y, arm z) of a contact at the rail-local
    point (``y_rail``, ``z_rail``) on a rail surface at the contact angle ``gamma_rail``
    (tangent ``tan_rail``) turned by ``d_gamma`` (the yaw's): γ in track axes (the rail's roll
    included), γ_r rail-local; the point η, ζ in track axes (``side`` times η is its track y);
    its lead x_c and arms from the wheelset centre."""
    rl = side * rail[RAIL_PHI]
    crl, srl = math.cos(rl), math.sin(rl)
    # cosine and sine without trigonometry: from the tangent, turned by Δγ (< 0.02 rad: the
    # series' error < 1e-13) and by the rail's roll
    cos_rail = 1.0 / math.sqrt(1.0 + tan_rail * tan_rail)
    sin_rail = tan_rail * cos_rail
    d2 = d_gamma * d_gamma
    cd, sd = 1.0 - 0.5 * d2 * (1.0 - d2 / 12.0), d_gamma * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0))
    cos_rail, sin_rail = cos_rail * cd - sin_rail * sd, sin_rail * cd + cos_rail * sd
    c, s = cos_rail * crl + sin_rail * srl, sin_rail * crl - cos_rail * srl
    gamma = gamma_rail + d_gamma - rl
    # contact point: rail-local (η_r, ζ_r) → side-local → track axes
    eta = params[P_YRAIL] + side * rail[RAIL_DY] + crl * y_rail - srl * z_rail
    zeta = rail[RAIL_DZ] + srl * y_rail + crl * z_rail
    arm_y = side * eta - ws[WS_Y]
    arm_z = zeta - (ws[WS_Z] - params[P_R0])
    arm_x = contact_lead(side, ws[WS_PHI], ws[WS_PSI], arm_y, arm_z, c, s)
    return gamma, c, s, cos_rail, eta, zeta, arm_x, arm_y, arm_z


@numba.njit(cache=True, nogil=True)
def _set_point(cand_k, frame, radius, side):
    """A candidate's geometry fields (γ, rolling radius, point, lead) from its ``frame``."""
    gamma, _, _, _, eta, zeta, arm_x, _, _ = frame
    cand_k[C_GAMMA] = gamma
    cand_k[C_RADIUS] = radius
    cand_k[C_Y] = side * eta
    cand_k[C_Z] = zeta
    cand_k[C_X] = arm_x


@numba.njit(cache=True, nogil=True)
def _patch_forces(
    frame, radius, load, a, b, weight, delta, first, ftab, params, side, speed, curvature, ws,
    rail, cand_k, total,
):  # fmt: skip
    """Creepages and creep forces of one patch (normal ``load`` [N] on the ellipse ``a``,
    ``b`` [m], approach ``delta`` [m]) at ``frame`` (:func:`contact_frame`); added to ``total``
    and written to ``cand_k`` (its geometry and forces if ``first``, else only the load and the
    load-weighted rolling radius). A candidate of table weight ``weight`` < 1 (a valley that
    appears or disappears within a cell or between slices) carries that share of the load on a
    patch shrunk as Hertz's would be under it."""
    if weight < 1.0:
        load *= weight
        shrink = weight ** (1.0 / 3.0)
        a *= shrink
        b *= shrink
    gamma, c, s, _, _, _, arm_x, arm_y, arm_z = frame
    c11, c22, c23 = kalker_coefficients(a / b, params[P_NU])
    xi_x, xi_y, spin = wheel_creepages(
        side, speed, curvature, ws[WS_Y], ws[WS_PHI], ws[WS_PSI], ws[WS_VX], ws[WS_VY],
        ws[WS_VZ], ws[WS_VPHI], ws[WS_VPSI], ws[WS_OMEGA], arm_x, arm_y, arm_z, gamma,
        rail[RAIL_VY], rail[RAIL_VZ],
    )  # fmt: skip
    if params[P_TANGENTIAL] == TANGENTIAL_FASTSIM:
        fx, fy, mz = fastsim_tabulated(
            xi_x, xi_y, spin, load, a, b, params[P_MU], params[P_G], c11, c22, c23, ftab,
            params[P_FS_LOGAB0], params[P_FS_DLOGAB],
        )  # fmt: skip
    else:
        fx, fy = polach(xi_x, xi_y, spin, load, a, b, params[P_MU], params[P_G], c11, c22, c23)
        mz = 0.0
    if first:
        _set_point(cand_k, frame, radius, side)
        cand_k[C_MZ] = mz
        cand_k[C_N] = load
        cand_k[C_FX] = fx
        cand_k[C_FY] = fy
        cand_k[C_DELTA] = delta
        cand_k[C_A] = a
        cand_k[C_B] = b
        cand_k[C_XIX] = xi_x
        cand_k[C_XIY] = xi_y
        cand_k[C_SPIN] = spin
    else:
        held = cand_k[C_N]
        cand_k[C_RADIUS] = (held * cand_k[C_RADIUS] + load * radius) / max(held + load, 1e-300)
        cand_k[C_N] = held + load
    f_eta = fy * c - load * s  # on the wheel, side-local
    f_zeta = -fy * s - load * c
    f_y = side * f_eta
    total[T_FX] += fx
    total[T_FY] += f_y
    total[T_FZ] += f_zeta
    total[T_MX] += arm_y * f_zeta - arm_z * f_y
    total[T_MY] += arm_z * fx - arm_x * f_zeta
    total[T_MZ] += arm_x * f_y - arm_y * fx
    # the spin moment about the contact normal, side-local (0, s, c): mirrored for the left
    total[T_MY] += mz * s
    total[T_MZ] += side * mz * c
    total[T_Y] += -f_eta
    total[T_Q] += -f_zeta


@numba.njit(cache=True, nogil=True)
def wheels_contact(
    data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, sides, speed, curvature, ws, rail, cand,
    total,
):  # fmt: skip
    """:func:`wheel_contact` for n wheels sharing one table: ``sides`` (n,), ``curvature`` (n,),
    ``ws`` (n, N_WS), ``rail`` (n, N_RAIL), ``cand`` (n, 2, N_CAND), ``total`` (n, N_TOTAL).
    Returns the number of wheels whose pose fell outside the table."""
    geo = np.empty((2, N_FIELDS))
    patches = np.empty((2, MAX_PATCHES, N_PATCH))
    outside = 0
    for i in range(sides.size):
        outside += wheel_contact(
            data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, sides[i], speed, curvature[i],
            ws[i], rail[i], cand[i], total[i], geo, patches,
        )  # fmt: skip
    return outside

"""Creepages of a wheel from the motion of its wheelset (rigid kinematics, small angles).

Axes: the track-following frame at the wheelset, x forward, y right, z down, moving along the
centre line at speed V [m/s] > 0 and turning at V·κ [rad/s] about z (κ [1/m] the track
curvature, positive for a curve to the right). Wheelset state relative to that frame: lateral
displacement y [m], roll φ and yaw ψ [rad] (about +x, +z: positive roll lowers the right wheel,
positive yaw turns the nose to the right), velocities ẋ, ẏ, ż [m/s], rates φ̇, ψ̇ [rad/s], and
the rolling speed Ω [rad/s] about the axle, positive when rolling forward (in these z-down axes
that is an angular velocity −Ω about the axle; a pitch rate β̇ about +y is Ω = −β̇).

Wheelset angular velocity (small angles, axle direction ≈ (−ψ, 1, φ)):
    ω = (φ̇ + Ωψ, −Ω, ψ̇ + Vκ − Ωφ).
Wheel material velocity at the contact point r = (r_x, r_y, r_z) from the wheelset centre
(r_y ≈ ±0.75 m, r_z ≈ +r the rolling radius, r_x the point's lead under yaw, see
:mod:`turnout.contact.wheel_rail`: x_c ≈ −ψ r_y + σ ψ r_z tan γ), minus the rail's
(0, v_ry, v_rz):
    Δv_x = V(1 − κy) + ẋ − Ω r_z − ω_z r_y,
    Δv_y = ẏ + ω_z r_x − ω_x r_z − v_ry,        Δv_z = ż + ω_x r_y − ω_y r_x − v_rz.
Contact frame of side σ (+1 right, −1 left) at contact angle γ (side-local, positive towards the
flange): x, the lateral tangent t = (0, σ cos γ, −sin γ) and the normal into the rail
n = (0, σ sin γ, cos γ). Creepages in the side-local (mirrored for the left) frame:
    ξx = Δv_x/V,   ξy = Δv·t/V,   spin = σ·(ω·n)/V  (a pseudo-vector flips under mirroring).
On a straight track with Ω = V/r0 this reduces to the textbook ξx = (r0 − r)/r0 − r_y ψ̇/V,
ξy ≈ σ(ẏ/V − ψ)/cos γ (when ż follows the profile, ż = −σ ẏ tan γ) and spin ≈ −sin γ/r0 +
σ ψ̇ cos γ/V. The yaw's part −σψ/cos γ holds only with the point's lead: with the yawed wheel
rolling freely (Ω r_z = V), Δv_y = −Ωψ r_z and Δv_z = Ω(ψ r_y + r_x) = σΩψ r_z tan γ, so
ξy = −σψ(cos γ + sin γ tan γ) = −σψ/cos γ; with r_x = 0 it would be −σψ(cos γ + sin γ r_y/r_z),
for r_y/r_z = 0.75/0.46 15 % too large at γ = 0.1, 43 % at γ = 0.4 and 26 % too small at the
flange (γ = 1.17).
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, nogil=True)
def contact_lead(side, roll, yaw, arm_y, arm_z, cos_gamma, sin_gamma):
    """x [m] of the contact point from the wheelset centre (positive ahead) under the yaw.

    On a wheel that is a surface of revolution the radius to the contact point lies in the
    plane of the axle a ∝ (−ψ, 1, φ) and the contact normal n = (0, σ sin γ, cos γ), so the arm
    r = (x, ``arm_y``, ``arm_z``) satisfies r·(a × n) = 0 with a × n = (cos γ − σφ sin γ,
    ψ cos γ, −σψ sin γ): x = ψ(σ r_z sin γ − r_y cos γ)/(cos γ − σφ sin γ), ≈ −ψ r_y +
    σψ r_z tan γ; γ [rad] is the side-local contact angle in track axes.
    """
    c, s = cos_gamma, sin_gamma
    return yaw * (side * arm_z * s - arm_y * c) / (c - side * roll * s)


@numba.njit(cache=True, nogil=True)
def wheel_creepages(
    side,
    speed,
    curvature,
    y,
    roll,
    yaw,
    vx,
    vy,
    vz,
    roll_rate,
    yaw_rate,
    omega,
    arm_x,
    arm_y,
    arm_z,
    gamma,
    rail_vy,
    rail_vz,
):
    """(ξx, ξy, spin [1/m]) of one wheel, side-local; see the module docstring for every symbol.

    ``arm_x``, ``arm_y``, ``arm_z`` [m]: contact point relative to the wheelset centre in track
    axes;
    ``gamma`` [rad]: side-local contact angle; ``speed`` V must be > 0.
    """
    wx = roll_rate + omega * yaw
    wy = -omega
    wz = yaw_rate + speed * curvature - omega * roll
    dvx = speed * (1.0 - curvature * y) + vx + wy * arm_z - wz * arm_y
    dvy = vy + wz * arm_x - wx * arm_z - rail_vy
    dvz = vz + wx * arm_y - wy * arm_x - rail_vz
    c = math.cos(gamma)
    s = math.sin(gamma)
    xi_x = dvx / speed
    xi_y = (side * c * dvy - s * dvz) / speed
    spin = (wy * s + side * wz * c) / speed
    return xi_x, xi_y, spin

"""Tangential wheel–rail contact forces by Polach's method.

Why Polach: O. Polach, "A fast wheel–rail forces calculation computer code", Vehicle System
Dynamics 33 (Suppl.) 1999, 728–739, and "Creep forces in simulations of traction vehicles running
on adhesion limit", Wear 258 (2005) 992–1000. It is analytic (a handful of elementary functions,
no iteration and no patch discretisation), covers longitudinal, lateral AND spin creepage, tends
to Kalker's linear theory at small creepage and saturates at μN, and is used in production MBS
codes (Simpack, Universal Mechanism). FASTSIM needs a grid over the patch (≈ 50–500 cells) per
contact and per step, beyond the 20 µs per step budget of the whole vehicle with 8 wheels.

Sign convention (Kalker's): creepages are (wheel velocity − rail velocity)/V of the material
points at the contact, in a right-handed contact frame (x along the rolling direction, the
vehicle running in +x; y lateral in the contact plane; z the contact normal); spin φ [1/m] is the
relative angular velocity about z divided by V. The returned forces act ON THE WHEEL and oppose
the slip: at small creepage Fx = −G a b C11 ξx, Fy = −G a b (C22 ξy + √(ab) C23 φ).

Method (Polach 2005, eqs. 2–14, with the reduction factors k_A = k_S = 1):
* spin enlarges the lateral creepage seen by the total force: ξyC = ξy + φa if that is larger in
  magnitude than ξy, else ξy; ξC = √(ξx² + ξyC²);
* the coefficient of the creepage direction C = √((C11 ξx/ξ)² + (C22 ξy/ξ)²), ξ = √(ξx² + ξy²);
* ε = (π G a b C ξC)/(4 μ N), F = (2μN/π)(ε/(1 + ε²) + atan ε), split as Fx = −F ξx/ξC,
  Fy = −F ξy/ξC;
* a lateral force from spin F_yS = (9/16) a μ N K_M (1 + 6.3(1 − e^{−a/b})) φ/ξC added to Fy
  with K_M = |ε_M|(δ³/3 − δ²/2 + 1/6) − ⅓√((1 − δ²)³), δ = (ε_M² − 1)/(ε_M² + 1),
  ε_M = (8/3)(G b √(ab)/(μN)) C23 ξC/(1 + 6.3(1 − e^{−a/b})). K_M < 0, so F_yS has the sign of
  −φ; Polach prints it with a leading minus for his force convention (the force on the rail), and
  with K_M → −2ε_M/3 for small ε_M it reduces to Kalker's −G a b √(ab) C23 φ, the check used
  here for the sign.
The spin moment Mz is neglected (it is small for wheel–rail patches and has no effect on the
wheelset's equations beyond a yaw torque of order Mz ≪ Fx·b).
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, nogil=True)
def polach(xi_x, xi_y, spin, load, a, b, mu, shear_modulus, c11, c22, c23):
    """(Fx, Fy) [N] on the wheel for creepages ξx, ξy [-], spin [1/m], normal load [N] >= 0,
    semi-axes a (rolling direction), b [m], friction μ, shear modulus G [Pa], Kalker's C11, C22,
    C23. Zero when there is no load or no creepage."""
    if load <= 0.0 or mu <= 0.0:
        return 0.0, 0.0
    xi_yc = xi_y
    if abs(xi_y + spin * a) > abs(xi_y):
        xi_yc = xi_y + spin * a
    xi_c = math.sqrt(xi_x * xi_x + xi_yc * xi_yc)
    if xi_c == 0.0:
        return 0.0, 0.0
    xi = math.sqrt(xi_x * xi_x + xi_y * xi_y)
    if xi > 0.0:
        cc = math.sqrt((c11 * xi_x / xi) ** 2 + (c22 * xi_y / xi) ** 2)
    else:  # pure spin: its total-force part points laterally
        cc = c22
    mun = mu * load
    eps = math.pi * shear_modulus * a * b * cc * xi_c / (4.0 * mun)
    force = 2.0 * mun / math.pi * (eps / (1.0 + eps * eps) + math.atan(eps))
    fx = -force * xi_x / xi_c
    fy = -force * xi_y / xi_c
    if spin != 0.0:
        ks = 1.0 + 6.3 * (1.0 - math.exp(-a / b))
        eps_m = 8.0 / 3.0 * shear_modulus * b * math.sqrt(a * b) / mun * c23 * xi_c / ks
        e2 = eps_m * eps_m
        delta = (e2 - 1.0) / (e2 + 1.0)
        k_m = (
            eps_m * (delta**3 / 3.0 - delta**2 / 2.0 + 1.0 / 6.0)
            - math.sqrt((1.0 - delta * delta) ** 3) / 3.0
        )
        fy += 9.0 / 16.0 * a * mun * k_m * ks * spin / xi_c
    return fx, fy

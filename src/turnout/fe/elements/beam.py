"""Two-node 3-D beam elements (12 dofs), three formulations, vectorised over elements.

Local dof order per node ``[u, v, w, θx, θy, θz]``, node 1 then node 2; right-handed local
frame, right-hand-rule rotations, so that without shear ``dv/dx = +θz`` and ``dw/dx = −θy``.

``"euler"``
    Euler-Bernoulli: cubic Hermite bending, consistent mass with rotary inertia ρI.
``"timoshenko"``
    Exact two-node Timoshenko stiffness (Przemieniecki 1968) and the consistent mass of
    Friedman & Kosmatka (1993, *Computers & Structures* 47:473), rotary inertia included;
    tends to ``"euler"`` as G → ∞. See :mod:`.beam_hermite`.
``"b31"``
    Abaqus B31-type: linear interpolation, one-point transverse shear, Abaqus slenderness
    compensation; consistent linear mass. See :mod:`.beam_b31`.

All three: axial EA/L and torsion GJ/L with linear interpolation, consistent linear axial and
torsional mass (polar inertia ρ(I_y + I_z)). Rotary inertia per length is
``mass_per_length / area · I``. ``lumped_mass=True`` puts, for every formulation, half of the
element's mass ρA·L and of each rotary inertia ρI·L (I_y, I_z, polar) on each node. Abaqus/Standard
lumps the translational mass of 2-node beams and uses a lumped mass for B31 by default
(``LUMPED=YES``); how it splits the rotary inertia (isotropic polar value or exact tensor) is
an option there, here it is per axis.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from turnout.errors import InputError
from turnout.fe.elements.beam_b31 import b31_bending, slenderness_factor
from turnout.fe.elements.beam_hermite import interdependent_bending

FloatArray = NDArray[np.float64]

BEAM_FORMULATIONS = ("b31", "timoshenko", "euler")

# Local dofs of each 1-D sub-problem; the x-z plane stores −θy so that it shares the x-y
# convention θ = +dw/dx of the planar blocks.
_AXIAL = np.array([0, 6])
_TORSION = np.array([3, 9])
_PLANE_XY = np.array([1, 5, 7, 11])
_PLANE_XZ = np.array([2, 4, 8, 10])
_FLIP_XZ = np.array([1.0, -1.0, 1.0, -1.0])
_SPRING = np.array([[1.0, -1.0], [-1.0, 1.0]])


@dataclass(frozen=True)
class BeamProperties:
    """Section and material per element; every field is an array of shape (n,), SI units."""

    youngs_modulus: FloatArray  # E
    shear_modulus: FloatArray  # G
    area: FloatArray  # A
    shear_area_y: FloatArray  # κA for shear in local y
    shear_area_z: FloatArray  # κA for shear in local z
    second_moment_y: FloatArray  # I_y: bending in x-z (w, θy)
    second_moment_z: FloatArray  # I_z: bending in x-y (v, θz)
    torsion_constant: FloatArray  # J
    mass_per_length: FloatArray  # ρA


def _positive(name: str, value: ArrayLike, n: int) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    try:
        arr = np.broadcast_to(arr, (n,))
    except ValueError:
        raise InputError(name, arr.shape, f"an array of shape ({n},) is required") from None
    bad = ~(np.isfinite(arr) & (arr > 0.0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}[{i}]", float(arr[i]), "a finite value > 0 is required")
    return arr


def _check(length: ArrayLike, props: BeamProperties) -> tuple[FloatArray, dict[str, FloatArray]]:
    L = np.atleast_1d(np.asarray(length, dtype=float))
    if L.ndim != 1:
        raise InputError("length", L.shape, "a 1-D array of element lengths is required")
    L = _positive("length", L, L.shape[0])
    values = {f.name: _positive(f.name, getattr(props, f.name), L.shape[0]) for f in fields(props)}
    return L, values


def _place(out: FloatArray, dofs: NDArray[np.intp], block: FloatArray) -> None:
    out[:, dofs[:, None], dofs[None, :]] = block


def _line2(coef: FloatArray, lumped: bool) -> FloatArray:
    """2x2 linear-interpolation mass block for a total ``coef`` (consistent or lumped)."""
    n = coef.shape[0]
    blk = np.empty((n, 2, 2))
    if lumped:
        blk[:] = np.diag([0.5, 0.5])
    else:
        blk[:] = np.array([[1.0, 0.5], [0.5, 1.0]]) / 3.0
    return coef[:, None, None] * blk


def _lumped_bending(length: FloatArray, rho_a: FloatArray, rho_i: FloatArray) -> FloatArray:
    m = np.zeros((length.shape[0], 4, 4))
    m[:, [0, 2], [0, 2]] = (0.5 * rho_a * length)[:, None]
    m[:, [1, 3], [1, 3]] = (0.5 * rho_i * length)[:, None]
    return m


def local_beam_matrices(
    length: ArrayLike,
    props: BeamProperties,
    formulation: str = "b31",
    *,
    lumped_mass: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """Return (K, M), each (n, 12, 12), in local axes.

    Dof order per node ``[u, v, w, θx, θy, θz]``, node 1 then node 2.
    """
    if formulation not in BEAM_FORMULATIONS:
        raise InputError(
            "formulation", formulation, "one of " + ", ".join(map(repr, BEAM_FORMULATIONS))
        )
    L, p = _check(length, props)
    n = L.shape[0]
    E, G, A = p["youngs_modulus"], p["shear_modulus"], p["area"]
    density = p["mass_per_length"] / A  # ρ, for the rotary inertia ρI

    K = np.zeros((n, 12, 12))
    M = np.zeros((n, 12, 12))
    _place(K, _AXIAL, E[:, None, None] * A[:, None, None] / L[:, None, None] * _SPRING)
    _place(M, _AXIAL, _line2(p["mass_per_length"] * L, lumped_mass))
    polar = density * (p["second_moment_y"] + p["second_moment_z"])
    _place(K, _TORSION, (G * p["torsion_constant"] / L)[:, None, None] * _SPRING)
    _place(M, _TORSION, _line2(polar * L, lumped_mass))

    planes = (
        (_PLANE_XY, p["second_moment_z"], p["shear_area_y"], None),
        (_PLANE_XZ, p["second_moment_y"], p["shear_area_z"], _FLIP_XZ),
    )
    for dofs, inertia, shear_area, flip in planes:
        ei, gas, rho_i = E * inertia, G * shear_area, density * inertia
        if formulation == "b31":
            fp = slenderness_factor(L, A, inertia)
            k, m = b31_bending(L, ei, fp * gas, p["mass_per_length"], rho_i)
        else:
            phi = 12.0 * ei / (gas * L**2) if formulation == "timoshenko" else np.zeros(n)
            k, m = interdependent_bending(L, ei, phi, p["mass_per_length"], rho_i)
        if lumped_mass:
            m = _lumped_bending(L, p["mass_per_length"], rho_i)
        if flip is not None:
            sign = flip[:, None] * flip[None, :]
            k, m = k * sign, m * sign
        _place(K, dofs, k)
        _place(M, dofs, m)
    return K, M


def too_short(start: FloatArray, end: FloatArray) -> NDArray[np.bool_]:
    """Elements from ``start`` to ``end`` (n, 3) too short for a direction: below 1e-12 of
    their coordinates' size (or not finite)."""
    with np.errstate(over="ignore", invalid="ignore"):
        length = np.linalg.norm(end - start, axis=1)
    scale = np.maximum(np.maximum(np.abs(start).max(axis=1), np.abs(end).max(axis=1)), 1.0)
    return ~(length > 1e-12 * scale)


def beam_rotations(start: ArrayLike, end: ArrayLike, up: ArrayLike | None = None) -> FloatArray:
    """(n, 3, 3) rotations whose rows are the local x, y, z axes in global coordinates.

    x runs from ``start`` to ``end``; z is the part of ``up`` (default global (0, 0, 1), one
    vector or one per element) normal to x; y = z × x, so the frame is right-handed.
    """
    a = np.atleast_2d(np.asarray(start, dtype=float))
    b = np.atleast_2d(np.asarray(end, dtype=float))
    axis = b - a
    length = np.linalg.norm(axis, axis=1)
    short = too_short(a, b)
    if short.any():
        i = int(np.flatnonzero(short)[0])
        raise InputError(f"end[{i}]", b[i].tolist(), "an element of non-zero length is required")
    ex = axis / length[:, None]
    ref = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=float)
    ref = np.broadcast_to(ref, ex.shape)
    ref_norm = np.linalg.norm(ref, axis=1)
    ez = ref - np.einsum("ij,ij->i", ref, ex)[:, None] * ex
    ez_norm = np.linalg.norm(ez, axis=1)
    parallel = ~(ez_norm > 1e-8 * ref_norm)
    if parallel.any():
        i = int(np.flatnonzero(parallel)[0])
        raise InputError(
            "up", ref[i].tolist(), f"a vector not parallel to element {i}'s axis is required"
        )
    ez = ez / ez_norm[:, None]
    ey = np.cross(ez, ex)
    return np.stack([ex, ey, ez], axis=1)


def global_beam_matrices(
    coords: ArrayLike,
    connectivity: ArrayLike,
    props: BeamProperties,
    formulation: str = "b31",
    *,
    up: ArrayLike | None = None,
    lumped_mass: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """(K, M), each (n, 12, 12), in global axes: ``Tᵀ K T`` with T = diag(R, R, R, R).

    ``coords`` is (N, 3); ``connectivity`` (n, 2) holds node row indices.
    """
    xyz = np.asarray(coords, dtype=float)
    conn = np.asarray(connectivity, dtype=np.intp)
    if conn.ndim != 2 or conn.shape[1] != 2:
        raise InputError("connectivity", conn.shape, "an (n, 2) array of node indices")
    start, end = xyz[conn[:, 0]], xyz[conn[:, 1]]
    R = beam_rotations(start, end, up)
    K, M = local_beam_matrices(
        np.linalg.norm(end - start, axis=1), props, formulation, lumped_mass=lumped_mass
    )
    return _to_global(K, R), _to_global(M, R)


def _to_global(local: FloatArray, R: FloatArray) -> FloatArray:
    n = local.shape[0]
    blocks = local.reshape(n, 4, 3, 4, 3)
    out = np.einsum("nki,nakbl,nlj->naibj", R, blocks, R, optimize=True)
    return out.reshape(n, 12, 12)

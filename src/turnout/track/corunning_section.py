"""UoB's co-running track (the paper's Figure 2): one planar cross-section per wheelset.

The section travels with its wheelset and carries **every rail body the wheelset can touch**:
four rail *slots*, two per wheel (slot ``s = 2·side + j``, side 0 left, 1 right, ``j`` the
wheel's pair slot of :class:`~turnout.simulation.rails.SideTable`: the stock and the switch
rail, the wing rail and the nose, a running rail and its check rail), on **one shared sleeper**
and ballast. The 14 dofs of a section, z positive downwards, y positive to the right:

====================  ===========================================================
dofs 0–3, 4–7         lateral (y) and vertical (z) displacement of the rail of slot s
dof 8, 9, 10          sleeper lateral y_c, vertical z_c and roll θ (z = z_c + y θ at y)
dof 11                lateral ballast body
dofs 12, 13           vertical ballast bodies under the left and right support
====================  ===========================================================

Each rail sits on its own rail pad (Kelvin element, lateral and vertical) at its lateral
position b_s on the sleeper, so a load on the wing rail presses the nose down through the
sleeper and the two rails of a wheelset move together laterally with it. The sleeper rests at
y = ±a (``SUPPORT_Y``: the nominal rail positions) on two vertical ballast bodies on the ground
and laterally on one ballast body; every link is a Kelvin element. The section's compliance
between all contact points of the wheelset is therefore full, not diagonal. A slot that the
route never fills is *off*: its two dofs are decoupled (unit mass and spring), carry nothing,
and report the displacement of the wheel's other slot. A slot empty over a stretch (the switch
rail before its toe, the wing rail behind the switch) stays on the section with the parameters
of the nearest stretch where it carries (the paper's Figure 10: the switch rail moves before
the wheel reaches its toe).

A parameter row (:data:`N_ROW` values) holds the masses, springs and dampers and the geometry
(``SLOT_Y``, ``SUPPORT_Y``, ``SLOT_ON``); rows are tuned along the route
(:mod:`turnout.track.corunning_section_tuning`) and interpolated linearly in the section's
abscissa, the left wheel's x. Lateral and vertical are uncoupled (the FE model's rails have no
roll), so the section is two planar systems sharing a time step; one Cholesky factorisation of
the 14 × 14 effective matrix per section and step (parameters frozen at the end-of-step
position) gives the load-free response and the compliance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

N_SLOTS = 4
"""Rail slots per section: two per wheel."""
N_DOFS = 14
RAIL_Y, RAIL_Z = 0, 4  # first lateral and vertical rail dof
SLEEPER_Y, SLEEPER_Z, SLEEPER_ROLL, BALLAST_Y, BALLAST_LEFT, BALLAST_RIGHT = range(8, 14)

# parameter row: per slot s at 6 s: rail mass, pad stiffness, pad damping (y), then (z)
MASS_Y, PAD_K_Y, PAD_C_Y, MASS_Z, PAD_K_Z, PAD_C_Z = range(6)
SLEEPER_MASS_Y, BALLAST_K_Y, BALLAST_C_Y, BALLAST_MASS_Y, GROUND_K_Y, GROUND_C_Y = range(24, 30)
SLEEPER_MASS_Z, SLEEPER_INERTIA = 30, 31
# per side at 32 + 5 side: ballast stiffness, damping, mass, ground stiffness, damping (z)
BALLAST_K_Z, BALLAST_C_Z, BALLAST_MASS_Z, GROUND_K_Z, GROUND_C_Z = range(5)
SIDE_Z = 32
SLOT_Y = 42  # 42–45: lateral position of each slot's rail [m], positive right
SUPPORT_Y = 46  # a: the ballast supports at y = ±a [m]
SLOT_ON = 47  # 47–50: 1 where the slot is on the section, 0 off
N_ROW = 51


def parameter_names() -> tuple[str, ...]:
    """The name of each row entry, SI units (kg, kg m², N/m, N s/m, m)."""
    names: list[str] = []
    for s in range(N_SLOTS):
        for d in ("y", "z"):
            names += [f"rail_mass_{d}_{s}", f"pad_stiffness_{d}_{s}", f"pad_damping_{d}_{s}"]
    names += ["sleeper_mass_y", "ballast_stiffness_y", "ballast_damping_y", "ballast_mass_y"]
    names += ["ground_stiffness_y", "ground_damping_y", "sleeper_mass_z", "sleeper_roll_inertia"]
    for side in ("left", "right"):
        names += [f"ballast_stiffness_z_{side}", f"ballast_damping_z_{side}"]
        names += [f"ballast_mass_z_{side}", f"ground_stiffness_z_{side}"]
        names += [f"ground_damping_z_{side}"]
    names += [f"slot_y_{s}" for s in range(N_SLOTS)] + ["support_y"]
    names += [f"slot_on_{s}" for s in range(N_SLOTS)]
    assert len(names) == N_ROW
    return tuple(names)


def _element_table() -> tuple[IntArray, IntArray, IntArray, FloatArray, IntArray]:
    """Kelvin elements (stiffness index, damping index, dofs (3), coefficients (3), geometry
    index (3)): element vector entry i is coef · (row[geo] if geo ≥ 0 else 1) at dof."""
    k, c, dof, coef, geo = [], [], [], [], []

    def element(ki: int, ci: int, entries: list[tuple[int, float, int]]) -> None:
        entries = entries + [(-1, 0.0, -1)] * (3 - len(entries))
        k.append(ki)
        c.append(ci)
        dof.append([e[0] for e in entries])
        coef.append([e[1] for e in entries])
        geo.append([e[2] for e in entries])

    for s in range(N_SLOTS):
        element(6 * s + PAD_K_Y, 6 * s + PAD_C_Y, [(RAIL_Y + s, 1.0, -1), (SLEEPER_Y, -1.0, -1)])
        element(
            6 * s + PAD_K_Z,
            6 * s + PAD_C_Z,
            [(RAIL_Z + s, 1.0, -1), (SLEEPER_Z, -1.0, -1), (SLEEPER_ROLL, -1.0, SLOT_Y + s)],
        )
    element(BALLAST_K_Y, BALLAST_C_Y, [(SLEEPER_Y, 1.0, -1), (BALLAST_Y, -1.0, -1)])
    element(GROUND_K_Y, GROUND_C_Y, [(BALLAST_Y, 1.0, -1)])
    for side, body in ((0, BALLAST_LEFT), (1, BALLAST_RIGHT)):
        base = SIDE_Z + 5 * side
        sign = -1.0 if side == 0 else 1.0  # the support at y = ∓a
        element(
            base + BALLAST_K_Z,
            base + BALLAST_C_Z,
            [(SLEEPER_Z, 1.0, -1), (SLEEPER_ROLL, sign, SUPPORT_Y), (body, -1.0, -1)],
        )
        element(base + GROUND_K_Z, base + GROUND_C_Z, [(body, 1.0, -1)])
    return (
        np.array(k, dtype=np.int64),
        np.array(c, dtype=np.int64),
        np.array(dof, dtype=np.int64),
        np.array(coef, dtype=float),
        np.array(geo, dtype=np.int64),
    )


ELEMENT_K, ELEMENT_C, ELEMENT_DOF, ELEMENT_COEF, ELEMENT_GEO = _element_table()
MASS_OF = np.array(
    [6 * s + MASS_Y for s in range(N_SLOTS)]
    + [6 * s + MASS_Z for s in range(N_SLOTS)]
    + [SLEEPER_MASS_Y, SLEEPER_MASS_Z, SLEEPER_INERTIA, BALLAST_MASS_Y]
    + [SIDE_Z + BALLAST_MASS_Z, SIDE_Z + 5 + BALLAST_MASS_Z],
    dtype=np.int64,
)
"""Row index of the mass (or roll inertia) of each dof."""
LATERAL_DOFS = np.array([0, 1, 2, 3, SLEEPER_Y, BALLAST_Y], dtype=np.int64)
VERTICAL_DOFS = np.array(
    [4, 5, 6, 7, SLEEPER_Z, SLEEPER_ROLL, BALLAST_LEFT, BALLAST_RIGHT], dtype=np.int64
)


@numba.njit(cache=True, nogil=True)
def element_vector(row, e, out):
    """The element vector of element ``e`` at the row's geometry into ``out`` (N_DOFS,)."""
    out[:] = 0.0
    for i in range(3):
        d = ELEMENT_DOF[e, i]
        if d < 0:
            continue
        g = ELEMENT_GEO[e, i]
        out[d] += ELEMENT_COEF[e, i] * (row[g] if g >= 0 else 1.0)


@numba.njit(cache=True, nogil=True)
def slot_on(row, s):
    return row[SLOT_ON + s] >= 0.5


@numba.njit(cache=True, nogil=True)
def assemble(row, M, C, K):
    """Mass, damping and stiffness matrices (N_DOFS, N_DOFS) of the section of ``row``."""
    assemble_into(row, M, C, K, np.empty(N_DOFS))


@numba.njit(cache=True, nogil=True)
def assemble_into(row, M, C, K, vec):
    """:func:`assemble` with ``vec`` (N_DOFS,) as scratch: what the time step calls, so that
    it allocates nothing."""
    M[:] = 0.0
    C[:] = 0.0
    K[:] = 0.0
    for d in range(N_DOFS):
        M[d, d] = row[MASS_OF[d]]
    for e in range(ELEMENT_K.size):
        if e < 2 * N_SLOTS and not slot_on(row, e // 2):
            continue
        element_vector(row, e, vec)
        k = row[ELEMENT_K[e]]
        c = row[ELEMENT_C[e]]
        for i in range(N_DOFS):
            if vec[i] == 0.0:
                continue
            for j in range(N_DOFS):
                K[i, j] += k * vec[i] * vec[j]
                C[i, j] += c * vec[i] * vec[j]
    for s in range(N_SLOTS):
        if not slot_on(row, s):  # decoupled: unit mass on a unit spring, never loaded
            for d in (RAIL_Y + s, RAIL_Z + s):
                M[d, d] = 1.0
                K[d, d] = 1.0


@numba.njit(cache=True, nogil=True)
def cholesky_in_place(A):
    """A = L Lᵀ, L written into the lower triangle of A (A symmetric positive definite)."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        A[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / A[j, j]


@numba.njit(cache=True, nogil=True)
def cholesky_solve(L, b):
    """Solve L Lᵀ x = b in place of b."""
    n = L.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= L[i, k] * b[k]
        b[i] = t / L[i, i]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= L[k, i] * b[k]
        b[i] = t / L[i, i]


def receptance_matrix(row: FloatArray, omega: FloatArray) -> NDArray[np.complex128]:
    """(f, 8, 8) receptance [m/N] between the rail dofs (y₀…y₃, z₀…z₃) of ``row``'s section
    at ``omega`` [rad/s] (e^{+iωt}: a dissipative receptance has Im H ≤ 0)."""
    M, C, K = (np.empty((N_DOFS, N_DOFS)) for _ in range(3))
    assemble(np.ascontiguousarray(row, dtype=float), M, C, K)
    w = np.asarray(omega, dtype=float)[:, None, None]
    A = K[None] - w**2 * M[None] + 1j * w * C[None]
    rhs = np.zeros((N_DOFS, 2 * N_SLOTS), dtype=complex)
    rhs[np.arange(2 * N_SLOTS), np.arange(2 * N_SLOTS)] = 1.0
    X = np.linalg.solve(A, np.broadcast_to(rhs, (w.shape[0], N_DOFS, 2 * N_SLOTS)))
    return np.asarray(X[:, : 2 * N_SLOTS, :], dtype=np.complex128)


def static_compliance(row: FloatArray) -> FloatArray:
    """(8, 8) static compliance [m/N] between the rail dofs of ``row``'s section."""
    M, C, K = (np.empty((N_DOFS, N_DOFS)) for _ in range(3))
    assemble(np.ascontiguousarray(row, dtype=float), M, C, K)
    return np.asarray(np.linalg.inv(K)[: 2 * N_SLOTS, : 2 * N_SLOTS], dtype=np.float64)


def n_dofs_of(row: FloatArray) -> int:
    """The section's dofs: two per rail on it, six of sleeper and ballast."""
    return 2 * int(np.sum(np.asarray(row)[SLOT_ON : SLOT_ON + N_SLOTS] >= 0.5)) + 6


@dataclass(frozen=True, eq=False)
class SectionSlots:
    """What the co-running section of a wheelset carries along a route, at positions ``x``.

    Attributes:
        x: (g,) the section's abscissa, the left wheel's model x [m], increasing.
        side_x: (g, 2) the model x of the left and the right wheel there [m].
        body: (g, 4) per slot the index into ``names`` of its rail body (−1: empty there).
        lateral_m: (g, 4) lateral position of each slot's rail centre line from the route's
            centre line [m], positive to the right (meaningful where the slot holds a body).
        names: the rail bodies.
        support_m: half the distance between the sleeper's two ballast supports [m].
        route: the route's name, for the record.
        zones: section abscissae [m] where the paper's zones meet (plain line, switch
            panel, crossing panel, plain line): where the zone-constant variant changes its
            parameters; empty on a plain line.
    """

    x: FloatArray
    side_x: FloatArray
    body: IntArray
    lateral_m: FloatArray
    names: tuple[str, ...]
    support_m: float
    route: str = ""
    zones: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        g = self.x.size
        if g < 2 or np.any(np.diff(self.x) <= 0):
            raise InputError("section positions", g, "at least two increasing positions")
        if self.body.shape != (g, N_SLOTS) or self.lateral_m.shape != (g, N_SLOTS):
            raise InputError("section slots", self.body.shape, f"({g}, {N_SLOTS})")
        if np.any(self.body.max(axis=1)[:, None] < 0):
            raise InputError("section slots", "a position with no rail", "a rail everywhere")

    def on(self) -> NDArray[np.bool_]:
        """(4,) the slots that hold a body somewhere along the positions."""
        return np.asarray(np.any(self.body >= 0, axis=0))


__all__ = [
    "N_DOFS",
    "N_ROW",
    "N_SLOTS",
    "SectionSlots",
    "assemble",
    "n_dofs_of",
    "parameter_names",
    "receptance_matrix",
    "static_compliance",
]

"""Point loads onto rail nodes and rail displacements at points, by Hermite cubics.

The paper's mapping (VOCO, SDITT): a force at position x on a rail is spread onto the two nodes
of the element that holds x with the beam's cubic Hermite shape functions, and the rail
displacement at x is read back with the same functions, so load and response are
work-conjugate. With z downwards and the right-hand rule, the slopes are dw/dx = -θy for the
vertical displacement w = uz and dv/dx = +θz for the lateral displacement v = uy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.dofs import RY, RZ, UY, UZ
from turnout.fe.model import Body, FEModel

DIRECTIONS = {"y": (UY, RZ, 1.0), "z": (UZ, RY, -1.0)}
"""Direction → (translation component, rotation component, slope sign)."""


def hermite(xi: NDArray[np.float64], length: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 4) cubic Hermite weights for (w₁, w₁', w₂, w₂') at local coordinate ξ ∈ [0, 1]."""
    xi2, xi3 = xi * xi, xi * xi * xi
    return np.column_stack(
        [
            1.0 - 3.0 * xi2 + 2.0 * xi3,
            length * (xi - 2.0 * xi2 + xi3),
            3.0 * xi2 - 2.0 * xi3,
            length * (xi3 - xi2),
        ]
    )


def rail_positions(model: FEModel, body: Body) -> NDArray[np.float64]:
    """Position of each node of a rail body along the track (its x coordinate) [m]."""
    return model.coords[body.nodes, 0]


@dataclass(frozen=True, eq=False)
class PointMap:
    """Dof numbers (n, 4) and weights (n, 4) for n points in one direction.

    ``u(point) = Σ weights · u[dofs]`` and a force F at the point is ``F · weights`` on ``dofs``.
    Constrained dofs carry number -1 and are ignored.
    """

    dofs: NDArray[np.int64]
    weights: NDArray[np.float64]

    def matrix(self, n_dofs: int) -> sp.csr_matrix:
        """(n points, n_dofs) sparse interpolation matrix H: u(points) = H u."""
        rows = np.repeat(np.arange(self.dofs.shape[0]), 4).reshape(self.dofs.shape)
        keep = self.dofs >= 0
        return sp.csr_matrix(
            (self.weights[keep], (rows[keep], self.dofs[keep])),
            shape=(self.dofs.shape[0], n_dofs),
        )


def point_map(
    model: FEModel, rail: str, x: NDArray[np.float64] | float, direction: str
) -> PointMap:
    """Interpolation of rail ``rail`` in ``direction`` (``y`` or ``z``) at positions ``x`` [m].

    >>> import turnout
    >>> model = turnout.load_model("plain-line", {"length": 30.0})
    >>> at = turnout.point_map(model, "left_rail", 15.3, "z")   # Hermite weights of 4 dofs
    >>> at.dofs.shape, at.matrix(model.dofs.n_dofs).shape[0]
    ((1, 4), 1)
    """
    if direction not in DIRECTIONS:
        raise InputError("direction", direction, "'y' (lateral) or 'z' (vertical)")
    body = model.rail(rail)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    s = rail_positions(model, body)
    outside = (x < s[0] - 1e-12) | (x > s[-1] + 1e-12)
    if np.any(outside):
        raise InputError(
            f"position on {rail}", float(x[outside][0]), f"{s[0]:.3f} m ≤ x ≤ {s[-1]:.3f} m"
        )
    element = np.clip(np.searchsorted(s, x, side="right") - 1, 0, s.size - 2)
    length = s[element + 1] - s[element]
    xi = np.clip((x - s[element]) / length, 0.0, 1.0)
    translation, rotation, sign = DIRECTIONS[direction]
    index = model.dofs.index
    a, b = body.nodes[element], body.nodes[element + 1]
    dofs = np.column_stack(
        [index[a, translation], index[a, rotation], index[b, translation], index[b, rotation]]
    )
    weights = hermite(xi, length) * np.array([1.0, sign, 1.0, sign])
    return PointMap(dofs=dofs, weights=weights)


def load_vector(model: FEModel, rail: str, x: float, direction: str, force: float = 1.0):
    """Consistent nodal load vector of a point force ``force`` [N] at ``x`` on ``rail``."""
    mapping = point_map(model, rail, x, direction)
    f = np.zeros(model.dofs.n_dofs)
    keep = mapping.dofs[0] >= 0
    np.add.at(f, mapping.dofs[0][keep], force * mapping.weights[0][keep])
    return f

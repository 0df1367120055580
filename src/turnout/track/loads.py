"""Contact points ↔ FE dofs: the Hermite interpolation H of a set of points, kept compact.

Each row of H (y₀, z₀, y₁, z₁, … for the points) touches four dofs: translation and rotation of
the two nodes of the rail element that holds the point. :class:`LoadMap` keeps those four dof
numbers and weights per row, so a time step reads the rail at the points (``H u``) and spreads
the forces (``Hᵀ F``) with a gather and a scatter instead of sparse-matrix products, and a
formulation can tell which rows moved onto another element since the last step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.interpolation import DIRECTIONS, rail_positions
from turnout.fe.model import FEModel
from turnout.track import kernels
from turnout.track.base import ContactPoints


@dataclass(frozen=True, eq=False)
class LoadMap:
    """H of 2n rows as (2n, 4) dof numbers and weights.

    Constrained dofs are stored as dof 0 with weight 0, so gathers need no mask.
    """

    dofs: NDArray[np.int64]
    weights: NDArray[np.float64]
    n_dofs: int

    def gather(self, u: NDArray) -> NDArray:
        """``H u``: (2n,) values at the rows for a field ``u`` (n_dofs,) or (n_dofs, m)."""
        if u.ndim == 1:
            return np.einsum("rk,rk->r", u[self.dofs], self.weights)
        return np.einsum("rkm,rk->rm", u[self.dofs], self.weights)

    def scatter(self, forces: NDArray[np.float64]) -> NDArray[np.float64]:
        """``Hᵀ F``: the consistent nodal load vector (n_dofs,) of row forces ``F`` (2n,)."""
        out = np.zeros(self.n_dofs)
        self.scatter_into(out, forces)
        return out

    def scatter_into(
        self, out: NDArray[np.float64], forces: NDArray[np.float64], scale: float = 1.0
    ) -> None:
        """``out += scale · Hᵀ F`` in place (no n_dofs temporary)."""
        kernels.scatter_add(out, self.dofs, self.weights, np.asarray(forces, dtype=float), scale)

    def matrix(self) -> sp.csr_matrix:
        """H as a sparse (2n, n_dofs) matrix."""
        rows = np.broadcast_to(np.arange(self.dofs.shape[0])[:, None], self.dofs.shape)
        keep = self.weights != 0.0
        return sp.csr_matrix(
            (self.weights[keep], (rows[keep], self.dofs[keep])),
            shape=(self.dofs.shape[0], self.n_dofs),
        )


class MapperTables(NamedTuple):
    """The rails' node tables for compiled point mapping (:meth:`PointMapper.tables`):
    ``offsets`` (n_rails + 1,) into ``s`` (node x [m], per rail increasing), ``dofs`` (2, n, 2)
    the (translation, rotation) dof of each node per direction (y, z), 0 where constrained,
    ``active`` (2, n, 2) 1.0 / 0.0 for those, ``signs`` (2, 4) the Hermite slope signs."""

    offsets: NDArray[np.int64]
    s: NDArray[np.float64]
    dofs: NDArray[np.int64]
    active: NDArray[np.float64]
    signs: NDArray[np.float64]


@numba.njit(cache=True, nogil=True)
def map_point(tables, rail, x, out_dofs, out_weights):
    """Hermite dofs and weights (2, 4) of the point at ``x`` on rail ``rail`` (directions y,
    z) into ``out_dofs``, ``out_weights``; returns False if ``x`` lies off the rail."""
    offsets, s, dofs, active, signs = tables
    lo, hi = offsets[rail], offsets[rail + 1]
    if x < s[lo] - 1e-12 or x > s[hi - 1] + 1e-12:
        return False
    e = np.searchsorted(s[lo:hi], x, side="right") - 1
    e = min(max(e, 0), hi - lo - 2)
    a = lo + e
    length = s[a + 1] - s[a]
    t = min(max((x - s[a]) / length, 0.0), 1.0)
    t2 = t * t
    t3 = t2 * t
    h0 = 1.0 - 3.0 * t2 + 2.0 * t3
    h1 = length * (t - 2.0 * t2 + t3)
    h2 = 3.0 * t2 - 2.0 * t3
    h3 = length * (t3 - t2)
    for d in range(2):
        for k in range(4):
            node = a + k // 2
            c = k % 2
            out_dofs[d, k] = dofs[d, node, c]
            weight = h0 if k == 0 else h1 if k == 1 else h2 if k == 2 else h3
            out_weights[d, k] = weight * signs[d, k] * active[d, node, c]
    return True


@numba.njit(cache=True, nogil=True)
def _map_points(tables, rail, x, out_dofs, out_weights):
    """Fill (n, 2, 4) dofs and weights; returns the index of a point off its rail, or -1."""
    for i in range(x.size):
        if not map_point(tables, rail[i], x[i], out_dofs[i], out_weights[i]):
            return i
    return -1


class PointMapper:
    """Builds :class:`LoadMap` s for one model; the rails' node tables are made once."""

    def __init__(self, model: FEModel) -> None:
        self.model = model
        self._n_dofs = model.dofs.n_dofs
        names = tuple(model.rail_names)
        self._rail_id = {name: i for i, name in enumerate(names)}
        index = model.dofs.index
        bodies = [model.rail(name) for name in names]
        self._s = np.concatenate([rail_positions(model, body) for body in bodies])
        self._offsets = np.cumsum([0] + [body.nodes.size for body in bodies]).astype(np.int64)
        nodes = np.concatenate([body.nodes for body in bodies])
        # (2 directions, all rail nodes, translation / rotation)
        table = np.stack(
            [
                np.stack([index[nodes, t], index[nodes, r]], axis=1)
                for t, r, _ in (DIRECTIONS["y"], DIRECTIONS["z"])
            ]
        )
        self.tables = MapperTables(
            self._offsets,
            np.ascontiguousarray(self._s, dtype=float),
            np.ascontiguousarray(np.where(table >= 0, table, 0)),
            np.ascontiguousarray((table >= 0).astype(float)),
            np.array([[1.0, s, 1.0, s] for _, _, s in (DIRECTIONS["y"], DIRECTIONS["z"])]),
        )

    def map(self, points: ContactPoints) -> LoadMap:
        """H of ``points``: rows (y₀, z₀, y₁, z₁, …)."""
        n = len(points)
        try:
            rail = np.array([self._rail_id[name] for name in points.rails], dtype=np.int64)
        except KeyError:
            bad = next(r for r in points.rails if r not in self._rail_id)
            self.model.rail(bad)  # raises the model's error naming the rail bodies
            raise
        dofs = np.empty((n, 2, 4), dtype=np.int64)
        weights = np.empty((n, 2, 4))
        off = _map_points(self.tables, rail, points.x, dofs, weights)
        if off >= 0:
            lo, hi = self._offsets[rail[off]], self._offsets[rail[off] + 1]
            raise InputError(
                f"position on {points.rails[off]}",
                float(points.x[off]),
                f"{self._s[lo]:.3f} m ≤ x ≤ {self._s[hi - 1]:.3f} m",
            )
        return LoadMap(dofs.reshape(2 * n, 4), weights.reshape(2 * n, 4), self._n_dofs)


def interpolation_matrix(model: FEModel, points: ContactPoints) -> sp.csr_matrix:
    """(2n, n_dofs) H with rows (y₀, z₀, y₁, z₁, …): u(points) = H u, f = Hᵀ F."""
    return PointMapper(model).map(points).matrix()


def as_vector(forces: np.ndarray) -> np.ndarray:
    """(n, 2) forces → (2n,) in (y₀, z₀, y₁, z₁, …) order."""
    return np.asarray(forces, dtype=float).reshape(-1)

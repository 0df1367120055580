"""Degree-of-freedom numbering: six components per node, constrained ones left out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
"""Nodal components in global axes: translations, then rotations (right-hand rule)."""

UX, UY, UZ, RX, RY, RZ = range(6)


@dataclass(frozen=True, eq=False)
class DofMap:
    """``index[row, component]`` is the global equation number, or -1 where constrained."""

    index: NDArray[np.int64]

    @classmethod
    def from_active(cls, active: NDArray[np.bool_]) -> DofMap:
        index = np.full(active.shape, -1, dtype=np.int64)
        index[active] = np.arange(int(np.count_nonzero(active)), dtype=np.int64)
        return cls(index=index)

    @property
    def n_dofs(self) -> int:
        return int(np.count_nonzero(self.index >= 0))

    def element_dofs(self, connectivity: NDArray[np.int64]) -> NDArray[np.int64]:
        """(n, 6 × nodes per element) equation numbers; -1 for constrained or ground."""
        rows = np.asarray(connectivity)
        table = np.vstack([self.index, np.full((1, 6), -1, dtype=np.int64)])
        # row -1 (ground) picks the appended all-constrained row
        return table[rows].reshape(rows.shape[0], 6 * rows.shape[1])

    def node_dof(self, row: int, component: int) -> int:
        return int(self.index[row, component])

"""The FE model container: nodes, elements, dof activity, bodies and named node sets.

A model is plain data (NumPy arrays); element matrices and assembly live in
:mod:`turnout.fe.elements` and :mod:`turnout.fe.assembly`. Node *rows* (0..N-1) index the arrays;
node *ids* (``node_ids``) are the user-facing numbers (body code × 10⁶ + running index).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from turnout.design.sections import BeamSection
from turnout.errors import InputError
from turnout.fe.dofs import DofMap

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

GROUND = -1
"""Second node of a node-to-ground bushing."""

NODE_ID_FACTOR = 1_000_000
"""Node id = body code × NODE_ID_FACTOR + running index along the body (the paper's numbering),
shared by the generators (:mod:`turnout.model.bodies`) and the deck reader, which recovers a
deck's bodies from it."""


@dataclass(frozen=True, eq=False)
class BeamElements:
    """Two-node beams: ``connectivity`` (n, 2) node rows, ``section`` (n,) index into the
    model's sections, ``orientation`` (n, 3) the global direction that local z is aligned with
    (the projection normal to the axis; global z, downwards, for every track beam)."""

    connectivity: IntArray
    section: IntArray
    orientation: FloatArray

    def __len__(self) -> int:
        return int(self.connectivity.shape[0])


@dataclass(frozen=True, eq=False)
class Bushings:
    """Kelvin bushings: ``nodes`` (n, 2) node rows, the second :data:`GROUND` for node-to-ground;
    ``stiffness`` [N/m or N m/rad] and ``damping`` [N s/m or N m s/rad], (n, 6) per global dof
    direction (ux, uy, uz, θx, θy, θz); ``kind`` (n,) index into the model's bushing kinds."""

    nodes: IntArray
    stiffness: FloatArray
    damping: FloatArray
    kind: IntArray

    def __len__(self) -> int:
        return int(self.nodes.shape[0])


@dataclass(frozen=True, eq=False)
class Body:
    """A named structural body: a rail or a sleeper, with its nodes and elements in order."""

    name: str
    kind: str
    code: int
    nodes: IntArray
    elements: IntArray


@dataclass(frozen=True, eq=False)
class FEModel:
    """A linear track FE model (SI units; x along the track, y lateral, z down)."""

    name: str
    node_ids: IntArray
    coords: FloatArray
    active: BoolArray
    beams: BeamElements
    sections: tuple[BeamSection, ...]
    bushings: Bushings
    bushing_kinds: tuple[str, ...]
    bodies: dict[str, Body]
    element_formulation: str = "timoshenko"
    lumped_mass: bool = False
    node_sets: dict[str, IntArray] = field(default_factory=dict)
    named_nodes: dict[str, int] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return int(self.node_ids.shape[0])

    @cached_property
    def dofs(self) -> DofMap:
        """Global numbering of the active degrees of freedom."""
        return DofMap.from_active(self.active)

    @cached_property
    def _row_of_id(self) -> dict[int, int]:
        return {int(node_id): row for row, node_id in enumerate(self.node_ids)}

    def node_row(self, node: int | str) -> int:
        """Row of a node given by id (int or digits) or by name (e.g. ``switch``)."""
        if isinstance(node, str) and node in self.named_nodes:
            node = self.named_nodes[node]
        try:
            node_id = int(node)
        except ValueError:
            allowed = ", ".join(sorted(self.named_nodes)) or "none defined"
            raise InputError("node", node, f"a node id or a named node ({allowed})") from None
        try:
            return self._row_of_id[node_id]
        except KeyError:
            raise InputError("node", node, "the id of a node of this model") from None

    def body(self, name: str) -> Body:
        """A body by name; unknown names are an error listing the bodies of that kind."""
        try:
            return self.bodies[name]
        except KeyError:
            rails = ", ".join(self.rail_names)
            raise InputError("rail", name, f"one of the rail bodies: {rails}") from None

    @property
    def rail_names(self) -> tuple[str, ...]:
        return tuple(name for name, body in self.bodies.items() if body.kind == "rail")

    def rail(self, name: str) -> Body:
        """A rail body by name."""
        body = self.body(name)
        if body.kind != "rail":
            raise InputError("rail", name, "a rail body: " + ", ".join(self.rail_names))
        return body

    def element_counts(self) -> dict[str, int]:
        """Number of elements by type."""
        counts = {"beam": len(self.beams)}
        for index, kind in enumerate(self.bushing_kinds):
            counts[kind] = int(np.count_nonzero(self.bushings.kind == index))
        return counts

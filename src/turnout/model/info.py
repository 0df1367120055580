"""A model's key figures: nodes, elements by kind, active dofs, rails, length, named nodes
(``turnout model info``).

>>> import turnout
>>> info = turnout.model_info("plain-line", {"length": 12.0})
>>> info.rails, info.length_m, info.elements["rail_pad"]
(('left_rail', 'right_rail'), 12.0, 40)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from turnout.fe.interpolation import rail_positions
from turnout.fe.model import FEModel
from turnout.model.registry import as_model


@dataclass(frozen=True)
class ModelInfo:
    """Key figures of a model.

    Attributes:
        model: the model's name (``plain-line``, ``turnout``, a deck's name).
        nodes: number of nodes.
        elements: number of elements by kind (``beam``, ``rail_pad``, ``ballast``, …).
        active_dofs: number of unconstrained degrees of freedom.
        rails: the rail bodies' names.
        length_m: extent of the rails along the track [m].
        named_nodes: node name → node id (the paper's reference nodes ``switch``, ``crossing``).
    """

    model: str
    nodes: int
    elements: dict[str, int]
    active_dofs: int
    rails: tuple[str, ...]
    length_m: float
    named_nodes: dict[str, int]

    def as_dict(self) -> dict[str, Any]:
        """The figures as plain data (what ``turnout model info --json`` prints)."""
        return {
            "model": self.model,
            "nodes": self.nodes,
            "elements": dict(self.elements),
            "active_dofs": self.active_dofs,
            "rails": list(self.rails),
            "length_m": self.length_m,
            "named_nodes": dict(self.named_nodes),
        }


def track_length(model: FEModel) -> float:
    """Extent of the rails along the track [m]."""
    xs = np.concatenate([rail_positions(model, model.rail(name)) for name in model.rail_names])
    return float(xs.max() - xs.min())


def model_info(model: str | FEModel, overrides: Mapping[str, Any] | None = None) -> ModelInfo:
    """Key figures of ``model`` (a generator name, a .toml design, an Abaqus .inp deck, with
    design ``overrides``; or a model already built).

    >>> import turnout
    >>> info = turnout.model_info("turnout")
    >>> info.named_nodes, info.active_dofs > 20_000
    ({'switch': 21000013, 'crossing': 25000079}, True)
    """
    built = as_model(model, overrides)
    return ModelInfo(
        model=built.name,
        nodes=built.n_nodes,
        elements=built.element_counts(),
        active_dofs=built.dofs.n_dofs,
        rails=tuple(built.rail_names),
        length_m=track_length(built),
        named_nodes={name: int(node) for name, node in built.named_nodes.items()},
    )

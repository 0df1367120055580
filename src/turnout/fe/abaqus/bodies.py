"""Bodies of a deck that does not name them: the paper's numbering, node id = code × 10⁶ + i.

Beam elements are grouped by the body code of their first node. A group running mainly along
x (summed |Δx| ≥ summed |Δy| over its elements) is a ``rail``, otherwise a ``sleeper``; its
nodes and elements are ordered along that axis. It takes the name of an element set holding
exactly its elements, if the deck has one, else ``body_<code>``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from turnout.fe.model import NODE_ID_FACTOR, Body


def infer_bodies(
    node_ids: NDArray[np.int64],
    coords: NDArray[np.float64],
    connectivity: NDArray[np.int64],
    elsets: Mapping[frozenset[int], str],
) -> dict[str, Body]:
    """Bodies from beam ``connectivity`` (node rows); ``elsets`` maps beam-index sets to names."""
    if connectivity.shape[0] == 0:
        return {}
    codes = node_ids[connectivity[:, 0]] // NODE_ID_FACTOR
    _, first = np.unique(codes, return_index=True)
    bodies: dict[str, Body] = {}
    for code in codes[np.sort(first)]:
        elements = np.flatnonzero(codes == code)
        ends = coords[connectivity[elements]]  # (n, 2, 3)
        delta = np.abs(ends[:, 1] - ends[:, 0]).sum(axis=0)
        kind = "rail" if delta[0] >= delta[1] else "sleeper"
        axis = 0 if kind == "rail" else 1
        middle = ends[:, :, axis].mean(axis=1)
        elements = elements[np.argsort(middle, kind="stable")]
        nodes = np.unique(connectivity[elements])
        nodes = nodes[np.argsort(coords[nodes, axis], kind="stable")]
        name = elsets.get(frozenset(int(e) for e in elements), f"body_{int(code)}")
        while name in bodies:
            name += "_"
        bodies[name] = Body(
            name=name,
            kind=kind,
            code=int(code),
            nodes=nodes.astype(np.int64),
            elements=elements.astype(np.int64),
        )
    return bodies

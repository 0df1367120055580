"""Static analyses: rail deflection and track stiffness under point loads."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.interpolation import point_map, rail_positions
from turnout.fe.model import FEModel
from turnout.fe.solvers import factorize_stiffness
from turnout.validation import require_positive


@dataclass(frozen=True)
class StaticDeflection:
    """Rail deflection under a point force (z positive downwards).

    Attributes:
        rail, position_m, direction: where the force acts and along which axis.
        force_N: the force.
        displacement_m: displacement of the loaded rail at the load point.
        stiffness_N_per_m: force / displacement.
        line_position_m, line_displacement_m: deflection line of the loaded rail.
    """

    rail: str
    position_m: float
    direction: str
    force_N: float
    displacement_m: float
    stiffness_N_per_m: float
    line_position_m: NDArray[np.float64]
    line_displacement_m: NDArray[np.float64]


@dataclass(frozen=True)
class TrackStiffness:
    """Point stiffness of a rail along the track [N/m] at the given positions [m]."""

    rail: str
    direction: str
    position_m: NDArray[np.float64]
    stiffness_N_per_m: NDArray[np.float64]


def static_deflection(
    model: FEModel,
    matrices: SystemMatrices,
    rail: str,
    position_m: float,
    *,
    direction: str = "z",
    force_N: float = 1.0,
    line_points: int = 401,
) -> StaticDeflection:
    """Solve K u = f for a point force on ``rail`` at ``position_m`` and read the deflection."""
    require_positive("force_N", force_N)
    load = point_map(model, rail, position_m, direction)
    f = force_N * load.matrix(matrices.n_dofs).toarray().ravel()
    u = factorize_stiffness(matrices.K, model)(f)
    at_load = float(load.weights[0] @ _gather(u, load.dofs[0]))
    s = rail_positions(model, model.rail(rail))
    line_x = np.linspace(s[0], s[-1], line_points)
    line = point_map(model, rail, line_x, direction).matrix(matrices.n_dofs) @ u
    return StaticDeflection(
        rail=rail,
        position_m=float(position_m),
        direction=direction,
        force_N=force_N,
        displacement_m=at_load,
        stiffness_N_per_m=force_N / at_load,
        line_position_m=line_x,
        line_displacement_m=np.asarray(line),
    )


def support_and_midspan_positions(model: FEModel, rail: str) -> NDArray[np.float64]:
    """Positions above each rail pad of ``rail`` and midway between consecutive pads [m]; in a
    deck whose bushings are not named ``rail_pad``, above each bushing or spring on the rail."""
    body = model.rail(rail)
    nodes = model.bushings.nodes
    if "rail_pad" in model.bushing_kinds:
        nodes = nodes[model.bushings.kind == model.bushing_kinds.index("rail_pad")]
    on_rail = nodes[np.isin(nodes, body.nodes)]
    x = np.sort(np.unique(model.coords[on_rail, 0]))
    if x.size == 0:
        raise InputError("rail", rail, "a rail supported by rail pads (bushings on its nodes)")
    middles = 0.5 * (x[:-1] + x[1:])
    return np.sort(np.concatenate([x, middles]))


def stiffness_along(
    model: FEModel,
    matrices: SystemMatrices,
    rail: str,
    positions_m: NDArray[np.float64] | None = None,
    *,
    direction: str = "z",
) -> TrackStiffness:
    """Point stiffness (load / own deflection) of ``rail`` at each position, one factorisation;
    by default above every rail pad and at every mid-span.

    >>> import turnout
    >>> model = turnout.load_model("plain-line", {"length": 30.0})
    >>> k = turnout.stiffness_along(model, turnout.assemble(model), "left_rail")
    >>> bool(30e6 < k.stiffness_N_per_m.mean() < 150e6)   # N/m
    True
    """
    x = support_and_midspan_positions(model, rail) if positions_m is None else positions_m
    x = np.atleast_1d(np.asarray(x, dtype=float))
    H = point_map(model, rail, x, direction).matrix(matrices.n_dofs)
    U = factorize_stiffness(matrices.K, model)(H.T.toarray())
    compliance = np.einsum("ij,ji->i", H.toarray(), U)
    return TrackStiffness(
        rail=rail, direction=direction, position_m=x, stiffness_N_per_m=1.0 / compliance
    )


def _gather(u: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    return np.where(dofs >= 0, u[np.maximum(dofs, 0)], 0.0)

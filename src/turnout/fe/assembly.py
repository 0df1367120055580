"""Sparse assembly of the global mass, damping and stiffness matrices (vectorised)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.design.sections import BeamSection
from turnout.fe.elements.beam import BeamProperties, global_beam_matrices
from turnout.fe.elements.bushing import bushing_matrices
from turnout.fe.model import FEModel


@dataclass(frozen=True, eq=False)
class SystemMatrices:
    """M, C, K of ``M ü + C u̇ + K u = f`` as CSC matrices over the active dofs (SI units)."""

    M: sp.csc_matrix
    C: sp.csc_matrix
    K: sp.csc_matrix

    @property
    def n_dofs(self) -> int:
        return int(self.K.shape[0])


def scatter(
    element_matrices: NDArray[np.float64], element_dofs: NDArray[np.int64], n_dofs: int
) -> sp.csc_matrix:
    """Sum (n, d, d) element matrices into an ``n_dofs`` square matrix; dofs < 0 are dropped."""
    rows = np.broadcast_to(element_dofs[:, :, None], element_matrices.shape)
    cols = np.broadcast_to(element_dofs[:, None, :], element_matrices.shape)
    keep = (rows >= 0) & (cols >= 0) & (element_matrices != 0.0)
    matrix = sp.coo_matrix(
        (element_matrices[keep], (rows[keep], cols[keep])), shape=(n_dofs, n_dofs)
    ).tocsc()
    matrix.sum_duplicates()
    matrix.eliminate_zeros()
    return matrix


def beam_properties(model: FEModel) -> BeamProperties:
    """Per-element section properties of the model's beams."""
    table = model.sections
    idx = model.beams.section

    def column(getter: Callable[[BeamSection], float]) -> NDArray[np.float64]:
        values = np.array([getter(s) for s in table], dtype=np.float64)
        return np.asarray(values[idx], dtype=np.float64)

    area = column(lambda s: s.area)
    shear_area = column(lambda s: s.shear_factor * s.area)
    return BeamProperties(
        youngs_modulus=column(lambda s: s.youngs_modulus),
        shear_modulus=column(lambda s: s.shear_modulus),
        area=area,
        shear_area_y=shear_area,
        shear_area_z=shear_area,
        # local z follows global z (vertical), so bending about local y is vertical bending
        second_moment_y=column(lambda s: s.second_moment_horizontal_axis),
        second_moment_z=column(lambda s: s.second_moment_vertical_axis),
        torsion_constant=column(lambda s: s.torsion_constant),
        mass_per_length=column(lambda s: s.mass_per_length),
    )


def assemble(model: FEModel) -> SystemMatrices:
    """Assemble M, C and K of ``model`` over its active dofs.

    >>> import turnout
    >>> system = turnout.assemble(turnout.load_model("plain-line", {"length": 30.0}))
    >>> system.K.shape == system.M.shape == system.C.shape == (system.n_dofs, system.n_dofs)
    True
    """
    dofs = model.dofs
    n = dofs.n_dofs
    beam_dofs = dofs.element_dofs(model.beams.connectivity)
    k_beam, m_beam = global_beam_matrices(
        model.coords,
        model.beams.connectivity,
        beam_properties(model),
        model.element_formulation,
        up=model.beams.orientation,
        lumped_mass=model.lumped_mass,
    )
    bush_dofs = dofs.element_dofs(model.bushings.nodes)
    K = scatter(k_beam, beam_dofs, n) + scatter(
        bushing_matrices(model.bushings.stiffness), bush_dofs, n
    )
    C = scatter(bushing_matrices(model.bushings.damping), bush_dofs, n)
    M = scatter(m_beam, beam_dofs, n)
    return SystemMatrices(M=M.tocsc(), C=C.tocsc(), K=K.tocsc())

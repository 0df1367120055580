"""Sparse assembly of the global mass, damping and stiffness matrices (vectorised)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.design.sections import BeamSection
from turnout.errors import InputError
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


class BeamOverflowError(InputError):
    """A beam whose element matrices are not finite: its section's values or its length are
    beyond floating point (E = 1e308, a coordinate of 1e200). ``element`` is its index."""

    def __init__(self, model: FEModel, element: int) -> None:
        self.element = element
        section = model.sections[int(model.beams.section[element])].name
        super().__init__(
            f"beam {element}", f"section {section}",
            "element matrices within floating point: the section's values or the beam's "
            "length overflow",
        )  # fmt: skip


def beam_matrices(model: FEModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(n, 12, 12) global stiffness and mass of ``model``'s beams; a beam whose matrices are
    not finite is a :class:`BeamOverflowError` (a NaN in K would otherwise surface as a
    wrong answer or a warning far from its cause)."""
    with np.errstate(over="ignore", invalid="ignore"):
        k_beam, m_beam = global_beam_matrices(
            model.coords,
            model.beams.connectivity,
            beam_properties(model),
            model.element_formulation,
            up=model.beams.orientation,
            lumped_mass=model.lumped_mass,
        )
    finite = np.isfinite(k_beam).all(axis=(1, 2)) & np.isfinite(m_beam).all(axis=(1, 2))
    if not finite.all():
        raise BeamOverflowError(model, int(np.flatnonzero(~finite)[0]))
    return k_beam, m_beam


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
    k_beam, m_beam = beam_matrices(model)
    bush_dofs = dofs.element_dofs(model.bushings.nodes)
    K = scatter(k_beam, beam_dofs, n) + scatter(
        bushing_matrices(model.bushings.stiffness), bush_dofs, n
    )
    C = scatter(bushing_matrices(model.bushings.damping), bush_dofs, n)
    M = scatter(m_beam, beam_dofs, n)
    for name, matrix in (("stiffness", K), ("damping", C), ("mass", M)):
        if not np.all(np.isfinite(matrix.data)):  # finite values whose sum overflows
            raise InputError(
                "model", model.name, f"a {name} matrix within floating point (its sum overflows)"
            )
    return SystemMatrices(M=M.tocsc(), C=C.tocsc(), K=K.tocsc())

"""Direct solves of the track's symmetric systems, factorising once per pattern.

Everything goes through the compiled sparse LDLᵀ of :mod:`turnout.fe.ldlt`: the symbolic
analysis is done once per sparsity pattern and each numeric factorisation costs about a
millisecond for a 20,000-dof track, an order of magnitude below SuperLU's set-up time (measured
in ``benchmarks/``). It needs nothing beyond numpy, scipy and numba.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.errors import InputError, TurnoutError
from turnout.fe.dofs import DOF_NAMES
from turnout.fe.ldlt import LDLT, SymbolicLDLT
from turnout.fe.model import FEModel

ZERO_PIVOT_RTOL = 1e-10
"""A stiffness pivot at most this fraction of its diagonal entry is a zero one: a motion the
model does not resist. Measured: a supported track's smallest ratio is 4e-4 (plain line, Euler
beams) to 1e-3 (turnout), an unsupported direction's is roundoff, 1e-15 or less."""

LOAD_RTOL = 1e-8
"""A load with a part along a free motion above this fraction (|zᵀf| / (‖z‖ ‖f‖)) loads it;
roundoff of a load that does not is ~1e-16 of that."""


def factorize_spd(A: sp.spmatrix) -> LDLT:
    """Factorise a symmetric positive definite matrix; the result solves A x = b."""
    return SymbolicLDLT.analyse(A).factor(A)


class UnsupportedLoadError(InputError):
    """A static load on a model that does not resist it: its stiffness is singular in the
    loaded direction (no supports there). The message names the nodes and directions."""

    def __init__(self, message: str) -> None:
        TurnoutError.__init__(self, message)
        self.parameter, self.value, self.allowed = "model", None, message


@dataclass(frozen=True, eq=False)
class StiffnessFactor:
    """A stiffness matrix factorised for static solves, where it may be singular: a deck that
    holds its rails only vertically is free along and across the track, and that is no error
    while no load acts there. Its free motions (the zero pivots) are held fixed, so a load that
    leaves them alone gets an exact solution (the one with each free motion's pivot dof at
    zero), and a load that moves one is an :class:`UnsupportedLoadError` naming the nodes and
    directions, not a near-singular solve (a stiffness of 4e-8 N/m from roundoff)."""

    factor: LDLT
    model: FEModel | None = None

    @classmethod
    def of(cls, K: sp.spmatrix, model: FEModel | None = None) -> StiffnessFactor:
        """Factorise stiffness ``K`` (of ``model``, whose nodes the errors name)."""
        return cls.from_symbolic(SymbolicLDLT.analyse(K), K, model)

    @classmethod
    def from_symbolic(
        cls,
        symbolic: SymbolicLDLT,
        K: sp.spmatrix | None = None,
        model: FEModel | None = None,
        *,
        data: NDArray | None = None,
    ) -> StiffnessFactor:
        """As :meth:`of` on an analysis done already (``K`` or its permuted ``data``)."""
        return cls(symbolic.factor(K, data=data, zero_rtol=ZERO_PIVOT_RTOL), model)

    @property
    def n_free(self) -> int:
        """Independent motions the model does not resist (0 for a supported model)."""
        return int(self.factor.zero_pivots.size)

    def require_supported(self, b: NDArray | sp.spmatrix) -> None:
        """Raise :class:`UnsupportedLoadError` if a load (column of ``b``) moves a free motion."""
        zero = self.factor.zero_pivots
        if zero.size == 0:
            return
        B = sp.csc_matrix(b).toarray() if sp.issparse(b) else np.asarray(b, dtype=float)
        B = B.reshape(B.shape[0], -1)
        along = self.factor.forward(B)[zero]  # (free, loads): zᵀ b
        ratio = np.abs(along) / (
            self._null_norms[:, None] * np.maximum(np.linalg.norm(B, axis=0), 1e-300)
        )
        if np.all(ratio <= LOAD_RTOL):
            return
        worst = int(zero[np.unravel_index(int(np.argmax(ratio)), ratio.shape)[0]])
        raise UnsupportedLoadError(
            "the model has no supports against this load: its stiffness matrix is singular, "
            f"{self._motion(self.factor.null_vector(worst))} "
            f"({self.n_free} free motion(s) in all; supports are *BOUNDARY conditions and "
            "bushings or springs to ground with a stiffness)"
        )

    @cached_property
    def _null_norms(self) -> NDArray[np.float64]:
        return np.array(
            [np.linalg.norm(self.factor.null_vector(int(k))) for k in self.factor.zero_pivots]
        )

    def _motion(self, z: NDArray[np.float64]) -> str:
        moving = np.flatnonzero(np.abs(z) >= 1e-3 * np.abs(z).max())
        if self.model is None:
            return f"{moving.size} dof(s) {moving[0]} … {moving[-1]} move freely"
        rows, components = np.nonzero(self.model.dofs.index >= 0)  # in dof order
        ids = np.unique(self.model.node_ids[rows[moving]])
        names = ", ".join(DOF_NAMES[c] for c in np.unique(components[moving]))
        if ids.size == 1:
            return f"node {ids[0]} moves freely in {names}"
        return f"{ids.size} nodes {ids[0]} … {ids[-1]} move freely in {names}"

    def solve(self, b: NDArray) -> NDArray:
        """K⁻¹ b for a vector (n,) or several loads (n, m) the model supports."""
        self.require_supported(b)
        return self.factor.solve(b)

    __call__ = solve


def factorize_stiffness(K: sp.spmatrix, model: FEModel | None = None) -> StiffnessFactor:
    """:meth:`StiffnessFactor.of`: ``K`` of ``model`` factorised for static solves."""
    return StiffnessFactor.of(K, model)


@dataclass(frozen=True, eq=False)
class DynamicStiffness:
    """K − ω² M + iω C (or any combination a K + b M + c C) refactorised from stored data.

    The symbolic analysis covers the union of the three patterns, so only a linear combination
    of three data arrays and one numeric factorisation happen per frequency or shift.
    """

    symbolic: SymbolicLDLT
    k: NDArray[np.float64]
    m: NDArray[np.float64]
    c: NDArray[np.float64]

    @classmethod
    def of(cls, K: sp.spmatrix, M: sp.spmatrix, C: sp.spmatrix | None = None) -> DynamicStiffness:
        C = sp.csc_matrix(K.shape) if C is None else C
        pattern = (abs(K) + abs(M) + abs(C)).tocsc()
        symbolic = SymbolicLDLT.analyse(pattern)
        return cls(symbolic, symbolic.data_of(K), symbolic.data_of(M), symbolic.data_of(C))

    def at_frequency(self, omega: float) -> LDLT:
        """Factorisation of K − ω² M + iω C at angular frequency ``omega`` [rad/s]."""
        return self.symbolic.factor(data=self.k - omega**2 * self.m + 1j * omega * self.c)

    def combination(self, a: float, b: float, c: float = 0.0) -> LDLT:
        """Factorisation of the real matrix a K + b M + c C."""
        return self.symbolic.factor(data=a * self.k + b * self.m + c * self.c)

    def static(self, model: FEModel | None = None) -> StiffnessFactor:
        """K alone factorised for static solves (:class:`StiffnessFactor`: free motions held
        fixed, a load on one an error naming ``model``'s nodes)."""
        return StiffnessFactor.from_symbolic(self.symbolic, model=model, data=self.k)

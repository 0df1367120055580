"""Receptance by direct solution of (K − ω² M + iω C) u = f over many frequencies.

The complex dynamic stiffness keeps the FE model's non-proportional damping exactly. The
ordering and elimination tree are computed once for the pattern of K + M + C; each frequency
costs one numeric LDLᵀ factorisation (complex symmetric, no pivoting) and one solve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.interpolation import PointMap
from turnout.fe.solvers import DynamicStiffness
from turnout.validation import require_positive, require_positive_int

MAX_FREQUENCIES = 100_000
"""The most frequencies of one receptance: each costs a factorisation (~1 ms on the turnout)
and a complex value per pair of points; 10¹² would ask for terabytes (issue 14)."""


@dataclass(frozen=True)
class Receptance:
    """Complex receptance [m/N]: ``values[f, i, j]`` = response i to a unit force j.

    ``response_labels`` and ``load_labels`` name the points (e.g. ``right_rail:30.0:z``).
    """

    frequency_hz: NDArray[np.float64]
    values: NDArray[np.complex128]
    response_labels: tuple[str, ...]
    load_labels: tuple[str, ...]

    @property
    def amplitude_m_per_N(self) -> NDArray[np.float64]:
        return np.abs(self.values)

    @property
    def phase_deg(self) -> NDArray[np.float64]:
        """Phase of displacement relative to force [deg]; 0 at f → 0, −180 beyond resonance."""
        return np.degrees(np.angle(self.values))

    def point(self, index: int = 0) -> NDArray[np.complex128]:
        """Driving-point receptance of load ``index`` (response at the same point)."""
        return self.values[:, index, index]


def frequency_grid(fmin_hz: float, fmax_hz: float, n: int, *, spacing: str = "log") -> NDArray:
    """``n`` frequencies from ``fmin_hz`` to ``fmax_hz`` [Hz], logarithmic or linear.

    >>> import turnout
    >>> turnout.frequency_grid(10, 1000, 3)
    array([  10.,  100., 1000.])
    """
    require_positive("fmin", fmin_hz)
    require_positive("fmax", fmax_hz)
    require_positive_int("n", n)
    if n > MAX_FREQUENCIES:
        raise InputError("n", n, f"at most {MAX_FREQUENCIES:,} frequencies")
    if fmax_hz <= fmin_hz:
        raise InputError("fmax", fmax_hz, f"greater than fmin = {fmin_hz} Hz")
    if spacing == "log":
        return np.geomspace(fmin_hz, fmax_hz, n)
    if spacing == "linear":
        return np.linspace(fmin_hz, fmax_hz, n)
    raise InputError("spacing", spacing, "'log' or 'linear'")


def receptance(
    matrices: SystemMatrices,
    points: Sequence[PointMap],
    frequency_hz: NDArray[np.float64],
    *,
    labels: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Receptance:
    """Point and transfer receptances between all ``points`` (each a one-point map).

    One factorisation per frequency and one solve with all load vectors at once; the
    response is read with the same Hermite weights that spread the load (reciprocal).

    >>> import turnout
    >>> model = turnout.load_model("plain-line", {"length": 30.0})
    >>> at = [turnout.point_map(model, "left_rail", x, "z") for x in (15.0, 15.3)]
    >>> h = turnout.receptance(turnout.assemble(model), at, turnout.frequency_grid(10, 2000, 50))
    >>> h.values.shape                           # frequencies × responses × loads, m/N
    (50, 2, 2)
    >>> bool(abs(h.values[0, 0, 1] - h.values[0, 1, 0]) < 1e-12 * abs(h.values[0, 0, 0]))
    True
    """
    frequency_hz = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if np.any(frequency_hz <= 0) or not np.all(np.isfinite(frequency_hz)):
        raise InputError("frequency_hz", frequency_hz.tolist(), "finite frequencies > 0 Hz")
    n = matrices.n_dofs
    H = sp.vstack([p.matrix(n) for p in points]).tocsr()
    F = H.T.toarray().astype(complex)
    pencil = DynamicStiffness.of(matrices.K, matrices.M, matrices.C)
    values = np.empty((frequency_hz.size, H.shape[0], H.shape[0]), dtype=complex)
    for i, f in enumerate(frequency_hz):
        omega = 2.0 * np.pi * f
        U = pencil.at_frequency(omega).solve(F)
        values[i] = H @ U
        if progress is not None:
            progress(i + 1, frequency_hz.size)
    names = tuple(labels) if labels is not None else tuple(f"p{i}" for i in range(H.shape[0]))
    return Receptance(
        frequency_hz=frequency_hz, values=values, response_labels=names, load_labels=names
    )

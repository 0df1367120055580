"""Modal superposition (Chalmers' approach): undamped modes to a cut-off, modal damping.

Each modal equation q̈ + 2ζω q̇ + ω² q = φᵀ f is advanced *exactly* for a force varying
linearly over the step (first-order hold): with Z = [[A Δt, B Δt, 0], [0, 0, 1], [0, 0, 0]],
A = [[0, 1], [−ω², −2ζω]], B = [0, 1]ᵀ, exp(Z) holds the transition matrix Φ and the
load matrices Γ₀, Γ₁ of s_{n+1} = Φ s_n + Γ₀ f_n + Γ₁ (f_{n+1} − f_n) (Van Loan 1978). Mode
shapes are read at the contact points with the same Hermite interpolation the FE model uses;
a time step makes one compiled pass over the shapes at the dofs under the points (kept while
the points stay on their elements: :mod:`turnout.track.slots`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.track import kernels
from turnout.track.base import ContactPoints, FloatArray, RailState, TrackFormulation
from turnout.track.damping import ModalDampingLaw
from turnout.track.loads import LoadMap, PointMapper, as_vector
from turnout.track.slots import SlotTable, hermite_rows, weighted_pair
from turnout.validation import require_positive


def first_order_hold(omega: FloatArray, zeta: FloatArray, dt: float) -> tuple[FloatArray, ...]:
    """Per-mode (Φ (m,2,2), Γ₀ (m,2), Γ₁ (m,2)) of the exact step for linear-in-time loads."""
    m = omega.size
    Z = np.zeros((m, 4, 4))
    Z[:, 0, 1] = dt
    Z[:, 1, 0] = -(omega**2) * dt
    Z[:, 1, 1] = -2.0 * zeta * omega * dt
    Z[:, 1, 2] = dt
    Z[:, 2, 3] = 1.0
    E = sla.expm(Z)
    return E[:, :2, :2], E[:, :2, 2], E[:, :2, 3]


class ModalSuperposition(TrackFormulation):
    """Undamped modes up to ``cutoff_hz`` with a frequency-dependent modal damping ratio."""

    name = "modal"

    def __init__(
        self,
        model: FEModel,
        dt: float = 1e-5,
        *,
        cutoff_hz: float = 2000.0,
        damping: ModalDampingLaw | None = None,
        matrices: SystemMatrices | None = None,
        modes: object | None = None,
        cache_dir: Path | None = None,
    ) -> None:
        super().__init__(require_positive("dt", dt))
        self.model = model
        self._retain_modes(matrices or assemble(model), modes, cutoff_hz, cache_dir)
        self.damping = damping or ModalDampingLaw()
        self.zeta = self.damping(self.frequencies_hz)
        self.omega = 2.0 * np.pi * self.frequencies_hz
        self._phi, self._gamma0, self._gamma1 = first_order_hold(self.omega, self.zeta, dt)
        n = self.omega.size
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self._f = np.zeros(n)  # modal forces at the current time
        self._at: tuple[ContactPoints, FloatArray] | None = None
        phi, g0, g1 = self._phi, self._gamma0, self._gamma1
        self._coefficients = tuple(
            np.ascontiguousarray(c)
            for c in (
                phi[:, 0, 0],
                phi[:, 0, 1],
                phi[:, 1, 0],
                phi[:, 1, 1],
                g0[:, 0] - g1[:, 0],
                g0[:, 1] - g1[:, 1],
                g1[:, 0],
                g1[:, 1],
            )
        )
        c0 = self._coefficients[6]
        self._start_slots(
            SlotTable(self.shapes, np.arange(self.shapes.shape[0]), weighted_pair(c0))
        )

    def _retain_modes(
        self,
        matrices: SystemMatrices,
        modes: object | None,
        cutoff_hz: float,
        cache_dir: Path | None,
    ) -> SystemMatrices:
        """Keep the undamped modes below ``cutoff_hz`` (computed, or from the disk cache, if not
        given): ``frequencies_hz``, ``shapes`` (row-major: a step reads the rows of the dofs
        under the contact points)."""
        from turnout.analysis.modal import cached_eigenmodes_below

        require_positive("cutoff_hz", cutoff_hz)
        if modes is None:
            modes = cached_eigenmodes_below(matrices.K, matrices.M, cutoff_hz, cache_dir)
        frequencies = np.asarray(modes.frequencies_hz)  # type: ignore[attr-defined]
        shapes = np.asarray(modes.shapes)  # type: ignore[attr-defined]
        keep = frequencies < cutoff_hz
        n = int(keep.sum())
        if keep[:n].all():  # ascending frequencies: a leading block, copied at most once
            self.frequencies_hz, self.shapes = frequencies[:n], np.ascontiguousarray(shapes[:, :n])
        else:
            self.frequencies_hz = frequencies[keep]
            self.shapes = np.ascontiguousarray(shapes[:, keep])
        return matrices

    def _start_slots(self, slots: SlotTable) -> None:
        """The per-step state of the compiled pass: slot table, prediction, the step's points."""
        self._mapper = PointMapper(self.model)
        self._map: tuple[ContactPoints, LoadMap] | None = None
        self._slots = slots
        self._slot_prediction = np.zeros(0)
        self._prediction_valid = False
        self._slotted: ContactPoints | None = None
        self._now: tuple[ContactPoints, FloatArray, FloatArray] | None = None

    @property
    def n_modes(self) -> int:
        return int(self.omega.size)

    def _shapes_at(self, points: ContactPoints) -> FloatArray:
        """(2n, m) mode shapes at the points, rows (y₀, z₀, y₁, z₁, …); kept for the step."""
        if self._at is None or self._at[0] is not points:
            self._at = (points, self._load_map(points).gather(self.shapes))
        return self._at[1]

    def _load_map(self, points: ContactPoints) -> LoadMap:
        if self._map is None or self._map[0] is not points:
            self._map = (points, self._mapper.map(points))
        return self._map[1]

    def _slot_map(self, points: ContactPoints) -> LoadMap:
        """H of ``points`` with the slots made and their load-free prediction current."""
        H = self._load_map(points)
        if self._slotted is points and self._prediction_valid:
            return H
        self._slotted = points
        if self._slots.update(H.dofs.ravel()) or not self._prediction_valid:
            self._slot_prediction = np.zeros(H.dofs.size)
            self._predict_slots()
            self._prediction_valid = True
        return H

    def _predict_slots(self) -> None:
        p00, p01, _, _, h0, *_ = self._coefficients
        kernels.modal_slot_values(
            self._slots.columns, self.q, self.qd, self._f, p00, p01, h0, self._slot_prediction
        )

    def frequency_response(
        self, points: ContactPoints, frequency_hz: FloatArray
    ) -> NDArray[np.complex128]:
        """Σ_r φ_r φ_rᵀ / (ω_r² − ω² + 2iζ_r ω_r ω) over the retained modes, at the points."""
        S = self._shapes_at(points)
        omega = 2.0 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        w_r, z_r = self.omega, self.zeta
        out = np.empty((omega.size, S.shape[0], S.shape[0]), dtype=complex)
        for i, w in enumerate(omega):
            out[i] = (S / (w_r**2 - w**2 + 2j * z_r * w_r * w)) @ S.T
        return out

    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        self._f = self._shapes_at(points).T @ as_vector(forces)
        self.q = self._f / self.omega**2
        self.qd = np.zeros_like(self.q)
        self.time = 0.0
        self._prediction_valid = False
        self._now = None

    def state(self, points: ContactPoints) -> RailState:
        now = self._now
        if now is not None and now[0] is points:  # the step's own points: from its pass
            W = self._load_map(points).weights
            return RailState(
                hermite_rows(now[1], W).reshape(-1, 2), hermite_rows(now[2], W).reshape(-1, 2)
            )
        return self._state_at(points)

    def _state_at(self, points: ContactPoints) -> RailState:
        S = self._shapes_at(points)
        return RailState((S @ self.q).reshape(-1, 2), (S @ self.qd).reshape(-1, 2))

    def predict(self, points: ContactPoints) -> FloatArray:
        H = self._slot_map(points)
        return hermite_rows(self._slot_prediction, H.weights).reshape(-1, 2)

    def compliance(self, points: ContactPoints) -> FloatArray:
        return self._slots.compliance(self._slot_map(points).weights)

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        H = self._slot_map(points)
        g = (H.weights * as_vector(forces)[:, None]).ravel()
        now = (points, np.empty(g.size), np.empty(g.size))
        kernels.modal_advance(  # type: ignore[call-arg]
            self._slots.columns,
            g,
            *self._coefficients,
            self.q,
            self.qd,
            self._f,
            self._slot_prediction,
            now[1],
            now[2],
        )
        self._now = now
        self.time += self.dt

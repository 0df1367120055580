"""Modal superposition that keeps the FE model's non-proportional damping (complex modes).

The paper's modal model (:class:`~turnout.track.modal.ModalSuperposition`) projects the FE
model onto its real undamped modes Φ (mass-normalised, below a cut-off) and replaces ΦᵀCΦ by a
diagonal modal damping law. The FE model's damping is concentrated in pads and ballast, so
ΦᵀCΦ is far from diagonal and the real-mode model shifts the low-frequency receptance peaks.
Here the whole projection D = ΦᵀCΦ is kept:

    q̈ + D q̇ + Ω² q = Φᵀ f,     x = [q; q̇],  ẋ = A x + [0; I] Φᵀ f,  A = [[0, I], [−Ω², −D]].

A = V Λ V⁻¹ is diagonalised once (dense ``numpy.linalg.eig`` of the 2m × 2m state matrix). The
system is symmetric, so the right eigenvectors are v_j = [ψ_j; λ_j ψ_j] and, normalised so that
ψ_jᵀ (2λ_j I + D) ψ_j = 1 (plain transpose), the left eigenvectors need no inverse of V:

    q = Σ_j ψ_j z_j,  q̇ = Σ_j λ_j ψ_j z_j,  z_j' = λ_j z_j + ψ_jᵀ Φᵀ f,
    receptance (K − ω²M + iωC)⁻¹ ≈ Φ [Σ_j ψ_j ψ_jᵀ / (iω − λ_j)] Φᵀ.

For real loads the modes of a conjugate pair carry conjugate coordinates, so only the one with
Im λ > 0 is kept (weight 2) plus the real (overdamped) ones (weight 1); u = Re Σ_kept w_j … .
The kept count is about m, and the decomposition is cached on disk (keyed by a hash of Ω and
D). Dense ``eig`` costs O((2m)³): ~0.3 s for 350 modes; for the turnout's ~3,600 modes
(7,200 states) several minutes, hence the cache, or ``coupling_hz``: modes above it keep the
diagonal damping law (each then has its two complex modes in closed form) and only the modes
below are coupled through D.

Each complex mode is advanced exactly for a force linear over the step (first-order hold):
z⁺ = e^{λΔt} z + Δt φ₁(λΔt) β + Δt φ₂(λΔt) (β⁺ − β), φ₁(x) = (eˣ − 1)/x,
φ₂(x) = (eˣ − 1 − x)/x², with β = ψᵀΦᵀf. The shapes at the rail dofs, P = Φ_rail Ψ (complex,
n_rail × k), are precomputed, so a step gathers the 8 rows of P a contact point touches (the
Hermite map) and the load projection uses the same rows (ψ is its own left eigenvector).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numba
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout import cache
from turnout.errors import InputError, TurnoutError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.track import kernels
from turnout.track.base import ContactPoints, FloatArray, RailState
from turnout.track.damping import ModalDampingLaw
from turnout.track.loads import as_vector
from turnout.track.modal import ModalSuperposition, register_modal
from turnout.track.residual import ResidualKernel, rail_dofs
from turnout.track.slots import ModalTable, Slots, slot_columns
from turnout.validation import require_positive

ComplexArray = NDArray[np.complex128]

#: relative tolerance of the partial-fraction identities checked after the decomposition
IDENTITY_TOL = 1e-5  # relative; nearly defective pairs (ζ ≈ 1) lose a few digits
#: damping ratios closer to 1 than this make a decoupled mode defective (critically damped)
_CRITICAL_GAP = 1e-6
#: eigenvalues this close (relative) are one repeated eigenvalue (:func:`_separate_repeated`)
REPEATED_TOL = 1e-8


@dataclass(frozen=True)
class _Modes:
    """Retained modes handed on (``frequencies_hz``, ``shapes``), as the modes argument."""

    frequencies_hz: FloatArray
    shapes: FloatArray


class DefectiveModesError(TurnoutError, RuntimeError):
    """The reduced state matrix is (nearly) defective: complex modes do not represent it."""


@dataclass(frozen=True, eq=False)
class ComplexModes:
    """Complex modes of q̈ + D q̇ + Ω² q = g, one per conjugate pair plus the real ones.

    Attributes:
        eigenvalues: (k,) λ_j [1/s]; Im λ ≥ 0 (the conjugate of each Im λ > 0 is implied).
        shapes: (m, k) ψ_j in modal coordinates, normalised ψ_jᵀ (2λ_j I + D) ψ_j = 1.
        weights: (k,) 2 for a conjugate pair, 1 for a real eigenvalue.
    """

    eigenvalues: ComplexArray
    shapes: ComplexArray
    weights: FloatArray

    def frequency_response(self, omega: FloatArray) -> ComplexArray:
        """(n_ω, m, m) (Ω² − ω² + iωD)⁻¹ from the partial fractions (a check, O(m²k))."""
        out = np.empty((omega.size, *self.shapes.shape[:1] * 2), dtype=complex)
        outer = np.einsum("ik,jk->kij", self.shapes, self.shapes)
        pair = self.weights > 1.5
        for i, w in enumerate(omega):
            out[i] = np.tensordot(1.0 / (1j * w - self.eigenvalues), outer, 1)
            out[i] += np.tensordot(
                1.0 / (1j * w - self.eigenvalues[pair].conj()), outer[pair].conj(), 1
            )
        return out


def complex_modes(omega: FloatArray, D: FloatArray) -> ComplexModes:
    """Complex modes of the state matrix [[0, I], [−diag(ω²), −D]] by dense ``eig``.

    Args:
        omega: (m,) undamped angular frequencies [rad/s] (mass-normalised modes).
        D: (m, m) projected damping ΦᵀCΦ [1/s], symmetric.

    A repeated eigenvalue (a symmetric track's two identical rails give pairs of modes of one
    frequency and damping) has a plane of eigenvectors: they are made orthogonal in the
    normalisation's form first (:func:`_separate_repeated`).

    Raises:
        DefectiveModesError: the partial-fraction identities Σ λψψᵀ = I and Σ ψψᵀ/(−λ) = Ω⁻²
            (diagonals) fail to ``IDENTITY_TOL``: a (nearly) defective state matrix, where two
            eigenvalues merge without two eigenvectors (damping close to critical).
    """
    m = omega.size
    if m == 0:
        return ComplexModes(np.zeros(0, complex), np.zeros((0, 0), complex), np.zeros(0))
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -np.diag(omega**2)
    A[m:, m:] = -D
    # numpy's eig, not scipy's: the same LAPACK geev, but numpy releases the GIL around it and
    # scipy's wrapper holds it for the whole call (1,600 rows: 5 s of 5 s; the turnout's 7,200
    # take minutes), which stops a Dask worker's heartbeat until the scheduler kills it
    lam, V = np.linalg.eig(A)
    lam, V = lam.astype(complex, copy=False), V.astype(complex, copy=False)
    keep = lam.imag >= 0.0  # LAPACK returns real eigenvalues with an exact zero imaginary part
    lam, psi = lam[keep], _separate_repeated(lam[keep], V[:m, keep], D)
    weights = np.where(lam.imag > 0.0, 2.0, 1.0)
    if not np.isclose(weights.sum(), 2 * m):
        raise DefectiveModesError(f"{weights.sum():g} modes kept of {2 * m}: unpaired modes")
    norm = 2.0 * lam * np.einsum("ik,ik->k", psi, psi) + np.einsum("ik,ik->k", psi, D @ psi)
    psi = psi / np.sqrt(norm)
    modes = ComplexModes(lam, psi, weights)
    _check_identities(modes, omega)
    return modes


def _separate_repeated(lam: ComplexArray, psi: ComplexArray, D: FloatArray) -> ComplexArray:
    """``psi`` with the eigenvectors of each repeated eigenvalue λ recombined so that
    ψ_iᵀ (2λI + D) ψ_j = 0 for i ≠ j (plain transpose), as the partial fractions assume.

    Eigenvectors of distinct eigenvalues are orthogonal in that form by themselves; those of
    one repeated eigenvalue span a plane of which LAPACK returns any basis (with the two rails
    of the plain line's 300 Hz cut-off, five such pairs made the identities fail by 13 %). The
    form restricted to the plane is complex symmetric: its eigenvectors (orthogonal in the
    plain transpose where its eigenvalues differ) are the combinations wanted. A defective
    eigenvalue (one eigenvector) leaves a singular form, and the identities still fail."""
    out = psi.copy()
    done = np.zeros(lam.size, dtype=bool)
    for a in range(lam.size):
        if done[a]:
            continue
        group = np.flatnonzero(~done & (np.abs(lam - lam[a]) <= REPEATED_TOL * abs(lam[a])))
        done[group] = True
        if group.size > 1:
            block = psi[:, group]
            form = block.T @ (2.0 * lam[a] * block + D @ block)
            out[:, group] = block @ np.linalg.eig(form)[1]
    return out


def _check_identities(modes: ComplexModes, omega: FloatArray) -> None:
    psi2 = modes.shapes**2 * modes.weights
    unit = np.real(psi2 @ modes.eigenvalues)  # diag Σ λ ψψᵀ over all 2m modes = 1
    static = np.real(psi2 @ (-1.0 / modes.eigenvalues)) * omega**2  # diag of Ω² (Ω⁻²) = 1
    miss = np.maximum(np.abs(unit - 1.0), np.abs(static - 1.0))
    if miss.size and not np.max(miss) <= IDENTITY_TOL:
        worst = int(np.argmax(miss))
        raise DefectiveModesError(
            f"complex modes reproduce the modal mass and stiffness only to {miss[worst]:.1e} "
            f"(worst at the real mode of {omega[worst] / (2.0 * np.pi):.1f} Hz): the reduced "
            "state matrix is nearly defective there (two of its eigenvalues merge with one "
            "eigenvector: a damping ratio close to critical) and complex modes cannot "
            "represent it. Couple only the modes below it (the option coupling_hz; those "
            "above keep the diagonal damping law), or take another modal_cutoff_hz"
        )


def decoupled_modes(omega: FloatArray, zeta: FloatArray) -> tuple[ComplexModes, NDArray]:
    """Closed-form complex modes of q̈ + 2ζω q̇ + ω² q = g, each mode on its own.

    Returns the modes (shapes (1, k): the scalar ψ of each) and the real mode each belongs to.
    Underdamped (ζ < 1): λ = ω(−ζ + i√(1−ζ²)), weight 2; overdamped: the two real roots.

    Raises:
        InputError: a damping ratio within 1e-6 of critical (a defective 2 × 2 system).
    """
    if np.any(np.abs(zeta - 1.0) < _CRITICAL_GAP):
        raise InputError("coupling_hz", "", "above the critically damped (ζ = 1) modes")
    under = zeta < 1.0
    iu, io = np.flatnonzero(under), np.flatnonzero(~under)
    root_u = 1j * np.sqrt(1.0 - zeta[iu] ** 2)
    root_o = np.sqrt(zeta[io] ** 2 - 1.0)
    lam = np.concatenate(
        [
            omega[iu] * (-zeta[iu] + root_u),
            omega[io] * (-zeta[io] + root_o),
            omega[io] * (-zeta[io] - root_o),
        ]
    )
    owner = np.concatenate([iu, io, io])
    d = 2.0 * zeta[owner] * omega[owner]
    psi = 1.0 / np.sqrt(2.0 * lam + d + 0j)
    weights = np.concatenate([np.full(iu.size, 2.0), np.ones(2 * io.size)])
    return ComplexModes(lam.astype(complex), psi[None, :], weights), owner


# --------------------------------------------------------------------------------------------
# disk cache of the decomposition


def cached_complex_modes(
    omega: FloatArray,
    D: FloatArray,
    cache_dir: Path | str | None = None,
    *,
    key: str | None = None,
) -> ComplexModes:
    """:func:`complex_modes` with a disk cache keyed by ``key``, by default the digest of ω and
    D.

    D = ΦᵀCΦ is a dense product whose last bits depend on how BLAS splits it (its thread
    count: a Dask worker has one), so a key from D misses between processes: the formulation
    passes a key from what D is made of instead (:func:`projection_key`). With cache_dir None
    it is the ``complex-modes`` folder of :mod:`turnout.cache` (under $TURNOUT_CACHE_DIR or
    ~/.cache/turnout), else that folder. A damaged entry is warned about and decomposed again.
    """
    folder = None if cache_dir is None else Path(os.fspath(cache_dir))
    key = cache.array_digest(omega, D) if key is None else key
    n = int(np.asarray(omega).size)

    def decode(entry: cache.Entry) -> ComplexModes:
        a = entry.arrays
        modes = ComplexModes(a["eigenvalues"], a["shapes"], a["weights"])
        k = modes.eigenvalues.size
        if modes.shapes.shape != (n, k) or modes.weights.shape != (k,):
            raise ValueError(f"complex mode shapes {modes.shapes.shape} for {n} modes")
        return modes

    stored = cache.load_as("complex-modes", key, decode, folder)
    if stored is not None:
        return stored
    modes = complex_modes(omega, D)
    arrays = {"eigenvalues": modes.eigenvalues, "shapes": modes.shapes, "weights": modes.weights}
    cache.store("complex-modes", key, arrays, folder=folder)
    return modes


def projection_key(omega: FloatArray, shapes: FloatArray, C: Any) -> str:
    """The content that determines the complex modes of ΦᵀCΦ: ω, the shapes Φ (n, m) and C.
    Φ is digested in row blocks, without a copy of the whole (a strided view of ~1 GB)."""
    blocks = [cache.array_digest(shapes[i : i + 4096]) for i in range(0, shapes.shape[0], 4096)]
    return cache.digest(cache.array_digest(omega), cache.matrix_hash(C), *blocks)


# --------------------------------------------------------------------------------------------
# the track formulation


def first_order_hold_complex(lam: ComplexArray, dt: float) -> tuple[ComplexArray, ...]:
    """(e^{λΔt}, Δt φ₁(λΔt), Δt φ₂(λΔt)) per mode, from exp of [[λΔt, Δt, 0], [0, 0, 1], 0]."""
    Z = np.zeros((lam.size, 3, 3), dtype=complex)
    Z[:, 0, 0] = lam * dt
    Z[:, 0, 1] = dt
    Z[:, 1, 2] = 1.0
    E = sla.expm(Z)
    return E[:, 0, 0], E[:, 0, 1], E[:, 0, 2]


def _real_product(S: ComplexArray, y: ComplexArray) -> FloatArray:
    """Re(S y) as one real product of the (re, im) views: BLAS's real kernels, which stay
    single-threaded at this size (complex ones oversubscribe a busy machine)."""
    return np.asarray(S.view(np.float64) @ y.conj().view(np.float64))


def _load_product(S: ComplexArray, F: FloatArray) -> ComplexArray:
    """Sᵀ F for real F, through the real view of S."""
    return np.ascontiguousarray(S.view(np.float64).T @ F).view(np.complex128)


class ComplexModalSuperposition(ModalSuperposition):
    """Real undamped modes up to ``cutoff_hz`` coupled by the FE model's full damping ΦᵀCΦ.

    A :class:`ModalSuperposition` in its modes (``frequencies_hz``, ``shapes``, ``omega``) and
    its contract, with the damping kept exact through complex modes of the reduced state space.

    Args:
        model: the FE model.
        dt: time step [s].
        cutoff_hz: modes below this frequency [Hz] are kept.
        coupling_hz: modes below this frequency [Hz] are coupled through ΦᵀCΦ; those above
            keep ``damping`` (diagonal). None (default): all modes coupled.
        damping: the modal damping law of the modes above ``coupling_hz`` (paper's default).
        matrices, modes, cache_dir: as for :class:`ModalSuperposition`; ``cache_dir`` also
            holds the cached complex decomposition.
    """

    name = "modal-complex"

    def __init__(
        self,
        model: FEModel,
        dt: float = 1e-5,
        *,
        cutoff_hz: float = 2000.0,
        coupling_hz: float | None = None,
        damping: ModalDampingLaw | str | None = None,
        static_correction: bool = False,
        matrices: SystemMatrices | None = None,
        modes: object | None = None,
        cache_dir: Path | None = None,
    ) -> None:
        # not ModalSuperposition.__init__: its diagonal state (q, qd) is derived here
        self.dt = require_positive("dt", dt)
        self.time = 0.0
        self.model = model
        matrices = self._retain_modes(matrices or assemble(model), modes, cutoff_hz, cache_dir)
        self.omega = 2.0 * np.pi * self.frequencies_hz
        self.coupling_hz = (
            None if coupling_hz is None else require_positive("coupling_hz", coupling_hz)
        )
        n_coupled = self.omega.size
        if coupling_hz is not None:
            n_coupled = int(np.searchsorted(self.frequencies_hz, coupling_hz, side="left"))
        self.n_coupled = n_coupled
        # the law serves the modes above coupling_hz only: tuned (FE receptances) only if any
        if damping == "tuned" and n_coupled == self.omega.size:
            damping = None
        if damping == "tuned":  # tuned on the real-mode model, with its static correction
            self.damping = ModalSuperposition(
                model, dt, cutoff_hz=cutoff_hz, damping="tuned",
                static_correction=static_correction, matrices=matrices,
                modes=_Modes(self.frequencies_hz, self.shapes), cache_dir=cache_dir,
            ).damping  # fmt: skip
        else:
            self.damping = self._damping_law(damping, matrices, cache_dir)
        self.zeta = self.damping(self.frequencies_hz)  # used above coupling_hz only

        phi_c = self.shapes[:, :n_coupled]
        D = phi_c.T @ (matrices.C @ phi_c)
        key = projection_key(self.omega[:n_coupled], phi_c, matrices.C)
        self.coupled = cached_complex_modes(
            self.omega[:n_coupled], 0.5 * (D + D.T), cache_dir, key=key
        )
        upper, owner = decoupled_modes(self.omega[n_coupled:], self.zeta[n_coupled:])
        self.decoupled = upper

        self._rail_dofs = rail_dofs(model)
        self._rail_row = np.full(model.dofs.n_dofs, -1, dtype=np.int64)
        self._rail_row[self._rail_dofs] = np.arange(self._rail_dofs.size)
        phi_rail = self.shapes[self._rail_dofs]
        self._owner = owner + n_coupled
        self._P = np.hstack(
            [phi_rail[:, :n_coupled] @ self.coupled.shapes, phi_rail[:, self._owner] * upper.shapes]
        )
        self.eigenvalues = np.concatenate([self.coupled.eigenvalues, upper.eigenvalues])
        self.weights = np.concatenate([self.coupled.weights, upper.weights])
        self._e, self._g0, self._g1 = first_order_hold_complex(self.eigenvalues, dt)
        self._g1w = self._g1 * self.weights
        static_weights = self.weights / -self.eigenvalues  # Re Σ w P Pᵀ/(−λ) = Φ Ω⁻² Φᵀ
        self._start_residual(static_correction, matrices, self._P, self._rail_row, static_weights)
        k = self.eigenvalues.size
        self.y = np.zeros(k, dtype=complex)  # w_j z_j: u = Re Σ P y
        self._beta = np.zeros(k, dtype=complex)  # w_j ψ_jᵀ Φᵀ f at the current time
        self._gathered: tuple[ContactPoints, ComplexArray] | None = None
        self._at = None  # the inherited real-shape gather (_shapes_at), for diagnostics
        self._step_coefficients = (
            self._e,
            self._g0 - self._g1,
            self._g1,
            self.weights.astype(float),
        )
        self._start_slots(self._P, self._rail_row, self._g1w)

    @property
    def n_complex_modes(self) -> int:
        """Complex modes kept (one per conjugate pair, plus the real ones)."""
        return int(self.eigenvalues.size)

    @property
    def q(self) -> FloatArray:  # type: ignore[override]
        """Real modal displacements (diagnostic; not used by the step)."""
        return self._modal(self.y)

    @property
    def qd(self) -> FloatArray:  # type: ignore[override]
        """Real modal velocities (diagnostic)."""
        return self._modal(self.eigenvalues * self.y)

    def _modal(self, a: ComplexArray) -> FloatArray:
        kc = self.coupled.eigenvalues.size
        out = np.zeros(self.omega.size)
        out[: self.n_coupled] = np.real(self.coupled.shapes @ a[:kc])
        np.add.at(out, self._owner, np.real(self.decoupled.shapes[0] * a[kc:]))
        return out

    def modal_shapes_at(self, points: ContactPoints) -> ComplexArray:
        """(2n, k) complex mode shapes Φψ_j at the points, rows (y₀, z₀, y₁, z₁, …)."""
        if self._gathered is None or self._gathered[0] is not points:
            H = self._load_map(points).matrix()
            rows = self._rail_row[H.indices]
            if np.any(rows < 0):
                raise InputError("points", points.rails, "points on rail bodies")
            Hr = sp.csr_matrix((H.data, rows, H.indptr), shape=(H.shape[0], self._P.shape[0]))
            # H is real: gather the (re, im)-interleaved float view, ~3x faster than complex
            # (a copy: matmul with the complex view of a float array misses the BLAS path)
            gathered = np.ascontiguousarray(Hr @ self._P.view(np.float64)).view(np.complex128)
            gathered = gathered.copy()
            self._gathered = (points, gathered)
        return self._gathered[1]

    def frequency_response(self, points: ContactPoints, frequency_hz: FloatArray) -> ComplexArray:
        """(n_f, 2n, 2n) receptance [m/N] between the points from the modes' partial fractions.

        Σ_j Pψ_j ψ_jᵀPᵀ / (iω − λ_j) over all 2m complex modes (the conjugates included).
        """
        S = self.modal_shapes_at(points)
        outer = np.einsum("ik,jk->kij", S, S)
        pair = self.weights > 1.5
        out = np.empty((np.size(frequency_hz), S.shape[0], S.shape[0]), dtype=complex)
        for i, f in enumerate(np.atleast_1d(frequency_hz)):
            s = 2j * np.pi * f
            out[i] = np.tensordot(1.0 / (s - self.eigenvalues), outer, 1)
            out[i] += np.tensordot(1.0 / (s - self.eigenvalues[pair].conj()), outer[pair].conj(), 1)
        if self.residual is not None:
            out += self.residual_at(points)
        return out

    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        self._beta[:] = self.weights * _load_product(
            self.modal_shapes_at(points), as_vector(forces)
        )
        self.y[:] = -self._beta / self.eigenvalues
        self.time = 0.0
        self._static_forces(points, forces)

    def _state_at(self, points: ContactPoints) -> RailState:
        S = self.modal_shapes_at(points)
        u = _real_product(S, self.y)
        v = _real_product(S, self.eigenvalues * self.y)
        return self._with_residual(points, u, v)

    def kernel(self, n_points: int = 16) -> ComplexModalKernel:  # type: ignore[override]
        slots, table = self._slots_for(n_points)
        if not self._kernel_current():
            e, h, c, weights = self._step_coefficients
            self._kernel = ComplexModalKernel(  # type: ignore[assignment]
                slots,
                table,
                self._residual_kernel(n_points),
                self.y,
                self._beta,
                e,
                h,
                c,
                weights,
                self.eigenvalues,
            )
        return self._kernel  # type: ignore[return-value]


class ComplexModalKernel(NamedTuple):
    """The compiled step's state of :class:`ComplexModalSuperposition`: its slots, the complex
    coordinates y and loads β, and the exact step's coefficients (e^{λΔt}, the two load
    factors, the weights w, λ)."""

    slots: Slots
    table: ModalTable
    residual: ResidualKernel
    y: ComplexArray
    beta: ComplexArray
    e: ComplexArray
    h: ComplexArray
    c: ComplexArray
    weights: FloatArray
    lam: ComplexArray


@numba.njit(cache=True, nogil=True)
def _complex_values(k, out):
    kernels.complex_slot_values(slot_columns(k.table, out.size), k.y, k.beta, k.e, k.h, out)


@numba.njit(cache=True, nogil=True)
def _complex_step(k, loads, out, now_u, now_v):
    kernels.complex_advance(
        slot_columns(k.table, loads.size),
        loads,
        k.e,
        k.h,
        k.c,
        k.weights,
        k.lam,
        k.y,
        k.beta,
        out,
        now_u,
        now_v,
    )


register_modal(ComplexModalKernel, _complex_values, _complex_step)

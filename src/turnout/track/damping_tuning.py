"""Chalmers' modal damping law, tuned to this FE model the way they tuned theirs.

The paper's Figure 4 law (ζ = 1 to 50 Hz, log-log down to 0.0125 at 2 kHz) was adjusted until
the real-mode receptance at two reference nodes agreed with *their* FE receptance. Here the
same family, ζ(f) log-log interpolated in a table and constant outside, is fitted to *this*
model: the ratios at :data:`NODES_HZ` minimise the complex log-ratio log(H_modal / H_fe)
(amplitude and phase alike) of the vertical point receptance at the model's reference nodes
(:func:`~turnout.analysis.points.reference_points`: the paper's Table 2 nodes on the turnout)
over :data:`FMIN_HZ` … :data:`FMAX_HZ`. The modal receptance is the formulation's own
(with its static correction when it has one), so the law absorbs what remains.

Why fixed, log-spaced nodes and no free frequencies: with two free nodes (the paper's form)
the fit cannot follow both the overdamped low-frequency range and the lightly damped peaks
above 500 Hz; ratios at five nodes a half decade apart can, and a least-squares problem in
log ζ with fixed nodes is smooth and well posed. The fit (the FE receptances included, ~8 s
on the turnout) is cached (kind ``modal-damping`` of :mod:`turnout.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import scipy.optimize as so
from numpy.typing import NDArray

from turnout import cache
from turnout.analysis.points import reference_points
from turnout.analysis.receptance import frequency_grid, receptance
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track.base import ContactPoints
from turnout.track.damping import ModalDampingLaw
from turnout.track.loads import PointMapper


class ModalModel(Protocol):
    """What the tuning reads of a real-mode formulation (:class:`~turnout.track.modal.
    ModalSuperposition`)."""

    model: FEModel
    frequencies_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]

    def residual_at(self, points: ContactPoints) -> NDArray[np.float64]: ...


FMIN_HZ = 20.0
FMAX_HZ = 2000.0
N_FREQUENCIES = 60
NODES_HZ = (20.0, 63.2, 200.0, 632.5, 2000.0)
"""The law's table frequencies [Hz]: half a decade apart over the tuned band."""
ZETA_BOUNDS = (1e-3, 2.0)
_VERSION = "1"  # the fit's definition: bump when the objective or the nodes change


@dataclass(frozen=True)
class TunedDamping:
    """A tuned law and how well the modal receptance follows fe with it and with the paper's.

    ``*_error``: the largest relative amplitude error | |H_modal| / |H_fe| − 1 | over the
    band and both reference nodes; ``points``: the nodes' labels."""

    law: ModalDampingLaw
    paper_error: float
    tuned_error: float
    points: tuple[str, ...]


def tuned_damping_law(
    track: ModalModel, matrices: SystemMatrices, cache_dir: Path | None = None
) -> TunedDamping:
    """The damping law of ``track``'s modes (and static correction) fitted to the FE
    receptance at its model's reference nodes (module docstring), from the cache if there."""
    model = track.model
    points = list(reference_points(model, "z").values())
    contact = ContactPoints(tuple(p.rail for p in points), np.array([p.x_m for p in points]))
    rows = 2 * np.arange(len(points)) + 1  # vertical
    S = PointMapper(model).map(contact).gather(track.shapes)[rows]
    residual = np.diag(track.residual_at(contact))[rows]
    f = frequency_grid(FMIN_HZ, FMAX_HZ, N_FREQUENCIES)
    key = cache.digest(
        _VERSION, cache.matrix_hash(matrices.K, matrices.M, matrices.C),
        cache.array_digest(track.frequencies_hz, S, residual, f, np.array(NODES_HZ)),
        *(p.label for p in points),
    )  # fmt: skip
    folder = None if cache_dir is None else Path(cache_dir)

    def decode(entry: cache.Entry) -> TunedDamping:
        ratio = tuple(float(z) for z in entry.arrays["damping_ratio"].reshape(-1))
        law = ModalDampingLaw(frequency_hz=NODES_HZ, damping_ratio=ratio)  # checks the length
        m = entry.meta
        points = tuple(str(p) for p in m["points"])
        return TunedDamping(law, float(m["paper_error"]), float(m["tuned_error"]), points)

    stored = cache.load_as("modal-damping", key, decode, folder)
    if stored is not None:
        return stored
    maps = [p.mapping(model) for p in points]
    fe = np.diagonal(receptance(matrices, maps, f).values, axis1=1, axis2=2)  # (n_f, points)
    tuned = fit_damping_law(f, fe, S, 2.0 * np.pi * track.frequencies_hz, residual)
    paper = amplitude_error(modal_receptance(f, S, track.frequencies_hz, ModalDampingLaw(),
                                             residual), fe)  # fmt: skip
    error = amplitude_error(modal_receptance(f, S, track.frequencies_hz, tuned, residual), fe)
    labels = tuple(p.label for p in points)
    meta = {"paper_error": paper, "tuned_error": error, "points": list(labels)}
    cache.store("modal-damping", key, {"damping_ratio": np.array(tuned.damping_ratio)}, meta,
                folder)  # fmt: skip
    return TunedDamping(tuned, paper, error, labels)


def modal_receptance(
    f: NDArray[np.float64],
    S: NDArray[np.float64],
    frequencies_hz: NDArray[np.float64],
    law: ModalDampingLaw,
    residual: NDArray[np.float64] | float = 0.0,
) -> NDArray[np.complex128]:
    """(n_f, points) Σ_r S_r² / (ω_r² − ω² + 2iζ_r ω_r ω) + residual: the real-mode point
    receptances of the rows ``S`` (points, modes)."""
    w_r = 2.0 * np.pi * frequencies_hz
    return _receptance(2.0 * np.pi * f, S, w_r, law(frequencies_hz), residual)


def _receptance(w, S, w_r, zeta, residual):
    den = w_r[None, :] ** 2 - w[:, None] ** 2 + 2j * (zeta * w_r)[None, :] * w[:, None]
    return (1.0 / den) @ (S**2).T + residual


def amplitude_error(curve: NDArray[np.complex128], fe: NDArray[np.complex128]) -> float:
    """The largest | |curve| / |fe| − 1 |."""
    return float(np.max(np.abs(np.abs(curve) / np.abs(fe) - 1.0)))


def fit_damping_law(
    f: NDArray[np.float64],
    fe: NDArray[np.complex128],
    S: NDArray[np.float64],
    omega: NDArray[np.float64],
    residual: NDArray[np.float64] | float = 0.0,
    nodes_hz: tuple[float, ...] = NODES_HZ,
) -> ModalDampingLaw:
    """The ratios at ``nodes_hz`` minimising Σ |log(H_modal / H_fe)|² over ``f`` and the
    points (``fe`` (n_f, points), ``S`` (points, modes), ``omega`` the modes' [rad/s])."""
    w = 2.0 * np.pi * np.asarray(f, dtype=float)
    log_f, log_nodes = np.log(np.clip(omega / (2.0 * np.pi), nodes_hz[0], None)), np.log(nodes_hz)

    def law_zeta(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.exp(np.interp(log_f, log_nodes, x))

    def misfit(x: NDArray[np.float64]) -> NDArray[np.float64]:
        r = np.log(_receptance(w, S, omega, law_zeta(x), residual) / fe).ravel()
        return np.concatenate([r.real, r.imag])

    start = np.log(ModalDampingLaw()(np.asarray(nodes_hz)))
    bounds = np.log(ZETA_BOUNDS)
    x = so.least_squares(misfit, start, bounds=(bounds[0], bounds[1]), x_scale=1.0).x
    return ModalDampingLaw(frequency_hz=tuple(nodes_hz), damping_ratio=tuple(np.exp(x).tolist()))

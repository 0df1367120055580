"""Automatic tuning of the co-running track to the FE model, position by position.

At every tuning position x of every rail body B, and for each direction (y, z) separately, the
nine parameters of the three-layer chain of :mod:`turnout.track.corunning_model` are fitted to
the FE model's driving-point receptance H_FE(ω) of B at x over a wide band (by default 60
log-spaced frequencies from 20 Hz to 1 kHz: the paper's argument is that tuning over a wide
band, not only at low frequency, is what made its co-running model agree with the structural
ones), with the static stiffness held *exactly* at the FE value:

- unknowns θ: the logarithms of the three masses and three dampers (positive by construction)
  and two logits σ of the springs' shares of the static compliance, s = softmax(0, σ_b, σ_g),
  k_i = K_FE / s_i, so 1/k_p + 1/k_b + 1/k_g = 1/K_FE whatever θ is;
- residuals: ln(H(ω)/H_FE(ω)) for each frequency, real part (log amplitude, in nepers: 1 Np =
  8.69 dB) and imaginary part (phase, in radians) weighted alike, plus a weak pull
  ``smoothing`` × (θ − θ_neighbour) towards the previous position's solution so that the
  parameters vary smoothly along the rail; Levenberg–Marquardt-type trust-region least squares
  (``scipy.optimize.least_squares``, ``trf``) with the analytic Jacobian;
- the first position of each rail and direction is fitted from eight starting points (masses
  scaled to the FE receptance at the top of the band), the next ones are warm-started from
  their neighbour and refitted from the eight starts only if the warm fit is much worse than
  the neighbour's;
- bounds: every mass ≥ ``min_rail_mass_length_m`` × the rail's mass per metre at x (default
  0.25 m, 15 kg on a 60E1: about the mass-like part of an infinite rail's point impedance at
  1 kHz, √2 (EI)^¼ (ρA)^¾ ω^-½ ≈ 18 kg laterally and 28 kg vertically). Without it the fit
  lets the lateral rail mass go to zero (the band's phase is matched as well by a damper),
  which would leave the wheel on a massless rail above the band.

A lumped chain has no pinned-pinned resonance (the rail's bending wave between sleepers, near
1.2 kHz in the paper's model); the fit averages through its skirt at the top of the band, as
the paper's co-running model did. The FE side costs one LDLᵀ factorisation per frequency shared
by all points, rails and directions (:mod:`turnout.track.corunning_fe`).

The result, a :class:`TuningTable`, holds for each rail body the parameter rows at the tuning
positions (interpolated linearly in x at run time, so masses vary continuously along the track,
unlike Simpack's piecewise-constant zones), the FE targets and the tuning error per position.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from turnout import cache
from turnout.analysis.receptance import frequency_grid
from turnout.atomic import atomic_output, read_npz
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.interpolation import point_map, rail_positions
from turnout.fe.model import FEModel
from turnout.track.corunning_fe import point_receptances, stack
from turnout.track.corunning_model import (
    CB,
    CG,
    CP,
    KB,
    KG,
    KP,
    MB,
    MR,
    MS,
    PARAMETERS,
    log_receptance_gradient,
    receptance_of,
    static_stiffness,
)
from turnout.validation import require_non_negative, require_positive, require_positive_int

FloatArray = NDArray[np.float64]
DIRECTIONS = ("y", "z")
DB_PER_NEPER = 20.0 / np.log(10.0)

_THETA_MASSES = (MR, MS, MB)
_THETA_DAMPERS = (CP, CB, CG)
_SPRINGS = (KP, KB, KG)
_MAX_MASS = 1e5  # kg
_DAMPING_RANGE = (1e2, 1e8)  # N s/m
_MAX_LOGIT = 12.0
_RESTART_RATIO = 2.0
_EDGE = 1e-9  # m: tolerance on the tuned range


@dataclass(frozen=True, eq=False)
class TuningError:
    """How well the co-running model reproduces the FE model along one rail body.

    Arrays are (positions, 2), columns (y, z), at ``position_m`` [m]; over ``band_hz``.

    Attributes:
        amplitude_rms_db: RMS over the band of 20 log10 |H / H_FE| [dB].
        amplitude_max_db: the largest |20 log10 |H / H_FE|| in the band [dB].
        phase_rms_deg: RMS of the phase of H / H_FE [deg].
        static_stiffness_error: co-running static stiffness / FE static stiffness − 1.
    """

    rail: str
    position_m: FloatArray
    band_hz: tuple[float, float]
    amplitude_rms_db: FloatArray
    amplitude_max_db: FloatArray
    phase_rms_deg: FloatArray
    static_stiffness_error: FloatArray

    def summary(self) -> str:
        """One line per direction: worst and mean RMS errors along the rail."""
        lines = []
        for j, d in enumerate(DIRECTIONS):
            a, p = self.amplitude_rms_db[:, j], self.phase_rms_deg[:, j]
            k = np.abs(self.static_stiffness_error[:, j]).max()
            lines.append(
                f"{self.rail} {d}: {self.position_m.size} positions, RMS amplitude error "
                f"mean {a.mean():.2f} dB max {a.max():.2f} dB, phase mean {p.mean():.1f}° "
                f"max {p.max():.1f}°, static stiffness |error| ≤ {100 * k:.2g} %"
            )
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class RailTuning:
    """Tuned co-running parameters of one rail body.

    Attributes:
        rail: the rail body.
        position_m: tuning positions along the track, increasing (p,) [m].
        parameters: (p, 2, 9) parameter rows (see :data:`PARAMETERS`) per direction (y, z).
        fe_static_stiffness: (p, 2) the FE model's static point stiffness [N/m].
        fe_receptance: (p, 2, f) the FE model's point receptance on the table's frequencies.
        error: the tuning error over the whole tuning band.
    """

    rail: str
    position_m: FloatArray
    parameters: FloatArray
    fe_static_stiffness: FloatArray
    fe_receptance: NDArray[np.complex128]
    error: TuningError


@dataclass(frozen=True, eq=False)
class TuningTable:
    """Co-running parameters along each tuned rail body, interpolated linearly in x.

    Attributes:
        frequency_hz: the tuning frequencies [Hz].
        rails: rail body name → its :class:`RailTuning`.
        model_name: name of the FE model tuned to.
        options: the tuning options and the tuning time (``seconds``), for the record.
    """

    frequency_hz: FloatArray
    rails: dict[str, RailTuning]
    model_name: str = ""
    options: dict[str, float] = field(default_factory=dict)

    def rail(self, name: str) -> RailTuning:
        try:
            return self.rails[name]
        except KeyError:
            tuned = ", ".join(self.rails) or "none"
            raise InputError("rail", name, f"one of the tuned rails: {tuned}") from None

    def parameters_at(self, rails: Sequence[str], x: ArrayLike) -> FloatArray:
        """(n, 2, 9) parameters at points (``rails[i]``, ``x[i]``), linear between positions.

        Raises :class:`InputError` for a rail that was not tuned or a position outside its
        tuned range.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if len(rails) != x.size:
            raise InputError("rails", tuple(rails), f"one rail per position ({x.size})")
        out = np.empty((x.size, 2, len(PARAMETERS)))
        names = np.asarray(rails, dtype=object)
        for name in dict.fromkeys(rails):
            tuning = self.rail(name)
            which = np.flatnonzero(names == name)
            out[which] = _interpolate(tuning, x[which])
        return out

    def receptance(self, rail: str, x: ArrayLike, frequency_hz: ArrayLike) -> NDArray:
        """Co-running point receptance (n, 2, f) [m/N] at positions ``x`` of ``rail``."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        p = self.parameters_at([rail] * x.size, x)
        omega = 2.0 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        return receptance_of(p, omega)

    def static_stiffness(self, rail: str, x: ArrayLike) -> FloatArray:
        """Co-running static stiffness (n, 2) [N/m] at positions ``x`` of ``rail``."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return static_stiffness(self.parameters_at([rail] * x.size, x))

    def error_along(
        self, rail: str, *, fmin_hz: float | None = None, fmax_hz: float | None = None
    ) -> TuningError:
        """The tuning error at each tuning position of ``rail``, over the band (default: the
        whole tuning band; a narrower one, e.g. below the pinned-pinned frequency, on the
        tuning frequencies inside it)."""
        tuning = self.rail(rail)
        f = self.frequency_hz
        lo = f[0] if fmin_hz is None else fmin_hz
        hi = f[-1] if fmax_hz is None else fmax_hz
        band = (f >= lo * (1 - 1e-12)) & (f <= hi * (1 + 1e-12))
        if not np.any(band):
            raise InputError("band", (lo, hi), f"a band holding tuning frequencies {f[0]:.4g}…")
        return _error(
            rail,
            tuning.position_m,
            tuning.parameters,
            tuning.fe_static_stiffness,
            tuning.fe_receptance[..., band],
            f[band],
        )

    # -- persistence ------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the table to an ``.npz`` file (atomically); :meth:`load` reads it back."""
        target = Path(path)
        with atomic_output(target) as temporary, open(temporary, "wb") as handle:
            np.savez_compressed(handle, **self.to_arrays())  # type: ignore[arg-type]
        return target

    @classmethod
    def load(cls, path: str | Path) -> TuningTable:
        """The table :meth:`save` wrote to ``path``; a missing, damaged or foreign file is an
        :class:`InputError` naming it."""
        data = read_npz("table", path, "a tuning table written by TuningTable.save")
        try:
            return cls.from_arrays(data)
        except (KeyError, IndexError, TypeError, ValueError) as error:
            raise InputError(
                "table", str(path), f"a tuning table written by TuningTable.save ({error!r})"
            ) from None

    def to_arrays(self) -> dict[str, NDArray]:
        """The table as named plain arrays (strings included, no objects): what is stored."""
        arrays: dict[str, NDArray] = {
            "frequency_hz": self.frequency_hz,
            "rails": np.array(list(self.rails), dtype=str),
            "model_name": np.array(self.model_name),
            "option_names": np.array(list(self.options), dtype=str),
            "option_values": np.array(list(self.options.values()), dtype=float),
        }
        for i, tuning in enumerate(self.rails.values()):
            arrays[f"position_{i}"] = tuning.position_m
            arrays[f"parameters_{i}"] = tuning.parameters
            arrays[f"static_{i}"] = tuning.fe_static_stiffness
            arrays[f"receptance_{i}"] = tuning.fe_receptance
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, NDArray]) -> TuningTable:
        """The table from :meth:`to_arrays`' arrays (the tuning errors are recomputed)."""
        f = np.asarray(data["frequency_hz"], dtype=float)
        rails: dict[str, RailTuning] = {}
        for i, name in enumerate(str(r) for r in data["rails"]):
            x, p = data[f"position_{i}"], data[f"parameters_{i}"]
            k, h = data[f"static_{i}"], data[f"receptance_{i}"]
            rails[name] = RailTuning(name, x, p, k, h, _error(name, x, p, k, h, f))
        options = dict(
            zip(
                (str(n) for n in data["option_names"]),
                (float(v) for v in data["option_values"]),
                strict=True,
            )
        )
        return cls(f, rails, str(data["model_name"]), options)


def _interpolate(tuning: RailTuning, x: FloatArray) -> FloatArray:
    s = tuning.position_m
    outside = (x < s[0] - _EDGE) | (x > s[-1] + _EDGE)
    if np.any(outside):
        raise InputError(
            f"position on {tuning.rail}",
            float(x[outside][0]),
            f"within the tuned range {s[0]:.3f} m ≤ x ≤ {s[-1]:.3f} m",
        )
    if s.size == 1:
        return np.broadcast_to(tuning.parameters[0], (x.size, 2, len(PARAMETERS))).copy()
    i = np.clip(np.searchsorted(s, x, side="right") - 1, 0, s.size - 2)
    t = np.clip((x - s[i]) / (s[i + 1] - s[i]), 0.0, 1.0)[:, None, None]
    return (1.0 - t) * tuning.parameters[i] + t * tuning.parameters[i + 1]


def _error(
    rail: str,
    x: FloatArray,
    p: FloatArray,
    k_fe: FloatArray,
    h_fe: NDArray[np.complex128],
    f: FloatArray,
) -> TuningError:
    ratio = receptance_of(p, 2.0 * np.pi * f) / h_fe
    amplitude = DB_PER_NEPER * np.log(np.abs(ratio))
    return TuningError(
        rail=rail,
        position_m=x,
        band_hz=(float(f[0]), float(f[-1])),
        amplitude_rms_db=np.sqrt(np.mean(amplitude**2, axis=-1)),
        amplitude_max_db=np.abs(amplitude).max(axis=-1),
        phase_rms_deg=np.degrees(np.sqrt(np.mean(np.angle(ratio) ** 2, axis=-1))),
        static_stiffness_error=static_stiffness(p) / k_fe - 1.0,
    )


# -- tuning ---------------------------------------------------------------------------------


def default_positions(model: FEModel, rail: str) -> FloatArray:
    """Every support of ``rail`` (its rail pads, or the mountings of a check rail), every
    mid-span and the body's two ends [m]: the ends let a wheel pass a welded joint onto the
    next body without leaving the tuned range."""
    body = model.rail(rail)
    s = rail_positions(model, body)
    supported = np.isin(body.nodes, model.bushings.nodes)
    x = np.unique(s[supported])
    return np.unique(np.concatenate([s[[0, -1]], x, 0.5 * (x[:-1] + x[1:])]))


def tune_corunning(
    model: FEModel,
    *,
    rails: Sequence[str] | None = None,
    positions: Mapping[str, ArrayLike] | ArrayLike | None = None,
    fmin_hz: float = 20.0,
    fmax_hz: float = 1000.0,
    n_frequencies: int = 60,
    min_rail_mass_length_m: float = 0.25,
    smoothing: float = 0.1,
    matrices: SystemMatrices | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> TuningTable:
    """Tune the co-running track to ``model`` along ``rails`` (default: every rail body).

    Args:
        positions: tuning positions [m], one array for every rail or a mapping rail → array;
            default :func:`default_positions` (pads, mid-spans and body ends).
        fmin_hz, fmax_hz, n_frequencies: the log-spaced tuning band.
        min_rail_mass_length_m: lower bound of each mass, in metres of the rail at x.
        smoothing: weight of the pull towards the neighbouring position's solution (0: none).
        progress: called as ``progress(stage, done, total)``, stage ``fe`` or a rail name.
    """
    start = time.perf_counter()
    require_positive("min_rail_mass_length_m", min_rail_mass_length_m)
    require_non_negative("smoothing", smoothing)
    require_positive_int("n_frequencies", n_frequencies)
    f = frequency_grid(fmin_hz, fmax_hz, n_frequencies)
    names = tuple(model.rail_names if rails is None else rails)
    if not names:
        raise InputError("rails", names, "at least one rail body")
    where = {name: _positions_on(model, name, positions) for name in names}
    matrices = matrices or assemble(model)
    maps = stack([point_map(model, n, where[n], d) for n in names for d in DIRECTIONS])

    def fe_progress(done: int, total: int) -> None:
        if progress is not None:
            progress("fe", done, total)

    k_fe, h_fe = point_receptances(matrices, maps, f, progress=fe_progress)
    omega = 2.0 * np.pi * f
    tuned: dict[str, RailTuning] = {}
    row = 0
    for name in names:
        x = where[name]
        n = x.size
        k = np.empty((n, 2))
        h = np.empty((n, 2, f.size), dtype=complex)
        for j in range(2):
            k[:, j] = k_fe[row : row + n]
            h[:, j] = h_fe[row : row + n]
            row += n
        floor = min_rail_mass_length_m * _rail_mass_per_length(model, name, x)
        p = np.empty((n, 2, len(PARAMETERS)))
        for j in range(2):
            p[:, j] = _fit_along(h[:, j], k[:, j], omega, floor, smoothing)
            if progress is not None:
                progress(name, j + 1, 2)
        tuned[name] = RailTuning(name, x, p, k, h, _error(name, x, p, k, h, f))
    options = {
        "fmin_hz": float(f[0]),
        "fmax_hz": float(f[-1]),
        "n_frequencies": float(f.size),
        "min_rail_mass_length_m": float(min_rail_mass_length_m),
        "smoothing": float(smoothing),
        "seconds": time.perf_counter() - start,
    }
    return TuningTable(f, tuned, model.name, options)


def cached_tuning(
    model: FEModel,
    *,
    rails: Sequence[str] | None = None,
    positions: Mapping[str, ArrayLike] | ArrayLike | None = None,
    matrices: SystemMatrices | None = None,
    cache_dir: str | Path | None = None,
    **options: float,
) -> TuningTable:
    """:func:`tune_corunning` with a disk cache: the table of the same FE matrices (M, C, K),
    rails, positions and options is read back instead of tuned again (a turnout's ~50 s).

    The key is a digest of :func:`~turnout.cache.matrix_hash` of the matrices and of the
    rails, positions and options; with ``cache_dir`` None it is the ``corunning`` folder of
    :mod:`turnout.cache` (under $TURNOUT_CACHE_DIR or ~/.cache/turnout), else that folder. A
    damaged entry is warned about and tuned again.
    """
    matrices = matrices or assemble(model)
    names = tuple(model.rail_names if rails is None else rails)
    where = {name: _positions_on(model, name, positions) for name in names}
    key = cache.digest(
        cache.matrix_hash(matrices.M, matrices.C, matrices.K),
        json.dumps(sorted(options.items())),
        *(part for name in names for part in (name, cache.array_digest(where[name]))),
    )
    stored = cache.load_as("corunning", key, lambda e: TuningTable.from_arrays(e.arrays), cache_dir)
    if stored is not None and stored.model_name == model.name and set(stored.rails) == set(names):
        return stored
    table = tune_corunning(
        model,
        rails=names,
        positions=where,
        matrices=matrices,
        **options,  # type: ignore[arg-type]
    )
    cache.store("corunning", key, table.to_arrays(), folder=cache_dir)
    return table


def _positions_on(
    model: FEModel, rail: str, positions: Mapping[str, ArrayLike] | ArrayLike | None
) -> FloatArray:
    body = model.rail(rail)  # unknown rail: InputError naming it
    if positions is None:
        return default_positions(model, rail)
    given = positions.get(rail) if isinstance(positions, Mapping) else positions
    if given is None:
        return default_positions(model, rail)
    x = np.unique(np.atleast_1d(np.asarray(given, dtype=float)))
    s = rail_positions(model, body)
    outside = (x < s[0] - _EDGE) | (x > s[-1] + _EDGE) | ~np.isfinite(x)
    if x.size == 0 or np.any(outside):
        bad: object = float(x[outside][0]) if np.any(outside) else []
        raise InputError(f"position on {rail}", bad, f"{s[0]:.3f} m ≤ x ≤ {s[-1]:.3f} m")
    return x


def _rail_mass_per_length(model: FEModel, rail: str, x: FloatArray) -> FloatArray:
    body = model.rail(rail)
    s = rail_positions(model, body)
    element = np.clip(np.searchsorted(s, x, side="right") - 1, 0, s.size - 2)
    sections = model.beams.section[body.elements[element]]
    return np.array([model.sections[i].mass_per_length for i in sections])


# -- the fit of one direction along one rail ---------------------------------------------------


def _fit_along(
    h_fe: NDArray[np.complex128],
    k_fe: FloatArray,
    omega: FloatArray,
    floor: FloatArray,
    smoothing: float,
) -> FloatArray:
    """(p, 9) parameter rows fitted position by position, warm-started from the neighbour."""
    out = np.empty((k_fe.size, len(PARAMETERS)))
    previous: tuple[FloatArray, float] | None = None
    for i in range(k_fe.size):
        fit = _Fit(h_fe[i], k_fe[i], omega, floor[i])
        if previous is None:
            theta, cost = fit.best(fit.starts(), None, 0.0)
        else:
            theta, cost = fit.best([previous[0]], previous[0], smoothing)
            if cost > _RESTART_RATIO * previous[1]:
                theta, cost = fit.best([theta, *fit.starts()], previous[0], smoothing)
        out[i] = fit.parameters(theta)[0]
        previous = (theta, cost)
    return out


class _Fit:
    """Least-squares fit of one position and direction in the variables θ (see module doc)."""

    def __init__(
        self, h_fe: NDArray[np.complex128], k_fe: float, omega: FloatArray, floor: float
    ) -> None:
        self.ln_h = np.log(h_fe)
        self.k = float(k_fe)
        self.omega = omega
        self.mass_floor = float(floor)
        self.lower = np.r_[
            np.full(3, np.log(floor)),
            np.full(3, np.log(_DAMPING_RANGE[0])),
            -_MAX_LOGIT,
            -_MAX_LOGIT,
        ]
        self.upper = np.r_[
            np.full(3, np.log(_MAX_MASS)),
            np.full(3, np.log(_DAMPING_RANGE[1])),
            _MAX_LOGIT,
            _MAX_LOGIT,
        ]

    def parameters(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Parameter row (9,) and its derivative (9, 8) with respect to θ."""
        p = np.empty(len(PARAMETERS))
        dp = np.zeros((len(PARAMETERS), 8))
        for j, index in enumerate(_THETA_MASSES + _THETA_DAMPERS):
            p[index] = np.exp(theta[j])
            dp[index, j] = p[index]
        e = np.exp(np.r_[0.0, theta[6:8]])
        share = e / e.sum()
        for i, index in enumerate(_SPRINGS):
            p[index] = self.k / share[i]
            for j in (1, 2):  # ∂ ln s_i / ∂ σ_j = δ_ij − s_j
                dp[index, 5 + j] = -p[index] * (float(i == j) - share[j])
        return p, dp

    def starts(self) -> list[FloatArray]:
        """Eight starting points around the effective mass at the top of the band."""
        top = 1.0 / (abs(np.exp(self.ln_h[-1])) * self.omega[-1] ** 2)
        damper = self.k / (2.0 * np.pi * 50.0)
        out = []
        for a in (0.5, 1.5):
            for b in (2.0, 6.0):
                for c in (3.0, 10.0):
                    masses = np.array([a * top, a * b * top, a * b * c * top])
                    dampers = damper * np.array([0.3, 0.3, 1.0])
                    out.append(np.r_[np.log(masses), np.log(dampers), 0.0, 0.0])
        return out

    def best(
        self, starts: Sequence[FloatArray], prior: FloatArray | None, weight: float
    ) -> tuple[FloatArray, float]:
        """(θ, misfit cost) of the best of the fits from ``starts`` (by total cost)."""
        best: tuple[float, FloatArray, float] | None = None
        for start in starts:
            theta, total, misfit = self._solve(start, prior, weight)
            if best is None or total < best[0]:
                best = (total, theta, misfit)
        assert best is not None
        return best[1], best[2]

    def _solve(
        self, start: FloatArray, prior: FloatArray | None, weight: float
    ) -> tuple[FloatArray, float, float]:
        anchor = start if prior is None else prior
        n = self.ln_h.size

        def residuals(theta: FloatArray) -> FloatArray:
            p, _ = self.parameters(theta)
            r = np.log(receptance_of(p, self.omega)) - self.ln_h
            return np.concatenate([r.real, r.imag, weight * (theta - anchor)])

        def jacobian(theta: FloatArray) -> FloatArray:
            p, dp = self.parameters(theta)
            _, gradient = log_receptance_gradient(p, self.omega)
            J = gradient @ dp
            return np.vstack([J.real, J.imag, weight * np.eye(8)])

        x0 = np.clip(start, self.lower + 1e-9, self.upper - 1e-9)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            result = least_squares(
                residuals, x0, jac=jacobian, bounds=(self.lower, self.upper), method="trf"
            )
        misfit = 0.5 * float(np.sum(result.fun[: 2 * n] ** 2))
        return result.x, float(result.cost), misfit

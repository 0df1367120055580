"""All undamped eigenmodes of a track model below a cut-off frequency, provably complete.

Solves (K − ω² M) φ = 0 for every ω/2π < fmax with K, M sparse symmetric, M positive definite
and K positive (semi-)definite, by *spectrum slicing* with shift-invert Lanczos:

1. Sylvester's law of inertia (:mod:`turnout.analysis.inertia`) gives the number of eigenvalues
   λ = ω² below any shift from one sparse LDLᵀ factorisation of K − σ M, so the number of modes
   in any interval [a, b) is known exactly before a single mode is computed.
2. The range [0, λmax] is cut into slices holding about ``slice_size`` modes each. Every slice
   boundary is put in a *gap* of the spectrum, certified by equal counts at both ends of the
   gap (found by sampling and bisecting the count, one factorisation per point). A boundary in
   a gap cannot be crossed by rounding, so no mode is assigned to two slices or to none, and a
   degenerate pair is never split between two Lanczos runs (which would not keep it
   M-orthogonal). Candidate gaps are scored by the separation they give this slice and the
   next: sleeper modes of a long track come in clusters of one mode per sleeper within a
   fraction of a hertz, and an end inside or at the tail of such a cluster would leave wanted
   and unwanted Ritz values nearly equal, so that Lanczos stalls.
3. For a slice holding k modes, K − σ M is factorised once and ARPACK's implicitly restarted
   Lanczos (scipy.sparse.linalg.eigsh, shift-invert mode 3 with M-inner product) computes the
   k eigenvalues of (K − σ M)⁻¹ M of largest magnitude: exactly the slice's when every mode of
   the slice is nearer σ than every other mode. σ is chosen to maximise the ratio of those
   distances (for unequal end gaps that is not the slice's centre), which sets the
   convergence rate. A slice whose ends are still poorly separated is computed by a slightly
   larger run reaching wider gaps, its extra modes dropped.
4. The modes kept are those with λ inside the slice; their number must equal the slice's
   inertia count and every residual must be small. A slice failing either check is split at
   an inner gap and redone (or redone with a larger Krylov space); after the retries an
   :class:`IncompleteSpectrumError` is raised, so a returned :class:`Modes` is complete.

Sources: T. Ericsson & A. Ruhe, "The spectral transformation Lanczos method for the numerical
solution of large sparse generalized symmetric eigenvalue problems", Math. Comp. 35 (1980);
R. G. Grimes, J. G. Lewis & H. D. Simon, "A shifted block Lanczos algorithm for solving sparse
symmetric generalized eigenproblems", SIAM J. Matrix Anal. Appl. 15 (1994) (shift selection by
inertia); B. N. Parlett, *The Symmetric Eigenvalue Problem*, SIAM 1998; the "spectrum slicing"
of SLEPc's Krylov-Schur solver (Campos & Roman, Numer. Algorithms 60, 2012); R. B. Lehoucq,
D. C. Sorensen & C. Yang, *ARPACK Users' Guide*, SIAM 1998.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from turnout import cache
from turnout.analysis.inertia import (
    FactorizationError,
    Gap,
    ShiftedPencil,
    SpectrumMap,
    check_pencil,
    count_eigenvalues_below,
)
from turnout.cache import matrix_hash
from turnout.errors import InputError, TurnoutError
from turnout.validation import require_positive, require_positive_int

__all__ = [
    "IncompleteSpectrumError",
    "Modes",
    "cached_eigenmodes_below",
    "count_eigenvalues_below",
    "eigenmodes_below",
    "matrix_hash",
]

# Defaults measured on a 21,000-dof two-rail track (3,200 modes below 2 kHz), 2 cores.
DEFAULT_SLICE_SIZE = 50
DEFAULT_NCV_FACTOR = 2.0
DEFAULT_TOL = 0.0  # ARPACK's machine-precision default: a looser tol saved little time
# A slice is accepted only if every ||K φ − λ M φ|| / ||K φ|| stays below this.
RESIDUAL_LIMIT = 1e-6
_MAX_SPLITS = 5
# Slices separated less than this (nearest unwanted / farthest wanted distance from σ) get a
# larger Lanczos run reaching wider gaps.
_GOOD_RATIO = 1.01
# Slices with more wanted modes than this fraction of n go to a dense solver: ARPACK needs
# ncv < n and gains nothing there.
_DENSE_FRACTION = 0.3


class IncompleteSpectrumError(TurnoutError, RuntimeError):
    """The modes found do not match the inertia count, even after retries."""


@dataclass(frozen=True, eq=False)
class Modes:
    """Undamped eigenmodes, ascending in frequency, mass-normalised (Φᵀ M Φ = I).

    Attributes:
        frequencies_hz: (m,) natural frequencies f = ω / 2π [Hz], ascending.
        shapes: (n, m) mode shapes, column j belonging to frequencies_hz[j].
        complete_below_hz: every mode below this frequency is included (the cut-off asked for).
    """

    frequencies_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]
    complete_below_hz: float = field(default=math.inf)

    def __post_init__(self) -> None:
        f = np.asarray(self.frequencies_hz, dtype=np.float64)
        phi = np.asarray(self.shapes, dtype=np.float64)
        if f.ndim != 1 or phi.ndim != 2 or phi.shape[1] != f.size:
            raise InputError(
                "shapes", f"shape {phi.shape}", f"an (n, {f.size}) array, one column per mode"
            )
        object.__setattr__(self, "frequencies_hz", f)
        object.__setattr__(self, "shapes", phi)

    @property
    def omega(self) -> NDArray[np.float64]:
        """Angular frequencies ω [rad/s]."""
        return 2.0 * np.pi * self.frequencies_hz

    @property
    def eigenvalues(self) -> NDArray[np.float64]:
        """λ = ω² [rad²/s²], the eigenvalues of K φ = λ M φ."""
        return self.omega**2

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    @property
    def n_dofs(self) -> int:
        return int(self.shapes.shape[0])

    def __len__(self) -> int:
        return self.n_modes

    def below(self, frequency_hz: float) -> Modes:
        """The modes with f < frequency_hz (a view, no copy of the shapes)."""
        f = float(frequency_hz)
        m = int(np.searchsorted(self.frequencies_hz, f, side="left"))
        return Modes(self.frequencies_hz[:m], self.shapes[:, :m], min(f, self.complete_below_hz))


# --------------------------------------------------------------------------------------------
# slices


@dataclass(frozen=True)
class _Slice:
    """Eigenvalues between two certified gaps, and the Lanczos shift that suits them best."""

    lower: Gap
    upper: Gap
    sigma: float
    ratio: float  # distance to the nearest unwanted / to the farthest wanted eigenvalue

    @property
    def lo(self) -> float:
        return self.lower.point

    @property
    def hi(self) -> float:
        return self.upper.point

    @property
    def count_lo(self) -> int:
        return self.lower.count

    @property
    def count_hi(self) -> int:
        return self.upper.count

    @property
    def size(self) -> int:
        return self.count_hi - self.count_lo


def _make_slice(lower: Gap, upper: Gap) -> _Slice:
    """The slice between two gaps with the shift σ maximising its separation ratio.

    The wanted eigenvalues lie in [lower.hi, upper.lo], the others outside (lower.lo,
    upper.hi); ARPACK's which="LM" on (K − σ M)⁻¹ finds exactly the wanted ones when every
    wanted λ is nearer σ than every unwanted one, and converges the faster the larger the ratio
    of those distances. For gaps of unequal width σ is therefore not the midpoint: a cluster
    next to a narrow gap is best shifted at close to its own centre.
    """
    l0, l1, u0, u1 = lower.lo, lower.hi, upper.lo, upper.hi
    sig = np.linspace(l1, u0, 513)
    near_unwanted = np.minimum(sig - l0, u1 - sig)
    far_wanted = np.maximum(np.maximum(sig - l1, u0 - sig), 1e-300)
    ratio = near_unwanted / far_wanted
    i = int(np.argmax(ratio))
    return _Slice(lower, upper, float(sig[i]), float(ratio[i]))


def _choose_upper(
    spec: SpectrumMap,
    lower: Gap,
    lo: float,
    hi: float,
    slice_size: int,
    *,
    min_count: int,
    last: bool,
) -> tuple[_Slice, float] | None:
    """The best slice from ``lower`` up to a gap in [lo, hi] holding >= min_count eigenvalues.

    A candidate gap scores by the separation ratio of the slice it closes and, unless this is
    the last slice, by its width against the estimated width of the next slice (it will be
    that slice's lower gap); slices far from slice_size modes are penalised mildly. Returns the
    slice and its score, or None when no gap in [lo, hi] closes a non-empty slice.
    """
    candidates = [g for g in spec.gaps(lo, hi) if g.count >= min_count and g.hi > lower.hi]
    if not candidates:
        return None
    candidates.sort(key=lambda g: g.width, reverse=True)
    best: tuple[_Slice, float] | None = None
    for gap in candidates[:3]:
        gap = spec.widen(gap)
        s = _make_slice(lower, gap)
        quality = s.ratio - 1.0
        if not last:
            following = spec.invert(gap.count + slice_size) - gap.hi
            quality = min(quality, gap.width / max(following, gap.width))
            k = s.size
            quality *= math.sqrt(min(k / slice_size, slice_size / k))
        if best is None or quality > best[1]:
            best = (s, quality)
    return best


def _plan_slices(spec: SpectrumMap, lam_lo: float, lam_max: float, slice_size: int) -> list[_Slice]:
    """Cut [lam_lo, just above lam_max) into slices of about slice_size modes, ends in gaps."""
    c_max = spec(lam_max)
    # a coarse sample of the cumulative count to aim the first boundaries
    samples = int(min(64, max(4, math.ceil(2 * (c_max - spec(lam_lo)) / slice_size))))
    for f in np.linspace(0.0, math.sqrt(lam_max), samples + 1)[1:-1]:
        spec(f * f)
    lower = spec.widen(spec.gap_containing(lam_lo), steps=6)
    slices: list[_Slice] = []
    while lower.count < c_max:
        chosen: tuple[_Slice, float] | None = None
        if c_max - lower.count > 1.6 * slice_size:
            lo = max(spec.invert(lower.count + 0.5 * slice_size), lower.hi)
            hi = min(spec.invert(lower.count + 1.6 * slice_size), lam_max)
            for _ in range(6):  # the aim can fall short in a stretch with no eigenvalues
                if hi <= lo:
                    break
                chosen = _choose_upper(
                    spec, lower, lo, hi, slice_size, min_count=lower.count + 1, last=False
                )
                if chosen is not None:
                    break
                lo, hi = hi, min(hi + 2.0 * (hi - lower.hi), lam_max)
        if chosen is None:
            # the last slice: its top lies in a gap at or above lam_max
            width = max(lam_max - lower.hi, 1e-9 * lam_max)
            hi = lam_max + 0.25 * width
            while chosen is None:
                chosen = _choose_upper(
                    spec, lower, lam_max, hi, slice_size, min_count=c_max, last=True
                )
                hi += width
        slices.append(chosen[0])
        lower = chosen[0].upper
    return slices


# --------------------------------------------------------------------------------------------
# one slice


@dataclass
class _Solved:
    lam: NDArray[np.float64]
    phi: NDArray[np.float64]


def _normalise(M: sp.csc_matrix, phi: NDArray[np.float64]) -> NDArray[np.float64]:
    mass = np.einsum("ij,ij->j", phi, M @ phi)
    return phi / np.sqrt(mass)


def _residuals(
    K: sp.csc_matrix, M: sp.csc_matrix, lam: NDArray[np.float64], phi: NDArray[np.float64]
) -> NDArray[np.float64]:
    """||K φ − λ M φ|| / ||K φ||, the floor of ||K φ|| at 1e-8 ||K||₁ ||φ|| for rigid modes."""
    kphi = K @ phi
    r = np.linalg.norm(kphi - (M @ phi) * lam, axis=0)
    # K φ of a rigid-body mode is rounding noise: measure its residual against ||K|| instead
    floor = 1e-8 * spla.norm(K, 1) * np.linalg.norm(phi, axis=0)
    scale = np.maximum(np.linalg.norm(kphi, axis=0), floor)
    return r / np.where(scale > 0.0, scale, 1.0)


def _dense_slice(K: sp.csc_matrix, M: sp.csc_matrix, s: _Slice) -> _Solved:
    lam, phi = sla.eigh(K.toarray(), M.toarray(), subset_by_value=(s.lo, s.hi), driver="gvx")
    return _Solved(lam, phi)


def _solver(
    K: sp.csc_matrix, M: sp.csc_matrix, pencil: ShiftedPencil, sigma: float
) -> tuple[spla.LinearOperator, float]:
    """(K − σ M)⁻¹ and the σ it really uses (the trusted LDLᵀ may have moved it slightly)."""
    try:
        fac = pencil.factor(sigma)
        return fac.operator(), fac.shift
    except FactorizationError:
        # the solve only needs stability, not inertia: let SuperLU pivot
        lu = spla.splu((K - sigma * M).tocsc(), diag_pivot_thresh=0.1, permc_spec="MMD_AT_PLUS_A")
        n = K.shape[0]
        op = spla.LinearOperator((n, n), matvec=lu.solve, matmat=lu.solve, dtype=float)
        return op, sigma


def _run_for(spec: SpectrumMap, s: _Slice) -> _Slice:
    """The interval one Lanczos run should compute to get slice ``s`` quickly.

    ``s`` itself when its ends are well separated. Otherwise (an end in a narrow gap, as in the
    tail of a cluster, where no wide gap is near) a slightly larger interval whose ends lie in
    wider gaps: a few extra modes, computed and dropped, cost less than the many restarts a
    poorly separated end needs.
    """
    if s.ratio >= _GOOD_RATIO or s.size < 2:
        return s
    margin = max(8, s.size // 4)
    lows, highs = [s.lower], [s.upper]
    if s.count_lo > 0 and not math.isinf(s.lower.lo):
        lo = spec.invert(max(s.count_lo - margin, 0))
        if lo < s.lower.lo:
            lows += [g for g in spec.gaps(lo, s.lower.lo, grid=6, budget=6) if g.hi < s.lower.lo]
    hi = spec.invert(s.count_hi + margin)
    if hi > s.upper.hi:
        highs += [g for g in spec.gaps(s.upper.hi, hi, grid=6, budget=6) if g.lo > s.upper.hi]
    lows = [spec.widen(g) for g in sorted(lows, key=lambda g: g.width, reverse=True)[:3]]
    highs = [spec.widen(g) for g in sorted(highs, key=lambda g: g.width, reverse=True)[:3]]
    best, best_score = s, s.ratio - 1.0
    for lower in lows:
        for upper in highs:
            run = _make_slice(lower, upper)
            score = (run.ratio - 1.0) * (s.size / run.size) ** 2
            if score > best_score:
                best, best_score = run, score
    return best


def _lanczos_slice(
    K: sp.csc_matrix,
    M: sp.csc_matrix,
    s: _Slice,
    *,
    ncv_factor: float,
    tol: float,
    pencil: ShiftedPencil,
    seed: int,
) -> _Solved | None:
    """Modes of one run (see _run_for) by shift-invert Lanczos; None if ARPACK gave up."""
    n = K.shape[0]
    k = s.size
    op, sigma = _solver(K, M, pencil, s.sigma)
    ncv = min(n - 1, max(math.ceil(ncv_factor * k) + 1, k + 20))
    # a fixed random start keeps runs reproducible; ARPACK applies OP to it first
    v0 = np.random.default_rng(seed).standard_normal(n)
    try:
        lam, phi = spla.eigsh(
            K, k=k, M=M, sigma=sigma, which="LM", OPinv=op, ncv=ncv, tol=tol, v0=v0, maxiter=30
        )
    except spla.ArpackNoConvergence:
        return None
    return _Solved(np.asarray(lam, dtype=float), np.asarray(phi, dtype=float))


def _accept(
    K: sp.csc_matrix, M: sp.csc_matrix, s: _Slice, solved: _Solved | None
) -> _Solved | None:
    """The slice's modes if exactly the counted number lie in [lo, hi) with small residuals."""
    if solved is None:
        return None
    inside = (solved.lam >= s.lo) & (solved.lam < s.hi)
    if np.count_nonzero(inside) != s.size:
        return None
    order = np.argsort(solved.lam[inside], kind="stable")
    lam = solved.lam[inside][order]
    phi = _normalise(M, solved.phi[:, inside][:, order])
    if s.size and float(np.max(_residuals(K, M, lam, phi))) > RESIDUAL_LIMIT:
        return None
    return _Solved(lam, phi)


def _split(spec: SpectrumMap, s: _Slice) -> tuple[_Slice, _Slice] | None:
    """``s`` cut at an inner gap into the two slices with the best worse separation ratio."""
    if s.size < 2:
        return None
    a, b = s.lower.hi, s.upper.lo
    best: tuple[_Slice, _Slice] | None = None
    best_ratio = -math.inf
    inner = [g for g in spec.gaps(a + 0.1 * (b - a), b - 0.1 * (b - a))]
    for gap in sorted(inner, key=lambda g: g.width, reverse=True)[:3]:
        if not s.count_lo < gap.count < s.count_hi:
            continue
        gap = spec.widen(gap)
        left, right = _make_slice(s.lower, gap), _make_slice(gap, s.upper)
        if min(left.ratio, right.ratio) > best_ratio:
            best, best_ratio = (left, right), min(left.ratio, right.ratio)
    return best


def _solve_slice(
    K: sp.csc_matrix,
    M: sp.csc_matrix,
    spec: SpectrumMap,
    s: _Slice,
    *,
    ncv_factor: float,
    tol: float,
    depth: int = 0,
) -> list[_Solved]:
    """Modes of slice ``s`` in ascending order, split recursively while a run fails."""
    n = K.shape[0]
    if s.size == 0:
        return []
    if s.size > _DENSE_FRACTION * n or 2 * s.size + 2 > n:
        done = _accept(K, M, s, _dense_slice(K, M, s))
        if done is None:
            raise IncompleteSpectrumError(_mismatch_message(s, "dense solver"))
        return [done]
    run = _lanczos_slice(
        K,
        M,
        _run_for(spec, s) if s.size + 2 < _DENSE_FRACTION * n else s,
        ncv_factor=ncv_factor,
        tol=tol,
        pencil=spec.pencil,
        seed=12345 + depth,
    )
    done = _accept(K, M, s, run)
    if done is not None:
        return [done]
    if depth >= _MAX_SPLITS:
        raise IncompleteSpectrumError(_mismatch_message(s, f"{depth} retries"))
    parts = _split(spec, s)
    if parts is not None:
        # each half has at least the separation of the whole: Lanczos converges faster
        out: list[_Solved] = []
        for part in parts:
            out += _solve_slice(K, M, spec, part, ncv_factor=ncv_factor, tol=tol, depth=depth + 1)
        return out
    # a cluster that cannot be split: a larger Krylov space and a fresh start vector
    return _solve_slice(K, M, spec, s, ncv_factor=2.0 * ncv_factor, tol=tol, depth=depth + 1)


def _mismatch_message(s: _Slice, after: str) -> str:
    f_lo = math.sqrt(max(s.lo, 0.0)) / (2 * math.pi)
    f_hi = math.sqrt(max(s.hi, 0.0)) / (2 * math.pi)
    return (
        f"could not compute all {s.size} modes between {f_lo:.6g} Hz and {f_hi:.6g} Hz "
        f"(inertia count) after {after}"
    )


# --------------------------------------------------------------------------------------------
# public entry points


def eigenmodes_below(
    K: Any,
    M: Any,
    fmax_hz: float,
    *,
    slice_size: int = DEFAULT_SLICE_SIZE,
    progress: Callable[[int, int], None] | None = None,
    tol: float = DEFAULT_TOL,
    ncv_factor: float = DEFAULT_NCV_FACTOR,
    backend: str = "auto",
) -> Modes:
    """All modes with f < fmax_hz, mass-normalised and ascending, checked complete.

    Args:
        K, M: symmetric stiffness and mass matrices (scipy.sparse or dense), M positive
            definite, K positive semi-definite (rigid-body modes come out at 0 Hz).
        fmax_hz: cut-off frequency [Hz], > 0.
        slice_size: modes per Lanczos run (the slices adapt to gaps in the spectrum).
        progress: called as progress(done, total) after each slice, total = modes below fmax.
        tol: ARPACK's relative accuracy of the Ritz values (0 = machine precision).
        ncv_factor: Lanczos basis size per wanted mode.
        backend: LDLᵀ for counts and solves: "auto", "superlu", "cholmod" or "ldlt"
            (see :mod:`turnout.analysis.inertia`).

    Raises:
        InputError (a ValueError): bad arguments, or K not positive semi-definite.
        IncompleteSpectrumError: the count of modes found differs from the inertia count
            count_eigenvalues_below(K, M, fmax_hz) after the retries.

    >>> import turnout
    >>> system = turnout.assemble(turnout.load_model("plain-line", {"length": 12.0}))
    >>> modes = turnout.eigenmodes_below(system.K, system.M, 300.0)
    >>> modes.n_modes == turnout.count_eigenvalues_below(system.K, system.M, 300.0)
    True
    >>> bool(modes.frequencies_hz.max() < 300.0)
    True
    """
    Kc, Mc = check_pencil(K, M)
    fmax = require_positive("fmax_hz", fmax_hz)
    if not math.isfinite(fmax):
        raise InputError("fmax_hz", fmax_hz, "a finite frequency")
    slice_size = require_positive_int("slice_size", slice_size)
    tol = float(tol)
    if not tol >= 0.0:
        raise InputError("tol", tol, "a number >= 0")
    if not ncv_factor >= 1.0:
        raise InputError("ncv_factor", ncv_factor, "a number >= 1")
    n = Kc.shape[0]
    lam_max = (2.0 * math.pi * fmax) ** 2
    spec = SpectrumMap(ShiftedPencil(Kc, Mc, backend=backend))
    # strictly below 0 there must be nothing; rigid-body modes round to ±tiny, so start a
    # little below zero, which also keeps every factorisation away from a singular K
    lam_lo = -1e-6 * lam_max
    if spec(lam_lo) > 0:
        raise InputError(
            "K", f"{spec(lam_lo)} negative eigenvalues", "a positive semi-definite stiffness"
        )
    total = spec(lam_max)
    if progress is not None:
        progress(0, total)
    if total == 0:
        return Modes(np.zeros(0), np.zeros((n, 0)), fmax)
    slices = _plan_slices(spec, lam_lo, lam_max, slice_size)
    n_all = slices[-1].count_hi - slices[0].count_lo
    lam_all = np.empty(n_all)
    # Fortran order: a slice fills contiguous columns and the final truncation is a view
    phi_all = np.empty((n, n_all), order="F")
    filled = 0
    for s in slices:
        for part in _solve_slice(Kc, Mc, spec, s, ncv_factor=ncv_factor, tol=tol):
            m = part.lam.size
            lam_all[filled : filled + m] = part.lam
            phi_all[:, filled : filled + m] = part.phi
            filled += m
        if progress is not None:
            progress(min(filled, total), total)
    if filled != n_all:  # pragma: no cover - _solve_slice raises first
        raise IncompleteSpectrumError(f"found {filled} modes, inertia counts {n_all}")
    freqs = np.sqrt(np.maximum(lam_all, 0.0)) / (2.0 * math.pi)
    kept = int(np.searchsorted(freqs, fmax, side="left"))
    if kept != total:
        # only a mode within rounding of fmax itself can cause this: the slices above are
        # complete up to a certified gap above fmax
        near = np.abs(lam_all - lam_max) <= 1e-8 * lam_max
        if abs(kept - total) > np.count_nonzero(near):
            raise IncompleteSpectrumError(
                f"found {kept} modes below {fmax:g} Hz, inertia counts {total}"
            )
    return Modes(freqs[:kept], phi_all[:, :kept], fmax)


def cached_eigenmodes_below(
    K: Any, M: Any, fmax_hz: float, cache_dir: Path | str | None = None, **kw: Any
) -> Modes:
    """:func:`eigenmodes_below` with a disk cache keyed by matrix_hash(K, M).

    A stored result computed for a higher cut-off serves any lower one (truncated). The cache
    holds one entry per (K, M), always the one with the highest cut-off computed so far. With
    cache_dir None it is the ``modes`` folder of :mod:`turnout.cache` (under
    $TURNOUT_CACHE_DIR or ~/.cache/turnout), else that folder. A damaged entry is warned about,
    computed again and replaced.
    """
    Kc, Mc = check_pencil(K, M)
    fmax = require_positive("fmax_hz", fmax_hz)
    folder = None if cache_dir is None else Path(os.fspath(cache_dir))
    key = matrix_hash(Kc, Mc)

    def decode(entry: cache.Entry) -> Modes:
        freqs, shapes = entry.arrays["frequencies_hz"], entry.arrays["shapes"]
        if shapes.shape != (Kc.shape[0], freqs.size):
            raise ValueError(f"mode shapes {shapes.shape} for {freqs.size} modes")
        return Modes(freqs, shapes, float(entry.meta["complete_below_hz"])).below(fmax)

    # the cut-off is checked on the metadata, before ~1 GB of shapes is read for nothing
    stored = cache.load_as(
        "modes", key, decode, folder, accept=lambda m: m["complete_below_hz"] >= fmax
    )
    if stored is not None:
        progress = kw.get("progress")
        if progress is not None:  # a progress bar shown by the caller still completes
            progress(stored.n_modes, stored.n_modes)
        return stored
    modes = eigenmodes_below(Kc, Mc, fmax, **kw)
    existing = cache.peek("modes", key, folder)
    if existing is None or existing.get("complete_below_hz", 0.0) < fmax:
        arrays = {"frequencies_hz": modes.frequencies_hz, "shapes": modes.shapes}
        cache.store("modes", key, arrays, {"complete_below_hz": fmax}, folder)
    return modes

"""Eigenvalue counts of a symmetric pencil (K, M) by Sylvester's law of inertia.

Method: for real symmetric K, M with M positive definite, the number of eigenvalues λ of
K φ = λ M φ strictly below a shift σ equals the number of negative eigenvalues of K − σ M, and by
Sylvester's law of inertia that is the number of negative entries of D in any factorisation
P (K − σ M) Pᵀ = L D Lᵀ (B. N. Parlett, *The Symmetric Eigenvalue Problem*, SIAM 1998, §3.3;
T. Ericsson & A. Ruhe, Math. Comp. 35, 1980, for its use as an eigenvalue counter).

Back-ends, all factorising K − σ M over one symbolic analysis of the union pattern of K and M
(the ordering is the expensive part for a long thin track; each shift then costs only the
numeric factorisation):

* ``superlu`` (always available): scipy has no sparse LDLᵀ, but SuperLU in symmetric mode with
  a zero diagonal-pivot threshold never pivots off the diagonal; then P A Pᵀ = L U with
  U = D Lᵀ, so the signs of diag(U) are the pivot signs. Checked: SuperLU really kept the
  diagonal (perm_r == perm_c).
* ``cholmod``: CHOLMOD's simplicial LDLᵀ (Y. Chen, T. A. Davis et al., ACM TOMS 35(3), 2008)
  through scikit-sparse, when that is importable; fastest solves.
* ``ldlt``: the project's compiled up-looking LDLᵀ (:mod:`turnout.fe.ldlt`, needs numba).

``auto`` takes the first available of cholmod, ldlt, superlu. Whatever the back-end, a
factorisation is only trusted when no pivot is tiny against its row's scale |K_ii| + |σ| M_ii
and the pivots did not grow: LDLᵀ without pivoting is not backward stable for indefinite
matrices, and a tiny pivot's sign is noise. Otherwise the shift is moved down by a small
relative amount (10⁻¹⁰ … 10⁻⁶) and the factorisation repeated, so an eigenvalue within that
distance of σ may go uncounted (consistent with "strictly below").

The same factorisation is the shift-invert operator (K − σ M)⁻¹ of the Lanczos runs in
:mod:`turnout.analysis.modal`.
"""

from __future__ import annotations

import bisect
import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from turnout.errors import InputError, TurnoutError

# A pivot this small against its row's scale has a sign set by rounding, and the entries of L
# below it grow by the inverse ratio.
_TINY_PIVOT = 1e-9
# Pivots this much larger than the matrix entries mean the unpivoted elimination lost accuracy.
_MAX_GROWTH = 1e10
# Relative downward moves of the shift tried when a factorisation is not trusted.
_PERTURBATIONS = (0.0, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6)


def _optional(module: str, name: str) -> Any:
    """``module.name`` if importable, else None: the optional back-ends stay optional."""
    try:
        return getattr(importlib.import_module(module), name)
    except Exception:  # missing, or broken in this environment: fall back to SuperLU
        return None


_cholmod_analyze = _optional("sksparse.cholmod", "analyze")  # CHOLMOD, via scikit-sparse
_SymbolicLDLT = _optional("turnout.fe.ldlt", "SymbolicLDLT")  # the project's, needs numba

BACKENDS = ("auto", "superlu", "cholmod", "ldlt")

Solve = Callable[[NDArray[np.float64]], NDArray[np.float64]]


class FactorizationError(TurnoutError, ArithmeticError):
    """K − σ M could not be factorised reliably at or just below the requested shift."""


def available_backends() -> tuple[str, ...]:
    """Factorisation back-ends usable here, the one ``auto`` picks first."""
    found = []
    if _cholmod_analyze is not None:
        found.append("cholmod")
    if _SymbolicLDLT is not None:
        found.append("ldlt")
    found.append("superlu")
    return tuple(found)


def resolve_backend(backend: str) -> str:
    """The concrete back-end for ``backend`` ("auto" → the fastest available)."""
    if backend not in BACKENDS:
        raise InputError("backend", backend, "one of " + ", ".join(map(repr, BACKENDS)))
    if backend == "auto":
        return available_backends()[0]
    if backend not in available_backends():
        raise InputError(
            "backend",
            backend,
            "a back-end available here: " + ", ".join(map(repr, available_backends())),
        )
    return backend


def check_pencil(K: Any, M: Any) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Return K, M as float CSC matrices after checking they are square and of equal shape."""
    mats = []
    for name, A in (("K", K), ("M", M)):
        if not (sp.issparse(A) or isinstance(A, np.ndarray)):
            raise InputError(name, type(A).__name__, "a scipy.sparse matrix or numpy array")
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise InputError(name, f"shape {A.shape}", "a square matrix")
        if A.shape[0] == 0:
            raise InputError(name, f"shape {A.shape}", "a matrix with at least one row")
        mats.append(sp.csc_matrix(A, dtype=np.float64))
    if mats[0].shape != mats[1].shape:
        raise InputError("M", f"shape {mats[1].shape}", f"the shape of K, {mats[0].shape}")
    return mats[0], mats[1]


@dataclass(frozen=True, eq=False)
class ShiftedFactorization:
    """A trusted factorisation P (K − σ M) Pᵀ = L D Lᵀ.

    Attributes:
        shift: σ actually factorised (may lie a little below the one asked for).
        n_negative: negative pivots = eigenvalues of the pencil strictly below ``shift``.
        solve: x = (K − σ M)⁻¹ b for a vector (n,) or a block (n, m).
        size: order n of K and M.
        backend: "superlu", "cholmod" or "ldlt".
    """

    shift: float
    n_negative: int
    solve: Solve
    size: int
    backend: str

    def operator(self) -> spla.LinearOperator:
        """(K − σ M)⁻¹ as a LinearOperator, the OPinv of a shift-invert Lanczos run."""
        n = self.size
        return spla.LinearOperator((n, n), matvec=self.solve, matmat=self.solve, dtype=float)


def _aligned(pattern: sp.csc_matrix, A: sp.csc_matrix) -> NDArray[np.float64]:
    """A's values on ``pattern``'s entries (zeros where A has none); A's pattern ⊆ pattern's."""
    n = pattern.shape[0]
    A = sp.csc_matrix(A, copy=True)
    A.sum_duplicates()
    A.eliminate_zeros()  # stored zeros have no place in the pattern |K| + |M|
    A.sort_indices()
    keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr)) * n + A.indices
    ref = np.repeat(np.arange(n, dtype=np.int64), np.diff(pattern.indptr)) * n + pattern.indices
    out = np.zeros(pattern.nnz)
    out[np.searchsorted(ref, keys)] = A.data
    return out


class ShiftedPencil:
    """K − σ M for many shifts σ: one symbolic analysis, then a numeric LDLᵀ per shift.

    Call :meth:`factor` for a trusted factorisation (inertia and solves) or :meth:`count_below`
    for the number of eigenvalues below a shift. ``factorizations`` counts the numeric
    factorisations done, retries included.
    """

    def __init__(self, K: Any, M: Any, *, backend: str = "auto") -> None:
        Kc, Mc = check_pencil(K, M)
        self.backend = resolve_backend(backend)
        self.n = Kc.shape[0]
        self.factorizations = 0
        pattern = (abs(Kc) + abs(Mc)).tocsc()
        pattern.sum_duplicates()
        pattern.sort_indices()
        self._k = _aligned(pattern, Kc)
        self._m = _aligned(pattern, Mc)
        self._kd = np.abs(Kc.diagonal())
        self._md = np.abs(Mc.diagonal())
        self._amax_k = float(np.max(np.abs(self._k), initial=0.0))
        self._amax_m = float(np.max(np.abs(self._m), initial=0.0))
        tm, tk = float(self._md.sum()), float(self._kd.sum())
        # a typical eigenvalue magnitude, the reference for perturbing a zero shift
        self.natural_scale = tk / tm if tm > 0.0 and tk > 0.0 else 1.0
        self._pattern = pattern
        if self.backend == "superlu":
            self._setup_superlu(pattern)
        elif self.backend == "cholmod":
            assert _cholmod_analyze is not None
            self._symbolic = _cholmod_analyze(pattern, mode="simplicial", ordering_method="amd")
        else:
            assert _SymbolicLDLT is not None
            self._ldlt = _SymbolicLDLT.analyse(pattern)
            self._ldlt_k = self._ldlt.data_of(Kc)
            self._ldlt_m = self._ldlt.data_of(Mc)

    def _setup_superlu(self, pattern: sp.csc_matrix) -> None:
        # order once by minimum degree on A + Aᵀ, then factorise the permuted matrix in its
        # natural order: saves SuperLU's ordering on every shift
        probe = pattern.copy()
        probe.data = np.abs(probe.data) + 1.0
        probe = (probe + sp.identity(self.n, format="csc") * (1.0 + probe.data.max())).tocsc()
        lu = spla.splu(
            probe,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        q = np.argsort(np.asarray(lu.perm_c))  # factor rows/cols are A's q[0], q[1], ...
        coded = pattern.copy()
        coded.data = np.arange(1, pattern.nnz + 1, dtype=np.float64)  # exact below 2⁵³
        permuted = coded[q][:, q].tocsc()
        permuted.sort_indices()
        self._q = q
        self._perm_index = permuted.data.astype(np.int64) - 1
        self._perm_indptr = permuted.indptr
        self._perm_indices = permuted.indices

    # -- one numeric factorisation ------------------------------------------------------------

    def _try(self, sigma: float) -> tuple[Solve, int] | None:
        """Solve and negative-pivot count at σ, or None when not trustworthy."""
        self.factorizations += 1
        scale = self._kd + abs(sigma) * self._md
        scale[scale == 0.0] = 1.0
        amax = self._amax_k + abs(sigma) * self._amax_m
        if self.backend == "superlu":
            return self._try_superlu(sigma, scale, amax)
        if self.backend == "cholmod":
            return self._try_cholmod(sigma, scale, amax)
        return self._try_ldlt(sigma, scale, amax)

    @staticmethod
    def _pivots_ok(d: NDArray[np.float64], row_scale: NDArray[np.float64], amax: float) -> bool:
        return bool(
            np.all(np.isfinite(d))
            and not np.any(np.abs(d) <= _TINY_PIVOT * row_scale)
            and np.max(np.abs(d)) <= _MAX_GROWTH * amax
        )

    def _try_superlu(
        self, sigma: float, scale: NDArray[np.float64], amax: float
    ) -> tuple[Solve, int] | None:
        data = (self._k - sigma * self._m)[self._perm_index]
        A = sp.csc_matrix((data, self._perm_indices, self._perm_indptr), shape=(self.n, self.n))
        try:
            lu = spla.splu(
                A, permc_spec="NATURAL", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
            )
        except RuntimeError:  # exactly singular
            return None
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return None
        U = lu.U
        d = U.diagonal()
        # the factor's column order is lu.perm_c applied to the pre-permuted matrix
        order = self._q[np.argsort(np.asarray(lu.perm_c))]
        if not self._pivots_ok(d, scale[order], amax):
            return None
        if U.nnz and np.max(np.abs(U.data)) > _MAX_GROWTH * amax:
            return None
        q = self._q

        def solve(b: NDArray[np.float64]) -> NDArray[np.float64]:
            b = np.asarray(b, dtype=np.float64)
            x = np.empty_like(b)
            x[q] = lu.solve(np.ascontiguousarray(b[q]))
            return x

        return solve, int(np.count_nonzero(d < 0.0))

    def _try_cholmod(
        self, sigma: float, scale: NDArray[np.float64], amax: float
    ) -> tuple[Solve, int] | None:
        A = sp.csc_matrix(
            (self._k - sigma * self._m, self._pattern.indices, self._pattern.indptr),
            shape=(self.n, self.n),
        )
        try:
            factor = self._symbolic.cholesky(A)
            d = np.asarray(factor.D()).ravel()
            perm = np.asarray(factor.P())
        except Exception:  # CHOLMOD reports zero pivots through its own error types
            return None
        if not self._pivots_ok(d, scale[perm], amax):
            return None
        return factor.solve_A, int(np.count_nonzero(d < 0.0))

    def _try_ldlt(
        self, sigma: float, scale: NDArray[np.float64], amax: float
    ) -> tuple[Solve, int] | None:
        try:
            factor = self._ldlt.factor(data=self._ldlt_k - sigma * self._ldlt_m)
        except ArithmeticError:  # zero pivot
            return None
        d = np.asarray(factor.D).real
        if not self._pivots_ok(d, scale[self._ldlt.perm], amax):
            return None
        return factor.solve, int(np.count_nonzero(d < 0.0))

    # -- public ------------------------------------------------------------------------------

    def factor(self, shift: float) -> ShiftedFactorization:
        """A trusted factorisation of K − σ M at ``shift`` or slightly below it.

        Raises FactorizationError if no tried shift gives a trusted factorisation.
        """
        shift = float(shift)
        step = abs(shift) if shift != 0.0 else self.natural_scale
        for rel in _PERTURBATIONS:
            sigma = shift - rel * step
            result = self._try(sigma)
            if result is not None:
                solve, negative = result
                return ShiftedFactorization(sigma, negative, solve, self.n, self.backend)
        raise FactorizationError(
            f"K - sigma M could not be factorised reliably near sigma = {shift:.6g} "
            "(are K and M symmetric, M positive definite?)"
        )

    def count_below(self, shift: float) -> int:
        """Number of eigenvalues λ strictly below ``shift`` (in λ = ω² units, not Hz)."""
        return self.factor(shift).n_negative


def count_eigenvalues_below(K: Any, M: Any, frequency_hz: float, *, backend: str = "auto") -> int:
    """Number of eigenfrequencies strictly below frequency_hz, by Sylvester's law of inertia.

    Counts the negative pivots of an LDLᵀ factorisation of K − (2π f)² M. K and M are symmetric
    (scipy.sparse or dense), M positive definite, K positive (semi-)definite. An eigenfrequency
    within a relative ~10⁻⁶ of ``frequency_hz`` may fall either way when the factorisation at
    exactly f is ill-conditioned.

    >>> import turnout
    >>> system = turnout.assemble(turnout.load_model("plain-line", {"length": 12.0}))
    >>> turnout.count_eigenvalues_below(system.K, system.M, 300.0) > 0
    True
    """
    Kc, Mc = check_pencil(K, M)
    try:
        f = float(frequency_hz)
    except (TypeError, ValueError):
        raise InputError("frequency_hz", frequency_hz, "a number >= 0") from None
    if not math.isfinite(f) or f < 0.0:
        raise InputError("frequency_hz", frequency_hz, "a finite number >= 0")
    if backend == "auto" and "cholmod" not in available_backends():
        # one count: the compiled LDLᵀ's symbolic analysis would cost more than it saves
        backend = "superlu"
    return ShiftedPencil(Kc, Mc, backend=backend).count_below((2.0 * math.pi * f) ** 2)


@dataclass(frozen=True)
class Gap:
    """An interval [lo, hi] of λ free of eigenvalues, certified by equal counts at its ends.

    ``count`` eigenvalues lie below it; ``lo`` may be −inf when count is 0.
    """

    lo: float
    hi: float
    count: int

    @property
    def point(self) -> float:
        """A λ inside the gap, as far from the eigenvalues on either side as is known."""
        return self.hi if math.isinf(self.lo) else 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> float:
        return self.hi - self.lo


class SpectrumMap:
    """Memoised eigenvalue counts N(λ) and the gaps of the spectrum they certify.

    Every count is kept, so later searches start from all that is known. Counts are monotone
    in λ; two sampled points with equal counts certify that no eigenvalue lies between them.
    """

    def __init__(self, pencil: ShiftedPencil) -> None:
        self.pencil = pencil
        self._lam: list[float] = []
        self._cnt: list[int] = []

    def __call__(self, lam: float) -> int:
        lam = float(lam)
        i = bisect.bisect_left(self._lam, lam)
        if i < len(self._lam) and self._lam[i] == lam:
            return self._cnt[i]
        c = self.pencil.count_below(lam)
        self._lam.insert(i, lam)
        self._cnt.insert(i, c)
        return c

    @property
    def counts_done(self) -> int:
        return len(self._lam)

    def invert(self, target: float) -> float:
        """λ where the piecewise-linear interpolant of the known counts reaches ``target``."""
        lams, counts = self._lam, self._cnt
        j = bisect.bisect_left(counts, target)
        if j == 0:
            return lams[0]
        if j >= len(lams):
            return lams[-1]
        c0, c1 = counts[j - 1], counts[j]
        t = 0.5 if c1 == c0 else (target - c0) / (c1 - c0)
        return lams[j - 1] + t * (lams[j] - lams[j - 1])

    def gaps(self, lo: float, hi: float, *, grid: int = 10, budget: int = 12) -> list[Gap]:
        """Certified gaps meeting [lo, hi], after sampling it and spending ``budget`` counts.

        The bisections go to the sub-intervals most likely to hide a wide gap: wide ones with
        few eigenvalues. Past the budget, bisection continues (to a hard limit) until at least
        one gap is certified, so a caller always gets a boundary not within rounding of an
        eigenvalue unless [lo, hi] holds only a cluster of equal eigenvalues.
        """
        for x in np.linspace(lo, hi, grid + 1):
            self(float(x))
        spent = 0
        while True:
            found = self._runs(lo, hi)
            if (found and spent >= budget) or spent >= budget + 200:
                return found
            i0 = bisect.bisect_left(self._lam, lo)
            i1 = bisect.bisect_right(self._lam, hi) - 1
            best, best_key = -1, -1.0
            for i in range(i0, i1):
                d = self._cnt[i + 1] - self._cnt[i]
                key = (self._lam[i + 1] - self._lam[i]) / (d + 1)
                if d > 0 and key > best_key:
                    best, best_key = i, key
            if best < 0:
                return found
            self(0.5 * (self._lam[best] + self._lam[best + 1]))
            spent += 1

    def _runs(self, lo: float, hi: float) -> list[Gap]:
        """Maximal runs of equal counts among the known points, for runs meeting [lo, hi]."""
        lams, cnts = self._lam, self._cnt
        i = max(bisect.bisect_left(lams, lo) - 1, 0)
        end = bisect.bisect_right(lams, hi)
        found = []
        while i < end:
            j = i
            while j + 1 < len(lams) and cnts[j + 1] == cnts[i]:
                j += 1
            if j > i:
                left = -math.inf if cnts[i] == 0 and i == 0 else lams[i]
                found.append(Gap(left, lams[j], cnts[i]))
            i = j + 1
        return found

    def widen(self, gap: Gap, steps: int = 3) -> Gap:
        """``gap`` with both ends pushed towards the neighbouring eigenvalues by bisection."""
        lo, hi = gap.lo, gap.hi
        lams = self._lam
        for _ in range(steps):
            if not math.isinf(lo):
                i = bisect.bisect_left(lams, lo)
                if i > 0:
                    mid = 0.5 * (lams[i - 1] + lo)
                    if self(mid) == gap.count:
                        lo = mid
            j = bisect.bisect_right(lams, hi)
            if j < len(lams):
                mid = 0.5 * (hi + lams[j])
                if self(mid) == gap.count:
                    hi = mid
        return Gap(lo, hi, gap.count)

    def gap_containing(self, lam: float) -> Gap:
        """The widest certified gap around ``lam`` known so far (counts λ if needed)."""
        c = self(lam)
        i = bisect.bisect_left(self._lam, float(lam))
        i0 = i1 = i
        while i0 > 0 and self._cnt[i0 - 1] == c:
            i0 -= 1
        while i1 + 1 < len(self._lam) and self._cnt[i1 + 1] == c:
            i1 += 1
        return Gap(-math.inf if c == 0 else self._lam[i0], self._lam[i1], c)

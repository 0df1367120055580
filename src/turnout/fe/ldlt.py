"""Sparse LDLᵀ factorisation without pivoting, compiled with numba.

An up-looking simplicial LDLᵀ after T. A. Davis, "Algorithm 849: A concise sparse Cholesky
factorization package", ACM TOMS 31(4), 2005. The symbolic analysis (fill-reducing ordering,
elimination tree, column counts) is done once per sparsity pattern; each numeric factorisation
then costs only its flops. Track matrices are long and thin, so after a minimum-degree ordering
L has only a few entries per row and a factorisation takes about a millisecond for 20,000 dofs,
where a general-purpose LU spends most of its time in set-up.

No pivoting is needed for symmetric positive definite matrices (static K, the Newmark effective
matrix); complex symmetric dynamic stiffness K − ω²M + iωC and shifted pencils K − σM factorise
the same way away from their (complex) singularities. The signs of D give the inertia of a real
symmetric matrix (Sylvester's law), i.e. the number of eigenvalues below a shift.

A positive semi-definite matrix (the stiffness of a model free in some direction) is factorised
with ``zero_rtol``: a pivot that is zero relative to its diagonal entry stands for a motion the
matrix does not resist; it is held fixed (an infinite pivot) and listed, and its null vector and
the part of a load along it come from the factors (:meth:`LDLT.null_vector`, :meth:`LDLT.forward`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from turnout.errors import TurnoutError


class SingularMatrixError(TurnoutError, ArithmeticError):
    """A zero pivot: the matrix is singular (or needs pivoting) at the given column."""


@numba.njit(cache=True, nogil=True)
def _symbolic(n, Ap, Ai):
    parent = np.full(n, -1, dtype=np.int64)
    flag = np.empty(n, dtype=np.int64)
    lnz = np.zeros(n, dtype=np.int64)
    for k in range(n):
        flag[k] = k
        for p in range(Ap[k], Ap[k + 1]):
            i = Ai[p]
            if i < k:
                while flag[i] != k:
                    if parent[i] == -1:
                        parent[i] = k
                    lnz[i] += 1
                    flag[i] = k
                    i = parent[i]
    lp = np.zeros(n + 1, dtype=np.int64)
    lp[1:] = np.cumsum(lnz)
    return parent, lp


@numba.njit(cache=True, nogil=True)
def _numeric(n, Ap, Ai, Ax, lp, parent, Li, Lx, D, zero_rtol, zero):
    y = np.zeros(n, dtype=Ax.dtype)
    flag = np.empty(n, dtype=np.int64)
    lnz = np.zeros(n, dtype=np.int64)
    pattern = np.empty(n, dtype=np.int64)
    for k in range(n):
        top = n
        flag[k] = k
        diagonal = 0.0
        for p in range(Ap[k], Ap[k + 1]):
            i = Ai[p]
            if i == k:
                diagonal = abs(Ax[p])
            if i <= k:
                y[i] += Ax[p]
                length = 0
                while flag[i] != k:
                    pattern[length] = i
                    length += 1
                    flag[i] = k
                    i = parent[i]
                while length > 0:
                    top -= 1
                    length -= 1
                    pattern[top] = pattern[length]
        D[k] = y[k]
        y[k] = 0.0
        for t in range(top, n):
            i = pattern[t]
            yi = y[i]
            y[i] = 0.0
            p2 = lp[i] + lnz[i]
            for p in range(lp[i], p2):
                y[Li[p]] -= Lx[p] * yi
            lki = yi / D[i]
            D[k] -= lki * yi
            Li[p2] = k
            Lx[p2] = lki
            lnz[i] += 1
        if zero_rtol > 0.0 and abs(D[k]) <= zero_rtol * diagonal:
            # a motion the matrix does not resist: held fixed from here on (an infinite pivot
            # decouples it), so the later columns do not divide roundoff by roundoff
            zero[k] = True
            D[k] = np.inf
        elif D[k] == 0.0:
            return k
    return n


@numba.njit(cache=True, nogil=True)
def _forward_in_place(lp, Li, Lx, X):
    n = lp.shape[0] - 1
    for c in range(X.shape[1]):
        for j in range(n):
            xj = X[j, c]
            for p in range(lp[j], lp[j + 1]):
                X[Li[p], c] -= Lx[p] * xj


@numba.njit(cache=True, nogil=True)
def _backward_in_place(lp, Li, Lx, X):
    n = lp.shape[0] - 1
    for c in range(X.shape[1]):
        for j in range(n - 1, -1, -1):
            acc = X[j, c]
            for p in range(lp[j], lp[j + 1]):
                acc -= Lx[p] * X[Li[p], c]
            X[j, c] = acc


@numba.njit(cache=True, nogil=True)
def _solve_in_place(lp, Li, Lx, D, X):
    n = D.shape[0]
    for c in range(X.shape[1]):
        for j in range(n):
            xj = X[j, c]
            for p in range(lp[j], lp[j + 1]):
                X[Li[p], c] -= Lx[p] * xj
        for j in range(n):
            X[j, c] /= D[j]
        for j in range(n - 1, -1, -1):
            acc = X[j, c]
            for p in range(lp[j], lp[j + 1]):
                acc -= Lx[p] * X[Li[p], c]
            X[j, c] = acc


def minimum_degree_order(pattern: sp.spmatrix) -> NDArray[np.int64]:
    """Fill-reducing symmetric ordering ``p`` (factorise ``A[p][:, p]``) by SuperLU's MMD."""
    A = sp.csc_matrix(abs(sp.csc_matrix(pattern)), dtype=float)
    A = A + sp.identity(A.shape[0], format="csc")
    lu = spla.splu(
        A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    # SuperLU factorises A[:, perm_c⁻¹]; the symmetric reordering is its inverse
    return np.argsort(np.asarray(lu.perm_c, dtype=np.int64))


@dataclass(frozen=True, eq=False)
class SymbolicLDLT:
    """Ordering and elimination tree of one symmetric sparsity pattern (upper triangle used).

    ``positions`` maps the entries of the reference matrix (``source``: the pattern given to
    :meth:`analyse`, in CSC order) to the permuted upper triangle, so a matrix with the same
    pattern refactorises from its data array alone.
    """

    n: int
    perm: NDArray[np.int64]
    Ap: NDArray[np.int64]
    Ai: NDArray[np.int64]
    parent: NDArray[np.int64]
    lp: NDArray[np.int64]
    source: sp.csc_matrix
    positions: NDArray[np.int64]

    @classmethod
    def analyse(cls, pattern: sp.spmatrix, perm: NDArray[np.int64] | None = None) -> SymbolicLDLT:
        source = sp.csc_matrix(pattern)
        source.sum_duplicates()
        source.sort_indices()
        n = source.shape[0]
        p = minimum_degree_order(source) if perm is None else np.asarray(perm, dtype=np.int64)
        inverse = np.empty(n, dtype=np.int64)
        inverse[p] = np.arange(n)
        coo = source.tocoo()
        rows, cols = inverse[coo.row], inverse[coo.col]
        upper = rows <= cols
        # permuted upper triangle in CSC order; `order` maps it back to the source entries
        source_index = np.flatnonzero(upper)
        key = cols[upper] * n + rows[upper]
        order = np.argsort(key, kind="stable")
        Ai = rows[upper][order]
        Ap = np.zeros(n + 1, dtype=np.int64)
        np.add.at(Ap, cols[upper][order] + 1, 1)
        Ap = np.cumsum(Ap)
        parent, lp = _symbolic(n, Ap, Ai)
        return cls(n, p, Ap, Ai, parent, lp, source, source_index[order])

    def data_of(self, A: sp.spmatrix) -> NDArray:
        """Permuted upper-triangle data of ``A``, whose pattern must lie within the source's."""
        A = sp.csc_matrix(A, copy=True)
        A.sum_duplicates()
        A.eliminate_zeros()  # entries that cancelled need no place in the pattern
        A.sort_indices()
        if A.nnz == self.source.nnz and _same_pattern(A, self.source):
            return A.data[self.positions]
        n = self.n
        src = self.source
        src_keys = np.repeat(np.arange(n), np.diff(src.indptr)) * n + src.indices
        keys = np.repeat(np.arange(n), np.diff(A.indptr)) * n + A.indices
        where = np.searchsorted(src_keys, keys)
        where = np.minimum(where, src_keys.size - 1)
        if not np.array_equal(src_keys[where], keys):
            raise ValueError("matrix pattern is not contained in the analysed pattern")
        data = np.zeros(src.nnz, dtype=A.dtype)
        data[where] = A.data
        return data[self.positions]

    def factor(
        self,
        A: sp.spmatrix | None = None,
        *,
        data: NDArray | None = None,
        zero_rtol: float = 0.0,
    ) -> LDLT:
        """Numeric factorisation of ``A`` (or of permuted upper data from :meth:`data_of`).

        An exactly zero pivot is a :class:`SingularMatrixError`. With ``zero_rtol`` > 0 (a real
        positive semi-definite matrix: a stiffness) a pivot of at most ``zero_rtol`` times its
        diagonal entry is a zero one instead: its dof is held fixed for the rest of the
        factorisation and listed in :attr:`LDLT.zero_pivots`.
        """
        Ax = self.data_of(A) if data is None else data
        dtype = np.result_type(Ax.dtype, np.float64)
        if zero_rtol > 0.0 and dtype != np.float64:
            raise ValueError("zero_rtol is for real positive semi-definite matrices")
        Ax = np.ascontiguousarray(Ax, dtype=dtype)
        nnz = int(self.lp[-1])
        Li = np.empty(nnz, dtype=np.int64)
        Lx = np.empty(nnz, dtype=dtype)
        D = np.empty(self.n, dtype=dtype)
        zero = np.zeros(self.n, dtype=np.bool_)
        done = _numeric(
            self.n, self.Ap, self.Ai, Ax, self.lp, self.parent, Li, Lx, D, float(zero_rtol), zero
        )
        if done != self.n:
            raise SingularMatrixError(f"zero pivot at permuted column {done} of {self.n}")
        return LDLT(self, Li, Lx, D, np.flatnonzero(zero))

    @property
    def nnz_l(self) -> int:
        return int(self.lp[-1])


def _same_pattern(a: sp.csc_matrix, b: sp.csc_matrix) -> bool:
    a.sort_indices()
    return np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)


@dataclass(frozen=True, eq=False)
class LDLT:
    """A numeric factorisation P A Pᵀ = L D Lᵀ; call it (or :meth:`solve`) to solve A x = b."""

    symbolic: SymbolicLDLT
    Li: NDArray[np.int64]
    Lx: NDArray
    D: NDArray
    zero_pivots: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """Permuted columns of the zero pivots (``factor(zero_rtol=...)``), held fixed: D = inf."""

    def forward(self, b: NDArray) -> NDArray:
        """L⁻¹ P b, (n, m) for b (n,) or (n, m): its row k is z_kᵀ b, z_k the
        :meth:`null_vector` of a zero pivot k (b has no part along z_k where it is zero)."""
        b = np.asarray(b)
        X = np.array(b.reshape(b.shape[0], -1)[self.symbolic.perm], dtype=float, order="F")
        _forward_in_place(self.symbolic.lp, self.Li, self.Lx, X)
        return X

    def null_vector(self, column: int) -> NDArray[np.float64]:
        """z = Pᵀ L⁻ᵀ e_k for the zero pivot at permuted ``column`` k: A z = Pᵀ L e_k D_k with
        D_k zero to roundoff, the motion that pivot stands for (in the original dof order)."""
        X = np.zeros((self.symbolic.n, 1), order="F")
        X[column, 0] = 1.0
        _backward_in_place(self.symbolic.lp, self.Li, self.Lx.astype(float, copy=False), X)
        out = np.empty(self.symbolic.n)
        out[self.symbolic.perm] = X[:, 0]
        return out

    def solve(self, b: NDArray) -> NDArray:
        """Solve A x = b for a vector (n,) or several right-hand sides (n, m)."""
        b = np.asarray(b)
        dtype = np.result_type(b.dtype, self.D.dtype)
        p = self.symbolic.perm
        X = np.array(b.reshape(b.shape[0], -1)[p], dtype=dtype, order="F")
        _solve_in_place(
            self.symbolic.lp,
            self.Li,
            self.Lx.astype(dtype, copy=False),
            self.D.astype(dtype, copy=False),
            X,
        )
        out = np.empty_like(X)
        out[p] = X
        return out.reshape(b.shape)

    __call__ = solve

    @property
    def n_negative(self) -> int:
        """Number of negative pivots: for a real symmetric A, its negative eigenvalues."""
        return int(np.count_nonzero(self.D.real < 0.0))

"""Sparse LDLᵀ: solves against SuperLU (scipy spsolve), inertia against dense eigenvalues.

Tolerances: the test matrices are built well conditioned (cond ≲ 1e3), so two backward-stable
direct solvers agree to ~1e-14; 1e-10 leaves room for the conditioning and still fails on any
wrong entry, permutation or missing fill.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from turnout.design import PlainLineDesign
from turnout.fe.assembly import assemble
from turnout.fe.ldlt import SingularMatrixError, SymbolicLDLT
from turnout.fe.solvers import DynamicStiffness, factorize_spd
from turnout.model import build_plain_line


def random_symmetric(n: int, density: float, seed: int, diagonal) -> sp.csc_matrix:
    """B + Bᵀ + diag(diagonal(rng, n)) with a random sparse B (normal entries)."""
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=density, random_state=rng, data_rvs=rng.standard_normal)
    return (B + B.T + sp.diags(diagonal(rng, n))).tocsc()


def spd(n: int, seed: int) -> sp.csc_matrix:
    """Diagonally dominant with a positive diagonal: SPD (Gershgorin)."""
    A = random_symmetric(n, 4.0 / n, seed, lambda rng, m: np.zeros(m))
    row_sum = np.asarray(abs(A).sum(axis=1)).ravel()
    return (A + sp.diags(row_sum + 1.0)).tocsc()


def indefinite(n: int, seed: int) -> sp.csc_matrix:
    """Diagonal of random sign and magnitude 3–6 plus weak couplings: nonsingular, ~half the
    eigenvalues negative, and no eigenvalue near zero (so the count is unambiguous)."""
    return random_symmetric(
        n, 2.0 / n, seed, lambda rng, m: rng.choice([-1.0, 1.0], m) * rng.uniform(3.0, 6.0, m)
    )


@pytest.mark.parametrize(("n", "seed"), [(50, 0), (400, 1), (1500, 2)])
def test_spd_solve_matches_spsolve(n, seed):
    A = spd(n, seed)
    rng = np.random.default_rng(seed + 10)
    b = rng.standard_normal(n)
    factor = SymbolicLDLT.analyse(A).factor(A)
    x = factor.solve(b)
    np.testing.assert_allclose(x, spla.spsolve(A, b), rtol=1e-10, atol=1e-12 * abs(x).max())
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-10 * abs(b).max())
    assert factor.n_negative == 0
    assert factor.D.min() > 0
    # __call__ is solve
    np.testing.assert_array_equal(factor(b), x)


def test_multiple_right_hand_sides():
    A = spd(300, 5)
    rng = np.random.default_rng(6)
    B = rng.standard_normal((300, 7))
    factor = SymbolicLDLT.analyse(A).factor(A)
    X = factor.solve(B)
    assert X.shape == B.shape
    np.testing.assert_allclose(X, spla.spsolve(A, B), rtol=1e-10, atol=1e-12 * abs(X).max())
    for j in range(B.shape[1]):
        np.testing.assert_allclose(X[:, j], factor.solve(B[:, j]), rtol=1e-13, atol=1e-15)
    # a complex right-hand side with a real factor
    z = B[:, 0] + 1j * B[:, 1]
    np.testing.assert_allclose(factor.solve(z), X[:, 0] + 1j * X[:, 1], rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_complex_symmetric_solve_matches_spsolve(seed):
    """Complex symmetric (not Hermitian), like K − ω²M + iωC; analysed on its real pattern."""
    n = 400
    rng = np.random.default_rng(seed)
    real = spd(n, seed)
    imag = random_symmetric(n, 3.0 / n, seed + 100, lambda r, m: r.uniform(0.0, 2.0, m))
    A = (real + 1j * imag).tocsc()
    assert abs(A - A.T).max() == 0 and abs(A - A.conj().T).max() > 0
    b = rng.standard_normal((n, 2)) + 1j * rng.standard_normal((n, 2))
    symbolic = SymbolicLDLT.analyse(abs(real) + abs(imag))
    x = symbolic.factor(A).solve(b)
    np.testing.assert_allclose(x, spla.spsolve(A, b), rtol=1e-10, atol=1e-12 * abs(x).max())


def test_analyse_accepts_a_complex_matrix_without_warning():
    n = 60
    A = (spd(n, 3) + 1j * sp.identity(n)).tocsc()
    factor = SymbolicLDLT.analyse(A).factor(A)
    b = np.ones(n)
    np.testing.assert_allclose(factor.solve(b), spla.spsolve(A, b), rtol=1e-10)


@pytest.mark.parametrize(("n", "seed"), [(40, 0), (250, 1), (600, 2)])
def test_n_negative_is_the_number_of_negative_eigenvalues(n, seed):
    A = indefinite(n, seed)
    eig = np.linalg.eigvalsh(A.toarray())
    assert np.abs(eig).min() > 0.1  # the construction keeps zero well out of the spectrum
    expected = int(np.count_nonzero(eig < 0))
    assert 0 < expected < n
    factor = SymbolicLDLT.analyse(A).factor(A)
    # Sylvester's law of inertia: sign(D) has as many negatives as A has negative eigenvalues
    assert factor.n_negative == expected
    b = np.arange(n, dtype=float)
    np.testing.assert_allclose(factor.solve(b), spla.spsolve(A, b), rtol=1e-10, atol=1e-12)


@pytest.fixture(scope="module")
def small_track():
    """A 3 m plain line: 528 dofs, small enough for the dense generalized eigenproblem."""
    model = build_plain_line(PlainLineDesign(length=3.0))
    S = assemble(model)
    eig = sla.eigh(S.K.toarray(), S.M.toarray(), eigvals_only=True)
    return S, eig


def test_shifted_pencil_inertia_counts_eigenvalues_below_the_shift(small_track):
    S, eig = small_track
    pencil = DynamicStiffness.of(S.K, S.M, S.C)
    assert pencil.combination(1.0, 0.0).n_negative == 0
    # shifts in the middle of gaps of the spectrum (from ~40 Hz to ~20 kHz), so that the
    # count does not hinge on round-off; counts spread over the 528
    wide = np.flatnonzero(eig[1:] > 1.01 * eig[:-1]) + 1
    gaps = wide[np.linspace(0, wide.size - 1, 8).astype(int)]
    assert gaps[0] < 20 and gaps[-1] > 300
    for j in gaps:
        sigma = np.sqrt(eig[j - 1] * eig[j])
        expected = int(np.count_nonzero(eig < sigma))
        assert expected == j
        assert pencil.combination(1.0, -sigma).n_negative == expected
        # the same from a fresh analysis of K − σM itself
        A = (S.K - sigma * S.M).tocsc()
        assert SymbolicLDLT.analyse(A).factor(A).n_negative == expected


def test_singular_matrix_raises():
    A = spd(30, 4).tolil()
    A[7, :] = 0.0
    A[:, 7] = 0.0
    A = A.tocsc()
    A.eliminate_zeros()
    with pytest.raises(SingularMatrixError, match="zero pivot"):
        SymbolicLDLT.analyse(A).factor(A)
    # an explicitly stored zero row and column (pattern kept, values zero)
    B = spd(30, 4).tocsc()
    nnz = B.nnz
    B.data[np.repeat(np.arange(30), np.diff(B.indptr)) == 7] = 0.0  # column 7
    B.data[B.indices == 7] = 0.0  # row 7
    assert B.nnz == nnz and B[7, 7] == 0.0
    with pytest.raises(SingularMatrixError):
        SymbolicLDLT.analyse(B).factor(B)
    # and the 2 × 2 [[1, 1], [1, 1]] eliminates to an exact zero pivot
    C = sp.csc_matrix(np.ones((2, 2)))
    with pytest.raises(SingularMatrixError):
        SymbolicLDLT.analyse(C, perm=np.array([0, 1])).factor(C)
    assert issubclass(SingularMatrixError, ArithmeticError)


def test_data_of_a_sub_pattern(small_track):
    S, _ = small_track
    union = (abs(S.K) + abs(S.M)).tocsc()

    # M has entries outside K's pattern (and K outside M's): a true sub-pattern of the union
    def keys(A):
        coo = sp.coo_matrix(A)
        return set(zip(coo.row.tolist(), coo.col.tolist(), strict=True))

    assert keys(S.M) - keys(S.K) and keys(S.K) - keys(S.M)
    symbolic = SymbolicLDLT.analyse(union)
    data_k, data_m = symbolic.data_of(S.K), symbolic.data_of(S.M)
    combined = symbolic.factor(data=data_k - 1e6 * data_m)
    direct = SymbolicLDLT.analyse(S.K - 1e6 * S.M).factor(S.K - 1e6 * S.M)
    b = np.linspace(-1.0, 1.0, S.n_dofs)
    np.testing.assert_allclose(combined.solve(b), direct.solve(b), rtol=1e-9, atol=1e-18)
    assert combined.n_negative == direct.n_negative
    # the factor of the sub-pattern matrix alone equals the factor of the full pattern
    np.testing.assert_allclose(
        symbolic.factor(S.M).solve(b), spla.spsolve(S.M.tocsc(), b), rtol=1e-9
    )
    # a pattern outside the analysed one is refused
    outside = sp.csc_matrix(([1.0, 1.0], ([0, S.n_dofs - 1], [S.n_dofs - 1, 0])), shape=S.K.shape)
    assert union[0, S.n_dofs - 1] == 0
    with pytest.raises(ValueError, match="pattern"):
        symbolic.data_of(S.K + outside)


def test_refactor_reuses_the_analysis():
    A = spd(200, 8)
    symbolic = SymbolicLDLT.analyse(A)
    b = np.ones(200)
    for scale in (1.0, 2.0, 10.0):
        np.testing.assert_allclose(
            symbolic.factor(scale * A).solve(b), symbolic.factor(A).solve(b) / scale, rtol=1e-12
        )
    # an explicit ordering (identity) gives the same solution as the fill-reducing one
    natural = SymbolicLDLT.analyse(A, perm=np.arange(200)).factor(A)
    np.testing.assert_allclose(natural.solve(b), symbolic.factor(A).solve(b), rtol=1e-12)


def test_factorize_spd_on_track_stiffness(small_track):
    S, _ = small_track
    factor = factorize_spd(S.K)
    b = np.random.default_rng(1).standard_normal(S.n_dofs)
    x = factor(b)
    np.testing.assert_allclose(
        x, spla.spsolve(S.K.tocsc(), b), rtol=1e-9, atol=1e-12 * abs(x).max()
    )


def path_laplacian(n: int) -> sp.csc_matrix:
    """The stiffness of n unit springs in a chain with free ends: PSD, null vector ones."""
    main = np.full(n, 2.0)
    main[[0, -1]] = 1.0
    return sp.diags([main, -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1], format="csc")


def test_zero_pivots_of_a_semi_definite_matrix_are_held_and_give_its_null_space():
    """``zero_rtol``: a free chain of springs has one zero pivot (its rigid motion). The pivot
    is held fixed, the null vector is that motion, and a load with no net force (the only kind
    it can carry) solves exactly, where the plain factorisation divides roundoff by roundoff."""
    A = path_laplacian(40)
    factor = SymbolicLDLT.analyse(A).factor(A, zero_rtol=1e-10)
    assert factor.zero_pivots.size == 1 and np.isinf(factor.D[factor.zero_pivots]).all()
    z = factor.null_vector(int(factor.zero_pivots[0]))
    np.testing.assert_allclose(z / z[0], np.ones(40), rtol=1e-12)
    assert np.abs(A @ z).max() <= 1e-12 * np.abs(z).max()
    b = np.random.default_rng(0).standard_normal(40)
    b -= b.mean()  # no net force
    x = factor.solve(b)
    np.testing.assert_allclose(A @ x, b, atol=1e-10 * np.abs(b).max())
    # zᵀb from the forward substitution: zero for a balanced load, not for a net force
    k = factor.zero_pivots
    assert abs(factor.forward(b)[k, 0]).max() <= 1e-12 * np.linalg.norm(z) * np.linalg.norm(b)
    assert abs(factor.forward(np.ones(40))[k, 0]).max() > 1.0
    # a dof with no stiffness at all (an exact zero) is a zero pivot too, not an error
    B = sp.block_diag([spd(10, 1), sp.csc_matrix((1, 1))], format="csc")
    assert SymbolicLDLT.analyse(B).factor(B, zero_rtol=1e-10).zero_pivots.size == 1
    # a definite matrix has none, and the same factors as without the check
    C = spd(60, 3)
    plain, checked = (SymbolicLDLT.analyse(C).factor(C, zero_rtol=r) for r in (0.0, 1e-10))
    assert checked.zero_pivots.size == 0
    np.testing.assert_array_equal(plain.D, checked.D)
    np.testing.assert_array_equal(plain.Lx, checked.Lx)

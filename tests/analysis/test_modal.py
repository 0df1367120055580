"""Eigenmodes below a cut-off: inertia counts, sliced shift-invert Lanczos, completeness, cache.

References are dense solutions (scipy.linalg.eigh) and the closed-form spectrum of a fixed-free
spring-mass chain, omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1))).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from turnout import cache
from turnout.analysis import modal
from turnout.analysis.inertia import ShiftedPencil, available_backends
from turnout.analysis.modal import (
    IncompleteSpectrumError,
    Modes,
    cached_eigenmodes_below,
    count_eigenvalues_below,
    eigenmodes_below,
    matrix_hash,
)

TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------------------------
# test problems


def chain(n: int, k: float = 1e6, m: float = 2.0, *, free_free: bool = False):
    """Spring-mass chain: fixed at the left wall, free at the right (or free at both ends)."""
    main = np.full(n, 2.0 * k)
    main[-1] = k
    if free_free:
        main[0] = k
    K = sp.diags([main, np.full(n - 1, -k), np.full(n - 1, -k)], [0, 1, -1], format="csr")
    return K, sp.identity(n, format="csr") * m


def chain_frequencies(n: int, k: float = 1e6, m: float = 2.0) -> np.ndarray:
    j = np.arange(1, n + 1)
    return 2.0 * np.sqrt(k / m) * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1))) / TWO_PI


def random_pencil(n: int = 300, seed: int = 1):
    """A sparse SPD pencil with a spread spectrum and a non-diagonal mass matrix."""
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=0.02, random_state=rng) * 3.0 + sp.identity(n)
    K = (B @ B.T + sp.diags(rng.uniform(1.0, 50.0, n))).tocsr() * 1e4
    C = sp.random(n, n, density=0.01, random_state=rng) * 0.05
    M = (C @ C.T + sp.diags(rng.uniform(0.5, 2.0, n))).tocsr()
    return K, M


def _beam(EI: float, m: float, h: float):
    k = (EI / h**3) * np.array(
        [
            [12, 6 * h, -12, 6 * h],
            [6 * h, 4 * h * h, -6 * h, 2 * h * h],
            [-12, -6 * h, 12, -6 * h],
            [6 * h, 2 * h * h, -6 * h, 4 * h * h],
        ]
    )
    mm = (m * h / 420) * np.array(
        [
            [156, 22 * h, 54, -13 * h],
            [22 * h, 4 * h * h, 13 * h, -3 * h * h],
            [54, 13 * h, 156, -22 * h],
            [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
        ]
    )
    return k, mm


def track_model(n_sleepers: int = 216, spacing: float = 0.6):
    """Two rails on pads, sleepers on ballast: the benchmark model of the modal solver.

    Rails: Euler-Bernoulli beams (E = 210 GPa, I = 30.3e-6 m^4, 60 kg/m) bending vertically and
    laterally, 0.15 m elements, free ends. Pads every 0.6 m: 120 MN/m vertical, 25 MN/m lateral.
    Sleepers: 2.6 m beams (EI = 40 GPa * 224e-6 m^4, 131 kg/m) in 21 elements with vertical
    bending and axial (lateral) dofs, on a Winkler bed of 20 MN/m/m vertical, 10 MN/m/m lateral.
    216 sleepers (129.6 m) give 21,176 dofs.
    """
    rows, cols, kv, mv = [], [], [], []

    def add(dofs, ke, me=None):
        d = np.asarray(dofs)
        rows.append(np.repeat(d, d.size))
        cols.append(np.tile(d, d.size))
        kv.append(np.ravel(ke))
        mv.append(np.zeros(ke.size) if me is None else np.ravel(me))

    h_rail = 0.15
    n_rail = round(n_sleepers * spacing / h_rail) + 1
    kr, mr = _beam(210e9 * 30.3e-6, 60.0, h_rail)
    ndof, rails = 0, []
    for _ in range(2):
        rails.append(ndof)
        for e in range(n_rail - 1):
            a, b = ndof + 4 * e, ndof + 4 * (e + 1)
            add([a, a + 1, b, b + 1], kr, mr)  # vertical: w, rotation
            add([a + 2, a + 3, b + 2, b + 3], kr, mr)  # lateral: v, rotation
        ndof += 4 * n_rail
    length, n_el = 2.6, 21
    hs = length / n_el
    ks, ms = _beam(40e9 * 224e-6, 131.0, hs)
    _, bed_v = _beam(1.0, 20e6, hs)  # consistent Winkler bed: same shape functions as mass
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    ka, ma = 40e9 * 0.0546 / hs * bar, 131.0 * hs / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    bed_l = 10e6 * hs / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    x = -length / 2 + hs * np.arange(n_el + 1)
    seats = [int(np.argmin(abs(x + 0.75))), int(np.argmin(abs(x - 0.75)))]
    step = round(spacing / h_rail)
    for s in range(n_sleepers):
        base = ndof
        ndof += 3 * (n_el + 1)
        for e in range(n_el):
            a, b = base + 3 * e, base + 3 * (e + 1)
            add([a, a + 1, b, b + 1], ks + bed_v, ms)
            add([a + 2, b + 2], ka + bed_l, ma)
        node = step // 2 + s * step
        for r in range(2):
            seat, rail = base + 3 * seats[r], rails[r] + 4 * node
            add([rail, seat], 120e6 * bar)
            add([rail + 2, seat + 2], 25e6 * bar)
    r, c = np.concatenate(rows), np.concatenate(cols)
    shape = (ndof, ndof)
    K = sp.csr_matrix((np.concatenate(kv), (r, c)), shape=shape)
    M = sp.csr_matrix((np.concatenate(mv), (r, c)), shape=shape)
    return K, M


def dense_frequencies(K, M) -> tuple[np.ndarray, np.ndarray]:
    lam, phi = sla.eigh(K.toarray(), M.toarray())
    return np.sqrt(np.maximum(lam, 0.0)) / TWO_PI, phi


def check_modes(K, M, modes: Modes, tol: float = 1e-8) -> None:
    """Mass-normalised, orthogonal, ascending, small residuals."""
    phi, lam = modes.shapes, modes.eigenvalues
    assert phi.shape == (K.shape[0], modes.n_modes)
    assert np.all(np.diff(modes.frequencies_hz) >= 0.0)
    gram = phi.T @ (M @ phi)
    assert np.max(np.abs(gram - np.eye(modes.n_modes))) < tol
    kphi = K @ phi
    res = np.linalg.norm(kphi - (M @ phi) * lam, axis=0)
    scale = np.maximum(np.linalg.norm(kphi, axis=0), 1e-300)
    assert np.max(res / scale, initial=0.0) < tol


# ---------------------------------------------------------------------------------------------
# inertia counts


@pytest.mark.parametrize("backend", available_backends())
def test_count_matches_dense_on_random_pencil(backend):
    K, M = random_pencil()
    f, _ = dense_frequencies(K, M)
    # probe between neighbouring eigenvalues, where the exact count is unambiguous
    for j in (0, 1, 17, 150, 298):
        probe = 0.5 * (f[j] + f[j + 1])
        assert count_eigenvalues_below(K, M, probe, backend=backend) == j + 1
    assert count_eigenvalues_below(K, M, 0.5 * f[0], backend=backend) == 0
    assert count_eigenvalues_below(K, M, 2.0 * f[-1], backend=backend) == K.shape[0]


@pytest.mark.parametrize("backend", available_backends())
def test_count_on_spring_chain(backend):
    n = 200
    K, M = chain(n)
    f = chain_frequencies(n)
    for probe in (1.0, 10.0, 50.0, 100.0, 150.0, 224.0):
        expected = int(np.count_nonzero(f < probe))
        assert count_eigenvalues_below(K, M, probe, backend=backend) == expected


def test_count_at_an_eigenvalue_is_strict():
    n = 50
    K, M = chain(n)
    f = chain_frequencies(n)
    # rounding may put the probe a hair above the eigenvalue; never more than one off
    assert count_eigenvalues_below(K, M, f[10]) in (10, 11)
    assert count_eigenvalues_below(K, M, 0.0) == 0


def test_count_backends_agree_on_track():
    K, M = track_model(n_sleepers=10)
    counts = {
        b: [ShiftedPencil(K, M, backend=b).count_below(x) for x in (1e5, 2e7, 1.5e8)]
        for b in available_backends()
    }
    assert len(set(map(tuple, counts.values()))) == 1


# ---------------------------------------------------------------------------------------------
# eigenmodes


def test_modes_match_dense_on_track_model():
    K, M = track_model(n_sleepers=12)
    f_ref, phi_ref = dense_frequencies(K, M)
    modes = eigenmodes_below(K, M, 2000.0, slice_size=40)
    ref = f_ref[f_ref < 2000.0]
    assert modes.n_modes == ref.size == count_eigenvalues_below(K, M, 2000.0)
    np.testing.assert_allclose(modes.frequencies_hz, ref, rtol=1e-8)
    check_modes(K, M, modes)
    # shapes equal up to sign where the eigenvalue is simple: |phi_ref^T M phi| = 1
    simple = np.ones(ref.size, dtype=bool)
    close = np.diff(ref) < 1e-6 * ref[1:]
    simple[1:] &= ~close
    simple[:-1] &= ~close
    overlap = np.abs(np.einsum("ij,ij->j", phi_ref[:, : ref.size], M @ modes.shapes))
    np.testing.assert_allclose(overlap[simple], 1.0, atol=1e-7)


def test_modes_match_dense_on_random_pencil():
    K, M = random_pencil()
    f_ref, _ = dense_frequencies(K, M)
    fmax = 0.5 * (f_ref[119] + f_ref[120])
    modes = eigenmodes_below(K, M, fmax, slice_size=25)
    np.testing.assert_allclose(modes.frequencies_hz, f_ref[:120], rtol=1e-8)
    check_modes(K, M, modes)


@pytest.mark.parametrize("backend", available_backends())
def test_fixed_free_chain_against_closed_form(backend):
    n = 400
    K, M = chain(n)
    f = chain_frequencies(n)
    fmax = 0.5 * (f[149] + f[150])
    modes = eigenmodes_below(K, M, fmax, slice_size=30, backend=backend)
    assert modes.n_modes == 150
    np.testing.assert_allclose(modes.frequencies_hz, f[:150], rtol=1e-9)
    check_modes(K, M, modes)


@pytest.mark.parametrize("detune", [0.0, 1e-9])
def test_many_slices_repeated_eigenvalues_no_duplicates(detune):
    """Two uncoupled identical chains: every eigenvalue double (or split by 1e-9 relative)."""
    n = 150
    K1, M1 = chain(n)
    K2, M2 = chain(n, k=1e6 * (1.0 + detune))
    K, M = sp.block_diag([K1, K2], format="csr"), sp.block_diag([M1, M2], format="csr")
    f = chain_frequencies(n)
    fmax = 0.5 * (f[59] + f[60])
    modes = eigenmodes_below(K, M, fmax, slice_size=7)  # ~17 slices through 60 pairs
    assert modes.n_modes == 120 == count_eigenvalues_below(K, M, fmax)
    np.testing.assert_allclose(modes.frequencies_hz, np.repeat(f[:60], 2), rtol=1e-8)
    # a mode found twice would show as an off-diagonal 1 in the Gram matrix
    check_modes(K, M, modes)


def test_semidefinite_stiffness_gives_rigid_mode():
    n = 60
    K, M = chain(n, free_free=True)
    f_ref, _ = dense_frequencies(K, M)
    modes = eigenmodes_below(K, M, 0.5 * (f_ref[9] + f_ref[10]), slice_size=4)
    assert modes.n_modes == 10
    assert modes.frequencies_hz[0] < 1e-3
    np.testing.assert_allclose(modes.frequencies_hz[1:], f_ref[1:10], rtol=1e-8)
    gram = modes.shapes.T @ (M @ modes.shapes)
    assert np.max(np.abs(gram - np.eye(10))) < 1e-8


def test_indefinite_stiffness_rejected():
    K, M = chain(20)
    with pytest.raises(ValueError, match="K"):
        eigenmodes_below(K - 1e7 * sp.identity(20), M, 100.0)


def test_nothing_below_cutoff_and_dense_input():
    K, M = chain(30)
    f = chain_frequencies(30)
    empty = eigenmodes_below(K, M, 0.5 * f[0])
    assert empty.n_modes == 0 and empty.shapes.shape == (30, 0)
    # dense arrays are accepted; a tiny problem goes to the dense solver
    modes = eigenmodes_below(K.toarray(), M.toarray(), 0.5 * (f[4] + f[5]))
    np.testing.assert_allclose(modes.frequencies_hz, f[:5], rtol=1e-9)


def test_progress_reports_up_to_total():
    K, M = chain(300)
    calls: list[tuple[int, int]] = []
    modes = eigenmodes_below(K, M, 120.0, slice_size=20, progress=lambda d, t: calls.append((d, t)))
    total = modes.n_modes
    assert calls[0] == (0, total) and calls[-1] == (total, total)
    assert all(t == total for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert len(calls) > 3


def test_below_and_helpers():
    K, M = chain(100)
    modes = eigenmodes_below(K, M, 100.0)
    low = modes.below(50.0)
    assert low.n_modes == int(np.count_nonzero(modes.frequencies_hz < 50.0))
    assert np.all(low.frequencies_hz < 50.0) and low.complete_below_hz == 50.0
    np.testing.assert_allclose(low.omega, TWO_PI * low.frequencies_hz)
    np.testing.assert_allclose(low.eigenvalues, low.omega**2)
    assert len(low) == low.n_modes and low.n_dofs == 100


def test_incomplete_spectrum_is_an_error(monkeypatch):
    """A solver that always loses a mode must end in IncompleteSpectrumError, not a short list."""
    K, M = chain(200)
    real = modal._lanczos_slice

    def lossy(*args, **kw):
        solved = real(*args, **kw)
        return None if solved is None else modal._Solved(solved.lam[1:], solved.phi[:, 1:])

    monkeypatch.setattr(modal, "_lanczos_slice", lossy)
    with pytest.raises(IncompleteSpectrumError):
        eigenmodes_below(K, M, 80.0, slice_size=10)
    assert issubclass(IncompleteSpectrumError, RuntimeError)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda K, M: eigenmodes_below(K, M, 0.0), "fmax_hz"),
        (lambda K, M: eigenmodes_below(K, M, -5.0), "fmax_hz"),
        (lambda K, M: eigenmodes_below(K, M, float("nan")), "fmax_hz"),
        (lambda K, M: eigenmodes_below(K, M, 10.0, slice_size=0), "slice_size"),
        (lambda K, M: eigenmodes_below(K[:, :-1], M, 10.0), "K"),
        (lambda K, M: eigenmodes_below(K, M[:-1, :-1], 10.0), "M"),
        (lambda K, M: count_eigenvalues_below(K, M, -1.0), "frequency_hz"),
        (lambda K, M: count_eigenvalues_below(K, M[:, :-1], 1.0), "M"),
        (lambda K, M: count_eigenvalues_below(K, M, 1.0, backend="mumps"), "backend"),
        (lambda K, M: cached_eigenmodes_below(K, M, 0.0, None), "fmax_hz"),
    ],
)
def test_invalid_input_names_the_parameter(call, name):
    K, M = chain(10)
    with pytest.raises(ValueError, match=name):
        call(K, M)


# ---------------------------------------------------------------------------------------------
# cache


def test_matrix_hash_is_stable_and_discriminating():
    K, M = chain(40)
    h = matrix_hash(K, M)
    assert h == matrix_hash(K.tocsc(), M.tocoo()) == matrix_hash(K.toarray(), M)
    assert len(h) == 64 and int(h, 16) >= 0
    K2 = K.tolil()
    K2[3, 3] *= 1.0 + 1e-12
    assert matrix_hash(K2, M) != h
    assert matrix_hash(M, K) != h
    assert matrix_hash(K) != h
    assert matrix_hash(chain(41)[0], M) != h


def test_cache_round_trip_truncation_and_keys(tmp_path, monkeypatch):
    K, M = chain(200)
    calls: list[float] = []
    real = modal.eigenmodes_below

    def counting(K, M, fmax, **kw):
        calls.append(fmax)
        return real(K, M, fmax, **kw)

    monkeypatch.setattr(modal, "eigenmodes_below", counting)
    first = cached_eigenmodes_below(K, M, 100.0, tmp_path, slice_size=20)
    assert list(tmp_path.iterdir()) == [cache.entry_path("modes", matrix_hash(K, M), tmp_path)]
    again = cached_eigenmodes_below(K, M, 100.0, tmp_path)
    assert calls == [100.0]
    np.testing.assert_array_equal(again.frequencies_hz, first.frequencies_hz)
    np.testing.assert_array_equal(again.shapes, first.shapes)
    # a lower cut-off is served from the stored result, truncated
    low = cached_eigenmodes_below(K, M, 40.0, tmp_path)
    assert calls == [100.0]
    np.testing.assert_array_equal(
        low.frequencies_hz, first.frequencies_hz[first.frequencies_hz < 40]
    )
    assert low.shapes.shape == (200, low.n_modes)
    # a higher one is computed and replaces the file
    high = cached_eigenmodes_below(K, M, 150.0, tmp_path)
    assert calls == [100.0, 150.0] and high.n_modes > first.n_modes
    cached_eigenmodes_below(K, M, 120.0, tmp_path)
    assert calls == [100.0, 150.0]
    # another matrix, another key
    cached_eigenmodes_below(K * 1.01, M, 100.0, tmp_path)
    assert len(calls) == 3 and len(list(tmp_path.glob("modes-*.entry"))) == 2
    assert not [p for p in tmp_path.iterdir() if p.suffix != ".entry"]  # no temp files left


def test_cache_default_dir_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("TURNOUT_CACHE_DIR", str(tmp_path))
    K, M = chain(30)
    cached_eigenmodes_below(K, M, 50.0, None)
    assert len(list((tmp_path / f"v{cache.CACHE_FORMAT}" / "modes").glob("*.entry"))) == 1


def test_cache_warns_about_a_corrupt_file_and_recomputes(tmp_path):
    K, M = chain(30)
    cache.entry_path("modes", matrix_hash(K, M), tmp_path).write_bytes(b"not a cache entry")
    with pytest.warns(cache.CacheWarning, match="not a turnout cache entry"):
        modes = cached_eigenmodes_below(K, M, 50.0, tmp_path)
    assert modes.n_modes == int(np.count_nonzero(chain_frequencies(30) < 50.0))
    assert cached_eigenmodes_below(K, M, 50.0, tmp_path).n_modes == modes.n_modes  # no warning


# ---------------------------------------------------------------------------------------------
# performance


@pytest.mark.slow
def test_all_modes_below_2khz_of_a_21000_dof_track():
    K, M = track_model()
    assert 20_000 <= K.shape[0] <= 22_000
    start = time.perf_counter()
    total = count_eigenvalues_below(K, M, 2000.0)
    modes = eigenmodes_below(K, M, 2000.0)
    elapsed = time.perf_counter() - start
    assert modes.n_modes == total > 3000
    assert elapsed < 300.0, f"{elapsed:.0f} s for {total} modes"
    rng = np.random.default_rng(0)
    cols = rng.choice(modes.n_modes, 200, replace=False)
    gram = modes.shapes[:, cols].T @ (M @ modes.shapes)
    assert np.max(np.abs(gram - np.eye(modes.n_modes)[cols])) < 1e-8
    print(f"\n{K.shape[0]} dofs, {total} modes below 2 kHz in {elapsed:.1f} s", file=sys.stderr)

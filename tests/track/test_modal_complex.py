"""ComplexModalSuperposition: the modal model that keeps the FE model's damping ΦᵀCΦ.

References: the direct FE receptance (complex frequency-domain solve, exact damping), the
diagonal-damping ModalSuperposition (the paper's model), the static deflection line, the model's
own analytic frequency response, and the track contract's predict/compliance identity.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from scipy.signal import argrelmax

from turnout.analysis.receptance import receptance
from turnout.analysis.static import static_deflection
from turnout.cache import CacheWarning
from turnout.design import PlainLineDesign
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import build_plain_line
from turnout.track import ContactPoints
from turnout.track.damping import ModalDampingLaw
from turnout.track.modal import ModalSuperposition
from turnout.track.modal_complex import (
    ComplexModalSuperposition,
    cached_complex_modes,
    complex_modes,
)

LOAD = np.array([[0.0, 1.0e5]])  # 100 kN vertical, z down
X = 6.3  # on the 12 m line, between sleepers


@pytest.fixture(scope="module")
def line():
    model = build_plain_line(PlainLineDesign(length=12.0))
    return model, assemble(model)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("modes")


@pytest.fixture(scope="module")
def track(line, cache):
    model, matrices = line
    return ComplexModalSuperposition(
        model, 1e-4, cutoff_hz=2000.0, matrices=matrices, cache_dir=cache
    )


def _points(model, rail="left_rail", x=X):
    return ContactPoints.single(rail, x)


def _maps(model, rails_x):
    return [point_map(model, r, x, d) for r, x in rails_x for d in ("y", "z")]


def test_all_modes_reproduce_the_direct_fe_receptance(tmp_path):
    """With every mode of a tiny model the complex-modal treatment of C is exact."""
    model = build_plain_line(PlainLineDesign(length=1.2))
    matrices = assemble(model)
    track = ComplexModalSuperposition(
        model, 1e-5, cutoff_hz=1e6, matrices=matrices, cache_dir=tmp_path
    )
    assert track.n_modes == matrices.n_dofs
    x = float(model.coords[model.rail("left_rail").nodes, 0].mean()) + 0.05
    points = ContactPoints(("left_rail", "right_rail"), np.array([x, x - 0.1]))
    f = np.array([5.0, 40.0, 150.0, 600.0, 2000.0, 8000.0])
    direct = receptance(matrices, _maps(model, [("left_rail", x), ("right_rail", x - 0.1)]), f)
    modal = track.frequency_response(points, f)
    scale = np.abs(direct.values).max(axis=(1, 2), keepdims=True)
    assert np.max(np.abs(modal - direct.values) / scale) < 1e-6


def _modal_frf_diagonal(track: ModalSuperposition, points, f):
    shape = track._shapes_at(points)[1]
    w = 2 * np.pi * f[:, None]
    w_r, z_r = track.omega, track.zeta
    return np.sum(shape**2 / (w_r**2 - w**2 + 2j * z_r * w_r * w), axis=1)


def test_low_frequency_receptance_is_much_closer_to_fe_than_the_diagonal_model(line, track, cache):
    model, matrices = line
    diagonal = ModalSuperposition(model, 1e-4, cutoff_hz=2000.0, matrices=matrices, cache_dir=cache)
    points = _points(model)
    f = np.geomspace(10.0, 500.0, 200)
    fe = receptance(matrices, [point_map(model, "left_rail", X, "z")], f).point()
    cx = track.frequency_response(points, f)[:, 1, 1]
    dg = _modal_frf_diagonal(diagonal, points, f)

    def rms(h):
        return np.sqrt(np.mean(np.log(np.abs(h) / np.abs(fe)) ** 2))

    # measured: 0.014 against 0.285 (20x)
    assert rms(cx) * 3.0 <= rms(dg), (rms(cx), rms(dg))

    def peak(h):  # the pad/sleeper resonance: the first local maximum of |H|
        return f[argrelmax(np.abs(h))[0][0]]

    assert peak(cx) == pytest.approx(peak(fe), rel=0.03)  # 264 vs 262 Hz
    assert abs(peak(dg) / peak(fe) - 1.0) > 0.05  # the diagonal law shifts it: 292 Hz


def test_contract_identity_predict_plus_compliance(line, track):
    """u after advance = predict + compliance @ F, also for two points on both rails."""
    points = ContactPoints(("left_rail", "right_rail"), np.array([5.0, 5.4]))
    forces = np.array([[2.0e4, 9.0e4], [-1.0e4, 8.0e4]])
    track.static(points, forces)
    for step in range(1, 4):
        points = ContactPoints(("left_rail", "right_rail"), np.array([5.0, 5.4]) + 0.01 * step)
        forces = forces * (1.0 + 0.1 * step)
        expected = track.predict(points).reshape(-1) + track.compliance(points) @ forces.ravel()
        track.advance(points, forces)
        actual = track.state(points).displacement.reshape(-1)
        assert np.max(np.abs(actual - expected)) <= 1e-10 * np.max(np.abs(actual))


def test_static_start_is_the_modal_static_solution(line, track):
    """z = −Λ⁻¹ b f gives q = Ω⁻² Φᵀ f, q̇ = 0: the real-mode model's static start."""
    model, _ = line
    points = _points(model)
    track.static(points, LOAD)
    f = track._shapes_at(points).T @ LOAD.ravel()
    np.testing.assert_allclose(track.q, f / track.omega**2, rtol=1e-7, atol=1e-12)
    assert np.max(np.abs(track.qd)) < 1e-8 * np.max(np.abs(track.omega * track.q))


def test_slow_moving_load_follows_the_static_deflection_line(line, track):
    model, matrices = line
    x0, speed, steps = 5.1, 2.0, 300  # 2 m/s over one sleeper span: quasi-static
    points = _points(model, x=x0)
    track.static(points, LOAD)
    xs, ws = [], []
    for i in range(1, steps + 1):
        points = _points(model, x=x0 + speed * track.dt * i)
        track.predict(points)
        track.advance(points, LOAD)
        xs.append(float(points.x[0]))
        ws.append(track.state(points).displacement[0, 1])
    static = [
        static_deflection(model, matrices, "left_rail", x, force_N=1e5).displacement_m
        for x in xs[::50]
    ]
    np.testing.assert_allclose(ws[::50], static, rtol=0.02)


def test_standing_harmonic_load_reproduces_its_own_frequency_response(line, track, cache):
    model, matrices = line
    frequency_hz, per_period = 300.0, 100
    small = ComplexModalSuperposition(
        model, 1.0 / (frequency_hz * per_period), matrices=matrices, cache_dir=cache
    )
    points = _points(model)
    omega = 2 * np.pi * frequency_hz
    small.static(points, np.zeros((1, 2)))
    t, w = [], []
    for i in range(1, 40 * per_period + 1):
        time = i * small.dt
        small.advance(points, np.array([[0.0, np.sin(omega * time)]]))
        t.append(time)
        w.append(small.state(points).displacement[0, 1])
    t, w = np.array(t), np.array(w)
    last = t > t[-1] - 5.0 / frequency_hz
    basis = np.column_stack([np.sin(omega * t[last]), np.cos(omega * t[last])])
    (a, b), *_ = np.linalg.lstsq(basis, w[last], rcond=None)
    expected = small.frequency_response(points, [frequency_hz])[0, 1, 1]
    assert a + 1j * b == pytest.approx(expected, rel=5e-3)


def test_all_modes_decoupled_is_the_diagonal_model(line, cache):
    """coupling_hz below the first mode: every mode keeps the damping law, in closed form."""
    model, matrices = line
    law = ModalDampingLaw(frequency_hz=(50.0, 2000.0), damping_ratio=(1.5, 0.0125))
    kw = dict(cutoff_hz=800.0, damping=law, matrices=matrices, cache_dir=cache)
    cx = ComplexModalSuperposition(model, 1e-4, coupling_hz=1.0, **kw)
    dg = ModalSuperposition(model, 1e-4, **kw)
    assert cx.n_coupled == 0
    points = _points(model)
    f = np.geomspace(10.0, 1000.0, 30)
    expected = _modal_frf_diagonal(dg, points, f)
    np.testing.assert_allclose(cx.frequency_response(points, f)[:, 1, 1], expected, rtol=1e-9)
    # and in time: both advance exactly for the same linear-in-time loads
    for track in (cx, dg):
        track.static(points, LOAD)
        for i in range(1, 20):
            track.advance(_points(model, x=X + 0.002 * i), LOAD * (1 + 0.05 * i))
    end = _points(model, x=X + 0.038)
    np.testing.assert_allclose(
        cx.state(end).displacement, dg.state(end).displacement, rtol=1e-9, atol=1e-16
    )


def test_partial_coupling_keeps_the_low_frequency_receptance(line, track, cache):
    """Coupling only the modes below 1 kHz keeps the low-frequency receptance."""
    model, matrices = line
    part = ComplexModalSuperposition(
        model, 1e-4, coupling_hz=1000.0, matrices=matrices, cache_dir=cache
    )
    assert 0 < part.n_coupled < part.n_modes
    points = _points(model)
    f = np.geomspace(20.0, 300.0, 20)
    np.testing.assert_allclose(
        part.frequency_response(points, f)[:, 1, 1],
        track.frequency_response(points, f)[:, 1, 1],
        rtol=0.03,
    )


def test_decomposition_cache_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    omega = np.sort(rng.uniform(100.0, 1000.0, 12))
    B = rng.normal(size=(12, 12))
    D = 20.0 * (B @ B.T) / 12
    first = cached_complex_modes(omega, D, tmp_path)
    (entry,) = tmp_path.glob("complex-modes-*.entry")
    again = cached_complex_modes(omega, D, tmp_path)
    np.testing.assert_array_equal(first.eigenvalues, again.eigenvalues)
    np.testing.assert_array_equal(first.shapes, again.shapes)
    # a flipped bit in the shapes is found by the checksum, warned about and decomposed again
    garbled = bytearray(entry.read_bytes())
    garbled[-100] ^= 0x04
    entry.write_bytes(bytes(garbled))
    with pytest.warns(CacheWarning, match="checksum"):
        rebuilt = cached_complex_modes(omega, D, tmp_path)
    np.testing.assert_array_equal(rebuilt.shapes, first.shapes)
    assert cached_complex_modes(omega, 1.01 * D, tmp_path) is not None  # another key
    assert len(list(tmp_path.glob("complex-modes-*.entry"))) == 2
    # the partial fractions are the inverse of the modal dynamic stiffness
    w = np.array([50.0, 700.0])
    H = complex_modes(omega, D).frequency_response(w)
    for i, wi in enumerate(w):
        Z = np.diag(omega**2 - wi**2) + 1j * wi * D
        np.testing.assert_allclose(H[i] @ Z, np.eye(12), atol=1e-9)


@pytest.mark.parametrize("n", [3, 8])
def test_repeated_eigenvalues_of_a_symmetric_track_are_separated(n):
    """Two identical, uncoupled halves (the plain line's two rails): every eigenvalue twice.
    LAPACK returns any basis of each repeated eigenvalue's plane, and the partial fractions
    failed by 24–51 % ("nearly defective": ``modal-complex`` at modal_cutoff_hz = 300 on the
    90 m plain line, issue 14 item 13); separated, they are the inverse dynamic stiffness."""
    from turnout.track.modal_complex import IDENTITY_TOL

    rng = np.random.default_rng(1)
    w = 2.0 * np.pi * np.sort(rng.uniform(50.0, 300.0, n))
    B = rng.normal(size=(n, n))
    half = 20.0 * (B @ B.T) + np.diag(0.6 * w)
    omega = np.repeat(w, 2)
    D = np.zeros((2 * n, 2 * n))
    D[0::2, 0::2] = D[1::2, 1::2] = half
    modes = complex_modes(omega, D)
    assert modes.weights.sum() == 4 * n
    for wi in (0.5 * w[0], w[-1]):
        Z = np.diag(omega**2 - wi**2) + 1j * wi * D
        H = modes.frequency_response(np.array([wi]))[0]
        assert np.max(np.abs(H @ Z - np.eye(2 * n))) < 100 * IDENTITY_TOL


def test_a_critically_damped_mode_is_explained():
    """ζ = 1 exactly: one eigenvector for a double eigenvalue; the error names the mode's
    frequency and what to do (couple fewer modes, another cut-off)."""
    from turnout.track.modal_complex import DefectiveModesError

    w = 2.0 * np.pi * 100.0
    with pytest.raises(DefectiveModesError, match=r"100\.0 Hz.*coupling_hz.*modal_cutoff_hz"):
        complex_modes(np.array([w, 3.0 * w]), np.diag([2.0 * w, 3.0 * w]))


def test_the_decomposition_lets_other_threads_run():
    """A Dask worker answers the scheduler's heartbeats from another thread while the
    decomposition runs (minutes on the turnout): the dense eig must release the GIL, as
    numpy's does and scipy's does not (its gaps were the whole call). 600 states (~0.5 s)."""
    rng = np.random.default_rng(2)
    omega = np.sort(rng.uniform(100.0, 10000.0, 300))
    B = rng.normal(size=(300, 300))
    D = 20.0 * (B @ B.T) / 300
    done = threading.Event()
    took: list[float] = []

    def decompose() -> None:
        start = time.perf_counter()
        complex_modes(omega, D)
        took.append(time.perf_counter() - start)
        done.set()

    worker = threading.Thread(target=decompose)
    last, longest = time.perf_counter(), 0.0
    worker.start()
    while not done.is_set():
        time.sleep(0.005)
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    worker.join()
    assert took[0] > 0.1  # long enough for a hold to show
    assert longest < 0.25 * took[0], (longest, took[0])

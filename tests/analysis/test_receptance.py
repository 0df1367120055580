"""Receptance of the plain line: limits, reciprocity, passivity and the pinned-pinned resonance.

The code solves (K − ω²M + iωC) u = f, i.e. the e^{+iωt} convention: a dissipative system then
has Im(u/f) ≤ 0 at every frequency, and the mean power a harmonic force F puts in,
½ Re(conj(F)·iω u) = −½ ω Im(Fᴴ H F), is non-negative for every F.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from turnout.analysis.receptance import MAX_FREQUENCIES, frequency_grid, receptance
from turnout.analysis.static import static_deflection
from turnout.design import Ballast, PlainLineDesign, RailPad
from turnout.design.sections import rail_60e1, sleeper_concrete
from turnout.errors import InputError
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import build_plain_line

LENGTH = 30.0  # β ≈ 1.1 /m: 15 m from either end is e^-16 of the point response
ON_SLEEPER = 14.7  # sleepers at 0.3 + 0.6 k
MID_SPAN = 15.0
SPAN = 0.6


@pytest.fixture(scope="module")
def track():
    model = build_plain_line(PlainLineDesign(length=LENGTH))
    return model, assemble(model)


def points(model, spec):
    return [point_map(model, rail, x, d) for rail, x, d in spec]


def pinned_pinned_timoshenko(span: float) -> float:
    """First pinned-pinned frequency of a simply supported Timoshenko beam (rotary inertia and
    shear, κ from the section) [Hz]: the lower root of
    (ρI ρ/κG) ω⁴ − (ρA + k²ρI + k² EI ρ/κG) ω² + EI k⁴ = 0, k = π / span."""
    rail = rail_60e1()
    rho, area, inertia = rail.density, rail.area, rail.second_moment_horizontal_axis
    e, kg = rail.youngs_modulus, rail.shear_factor * rail.shear_modulus
    k = math.pi / span
    a = rho * inertia * rho / kg
    b = rho * area + k * k * rho * inertia + k * k * e * inertia * rho / kg
    c = e * inertia * k**4
    omega2 = (b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return math.sqrt(omega2) / (2 * math.pi)


def test_closed_form_pinned_pinned_frequency():
    # 60E1, κ = 1: 1215 Hz with shear and rotary inertia (Euler-Bernoulli: 1421 Hz)
    assert pinned_pinned_timoshenko(SPAN) == pytest.approx(1215.0, abs=0.5)


def test_low_frequency_limit_is_the_static_compliance(track):
    model, S = track
    spec = [
        ("right_rail", ON_SLEEPER, "z"),
        ("right_rail", MID_SPAN, "z"),
        ("left_rail", 15.3, "y"),
    ]
    h = receptance(S, points(model, spec), [0.1]).values[0]
    for i, (rail, x, direction) in enumerate(spec):
        static = static_deflection(model, S, rail, x, direction=direction)
        ratio = h[i, i] * static.stiffness_N_per_m
        # the heavy ballast damping leaves a phase ωc/k ≈ 0.4 % rad at 0.1 Hz (measured
        # −0.22°); the magnitude moves only at second order and inertia by ω²m/k ~ 1e-7
        assert abs(ratio) == pytest.approx(1.0, abs=1e-3)
        assert -1.0 < np.degrees(np.angle(ratio)) < 0.0


def test_transfer_receptances_are_reciprocal(track):
    model, S = track
    spec = [
        ("right_rail", ON_SLEEPER, "z"),
        ("right_rail", 15.43, "z"),
        ("left_rail", 15.0, "z"),
        ("left_rail", 14.1, "y"),
        ("right_rail", 16.07, "y"),
    ]
    f = frequency_grid(5.0, 3000.0, 9)
    h = receptance(S, points(model, spec), f).values
    # complex symmetric K − ω²M + iωC and the same weights to load and read: round-off only
    np.testing.assert_allclose(h, h.transpose(0, 2, 1), rtol=1e-9, atol=1e-9 * np.abs(h).max())


def test_passivity(track):
    model, S = track
    spec = [
        ("right_rail", ON_SLEEPER, "z"),
        ("right_rail", MID_SPAN, "z"),
        ("left_rail", 15.1, "z"),
        ("right_rail", 15.1, "y"),
    ]
    f = frequency_grid(1.0, 3000.0, 40)
    h = receptance(S, points(model, spec), f).values
    # e^{iωt} convention: Im(H_ii) ≤ 0 at every frequency (strictly: every point is damped)
    assert np.all(h.diagonal(axis1=1, axis2=2).imag < 0)
    # and the input power −½ ω Im(Fᴴ H F) ≥ 0 for any complex F: Im(H) (real symmetric,
    # since H is complex symmetric) is negative semi-definite
    for i in range(f.size):
        eig = np.linalg.eigvalsh(h[i].imag)
        assert eig.max() <= 1e-9 * np.abs(eig).max()
    rng = np.random.default_rng(0)
    forces = rng.standard_normal((20, 4)) + 1j * rng.standard_normal((20, 4))
    power = (
        -0.5 * (2 * np.pi * f)[:, None] * np.einsum("pi,fij,pj->fp", forces.conj(), h, forces).imag
    )
    assert np.all(power > 0)


def peak(f: np.ndarray, a: np.ndarray, kind: str) -> float:
    """Frequency of the interior maximum (or minimum) of a, refined by a parabola in log a."""
    y = np.log(a) if kind == "max" else -np.log(a)
    i = int(np.argmax(y))
    assert 0 < i < f.size - 1, "extremum at the edge of the band"
    d = f[1] - f[0]
    offset = 0.5 * (y[i - 1] - y[i + 1]) / (y[i - 1] - 2 * y[i] + y[i + 1])
    return float(f[i] + offset * d)


def test_pinned_pinned_resonance(track):
    """Mid-span: a sharp receptance peak; above a sleeper: an anti-resonance (a dip).

    Thompson, Railway Noise and Vibration (2009) §3.3; Knothe & Grassie (1993). Not the other
    way round: a force above the sleeper acts at a node of the mode and cannot excite it."""
    model, S = track
    spec = [("right_rail", ON_SLEEPER, "z"), ("right_rail", MID_SPAN, "z")]
    coarse = np.arange(800.0, 1500.1, 10.0)
    h = np.abs(receptance(S, points(model, spec), coarse).values)
    f_mid = coarse[np.argmax(h[:, 1, 1])]
    f_sleeper = coarse[np.argmin(h[:, 0, 0])]
    assert 1100 < f_mid < 1300
    fine = np.arange(f_mid - 30.0, f_mid + 30.1, 1.0)
    hf = np.abs(receptance(S, points(model, spec), fine).values)
    f_pp = peak(fine, hf[:, 1, 1], "max")
    reference = pinned_pinned_timoshenko(SPAN)
    # The rail pads do not deform in this mode (nodes at the seats); their 100 kNm/rad
    # rotational stiffness resists the rotation there (Rayleigh estimate +0.1 %) and the
    # consistent mass of 4 exact Timoshenko elements per span errs by < 0.5 %: measured
    # 1215.1 Hz, +0.005 %. 1 % still separates it from b31 (1273 Hz, +4.8 %) and from
    # Euler-Bernoulli with rotary inertia (1341 Hz, +10 %).
    assert f_pp == pytest.approx(reference, rel=0.01)
    # a sharp peak: the mode barely moves the damped pads, so the mid-span receptance is many
    # times the receptance above the sleeper there (measured ×8.2)
    i = int(np.argmax(hf[:, 1, 1]))
    assert hf[i, 1, 1] > 4 * hf[i, 0, 0]
    # above the sleeper the dip sits a little above (measured 1254.6 Hz, +3.3 %)
    assert f_sleeper == pytest.approx(reference, rel=0.08)
    fine_s = np.arange(f_sleeper - 30.0, f_sleeper + 30.1, 1.0)
    hs = np.abs(receptance(S, points(model, spec), fine_s).values)
    f_dip = peak(fine_s, hs[:, 0, 0], "min")
    assert reference < f_dip < 1.08 * reference
    # a true local extremum each: the band edges are higher (dip) / lower (peak)
    assert hf[0, 1, 1] < hf[i, 1, 1] > hf[-1, 1, 1]


def rigid_design(length: float) -> PlainLineDesign:
    """Rails and sleepers E × 1e5 and (numerically) no damping."""
    tiny = 1e-9
    return PlainLineDesign(
        length=length,
        rail=dataclasses.replace(rail_60e1(), youngs_modulus=210e9 * 1e5),
        sleeper=dataclasses.replace(sleeper_concrete(), youngs_modulus=40e9 * 1e5),
        rail_pad=RailPad(damping_vertical=tiny, damping_lateral=tiny, damping_rotational=tiny),
        ballast=Ballast(damping_vertical=tiny, damping_lateral=tiny),
    )


def test_rigid_undamped_track_is_a_two_mass_oscillator():
    """Rigid rails on pads on rigid sleepers on ballast, both rails loaded at mid-length: by
    symmetry only the vertical translation of the rails (mass m_r) and of the sleepers (m_s)
    remain, K = [[k_p, −k_p], [−k_p, k_p + k_b]] with all pads and all ballast in parallel."""
    design = rigid_design(1.2)
    model = build_plain_line(design)
    S = assemble(model)
    n = design.n_sleepers
    m_r = 2 * 60.0 * n * design.sleeper_spacing
    m_s = n * 131.0 * design.sleeper_length
    k_p = 2 * n * 120e6
    k_b = n * 20e6 * design.sleeper_length
    K2 = np.array([[k_p, -k_p], [-k_p, k_p + k_b]])
    M2 = np.diag([m_r, m_s])
    f = np.array([10.0, 40.0, 55.0, 58.0, 100.0, 200.0, 310.0, 330.0, 600.0])  # 56 and 321 Hz
    spec = [("right_rail", 0.6, "z"), ("left_rail", 0.6, "z")]
    h = receptance(S, points(model, spec), f).values
    both = h[:, 0, 0] + h[:, 0, 1]  # right-rail response to 1 N on each rail
    want = np.array([np.linalg.solve(K2 - (2 * np.pi * fi) ** 2 * M2, [2.0, 0.0])[0] for fi in f])
    # beam flexibility at E × 1e5 leaves ~1e-5 (it scales as 1/E); 1e-4 holds with margin and
    # would catch a wrong mass or stiffness lumping (percent level)
    np.testing.assert_allclose(both.real, want, rtol=1e-4)
    assert np.all(np.abs(both.imag) < 1e-9 * np.abs(want))


def test_ldlt_receptance_matches_spsolve(track):
    model, S = track
    maps = points(model, [("right_rail", 14.83, "z"), ("left_rail", 16.0, "y")])
    f = np.array([3.0, 117.0, 1216.0, 2750.0])
    h = receptance(S, maps, f).values
    H = np.vstack([m.matrix(S.n_dofs).toarray() for m in maps])
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        A = (S.K - w * w * S.M + 1j * w * S.C).tocsc()
        U = spla.spsolve(A, H.T.astype(complex))
        # two direct solvers on a well-conditioned complex system: round-off only
        np.testing.assert_allclose(h[i], H @ U, rtol=1e-8, atol=1e-12 * np.abs(h[i]).max())


def test_receptance_labels_and_phase(track):
    model, S = track
    r = receptance(S, points(model, [("right_rail", MID_SPAN, "z")]), [0.5, 5000.0], labels=["a"])
    assert r.response_labels == r.load_labels == ("a",)
    assert r.point(0).shape == (2,)
    np.testing.assert_allclose(r.amplitude_m_per_N, np.abs(r.values))
    # ~0° at low frequency, towards −180° far above the track resonances
    assert -5.0 < r.phase_deg[0, 0, 0] <= 0.0
    assert r.phase_deg[1, 0, 0] < -90.0


def test_frequency_grid_and_inputs(track):
    g = frequency_grid(1.0, 1000.0, 4)
    np.testing.assert_allclose(g, [1.0, 10.0, 100.0, 1000.0], rtol=1e-12)
    np.testing.assert_allclose(frequency_grid(10.0, 20.0, 3, spacing="linear"), [10, 15, 20])
    for args, name in [((0.0, 10.0, 3), "fmin"), ((10.0, 5.0, 3), "fmax"), ((1.0, 2.0, 0), "n")]:
        with pytest.raises(InputError, match=name):
            frequency_grid(*args)
    with pytest.raises(InputError, match="spacing"):
        frequency_grid(1.0, 2.0, 3, spacing="octave")
    # 10¹² frequencies asked for 7 TiB (a MemoryError): refused with the limit (issue 14)
    with pytest.raises(InputError, match=r"n = 1000000000000 .*at most 100,000"):
        frequency_grid(1.0, 2.0, 10**12)
    assert frequency_grid(1.0, 2.0, MAX_FREQUENCIES).size == MAX_FREQUENCIES
    model, S = track
    with pytest.raises(InputError, match="frequency_hz"):
        receptance(S, points(model, [("right_rail", 15.0, "z")]), [0.0, 10.0])

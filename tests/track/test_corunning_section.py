"""The shared-sleeper co-running section: its matrices against hand calculations, its compiled
time stepping against its own closed-form receptance, its tuning against the FE model.

Independent references: the static compliance of a rigid sleeper on two supports and of
springs in series (by hand); the section's frequency response from a direct complex solve
(:func:`receptance_matrix`) for the steady harmonic response of the compiled generalised-α
step; the FE model's static compliance and receptance matrix (direct solves of the assembled
model, :func:`turnout.analysis.receptance.receptance`) for the tuning.
"""

from __future__ import annotations

import numpy as np
import pytest

from turnout.analysis.receptance import receptance
from turnout.design import PlainLineDesign
from turnout.errors import InputError
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import build_plain_line
from turnout.track import ContactPoints
from turnout.track import corunning_section as cs
from turnout.track.corunning_section import SectionSlots, receptance_matrix, static_compliance
from turnout.track.corunning_section_tuning import SectionTable, tune_section
from turnout.track.corunning_wheelset import WheelsetCoRunning

A = 0.75  # m: support half-span


def _row(slot_y=(-A, -A + 0.1, A, A + 0.1), on=(1, 1, 1, 1)) -> np.ndarray:
    r = np.zeros(cs.N_ROW)
    for s in range(4):
        r[6 * s + cs.MASS_Y] = 30.0 + s
        r[6 * s + cs.PAD_K_Y] = 1.5e8 * (1 + 0.1 * s)
        r[6 * s + cs.PAD_C_Y] = 4e4
        r[6 * s + cs.MASS_Z] = 35.0 + s
        r[6 * s + cs.PAD_K_Z] = 2.0e8 * (1 + 0.2 * s)
        r[6 * s + cs.PAD_C_Z] = 5e4
    r[cs.SLEEPER_MASS_Y] = 180.0
    r[cs.SLEEPER_MASS_Z] = 200.0
    r[cs.SLEEPER_INERTIA] = 60.0
    r[cs.BALLAST_MASS_Y] = 250.0
    r[cs.BALLAST_K_Y], r[cs.GROUND_K_Y] = 1.2e8, 0.8e8
    r[cs.BALLAST_C_Y], r[cs.GROUND_C_Y] = 6e4, 9e4
    for side, (kb, kg) in enumerate(((1.0e8, 2.0e8), (1.4e8, 1.6e8))):
        b = cs.SIDE_Z + 5 * side
        r[b + cs.BALLAST_K_Z], r[b + cs.GROUND_K_Z] = kb, kg
        r[b + cs.BALLAST_C_Z], r[b + cs.GROUND_C_Z] = 7e4, 8e4
        r[b + cs.BALLAST_MASS_Z] = 300.0
    r[cs.SLOT_Y : cs.SLOT_Y + 4] = slot_y
    r[cs.SUPPORT_Y] = A
    r[cs.SLOT_ON : cs.SLOT_ON + 4] = on
    return r


def test_static_compliance_is_the_rigid_sleeper_on_two_supports_by_hand() -> None:
    r = _row()
    G = static_compliance(r)
    c_left = 1 / 1.0e8 + 1 / 2.0e8
    c_right = 1 / 1.4e8 + 1 / 1.6e8
    b = r[cs.SLOT_Y : cs.SLOT_Y + 4]
    w_left, w_right = (A - b) / (2 * A), (A + b) / (2 * A)
    for s in range(4):
        for t in range(4):
            # unit load at b_t: reactions w(b_t) on each support; sleeper at b_s moves by the
            # supports' displacements weighted alike
            found = c_left * w_left[s] * w_left[t] + c_right * w_right[s] * w_right[t]
            pad = 1 / r[6 * s + cs.PAD_K_Z] if s == t else 0.0
            assert G[4 + s, 4 + t] == pytest.approx(found + pad, rel=1e-10)
            lateral = 1 / 1.2e8 + 1 / 0.8e8 + (1 / r[6 * s + cs.PAD_K_Y] if s == t else 0.0)
            assert G[s, t] == pytest.approx(lateral, rel=1e-10)
            assert G[s, 4 + t] == pytest.approx(0.0, abs=1e-22)  # y and z uncoupled


def test_an_off_slot_is_decoupled_and_carries_nothing() -> None:
    G = static_compliance(_row(on=(1, 0, 1, 1)))
    assert G[1, 1] == pytest.approx(1.0) and G[5, 5] == pytest.approx(1.0)  # unit spring
    assert np.all(G[[1, 5]][:, [0, 2, 3, 4, 6, 7]] == 0.0)
    assert cs.n_dofs_of(_row(on=(1, 0, 1, 0))) == 10  # two rails: 4 + 6


def test_receptance_tends_to_the_static_compliance() -> None:
    r = _row()
    H = receptance_matrix(r, np.array([2 * np.pi * 1e-3]))[0]
    np.testing.assert_allclose(H.real, static_compliance(r), rtol=1e-6, atol=1e-16)
    above = receptance_matrix(r, 2 * np.pi * np.array([30.0, 300.0]))
    assert np.all(np.diagonal(above, axis1=1, axis2=2).imag <= 0)  # dissipative, e^{+iωt}


def _slots(x: np.ndarray, body: np.ndarray, lateral: np.ndarray) -> SectionSlots:
    return SectionSlots(
        x, np.column_stack([x, x]), body, lateral, ("left_rail", "right_rail"), A, "through"
    )


def _table(rows: np.ndarray, x: np.ndarray) -> SectionTable:
    body = np.tile([0, -1, 1, -1], (x.size, 1))
    lateral = np.tile([-A, -A, A, A], (x.size, 1)).astype(float)
    f = np.array([10.0])
    zeros = np.zeros((x.size, 2, 4, 4, 1), dtype=complex)
    return SectionTable(_slots(x, body, lateral), rows, f, zeros.real[..., 0], zeros, "plain")


def test_compiled_step_reaches_the_harmonic_response_of_the_closed_form_receptance() -> None:
    """A harmonic force on one slot of a standing section: after the transient, the steady
    amplitude of every slot's rail is |H(ω)| of the direct complex solve (Newmark's period
    error at 200 steps per period: ~(ωΔt)²/12 = 0.01 %)."""
    x = np.array([0.0, 10.0])
    row = _row(on=(1, 1, 1, 1))
    track = WheelsetCoRunning(None, 1e-5, table=_table(np.stack([row, row]), x))
    points = ContactPoints(("left_rail",) * 2 + ("right_rail",) * 2, np.full(4, 5.0))
    track.static(points, np.zeros((4, 2)))
    f_hz, dt = 500.0, 1e-5
    n = round(0.15 / dt)
    z = np.empty((n, 4))
    for i in range(n):
        F = np.zeros((4, 2))
        F[1, 1] = 1e4 * np.sin(2 * np.pi * f_hz * (i + 1) * dt)
        track.advance(points, F)
        z[i] = track.state(points).displacement[:, 1]
    H = receptance_matrix(row, np.array([2 * np.pi * f_hz]))[0]
    m = int(10 / f_hz / dt)  # the last ten periods, by least squares on sin and cos
    t = (np.arange(n - m, n) + 1) * dt
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * t), np.cos(2 * np.pi * f_hz * t)])
    coef = np.linalg.lstsq(basis, z[-m:], rcond=None)[0]
    np.testing.assert_allclose(np.hypot(*coef), 1e4 * np.abs(H[4:, 5]), rtol=2e-3)


def test_compliance_is_what_advance_does_with_a_force() -> None:
    x = np.array([0.0, 10.0])
    row = _row()
    track = WheelsetCoRunning(None, 1e-5, table=_table(np.stack([row, row]), x))
    points = ContactPoints(("left_rail",) * 2 + ("right_rail",) * 2, np.full(4, 5.0))
    F0 = np.array([[1e3, 5e4], [0, 0], [2e3, 6e4], [0, 0]])
    track.static(points, F0)
    free = track.predict(points)
    C = track.compliance(points)
    dF = np.array([[3e2, 1e3], [1e2, -2e3], [0, 4e3], [5e2, 0]])
    track.advance(points, F0 + dF)
    done = track.state(points).displacement.ravel()
    expected = free.ravel() + C @ (F0 + dF).ravel()
    np.testing.assert_allclose(done, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(C, C.T, rtol=1e-9, atol=1e-25)
    assert C[1, 3] > 0 and C[1, 5] != 0  # full within the wheelset: the sleeper is shared


def test_an_off_slot_reports_its_wheels_other_rail() -> None:
    x = np.array([0.0, 10.0])
    row = _row(on=(1, 0, 1, 0))
    track = WheelsetCoRunning(None, 1e-5, table=_table(np.stack([row, row]), x))
    points = ContactPoints(("left_rail",) * 2 + ("right_rail",) * 2, np.full(4, 5.0))
    track.static(points, np.array([[0, 5e4], [0, 0], [0, 6e4], [0, 0]], dtype=float))
    u = track.state(points).displacement
    np.testing.assert_array_equal(u[1], u[0])
    np.testing.assert_array_equal(u[3], u[2])
    assert track.dofs(4).text() == "10 per wheelset (40 in all)"


def test_points_come_four_per_wheelset() -> None:
    x = np.array([0.0, 10.0])
    row = _row()
    track = WheelsetCoRunning(None, 1e-5, table=_table(np.stack([row, row]), x))
    with pytest.raises(InputError, match="multiple of 4"):
        track.static(ContactPoints(("left_rail",) * 3, np.full(3, 5.0)), np.zeros((3, 2)))


@pytest.fixture(scope="module")
def plain() -> tuple:
    model = build_plain_line(PlainLineDesign(length=24.0))
    x = np.round(np.arange(10.5, 12.6, 0.3), 6)
    body = np.tile([0, -1, 1, -1], (x.size, 1))
    lateral = np.tile([-A, -A, A, A], (x.size, 1)).astype(float)
    slots = SectionSlots(
        x, np.column_stack([x, x]), body, lateral, ("left_rail", "right_rail"), A, "through"
    )
    return model, slots, tune_section(model, slots, n_frequencies=30)


def test_tuning_holds_the_fe_static_compliance_exactly_and_the_fe_matrix_is_right(plain) -> None:
    model, slots, table = plain
    error = table.error()
    assert np.nanmax(np.abs(error.static_error)) < 1e-9
    # the FE targets against a direct FE receptance (another solver path)
    i = 3
    maps = [
        point_map(model, name, slots.x[i], d) for d in "yz" for name in ("left_rail", "right_rail")
    ]
    f = table.frequency_hz[[0, 15, 29]]
    direct = receptance(assemble(model), maps, f).values  # (f, 4, 4): yL, yR, zL, zR
    np.testing.assert_allclose(
        table.fe_receptance[i, 0][[0, 2]][:, [0, 2]][..., [0, 15, 29]],
        np.moveaxis(direct[:, :2, :2], 0, -1),
        rtol=1e-8,
    )
    np.testing.assert_allclose(
        table.fe_receptance[i, 1][[0, 2]][:, [0, 2]][..., [0, 15, 29]],
        np.moveaxis(direct[:, 2:, 2:], 0, -1),
        rtol=1e-8,
    )


def test_tuning_fits_the_point_and_transfer_terms(plain) -> None:
    """Regression guard (bounds a little above what the fit gives on this plain line, not an
    independent check), over the default band 20 Hz – 2 kHz, the pinned-pinned resonance
    (~1.2 kHz) included, which a lumped model cannot have, and the band above 700 Hz weighted
    four times (it sets the crossing impact): vertical point terms within 1.8 dB RMS, lateral
    within 3 dB (one lateral sleeper body for both rails: the lumped section cannot follow the
    FE rail's lateral bending waves as well); vertical transfer terms within 10 % of the point
    receptance RMS, lateral within 45 % (the shared sleeper couples the rails laterally a
    little less than the FE model at 20 Hz and more above 100 Hz)."""
    _, _, table = plain
    error = table.error()
    assert np.nanmax(error.point_rms_db[:, 1]) < 1.8
    assert np.nanmax(error.point_rms_db[:, 0]) < 3.0
    assert np.nanmax(error.transfer_rms[:, 1]) < 0.10
    assert np.nanmax(error.transfer_rms[:, 0]) < 0.45
    assert np.all(table.rows[:, cs.SLOT_ON + np.array([1, 3])] == 0)  # never filled: off


def test_the_papers_zone_variant_is_constant_per_zone_and_keeps_the_static_stiffness() -> None:
    """``zones``: one parameter set per zone (UoB in Simpack), each fitted to its zone's mean
    FE matrix with the zone's mean static compliance held: constant within a zone, different
    across the break, and the static point compliance of the zone's mean within 1e-9."""
    model = build_plain_line(PlainLineDesign(length=24.0))
    x = np.round(np.arange(10.5, 13.2, 0.3), 6)
    body = np.tile([0, -1, 1, -1], (x.size, 1))
    lateral = np.tile([-A, -A, A, A], (x.size, 1)).astype(float)
    slots = SectionSlots(
        x, np.column_stack([x, x]), body, lateral, ("left_rail", "right_rail"), A, "through",
        zones=(11.85,),
    )  # fmt: skip
    table = tune_section(model, slots, n_frequencies=20, zones=True)
    first, second = x < 11.85, x >= 11.85
    for zone in (first, second):
        np.testing.assert_array_equal(
            table.rows[zone], np.broadcast_to(table.rows[zone][0], table.rows[zone].shape)
        )
        G = static_compliance(table.rows[zone][0])
        mean = table.fe_static[zone].mean(axis=0)
        np.testing.assert_allclose(G[4, 4], mean[1, 0, 0], rtol=1e-9)
        np.testing.assert_allclose(G[0, 0], mean[0, 0, 0], rtol=1e-9)
    assert not np.array_equal(table.rows[first][0], table.rows[second][0])
    assert table.options["zones"] == 1.0

"""The static correction of modal truncation and the tuned modal damping law.

References, all independent of the modal code: the direct FE receptance (complex solve of
K − ω²M + iωC), the FE static deflection K⁻¹ f (which the corrected modal model must reproduce
exactly at ω = 0, the defining property of the mode-acceleration correction), and a direct
solve of the residual h K⁻¹ hᵀ − Σ φφᵀ/ω² against what the compiled step assembles from its
pool of K⁻¹ columns.
"""

from __future__ import annotations

import numpy as np
import pytest

from turnout.analysis.points import reference_points
from turnout.analysis.receptance import frequency_grid, receptance
from turnout.api.study import plan
from turnout.design import PlainLineDesign
from turnout.errors import InputError
from turnout.fe.assembly import assemble
from turnout.fe.solvers import factorize_spd
from turnout.model import build_plain_line
from turnout.track import ContactPoints
from turnout.track.loads import interpolation_matrix
from turnout.track.modal import ModalSuperposition
from turnout.track.modal_complex import ComplexModalSuperposition
from turnout.track.options import ModalComplexOptions, ModalOptions

CUTOFF_HZ = 2000.0


@pytest.fixture(scope="module")
def line(tmp_path_factory):
    model = build_plain_line(PlainLineDesign(length=12.0))
    return model, assemble(model), tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def reference(line):
    """The model's two reference points and the FE point receptances over 20 Hz–1 kHz."""
    model, matrices, _ = line
    points = list(reference_points(model, "z").values())
    f = frequency_grid(20.0, 1000.0, 30)
    fe = np.diagonal(receptance(matrices, [p.mapping(model) for p in points], f).values, 0, 1, 2)
    contact = ContactPoints(tuple(p.rail for p in points), np.array([p.x_m for p in points]))
    return contact, f, fe


def _build(line, cls, corrected, **kw):
    model, matrices, cache = line
    return cls(
        model, 1e-5, cutoff_hz=CUTOFF_HZ, static_correction=corrected, matrices=matrices,
        cache_dir=cache, **kw,
    )  # fmt: skip


def _point_error(track, reference):
    contact, f, fe = reference
    full = track.frequency_response(contact, f)
    modal = np.stack([full[:, 1, 1], full[:, 3, 3]], axis=1)
    return float(np.max(np.abs(np.abs(modal) / np.abs(fe) - 1.0)))


def test_the_correction_brings_complex_modes_to_the_fe_receptance(line, reference):
    """modal-complex at a 2 kHz cut-off, 20 Hz–1 kHz, both reference points, against the
    direct FE receptance. Independent check: the correction divides the error by more than 5.
    Regression guard: 4.0 % was printed with it on this grid; the issue's 2 % target is
    *not* reached on this 12 m line by the quasi-static correction alone (the remaining error
    sits at 700 Hz–1 kHz, where the truncated modes are no longer quasi-static)."""
    without = _point_error(_build(line, ComplexModalSuperposition, False), reference)
    with_it = _point_error(_build(line, ComplexModalSuperposition, True), reference)
    assert with_it < without / 5.0
    assert with_it < 0.05


@pytest.mark.parametrize("cls", [ModalSuperposition, ComplexModalSuperposition])
def test_the_compiled_step_adds_the_directly_solved_residual(line, cls):
    """The one-step compliance with the correction minus without it is h K⁻¹ hᵀ − Σ φφᵀ/ω²
    between the points, assembled by the kernel from its pool of K⁻¹ columns (direct solve
    as reference; two points on two rails, one between nodes)."""
    points = ContactPoints(("left_rail", "right_rail"), np.array([5.73, 6.0]))
    corrected, plain = _build(line, cls, True), _build(line, cls, False)
    added = corrected.compliance(points) - plain.compliance(points)
    direct = corrected.residual_at(points)
    assert np.abs(direct).max() > 1e-3 * np.abs(plain.compliance(points)).max()
    np.testing.assert_allclose(added, direct, rtol=0, atol=1e-6 * np.abs(direct).max())


@pytest.mark.parametrize("cls", [ModalSuperposition, ComplexModalSuperposition])
def test_corrected_static_deflection_and_steps_under_a_constant_load_are_fe_static(line, cls):
    """At ω = 0 the corrected modal model is the FE model: static() gives K⁻¹ f at the point
    (independent: the FE static solve), and steps under the same constant load keep it (the
    residual's part of the step)."""
    model, matrices, _ = line
    points = ContactPoints.single("left_rail", 6.3)
    F = np.array([[0.0, 1.0e5]])
    H = interpolation_matrix(model, points)
    exact = H @ factorize_spd(matrices.K).solve(H.T.toarray() @ F.ravel())
    track = _build(line, cls, True)
    track.static(points, F)
    np.testing.assert_allclose(
        track.state(points).displacement.ravel(), exact, rtol=1e-6, atol=1e-12
    )
    for _ in range(5):
        u = track.predict(points).ravel() + track.compliance(points) @ F.ravel()
        track.advance(points, F)
    np.testing.assert_allclose(u, exact, rtol=1e-4, atol=1e-12)
    uncorrected = _build(line, cls, False)
    uncorrected.static(points, F)
    assert abs(uncorrected.state(points).displacement[0, 1] / exact[1] - 1.0) > 1e-3


def test_the_tuned_law_follows_fe_better_than_the_papers(line, reference):
    """Real modes with the law tuned to this model's FE receptance against the paper's
    Figure 4 law (independent reference: the direct FE receptance at the reference points).
    Printed: 26 %/30 % (tuned) against 48 % (paper) over 20 Hz–1 kHz."""
    tuned = _build(line, ModalSuperposition, False, damping="tuned")
    paper = _build(line, ModalSuperposition, False, damping="paper")
    assert _point_error(tuned, reference) < 0.75 * _point_error(paper, reference)
    again = _build(line, ModalSuperposition, False, damping="tuned")  # from the cache
    assert again.damping == tuned.damping


def test_options_name_the_bad_value():
    assert ModalOptions().kwargs()["damping"] == "paper"  # the better P1 (options.py)
    assert ModalOptions(damping_law="paper").kwargs()["static_correction"] is False
    assert ModalComplexOptions(static_correction=True).kwargs()["static_correction"] is True
    table = ModalOptions(damping_law="table", damping_ratio=(1.0, 0.02))
    assert table.damping.damping_ratio == (1.0, 0.02)  # type: ignore[union-attr]
    for bad, name in (
        ({"static_correction": "yes"}, "static_correction"),
        ({"damping_law": "chalmers"}, "damping_law"),
        ({"damping_ratio": (1.0, 0.02)}, "damping_law"),
        ({"damping_law": "table"}, "damping_law"),
    ):
        with pytest.raises(InputError) as error:
            ModalOptions.from_dict(bad)
        assert error.value.parameter == name


def test_the_cut_off_study_runs_with_and_without_the_correction(tmp_path):
    tasks = plan(["through"], [], [500.0, 2000.0], tmp_path, quick=True,
                 corrections=(False, True))  # fmt: skip
    assert [t.label for t in tasks] == [
        "through-modal-cutoff-500Hz", "through-modal-cutoff-2000Hz",
        "through-modal-cutoff-500Hz-corrected", "through-modal-cutoff-2000Hz-corrected",
    ]  # fmt: skip
    assert [t.case.options.static_correction for t in tasks] == [False, False, True, True]
    with pytest.raises(InputError):
        plan(["through"], [], [500.0], tmp_path, quick=True, corrections=("yes",))  # type: ignore[list-item]

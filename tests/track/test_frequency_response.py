"""Each formulation's own frequency response, and `turnout receptance --formulation`."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

import turnout
from turnout.analysis.receptance import receptance
from turnout.cli import app
from turnout.design import PlainLineDesign
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import build_plain_line
from turnout.track import ContactPoints, FEDirect


def test_fe_frequency_response_is_the_direct_receptance():
    model = build_plain_line(PlainLineDesign(length=12.0))
    matrices = assemble(model)
    points = ContactPoints(("left_rail", "right_rail"), np.array([5.7, 6.0]))
    f = np.array([30.0, 250.0, 1100.0])
    full = FEDirect(model, 1e-5, matrices=matrices).frequency_response(points, f)
    maps = [
        point_map(model, rail, x, d)
        for rail, x in zip(points.rails, points.x, strict=True)
        for d in ("y", "z")
    ]
    direct = receptance(matrices, maps, f).values
    np.testing.assert_allclose(full, direct, rtol=1e-10, atol=1e-22)


def amplitude(formulation: str, out, **options: object) -> np.ndarray:
    if options:  # the CLI's receptance takes no formulation options: the API does
        done = turnout.analyse_receptance(
            overrides={"length": 12.0}, at="left_rail:5.7", n=5, fmin_hz=20.0, fmax_hz=1000.0,
            formulation=formulation, options=options, out=out,
        )  # fmt: skip
        return np.abs(done.receptance.point(0))
    result = CliRunner().invoke(
        app,
        [
            "receptance", "--set", "length=12", "--at", "left_rail:5.7", "--n", "5",
            "--fmin", "20", "--fmax", "1000", "--formulation", formulation, "--json",
            "--out", str(out),
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return np.array(json.loads(result.stdout)["amplitude_m_per_N"])


def test_the_papers_modal_peak_shift_and_its_cure(tmp_path):
    """Real modes with the Figure 4 damping law miss the FE receptance at low frequency (the
    paper's Figures 5–6 observation); complex modes with the FE damping and the tuned
    co-running track follow it."""
    fe = amplitude("fe", tmp_path)
    assert np.max(np.abs(amplitude("modal-complex", tmp_path) / fe - 1.0)) < 0.25
    assert np.max(np.abs(amplitude("corunning", tmp_path) / fe - 1.0)) < 0.5
    modal = amplitude("modal", tmp_path, damping_law="paper")
    assert abs(modal[0] / fe[0] - 1.0) > 0.15  # 20 Hz: the peak shift


def test_unknown_formulation_is_a_clear_error():
    result = CliRunner().invoke(
        app, ["receptance", "--set", "length=12", "--at", "left_rail:5.7", "--formulation", "x"]
    )
    assert result.exit_code == 2
    assert "--formulation" in result.stderr


def test_compare_receptance_writes_the_papers_figures(tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "compare-receptance", "--model", "plain-line", "--set", "length=12",
            "--node", "11000020", "--n", "30", "--cutoffs", "250,2000", "--json",
            "--out", str(tmp_path),
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    errors = data["rms_amplitude_difference_to_fe_dB"]["11000020"]
    assert errors["fe"] == 0.0
    assert errors["modal-complex"] < errors["modal"]  # the FE damping cures the peak shift
    assert len(data["files"]) == 3 and all(p.endswith(".png") for p in data["files"])

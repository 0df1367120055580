"""``turnout.contact_patch`` / ``turnout contact-patch``: the patch as numbers and a figure,
checked against the direct Kik–Piotrowski evaluation and Hertz at the same load."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import turnout
from turnout.cli import app
from turnout.errors import InputError


def test_the_centred_tread_patch_is_one_merged_patch_wider_than_hertz(tmp_path) -> None:
    done = turnout.contact_patch(0.0, 54.55, out=tmp_path)
    (patch,) = done.kp.patches  # the two tread valleys in one patch (as in CONTACT)
    assert done.kp.load == pytest.approx(54.55e3, rel=1e-9)
    # the outline's area, integrated from the strips, is the patch's
    area = np.trapezoid(2.0 * patch.x_l, patch.y)
    assert area == pytest.approx(patch.area, rel=0.01)
    a, b, approach = done.hertz
    assert approach == pytest.approx(54.0e-6, rel=0.01)  # Hertz needs more than KP
    assert done.kp.approach < approach
    assert math.pi * a * b == pytest.approx(130.5e-6, rel=0.01)  # test_kik_piotrowski's figure
    assert patch.area > 1.15 * math.pi * a * b and patch.width > 2.0 * b
    assert done.files[0].exists() and done.files[0].suffix == ".png"
    summary = done.summary()
    assert summary["kik_piotrowski"][0]["area_mm2"] == pytest.approx(patch.area * 1e6)


def test_the_command_prints_both_models_and_refuses_a_climbing_shift(tmp_path) -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["contact-patch", "--shift-mm", "3", "--out", str(tmp_path),
                                 "--json"])  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["shift_mm"] == 3.0 and summary["kik_piotrowski"]
    bad = runner.invoke(app, ["contact-patch", "--shift-mm", "40", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "--shift-mm" in bad.output and "Traceback" not in bad.output
    with pytest.raises(InputError, match="load_kN"):
        turnout.contact_patch(0.0, -1.0, out=tmp_path)

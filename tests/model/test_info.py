"""A model's key figures (turnout.model_info) and `turnout model info` printing them."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import turnout
from turnout.cli import app
from turnout.errors import InputError
from turnout.model import as_model


def test_model_info_of_a_short_plain_line() -> None:
    info = turnout.model_info("plain-line", {"length": 12.0})
    assert info.model == "plain-line" and info.rails == ("left_rail", "right_rail")
    assert info.length_m == pytest.approx(12.0)
    assert info.elements["rail_pad"] == 40 and info.named_nodes == {}
    assert 0 < info.active_dofs < 6 * info.nodes
    assert turnout.model_info(turnout.load_model("plain-line", {"length": 12.0})) == info
    result = CliRunner().invoke(app, ["model", "info", "--set", "length=12", "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout) == info.as_dict()


def test_as_model_builds_or_passes_a_model_through() -> None:
    model = as_model("plain-line", {"length": 12.0})
    assert as_model(model) is model
    with pytest.raises(InputError, match="overrides"):
        as_model(model, {"length": 6.0})

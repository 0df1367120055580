"""The API's tests share the synthetic turnout runs of the report's tests, a short case and a
runner of commands on a short plain line."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "report"))

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def short_case():
    """0.2 m at 160 km/h on a 40 m plain line from static equilibrium (seconds)."""
    from turnout.simulation.case import Case

    return Case(model_set={"length": 40.0}, start_m=27.0, distance_m=0.2, every=5)


@pytest.fixture
def cli_json() -> Callable[..., dict[str, Any]]:
    """Run a ``turnout`` command on the 12 m plain line with --json: it must succeed and print
    one JSON object, returned."""
    from typer.testing import CliRunner

    from turnout.cli import app

    def run(*args: str) -> dict[str, Any]:
        result = CliRunner().invoke(app, [*args, "--set", "length=12", "--json"])
        assert result.exit_code == 0, result.output
        data = json.loads(result.stdout)
        assert isinstance(data, dict)
        return data

    return run

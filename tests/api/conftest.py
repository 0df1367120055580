"""The API's tests share the synthetic turnout runs of the report's tests and a short case."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "report"))

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def short_case():
    """0.2 m at 160 km/h on a 40 m plain line from static equilibrium (seconds)."""
    from turnout.simulation.case import Case

    return Case(model_set={"length": 40.0}, start_m=27.0, distance_m=0.2, every=5)

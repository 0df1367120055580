"""Moving loads from Python (turnout.analyse_moving_load) and `turnout moving-load` printing
what it returns."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import xarray as xr
from typer.testing import CliRunner

import turnout
from turnout.api.analyses import jsonable
from turnout.cli import app
from turnout.errors import InputError

SLOW_WHEEL = {"speed_kmh": 7.2, "distance_m": 0.01, "dt": 1e-4, "start_m": 6.0}


def test_moving_load_from_python_and_the_command(tmp_path: Path) -> None:
    done = turnout.analyse_moving_load(
        overrides={"length": 12.0}, axles="single", out=tmp_path, **SLOW_WHEEL
    )
    assert done.formulation == "fe" and done.steps == 50
    assert done.run.displacement_m.shape == (51, 2, 2)  # steps + 1, 2 wheels, (y, z)
    assert 0.5e-3 < done.max_deflection_m < 2e-3
    assert [p.name for p in done.files] == ["moving_load_fe.nc", "moving_load_fe.png"]
    with xr.open_dataset(done.files[0]) as ds:
        assert ds.attrs["turnout_command"] == "moving-load" and ds.attrs["speed_kmh"] == 7.2
    args = ["moving-load", "--set", "length=12", "--axles", "single", "--speed-kmh", "7.2",
            "--distance-m", "0.01", "--dt", "1e-4", "--start-m", "6", "--out", str(tmp_path),
            "--json"]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    printed = json.loads(result.stdout)
    expected = jsonable(done.summary())
    assert printed.pop("cpu_s_per_simulated_s") > 0  # a timing: differs between the runs
    expected.pop("cpu_s_per_simulated_s")
    assert printed == expected


def test_axles_by_position_and_bad_values(tmp_path: Path) -> None:
    start_behind = {**SLOW_WHEEL, "start_m": 8.0}
    two = turnout.analyse_moving_load(
        overrides={"length": 12.0}, axles=[0.0, 2.56], out=tmp_path, **start_behind
    )
    assert two.run.displacement_m.shape[1] == 4
    with pytest.raises(InputError, match="axles = 'three'"):
        turnout.analyse_moving_load(axles="three")
    with pytest.raises(InputError, match="speed_kmh"):
        turnout.analyse_moving_load(speed_kmh=0.0)

"""The track analyses as files from Python (turnout.analyse_stiffness, analyse_receptance,
analyse_modes), and their commands printing what the functions return."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import turnout
from turnout.api.analyses import jsonable
from turnout.errors import InputError
from turnout.results import read_receptance

CliJson = Callable[..., dict[str, Any]]

SHORT = {"length": 12.0}


def test_stiffness_from_python_and_the_command(tmp_path: Path, cli_json: CliJson) -> None:
    done = turnout.analyse_stiffness(overrides=SHORT, direction="y", out=tmp_path)
    ts = done.stiffness
    assert (ts.rail, ts.direction) == ("left_rail", "y")
    assert ts.position_m.shape == ts.stiffness_N_per_m.shape == (39,)
    assert [p.name for p in done.files] == ["stiffness_left_rail_y.nc", "stiffness_left_rail_y.png"]
    assert all(p.stat().st_size > 0 for p in done.files)
    printed = cli_json("stiffness", "--direction", "y", "--out", str(tmp_path))
    assert printed == jsonable(done.summary())
    other = turnout.analyse_stiffness(overrides=SHORT, rail="right_rail", out=tmp_path)
    assert other.files[0].name == "stiffness_right_rail_z.nc"


def test_receptance_from_python_and_the_command(tmp_path: Path, cli_json: CliJson) -> None:
    done = turnout.analyse_receptance(
        overrides=SHORT, at=["left_rail:6.3"], nodes=[11000021], n=6, fmax_hz=800.0, out=tmp_path
    )
    assert [p.label for p in done.points] == ["left_rail:6.3:z", "left_rail:3:z"]
    assert done.receptance.values.shape == (6, 2, 2)
    assert done.files[0] == tmp_path / "receptance_left_rail_6.3_z_2points.nc"
    ds = read_receptance(done.files[0])
    np.testing.assert_allclose(ds["amplitude_m_per_N"].values, done.receptance.amplitude_m_per_N)
    assert [f["label"] for f in done.figures()] == ["left_rail:6.3:z", "left_rail:3:z"]
    args = ["--at", "left_rail:6.3", "--node", "11000021", "--n", "6", "--fmax", "800"]
    printed = cli_json("receptance", *args, "--out", str(tmp_path))
    assert printed == jsonable(done.summary())


def test_a_formulations_own_receptance_from_python(tmp_path: Path, cli_json: CliJson) -> None:
    common = {"overrides": SHORT, "at": ["left_rail:6"], "n": 5, "fmax_hz": 500.0, "out": tmp_path}
    fe = turnout.analyse_receptance(**common)
    modal = turnout.analyse_receptance(**common, formulation="modal", modal_cutoff_hz=1500.0)
    assert modal.formulation == "modal"
    assert modal.files[0].name == "receptance_left_rail_6_z_modal.nc"
    ratio = np.abs(modal.receptance.point()) / np.abs(fe.receptance.point())
    assert np.all((ratio > 0.5) & (ratio < 2.0))
    printed = cli_json(
        "receptance", "--at", "left_rail:6", "--n", "5", "--fmax", "500", "--formulation",
        "modal", "--modal-cutoff-hz", "1500", "--out", str(tmp_path),
    )  # fmt: skip
    assert printed == jsonable(modal.summary())


def test_receptance_points_and_formulation(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="at least one rail point"):
        turnout.analyse_receptance(overrides=SHORT, out=tmp_path)
    assert list(tmp_path.iterdir()) == []
    one = turnout.analyse_receptance(overrides=SHORT, nodes="11000021", n=3, out=tmp_path)
    assert [p.label for p in one.points] == ["left_rail:3:z"]
    with pytest.raises(InputError, match="points = 'left_rail:3:z'"):
        turnout.analyse_receptance(overrides=SHORT, at="left_rail:3", nodes=11000021, n=3)
    with pytest.raises(InputError, match="formulation = 'cosim'"):
        turnout.analyse_receptance(overrides=SHORT, at=["left_rail:6"], formulation="cosim")


def test_modes_from_python_and_the_command(tmp_path: Path, cli_json: CliJson) -> None:
    counted = turnout.analyse_modes(overrides=SHORT, fmax_hz=300.0, count_only=True, out=tmp_path)
    assert counted.modes is None and counted.files == () and counted.n_modes > 0
    assert list(tmp_path.iterdir()) == []  # counting writes nothing
    assert cli_json("modes", "--fmax", "300", "--count-only") == jsonable(counted.summary())
    done = turnout.analyse_modes(
        overrides=SHORT, fmax_hz=300.0, vtk=True, max_vtk_modes=2, out=tmp_path
    )
    assert done.modes is not None and done.n_modes == done.modes.n_modes == counted.n_modes
    assert [p.name for p in done.files] == ["modes.nc", "modes.vtu"]
    args = ["--fmax", "300", "--vtk", "--max-vtk-modes", "2", "--out", str(tmp_path)]
    assert cli_json("modes", *args) == jsonable(done.summary())
    with pytest.raises(InputError, match="max_vtk_modes"):
        turnout.analyse_modes(overrides=SHORT, vtk=True, max_vtk_modes=0)


def test_a_built_model_takes_no_overrides() -> None:
    model = turnout.load_model("plain-line", SHORT)
    with pytest.raises(InputError, match="overrides"):
        turnout.analyse_stiffness(model, overrides={"length": 6.0})

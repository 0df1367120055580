"""The ``turnout`` command line on a short plain line (12 m, 20 sleepers)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.main import get_command
from typer.testing import CliRunner

from turnout.cli import app
from turnout.cli_support import option_error
from turnout.errors import DeckError, InputError
from turnout.results import read_receptance
from turnout.results.netcdf import read_dataset

SHORT = ["--set", "length=12"]
runner = CliRunner()


def run_json(*args: str) -> dict[str, Any]:
    """Run a command with --json; it must succeed and print exactly one JSON object."""
    result = runner.invoke(app, [*args, *SHORT, "--json"])
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1, result.stdout
    data = json.loads(lines[0])
    assert isinstance(data, dict)
    return data


def test_model_info() -> None:
    data = run_json("model", "info")
    expected = {"model", "nodes", "elements", "active_dofs", "rails", "length_m", "named_nodes"}
    assert expected <= set(data)
    assert data["model"] == "plain-line"
    assert data["length_m"] == pytest.approx(12.0)
    assert data["rails"] == ["left_rail", "right_rail"]
    assert data["elements"]["rail_pad"] == 2 * 20
    assert 0 < data["active_dofs"] < 6 * data["nodes"]


def test_stiffness_is_plausible_and_written(tmp_path: Path) -> None:
    data = run_json("stiffness", "--out", str(tmp_path))
    assert data["rail"] == "left_rail"
    x = np.array(data["position_m"])
    k = np.array(data["stiffness_N_per_m"])
    assert x.shape == k.shape and x.size == 2 * 20 - 1
    inner = (x > 1.2) & (x < 12.0 - 1.2)  # the overhanging rail ends are softer
    assert np.all((k[inner] > 30e6) & (k[inner] < 150e6))
    assert (tmp_path / "stiffness_left_rail_z.nc").is_file()
    assert (tmp_path / "stiffness_left_rail_z.png").stat().st_size > 0


def test_low_frequency_receptance_is_static_compliance(tmp_path: Path) -> None:
    stiffness = run_json("stiffness", "--out", str(tmp_path))
    k_at = dict(
        zip(np.round(stiffness["position_m"], 6), stiffness["stiffness_N_per_m"], strict=True)
    )
    # at 10 Hz the ballast damping already lags the response by ~19° and lowers the amplitude
    # by ~10 %; at 1 Hz the receptance is the static compliance
    args = ["--at", "left_rail:6.3", "--at", "left_rail:6.0", "--fmin", "1", "--n", "8"]
    data = run_json("receptance", *args, "--out", str(tmp_path))
    assert data["points"] == ["left_rail:6.3:z", "left_rail:6:z"]
    assert len(data["frequency_hz"]) == len(data["amplitude_m_per_N"]) == 8
    assert data["frequency_hz"][0] == pytest.approx(1.0)
    assert data["amplitude_m_per_N"][0] == pytest.approx(1.0 / k_at[6.3], rel=0.05)
    assert -10.0 < data["phase_deg"][0] <= 0.0
    ds = read_receptance(tmp_path / "receptance_left_rail_6.3_z_2points.nc")
    assert ds.sizes == {"frequency": 8, "response": 2, "load": 2}
    transfer = ds["amplitude_m_per_N"].sel(response="left_rail:6:z", load="left_rail:6.3:z")
    assert 0.0 < float(transfer[0]) < data["amplitude_m_per_N"][0]
    assert (tmp_path / "receptance_left_rail_6.3_z_2points.png").is_file()


def test_receptance_at_a_node_equals_receptance_at_its_position(tmp_path: Path) -> None:
    common = ["--direction", "y", "--n", "4", "--out", str(tmp_path)]
    by_node = run_json("receptance", "--node", "11000021", *common)  # 21st node: x = 3.0 m
    by_position = run_json("receptance", "--at", "left_rail:3", *common)
    assert "points" not in by_node
    np.testing.assert_allclose(by_node["amplitude_m_per_N"], by_position["amplitude_m_per_N"])


def test_mode_count_equals_number_of_computed_modes(tmp_path: Path) -> None:
    counted = run_json("modes", "--fmax", "600", "--count-only", "--out", str(tmp_path))
    assert set(counted) == {"n_modes"}
    assert list(tmp_path.iterdir()) == []  # counting writes nothing
    computed = run_json("modes", "--fmax", "600", "--out", str(tmp_path))
    assert counted["n_modes"] == computed["n_modes"] == len(computed["frequencies_hz"]) > 0
    assert max(computed["frequencies_hz"]) < 600.0
    assert (tmp_path / "modes.nc").is_file()


def test_analyse_writes_results_and_summary(tmp_path: Path) -> None:
    data = run_json("analyse", "--n", "12", "--fmax", "800", "--out", str(tmp_path))
    assert json.loads((tmp_path / "summary.json").read_text()) == data
    vertical = data["receptance"]["vertical"]
    assert vertical["above_sleeper"]["x_m"] in (5.7, 6.3)  # the sleepers either side of 6 m
    assert vertical["mid_span"]["x_m"] == 6.0
    assert data["modes"]["n_modes"] == data["modes"]["n_modes_computed"] > 0
    names = {p.name for p in tmp_path.iterdir()}
    for stem in ("stiffness_left_rail_z", "receptance_vertical", "receptance_lateral"):
        assert {f"{stem}.nc", f"{stem}.png"} <= names
    assert not [name for name in names if name.endswith(".tmp")]


BAD_INPUT = [
    (["receptance", "--at", "middle_rail:3"], "rail = 'middle_rail'"),
    (["receptance", "--at", "left_rail:30"], "position on left_rail"),
    (["receptance", "--at", "left_rail:3", "--fmin", "100", "--fmax", "50"], "fmax"),
    (["receptance", "--at", "left_rail:3", "--fmin", "-1"], "fmin"),
    (["receptance", "--at", "left_rail:3", "--set", "lengthx=3"], "lengthx"),
    (["receptance", "--at", "left_rail:3", "--model", "nonexistent.toml"], "model"),
    (["receptance", "--at", "left_rail"], "--at"),
    (["receptance", "--at", "left_rail:abc"], "--at"),
    (["receptance"], "--at"),
    (["receptance", "--node", "12345"], "node"),
    (["receptance", "--at", "left_rail:3", "--direction", "x"], "--direction"),
    (["stiffness", "--rail", "middle_rail"], "rail"),
    (["modes", "--count-only", "--fmax", "-5"], "fmax"),
    (["model", "info", "--set", "length"], "--set"),
]


@pytest.mark.parametrize(("args", "parameter"), BAD_INPUT)
def test_bad_input_is_one_line_on_stderr_and_exit_2(
    tmp_path: Path, args: list[str], parameter: str
) -> None:
    out = [] if args[0] == "model" else ["--out", str(tmp_path)]
    result = runner.invoke(app, [*args, *SHORT, *out, "--json"])
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert parameter in lines[0]
    assert "Traceback" not in result.output


# --- the turnout model, model export and model plot -----------------------------------------


def run_full_json(*args: str) -> dict[str, Any]:
    """Like run_json, without the short plain-line override (for the turnout model)."""
    result = runner.invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1, result.stdout
    data = json.loads(lines[0])
    assert isinstance(data, dict)
    return data


def test_model_info_of_the_turnout() -> None:
    data = run_full_json("model", "info", "--model", "turnout")
    assert data["model"] == "turnout"
    assert data["length_m"] == pytest.approx(25.2 + 61.8)  # front extension + turnout
    assert data["named_nodes"] == {"switch": 21000013, "crossing": 25000079}
    assert {"straight_stock_rail", "crossing_rail", "curved_switch_rail"} <= set(data["rails"])
    assert data["elements"]["check_rail_mounting"] > 0
    # design overrides from the command line and from a TOML file
    shorter = run_full_json("model", "info", "--model", "turnout", "--set", "extension_front=10")
    assert shorter["length_m"] == pytest.approx(10.2 + 61.8)
    assert shorter["active_dofs"] < data["active_dofs"]


def test_turnout_design_from_a_toml_file(tmp_path: Path) -> None:
    path = tmp_path / "turnout.toml"
    path.write_text('model = "turnout"\nextension_front = 0.0\nextension_behind = 6.0\n')
    data = run_full_json("model", "info", "--model", str(path))
    assert data["length_m"] == pytest.approx(61.8 + 6.0)
    assert "rear_left_rail" in data["rails"] and "front_left_rail" not in data["rails"]


def test_receptance_at_named_and_numbered_turnout_nodes(tmp_path: Path) -> None:
    common = ["--model", "turnout", "--n", "5", "--out", str(tmp_path)]
    by_name = run_full_json("receptance", "--node", "crossing", *common)
    by_id = run_full_json("receptance", "--node", "25000079", *common)
    assert len(by_name["frequency_hz"]) == 5
    np.testing.assert_allclose(by_name["amplitude_m_per_N"], by_id["amplitude_m_per_N"])
    assert 1e-9 < by_name["amplitude_m_per_N"][0] < 1e-7  # a static 10–1000 MN/m
    ds = read_receptance(tmp_path / "receptance_crossing_rail_47.1_z.nc")
    assert list(ds["load"].values) == ["crossing_rail:47.1:z"]
    fewer = [*common[:3], "2", *common[4:]]
    switch = run_full_json("receptance", "--node", "switch", *fewer)
    assert switch["files"][0].endswith("receptance_straight_stock_rail_7.5_z.nc")


def test_unknown_turnout_node_is_exit_2_naming_it(tmp_path: Path) -> None:
    args = ["receptance", "--model", "turnout", "--node", "99999999", "--n", "5"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path), "--json"])
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "99999999" in lines[0] and "node" in lines[0]


def test_model_export_vtk(tmp_path: Path) -> None:
    import meshio

    path = tmp_path / "out" / "turnout.vtu"
    data = run_full_json(
        "model", "export", "--model", "turnout", "--format", "vtk", "-o", str(path)
    )
    assert data["format"] == "vtk" and data["files"] == [str(path)]
    mesh = meshio.read(path)
    assert mesh.points.shape == (data["nodes"], 3)
    assert 25000079 in mesh.point_data["node_id"]
    # the format follows from the suffix when --format is left out
    plain = run_json("model", "export", "-o", str(tmp_path / "plain.vtu"))
    assert plain["format"] == "vtk"


def test_model_export_abaqus(tmp_path: Path) -> None:
    path = tmp_path / "plain.inp"
    data = run_json("model", "export", "--format", "abaqus", "-o", str(path))
    assert data["format"] == "abaqus" and data["files"] == [str(path)]
    text = path.read_text()
    assert "*NODE" in text.upper() and "11000001" in text
    # the turnout deck reads back (--model PATH.inp) with its rails and named nodes
    deck = tmp_path / "turnout.inp"
    run_full_json("model", "export", "--model", "turnout", "-o", str(deck))
    original = run_full_json("model", "info", "--model", "turnout")
    assert run_full_json("model", "info", "--model", str(deck)) == original


def test_model_plot(tmp_path: Path) -> None:
    path = tmp_path / "layout.png"
    data = run_full_json("model", "plot", "--model", "turnout", "-o", str(path))
    assert data["files"] == [str(path)]
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["layout.png"]
    short = run_json("model", "plot", "-o", str(tmp_path / "plain.png"), "--panel", "2:6")
    assert short["model"] == "plain-line"


MODEL_BAD_INPUT = [
    (["model", "export", "-o", "model.txt"], "--format"),
    (["model", "export", "--format", "step", "-o", "m.vtu"], "--format"),
    (["model", "plot", "-o", "x.png", "--panel", "6:2"], "--panel"),
    (["model", "plot", "-o", "x.png", "--panel", "switch"], "panels"),  # a plain line
    (["model", "info", "--model", "turnout", "--set", "extension_front=-1"], "extension_front"),
    (["model", "info", "--model", "turnout", "--set", "rail_elements_per_span=3"], "per_span"),
]


@pytest.mark.parametrize(("args", "parameter"), MODEL_BAD_INPUT)
def test_bad_model_input_is_exit_2(tmp_path: Path, args: list[str], parameter: str) -> None:
    args = [str(tmp_path / a) if a.endswith((".txt", ".vtu", ".png")) else a for a in args]
    result = runner.invoke(app, [*args, "--json"])
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert parameter in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_mode_shapes_as_vtu(tmp_path: Path) -> None:
    import meshio

    args = ["modes", "--fmax", "300", "--vtk", "--max-vtk-modes", "3", "--out", str(tmp_path)]
    data = run_json(*args)
    assert data["files"] == [str(tmp_path / "modes.nc"), str(tmp_path / "modes.vtu")]
    mesh = meshio.read(tmp_path / "modes.vtu")
    fields = sorted(name for name in mesh.point_data if name.startswith("mode_"))
    assert len(fields) == min(3, data["n_modes"]) > 0
    assert fields[0] == f"mode_0001_{data['frequencies_hz'][0]:.1f}Hz"
    assert mesh.point_data[fields[0]].shape == (mesh.points.shape[0], 3)


# --- the commands as shells of the Python API ---------------------------------------------------


def test_run_takes_formulation_options_by_name(tmp_path: Path) -> None:
    case = tmp_path / "short.toml"
    case.write_text(
        '[track]\nmodel = "plain-line"\nset = { length = 40.0 }\nformulation = "corunning"\n'
        "[run]\nstart_m = 27.0\ndistance_m = 0.1\n"
    )
    out = tmp_path / "run.nc"
    args = ["run", str(case), "--out", str(out), "--option", "n_frequencies=30", "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["complete"] and data["output"] == str(out) and out.exists()
    assert json.loads(read_dataset(out).attrs["case"])["options"]["n_frequencies"] == 30
    bad = runner.invoke(app, ["run", str(case), "--option", "n_frequency=30", "--json"])
    assert bad.exit_code == 2 and "did you mean 'n_frequencies'" in bad.stderr
    bad = runner.invoke(app, ["run", str(case), "--formulation", "modal", "--option",
                              "cutoff_hz=750", "--json"])  # fmt: skip
    assert bad.exit_code == 2 and "did you mean 'modal_cutoff_hz'" in bad.stderr


def test_quick_compare_in_this_process(tmp_path: Path) -> None:
    args = ["compare", "--quick", "--formulations", "corunning", "--cutoffs", "",
            "--executor", "serial", "--out", str(tmp_path), "--json"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert [r["label"] for r in data["runs"]] == ["through-corunning"]
    assert data["report"] == str(tmp_path / "report.html") and data["wall_s"] > 0
    assert (tmp_path / "agreement.json").exists() and (tmp_path / "through-corunning.nc").exists()
    # again: the finished run is read, unless --no-reuse asks for it to be run again
    for extra, reused in (([], True), (["--no-reuse"], False)):
        again = json.loads(runner.invoke(app, [*args, *extra]).stdout)
        assert [r["reused"] for r in again["runs"]] == [reused]
    bad = runner.invoke(app, ["compare", "--quick", "--formulations", "abaqus", "--json"])
    assert bad.exit_code == 2 and "abaqus" in bad.stderr


def test_formulation_receptance_and_its_difference_to_fe(tmp_path: Path) -> None:
    common = ["--n", "12", "--fmax", "500", "--out", str(tmp_path)]
    fe = run_json("receptance", "--at", "left_rail:6", *common)
    corunning = run_json("receptance", "--at", "left_rail:6", "--formulation", "corunning", *common)
    assert corunning["files"][0].endswith("receptance_left_rail_6_z_corunning.nc")
    ratio = np.array(corunning["amplitude_m_per_N"]) / np.array(fe["amplitude_m_per_N"])
    assert np.all((ratio > 0.5) & (ratio < 2.0))
    compared = run_json(
        "compare-receptance", "--model", "plain-line", "--node", "left_rail:6",
        "--formulations", "fe,corunning", "--cutoffs", "300", *common,
    )  # fmt: skip
    errors = compared["rms_amplitude_difference_to_fe_dB"]["left_rail:6"]
    assert errors["fe"] == 0.0 and 0.0 < errors["corunning"] < 6.0
    names = {Path(p).name for p in compared["files"]}
    assert {"compare_receptance_left_rail_6.png", "damping_law.png"} <= names


def test_an_api_error_names_the_commands_option() -> None:
    command = get_command(app).get_command(None, "moving-load")
    named = {
        "speed_kmh": "--speed-kmh",  # the flag of the keyword
        "load_kN": "--load-kN",
        "axles": "--axles",  # the option's name
        "--dt": "--dt",  # named so already
        "wheelbase": "wheelbase",  # no option takes it
    }
    for parameter, expected in named.items():
        error = InputError(parameter, 0, "something else")
        renamed = option_error(error, command)
        assert renamed.parameter == expected and str(renamed).startswith(f"{expected} = 0 ")
        assert (renamed is error) == (parameter == expected)
    deck = DeckError("deck.inp", 3, "no such keyword")
    assert option_error(deck, command) is deck

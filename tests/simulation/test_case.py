"""Case files: the shipped cases load, bad input names the key, the value and what is allowed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from turnout.errors import DeckError, InputError
from turnout.simulation.case import Case, case_from_dict, load_case
from turnout.simulation.irregularity import vertical_irregularity
from turnout.track.options import FEOptions
from turnout.vehicle import load_vehicle

CASES = Path(__file__).parents[2] / "cases"


@pytest.mark.parametrize("name", ["plain-line-160", "curve-760-80", "dipped-joint-160"])
def test_shipped_cases_load(name):
    case = load_case(CASES / f"{name}.toml")
    assert case.n_steps > 1000 and case.source.endswith(f"{name}.toml")


def test_unknown_key_suggests_the_nearest():
    with pytest.raises(InputError, match="did you mean 'speed_kmh'"):
        case_from_dict({"run": {"sped_kmh": 100.0}})
    with pytest.raises(InputError, match="did you mean 'track'"):
        case_from_dict({"trak": {}})
    with pytest.raises(InputError, match="did you mean 'radius'"):
        case_from_dict({"track": {"geometry": {"raduis": 700.0}}})


@pytest.mark.parametrize(
    ("table", "value", "message"),
    [
        ({"run": {"speed_kmh": -5.0}}, -5.0, "run.speed_kmh"),
        ({"run": {"speed_kmh": 900.0}}, 900.0, "≤ 400"),
        ({"run": {"dt_s": 1e-3}}, 1e-3, "run.dt_s"),
        ({"track": {"formulation": "abaqus"}}, "abaqus", "'fe'"),
        ({"track": {"irregularity": [{"kind": "bump"}]}}, "bump", "cosine-dip"),
    ],
)
def test_bad_values_are_named(table, value, message):
    with pytest.raises(InputError, match=message) as info:
        case_from_dict(table)
    assert info.value.value == value


def test_bad_toml_names_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[run\nspeed_kmh = 3")
    with pytest.raises(InputError, match=r"broken\.toml"):
        load_case(path)


def test_a_case_or_vehicle_file_not_utf8_or_a_folder_is_one_error_naming_it(tmp_path):
    """Issue 14, item 11: UnicodeDecodeError and IsADirectoryError tracebacks."""
    case = tmp_path / "latin1.toml"
    case.write_bytes('[track]\nmodel = "plain-line"\n# Växel\n'.encode("latin-1"))
    with pytest.raises(DeckError, match=r"latin1\.toml:3: not UTF-8 text \(byte 0xe4"):
        load_case(case)
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(InputError, match=r"case = '.*folder\.toml' .*readable case TOML file"):
        load_case(tmp_path / "folder.toml")
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_bytes(b"[primary]\nkz = 1.2e6 # \xff\n")
    with pytest.raises(DeckError, match=r"vehicle\.toml:2: not UTF-8"):
        load_vehicle(str(vehicle))


def test_cosine_dip_and_dipped_joint_shapes():
    from turnout.simulation.case import Irregularity

    dip = Irregularity(kind="cosine-dip", position_m=10.0, length_m=2.0, depth_m=1e-3)
    z, slope = vertical_irregularity([dip], np.array([8.0, 9.0, 9.5, 10.0, 11.0, 12.0]), 0)
    np.testing.assert_allclose(z, [0.0, 0.0, 0.5e-3, 1e-3, 0.0, 0.0], atol=1e-15)
    # slope: the derivative of the shape, checked by central differences
    x = np.linspace(9.1, 10.9, 7)
    h = 1e-6
    numeric = (
        vertical_irregularity([dip], x + h, 0)[0] - vertical_irregularity([dip], x - h, 0)[0]
    ) / (2 * h)
    np.testing.assert_allclose(vertical_irregularity([dip], x, 0)[1], numeric, rtol=1e-6, atol=1e-9)
    joint = Irregularity(
        kind="dipped-joint", position_m=10.0, length_m=1.0, depth_m=2e-3, rail="right"
    )
    z, slope = vertical_irregularity([joint], np.array([9.75, 10.0, 10.25]), 1)
    np.testing.assert_allclose(z, [1e-3, 2e-3, 1e-3])
    np.testing.assert_allclose(slope, [4e-3, 0.0, -4e-3])
    assert not vertical_irregularity([joint], np.array([10.0]), 0)[0].any()  # left rail


def test_run_and_plot_from_the_command_line(tmp_path):
    case = tmp_path / "short.toml"
    out = tmp_path / "run.nc"
    case.write_text(
        '[track]\nmodel = "plain-line"\nset = { length = 40.0 }\nformulation = "corunning"\n'
        "[run]\nspeed_kmh = 100.0\nstart_m = 27.0\ndistance_m = 0.2\n"
    )
    cli = [sys.executable, "-m", "turnout.cli"]
    done = subprocess.run([*cli, "run", str(case), "--out", str(out), "--json"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    summary = json.loads(done.stdout)
    assert summary["complete"] and summary["static_Q_N"] == pytest.approx(54_546, rel=1e-3)
    assert out.exists()
    plotted = subprocess.run([*cli, "plot", str(out)], capture_output=True, text=True, check=True)
    assert Path(plotted.stdout.strip()).exists()
    bad = subprocess.run([*cli, "run", str(case), "--formulation", "nope"], capture_output=True,
                         text=True)  # fmt: skip
    assert bad.returncode == 2 and "formulation" in bad.stderr
    assert not (tmp_path / "results").exists()


def test_case_keeps_its_options_for_the_same_formulation():
    case = Case(formulation="modal", options={"modal_cutoff_hz": 500.0})
    assert case.with_formulation("modal").options.to_dict()["modal_cutoff_hz"] == 500.0
    assert case.with_formulation("fe").options == FEOptions()


def test_a_profile_that_does_not_parse_names_its_file_and_line(tmp_path):
    from turnout.errors import DeckError
    from turnout.simulation.run import profiles_of

    source = Path(__file__).parents[2] / "src/turnout/contact/data/MBench_UIC60_v3.prr"
    lines = source.read_text().splitlines()
    point = next(i for i, line in enumerate(lines) if line.strip().startswith("point.begin"))
    lines[point + 3] = "   0.1  not-a-number"
    bad = tmp_path / "bad.prr"
    bad.write_text("\n".join(lines))
    case = Case(rail_profile=str(bad))
    with pytest.raises(DeckError, match=rf"bad\.prr:{point + 4}"):
        profiles_of(case)
    with pytest.raises(InputError, match="rail_inclination"):
        Case(rail_inclination=0.5)


def test_route_is_checked_and_needs_a_turnout():
    from turnout.simulation.run import build_simulation

    with pytest.raises(InputError, match=r"track.route.*'through', 'diverging'"):
        Case(route="left")
    with pytest.raises(InputError, match=r"track\.route"):
        build_simulation(Case(route="diverging"))  # plain line: no diverging route
    case = load_case("cases/diverging-80.toml")
    assert (case.route, case.speed_kmh, case.start_m) == ("diverging", 80.0, -25.0)

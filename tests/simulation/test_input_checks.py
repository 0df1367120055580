"""Input checked before any work (issue 14): NaN and inf in a user's numbers are errors naming
the parameter (item 4), not a run that ends with NaN results or drops an irregularity without
a word; a run that would leave the model's rails fails while it is built (item 5)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import turnout
from turnout.errors import InputError
from turnout.simulation.case import Case, Irregularity
from turnout.validation import require_finite


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_require_finite_names_the_parameter(value: float) -> None:
    with pytest.raises(InputError) as error:
        require_finite("run.start_m", value)
    assert error.value.parameter == "run.start_m" and "finite" in str(error.value)
    assert require_finite("run.start_m", 35) == 35.0


@pytest.mark.parametrize(
    ("make", "parameter"),
    [
        (lambda: Case(start_m=math.nan), "run.start_m"),
        (lambda: Case(start_m=math.inf), "run.start_m"),
        (lambda: Irregularity(position_m=math.nan), "irregularity.position_m"),
        (lambda: Irregularity(depth_m=math.nan), "irregularity.depth_m"),
        (lambda: Case(geometry={"radius": math.nan}), "track.geometry.radius"),
    ],
)
def test_case_rejects_non_finite_numbers(make, parameter: str) -> None:
    with pytest.raises(InputError) as error:
        make()
    assert error.value.parameter == parameter


def test_infinite_radius_still_means_tangent_track() -> None:
    assert Case(geometry={"radius": math.inf}).geometry["radius"] == math.inf


def test_moving_load_rejects_a_nan_start() -> None:
    with pytest.raises(InputError) as error:
        turnout.analyse_moving_load(overrides={"length": 12.0}, axles="single", start_m=math.nan)
    assert error.value.parameter == "start_m"


@pytest.mark.parametrize(
    ("changes", "parameter"),
    [({"distance_m": 60.0}, "run.distance_m"), ({"start_m": 15.0}, "run.start_m")],
)
def test_a_run_leaving_the_rails_fails_before_its_first_step(changes, parameter: str) -> None:
    """The plain line's rails run 0–90 m, the Manchester vehicle's last axle 21.56 m behind
    its first (issue 14, item 5): found while building, not after ~100,000 steps."""
    import dataclasses

    from turnout.simulation.case import load_case
    from turnout.simulation.run import build_simulation

    repo = Path(__file__).resolve().parents[2]
    case = dataclasses.replace(load_case(repo / "cases" / "plain-line-160.toml"), **changes)
    with pytest.raises(InputError) as error:
        build_simulation(case)
    assert error.value.parameter == parameter


def test_outputs_that_cannot_be_written_are_refused_up_front(tmp_path: Path) -> None:
    """A folder given as the output file, a file given as the output folder, a folder below a
    file: one error naming the parameter, before any run (item 5)."""
    from turnout.atomic import require_writable_file, require_writable_folder

    a_file = tmp_path / "a.nc"
    a_file.write_text("x")
    for bad in (tmp_path, a_file / "below.nc"):
        with pytest.raises(InputError) as error:
            require_writable_file("--out", bad)
        assert error.value.parameter == "--out"
    with pytest.raises(InputError):
        require_writable_folder("out", a_file)
    assert require_writable_file("--out", tmp_path / "new" / "run.nc").name == "run.nc"
    with pytest.raises(InputError) as error:
        turnout.Study.comparison(formulations=["fe"], cutoffs=[], quick=True, out=a_file)
    assert error.value.parameter == "out"


@pytest.mark.parametrize(
    ("changes", "parameter"),
    [
        ({"dt_s": 1e-12}, "run.dt_s"),
        ({"distance_m": 1e9}, "run.distance_m"),
        ({"speed_kmh": 1e-9}, "run.speed_kmh"),
        ({"dt_s": 1e-7, "distance_m": 50.0}, "run.distance_m"),  # 11 million steps
    ],
)
def test_a_run_that_would_never_end_is_refused(changes, parameter: str) -> None:
    """A tiny time step, 1e9 m, a creeping speed: refused when the case is made, naming the
    parameter (item 12); the paper's runs are far below MAX_STEPS (the diverging route:
    360,000)."""
    from turnout.validation import MAX_STEPS

    with pytest.raises(InputError) as error:
        Case(**changes)
    assert error.value.parameter == parameter
    assert Case(speed_kmh=80.0, distance_m=80.0).n_steps < MAX_STEPS


def test_a_record_that_would_not_fit_in_memory_is_refused() -> None:
    """Every step recorded over 50 m at 10 km/h is 1.8 million rows (3.3 GiB): refused
    naming output.every and what would fit, before the model is built (item 12)."""
    from turnout.simulation.run import build_simulation

    case = Case(every=1, distance_m=50.0, speed_kmh=10.0, start_m=22.0)
    with pytest.raises(InputError, match=r"3\.3 GiB.*output\.every ≥ 2 fits") as error:
        build_simulation(case)
    assert error.value.parameter == "output.every"


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["--dt", "1e-12"], "--dt"),
        (["--distance-m", "1e9"], "--distance-m"),
        (["--speed-kmh", "1e-9"], "--speed-kmh"),
        (["--distance-m", "200", "--dt", "1e-6"], "--distance-m"),  # 2.3 GiB of displacements
    ],
)
def test_moving_loads_that_would_never_end_are_refused(
    tmp_path: Path, args: list[str], flag: str
) -> None:
    """The moving-load command's steps and memory checked as the coupled run's (one line,
    exit 2, the flag named) before its model is built (item 12)."""
    from typer.testing import CliRunner

    from turnout.cli import app

    result = CliRunner().invoke(app, ["moving-load", *args, "--out", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {flag} = ") and result.stderr.count("\n") == 1


@pytest.mark.parametrize(
    ("command", "parameter"),
    [
        (["run", "CASE", "--distance-m", "1e9"], "--distance-m"),
        (["compare", "--quick", "--workers", "-1"], "--workers"),
        (["compare", "--quick", "--workers", "0"], "--workers"),
    ],
)
def test_run_and_compare_refuse_up_front(tmp_path: Path, command: list[str], parameter: str):
    """``run --distance-m 1e9`` names the flag; ``compare --workers -1`` (which hung > 200 s)
    and 0 are refused before any case is read or cluster started (item 12)."""
    from typer.testing import CliRunner

    from turnout.cli import app

    repo = Path(__file__).resolve().parents[2]
    args = [str(repo / "cases" / "plain-line-160.toml") if a == "CASE" else a for a in command]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {parameter} = ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("key", "file"),
    [("rail_profile", "MBench_S1002_v3.prw"), ("wheel_profile", "MBench_UIC60_v3.prr")],
)
def test_a_wheel_file_given_as_the_rail_is_refused(key: str, file: str) -> None:
    """The Simpack header says what a profile is (type 1 wheel, 0 rail): the other kind is an
    error naming the key (item 1), not a run with Q = 0 on every wheel marked complete."""
    from turnout.simulation.run import profiles_of

    path = Path(turnout.__file__).parent / "contact" / "data" / file
    with pytest.raises(InputError) as error:
        profiles_of(Case(**{key: str(path)}))
    assert error.value.parameter == f"contact.{key}"
    wheel, rail = profiles_of(Case(wheel_profile=str(path.with_name("MBench_S1002_v3.prw"))))
    assert wheel.kind == "wheel" and rail.kind == "rail"


def test_an_output_template_typo_and_an_empty_case_file_are_errors(tmp_path: Path) -> None:
    """``{formulaton}`` would be a literal file name; an empty file would run the default
    case without a word (item 13)."""
    from turnout.simulation.case import load_case

    with pytest.raises(InputError) as error:
        Case(output="results/run-{formulaton}.nc")
    assert error.value.parameter == "output.path" and "{formulaton}" in str(error.value)
    assert Case(output="results/run-{formulation}.nc").output_path.name == "run-fe.nc"
    empty = tmp_path / "empty.toml"
    empty.write_text("# nothing here\n")
    with pytest.raises(InputError) as error:
        load_case(empty)
    assert error.value.parameter == "case"


@pytest.mark.parametrize(
    ("toml", "parameter"),
    [
        ('[contact]\nfriction = "0.3"', "contact.friction"),
        ('[run]\nstart_m = "35"', "run.start_m"),
        ("[track]\nmodel = 5", "track.model"),
        ("[output]\npath = 5", "output.path"),
        ("[track]\nset = 90.0", "track.set"),
        ("[track]\nirregularity = 5", "track.irregularity"),
        ("[track]\nirregularity = [5]", "track.irregularity"),
        ("[track]\ngeometry = 5", "track.geometry"),
        ("[vehicle]\nname = 5", "vehicle.name"),
    ],
)
def test_a_value_of_the_wrong_type_in_a_case_file_is_one_error(
    tmp_path: Path, toml: str, parameter: str
) -> None:
    """Text for a number, a number for text, a number for a table: an error naming the key
    and the file (item 11), where these gave TypeError and AttributeError tracebacks."""
    from turnout.simulation.case import load_case

    path = tmp_path / "case.toml"
    path.write_text(toml + "\n")
    with pytest.raises(InputError) as error:
        load_case(path)
    assert error.value.parameter == f"{path}: {parameter}"


def test_input_files_in_a_case_are_found_beside_it(tmp_path: Path, monkeypatch) -> None:
    """A profile (or vehicle, or design) named in a case is relative to the case file, not to
    the working directory (item 13); absolute paths and built-in names are kept, the output
    stays relative to where one runs."""
    from dataclasses import replace

    from turnout.simulation.case import load_case
    from turnout.simulation.run import profiles_of

    data = Path(turnout.__file__).parent / "contact" / "data"
    folder = tmp_path / "study"
    (folder / "profiles").mkdir(parents=True)
    (folder / "profiles" / "wheel.prw").write_bytes((data / "MBench_S1002_v3.prw").read_bytes())
    (folder / "case.toml").write_text(
        '[vehicle]\nname = "manchester"\n[track]\nmodel = "plain-line"\n'
        '[contact]\nwheel_profile = "profiles/wheel.prw"\n'
        f'rail_profile = "{data}/MBench_UIC60_v3.prr"\n'
        '[output]\npath = "results/run.nc"\n'
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    case = load_case(Path("..") / "study" / "case.toml")
    assert Path(case.wheel_profile).resolve() == (folder / "profiles" / "wheel.prw").resolve()
    assert case.rail_profile == f"{data}/MBench_UIC60_v3.prr"
    assert (case.vehicle, case.model, case.output) == ("manchester", "plain-line", "results/run.nc")
    assert profiles_of(replace(case, rail_profile=""))[0].kind == "wheel"  # read from there

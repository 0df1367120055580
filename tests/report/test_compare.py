"""`turnout compare --quick`: runs as Dask tasks, one netCDF each, the report and its numbers."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from turnout.errors import InputError
from turnout.report.agreement import agreement_rows
from turnout.report.compare import plan, run_tasks
from turnout.report.html import write_report
from turnout.results.netcdf import read_dataset
from turnout.track.options import ModalOptions


def test_plan_covers_formulations_and_the_cutoff_study(tmp_path):
    tasks = plan(["through"], ["fe", "modal"], [500.0, 2000.0], tmp_path, quick=True)
    assert [t.label for t in tasks] == [
        "through-fe", "through-modal", "through-modal-cutoff-500Hz", "through-modal-cutoff-2000Hz",
    ]  # fmt: skip
    assert tasks[2].case.options == ModalOptions(modal_cutoff_hz=500.0)
    with pytest.raises(InputError, match="--formulations"):
        plan(["through"], ["abaqus"], [], tmp_path, quick=True)
    # the diverging route: its case file, no cut-off study
    cases = Path(__file__).resolve().parents[2] / "cases"
    (diverging,) = plan(["diverging"], ["fe"], [500.0], tmp_path, cases_dir=cases)
    assert diverging.label == "diverging-fe" and diverging.case.route == "diverging"


def test_quick_compare_on_a_local_dask_cluster(tmp_path):
    tasks = plan(["through"], ["fe", "corunning"], [], tmp_path, quick=True)
    summaries = run_tasks(tasks, workers=2)
    assert [s["label"] for s in summaries] == ["through-fe", "through-corunning"]
    for s in summaries:
        ds = read_dataset(s["output"])
        assert ds.attrs["complete"] == 1 and s["cpu_s_per_simulated_s"] > 0
        assert s["wall_s"] > 0
    report = write_report(summaries, tmp_path)
    text = report.read_text()
    assert "Computational effort" in text and "through-corunning" in text
    for image in Path(tmp_path).glob("*.png"):
        assert image.name in text
    numbers = json.loads((tmp_path / "agreement.json").read_text())
    whole = numbers["through"]["corunning"]["switch panel"]
    # the quick run is plain line outside the panels: no samples there, so no figures
    assert set(whole) >= {"peak_Q_axle1_left_N"}
    # nor peaks at the crossing: the targets are not evaluated (and not passed)
    assert numbers["through"]["corunning"]["crossing"]["P1_N"] is None
    assert {c["passed"] for c in numbers["targets"]} == {None}
    assert "through corunning" in dict(agreement_rows(numbers))


def test_in_process_run_gives_the_same_result(tmp_path):
    tasks = plan(["through"], ["corunning"], [], tmp_path, quick=True)
    (one,) = run_tasks(tasks, workers=0)
    first = read_dataset(one["output"])["Q"].values
    (again,) = run_tasks(tasks, workers=0)
    assert (read_dataset(again["output"])["Q"].values == first).all()


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path):
    tasks = plan(["through"], ["corunning"], [], tmp_path, quick=True)
    with pytest.raises(InputError, match=r"--scheduler.*running Dask scheduler"):
        run_tasks(tasks, scheduler="tcp://127.0.0.1:9")  # the discard port: nothing listens


def test_the_cutoff_study_runs_over_the_crossing_panel(tmp_path):
    tasks = plan(["through"], ["fe"], [750.0], tmp_path)
    study = [t for t in tasks if t.cutoff_hz is not None]
    assert [t.case.start_m for t in study] == [40.0]
    assert study[0].case.start_m + study[0].case.distance_m >= 50.0  # past the crossing
    assert tasks[0].case.start_m == -25.0 and tasks[0].case.route == "through"
    (diverging,) = plan(["diverging"], ["fe"], [750.0], tmp_path)  # no study there
    assert diverging.case.route == "diverging" and diverging.case.speed_kmh == 80.0

"""``turnout.Study``: the comparison's plan, its runs here or as Dask tasks (one netCDF each),
the report and its numbers."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

import turnout
from turnout.api import study as study_module
from turnout.api.study import INPUTS_ATTRIBUTE, inputs_digest, plan, run_task
from turnout.errors import InputError
from turnout.report.agreement import agreement_rows
from turnout.results.netcdf import read_dataset, write_dataset
from turnout.track.options import ModalComplexOptions, ModalOptions

REPO = Path(__file__).resolve().parents[2]


def test_plan_covers_formulations_and_the_cutoff_study(tmp_path):
    tasks = plan(["through"], ["fe", "modal"], [500.0, 2000.0], tmp_path, quick=True)
    assert [t.label for t in tasks] == [
        "through-fe", "through-modal", "through-modal-cutoff-500Hz", "through-modal-cutoff-2000Hz",
    ]  # fmt: skip
    assert tasks[2].case.options == ModalOptions(modal_cutoff_hz=500.0)
    assert tasks[2].output == tmp_path / "through-modal-cutoff-500Hz.nc"
    with pytest.raises(InputError, match=r"formulations.*abaqus"):
        plan(["through"], ["abaqus"], [], tmp_path, quick=True)
    # the diverging route: its case file, no cut-off study
    (diverging,) = plan(["diverging"], ["fe"], [500.0], tmp_path, cases_dir=REPO / "cases")
    assert diverging.label == "diverging-fe" and diverging.case.route == "diverging"
    quick = turnout.Study.comparison(formulations=["modal-complex"], cutoffs=[], quick=True)
    assert quick.tasks[0].case.options == ModalComplexOptions(coupling_hz=500.0)
    assert quick.out == Path("results")


def test_the_cutoff_study_runs_over_the_crossing_panel(tmp_path):
    study = turnout.Study.comparison(
        "through", ["fe"], [750.0], out=tmp_path, cases_dir=REPO / "cases"
    )
    cut = [t for t in study.tasks if t.cutoff_hz is not None]
    assert [t.case.start_m for t in cut] == [40.0, 40.0]  # without and with the correction
    assert cut[0].case.start_m + cut[0].case.distance_m >= 50.0  # past the crossing
    assert study.tasks[0].case.start_m == -25.0 and study.tasks[0].case.route == "through"
    both = turnout.Study.comparison("both", ["fe"], [750.0], cases_dir=REPO / "cases")
    assert [t.label for t in both.tasks] == [
        "through-fe", "through-modal-cutoff-750Hz", "through-modal-cutoff-750Hz-corrected",
        "diverging-fe",
    ]  # fmt: skip
    assert [t.static_correction for t in both.tasks] == [False, False, True, False]
    # by default corrected only at 250, 500, 750 and 2000 Hz of the cut-offs asked for
    study = turnout.Study.comparison(
        "through", ["fe"], [100.0, 750.0, 1000.0], out=tmp_path, cases_dir=REPO / "cases"
    )
    assert [t.label for t in study.tasks if t.static_correction] == [
        "through-modal-cutoff-750Hz-corrected"
    ]
    every = turnout.Study.comparison(
        "through", ["fe"], [100.0, 750.0], cases_dir=REPO / "cases", corrected_cutoffs=None
    )
    assert sum(t.static_correction for t in every.tasks) == 2
    plain = plan(["through"], ["fe"], [750.0], tmp_path, cases_dir=REPO / "cases")
    assert [t.static_correction for t in plain] == [False, False]  # plan: uncorrected alone
    with pytest.raises(InputError, match="route"):
        turnout.Study.comparison("left")


def test_serial_quick_comparison_and_its_report(tmp_path):
    study = turnout.Study.comparison(
        formulations=["fe", "corunning"], cutoffs=[], quick=True, out=tmp_path
    )
    done = study.run(executor="serial")
    assert done.labels == ["through-fe", "through-corunning"]
    for s in done.summaries:
        result = done.result(s["label"])
        assert result.complete and result.dataset.attrs["label"] == s["label"]
        assert s["cpu_s_per_simulated_s"] > 0 and s["wall_s"] > 0
    assert done.wall_s >= sum(s["wall_s"] for s in done.summaries)
    report = done.report()
    assert report == tmp_path / "report.html"
    text = report.read_text()
    assert "Computational effort" in text and "through-corunning" in text
    for image in Path(tmp_path).glob("*.png"):
        assert image.name in text
    numbers = done.agreement()
    assert numbers == json.loads((tmp_path / "agreement.json").read_text())
    # the quick run is plain line outside the panels: no peaks at the crossing, no targets
    assert numbers["through"]["corunning"]["crossing"]["P1_N"] is None
    assert {c["passed"] for c in numbers["targets"]} == {None}
    assert "through corunning" in dict(agreement_rows(numbers))
    # the same run again gives the same forces
    (again,) = (
        turnout.Study.comparison(
            formulations=["corunning"], cutoffs=[], quick=True, out=tmp_path / "again"
        )
        .run("serial")
        .summaries
    )
    first = done.result("through-corunning").dataset["Q"].values
    assert (turnout.Result.load(again["output"]).dataset["Q"].values == first).all()


def test_quick_comparison_on_a_local_dask_cluster(tmp_path):
    study = turnout.Study.comparison(
        formulations=["fe", "corunning"], cutoffs=[], quick=True, out=tmp_path
    )
    calls = []
    done = study.run(executor="dask", workers=2, progress=lambda d, t: calls.append((d, t)))
    assert done.labels == ["through-fe", "through-corunning"]  # the plan's order
    assert calls[-1] == (2, 2)
    for s in done.summaries:
        assert turnout.Result.load(s["output"]).complete
    assert done.report(tmp_path / "report").name == "report.html"


def test_bad_executors_and_an_unreachable_scheduler(tmp_path):
    study = turnout.Study.comparison(
        formulations=["corunning"], cutoffs=[], quick=True, out=tmp_path
    )
    with pytest.raises(InputError, match="executor"):
        study.run(executor="threads")
    with pytest.raises(InputError, match="workers"):
        study.run(workers=0)
    with pytest.raises(InputError, match=r"scheduler.*running Dask scheduler"):
        study.run(scheduler="tcp://127.0.0.1:9")  # the discard port: nothing listens
    assert not list(tmp_path.iterdir())  # nothing ran


def test_the_route_cases_ship_with_the_package(tmp_path, monkeypatch):
    """``turnout compare`` run outside the repository found no case ("--route = 'through' is
    not allowed", issue 14 item 13): the cases are package data, and the repository's
    ``cases/`` is the same folder (one place)."""
    from importlib import resources

    from typer.testing import CliRunner

    from turnout.cli import app

    shipped = Path(str(resources.files("turnout") / "cases"))
    assert {p.name for p in shipped.glob("*.toml")} >= {"through-160.toml", "diverging-80.toml"}
    assert (REPO / "cases").resolve() == shipped.resolve()
    monkeypatch.chdir(tmp_path)
    study = turnout.Study.comparison("both", ["fe"], [], out=tmp_path / "out")
    assert [Path(t.case.source).parent for t in study.tasks] == [shipped, shipped]
    # the command gets as far as the runs: its workers are checked after the plan is made
    args = ["compare", "--route", "both", "--formulations", "fe", "--cutoffs", "",
            "--executor", "serial", "--workers", "2", "--out", str(tmp_path / "out")]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and "executor" in result.stderr, result.output


def test_a_finished_run_is_read_not_run_again(tmp_path, monkeypatch):
    """A task Dask computes again after its worker was lost (or a study started again) finds
    its complete result on disk, from the same inputs, and reads it."""
    (task,) = plan(["through"], ["corunning"], [], tmp_path, quick=True)
    first = run_task(task)
    assert first["complete"] and not first["reused"]
    written = read_dataset(task.output)
    assert written.attrs[INPUTS_ATTRIBUTE] == inputs_digest(task)

    def no_run(*args, **kwargs):
        raise AssertionError("run again")

    monkeypatch.setattr(study_module, "Simulation", no_run)
    again = run_task(task)  # what Dask calls on the next worker
    assert again == {**first, "reused": True}
    (summary,) = turnout.Study([task], tmp_path).run("serial").summaries
    assert summary["reused"] and summary["cpu_s"] == first["cpu_s"]
    # another case, other code, no reuse asked for: the run is made (here: refused)
    for other, reuse in [(replace(task, case=replace(task.case, distance_m=0.2)), True),
                         (task, False)]:  # fmt: skip
        with pytest.raises(AssertionError, match="run again"):
            run_task(other, reuse)
    with monkeypatch.context() as changed:
        changed.setattr(study_module, "code_digest", lambda: "other code")
        with pytest.raises(AssertionError, match="run again"):
            run_task(task)
    # an interrupted result of the same inputs, or a damaged file, is not read either
    partial = written.assign_attrs(complete=0)
    write_dataset(partial, task.output)
    with pytest.raises(AssertionError, match="run again"):
        run_task(task)
    data = task.output.read_bytes()
    task.output.write_bytes(data[: len(data) // 2])
    with pytest.raises(AssertionError, match="run again"):
        run_task(task)
    monkeypatch.undo()
    rerun = run_task(task)  # replaces the damaged file
    assert not rerun["reused"] and turnout.Result.load(task.output).complete
    assert (read_dataset(task.output)["Q"].values == written["Q"].values).all()

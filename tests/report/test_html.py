"""report.html: offline, the paper's figures and tables, missed targets shown as missed."""

from __future__ import annotations

import json
import re

import pytest
from synthetic_runs import summary, synthetic_run

from turnout.report.agreement import agreement_rows
from turnout.report.effort import cpu_model, effort_rows, machine, total_wall_s
from turnout.report.html import write_report


def test_report_of_the_turnout_runs(tmp_path):
    runs = [
        ("through-fe", synthetic_run("fe"), None),
        ("through-corunning", synthetic_run("corunning", spike=1.3), None),  # P1 +23 %: missed
        # the cut-off study runs the crossing panel only (leading axle 36 m to 50 m)
        ("through-modal-cutoff-750Hz", synthetic_run("modal", start_m=36.0, end_m=50.0), 750.0),
        ("through-modal-cutoff-2000Hz", synthetic_run("modal", start_m=36.0, end_m=50.0), 2000.0),
    ]
    summaries = [summary(ds, label, tmp_path / f"{label}.nc", c) for label, ds, c in runs]
    report = write_report(summaries, tmp_path / "out", wall_s=42.0)
    text = report.read_text()
    images = re.findall(r'<img src="([^"]+)"', text)
    assert images == [
        "through_switch_forces.png", "through_switch_rail_displacement.png",
        "through_crossing_forces.png", "through_crossing_rail_displacement.png",
        "through_cutoff_forces.png",
    ]  # fmt: skip
    for image in images:
        assert (report.parent / image).read_bytes()[:4] == b"\x89PNG"
    assert "<script" not in text and "http" not in text.replace("<!DOCTYPE html>", "")
    assert "Wall time of the whole comparison: 42.0 s" in text
    assert "Sum of the runs' wall times: 52.0 s" in text
    # the targets as a table: corunning's P1 missed, shown in words and classed
    missed = re.findall(r'<tr class="missed">(.*?)</tr>', text)
    assert (
        len(missed) == 1 and "P1 at the crossing, corunning" in missed[0] and "MISSED" in missed[0]
    )
    # corunning P2, its switch peak and RMS of Q over both panels, cut-off P1 and P2
    assert text.count('<tr class="met">') == 6
    numbers = json.loads((report.parent / "agreement.json").read_text())
    assert set(numbers) == {"through", "through cut-off study", "targets", "settings"}
    assert numbers["through"]["corunning"]["relative to fe"]["P1"] > 0.2
    study = numbers["through cut-off study"]["750 Hz"]
    assert study["relative to fe"]["P1"] == pytest.approx(0.0, abs=1e-3)
    assert study["switch transition"]["peak_Q_N"] is None
    # compared with fe where both ran only: the same Q there, so no difference
    assert study["crossing panel"]["rms_dQ_axle1_right_rel"] < 1e-3
    assert any(v.startswith("MISSED") for _, v in agreement_rows(numbers))
    # the switch rail relative to the stock rail, per run, in the numbers and in a table
    relative = numbers["through"]["fe"]["switch-stock displacement"]
    assert relative["switch_rail"] == "straight_switch_rail"
    assert relative["max_lateral_m"] == pytest.approx(0.5e-3 * 85 / 60, rel=1e-3)
    assert "switch rail relative to the stock rail" in text and "+0.71 mm" in text
    # Table 3: the dofs each run recorded (its file's attributes), not the summary's
    assert "<td>1234 FE dofs</td>" in text


def test_the_effort_table_reads_each_formulations_dofs_from_its_file(tmp_path):
    recorded = {
        "fe": {"track_dofs": 24804, "track_dofs_kind": "FE dofs"},
        "modal": {"track_dofs": 3625, "track_dofs_kind": "modes"},
        "corunning": {"track_dofs": 76, "track_dofs_kind": "dofs", "track_dofs_per_wheelset": 19},
    }
    summaries = []
    for name, attrs in recorded.items():
        ds = synthetic_run(name, start_m=27.0, end_m=27.3, per_body=False)
        ds.attrs.update(attrs)
        summaries.append(summary(ds, f"through-{name}", tmp_path / f"{name}.nc"))
    text = write_report(summaries, tmp_path / "out").read_text()
    assert "<th>dofs in the track model</th>" in text
    for cell in ("24804 FE dofs", "3625 modes", "19 per wheelset (76 in all)"):
        assert f"<td>{cell}</td>" in text
    assert "1234 FE dofs" not in text  # the summary's value yields to the file's


def test_report_of_plain_line_runs_without_bodies(tmp_path):
    # like `turnout compare --quick`: short runs off the turnout, no per-body forces
    summaries = [
        summary(synthetic_run(name, start_m=27.0, end_m=27.3, per_body=False), f"through-{name}",
                tmp_path / f"{name}.nc")
        for name in ("fe", "modal")
    ]  # fmt: skip
    report = write_report(summaries, tmp_path)
    text = report.read_text()
    assert "whole run" in text and "not evaluated" in text and "MISSED" not in text
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "through_switch_forces.png", "through_switch_rail_displacement.png",
    ]  # fmt: skip
    numbers = json.loads((tmp_path / "agreement.json").read_text())
    assert numbers["through"]["modal"]["crossing"]["P1_N"] is None
    assert {c["passed"] for c in numbers["targets"]} == {None}


def test_effort_rows_and_the_machine(tmp_path):
    rows = effort_rows([
        {"label": "a", "formulation": "fe", "cutoff_hz": None, "track_dofs": "10 FE dofs",
         "cpu_s_per_simulated_s": 3.14159, "cpu_s": 2.0, "complete": True, "wall_s": 2.5},
        {"label": "b", "formulation": "modal", "cutoff_hz": 750.0,
         "cpu_s_per_simulated_s": 1.0, "cpu_s": 1.0, "complete": False},
    ], {"b": {"n_track_dofs": 24804}})  # fmt: skip
    assert rows[0] == ("a", "fe", "–", "10 FE dofs", "3.1", "2.0", "2.5", "yes")
    assert rows[1][2] == "750" and rows[1][6] == "–" and rows[1][7].startswith("NO")
    assert rows[1][3] == "24804 (the FE model's)"  # a file from before runs recorded theirs
    assert total_wall_s([{"wall_s": 1.0}, {"wall_s": 2.0}]) == 3.0
    assert total_wall_s([{"wall_s": 1.0}, {}]) is None
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Test CPU @ 3 GHz\nflags\t\t: fpu\n")
    assert cpu_model(info) == "Test CPU @ 3 GHz"
    assert cpu_model(tmp_path / "missing") is None
    assert machine(info).startswith("Test CPU @ 3 GHz, ") and " cores, " in machine(info)

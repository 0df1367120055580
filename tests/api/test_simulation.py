"""``turnout.Simulation``: builds the run's parts, runs once to a Result, closes the track (the
co-simulation's worker process) on leaving its block, even when the block fails."""

from __future__ import annotations

import os
from dataclasses import replace
from types import SimpleNamespace

import pytest

import turnout
from turnout.api import simulation as api_simulation
from turnout.errors import InputError, TurnoutError
from turnout.track.options import ModalOptions


class FakeTrack:
    """Stands for a track formulation: counts its closing."""

    closed = 0

    def close(self) -> None:
        self.closed += 1


@pytest.fixture
def fake_engine(monkeypatch):
    """The engine replaced by stand-ins: the façade alone is tested (milliseconds)."""
    track = FakeTrack()
    monkeypatch.setattr(
        api_simulation, "_build", lambda case: SimpleNamespace(case=case, track=track)
    )
    return track


def test_a_coupled_run_to_a_result(short_case, tmp_path):
    calls = []
    with turnout.Simulation(short_case) as sim:
        assert sim.model.dofs.n_dofs > 0 and sim.case.formulation == "fe"
        result = sim.run(progress=lambda done, total: calls.append((done, total)))
        with pytest.raises(TurnoutError, match="runs once"):
            sim.run()
    assert isinstance(result, turnout.Result) and result.complete
    assert calls and calls[-1][0] == calls[-1][1] == short_case.n_steps
    attrs = result.dataset.attrs
    assert attrs["wall_s"] > 0 and attrs["fe_model_dofs"] == sim.model.dofs.n_dofs
    # Table 3's column: fe's own dofs, the FE model's
    assert (attrs["track_dofs"], attrs["track_dofs_kind"]) == (sim.model.dofs.n_dofs, "FE dofs")
    assert attrs["track_dofs_text"] == f"{sim.model.dofs.n_dofs} FE dofs"
    assert result.cpu_s_per_simulated_s > 0
    summary = result.summary()
    assert summary["static_Q_N"] == pytest.approx(54_546, rel=1e-3)
    assert set(summary["max_Q_N"]) == set(result.wheels)
    path = result.save(tmp_path / "run.nc")
    again = turnout.Result.load(path)
    assert (again.dataset["Q"].values == result.dataset["Q"].values).all()


def test_progress_true_reports_lines_with_the_time_left(short_case, capsys):
    with turnout.Simulation(replace(short_case, distance_m=0.1)) as sim:
        sim.run(progress=True)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines and lines[-1].startswith("run fe: 100 %")
    assert all("elapsed" in line for line in lines)


def test_the_case_options_and_distance_from_keywords(fake_engine, short_case, tmp_path):
    sim = turnout.Simulation(short_case, "modal", modal_cutoff_hz=750, distance_m=0.5)
    assert sim.case.options == ModalOptions(modal_cutoff_hz=750.0)
    assert sim.case.distance_m == 0.5
    case_file = tmp_path / "case.toml"
    case_file.write_text('[track]\nformulation = "modal"\noptions = { modal_cutoff_hz = 500 }\n')
    assert turnout.Simulation(str(case_file)).case.options.modal_cutoff_hz == 500.0
    with pytest.raises(InputError, match=r"coupling_hz.*unknown key"):
        turnout.Simulation(case_file, coupling_hz=500)  # modal-complex has it, modal not
    with pytest.raises(InputError, match="case"):
        turnout.Simulation(tmp_path / "missing.toml")


def test_the_block_closes_the_track_even_when_it_fails(fake_engine, short_case):
    with pytest.raises(RuntimeError, match="inside"):
        with turnout.Simulation(short_case) as sim:
            raise RuntimeError("inside")
    assert fake_engine.closed == 1
    sim.close()  # closing again does nothing
    assert fake_engine.closed == 1
    with pytest.raises(TurnoutError, match="closed"):
        sim.run()


def test_a_failing_run_still_closes_the_track(fake_engine, short_case, monkeypatch):
    def fail(parts, progress):
        raise TurnoutError("the engine failed")

    monkeypatch.setattr(api_simulation, "_step", fail)
    with pytest.raises(TurnoutError, match="engine failed"):
        with turnout.Simulation(short_case) as sim:
            sim.run()
    assert fake_engine.closed == 1


def test_the_cosimulation_worker_ends_with_the_block(short_case):
    with pytest.raises(RuntimeError, match="user code"):
        with turnout.Simulation(short_case, "cosim") as sim:
            process = getattr(sim.track.channel, "process", None)
            assert process is not None and process.is_alive()
            pid = process.pid
            raise RuntimeError("user code")
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)

"""Fuzz: broken case TOML files give one clean error naming the file, or a sound case.

Bases: the shipped cases (cases/*.toml: plain line, dipped joint, curve, the turnout's two
routes). Each mutant (tests/fuzz_mutations.py, seeded: values of the wrong type, out of range or
not finite, missing and unknown keys and tables, bad paths, wrong design overrides, bytes that
are not UTF-8, empty files, and the generic line and character mutations) either fails to load
with an :class:`~turnout.errors.InputError` on one line that names the case file (and the line,
for a TOML or encoding error), or loads to a case whose parts a run builds first do: the track
model (with finite, symmetric M, C, K, positive pivots wherever it is supported), the vehicle
on its route geometry and the wheel and rail profiles, each a clean ``InputError`` where they
cannot be made. Anything else fails the test with the mutant's name.

What it found (issue 14), fixed in src: on main before the fix 11 of these 130 mutants failed:
8 with bytes that are not UTF-8 (UnicodeDecodeError), a design override of 1e11 m of turnout
(MemoryError: 745 GiB) and one of 1e308 m of plain line (ValueError from NumPy); in 1,500 the
same kinds (132 UnicodeDecodeErrors, 3 MemoryErrors). A folder given as the case or the design
file was an IsADirectoryError.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fuzz_mutations import case_mutations, mutants
from turnout.contact.profiles import DATA
from turnout.errors import DeckError, InputError
from turnout.fe.assembly import assemble
from turnout.fe.solvers import factorize_stiffness
from turnout.model import load_model
from turnout.simulation.case import load_case
from turnout.simulation.run import profiles_of
from turnout.vehicle import TrackGeometry, VehicleModel, load_vehicle

N_CASES = 130
SEED = 14
CASES = Path(__file__).resolve().parents[1] / "cases"


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """The files the bad paths name: folders named like files, files that are not UTF-8, a
    wheel and a rail profile (given the other way round by some mutants)."""
    where = tmp_path_factory.mktemp("paths")
    (where / "adir.toml").mkdir()
    (where / "adir.inp").mkdir()
    for name in ("latin1.toml", "latin1.inp"):
        (where / name).write_bytes(b"length = 30.0 # V\xe4xel\n*HEADING\n")
    (where / "wheel.prw").write_bytes(Path(str(DATA / "MBench_S1002_v3.prw")).read_bytes())
    (where / "rail.prr").write_bytes(Path(str(DATA / "MBench_UIC60_v3.prr")).read_bytes())
    return where


def one_line(error: Exception, name: str) -> str:
    message = str(error)
    assert isinstance(error, InputError), f"{name}: {type(error).__name__}: {message}"
    assert message and "\n" not in message, f"{name}: not one line: {message!r}"
    return message


class Parts:
    """What a run builds of a case before its first step, each checked once per distinct input
    (the mutants share most of them: the turnout is built a few times, not a hundred)."""

    def __init__(self) -> None:
        self.models: dict[tuple[str, str], Exception | None] = {}

    def model(self, case: Any, name: str) -> None:
        key = (case.model, repr(sorted(case.model_set.items())))
        if key not in self.models:
            try:
                self.models[key] = None
                self._check_model(load_model(case.model, case.model_set), name)
            except InputError as error:
                self.models[key] = error
        if self.models[key] is not None:
            one_line(self.models[key], name)

    @staticmethod
    def _check_model(model: Any, name: str) -> None:
        system = assemble(model)
        for label in ("M", "C", "K"):
            A = getattr(system, label)
            assert np.all(np.isfinite(A.data)), f"{name}: {label} not finite"
            assert abs(A - A.T).max() <= 1e-12 * abs(A).max(), f"{name}: {label} not symmetric"
        for label in ("K", "M"):
            factor = factorize_stiffness(getattr(system, label), model).factor
            held = np.ones(system.n_dofs, dtype=bool)
            held[factor.zero_pivots] = False
            assert np.all(factor.D[held] > 0.0), f"{name}: {label} not positive definite"

    @staticmethod
    def vehicle_and_profiles(case: Any, name: str) -> None:
        try:
            geometry = TrackGeometry(**case.geometry)
            VehicleModel.from_parameters(
                load_vehicle(case.vehicle, case.vehicle_set or None), case.speed_m_per_s, geometry
            )
        except InputError as error:
            one_line(error, name)
        try:
            profiles_of(case)
        except InputError as error:
            one_line(error, name)


def test_broken_case_files_load_cleanly_or_not_at_all(folder, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative paths of a case resolve here: nothing else is hit
    bases = [path.read_bytes() for path in sorted(CASES.glob("*.toml"))]
    parts = Parts()
    started = time.perf_counter()
    outcomes = {"error": 0, "case": 0}
    for name, data in mutants(bases, case_mutations(str(folder)), N_CASES, SEED):
        path = tmp_path / f"{name}.toml"
        path.write_bytes(data)
        try:
            case = load_case(path)
        except Exception as error:
            message = one_line(error, name)
            assert str(path) in message, f"{name}: the file is not named: {message}"
            if isinstance(error, DeckError):
                assert f"{path}:{error.line}:" in message and error.line >= 1, message
            outcomes["error"] += 1
            continue
        parts.model(case, name)
        parts.vehicle_and_profiles(case, name)
        outcomes["case"] += 1
    assert sum(outcomes.values()) == N_CASES >= 100
    assert outcomes["error"] >= 40 and outcomes["case"] >= 20, outcomes
    assert time.perf_counter() - started < 60.0

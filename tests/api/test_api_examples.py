"""``import turnout``: light, its names resolve, and every name's docstring carries an example
that runs (doctest, from the repository's root: the examples read cases/)."""

from __future__ import annotations

import doctest
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import turnout

REPO = Path(__file__).resolve().parents[2]
SLOW = {"Simulation", "Result", "Study", "StudyResult"}
"""Names whose example runs a coupled simulation (tens of seconds)."""
NAMES = sorted(set(turnout.__all__) - {"__version__", "FORMULATIONS"})
MODULES = ["turnout.track.registry", "turnout.progress"]
"""Modules whose docstring carries the example (FORMULATIONS is a tuple: no docstring)."""


def _run_examples(text: str, name: str) -> None:
    assert text and ">>>" in text, f"{name} has no example"
    test = doctest.DocTestParser().get_doctest(text, {"turnout": turnout}, name, None, 0)
    assert any("SKIP" not in str(e.options) for e in test.examples)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    runner = doctest.DocTestRunner(optionflags=flags)
    runner.run(test)
    assert runner.failures == 0, f"the example of {name} fails (see the output above)"


def test_import_turnout_is_light():
    code = (
        "import sys, turnout; print(sorted(m for m in ('numpy', 'xarray', 'numba', 'scipy',"
        " 'matplotlib', 'dask') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_the_exports_resolve_to_what_they_name():
    assert sorted(turnout.__all__) == sorted({*turnout._EXPORTS, "__version__"})
    for name in NAMES:
        value = getattr(turnout, name)
        module = importlib.import_module(turnout._EXPORTS[name])
        assert value is getattr(module, name)
    assert turnout.FORMULATIONS == ("fe", "cosim", "modal", "modal-complex", "corunning")
    with pytest.raises(AttributeError, match="nothing"):
        turnout.nothing  # noqa: B018


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in NAMES]
)
def test_the_example_of_each_name_runs(name, monkeypatch):
    monkeypatch.chdir(REPO)
    _run_examples(getattr(turnout, name).__doc__, name)


@pytest.mark.parametrize("module", MODULES)
def test_the_example_of_the_module_runs(module, monkeypatch):
    monkeypatch.chdir(REPO)
    _run_examples(importlib.import_module(module).__doc__, module)

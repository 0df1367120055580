"""One cache location (issue 14, item 10): ``$TURNOUT_CACHE_DIR`` is where every kind of entry
goes, from every command (``turnout modes`` caches by default too); ``--cache-dir`` and a
modal formulation's ``cache_dir`` option move the whole cache of that command or run, in the
same layout; nothing is cached in the home folder or the working folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from turnout import cache
from turnout.cli import app

SHORT = ["--set", "length=6", "--fmax", "300", "--json"]
runner = CliRunner()


@pytest.fixture
def places(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, Path]:
    """A cache root, a home folder and a working folder of their own, all empty."""
    out = {name: tmp_path / name for name in ("cache", "home", "work")}
    for folder in out.values():
        folder.mkdir()
    monkeypatch.setenv("TURNOUT_CACHE_DIR", str(out["cache"]))
    monkeypatch.setenv("HOME", str(out["home"]))
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.chdir(out["work"])
    return out


def files(folder: Path) -> list[Path]:
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def kinds_under(root: Path) -> set[str]:
    """The kinds of the entries under ``root``, each checked to lie in its kind's folder."""
    found = set()
    for path in files(root):
        version, kind, name = path.parts
        assert version == f"v{cache.CACHE_FORMAT}" and name.startswith(f"{kind}-"), path
        assert name.endswith(".entry"), path
        found.add(kind)
    return found


def _modes(*extra: str, out: Path) -> dict[str, Any]:
    result = runner.invoke(app, ["modes", *SHORT, "--out", str(out), *extra])
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


def test_every_kind_from_commands_and_builders_goes_under_turnout_cache_dir_only(
    places: dict[str, Path], tmp_path: Path
) -> None:
    from turnout.contact.fastsim_table import FastsimGrid, cached_fastsim_table
    from turnout.contact.profiles import manchester_rail, manchester_wheel
    from turnout.contact.sampling import sample
    from turnout.contact.table import cached_table
    from turnout.design import PlainLineDesign
    from turnout.fe.assembly import assemble
    from turnout.model import build_plain_line
    from turnout.track.corunning_tuning import cached_tuning
    from turnout.track.damping_tuning import tuned_damping_law
    from turnout.track.modal import ModalSuperposition
    from turnout.track.modal_complex import cached_complex_modes

    done = _modes(out=tmp_path / "results")  # caches the modes, no --cache-dir needed
    assert kinds_under(places["cache"]) == {"modes"}
    again = _modes(out=tmp_path / "results")
    assert again["frequencies_hz"] == done["frequencies_hz"]
    assert len(files(places["cache"])) == 1  # read back, not stored twice

    model = build_plain_line(PlainLineDesign(length=6.0))
    matrices = assemble(model)
    track = ModalSuperposition(model, 1e-4, cutoff_hz=300.0, matrices=matrices)  # the same modes
    assert len(files(places["cache"])) == 1
    tuned_damping_law(track, matrices)
    omega = 2 * np.pi * track.frequencies_hz[:6]
    cached_complex_modes(omega, np.diag(0.05 * omega))
    wheel, rail = sample(manchester_wheel(), 5e-5), sample(manchester_rail(), 5e-5)
    cached_table(wheel, rail, (-0.015, -0.005), n_phi=5)
    cached_fastsim_table(grid=FastsimGrid(n_ab=2, n_s=2, n_theta=2, n_psi=2, n_strips=5))
    cached_tuning(model, rails=["left_rail"], positions=np.array([3.0]), matrices=matrices,
                  n_frequencies=8)  # fmt: skip
    assert kinds_under(places["cache"]) == set(cache.KINDS)
    assert files(places["home"]) == [] and files(places["work"]) == []


def test_cache_dir_moves_the_whole_cache_of_the_command(
    places: dict[str, Path], tmp_path: Path
) -> None:
    elsewhere = tmp_path / "elsewhere"
    _modes("--cache-dir", str(elsewhere), out=tmp_path / "results")
    assert kinds_under(elsewhere) == {"modes"}
    assert files(places["cache"]) == [] and files(places["home"]) == []
    assert cache.cache_root() == places["cache"]  # only for that command
    # the same layout: $TURNOUT_CACHE_DIR pointed there finds the entry
    with cache.root_at(elsewhere):
        (info,) = [k for k in cache.cache_info() if k.kind == "modes"]
    assert info.entries == 1


def test_a_modal_formulations_cache_dir_is_the_root_of_its_whole_run(
    places: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from turnout.api import simulation
    from turnout.design import PlainLineDesign
    from turnout.model import build_plain_line
    from turnout.simulation.case import Case
    from turnout.track.registry import build_formulation

    mine = tmp_path / "mine"
    model = build_plain_line(PlainLineDesign(length=6.0))
    track = build_formulation(
        "modal", model, 1e-4, {"modal_cutoff_hz": 300.0, "cache_dir": str(mine)}
    )
    assert track.frequencies_hz.size > 0
    assert kinds_under(mine) == {"modes"} and files(places["cache"]) == []
    # a run builds its contact tables, tunings and track under the option's root
    seen: list[Path] = []
    monkeypatch.setattr(simulation, "build_simulation", lambda _: seen.append(cache.cache_root()))
    simulation._build(Case(formulation="modal", options={"cache_dir": str(mine)}))
    simulation._build(Case(formulation="fe"))
    assert seen == [mine, places["cache"]]


def test_nothing_but_the_cache_root_is_written_by_a_command_in_a_fresh_process(
    tmp_path: Path,
) -> None:
    """The command as a user runs it, with a home folder of its own: the entry lies under
    $TURNOUT_CACHE_DIR; in the home folder only matplotlib's own font cache (its first import
    writes it there; its place is MPLCONFIGDIR's, a user's setting, not turnout's)."""
    root, home, out = tmp_path / "cache", tmp_path / "home", tmp_path / "results"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XDG_", "MPLCONFIG"))}
    env.update(HOME=str(home), TURNOUT_CACHE_DIR=str(root))
    done = subprocess.run(
        [sys.executable, "-m", "turnout.cli", "modes", *SHORT, "--out", str(out)],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert kinds_under(root) == {"modes"}
    assert all(p.parts[:2] == (".cache", "matplotlib") for p in files(home)), files(home)
    assert {p.name for p in tmp_path.iterdir()} == {"cache", "home", "results"}

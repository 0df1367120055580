"""Every kind of cache entry heals (issue 14, item 9): a truncated, empty, flipped or garbage
entry of each kind is detected on read, warned about once (naming the file), rebuilt, and
replaced where it lies, so that the next call reads it (no warning, no rebuild).

Each kind goes through the cached function its callers use (modes, complex modes, contact and
FASTSIM tables, co-running and section tunings, the tuned modal damping law), on small inputs
so that the real builder runs, except for the tunings (~1 s and ~3 s): the section tuning is
made once and stands for its builder (counted), the co-running one is tuned again for real on
the first damage only. numba's cache: tests/test_jit_cache.py."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp

from turnout import cache
from turnout.cache import CacheWarning

DAMAGES: dict[str, Callable[[bytes], bytes]] = {
    "truncated": lambda data: data[: len(data) // 2],
    "zero bytes": lambda data: b"",
    "flipped byte": lambda data: data[:-1] + bytes([data[-1] ^ 0x10]),  # in the payload
    "garbage": lambda data: np.random.default_rng(7).bytes(len(data)),
}


@dataclass
class Kind:
    """How one kind is built through its cache (into ``folder``), what computes it (counted:
    ``module.name``) and how two results are compared."""

    kind: str
    build: Callable[[Path], Any]
    builder: tuple[Any, str]
    same: Callable[[Any, Any], None]


def _equal(a: Any, b: Any) -> None:
    np.testing.assert_array_equal(a, b)


# -- the kinds ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def line() -> tuple[Any, Any]:
    from turnout.design import PlainLineDesign
    from turnout.fe.assembly import assemble
    from turnout.model import build_plain_line

    model = build_plain_line(PlainLineDesign(length=6.0))
    return model, assemble(model)


def _pencil(n: int = 30) -> tuple[Any, Any]:
    K = sp.diags([np.full(n - 1, -1.0), np.full(n, 2.0), np.full(n - 1, -1.0)], [-1, 0, 1])
    return (K * 4e6).tocsr(), sp.identity(n, format="csr")


def _modes() -> Kind:
    from turnout.analysis import modal

    K, M = _pencil()
    return Kind(
        "modes",
        lambda folder: modal.cached_eigenmodes_below(K, M, 300.0, folder),
        (modal, "eigenmodes_below"),
        lambda a, b: _equal(a.shapes, b.shapes),
    )


def _complex_modes() -> Kind:
    from turnout.track import modal_complex

    omega = 2 * np.pi * np.array([50.0, 120.0, 300.0, 700.0])
    D = np.diag(0.05 * omega) + 3.0 * (1 - np.eye(4))
    return Kind(
        "complex-modes",
        lambda folder: modal_complex.cached_complex_modes(omega, D, folder),
        (modal_complex, "complex_modes"),
        lambda a, b: _equal(a.shapes, b.shapes),
    )


def _contact_table() -> Kind:
    from turnout.contact import table
    from turnout.contact.profiles import manchester_rail, manchester_wheel
    from turnout.contact.sampling import sample

    wheel, rail = sample(manchester_wheel(), 5e-5), sample(manchester_rail(), 5e-5)
    return Kind(
        "contact",
        lambda folder: table.cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=folder),
        (table, "build_table"),
        lambda a, b: _equal(a.data, b.data),
    )


def _fastsim_table() -> Kind:
    from turnout.contact import fastsim_table as ft

    grid = ft.FastsimGrid(n_ab=2, n_s=2, n_theta=2, n_psi=2, n_strips=5, n_cells=5)
    return Kind(
        "contact",
        lambda folder: ft.cached_fastsim_table(grid=grid, cache_dir=folder),
        (ft, "build_fastsim_table"),
        lambda a, b: _equal(a.data, b.data),
    )


@pytest.fixture(scope="module")
def tuning(line: tuple[Any, Any]) -> Any:
    from turnout.track.corunning_tuning import tune_corunning

    model, matrices = line
    return tune_corunning(model, rails=["left_rail"], positions=AT, matrices=matrices, **FEW)


AT, FEW = np.array([3.0]), {"n_frequencies": 8}


def _corunning_tuning(line: tuple[Any, Any], tuned: Any, mp: Any) -> Kind:
    """Tuned for real when ``tuned`` is None, else ``tuned`` stands for the tuning (~1 s)."""
    from turnout.track import corunning_tuning as ct

    model, matrices = line
    if tuned is not None:
        mp.setattr(ct, "tune_corunning", lambda *args, **kw: tuned)
    return Kind(
        "corunning",
        lambda folder: ct.cached_tuning(
            model, rails=["left_rail"], positions=AT, matrices=matrices, cache_dir=folder, **FEW
        ),
        (ct, "tune_corunning"),
        lambda a, b: _equal(a.rail("left_rail").parameters, b.rail("left_rail").parameters),
    )


@pytest.fixture(scope="module")
def section(line: tuple[Any, Any]) -> tuple[Any, Any]:
    from turnout.track.corunning_section import SectionSlots
    from turnout.track.corunning_section_tuning import tune_section

    model, matrices = line
    x, a = np.array([2.7, 3.0]), 0.75
    body = np.tile([0, -1, 1, -1], (x.size, 1))
    lateral = np.tile([-a, -a, a, a], (x.size, 1)).astype(float)
    slots = SectionSlots(
        x, np.column_stack([x, x]), body, lateral, ("left_rail", "right_rail"), a, "through"
    )
    return slots, tune_section(model, slots, matrices=matrices, n_frequencies=6)


def _section_tuning(line: tuple[Any, Any], section: tuple[Any, Any], mp: Any) -> Kind:
    from turnout.track import corunning_section_tuning as cst

    model, matrices = line
    slots, tuned = section
    mp.setattr(cst, "tune_section", lambda *args, **kw: tuned)  # ~3 s: built once, above
    return Kind(
        "corunning",
        lambda folder: cst.cached_section_tuning(
            model, slots, matrices=matrices, cache_dir=str(folder), n_frequencies=6
        ),
        (cst, "tune_section"),
        lambda a, b: _equal(a.rows, b.rows),
    )


@pytest.fixture(scope="module")
def modal_track(line: tuple[Any, Any], tmp_path_factory: pytest.TempPathFactory) -> Any:
    from turnout.track.modal import ModalSuperposition

    model, matrices = line
    modes = tmp_path_factory.mktemp("modes")
    return ModalSuperposition(model, 1e-4, cutoff_hz=300.0, matrices=matrices, cache_dir=modes)


def _modal_damping(line: tuple[Any, Any], track: Any) -> Kind:
    from turnout.track import damping_tuning as dt

    _, matrices = line
    return Kind(
        "modal-damping",
        lambda folder: dt.tuned_damping_law(track, matrices, folder),
        (dt, "fit_damping_law"),
        lambda a, b: _equal(a.law.damping_ratio, b.law.damping_ratio),
    )


KINDS = ["modes", "complex-modes", "contact", "fastsim", "corunning", "section", "damping"]


@pytest.fixture
def kind(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Kind:
    name = request.param
    if name in ("corunning", "section", "damping"):
        line = request.getfixturevalue("line")
    if name == "section":
        return _section_tuning(line, request.getfixturevalue("section"), monkeypatch)
    if name == "corunning":  # tuned again for real once, on the first damage
        real = request.node.callspec.params["damage"] == next(iter(DAMAGES))
        tuned = None if real else request.getfixturevalue("tuning")
        return _corunning_tuning(line, tuned, monkeypatch)
    if name == "damping":
        return _modal_damping(line, request.getfixturevalue("modal_track"))
    simple = {
        "modes": _modes,
        "complex-modes": _complex_modes,
        "contact": _contact_table,
        "fastsim": _fastsim_table,
    }
    return simple[name]()


def _counted(monkeypatch: pytest.MonkeyPatch, kind: Kind) -> list[int]:
    module, name = kind.builder
    real = getattr(module, name)
    calls: list[int] = []

    def counting(*args: Any, **kw: Any) -> Any:
        calls.append(1)
        return real(*args, **kw)

    monkeypatch.setattr(module, name, counting)
    return calls


def _quietly(build: Callable[[], Any]) -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        return build()


# -- the tests ---------------------------------------------------------------------------------
@pytest.mark.parametrize("damage", list(DAMAGES))
@pytest.mark.parametrize("kind", KINDS, indirect=True)
def test_a_damaged_entry_is_warned_about_once_rebuilt_and_replaced(
    kind: Kind, damage: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "cache"
    first = kind.build(folder)
    (entry,) = folder.glob(f"{kind.kind}-*.entry")
    damaged = DAMAGES[damage](entry.read_bytes())
    entry.write_bytes(damaged)
    calls = _counted(monkeypatch, kind)
    with pytest.warns(CacheWarning) as caught:
        again = kind.build(folder)
    ours = [w for w in caught if issubclass(w.category, CacheWarning)]
    assert len(ours) == 1 and str(entry) in str(ours[0].message), [str(w.message) for w in ours]
    kind.same(again, first)
    assert calls == [1]  # rebuilt once
    assert entry.read_bytes() != damaged
    kind.same(_quietly(lambda: kind.build(folder)), first)  # replaced: read back, no warning
    assert calls == [1]
    assert sorted(p.name for p in folder.iterdir()) == [entry.name]  # no temporaries


def test_modes_of_another_shape_are_replaced_not_recomputed_on_every_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The bug of item 9: a modes entry that read back whole but with shapes that do not fit
    was recomputed and never overwritten (its cut-off was high enough), so every run paid the
    ~15 minutes again."""
    kind = _modes()
    first = kind.build(tmp_path)
    (entry,) = tmp_path.glob("modes-*.entry")
    key = cache.matrix_hash(*_pencil())
    bad = {"frequencies_hz": first.frequencies_hz, "shapes": first.shapes[:-1]}
    cache.store("modes", key, bad, {"complete_below_hz": 1e9}, tmp_path)  # checksum valid
    calls = _counted(monkeypatch, kind)
    with pytest.warns(CacheWarning, match="content unusable.*mode shapes"):
        kind.same(kind.build(tmp_path), first)
    kind.same(_quietly(lambda: kind.build(tmp_path)), first)
    assert calls == [1]
    assert [p.name for p in tmp_path.iterdir()] == [entry.name]


def test_an_entry_that_is_a_folder_or_unreadable_is_a_miss_with_a_warning(tmp_path: Path) -> None:
    path = cache.entry_path("contact", "c", tmp_path)
    path.mkdir(parents=True)
    with pytest.warns(CacheWarning, match="unreadable"):
        assert cache.load("contact", "c", tmp_path) is None
    with pytest.warns(CacheWarning, match="cannot write"):
        assert cache.store("contact", "c", {"a": np.zeros(3)}, folder=tmp_path) is None


def test_a_damaged_saved_tuning_table_is_one_input_error_naming_it(
    tmp_path: Path, line: tuple[Any, Any]
) -> None:
    """A truncated or empty tuning table given as ``table`` was a raw BadZipFile (empty: EOFError,
    which the command line printed as "error: aborted")."""
    from turnout.errors import InputError
    from turnout.track.corunning import CoRunning
    from turnout.track.corunning_wheelset import WheelsetCoRunning

    saved = tmp_path / "tuning.npz"
    np.savez(saved, a=np.arange(1000.0))
    data = saved.read_bytes()
    for damaged in (data[: len(data) // 2], b"", b"garbage" * 10):
        saved.write_bytes(damaged)
        for make in (CoRunning, WheelsetCoRunning):
            with pytest.raises(InputError, match=r"table = .*tuning\.npz.*damaged"):
                make(line[0], 1e-5, table=saved)
    saved.write_bytes(data)  # a whole .npz, but not a table
    with pytest.raises(InputError, match=r"table = .*tuning\.npz.*table written by"):
        CoRunning(line[0], 1e-5, table=saved)


@pytest.mark.filterwarnings("default::turnout.cache.CacheWarning")  # as a user sees it
def test_the_command_line_says_one_warning_line_and_the_next_run_is_clean(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from typer.testing import CliRunner

    from turnout.cli import app

    monkeypatch.setenv("TURNOUT_CACHE_DIR", str(tmp_path / "cache"))
    command = ["modes", "--set", "length=6", "--fmax", "300", "--json", "--out", str(tmp_path)]
    runner = CliRunner()
    assert runner.invoke(app, command).exit_code == 0
    (entry,) = (tmp_path / "cache").rglob("modes-*.entry")
    entry.write_bytes(b"")
    damaged = runner.invoke(app, command)
    assert damaged.exit_code == 0, damaged.stderr
    (line,) = damaged.stderr.strip().splitlines()
    assert line == f"warning: turnout cache: {entry}: empty (zero bytes); removed, the" \
        " result is computed again"  # fmt: skip
    clean = runner.invoke(app, command)
    assert clean.exit_code == 0 and clean.stderr == "" and clean.stdout == damaged.stdout

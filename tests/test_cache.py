"""The disk cache (turnout.cache): round trip, damage detection, keys, LRU eviction, housekeeping,
and the ``turnout cache`` commands. Every test runs on its own cache root under tmp_path."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from turnout import cache
from turnout.cli import app
from turnout.errors import InputError

ARRAYS = {
    "shapes": np.arange(12.0).reshape(3, 4),
    "eigenvalues": np.array([1 + 2j, -3.5j]),
    "index": np.array([3, -1], dtype=np.int64),
    "mask": np.array([True, False]),
    "names": np.array(["left_rail", "x"]),
    "scalar": np.array(2.5),
    "empty": np.empty((0, 3)),
}


@pytest.fixture(autouse=True)
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "root"
    monkeypatch.setenv("TURNOUT_CACHE_DIR", str(folder))
    monkeypatch.delenv("TURNOUT_CACHE_MAX_GB", raising=False)
    monkeypatch.setattr(cache, "_max_gb_override", None)
    return folder


def assert_same(arrays: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    assert list(arrays) == list(expected)
    for name, a in expected.items():
        assert arrays[name].dtype == a.dtype and arrays[name].shape == a.shape, name
        np.testing.assert_array_equal(arrays[name], a)


def test_round_trip_in_the_kind_folder_under_the_root(root: Path) -> None:
    path = cache.store("modes", "content", ARRAYS, {"complete_below_hz": 2000.0})
    assert path.parent == root / f"v{cache.CACHE_FORMAT}" / "modes" == cache.kind_folder("modes")
    assert path == cache.entry_path("modes", "content")
    entry = cache.load("modes", "content")
    assert entry is not None and entry.meta == {"complete_below_hz": 2000.0}
    assert_same(entry.arrays, ARRAYS)
    assert cache.peek("modes", "content") == {"complete_below_hz": 2000.0}
    # an entry refused on its metadata is a miss that stays in place, its arrays unread
    assert cache.load("modes", "content", accept=lambda m: m["complete_below_hz"] > 3e3) is None
    assert path.is_file()
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporaries left


def test_a_given_folder_replaces_the_kind_folder(tmp_path: Path, root: Path) -> None:
    folder = tmp_path / "mine"
    cache.store("contact", "c", ARRAYS, folder=folder)
    cache.store("modes", "c", ARRAYS, folder=folder)  # kinds may share a given folder
    assert len(list(folder.glob("*.entry"))) == 2 and not root.exists()
    entry = cache.load("contact", "c", folder)
    assert entry is not None
    assert_same(entry.arrays, ARRAYS)
    assert cache.load("contact", "c") is None  # not in the default folder


def test_object_arrays_are_refused() -> None:
    with pytest.raises(InputError, match="objects"):
        cache.store("modes", "c", {"bad": np.array([None, 1], dtype=object)})


# -- damage ------------------------------------------------------------------------------------
def _offset(data: bytes, where: str) -> int:
    header_end = data.index(b"\n", len(b"turnout-cache\n")) + 1
    checksum_end = data.index(b"\n", header_end) + 1
    return {
        "magic": 3,
        "header": data.index(b'"kind"'),
        "header value": data.index(b"2000.5") + 5,  # 2000.4: still a valid header
        "checksum": header_end + 10,
        "payload": checksum_end + 17,
        "last byte": len(data) - 1,
    }[where]


@pytest.mark.parametrize(
    ("where", "problem"),
    [
        ("magic", "not a turnout cache entry"),
        ("header", "garbled header"),
        ("header value", "checksum mismatch"),
        ("checksum", "checksum mismatch"),
        ("payload", "checksum mismatch"),
        ("last byte", "checksum mismatch"),
    ],
)
def test_a_flipped_byte_is_detected_warned_about_and_the_entry_rebuilt(
    where: str, problem: str
) -> None:
    path = cache.store("modes", "c", ARRAYS, {"cutoff": 2000.5})
    data = bytearray(path.read_bytes())
    data[_offset(bytes(data), where)] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.warns(cache.CacheWarning, match=problem) as caught:
        assert cache.load("modes", "c") is None
    assert str(path) in str(caught[0].message)
    assert not path.exists()  # removed: the next call does not warn again
    assert cache.load("modes", "c") is None
    cache.store("modes", "c", ARRAYS, {"cutoff": 2000.5})  # rebuilt by the caller
    entry = cache.load("modes", "c")
    assert entry is not None
    assert_same(entry.arrays, ARRAYS)


@pytest.mark.parametrize("keep", [0, 10, 200, -1, -200])
def test_a_truncated_entry_is_detected(keep: int) -> None:
    path = cache.store("corunning", "c", ARRAYS)
    data = path.read_bytes()
    path.write_bytes(data[:keep])
    with pytest.warns(cache.CacheWarning, match="corunning-.*entry"):
        assert cache.load("corunning", "c") is None
    assert not path.exists()


def test_a_longer_or_foreign_file_is_detected() -> None:
    path = cache.store("contact", "c", ARRAYS)
    path.write_bytes(path.read_bytes() + b"\0")
    with pytest.warns(cache.CacheWarning, match="length"):
        assert cache.load("contact", "c") is None
    np.savez(path.with_suffix(".npz"), **ARRAYS)  # an old-style file under the entry's name
    path.with_suffix(".npz").rename(path)
    with pytest.warns(cache.CacheWarning, match="not a turnout cache entry"):
        assert cache.load("contact", "c") is None
    # a valid entry copied under another key's name is foreign too
    other = cache.store("contact", "other", ARRAYS)
    other.rename(path)
    with pytest.warns(cache.CacheWarning, match="another format, kind or key"):
        assert cache.load("contact", "c") is None


# -- keys --------------------------------------------------------------------------------------
def test_other_content_kind_or_format_version_misses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "given"
    cache.store("modes", "c", ARRAYS, folder=folder)
    cache.store("modes", "c", ARRAYS)
    assert cache.load("modes", "c", folder) is not None
    assert cache.load("modes", "d", folder) is None
    assert cache.load("complex-modes", "c", folder) is None
    monkeypatch.setattr(cache, "CACHE_FORMAT", cache.CACHE_FORMAT + 1)
    assert cache.load("modes", "c", folder) is None  # the key holds the format version
    assert cache.load("modes", "c") is None  # and the default layout's folder is another
    assert cache.kind_folder("modes").parent.name == f"v{cache.CACHE_FORMAT}"


def test_content_digests_depend_on_values_only() -> None:
    a = np.arange(6.0).reshape(2, 3)
    assert cache.array_digest(a) == cache.array_digest(np.asfortranarray(a))
    assert cache.array_digest(a) == cache.array_digest(a.astype(">f8"))
    assert cache.array_digest(a) != cache.array_digest(a.reshape(3, 2))
    assert cache.array_digest(a) != cache.array_digest(a + 1e-15 * a.max())
    assert cache.array_digest(a, a) != cache.array_digest(a)
    assert cache.digest("ab", "c") != cache.digest("a", "bc")
    assert len(cache.matrix_hash(np.eye(3))) == 64


def test_unknown_kind_is_an_input_error() -> None:
    with pytest.raises(InputError, match="kind"):
        cache.store("shapes", "c", ARRAYS)
    with pytest.raises(InputError, match="one of modes, complex-modes, corunning, contact"):
        cache.clear_cache("mode")


# -- size limit --------------------------------------------------------------------------------
def test_size_limit_from_environment_and_programmatically(monkeypatch: pytest.MonkeyPatch) -> None:
    assert cache.max_bytes() == 4_000_000_000
    monkeypatch.setenv("TURNOUT_CACHE_MAX_GB", "0.5")
    assert cache.max_bytes() == 500_000_000
    cache.set_max_gb(2.0)
    assert cache.max_bytes() == 2_000_000_000
    cache.set_max_gb(None)
    assert cache.max_bytes() == 500_000_000
    for bad in ("lots", "-1", "0", "nan"):
        monkeypatch.setenv("TURNOUT_CACHE_MAX_GB", bad)
        with pytest.raises(InputError, match="TURNOUT_CACHE_MAX_GB"):
            cache.max_bytes()
    with pytest.raises(InputError, match="gigabytes"):
        cache.set_max_gb(0.0)


def _entry(kind: str, name: str, age_s: float) -> Path:
    path = cache.store(kind, name, {"data": np.full(1000, 1.0)})
    past = time.time() - age_s
    os.utime(path, (past, past))
    return path


def test_eviction_removes_the_least_recently_read_first_across_kinds() -> None:
    a = _entry("modes", "a", 400.0)
    b = _entry("contact", "b", 300.0)
    c = _entry("corunning", "c", 200.0)
    size = a.stat().st_size
    assert cache.load("modes", "a") is not None  # read: now the most recent
    cache.set_max_gb(3.5 * size / 1e9)
    d = _entry("complex-modes", "d", 0.0)
    assert not b.exists() and a.exists() and c.exists() and d.exists()
    assert sum(k.entries for k in cache.cache_info()) == 3
    e = cache.store("contact", "e", {"data": np.full(1000, 2.0)})
    assert not c.exists() and {p.exists() for p in (a, d, e)} == {True}


def test_the_entry_just_written_is_never_evicted() -> None:
    old = _entry("modes", "old", 100.0)
    cache.set_max_gb(1e-9)  # 1 byte: smaller than any entry
    new = cache.store("modes", "new", {"data": np.zeros(10)})
    assert new.exists() and not old.exists()
    assert cache.load("modes", "new") is not None


def test_eviction_in_a_given_folder_stays_in_that_folder(tmp_path: Path) -> None:
    outside = _entry("modes", "outside", 100.0)
    cache.set_max_gb(1e-9)
    folder = tmp_path / "given"
    first = cache.store("modes", "first", {"data": np.zeros(10)}, folder=folder)
    cache.store("modes", "second", {"data": np.zeros(10)}, folder=folder)
    assert outside.exists() and not first.exists()


# -- housekeeping ------------------------------------------------------------------------------
def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()  # reaped: its pid names no process
    return child.pid


def test_temporaries_of_dead_writers_are_swept_and_live_ones_kept() -> None:
    folder = cache.kind_folder("contact")
    folder.mkdir(parents=True)
    name = cache.entry_path("contact", "c").name
    dead = folder / f".{name}.{_dead_pid()}.0123abcd.tmp"
    live = folder / f".{name}.{os.getpid()}.89abcdef.tmp"
    other = folder / "notes.tmp"
    for path in (dead, live, other):
        path.write_bytes(b"partial")
    assert cache.load("contact", "c") is None  # opening the folder sweeps it
    assert not dead.exists() and live.exists() and other.exists()
    dead.write_bytes(b"partial")
    os.utime(dead, (0, 0))
    cache.store("contact", "c", ARRAYS)  # and so does writing
    assert not dead.exists() and live.exists()


def test_info_and_clear(root: Path) -> None:
    legacy = root / "modes" / "0123.npz"  # the layout before the format-versioned folder
    legacy.parent.mkdir(parents=True)
    legacy.write_bytes(b"legacy modes")
    sizes = {
        "modes": cache.store("modes", "m", ARRAYS).stat().st_size,
        "contact": sum(cache.store("contact", c, ARRAYS).stat().st_size for c in "xy"),
    }
    info = {k.kind: k for k in cache.cache_info()}
    assert list(info) == list(cache.KINDS)
    assert (info["modes"].entries, info["modes"].bytes) == (1, sizes["modes"])
    assert (info["contact"].entries, info["contact"].bytes) == (2, sizes["contact"])
    assert info["corunning"].entries == 0 and info["corunning"].folder == root / "v2" / "corunning"
    assert cache.clear_cache("contact") == cache.Cleared(2, sizes["contact"])
    assert cache.load("modes", "m") is not None
    assert cache.clear_cache() == cache.Cleared(1, sizes["modes"])
    assert sum(k.entries for k in cache.cache_info()) == 0
    assert legacy.read_bytes() == b"legacy modes"  # never touched


# -- the command line --------------------------------------------------------------------------
runner = CliRunner()


def test_cli_info_and_clear(root: Path) -> None:
    size = cache.store("contact", "x", ARRAYS).stat().st_size
    result = runner.invoke(app, ["cache", "info", "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["folder"] == str(root / "v2") and data["max_bytes"] == 4_000_000_000
    assert (data["entries"], data["bytes"]) == (1, size)
    kinds = {k["kind"]: k for k in data["kinds"]}
    assert kinds["contact"]["entries"] == 1 and kinds["modes"]["bytes"] == 0
    table = runner.invoke(app, ["cache", "info"])
    assert table.exit_code == 0 and "contact" in table.stdout and "1 entries" in table.stdout
    result = runner.invoke(app, ["cache", "clear", "--kind", "contact", "--json"])
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == {"kind": "contact", "entries": 1, "bytes": size}
    assert cache.load("contact", "x") is None


@pytest.mark.parametrize(
    ("args", "parameter"),
    [(["cache", "clear", "--kind", "shapes"], "kind"), (["cache", "info"], "TURNOUT_CACHE_MAX_GB")],
)
def test_cli_bad_input_is_one_line_and_exit_2(
    args: list[str], parameter: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("TURNOUT_CACHE_MAX_GB", "many")
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and parameter in lines[0]

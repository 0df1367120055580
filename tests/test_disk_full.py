"""A full disk (issue 14, item 8) and a cache that cannot be written (item 5): a result that does
not fit is one line naming the file and the space it needs, exit 1, no traceback and no crash
(h5py meeting a full disk halfway through a file crashed the interpreter: rc 139); a cache
write that fails is one warning and the run goes on.

A full disk is simulated by a file system with little free (``shutil.disk_usage``) or by the
write raising ENOSPC; one test fills a real 8 kB tmpfs where the system allows it."""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
import warnings
from collections import namedtuple
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from turnout import cache
from turnout.cli import app
from turnout.errors import DiskFullError
from turnout.results import netcdf

Usage = namedtuple("Usage", "total used free")
runner = CliRunner()
MODES = ["modes", "--set", "length=6", "--fmax", "300", "--json"]


def _free(monkeypatch: pytest.MonkeyPatch, free: int, under: Path | None = None) -> None:
    """The disk has ``free`` bytes (only below ``under``, where given)."""
    real = shutil.disk_usage

    def usage(path: Any) -> Any:
        if under is None or Path(path).resolve().is_relative_to(under.resolve()):
            return Usage(10**9, 10**9 - free, free)
        return real(path)

    monkeypatch.setattr(shutil, "disk_usage", usage)


def _no_space(*args: Any, **kw: Any) -> Any:
    raise OSError(errno.ENOSPC, "No space left on device")


DATASET = xr.Dataset({"q": ("t", np.linspace(0.0, 1.0, 50_000))})


def test_a_netcdf_result_that_does_not_fit_is_refused_before_it_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _free(monkeypatch, 1000)
    target = tmp_path / "run.nc"
    with pytest.raises(DiskFullError) as caught:
        netcdf.write_dataset(DATASET, target)
    message = str(caught.value)
    assert message.startswith(f"{target}: no space left on the disk (it needs ~")
    assert message.endswith(", 1 kB free)") and caught.value.needed > DATASET.nbytes
    assert isinstance(caught.value, OSError) and caught.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # no temporary left


@pytest.mark.parametrize("engine", ["in memory", "hdf5"])
def test_a_write_meeting_a_full_disk_names_the_result_not_its_temporary(
    engine: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if engine == "hdf5":  # a result above the in-memory limit: HDF5 writes it, h5py's OSError
        monkeypatch.setattr(netcdf, "IN_MEMORY_BYTES", 0)

        def hdf5_full(*args: Any, **kw: Any) -> None:
            raise OSError(errno.ENOSPC, "Can't synchronously write data (errno = 28, ...)")

        monkeypatch.setattr(xr.Dataset, "to_netcdf", hdf5_full)
    else:
        monkeypatch.setattr(Path, "write_bytes", _no_space)
    target = tmp_path / "run.nc"
    with pytest.raises(DiskFullError, match=rf"^{target}: no space left on the disk \(it needs"):
        netcdf.write_dataset(DATASET, target)
    assert list(tmp_path.iterdir()) == []


def test_a_figure_meeting_a_full_disk_names_the_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from matplotlib.figure import Figure

    from turnout.plots import save_png

    monkeypatch.setattr(Figure, "savefig", _no_space)
    with pytest.raises(DiskFullError, match=rf"^{tmp_path / 'q.png'}: no space left"):
        save_png(Figure(), tmp_path / "q.png")
    assert list(tmp_path.iterdir()) == []


def test_the_command_says_one_line_and_exits_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _free(monkeypatch, 2000, under=tmp_path / "results")
    out = tmp_path / "results"
    result = runner.invoke(app, ["stiffness", "--set", "length=6", "--out", str(out), "--json"])
    assert result.exit_code == 1
    (line,) = result.stderr.strip().splitlines()
    target = out / "stiffness_left_rail_z.nc"
    assert line.startswith(f"error: {target}: no space left on the disk (it needs ~"), line
    assert line.endswith(" kB, 2 kB free)") and "Traceback" not in result.output
    assert not target.exists()


def _tmpfs_works() -> bool:
    if shutil.which("unshare") is None or sys.platform != "linux":
        return False
    try:
        probe = ["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=8k tmpfs /mnt"]
        return subprocess.run(probe, capture_output=True, timeout=20).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@pytest.mark.skipif(not _tmpfs_works(), reason="no user namespace to mount a small tmpfs in")
def test_a_real_full_disk_is_one_line_not_a_crash(tmp_path: Path) -> None:
    """8 kB of tmpfs: before, 122 lines of h5py tracebacks and a segmentation fault (rc 139)."""
    out = tmp_path / "full"
    out.mkdir()
    command = (
        f"mount -t tmpfs -o size=8k tmpfs {out} && "
        f"{sys.executable} -m turnout.cli stiffness --set length=6 --out {out}/r --json"
    )
    done = subprocess.run(
        ["unshare", "-rm", "sh", "-c", command], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 1, (done.returncode, done.stderr[-2000:])
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"error: {out}/r/stiffness_left_rail_z.nc: no space left on the disk")


# -- the cache ---------------------------------------------------------------------------------
@pytest.fixture
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("TURNOUT_CACHE_DIR", str(folder))
    return folder


@pytest.mark.filterwarnings("default::turnout.cache.CacheWarning")  # as a user sees it
def test_a_cache_on_a_full_disk_is_one_warning_and_the_command_goes_on(
    root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _free(monkeypatch, 5000, under=root)  # the results' disk has room, the cache's has not
    out = tmp_path / "results"
    result = runner.invoke(app, [*MODES, "--out", str(out)])
    assert result.exit_code == 0, result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"warning: turnout cache: {root}/v2/modes/modes-"), line
    assert "no space left on the disk (it needs ~" in line and "5 kB free" in line
    assert line.endswith("going on without caching it")
    assert (out / "modes.nc").is_file()
    assert not [p for p in root.rglob("*") if p.is_file()]  # nothing half-written left


@pytest.mark.filterwarnings("default::turnout.cache.CacheWarning")  # as a user sees it
def test_a_read_only_cache_is_one_warning_per_folder_and_runs_without_caching(
    root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def read_only(path: Path, size: int | None = None) -> Any:
        raise PermissionError(errno.EACCES, "Permission denied", str(path.parent))

    monkeypatch.setattr(cache, "atomic_output", read_only)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for content in ("a", "b", "c"):  # e.g. the ~70 contact tables of a turnout run
            assert cache.store("contact", content, {"x": np.zeros(3)}) is None
    messages = [str(w.message) for w in caught if issubclass(w.category, cache.CacheWarning)]
    assert messages == [
        f"turnout cache: cannot write {root}/v2/contact (Permission denied);"
        " going on without caching"
    ]
    result = runner.invoke(app, [*MODES, "--out", str(tmp_path / "results")])
    assert result.exit_code == 0, result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line == f"warning: turnout cache: cannot write {root}/v2/modes (Permission denied);" \
        " going on without caching"  # fmt: skip


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_a_really_read_only_cache_folder(root: Path, tmp_path: Path) -> None:
    root.mkdir()
    root.chmod(0o555)
    try:
        with pytest.warns(cache.CacheWarning, match="cannot write.*going on without caching"):
            assert cache.store("modes", "c", {"x": np.zeros(3)}) is None
        assert cache.load("modes", "c") is None
    finally:
        root.chmod(0o755)


def test_a_virtual_file_system_is_no_full_disk() -> None:
    # /proc reports no size: refused up front as a place for files, not as a full disk
    import os

    from turnout.atomic import free_bytes, require_writable_file
    from turnout.errors import InputError

    if not os.path.isdir("/proc"):
        pytest.skip("no /proc here")
    assert free_bytes("/proc") is None
    with pytest.raises(InputError, match="virtual"):
        require_writable_file("--out", "/proc/x.nc")

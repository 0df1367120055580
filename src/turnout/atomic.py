"""Atomic file output: a reader sees the old file or the complete new one, never a partial one."""

from __future__ import annotations

import errno
import os
import re
import shutil
import uuid
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from turnout.errors import DiskFullError, InputError

NO_SPACE = frozenset({errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)})
"""The errnos of a full disk (or a full quota)."""


@contextmanager
def atomic_output(path: str | Path, size: int | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only if the block succeeds.

    The temporary file lives in the target's folder so that ``os.replace`` is an atomic rename
    on the same file system. On any exception, KeyboardInterrupt included, the temporary file
    is removed; those a killed process left for the same target (``.NAME.PID.*.tmp`` of a PID
    that no longer runs) are swept first. ``size`` [bytes], the expected size, where known: a
    disk with less free is refused before anything is written. A full disk is a
    :class:`~turnout.errors.DiskFullError` naming ``path`` (not the temporary).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    sweep_stale(target)
    if size is not None:
        require_space(target, size)
    # a name of our own rather than mkstemp: mkstemp's 0600 mode would stick to the result
    temporary = target.with_name(f".{target.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        yield temporary
        os.replace(temporary, target)
    except BaseException as error:
        temporary.unlink(missing_ok=True)
        if isinstance(error, OSError) and not isinstance(error, DiskFullError):
            if error.errno in NO_SPACE:
                raise DiskFullError(target, size, free_bytes(target.parent)) from error
        raise


def free_bytes(folder: str | Path) -> int | None:
    """Bytes free for this user on the file system of ``folder`` (or of its nearest existing
    parent); None where that cannot be told."""
    try:
        usage = shutil.disk_usage(_nearest_existing(Path(folder)))
    except OSError:
        return None
    # a virtual file system (/proc, /sys) reports no size at all: not a full disk; writing
    # there fails with its own error, which names the path
    return None if usage.total == 0 else usage.free


def require_space(path: str | Path, size: int) -> None:
    """A :class:`~turnout.errors.DiskFullError` if the disk of ``path`` has less than ``size``
    bytes free: checked before writing, because h5py meeting a full disk halfway through a
    file crashes the interpreter (HDF5 flushes again while its objects are freed)."""
    free = free_bytes(Path(path).parent)
    if free is not None and free < size:
        raise DiskFullError(path, size, free)


TEMPORARY = re.compile(r"^\..+\.(?P<pid>\d+)\.[0-9a-f]{8}\.tmp$")
"""The names of :func:`atomic_output`'s temporaries: ``.NAME.PID.HEX8.tmp``."""


def process_running(pid: int) -> bool:
    """Whether process ``pid`` exists (on this host); True where that cannot be told safely."""
    if os.name != "posix":  # os.kill(pid, 0) would terminate the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it exists, as another user's process
        return True
    return True


def stale_temporary(path: Path) -> bool:
    """Whether ``path`` is a temporary of :func:`atomic_output` whose writer no longer runs."""
    match = TEMPORARY.match(path.name)
    return match is not None and not process_running(int(match["pid"]))


def sweep_stale(target: Path) -> list[Path]:
    """Remove the temporaries of ``target`` that processes no longer running left behind
    (a kill -9, a power cut during a write); returns what was removed."""
    removed = []
    prefix = f".{target.name}."
    for leftover in target.parent.glob(".*.tmp"):
        if leftover.name.startswith(prefix) and stale_temporary(leftover):
            leftover.unlink(missing_ok=True)
            removed.append(leftover)
    return removed


def _nearest_existing(folder: Path) -> Path:
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def require_writable_folder(parameter: str, folder: str | Path) -> Path:
    """``folder`` if files can be written into it (it is a folder, or can be made as one,
    writable by this user), else :class:`InputError` naming ``parameter``: checked before a
    long run, so that it does not fail at its end."""
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise InputError(parameter, str(path), "a folder (this is a file)")
    base = _nearest_existing(path)
    if not base.is_dir() or not os.access(base, os.W_OK | os.X_OK):
        raise InputError(parameter, str(path), f"a folder this user can write ({base} is not)")
    try:
        virtual = shutil.disk_usage(base).total == 0
    except OSError:
        virtual = False
    if virtual:  # /proc, /sys: root may "write" there, but no file can be made
        raise InputError(parameter, str(path), f"a folder on a disk ({base} is a virtual one)")
    return path


def require_writable_file(parameter: str, path: str | Path) -> Path:
    """``path`` if a file can be written there atomically (not a folder; its folder
    writable, see :func:`require_writable_folder`), else :class:`InputError`."""
    target = Path(path)
    if target.is_dir():
        raise InputError(parameter, str(target), "a file path (this is a folder)")
    require_writable_folder(parameter, target.parent)
    return target


def write_text(text: str, path: str | Path) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    target = Path(path)
    with atomic_output(target) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return target


def read_npz(parameter: str, path: str | Path, what: str) -> dict[str, Any]:
    """The arrays of the ``.npz`` file ``path`` (read whole), or :class:`InputError` naming
    ``parameter`` and the file when it is missing, truncated, damaged or no ``.npz`` at all
    (``what`` says what it should be), instead of numpy's BadZipFile or EOFError."""
    target = Path(path)
    allowed = f"{what} (an .npz file)"
    if not target.is_file():
        raise InputError(parameter, str(target), f"an existing file: {allowed}")
    try:
        with np.load(target, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile) as error:
        problem = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        raise InputError(parameter, str(target), f"{allowed}; it is damaged ({problem})") from None


def write_npz(path: str | Path, **arrays: Any) -> Path:
    """Write ``arrays`` to the ``.npz`` file ``path`` atomically; returns the path."""
    target = Path(path)
    with atomic_output(target) as temporary, temporary.open("wb") as stream:
        np.savez(stream, **arrays)
    return target

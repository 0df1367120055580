"""Keeping numba's disk cache of this package's compiled functions consistent with its sources.

numba checks a cached function against the source file that defines it, not against the
functions it calls (numba issue #6845): the coupled loop (:mod:`turnout.simulation.loop`) links
the track formulations' kernels, the contact and the vehicle into one compiled function, and
its cache entry would keep an old kernel after that kernel's file changed. So a digest of every
source file of the package that compiles anything is stored beside the cache, and on import,
when it differs, every cache entry of the package's functions is removed before anything is
compiled or loaded (the next calls compile afresh, then cache again). An installed package
never changes, and costs one digest of its sources (~5 ms) per process.

numba also trusts its cache files: a truncated, empty or garbled index (``.nbi``) or entry
(``.nbc``) ends every later call in an ``UnpicklingError`` or ``EOFError`` (which the command
line's click reports as "aborted"), a flipped byte in an entry's machine code runs as it is
(measured: ``2x + 1`` returned 6.5 for x = 3), and a full disk while numba saves an entry fails
the computation that compiled it. :func:`guard_numba_cache` seals the package's entries with a
checksum (appended after the pickle, which numba's reader ignores) and checks it on every
load: a damaged entry is a warning, removed and compiled again (numba's save then replaces
it); a failed save is a warning, the compiled function stays in memory.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import io
import os
import pickle
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from turnout._version import PACKAGE, files_digest

STAMP = "turnout-sources.digest"
GUARDED: list[Path] = [PACKAGE]
"""The folders whose compiled functions :func:`guard_numba_cache` looks after."""
_CACHING = "numba.core.caching"


def _sources_digest() -> str:
    """Digest of the modules that compile anything (the others cannot make an entry stale)."""
    return files_digest(p for p in sorted(PACKAGE.rglob("*.py")) if b"numba" in p.read_bytes())


def _cache_folders() -> list[Path]:
    """Where numba keeps this package's entries: beside the sources (``__pycache__``), or
    under NUMBA_CACHE_DIR / the user-wide numba cache for a read-only installation."""
    folders = [p for p in PACKAGE.rglob("__pycache__") if p.is_dir()]
    root = os.environ.get("NUMBA_CACHE_DIR")
    user = Path(root) if root else Path.home() / ".cache" / "numba"
    if user.is_dir():
        folders += [p for p in user.rglob("*") if p.is_dir() and "turnout" in p.name]
    return folders


def ensure_consistent() -> bool:
    """Remove the package's numba cache entries if its sources changed since they were
    written; returns whether it did."""
    try:
        digest = _sources_digest()
        stamp = PACKAGE / "__pycache__" / STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        for folder in _cache_folders():
            for entry in (*folder.glob("*.nbi"), *folder.glob("*.nbc")):
                entry.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        temporary = stamp.with_name(f".{STAMP}.{os.getpid()}.tmp")
        temporary.write_text(digest)
        os.replace(temporary, stamp)
        return True
    except OSError:  # a read-only installation: numba then caches user-wide, or not at all
        return False


# -- numba's cache files, damaged or unwritable ---------------------------------------------------
def guard_numba_cache() -> None:
    """Make a damaged or unwritable numba cache entry of the package's functions a warning
    (module docstring): now if numba's caching is loaded, else when it is (an import hook,
    so that ``import turnout`` does not load numba)."""
    module = sys.modules.get(_CACHING)
    if module is not None:
        _guard(module)
    elif not any(isinstance(finder, _GuardOnImport) for finder in sys.meta_path):
        sys.meta_path.insert(0, _GuardOnImport())


class _GuardOnImport(importlib.abc.MetaPathFinder):
    """Finds numba's caching module as the path finder does and guards it once executed."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname != _CACHING:
            return None
        sys.meta_path.remove(self)  # once
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        loader = None if spec is None else spec.loader
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        execute = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            execute(module)
            _guard(module)

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def _ours(numba_cache: Any) -> bool:
    code = getattr(getattr(numba_cache, "_py_func", None), "__code__", None)
    source = Path(getattr(code, "co_filename", "") or "/").resolve()
    return any(source.is_relative_to(folder) for folder in GUARDED)


_SEAL = b"turnout-blake2b:"
_SEAL_BYTES = len(_SEAL) + 32


def _sealed(data: bytes) -> bytes:
    return data + _SEAL + hashlib.blake2b(data, digest_size=32).digest()


def _unsealed(data: bytes) -> bytes:
    """``data`` without its seal; ValueError if it has none or it does not match."""
    body, seal = data[:-_SEAL_BYTES], data[-_SEAL_BYTES:]
    if len(data) < _SEAL_BYTES or not seal.startswith(_SEAL):
        raise ValueError("no checksum: truncated, or not written through turnout")
    if hashlib.blake2b(body, digest_size=32).digest() != seal[len(_SEAL) :]:
        raise ValueError("checksum mismatch (garbled)")
    return body


def _guard(caching: ModuleType) -> None:
    cls, files = getattr(caching, "Cache", None), getattr(caching, "IndexDataCacheFile", None)
    if cls is None or files is None or getattr(cls, "_turnout_guarded", False):
        return
    methods = (
        (cls, "load_overload"),
        (cls, "save_overload"),
        *((files, name) for name in ("_dump", "_load_data", "_load_index", "_data_path")),
    )
    if not all(hasattr(owner, name) for owner, name in methods):
        return  # a numba of another layout: its caching as it is
    load, save = cls.load_overload, cls.save_overload
    dump, load_index = files._dump, files._load_index

    def mark(self: Any) -> bool:
        ours = _ours(self)
        if ours:
            self._cache_file._turnout_sealed = True
        return ours

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        if not mark(self):
            return load(self, sig, target_context)
        try:
            return load(self, sig, target_context)
        except Exception as error:  # damaged: a miss, compiled and saved afresh
            _forget(self, error)
            return None

    def save_overload(self: Any, sig: Any, data: Any) -> None:
        if not mark(self):
            return save(self, sig, data)
        try:
            save(self, sig, data)
        except OSError as error:  # compiled in memory, only not kept for the next process
            where = getattr(self, "cache_path", "its cache folder")
            _warn(f"cannot write {where} ({error.strerror or error}); compiled again next time")
        except Exception as error:  # the index it adds to is damaged: the next process compiles
            _forget(self, error)

    def sealed_dump(self: Any, obj: Any) -> bytes:
        data = dump(self, obj)
        return _sealed(data) if getattr(self, "_turnout_sealed", False) else data

    def checked_load_data(self: Any, name: str) -> Any:
        path = self._data_path(name)
        with open(path, "rb") as f:
            data = f.read()
        if getattr(self, "_turnout_sealed", False):
            data = _unsealed(data)
        return pickle.loads(data)

    def checked_load_index(self: Any) -> Any:
        if getattr(self, "_turnout_sealed", False):
            try:
                with open(self._index_path, "rb") as f:
                    raw = f.read()
            except FileNotFoundError:
                return {}
            stream = io.BytesIO(raw)
            if pickle.load(stream) == getattr(self, "_version", None):  # else numba ignores it
                _unsealed(raw[stream.tell() :])
        return load_index(self)

    cls.load_overload, cls.save_overload = load_overload, save_overload
    files._dump, files._load_data, files._load_index = (
        sealed_dump, checked_load_data, checked_load_index,
    )  # fmt: skip
    cls._turnout_guarded = True


def _forget(numba_cache: Any, error: Exception) -> None:
    """Remove the damaged index of ``numba_cache`` (numba's next save writes a new one, its
    entries then overwritten) and warn."""
    index = Path(numba_cache._cache_file._index_path)
    try:
        index.unlink(missing_ok=True)
    except OSError:
        pass
    _warn(f"{index} or its entries: {type(error).__name__}: {error}; removed, compiled again")


def _warn(problem: str) -> None:
    from turnout.cache import CacheWarning  # lazily: numpy and scipy only once numba runs

    warnings.warn(f"turnout: numba's cache: {problem}", CacheWarning, stacklevel=4)

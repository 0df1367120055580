"""One disk cache for every result that is expensive to compute again and cheap to read back.

Five kinds live in it: ``modes`` (undamped eigenmodes of a pencil K, M: a 25,000-dof turnout
below 2 kHz is ~15 min of Lanczos on 2 cores and ~0.85 GB on disk), ``complex-modes`` (their
state-space decomposition with the full damping), ``corunning`` (co-running track tunings,
~50 s each, and section tunings, ~35 s per route), ``contact`` (wheel–rail contact tables,
~0.1 s each but ~70 per turnout run, and FASTSIM's tables) and ``modal-damping`` (the damping
law tuned to an FE model). numba's compiled code is numba's (:mod:`turnout.jit_cache`).

Location and layout: the root is ``$TURNOUT_CACHE_DIR`` if set, else ``~/.cache/turnout``,
for every kind and every command (:func:`root_at` moves it for a block: ``--cache-dir``, a
formulation's ``cache_dir`` option); entries are
``<root>/v<CACHE_FORMAT>/<kind>/<kind>-<key>.entry``. The format-versioned folder
keeps this layout apart from the files of earlier versions (``<root>/modes``, ``corunning``,
``contact``), which are neither read nor touched: delete them by hand.

Keys: the caller hashes the content that determines a result (:func:`matrix_hash`,
:func:`array_digest`, :func:`digest`); the entry key mixes in the kind and :data:`CACHE_FORMAT`,
so other content, another kind or another on-disk format is another key: a miss, never a
wrong hit.

An entry is one file: a magic line, a JSON header line (format, kind, key, the caller's
metadata, the arrays' names, dtypes and shapes), a checksum line (blake2b of the header line
and the payload) and the arrays' raw bytes. It is written to a temporary file beside its final
name and moved into place with ``os.replace``, so a reader sees a complete entry or none, and
every read checks the checksum: a truncated, garbled or foreign file is reported with a
:class:`CacheWarning` naming it (once), removed, and the caller computes the result again and
stores it in its place; an entry whose arrays the caller cannot use is treated the same
(:func:`load_as`). A cache that cannot be written (a read-only folder, a full disk) is one
warning per folder and cause: the run goes on without caching there. Raw bytes
rather than ``.npz``: an entry is read with one ``readinto`` per array while it is hashed, with
no second copy of ~1 GB of mode shapes, and its metadata (a cut-off) is read without its
arrays.

Size: the whole cache is kept under a limit (``TURNOUT_CACHE_MAX_GB``, default
:data:`DEFAULT_MAX_GB`, or :func:`set_max_gb`) by evicting least-recently-used entries after
each write; a read refreshes an entry's mtime, which is its recency. The entry just written is
never evicted, even when alone it exceeds the limit. Temporary files of processes that died
while writing (``.<name>.<pid>.<hex>.tmp``) are swept whenever a folder is opened.
"""

from __future__ import annotations

import contextvars
import hashlib
import json
import math
import os
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from io import BufferedReader
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from turnout.atomic import atomic_output, stale_temporary
from turnout.errors import DiskFullError, InputError

T = TypeVar("T")

CACHE_FORMAT = 2
"""On-disk format of the cache: bump it whenever an entry's layout or a kind's content changes.
It names the folder (``v2``) and enters every key."""

KINDS = ("modes", "complex-modes", "corunning", "contact", "modal-damping")
"""The kinds of entries, one folder each."""

DEFAULT_MAX_GB = 4.0
"""Default size limit of the whole cache [GB = 10⁹ bytes]: a few turnout mode sets."""

ENV_DIR = "TURNOUT_CACHE_DIR"
ENV_MAX_GB = "TURNOUT_CACHE_MAX_GB"
SUFFIX = ".entry"

_MAGIC = b"turnout-cache\n"
_DIGEST_BYTES = 32  # blake2b-256: 64 hex digits on the checksum line
_HEADER_LIMIT = 1 << 20  # a header line longer than this is not ours
_CHUNK = 1 << 26  # 64 MiB per readinto/hash step: bounded by memory bandwidth, not calls

_max_gb_override: float | None = None
# per thread of control (a Dask worker's threads run different cases): set by root_at
_root_override: contextvars.ContextVar[Path | None] = contextvars.ContextVar(
    "turnout_cache_root", default=None
)
_warned: set[tuple[str, str]] = set()  # (file or folder, problem) already warned about


class CacheWarning(UserWarning):
    """A cache entry was unreadable (truncated, garbled, foreign) and is rebuilt."""


# -- location and limit ------------------------------------------------------------------------
def cache_root() -> Path:
    """The root of the cache: :func:`root_at`'s within its block, else ``$TURNOUT_CACHE_DIR``
    if set, else ``~/.cache/turnout``."""
    override = _root_override.get()
    if override is not None:
        return override
    env = os.environ.get(ENV_DIR)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "turnout"


@contextmanager
def root_at(root: Path | str | None) -> Iterator[Path]:
    """Within the block every kind's entries live under ``root`` (the layout of
    ``$TURNOUT_CACHE_DIR``); None keeps the current root. Yields the root in use."""
    if root is None:
        yield cache_root()
        return
    token = _root_override.set(Path(os.fspath(root)).expanduser())
    try:
        yield cache_root()
    finally:
        _root_override.reset(token)


def format_root() -> Path:
    """The folder of this cache format's entries, ``<root>/v<CACHE_FORMAT>``."""
    return cache_root() / f"v{CACHE_FORMAT}"


def require_kind(kind: str) -> str:
    """``kind`` if it is one of :data:`KINDS`, else :class:`InputError`."""
    if kind not in KINDS:
        raise InputError("kind", kind, "one of " + ", ".join(KINDS))
    return kind


def kind_folder(kind: str) -> Path:
    """The default folder of ``kind``'s entries."""
    return format_root() / require_kind(kind)


def set_max_gb(gigabytes: float | None) -> None:
    """Set the cache's size limit for this process [GB]; None returns to the environment's."""
    global _max_gb_override
    _max_gb_override = None if gigabytes is None else _positive_gb("max_gb", gigabytes)


def max_bytes() -> int:
    """The size limit [bytes]: :func:`set_max_gb`'s, else ``$TURNOUT_CACHE_MAX_GB``, else 4 GB."""
    if _max_gb_override is not None:
        return int(_max_gb_override * 1e9)
    env = os.environ.get(ENV_MAX_GB)
    if env is None or not env.strip():
        return int(DEFAULT_MAX_GB * 1e9)
    try:
        value = float(env)
    except ValueError:
        raise InputError(ENV_MAX_GB, env, "a positive number of gigabytes") from None
    return int(_positive_gb(ENV_MAX_GB, value) * 1e9)


def _positive_gb(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 < value < 1e9:
        raise InputError(name, value, "a positive number of gigabytes")
    return float(value)


# -- content hashing ---------------------------------------------------------------------------
def digest(*parts: str | bytes) -> str:
    """blake2b-256 hex digest of ``parts``, each length-prefixed so that no two splits collide."""
    h = hashlib.blake2b(digest_size=_DIGEST_BYTES)
    for part in parts:
        data = part.encode() if isinstance(part, str) else bytes(part)
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def array_digest(*arrays: Any) -> str:
    """Digest of arrays' kinds, shapes and values in a canonical little-endian form (float64,
    complex128, int64 or bool), so that it depends on the values only, not on their storage."""
    h = hashlib.blake2b(digest_size=_DIGEST_BYTES)
    h.update(len(arrays).to_bytes(8, "little"))
    for given in arrays:
        a = np.asarray(given)
        canonical = {"c": "<c16", "b": "|b1", "i": "<i8", "u": "<i8"}.get(a.dtype.kind, "<f8")
        a = np.ascontiguousarray(a, dtype=canonical)
        h.update(f"{canonical}{a.shape}".encode())
        h.update(_bytes_of(a))
    return h.hexdigest()


def matrix_hash(*matrices: Any) -> str:
    """Stable sha256 hex digest of matrices' shapes, sparsity patterns and values.

    Sparse and dense inputs are hashed in one canonical form (CSR, sorted indices, duplicates
    summed, explicit zeros dropped, int64 indices, little-endian float64 data), so the digest
    depends on the matrices' values only, not on their storage format or platform.
    """
    h = hashlib.sha256(b"turnout-matrices-v1")
    h.update(np.int64(len(matrices)).tobytes())
    for A in matrices:
        csr = sp.csr_matrix(A, dtype=np.float64, copy=True)
        csr.sum_duplicates()
        csr.eliminate_zeros()
        csr.sort_indices()
        h.update(np.asarray(csr.shape, dtype="<i8").tobytes())
        for part, dtype in ((csr.indptr, "<i8"), (csr.indices, "<i8"), (csr.data, "<f8")):
            arr = np.ascontiguousarray(part, dtype=dtype)
            h.update(np.int64(arr.size).tobytes())
            h.update(arr.tobytes())
    return h.hexdigest()


# -- entries -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """A cached result: named arrays and JSON metadata, as the caller stored them."""

    arrays: dict[str, NDArray[Any]]
    meta: dict[str, Any]


def entry_key(kind: str, content: str) -> str:
    """The key of ``kind``'s entry for the content digest ``content``: with the cache format."""
    return digest(f"turnout-cache-v{CACHE_FORMAT}", require_kind(kind), content)[:40]


def entry_path(kind: str, content: str, folder: Path | str | None = None) -> Path:
    """Where the entry lives: in ``folder`` if given (one folder may hold several kinds), else
    in the kind's folder of the cache."""
    where = kind_folder(kind) if folder is None else Path(os.fspath(folder))
    return where / f"{kind}-{entry_key(kind, content)}{SUFFIX}"


def load(
    kind: str,
    content: str,
    folder: Path | str | None = None,
    accept: Callable[[Mapping[str, Any]], bool] | None = None,
) -> Entry | None:
    """The entry stored for ``content``, or None (a miss).

    ``accept`` sees the metadata first: if it returns False the arrays are not read and the
    entry stays (a miss for this request, e.g. modes complete below too low a cut-off). An
    entry that fails its checks is warned about, removed and reported as a miss.
    """
    path = entry_path(kind, content, folder)
    _sweep(path.parent)
    try:
        stream = path.open("rb")
    except FileNotFoundError:
        return None
    except OSError as error:  # a folder under the entry's name, no permission to read
        _discard(path, f"unreadable ({error.strerror or error})")
        return None
    try:
        with stream:
            header, line, checksum = _read_header(stream, kind, path.name)
            meta = header["meta"]
            if accept is not None and not _accepts(accept, meta):
                return None
            arrays = _read_payload(stream, header, line, checksum)
    except _Damaged as damage:
        _discard(path, str(damage))
        return None
    except OSError as error:  # an I/O error halfway through
        _discard(path, f"unreadable ({error.strerror or error})")
        return None
    try:
        os.utime(path)  # the read is this entry's recency for the eviction
    except OSError:
        pass  # a read-only cache still serves
    return Entry(arrays, meta)


def load_as(
    kind: str,
    content: str,
    decode: Callable[[Entry], T],
    folder: Path | str | None = None,
    accept: Callable[[Mapping[str, Any]], bool] | None = None,
) -> T | None:
    """:func:`load`, then ``decode`` of the entry (the caller's object made of its arrays and
    metadata), or None (a miss). An entry that ``decode`` cannot use (it raises KeyError,
    IndexError, TypeError or ValueError: an array missing, of another shape) is damaged like
    one failing its checksum: warned about, removed and a miss, so that the caller's rebuilt
    result takes its place."""
    entry = load(kind, content, folder, accept)
    if entry is None:
        return None
    try:
        return decode(entry)
    except (KeyError, IndexError, TypeError, ValueError) as error:
        problem = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        _discard(entry_path(kind, content, folder), f"content unusable ({problem})")
        return None


def _accepts(accept: Callable[[Mapping[str, Any]], bool], meta: Mapping[str, Any]) -> bool:
    # the metadata is checked with the payload, after this: a garbled value may fail here first
    try:
        return bool(accept(meta))
    except (KeyError, TypeError, ValueError):
        raise _Damaged("garbled metadata") from None


def peek(kind: str, content: str, folder: Path | str | None = None) -> dict[str, Any] | None:
    """The metadata of the stored entry (its arrays unread and unchecked), or None."""
    path = entry_path(kind, content, folder)
    try:
        with path.open("rb") as stream:
            return dict(_read_header(stream, kind, path.name)[0]["meta"])
    except (OSError, _Damaged):
        return None


def store(
    kind: str,
    content: str,
    arrays: Mapping[str, Any],
    meta: Mapping[str, Any] | None = None,
    folder: Path | str | None = None,
) -> Path | None:
    """Write an entry atomically (replacing any under its name), then evict least-recently-used
    ones beyond the size limit; returns its path, or None where it could not be written.

    ``arrays`` are plain (non-object) numpy arrays; ``meta`` holds JSON values only. A cache
    that cannot be written (read-only, a full disk: the free space is checked first) is a
    :class:`CacheWarning`, once per folder and cause, not an error: the result is there, only
    not kept.
    """
    path = entry_path(kind, content, folder)
    limit = max_bytes()  # a bad TURNOUT_CACHE_MAX_GB fails before anything is written
    plain = {name: _c_order(a) for name, a in arrays.items()}
    for name, a in plain.items():
        if a.dtype.hasobject:
            raise InputError(f"cache array {name}", a.dtype, "numbers or strings, no objects")
    payload = sum(a.nbytes for a in plain.values())
    header = {
        "format": CACHE_FORMAT,
        "kind": kind,
        "key": entry_key(kind, content),
        "meta": dict(meta or {}),
        "arrays": [[name, a.dtype.str, list(a.shape)] for name, a in plain.items()],
        "payload_bytes": payload,
    }
    line = json.dumps(header, sort_keys=True, allow_nan=False).encode() + b"\n"
    _sweep(path.parent)
    size = len(_MAGIC) + len(line) + 2 * _DIGEST_BYTES + 1 + payload
    try:
        _write(path, line, plain, size)
    except OSError as error:
        _cannot_write(path, error)
        return None
    # the limit bounds the whole cache, or a folder given instead of it
    _evict(format_root() if folder is None else path.parent, keep=path, limit=limit)
    return path


def _write(path: Path, line: bytes, plain: Mapping[str, NDArray[Any]], size: int) -> None:
    with atomic_output(path, size=size) as temporary, temporary.open("wb") as stream:
        stream.write(_MAGIC + line)
        checksum_at = stream.tell()
        stream.write(b"0" * (2 * _DIGEST_BYTES) + b"\n")  # filled in once the payload is hashed
        h = hashlib.blake2b(line, digest_size=_DIGEST_BYTES)
        for a in plain.values():
            data = _bytes_of(a)
            h.update(data)
            stream.write(data)
        stream.seek(checksum_at)
        stream.write(h.hexdigest().encode())


def _cannot_write(path: Path, error: OSError) -> None:
    if not _once(str(path.parent), str(error.errno)):
        return
    if isinstance(error, DiskFullError):  # it names the entry and the space it needs
        message = f"turnout cache: {error}; going on without caching it"
    else:
        cause = error.strerror or str(error)
        message = f"turnout cache: cannot write {path.parent} ({cause}); going on without caching"
    warnings.warn(message, CacheWarning, stacklevel=3)


def _once(where: str, problem: str) -> bool:
    """Whether (where, problem) is new: each is warned about once per process."""
    if (where, problem) in _warned:
        return False
    _warned.add((where, problem))
    return True


def _c_order(given: Any) -> NDArray[Any]:
    """``given`` as a C-contiguous array of its own shape (ascontiguousarray makes 0-d 1-d)."""
    a = np.asarray(given)
    return a if a.flags.c_contiguous else a.copy(order="C")


def _bytes_of(a: NDArray[Any]) -> memoryview:
    """The raw bytes of a C-contiguous array, without a copy (its data written or read into)."""
    return a.reshape(-1).view(np.uint8).data


class _Damaged(Exception):
    """What is wrong with an entry file (internal: becomes a CacheWarning)."""


def _read_header(stream: BufferedReader, kind: str, name: str) -> tuple[dict[str, Any], bytes, str]:
    magic = stream.read(len(_MAGIC))
    if magic != _MAGIC:
        raise _Damaged("not a turnout cache entry" if magic else "empty (zero bytes)")
    line = stream.readline(_HEADER_LIMIT)
    checksum = stream.readline(2 * _DIGEST_BYTES + 2).decode("ascii", "replace").strip()
    try:
        header = json.loads(line)
        valid = (
            header["format"] == CACHE_FORMAT
            and header["kind"] == kind
            and f"{kind}-{header['key']}{SUFFIX}" == name
            and isinstance(header["meta"], dict)
        )
    except (ValueError, KeyError, TypeError):
        raise _Damaged("garbled header") from None
    if not valid:
        raise _Damaged("the header names another format, kind or key")
    return header, line, checksum


def _read_payload(
    stream: BufferedReader, header: Mapping[str, Any], line: bytes, checksum: str
) -> dict[str, NDArray[Any]]:
    try:
        expected = int(header["payload_bytes"])
        layout = [(str(n), np.dtype(d), tuple(int(k) for k in s)) for n, d, s in header["arrays"]]
    except (ValueError, TypeError, KeyError):
        raise _Damaged("garbled header") from None
    # check the sizes before allocating: a garbled shape must not ask for terabytes
    sizes = [dtype.itemsize * math.prod(shape) for _, dtype, shape in layout]
    if any(min(shape, default=0) < 0 for _, _, shape in layout) or sum(sizes) != expected:
        raise _Damaged("garbled header")
    left = os.fstat(stream.fileno()).st_size - stream.tell()
    if left < expected:
        raise _Damaged(f"truncated: {left} of {expected} payload bytes")
    h = hashlib.blake2b(line, digest_size=_DIGEST_BYTES)
    arrays: dict[str, NDArray[Any]] = {}
    read = 0
    for name, dtype, shape in layout:
        if dtype.hasobject:
            raise _Damaged("an object array in the header")
        a = np.empty(shape, dtype=dtype)
        view = _bytes_of(a)
        for start in range(0, view.nbytes, _CHUNK):
            chunk = view[start : start + _CHUNK]
            got = stream.readinto(chunk)
            read += got
            if got != chunk.nbytes:
                raise _Damaged(f"truncated: {read} of {expected} payload bytes")
            h.update(chunk)
        arrays[name] = a
    if read != expected or stream.read(1):
        raise _Damaged("its length differs from its header's")
    if h.hexdigest() != checksum:
        raise _Damaged("checksum mismatch (garbled)")
    return arrays


def _discard(path: Path, problem: str) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:  # someone else's file, a folder, a read-only cache: warned about once
        if _once(str(path), problem):
            warnings.warn(
                f"turnout cache: {path}: {problem}; cannot be removed, the result is computed"
                " again (and stored in its place where it can be)",
                CacheWarning,
                stacklevel=3,
            )
        return
    warnings.warn(
        f"turnout cache: {path}: {problem}; removed, the result is computed again",
        CacheWarning,
        stacklevel=3,
    )


# -- housekeeping ------------------------------------------------------------------------------
def _entries(pool: Path) -> Iterator[os.DirEntry[str]]:
    """Entry files in ``pool`` and its kind folders (temporaries start with a dot: skipped)."""
    try:
        children = list(os.scandir(pool))
    except OSError:
        return
    for child in children:
        if child.is_dir(follow_symlinks=False):
            yield from (e for e in _scan(child.path) if _is_entry(e))
        elif _is_entry(child):
            yield child


def _scan(folder: str | Path) -> list[os.DirEntry[str]]:
    try:
        return list(os.scandir(folder))
    except OSError:
        return []


def _is_entry(e: os.DirEntry[str]) -> bool:
    return e.name.endswith(SUFFIX) and not e.name.startswith(".") and e.is_file()


def _evict(pool: Path, keep: Path, limit: int) -> None:
    """Remove the least recently used entries of ``pool`` until it fits ``limit``."""
    found = []
    for e in _entries(pool):
        try:
            st = e.stat()
        except OSError:
            continue  # removed meanwhile by another process
        found.append((st.st_mtime_ns, st.st_size, Path(e.path)))
    total = sum(size for _, size, _ in found)
    for _, size, path in sorted(found, key=lambda item: item[0]):
        if total <= limit:
            break
        if path == keep:
            continue
        try:
            path.unlink()
        except FileNotFoundError:
            pass  # removed meanwhile by another process
        except OSError:
            continue  # not ours to remove
        total -= size


def _sweep(folder: Path) -> int:
    """Remove the temporary files of dead writers in ``folder``; returns how many."""
    removed = 0
    for e in _scan(folder):
        if stale_temporary(Path(e.path)):
            try:
                os.unlink(e.path)
                removed += 1
            except OSError:
                pass
    return removed


# -- inspection --------------------------------------------------------------------------------
@dataclass(frozen=True)
class KindInfo:
    """What the cache holds of one kind."""

    kind: str
    entries: int
    bytes: int
    folder: Path


@dataclass(frozen=True)
class Cleared:
    """What :func:`clear_cache` removed."""

    entries: int
    bytes: int


def cache_info() -> list[KindInfo]:
    """Entries and bytes per kind in the cache (this format's folder only)."""
    out = []
    for kind in KINDS:
        folder = kind_folder(kind)
        _sweep(folder)
        sizes = [e.stat().st_size for e in _scan(folder) if _is_entry(e)]
        out.append(KindInfo(kind, len(sizes), sum(sizes), folder))
    return out


def clear_cache(kind: str | None = None) -> Cleared:
    """Remove every entry of ``kind`` (None: of every kind) and dead writers' temporaries."""
    kinds = KINDS if kind is None else (require_kind(kind),)
    entries = size = 0
    for k in kinds:
        folder = kind_folder(k)
        _sweep(folder)
        for e in _scan(folder):
            if not _is_entry(e):
                continue
            try:
                n = e.stat().st_size
                os.unlink(e.path)
            except FileNotFoundError:
                continue
            entries, size = entries + 1, size + n
    return Cleared(entries, size)

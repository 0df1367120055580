"""Keeping numba's disk cache of this package's compiled functions consistent with its sources.

numba checks a cached function against the source file that defines it, not against the
functions it calls (numba issue #6845): the coupled loop (:mod:`turnout.simulation.loop`) links
the track formulations' kernels, the contact and the vehicle into one compiled function, and
its cache entry would keep an old kernel after that kernel's file changed. So a digest of every
source file of the package that compiles anything is stored beside the cache, and on import,
when it differs, every cache entry of the package's functions is removed before anything is
compiled or loaded (the next calls compile afresh, then cache again). An installed package
never changes, and costs one digest of its sources (~5 ms) per process.
"""

from __future__ import annotations

import os
from pathlib import Path

from turnout._version import PACKAGE, files_digest

STAMP = "turnout-sources.digest"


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

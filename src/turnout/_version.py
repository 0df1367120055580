"""The installed package's version, and a digest of its files, for the files turnout writes (a
base module: importable from every stage, where ``from turnout import __version__`` would
import the façade on top)."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

try:
    __version__ = version("turnout")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

PACKAGE = Path(__file__).resolve().parent


def files_digest(paths: Iterable[Path]) -> str:
    """Digest of the package's files ``paths`` (names relative to the package, and contents)."""
    digest = hashlib.blake2b(digest_size=16)
    for path in paths:
        digest.update(str(path.relative_to(PACKAGE)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


@lru_cache(maxsize=1)
def code_digest() -> str:
    """Digest of every source and data file of the package (not the byte-code caches): the
    code that computes a result, which the version does not pin in a source checkout. Taken
    once per process, as the code it runs was loaded (~40 ms)."""
    files = (p for p in PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    return files_digest(sorted(files))

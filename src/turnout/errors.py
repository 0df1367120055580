"""Exception types with messages a track engineer can act on."""

from __future__ import annotations

import errno
from pathlib import Path
from typing import Any


class TurnoutError(Exception):
    """Base class of every error raised deliberately by turnout."""


class InputError(TurnoutError, ValueError):
    """A parameter has a value that is not allowed.

    The message names the parameter, the value given and what is allowed.
    """

    def __init__(self, parameter: str, value: Any, allowed: str) -> None:
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        super().__init__(f"{parameter} = {value!r} is not allowed: {allowed}")


class DeckError(InputError):
    """A malformed input file; the message names the file and the line."""

    def __init__(self, path: str | Path, line: int, problem: str) -> None:
        self.path = Path(path)
        self.line = line
        TurnoutError.__init__(self, f"{path}:{line}: {problem}")
        self.parameter = str(path)
        self.value = line
        self.allowed = problem


class DiskFullError(TurnoutError, OSError):
    """A file could not be written for want of space (ENOSPC, or a quota: EDQUOT).

    The message names the file and, where known, the space it needs and the space free; as an
    OSError it is caught where any failed write is."""

    def __init__(self, path: str | Path, needed: int | None = None, free: int | None = None):
        self.path = Path(path)
        self.needed = needed
        self.free = free
        space = "" if needed is None else f" (it needs ~{_megabytes(needed)}"
        if free is not None:
            space += f", {_megabytes(free)} free)" if space else f" ({_megabytes(free)} free)"
        elif space:
            space += ")"
        super().__init__(errno.ENOSPC, f"{path}: no space left on the disk{space}")

    def __str__(self) -> str:
        return str(self.strerror)


def _megabytes(n: int) -> str:
    if n < 1e6:
        return f"{n / 1e3:.0f} kB"
    return f"{n / 1e6:.1f} MB" if n < 1e10 else f"{n / 1e9:.1f} GB"

"""The Python API: what ``import turnout`` offers, one module per kind of work.

* :mod:`turnout.api.simulation`: :class:`Simulation`, a coupled run of a case;
* :mod:`turnout.api.result`: :class:`Result`, its outcome (peaks, figures, file);
* :mod:`turnout.api.study`: :class:`Study`, independent runs side by side (serial or Dask),
  and :class:`StudyResult`, their report;
* :mod:`turnout.api.analyses`: the track-only analyses as files (:func:`analyse`,
  :func:`compare_receptance`).

The command line (:mod:`turnout.cli`) is a shell around these. The names load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_NAMES = {
    "Simulation": "turnout.api.simulation",
    "Result": "turnout.api.result",
    "Study": "turnout.api.study",
    "StudyResult": "turnout.api.study",
    "analyse": "turnout.api.analyses",
    "compare_receptance": "turnout.api.analyses",
}

__all__ = sorted(_NAMES)


def __getattr__(name: str) -> Any:
    if name in _NAMES:
        return getattr(importlib.import_module(_NAMES[name]), name)
    raise AttributeError(f"module 'turnout.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_NAMES])

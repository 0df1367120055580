"""The Python API: what ``import turnout`` offers, one module per kind of work.

* :mod:`turnout.api.simulation`: :class:`Simulation`, a coupled run of a case;
* :mod:`turnout.api.result`: :class:`Result`, its outcome (peaks, figures, file);
* :mod:`turnout.api.study`: :class:`Study`, independent runs side by side (serial or Dask),
  and :class:`StudyResult`, their report;
* :mod:`turnout.api.analyses`: the track-only analyses as files (:func:`analyse_stiffness`,
  :func:`analyse_receptance`, :func:`analyse_modes`, :func:`analyse`,
  :func:`compare_receptance`);
* :mod:`turnout.api.moving_load`: prescribed wheel loads moving along a track formulation, as
  files (:func:`analyse_moving_load`);
* :mod:`turnout.api.model`: a model as an Abaqus deck, a VTU file or its top view
  (:func:`export_model`, :func:`plot_model`);
* :mod:`turnout.api.contact`: one wheel's contact patch, Kik–Piotrowski beside Hertz
  (:func:`contact_patch`).

The command line (:mod:`turnout.cli`) is a shell around these. The names load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

NAMES = {
    "Simulation": "turnout.api.simulation",
    "Result": "turnout.api.result",
    "Study": "turnout.api.study",
    "StudyResult": "turnout.api.study",
    "analyse": "turnout.api.analyses",
    "analyse_stiffness": "turnout.api.analyses",
    "analyse_receptance": "turnout.api.analyses",
    "analyse_modes": "turnout.api.analyses",
    "compare_receptance": "turnout.api.analyses",
    "analyse_moving_load": "turnout.api.moving_load",
    "contact_patch": "turnout.api.contact",
    "export_model": "turnout.api.model",
    "plot_model": "turnout.api.model",
}
"""Each name of the API → the module defining it (``turnout`` offers them all, too)."""

__all__ = sorted(NAMES)


def __getattr__(name: str) -> Any:
    if name in NAMES:
        return getattr(importlib.import_module(NAMES[name]), name)
    raise AttributeError(f"module 'turnout.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *NAMES])

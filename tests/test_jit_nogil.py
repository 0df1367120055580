"""Every compiled function of the package releases the GIL (numba's ``nogil``).

A Dask worker runs its task in a thread beside the one that answers the scheduler's
heartbeats; a compiled function called from Python that keeps the GIL for minutes silences
that thread, and the scheduler (or the nanny) kills a busy, healthy worker and recomputes its
task (issue 14, item 14). ``nogil`` matters where Python enters compiled code, but whether a
kernel is an entry point changes as the code does, so every dispatcher carries it: each module
of the package is imported and each numba dispatcher it defines is checked.
"""

from __future__ import annotations

import importlib
import pkgutil

import numba.core.dispatcher

import turnout

ALLOWED: dict[str, str] = {
    "turnout.track.cosim._exchange": (
        "its object-mode block (the exchange with the track process) needs the GIL, and numba "
        "warns that nogil cannot apply to it; called only from cosim_read and cosim_advance, "
        "which release the GIL"
    ),
}
"""Dispatchers allowed to keep the GIL, each with the reason."""


def dispatchers() -> dict[str, numba.core.dispatcher.Dispatcher]:
    """``module.name`` → every numba dispatcher defined (not just imported) in the package."""
    found = {}
    for info in pkgutil.walk_packages(turnout.__path__, "turnout."):
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            if (
                isinstance(value, numba.core.dispatcher.Dispatcher)
                and value.py_func.__module__ == module.__name__
            ):
                found[f"{module.__name__}.{name}"] = value
    return found


def test_every_compiled_function_releases_the_gil():
    found = dispatchers()
    assert len(found) > 100  # the walk found the package's kernels
    holding = sorted(name for name, d in found.items() if d.targetoptions.get("nogil") is not True)
    assert [n for n in holding if n not in ALLOWED] == []
    # the allow-list names no dispatcher that is gone or already releases the GIL
    assert sorted(ALLOWED) == holding

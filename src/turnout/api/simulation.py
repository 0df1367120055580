"""``turnout.Simulation``: one coupled run of a case, from the parts to a :class:`Result`.

Example: see :class:`Simulation`.

This module is the one place that calls the coupled engine (:mod:`turnout.simulation.run`,
:mod:`turnout.results.simulation`): :func:`_build`, :func:`_step` and :func:`_dataset`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import Any

from turnout import cache
from turnout.api.result import Result
from turnout.errors import InputError, TurnoutError
from turnout.fe.model import FEModel
from turnout.progress import Progress, ProgressArgument, reporting
from turnout.results.simulation import dofs_attributes, simulation_dataset
from turnout.simulation.case import Case, load_case
from turnout.simulation.run import Runner, build_simulation
from turnout.track.base import TrackFormulation

Parts = Any
"""What :func:`build_simulation` returns: the run's parts (``case``, ``model``, ``vehicle``,
``track``, …)."""
Record = Any
"""What :meth:`Runner.run` returns: the recorded run."""


# -- the engine: every call into it is here ---------------------------------------------------
def _build(case: Case) -> Parts:
    """The run's parts: FE model, vehicle, contact, track formulation (every cache they use
    under the root the case's options name, if they name one)."""
    with cache.root_at(case.options.cache_root):
        return build_simulation(case)


def _step(parts: Parts, progress: Progress | None) -> Record:
    """Static start, then the case's steps; Ctrl-C ends it early (an incomplete record)."""
    return Runner(parts).run(progress)


def _dataset(record: Record, parts: Parts, attrs: Mapping[str, Any]) -> Any:
    """The record as the run's dataset."""
    try:
        size = dofs_attributes(parts.track.dofs(int(parts.vehicle.axle_offsets.size)))
    except NotImplementedError:  # a formulation that does not say its size: the report says "–"
        size = {}
    extra = {**size, "fe_model_dofs": parts.model.dofs.n_dofs, **attrs}
    return simulation_dataset(record, parts.case, parts.vehicle.axle_offsets, extra)


# -- the façade -------------------------------------------------------------------------------
class Simulation:
    """A coupled run of ``case`` (a :class:`~turnout.simulation.case.Case` or a case TOML file)
    on ``formulation`` (default: the case's), with the formulation's options as keywords
    (``modal_cutoff_hz=750``; see :mod:`turnout.track.options`: an unknown name is an error
    naming the nearest known one) and ``distance_m`` [m], the distance run, if not the case's.

    Making it builds the parts (FE model, vehicle, contact, track); :meth:`run` runs it once.
    Use it as a context manager, or call :meth:`close`: the co-simulation's track runs in a
    worker process, which closing ends (also when the run fails).

    >>> import turnout
    >>> case = turnout.load_case("cases/plain-line-160.toml")
    >>> with turnout.Simulation(case, formulation="modal", modal_cutoff_hz=750,
    ...                         distance_m=0.2) as sim:
    ...     result = sim.run()
    >>> result.complete, result.formulation
    (True, 'modal')
    >>> bool(54e3 < result.summary()["static_Q_N"] < 55e3)   # N on each wheel
    True
    """

    def __init__(
        self,
        case: Case | str | Path,
        formulation: str | None = None,
        *,
        distance_m: float | None = None,
        **options: Any,
    ) -> None:
        resolved = case if isinstance(case, Case) else load_case(case)
        resolved = resolved.with_formulation(formulation)
        try:
            if distance_m is not None:
                resolved = replace(resolved, distance_m=distance_m)
            self.case: Case = resolved.with_options(**options)
            self._parts = _build(self.case)
        except InputError as error:  # the keyword given here, not the case's key, is named
            if distance_m is None or error.parameter != "run.distance_m":
                raise
            raise InputError("distance_m", error.value, error.allowed) from None
        self._ran = False
        self._closed = False

    @property
    def track(self) -> TrackFormulation:
        """The run's track formulation."""
        return self._parts.track

    @property
    def model(self) -> FEModel:
        """The run's FE track model."""
        return self._parts.model

    def run(
        self, progress: ProgressArgument = None, *, attrs: Mapping[str, Any] | None = None
    ) -> Result:
        """Run from static equilibrium over the case's distance; the :class:`Result` (Ctrl-C
        ends it early: ``result.complete`` is then False; so do rails that stop carrying the
        vehicle, and ``result.stopped`` says why). A static start whose wheels do not carry
        the vehicle is a :class:`~turnout.simulation.weight.WeightNotCarriedError`.

        ``progress``: None (silent), True (a bar on a terminal, lines with the time left
        otherwise: :mod:`turnout.progress`) or a callable ``progress(done, total)``; ``attrs``
        further attributes for the result's dataset."""
        if self._closed:
            raise TurnoutError("this Simulation is closed: make a new one")
        if self._ran:
            raise TurnoutError("a Simulation runs once: make a new one for another run")
        self._ran = True
        with reporting(progress, f"run {self.case.formulation}") as report:
            started = time.perf_counter()
            record = _step(self._parts, report)
            wall_s = time.perf_counter() - started
        return Result(_dataset(record, self._parts, {"wall_s": wall_s, **(attrs or {})}))

    def close(self) -> None:
        """End what the track holds outside this process (the co-simulation's worker); may be
        called more than once."""
        if not self._closed:
            self._closed = True
            self._parts.track.close()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<turnout.Simulation {self.case.formulation} of {self.case.source or 'a case'}>"

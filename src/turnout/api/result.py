"""``turnout.Result``: the outcome of a coupled run, its numbers, figures and file.

A result wraps the run's :class:`xarray.Dataset` (:mod:`turnout.results.simulation` describes
its variables: Q and Y per wheel, per rail body on a turnout, contact, rail and vehicle
motion, the case and the cost in the attributes) and says what a user asks of it most.

>>> import turnout                                                # doctest: +SKIP
>>> result = turnout.Result.load("results/through-modal.nc")      # doctest: +SKIP
>>> result.peaks("crossing")["axle1_right"].P1_N                  # doctest: +SKIP
218900.0
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from turnout.errors import InputError
from turnout.plots.forces import plot_wheel_force, plot_wheel_rail_forces
from turnout.report.peaks import PanelPeaks, panel_peaks
from turnout.results.netcdf import read_dataset, write_dataset

REQUIRED = ("Q", "Y", "wheel_x")
"""What a dataset must hold to be a coupled run's."""


class Result:
    """A coupled run: :attr:`dataset` and what is read from it.

    Args:
        dataset: a coupled run's dataset (``Simulation.run`` makes it, ``turnout run`` and
            :meth:`save` write it).

    >>> import tempfile, turnout
    >>> with turnout.Simulation("cases/plain-line-160.toml", distance_m=0.2) as sim:
    ...     result = sim.run()
    >>> bool(50e3 < result.max_Q()["axle1_right"] < 60e3)     # N
    True
    >>> result.peaks("crossing")["axle1_right"].P1_N is None  # a plain line has no crossing
    True
    >>> again = turnout.Result.load(result.save(tempfile.mkdtemp() + "/run.nc"))
    >>> again.complete, again.wheels[:2]
    (True, ('axle1_left', 'axle1_right'))
    >>> figure = again.plot_forces(wheel="axle1_right")       # a matplotlib Figure
    """

    def __init__(self, dataset: xr.Dataset) -> None:
        if not isinstance(dataset, xr.Dataset) or any(v not in dataset for v in REQUIRED):
            raise InputError(
                "dataset",
                type(dataset).__name__,
                "a coupled run's dataset (with " + ", ".join(REQUIRED) + ")",
            )
        self.dataset = dataset

    def __repr__(self) -> str:
        attrs = self.dataset.attrs
        state = "complete" if self.complete else "incomplete"
        return (
            f"<turnout.Result {attrs.get('formulation', '?')}, {self.dataset.sizes['time']} "
            f"samples, {state}>"
        )

    # -- what the attributes say ------------------------------------------------------------
    @property
    def complete(self) -> bool:
        """Whether the run went the whole distance (False: interrupted, Ctrl-C, or
        :attr:`stopped`)."""
        return bool(int(self.dataset.attrs.get("complete", 0)))

    @property
    def stopped(self) -> str:
        """Why the run ended early by itself ('' if it did not): its rails stopped carrying
        the vehicle (:class:`~turnout.simulation.weight.WeightWatch`)."""
        return str(self.dataset.attrs.get("stopped", ""))

    @property
    def cpu_s_per_simulated_s(self) -> float:
        """CPU seconds per simulated second of the time stepping (worker processes included)."""
        return float(self.dataset.attrs.get("cpu_s_per_simulated_s", float("nan")))

    @property
    def formulation(self) -> str:
        """The track formulation of the run."""
        return str(self.dataset.attrs.get("formulation", ""))

    @property
    def wheels(self) -> tuple[str, ...]:
        """The wheels: ``axle1_left``, ``axle1_right``, … ``axle4_right``."""
        return tuple(str(w) for w in self.dataset["wheel"].values)

    @property
    def case(self) -> dict[str, Any]:
        """The case of the run as plain data (the dataset's ``case`` attribute)."""
        return dict(json.loads(self.dataset.attrs.get("case", "{}")))

    def max_Q(self) -> dict[str, float]:
        """The largest Q [N] of each wheel over the run."""
        q = self.dataset["Q"]
        return {w: float(q.sel(wheel=w).max()) for w in self.wheels}

    def summary(self) -> dict[str, Any]:
        """Key figures: complete, steps, CPU s per simulated s, largest and static Q [N]."""
        return {
            "complete": self.complete,
            **({"stopped": self.stopped} if self.stopped else {}),
            "steps": int(self.dataset.attrs.get("steps", 0)),
            "cpu_s_per_simulated_s": self.cpu_s_per_simulated_s,
            "max_Q_N": self.max_Q(),
            "static_Q_N": float(np.asarray(self.dataset["Q"].isel(time=0)).mean()),
        }

    # -- numbers and figures ----------------------------------------------------------------
    def peaks(self, panel: str = "crossing") -> PanelPeaks:
        """The P1- and P2-type peaks of Q of every wheel over ``panel`` (``crossing``: the
        nose window, ``switch``: the switch panel), and of the force on each rail body the
        wheel touches there (see :mod:`turnout.report.peaks`).

        >>> peaks = result.peaks("crossing")                  # doctest: +SKIP
        >>> peaks["axle1_right"].P1_N, peaks["axle1_right"].P1_x_m  # doctest: +SKIP
        (218900.0, 47.15)
        >>> peaks["axle1_right"].bodies["crossing_rail"].P2_N  # doctest: +SKIP
        """
        return panel_peaks(self.dataset, panel)

    def plot_forces(
        self,
        ax: Axes | None = None,
        *,
        wheel: str = "axle1_right",
        variable: str = "Q",
        xlim: tuple[float, float] | None = None,
        title: str = "",
    ) -> Figure:
        """Q (or Y: ``variable``) [kN] of ``wheel`` against its model x [m] on ``ax`` (else a
        new figure); ``xlim`` [m] restricts the stretch drawn. Returns the figure."""
        label = self.formulation or "run"
        return plot_wheel_force(
            {label: self.dataset}, wheel=wheel, ax=ax, variable=variable, xlim=xlim, title=title
        )

    def plot_axle(
        self,
        axle: int = 1,
        *,
        fig: Figure | None = None,
        xlim: tuple[float, float] | None = None,
        title: str = "",
    ) -> Figure:
        """Q (top) and Y (bottom) of both wheels of ``axle`` (1 = leading) against position on
        ``fig`` (else a new figure): the paper's Figs 8-9. Returns the figure."""
        if axle not in (1, 2, 3, 4):
            raise InputError("axle", axle, "1, 2, 3 or 4")
        attrs = self.dataset.attrs
        title = title or f"{attrs.get('formulation', '')}, {attrs.get('speed_kmh', '')} km/h"
        if not self.complete:  # a partial run says so on its figure
            title += f" — PARTIAL: {int(attrs.get('steps', 0)):,} steps done, interrupted"
        return plot_wheel_rail_forces(self.dataset, fig=fig, axle=axle, xlim=xlim, title=title)

    # -- the file ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the run to the netCDF file ``path`` atomically (a reader sees the old file or
        the whole new one); returns the path. A partial run (interrupted) goes beside it, to
        :func:`partial_path` of ``path``, so that it never replaces a complete result."""
        target = Path(path) if self.complete else partial_path(path)
        return write_dataset(self.dataset, target)

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """The run in the netCDF file ``path`` (written by :meth:`save` or ``turnout run``)."""
        target = Path(path)
        allowed = "a netCDF file written by turnout.Result.save or `turnout run`"
        if not target.is_file():
            raise InputError("result", str(target), "an existing " + allowed.removeprefix("a "))
        try:
            ds = read_dataset(target)
        except (OSError, ValueError) as error:
            raise InputError("result", str(target), f"{allowed} ({type(error).__name__})") from None
        if any(v not in ds for v in REQUIRED):
            raise InputError("result", str(target), allowed + " (this one is not a coupled run)")
        return cls(ds)


def partial_path(path: str | Path) -> Path:
    """Where an interrupted run of output ``path`` is written: ``NAME.partial.nc`` beside it."""
    target = Path(path)
    return target.with_name(f"{target.stem}.partial{target.suffix or '.nc'}")

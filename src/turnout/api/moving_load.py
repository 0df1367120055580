"""Constant wheel loads moving along a track formulation (``turnout moving-load``): the rail
displacement under each wheel and the formulation's cost, as files
(:func:`analyse_moving_load`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from turnout.api.analyses import Loaded, output_path
from turnout.fe.model import FEModel
from turnout.plots import save_png
from turnout.plots.moving_load import plot_moving_load
from turnout.progress import ProgressArgument, reporting
from turnout.results.netcdf import moving_load_dataset, write_dataset
from turnout.track.moving_load import (
    MANCHESTER_AXLES_M,
    MovingLoadRun,
    moving_load_bytes,
    moving_load_track,
    route_for,
    run_moving_loads,
)
from turnout.validation import (
    MAX_RESULT_BYTES,
    require_choice,
    require_finite,
    require_positive,
    require_result_size,
    require_time_steps,
)

AXLES = {"vehicle": MANCHESTER_AXLES_M, "single": (0.0,)}
"""The axle arrangements by name: the Manchester vehicle's four axles, or one axle [m]."""


@dataclass(frozen=True)
class MovingLoadAnalysis:
    """What :func:`analyse_moving_load` computed and wrote.

    Attributes:
        run: the rail displacement under each wheel at each step, and the CPU time.
        formulation: the track formulation stepped.
        files: the netCDF file and the PNG figure written.
    """

    run: MovingLoadRun
    formulation: str
    files: tuple[Path, ...]

    @property
    def steps(self) -> int:
        """Time steps taken."""
        return int(self.run.time_s.size - 1)

    @property
    def max_deflection_m(self) -> float:
        """The largest vertical rail displacement under any wheel [m] (z downwards)."""
        return float(self.run.displacement_m[:, :, 1].max())

    def summary(self) -> dict[str, Any]:
        """Formulation, steps, largest deflection [m], CPU seconds per simulated second and
        the files (``--json``)."""
        return {
            "formulation": self.formulation,
            "steps": self.steps,
            "max_deflection_m": self.max_deflection_m,
            "cpu_s_per_simulated_s": self.run.cpu_s_per_simulated_s,
            "files": [str(p) for p in self.files],
        }


def analyse_moving_load(
    model: str | FEModel = "plain-line",
    *,
    overrides: Mapping[str, Any] | None = None,
    formulation: str = "fe",
    speed_kmh: float = 160.0,
    load_kN: float = 54.55,
    axles: str | Sequence[float] = "vehicle",
    dt: float = 1e-5,
    distance_m: float = 1.0,
    start_m: float | None = None,
    options: Mapping[str, Any] | None = None,
    out: str | Path = "results",
    progress: ProgressArgument = None,
) -> MovingLoadAnalysis:
    """Constant vertical wheel loads of ``load_kN`` [kN] each moving at ``speed_kmh`` [km/h]
    along the straight (through) route of ``model`` (with design ``overrides``) on the track
    ``formulation`` (with its ``options`` by name), time step ``dt`` [s], for ``distance_m``
    [m] from the leading axle at ``start_m`` [m] (default: every wheel on the track). ``axles``:
    ``vehicle`` (the Manchester vehicle's four axles), ``single``, or the axles' positions
    behind the leading one [m]. Written into ``out`` as ``moving_load_<formulation>.nc`` and
    ``.png``; ``progress`` as in :func:`turnout.progress.reporting`.

    >>> import tempfile, turnout
    >>> done = turnout.analyse_moving_load(overrides={"length": 12.0}, axles="single",
    ...     start_m=6.0, speed_kmh=7.2, distance_m=0.01, dt=1e-4, out=tempfile.mkdtemp())
    >>> bool(0.5e-3 < done.max_deflection_m < 2e-3)    # 54.55 kN on a 30–150 MN/m track
    True
    """
    if isinstance(axles, str):
        offsets = AXLES[require_choice("axles", axles, AXLES)]
    else:
        offsets = tuple(float(x) for x in axles)
    steps = require_time_steps(distance_m, speed_kmh, dt)
    require_result_size(
        "distance_m", distance_m, moving_load_bytes(steps, len(offsets)),
        f"the displacements of {steps:,} time steps",
        f"≤ {distance_m * MAX_RESULT_BYTES / moving_load_bytes(steps, len(offsets)):.4g} m fits",
    )  # fmt: skip
    speed = speed_kmh / 3.6
    require_positive("load_kN", load_kN)
    if start_m is not None:
        require_finite("start_m", start_m)
    loaded = Loaded.of(model, overrides)
    built = loaded.model
    route = route_for(built)
    x_min = min(float(built.coords[built.rail(r).nodes, 0].min()) for r in route.rails)
    x0 = x_min + max(offsets, default=0.0) + 1.0 if start_m is None else start_m
    track = moving_load_track(formulation, built, dt, route, options, matrices=loaded.matrices)
    try:
        with reporting(progress, "moving load") as report:
            run = run_moving_loads(
                track, route, start_x_m=x0, speed_m_per_s=speed, wheel_load_N=1e3 * load_kN,
                steps=steps, axles=offsets, progress=report,
            )  # fmt: skip
    finally:
        track.close()
    stem = f"moving_load_{formulation}"
    attrs = {**loaded.attrs("moving-load"), "formulation": formulation, "speed_kmh": speed_kmh,
             "load_kN": load_kN, "dt_s": dt}  # fmt: skip
    title = f"{formulation}: {speed_kmh:g} km/h, {load_kN:g} kN per wheel"
    files = (
        write_dataset(moving_load_dataset(run), output_path(out, stem, ".nc"), attrs),
        save_png(plot_moving_load(run, title=title), output_path(out, stem, ".png")),
    )
    return MovingLoadAnalysis(run, formulation, files)

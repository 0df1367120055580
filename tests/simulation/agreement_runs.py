"""The short runs of ``test_formulation_agreement.py``: the paper's two passages, each cut to
the panel it is checked on, on a turnout model cut to that panel and the track the vehicle
stands on (the design's ``window``).

Run as a script it makes some of those runs and saves them (one process per call, so the test
can run two at once, with one BLAS thread each)::

    python tests/simulation/agreement_runs.py OUT_DIR through:fe diverging:fe ...

Each run ``ROUTE:FORMULATION`` is written to ``OUT_DIR/ROUTE-FORMULATION.nc`` (the result's
dataset), its wall and CPU time to ``OUT_DIR/ROUTE-FORMULATION.json``.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class ShortRun:
    """One passage of a case file, cut: ``window`` of model x [m] modelled, the leading axle
    from ``start_m`` over ``distance_m``; ``panel`` and ``span_m`` the panel it is checked on
    (the names and spans of ``turnout compare``'s report)."""

    case_file: str
    window: tuple[float, float]
    start_m: float
    distance_m: float
    panel: str
    span_m: tuple[float, float]


ROUTES = {
    # facing, 160 km/h: the leading wheelset from 1.4 m before the crossing's nose window
    # (the throat's kink at 46.05 m, the nose tip at 46.9 m) to 0.6 m past it; the trailing
    # axle (21.56 m behind) from 23.44 m, 2.4 m ahead of the window's start
    "through": ShortRun("cases/through-160.toml", (21.0, 54.0), 45.0, 5.0, "crossing panel",
                        (40.0, 55.0)),
    # facing, 80 km/h: the leading wheelset from 1 m before the switch toe to 8.5 m past it,
    # over the stretch where the left wheel passes from the stock rail to the curved switch
    # rail (the switch rail carries from about 4 m, alone from 7 m; its head is at full
    # height from 8.15 m); the trailing axle from 22.56 m before the toe, on the front
    # extension
    "diverging": ShortRun("cases/diverging-80.toml", (-24.0, 12.0), -1.0, 9.5, "switch panel",
                          (0.0, 25.0)),
}  # fmt: skip

SWITCH_PEAK_SPAN_M = (0.0, 8.15)
"""Where the diverging run's switch peak is taken [m of model x]: from the toe to where the
curved switch rail's head reaches full height (the whole transfer from the stock rail)."""


def short_case(route: str) -> Any:
    """The case of ``route`` (its case file, its vehicle, speed, time step and output) on the
    cut model over the cut stretch."""
    import turnout

    run = ROUTES[route]
    case = turnout.load_case(REPO / run.case_file)
    model_set = {**case.model_set, "window": list(run.window)}
    return replace(case, model_set=model_set, start_m=run.start_m, distance_m=run.distance_m)


def run_one(route: str, formulation: str, out: Path) -> dict[str, float]:
    """Run ``formulation`` on ``route``'s short case; save its dataset and timings in ``out``."""
    import turnout

    wall, cpu = time.perf_counter(), time.process_time()
    with turnout.Simulation(short_case(route), formulation=formulation) as sim:
        built = time.perf_counter()
        result = sim.run()
    times = {
        "build_s": built - wall,
        "run_s": time.perf_counter() - built,
        "wall_s": time.perf_counter() - wall,
        "cpu_s": time.process_time() - cpu,
    }
    stem = out / f"{route}-{formulation}"
    result.dataset.to_netcdf(stem.with_suffix(".nc.tmp"))
    stem.with_suffix(".nc.tmp").replace(stem.with_suffix(".nc"))
    stem.with_suffix(".json").write_text(json.dumps(times))
    return times


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    for job in argv[1:]:
        route, formulation = job.split(":")
        times = run_one(route, formulation, out)
        print(f"{job}: " + ", ".join(f"{k} {v:.1f}" for k, v in times.items()), flush=True)
    return 0


if __name__ == "__main__":  # the guard a spawned co-simulation worker needs
    sys.exit(main(sys.argv[1:]))

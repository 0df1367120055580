"""Why co-running over-estimates P1 at the crossing: the nose under the wheel when it takes
the load, per formulation, and the point receptance of the nose, FE model against co-running.

    python benchmarks/crossing_transfer.py [--results results] [--route through]

Reads the runs of `turnout compare` (``results/<route>-<formulation>.nc``; `make run` writes
them). Printed per run: where the nose first carries the wheel crossing it, where it carries
more than the wing rail, and the nose's vertical deflection under the wheel then; and the
vertical point receptance at 47.15 m of the crossing rail of the 47 m-extension model and of
the co-running chain tuned to it, 100 Hz – 3 kHz.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from turnout.analysis.receptance import receptance
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import load_model
from turnout.report.agreement import CROSSING_WHEEL
from turnout.results.netcdf import read_dataset
from turnout.track.corunning_model import receptance_of
from turnout.track.corunning_tuning import tune_corunning
from turnout.track.registry import FORMULATIONS


def nose_at_transfer(path: Path, wheel: str) -> tuple[float, float, float]:
    """(x first touch, x dominant [m], nose deflection under the wheel then [m])."""
    ds = read_dataset(path)
    nose = json.loads(ds.attrs["rail_bodies"]).index("crossing_rail")
    x = ds["wheel_x"].sel(wheel=wheel).values
    body = ds["body"].sel(wheel=wheel).values
    q = ds["Q_body"].sel(wheel=wheel).values
    on_nose = np.where(body == nose, q, 0.0).sum(axis=1)
    first = int(np.nonzero(on_nose > 0.0)[0][0])
    dominant = int(np.nonzero(on_nose > q.sum(axis=1) - on_nose)[0][0])
    uz = ds["rail_displacement"].sel(wheel=wheel, direction="z").values[dominant]
    return float(x[first]), float(x[dominant]), float(uz)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--route", default="through")
    args = parser.parse_args()
    wheel = CROSSING_WHEEL[args.route]
    print(f"{args.route} route, {wheel}: the nose when it takes the wheel")
    for name in FORMULATIONS:
        path = args.results / f"{args.route}-{name}.nc"
        if path.exists():
            first, dominant, uz = nose_at_transfer(path, wheel)
            print(f"  {name:14s} first touch {first:.3f} m, carries most at {dominant:.3f} m, "
                  f"nose deflection then {uz * 1e3:.3f} mm")  # fmt: skip
    model = load_model("turnout", {"extension_front": 47.0})
    matrices = assemble(model)
    x = 47.15
    table = tune_corunning(
        model, rails=["crossing_rail"], positions=np.array([x - 0.05, x, x + 0.05]),
        matrices=matrices,
    )  # fmt: skip
    f = np.array([100.0, 300.0, 500.0, 700.0, 1000.0, 1500.0, 2000.0, 3000.0])
    fe = np.abs(receptance(matrices, [point_map(model, "crossing_rail", x, "z")], f).values)
    chain = np.abs(receptance_of(table.parameters_at(["crossing_rail"], [x]), 2 * np.pi * f))
    print(f"vertical point receptance of the crossing rail at {x} m [m/N]")
    for fi, a, b in zip(f, fe[:, 0, 0], chain[0, 1], strict=True):
        print(f"  {fi:6.0f} Hz  FE {a:.3e}  co-running {b:.3e}  ratio {b / a:.2f}")


if __name__ == "__main__":
    main()

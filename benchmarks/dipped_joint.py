"""P1 and P2 at a dipped joint: time-step and mesh convergence, and the trend with speed.

    python benchmarks/dipped_joint.py [--formulation fe]

A dipped joint (two 0.5 m ramps meeting 1.5 mm deep: 2 × 6 mrad) on both rails of a 45 m
plain line, the Manchester vehicle's leading wheelset meeting it 2.5 m after the start from
static equilibrium. P1: the peak within 20 mm after the joint; P2: the peak after that, before
the exit ramp ends.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from turnout.api.simulation import Simulation
from turnout.simulation.case import Case, Irregularity

RUNS = (
    (160.0, 2e-5, 4),
    (160.0, 1e-5, 4),
    (160.0, 5e-6, 4),
    (160.0, 1e-5, 8),
    (80.0, 1e-5, 4),
    (120.0, 1e-5, 4),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--formulation", default="fe")
    args = parser.parse_args()
    joint = Irregularity(kind="dipped-joint", position_m=27.0, length_m=1.0, depth_m=1.5e-3)
    base = Case(
        formulation=args.formulation, start_m=24.5, distance_m=4.5, every=1,
        irregularities=(joint,),
    )  # fmt: skip
    for speed, dt, per_span in RUNS:
        mesh = {"length": 45.0, "rail_elements_per_span": per_span}
        case = replace(base, speed_kmh=speed, dt_s=dt, model_set=mesh)
        with Simulation(case) as sim:
            ds = sim.run().dataset
        Q = ds["Q"].sel(wheel="axle1_right").values
        x = ds["x_front"].values
        p1 = Q[(x > 27.0) & (x < 27.02)].max()
        p2 = Q[(x > 27.02) & (x < 27.6)].max()
        print(
            f"{speed:5.0f} km/h  dt {dt:7.1e} s  {per_span} el/span:"
            f"  P1 {p1 / 1e3:6.1f} kN  P2 {p2 / 1e3:6.1f} kN"
        )


if __name__ == "__main__":
    main()

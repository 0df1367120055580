"""Every formulation coupled to the Manchester vehicle on plain line, against fe.

    python benchmarks/coupled_plain_line.py [--distance-m 3] [--out docs]

160 km/h on the 90 m plain line of cases/plain-line-160.toml, from static equilibrium: prints
per formulation the RMS and largest difference of Q and of the vertical rail displacement
under the leading wheels to fe's (relative to the static wheel load and to fe's largest
deflection) and the CPU s per simulated s; draws Q and Y of the leading wheelset for all of
them (coupled_plain_line.png).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from turnout.api.simulation import Simulation
from turnout.atomic import write_text
from turnout.plots import save_png
from turnout.plots.forces import plot_wheel_rail_forces
from turnout.simulation.case import load_case
from turnout.track.registry import FORMULATIONS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--distance-m", type=float, default=3.0)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args()
    base = replace(load_case("cases/plain-line-160.toml"), distance_m=args.distance_m, every=5)
    runs, figures = {}, {}
    for name in FORMULATIONS:
        options = {"coupling_hz": 500.0} if name == "modal-complex" else {}
        with Simulation(base, name, **options) as sim:
            runs[name] = sim.run().dataset
    fe = runs["fe"]
    static = float(fe["Q"].isel(time=0).mean())
    lead = ["axle1_left", "axle1_right"]
    u_fe = fe["rail_displacement"].sel(wheel=lead, direction="z").values
    for name, ds in runs.items():
        dq = ds["Q"].sel(wheel=lead).values - fe["Q"].sel(wheel=lead).values
        du = ds["rail_displacement"].sel(wheel=lead, direction="z").values - u_fe
        figures[name] = {
            "rms_dQ_rel": float(np.sqrt(np.mean(dq**2)) / static),
            "max_dQ_rel": float(np.abs(dq).max() / static),
            "rms_du_rel": float(np.sqrt(np.mean(du**2)) / np.abs(u_fe).max()),
            "cpu_s_per_simulated_s": float(ds.attrs["cpu_s_per_simulated_s"]),
        }
        f = figures[name]
        print(
            f"{name:<14} Q: RMS {100 * f['rms_dQ_rel']:5.2f} %  max {100 * f['max_dQ_rel']:5.2f} %"
            f"   u_z: RMS {100 * f['rms_du_rel']:5.2f} %"
            f"   {f['cpu_s_per_simulated_s']:6.1f} CPU s/s"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    figure = plot_wheel_rail_forces(
        runs, title="Manchester vehicle, 160 km/h, plain line: every formulation"
    )
    save_png(figure, args.out / "coupled_plain_line.png")
    write_text(json.dumps(figures, indent=2) + "\n", args.out / "coupled_plain_line.json")


if __name__ == "__main__":
    main()

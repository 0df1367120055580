"""CPU seconds per simulated second of each track formulation under 8 moving loads.

    python benchmarks/formulations.py [--formulations fe,cosim,modal,corunning] [--steps 300]

The Manchester vehicle's wheel positions (2.56 m wheelbase, 19 m bogie centres, 54.55 kN per
wheel) at 160 km/h on the through route of the turnout with the 47 m front extension, dt =
1e-5 s, loads prescribed (no vehicle): predict + compliance + advance per step, as the coupled
loop will call them. Set-up (modes, tuning, factorisation) is timed apart. Issue targets in CPU
s per simulated s: fe 60, cosim 80, modal 10, modal-complex 30, corunning 1.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from turnout.fe.assembly import assemble
from turnout.model import load_model
from turnout.track import ContactPoints
from turnout.track.registry import build_formulation, options_for

WHEEL_LOAD_N = 54.55e3
SPEED = 160 / 3.6


def wheel_positions(front_x: float) -> np.ndarray:
    """x of the 8 wheels' axles (4 axles) behind the leading one at ``front_x`` [m]."""
    axles = np.array([0.0, 2.56, 19.0, 21.56])
    return front_x - axles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--formulations", default="fe,cosim,modal,modal-complex,corunning")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--dt", type=float, default=1e-5)
    args = parser.parse_args()
    model = load_model("turnout", {"extension_front": 47.0})
    matrices = assemble(model)
    print(f"turnout with 47 m extension: {model.dofs.n_dofs} dofs, dt = {args.dt} s, 8 loads")
    rails = ("straight_stock_rail", "curved_stock_rail") * 4
    forces = np.tile([0.0, WHEEL_LOAD_N], (8, 1))
    for name in args.formulations.split(","):
        front = 30.0 + SPEED * args.dt * (args.steps + 20)
        stock = ("straight_stock_rail", "curved_stock_rail")
        start = time.perf_counter()
        options = options_for(name).along(stock, np.arange(0.3, front + 1.0, 0.3))
        track = build_formulation(name, model, args.dt, options, matrices=matrices)
        setup = time.perf_counter() - start

        def points_at(step: int) -> ContactPoints:
            x = wheel_positions(30.0 + SPEED * args.dt * step)
            return ContactPoints(rails, np.repeat(x, 2))

        track.static(points_at(0), forces)
        for step in range(1, 21):  # warm-up: compilation, first influence columns
            p = points_at(step)
            track.predict(p)
            if track.implicit:
                track.compliance(p)
            track.advance(p, forces)
        side = track.worker_cpu_s
        cpu, wall = time.process_time() + side(), time.perf_counter()
        for step in range(21, 21 + args.steps):
            p = points_at(step)
            track.predict(p)
            if track.implicit:
                track.compliance(p)
            track.advance(p, forces)
        cpu = time.process_time() + side() - cpu  # a worker process's CPU time included
        wall = time.perf_counter() - wall
        simulated = args.steps * args.dt
        print(
            f"{name:<12} set-up {setup:7.1f} s   {cpu / simulated:8.1f} CPU s/s   "
            f"{wall / simulated:8.1f} wall s/s (per step {1e3 * wall / args.steps:.2f} ms)"
        )
        track.close()


if __name__ == "__main__":
    main()

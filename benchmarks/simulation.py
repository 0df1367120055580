"""Cost of the coupled simulation: vehicle + contact per step, and whole runs per formulation.

    python benchmarks/simulation.py [--formulations fe,cosim,modal,modal-complex,corunning]
                                    [--distance-m 1.0]

(a) The vehicle and contact part of a step on top of the track (vehicle step, contact points,
    packing, the implicit wheel-rail solve with a 16 × 16 compliance), one rail body per wheel
    on plain line: µs per step and CPU s per simulated s (target: ≤ 20 µs, ≤ 2 CPU s/s).
(b) The Manchester vehicle at 160 km/h on the turnout model with the 47 m front extension,
    leading axle from the switch toe over ``--distance-m``: CPU s per simulated s of the whole
    coupled run for each formulation (set-up timed apart; issue targets of the track alone:
    fe 60, cosim 80, modal 10, modal-complex 30, corunning 1).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from turnout.api.simulation import Simulation
from turnout.simulation.case import Case
from turnout.simulation.run import Runner, build_simulation

DT = 1e-5


def vehicle_and_contact(steps: int = 20_000) -> float:
    """µs per step of everything but the track, the track's answers held fixed."""
    case = Case(formulation="corunning", model_set={"length": 40.0}, start_m=27.0, distance_m=1)
    runner = Runner(build_simulation(case))
    runner.start()
    predicted = np.asarray(runner.rail_u, dtype=float).copy()
    compliance = 3e-12 * np.eye(16)  # FE-like one-step compliance [m/N]
    sim = runner.sim
    start = time.process_time()
    for _ in range(steps):
        sim.vehicle.step(runner.q, runner.qd, runner.x_front, runner.wheel_forces, DT)
        runner.x_front += runner.speed * DT
        points = runner.points(runner.x_front)
        runner.contact(points, predicted, compliance)
    return 1e6 * (time.process_time() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--formulations", default="fe,cosim,modal,modal-complex,corunning")
    parser.add_argument("--distance-m", type=float, default=1.0)
    args = parser.parse_args()
    case = Case(  # from the switch toe: two rail bodies per wheel where the switch rail rises
        model="turnout", model_set={"extension_front": 47.0}, start_m=0.0,
        distance_m=args.distance_m, every=100,
    )  # fmt: skip
    print(f"turnout with 47 m extension, 160 km/h, dt = {DT:g} s, {args.distance_m:g} m")
    for name in args.formulations.split(","):
        options = {"coupling_hz": 500.0} if name == "modal-complex" else {}
        t0 = time.perf_counter()
        with Simulation(case, name, **options) as sim:
            setup = time.perf_counter() - t0
            result = sim.run()
        steps = int(result.dataset.attrs["steps"])
        print(
            f"{name:<14} set-up {setup:6.1f} s   coupled {result.cpu_s_per_simulated_s:7.1f}"
            f" CPU s/s   ({sim.model.dofs.n_dofs} track dofs, {steps} steps)"
        )
    us = vehicle_and_contact()
    print(
        f"vehicle + contact (plain line, one body per wheel) {us:5.1f} µs per step"
        f" = {us * 1e-6 / DT:5.2f} CPU s/s"
    )


if __name__ == "__main__":
    main()

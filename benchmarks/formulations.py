"""CPU seconds per simulated second of each track formulation's compiled kernel under 8 moving
loads: the track part of the coupled step, without the vehicle and the contact.

    python benchmarks/formulations.py [--formulations fe,cosim,modal,corunning] [--steps 3000]

A name with ``+sc`` (``modal+sc``, ``modal-complex+sc``) is that formulation with the static
correction of its truncated modes (``static_correction = true``).

The Manchester vehicle's wheel positions (2.56 m wheelbase, 19 m bogie centres, 54.55 kN per
wheel) at 160 km/h on the stock rails of the turnout with the 47 m front extension, dt = 1e-5
s, loads prescribed: per step the kernel's prediction and compliance and its advance
(:func:`turnout.track.base.track_predict`, :func:`~turnout.track.base.track_advance`), called
from a compiled loop as the coupled step calls them, 16 pairs of which 8 carry a wheel (one
rail body per wheel). Set-up (modes, tuning, factorisation) is timed apart; ``cosim`` counts
both processes.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from turnout.fe.assembly import assemble
from turnout.model import load_model
from turnout.track import ContactPoints
from turnout.track.base import track_advance, track_predict
from turnout.track.registry import build_formulation, options_for

WHEEL_LOAD_N = 54.55e3
SPEED = 160 / 3.6
AXLES = np.array([0.0, 2.56, 19.0, 21.56])


@numba.njit(nogil=True)
def _drive(kernel, body, x0, active, forces, dx, first, n):
    """Steps ``first`` … ``first + n`` of the loads moving by ``dx`` [m] per step."""
    m = body.size
    u, v = np.zeros((m, 2)), np.zeros((m, 2))
    c = np.zeros((2 * m, 2 * m))
    x = x0.copy()
    for i in range(first, first + n):
        for p in range(m):
            x[p] = x0[p] + i * dx
        track_predict(kernel, body, x, active, u, c)
        track_advance(kernel, body, x, active, forces, u, v)
    return u[0, 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--formulations", default="fe,cosim,modal,modal+sc,modal-complex,modal-complex+sc,corunning"
    )
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--dt", type=float, default=1e-5)
    args = parser.parse_args()
    model = load_model("turnout", {"extension_front": 47.0})
    matrices = assemble(model)
    print(f"turnout with 47 m extension: {model.dofs.n_dofs} dofs, dt = {args.dt} s, 8 loads")
    stock = ("straight_stock_rail", "curved_stock_rail")
    rails = tuple(r for r in stock for _ in (0, 1)) * 4  # two slots per wheel, one carrying
    x0 = np.repeat(30.0 - AXLES, 4)
    active = np.tile([True, False], 8)
    forces = np.zeros((16, 2))
    forces[active, 1] = WHEEL_LOAD_N
    body = np.array([model.rail_names.index(r) for r in rails], dtype=np.int64)
    dx = SPEED * args.dt
    for label in args.formulations.split(","):
        name, corrected = label.removesuffix("+sc"), label.endswith("+sc")
        front = 30.0 + dx * (args.steps + 20)
        start = time.perf_counter()
        options = options_for(name, {"static_correction": True} if corrected else None)
        options = options.along(stock, np.arange(0.3, front + 1.0, 0.3))
        track = build_formulation(name, model, args.dt, options, matrices=matrices)
        setup = time.perf_counter() - start
        track.static(ContactPoints(rails, x0), forces)
        reach = np.array([x0.min(), front + 0.5])
        track.prepare(body[active][:2], np.full(2, reach[0]), np.full(2, reach[1]))
        kernel = track.kernel(16)
        _drive(kernel, body, x0, active, forces, dx, 1, 20)  # compiled, first columns made
        side = track.worker_cpu_s
        cpu, wall = time.process_time() + side(), time.perf_counter()
        _drive(kernel, body, x0, active, forces, dx, 21, args.steps)
        cpu = time.process_time() + side() - cpu  # a worker process's CPU time included
        wall = time.perf_counter() - wall
        simulated = args.steps * args.dt
        print(
            f"{label:<17} set-up {setup:7.1f} s   {cpu / simulated:8.1f} CPU s/s   "
            f"{wall / simulated:8.1f} wall s/s (per step {1e3 * wall / args.steps:.2f} ms)"
        )
        track.close()


if __name__ == "__main__":
    main()

"""Cost of the coupled engine: CPU s per simulated s on the turnout, this engine against an earlier
one measured in the same run, and the cost of the vehicle, the contact and the loop per step.

    python benchmarks/simulation.py [--formulations corunning,modal,modal-100,fe,...]
        [--start-m 40] [--distance-m 5] [--baseline a0ba1d5 | --baseline none] [--json OUT]

(a) Vehicle, contact and the loop: the same run on a rigid track (a kernel that answers zero
    displacement and zero compliance, registered here through the track contract), µs per
    step — what the compiled step costs besides the track formulation (issue target ≤ 30 µs
    with tabulated FASTSIM and Hertz), with each tangential contact model and FASTSIM with
    the Kik–Piotrowski normal contact, alternating.
(b) Each formulation coupled on ``cases/through-160.toml``'s turnout (47 m front extension, two
    rail bodies per wheel where the route has them, dt = 1e-5 s), the leading axle from
    ``--start-m`` over ``--distance-m`` (default 40 → 45 m: the crossing panel, the wheels on
    wing rail and nose; the whole route is what `make run`'s effort table reports), both
    processes' CPU for ``cosim``; ``modal-100`` is ``modal`` with a 100 Hz cut-off (few modes:
    little but the loop). The *baseline* is the engine of ``--baseline`` (default a0ba1d5, the
    two Python runners this engine replaced), checked out into a temporary git worktree and
    run in a subprocess on the same stretch, alternating with ours, so both see the same
    machine; ratios are baseline / this engine. The baseline reads its own (legacy) caches:
    on a machine without them it first computes the 47 m turnout's modes (~15 min).
    Each run is warmed up (compiled code loaded) before it is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, NamedTuple

import numba
import numpy as np

import turnout
from turnout.simulation.run import Runner, build_simulation
from turnout.track.base import (
    KERNEL_IMPLICIT,
    ContactPoints,
    RailState,
    TrackFormulation,
    register_kernel,
)

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "through-160.toml"
ROWS = {  # label: (formulation, options of this engine, options of the baseline's Case)
    "corunning": ("corunning", {}, {}),
    "modal": ("modal", {}, {}),
    "modal-100": ("modal", {"modal_cutoff_hz": 100.0}, {"cutoff_hz": 100.0}),
    "modal-complex": ("modal-complex", {}, {}),
    "fe": ("fe", {}, {}),
    "cosim": ("cosim", {}, {}),
}
TARGETS = {"corunning": 5, "modal": 30, "modal-100": 6, "modal-complex": 40, "fe": 60, "cosim": 70}
"""Issue 11's targets [CPU s per simulated s]."""


# -- (a) a rigid track: the loop's cost without a formulation --------------------------------
class RigidKernel(NamedTuple):
    unused: np.ndarray


@numba.njit(cache=True, nogil=True)
def _rigid_predict(k, body, x, active, u, c):
    u[:] = 0.0
    c[:] = 0.0
    return KERNEL_IMPLICIT


@numba.njit(cache=True, nogil=True)
def _rigid_advance(k, body, x, active, forces, u, v):
    u[:] = 0.0
    v[:] = 0.0
    return 0


register_kernel(RigidKernel, _rigid_predict, _rigid_advance)


class RigidTrack(TrackFormulation):
    """Rails that do not move (a benchmark's stand-in, not a formulation to simulate with)."""

    name = "rigid"

    def static(self, points: ContactPoints, forces: np.ndarray) -> None:
        pass

    def state(self, points: ContactPoints) -> RailState:
        return RailState(np.zeros((len(points), 2)), np.zeros((len(points), 2)))

    def predict(self, points: ContactPoints) -> np.ndarray:
        return np.zeros((len(points), 2))

    def compliance(self, points: ContactPoints) -> np.ndarray:
        return np.zeros((2 * len(points), 2 * len(points)))

    def advance(self, points: ContactPoints, forces: np.ndarray) -> None:
        pass

    def kernel(self, n_points: int = 16) -> RigidKernel:
        return RigidKernel(np.zeros(1))


def loop_cost_us(
    start_m: float, distance_m: float, tangential: str = "fastsim", normal: str = "hertz"
) -> float:
    """µs per step of the coupled step on a rigid track, with the ``tangential`` and
    ``normal`` contact models."""
    case = replace(
        turnout.load_case(CASE), start_m=start_m, distance_m=distance_m, every=100,
        tangential=tangential, normal=normal,
    )  # fmt: skip
    Runner(build_simulation(replace(case, distance_m=0.01), track=RigidTrack(case.dt_s))).run()
    record = Runner(build_simulation(case, track=RigidTrack(case.dt_s))).run()
    return 1e6 * record.cpu_s / record.steps_done


# -- (b) the formulations, this engine and the baseline's -------------------------------------
def ours(label: str, start_m: float, distance_m: float) -> float:
    name, options, _ = ROWS[label]
    case = replace(turnout.load_case(CASE), start_m=start_m, every=100)
    with turnout.Simulation(case, name, distance_m=distance_m, **options) as sim:
        return float(sim.run().cpu_s_per_simulated_s)


BASELINE_RUN = textwrap.dedent(
    """
    import json, sys
    from dataclasses import replace
    from turnout.simulation.case import load_case
    from turnout.simulation.run import Runner, build_simulation
    case_file, name, start, distance, options = sys.argv[1:6]
    case = replace(load_case(case_file), formulation=name, options=json.loads(options),
                   start_m=float(start), distance_m=float(distance), every=100)
    sim = build_simulation(case)
    try:
        Runner(build_simulation(replace(case, distance_m=0.01), track=sim.track)).run()  # warm
        record = Runner(sim).run()
    finally:
        getattr(sim.track, "close", lambda: None)()
    print(json.dumps({"cpu_s_per_s": record.cpu_s / (record.steps_done * case.dt_s)}))
    """
)


class Baseline:
    """The engine of ``revision`` in a temporary worktree, run in subprocesses."""

    def __init__(self, revision: str) -> None:
        self.revision = revision
        self._dir = tempfile.TemporaryDirectory(prefix="turnout-baseline-")
        self.path = Path(self._dir.name) / "tree"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(self.path), revision],
            check=True, capture_output=True, text=True,
        )  # fmt: skip

    def run(self, label: str, start_m: float, distance_m: float) -> float:
        name, _, options = ROWS[label]
        env = {**os.environ, "PYTHONPATH": str(self.path / "src")}
        env.pop("TURNOUT_CACHE_DIR", None)  # its own (legacy) cache layout
        args = [str(CASE), name, str(start_m), str(distance_m), json.dumps(options)]
        done = subprocess.run(
            [sys.executable, "-c", BASELINE_RUN, *args], env=env, capture_output=True, text=True
        )
        if done.returncode != 0:
            raise RuntimeError(f"baseline {label}: {done.stderr.strip().splitlines()[-1:]}")
        return float(json.loads(done.stdout.strip().splitlines()[-1])["cpu_s_per_s"])

    def close(self) -> None:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(self.path)],
            capture_output=True,
        )  # fmt: skip
        self._dir.cleanup()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--formulations", default=",".join(ROWS))
    parser.add_argument("--start-m", type=float, default=40.0)
    parser.add_argument("--distance-m", type=float, default=5.0)
    parser.add_argument("--baseline", default="a0ba1d5", help="a git revision, or 'none'")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args()
    labels = [s.strip() for s in args.formulations.split(",") if s.strip()]
    start, distance = args.start_m, args.distance_m
    print(
        f"through route (47 m extension), 160 km/h, dt = 1e-5 s, leading axle {start:g} → "
        f"{start + distance:g} m; CPU s per simulated s; {os.cpu_count()} cores"
    )
    baseline = None
    if args.baseline != "none":
        try:
            baseline = Baseline(args.baseline)
        except (OSError, subprocess.CalledProcessError) as error:
            print(f"baseline {args.baseline} unavailable ({error}); ours only")
    figures: dict[str, Any] = {"start_m": start, "distance_m": distance, "rows": {}}
    print(f"{'formulation':<15}{'baseline':>10}{'this engine':>13}{'ratio':>8}{'target':>8}")
    try:
        for label in labels:
            old = baseline.run(label, start, distance) if baseline is not None else float("nan")
            new = ours(label, start, distance)
            figures["rows"][label] = {"baseline": old, "new": new, "target": TARGETS[label]}
            print(f"{label:<15}{old:>10.1f}{new:>13.1f}{old / new:>8.2f}{TARGETS[label]:>8}")
    finally:
        if baseline is not None:
            baseline.close()
    models = [("polach", "hertz"), ("fastsim", "hertz"), ("fastsim", "kik-piotrowski")]
    for tangential, normal in models * 2:  # alternating: the same machine for each
        t0 = time.perf_counter()
        us = loop_cost_us(start, distance, tangential, normal)
        figures[f"vehicle_contact_loop_us_per_step_{tangential}_{normal}"] = us
        print(
            f"vehicle + contact ({tangential}, {normal}) + loop (rigid track): {us:.1f} µs per "
            f"step = {us * 0.1:.2f} CPU s/s (target ≤ 30 µs with Hertz; "
            f"{time.perf_counter() - t0:.0f} s)"
        )
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()

"""All formulations under the same 8 moving loads on the turnout's through route, against fe.

    python benchmarks/compare_moving_loads.py [--start-m 0] [--distance-m 3] [--run-in-m 0]
        [--out results] [--name compare_moving_loads] [--formulations fe,cosim,...]
        [--save-runs FILE.npz] [--load-runs FILE.npz]

The Manchester vehicle's wheel positions (2.56 m wheelbase, 19 m bogie centres: 4 wheelsets, 8
wheels) with 54.55 kN per wheel at 160 km/h, from the leading axle at ``--start-m`` over
``--distance-m``; e.g. ``--start-m 40 --distance-m 12`` is a full passage of the leading wheelset
through the crossing panel (closure rail → crossing rail from the throat ~46.05 m → through rail
behind from ~51.9 m, past the theoretical crossing point ~46.7 m), ``--start-m 0 --distance-m 8``
the switch panel (curved stock rail → straight switch rail at 5 m). Every formulation starts
from its static equilibrium under the 8 loads, which is not the steady state of loads moving at
160 km/h (fe's is ~6 % shallower): ``--run-in-m 1`` starts the loads 1 m earlier and leaves that
start-up transient (~20 ms) out of the comparison. All 4 axles must stay on the model's rails.

Prints, and writes to ``<out>/<name>.json``, per formulation the RMS and the largest difference
of the vertical rail displacement to FEDirect's, relative to fe's largest deflection, over the
wheel samples in each panel (by the wheel's own position: switch panel x < 25 m, crossing panel
x ≥ 40 m, and all), the same for the leading right wheel alone, and the CPU seconds per simulated
second of the stepping. Draws ``<out>/<name>.png``: (a) the vertical rail displacement under the
leading right wheel against its position for each formulation, with the rail body it is on
marked, and (b) the difference to fe.

``--save-runs`` keeps the raw runs (npz) and ``--load-runs`` redraws from them without stepping.
The cosim formulation runs with ``placement="inline"`` so that its track side's CPU time is
counted (``"process"`` gives bit-identical displacements, its worker's CPU is not counted).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from turnout.fe.assembly import assemble
from turnout.model import load_model
from turnout.model.registry import design_from
from turnout.plots._common import new_figure, save_png
from turnout.track.moving_load import (
    MANCHESTER_AXLES_M,
    MovingLoadRun,
    Route,
    moving_load_track,
    route_for,
    run_moving_loads,
)
from turnout.track.registry import FORMULATIONS

SPEED_M_PER_S = 160 / 3.6
WHEEL_LOAD_N = 54.55e3
SWITCH_PANEL_END_M = 25.0
CROSSING_PANEL_START_M = 40.0
LEADING_RIGHT = 1
"""Wheel index of the leading axle's right wheel (wheels: axle 1 left, axle 1 right, …)."""

COLOURS = {
    "fe": "black",
    "cosim": "tab:orange",
    "modal": "tab:blue",
    "modal-complex": "tab:green",
    "corunning": "tab:red",
}
STYLES = {"fe": "-", "cosim": "--", "modal": "-", "modal-complex": "-", "corunning": "-"}


def check_on_model(model, route: Route, x_wheels: NDArray[np.float64]) -> None:
    """Every wheel (all axles, every step) lies on the rail body the route puts it on."""
    for side in (0, 1):
        names = route.rails_at(side, x_wheels.ravel())
        for name in sorted(set(names)):
            on = np.array([n == name for n in names])
            x_rail = model.coords[model.rail(name).nodes, 0]
            x = x_wheels.ravel()[on]
            if x.min() < x_rail.min() - 1e-9 or x.max() > x_rail.max() + 1e-9:
                raise SystemExit(
                    f"wheels at x = {x.min():.2f} … {x.max():.2f} m on {name}, which spans "
                    f"{x_rail.min():.2f} … {x_rail.max():.2f} m: choose --start-m/--distance-m "
                    "so that every axle stays on the model"
                )


def after_run_in(run: MovingLoadRun, run_in_steps: int) -> MovingLoadRun:
    """``run`` from step ``run_in_steps`` on; the CPU time is the stepping's, pro rata."""
    if run_in_steps == 0:
        return run
    kept = run.time_s.size - 1 - run_in_steps
    return dataclasses.replace(
        run,
        time_s=run.time_s[run_in_steps:],
        leading_x_m=run.leading_x_m[run_in_steps:],
        displacement_m=run.displacement_m[run_in_steps:],
        rails=run.rails[run_in_steps:],
        cpu_s=run.cpu_s * kept / (run.time_s.size - 1),
    )


def simulate(args: argparse.Namespace, model, route: Route, steps: int, run_in_steps: int) -> dict:
    matrices = assemble(model)
    runs: dict[str, MovingLoadRun] = {}
    setup_s: dict[str, float] = {}
    for name in args.formulations.split(","):
        options = {"coupling_hz": args.coupling_hz} if name == "modal-complex" else {}
        started = time.perf_counter()
        track = moving_load_track(name, model, args.dt, route, options, matrices=matrices)
        setup_s[name] = time.perf_counter() - started
        print(f"{name}: set up in {setup_s[name]:.1f} s, stepping …", flush=True)
        run = run_moving_loads(
            track, route, start_x_m=args.start_m - SPEED_M_PER_S * args.dt * run_in_steps,
            speed_m_per_s=SPEED_M_PER_S, wheel_load_N=WHEEL_LOAD_N, steps=run_in_steps + steps,
        )  # fmt: skip
        print(f"{name}: {run.cpu_s:.1f} CPU s of stepping", flush=True)
        runs[name] = after_run_in(run, run_in_steps)
        track.close()
    return {"runs": runs, "setup_s": setup_s}


def save_runs(path: Path, runs: dict[str, MovingLoadRun], setup_s: dict[str, float]) -> None:
    arrays: dict[str, NDArray] = {}
    for name, run in runs.items():
        arrays[f"{name}/time_s"] = run.time_s
        arrays[f"{name}/leading_x_m"] = run.leading_x_m
        arrays[f"{name}/axle_offsets_m"] = run.axle_offsets_m
        arrays[f"{name}/displacement_m"] = run.displacement_m
        arrays[f"{name}/rails"] = np.array(run.rails)
        arrays[f"{name}/cpu_s"] = np.array(run.cpu_s)
        arrays[f"{name}/setup_s"] = np.array(setup_s.get(name, np.nan))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, names=np.array(list(runs)), **arrays)


def load_runs(path: Path) -> dict:
    data = np.load(path)
    runs, setup_s = {}, {}
    for name in (str(n) for n in data["names"]):
        runs[name] = MovingLoadRun(
            time_s=data[f"{name}/time_s"],
            leading_x_m=data[f"{name}/leading_x_m"],
            axle_offsets_m=data[f"{name}/axle_offsets_m"],
            displacement_m=data[f"{name}/displacement_m"],
            rails=[list(row) for row in data[f"{name}/rails"]],
            cpu_s=float(data[f"{name}/cpu_s"]),
        )
        setup_s[name] = float(data[f"{name}/setup_s"])
    return {"runs": runs, "setup_s": setup_s}


def difference_stats(diff: NDArray, reference: NDArray, mask: NDArray) -> dict | None:
    """RMS and max |diff| over the samples in ``mask``, in % of fe's largest deflection there."""
    if not mask.any():
        return None
    scale = float(np.abs(reference[mask]).max())
    return {
        "samples": int(mask.sum()),
        "fe_max_deflection_mm": 1e3 * scale,
        "rms_diff_percent": 100 * float(np.sqrt(np.mean(diff[mask] ** 2))) / scale,
        "max_diff_percent": 100 * float(np.abs(diff[mask]).max()) / scale,
    }


def compare(runs: dict[str, MovingLoadRun], setup_s: dict[str, float]) -> dict:
    fe = runs["fe"]
    reference = fe.displacement_m[:, :, 1]
    x_wheel = fe.leading_x_m[:, None] - np.repeat(fe.axle_offsets_m, 2)[None, :]
    panels = {
        "switch": x_wheel < SWITCH_PANEL_END_M,
        "crossing": x_wheel >= CROSSING_PANEL_START_M,
        "all": np.ones_like(x_wheel, dtype=bool),
    }
    table = {}
    for name, run in runs.items():
        diff = run.displacement_m[:, :, 1] - reference
        lead = np.zeros_like(x_wheel, dtype=bool)
        lead[:, LEADING_RIGHT] = True
        table[name] = {
            "cpu_s": run.cpu_s,
            "cpu_s_per_simulated_s": run.cpu_s_per_simulated_s,
            "setup_wall_s": setup_s.get(name),
            "all_wheels": {p: difference_stats(diff, reference, m) for p, m in panels.items()},
            "leading_right_wheel": {
                p: difference_stats(diff, reference, m & lead) for p, m in panels.items()
            },
        }
    return table


def print_table(table: dict) -> None:
    def cell(stats: dict | None) -> str:
        if stats is None:
            return f"{'–':>15}"
        return f"{stats['rms_diff_percent']:6.2f} {stats['max_diff_percent']:7.2f} %"

    print("RMS / max difference to fe [% of fe's largest deflection in the panel], all 8 wheels")
    print(f"{'':<14} {'switch x<25 m':>15} {'crossing x≥40 m':>15} {'all':>15} {'CPU s/s':>10}")
    for name, row in table.items():
        w = row["all_wheels"]
        print(
            f"{name:<14} {cell(w['switch'])} {cell(w['crossing'])} {cell(w['all'])} "
            f"{row['cpu_s_per_simulated_s']:10.1f}"
        )
    print("the same, leading right wheel only")
    for name, row in table.items():
        w = row["leading_right_wheel"]
        print(f"{name:<14} {cell(w['switch'])} {cell(w['crossing'])} {cell(w['all'])}")


def rail_spans(x: NDArray, rails: list[str]) -> list[tuple[float, float, str]]:
    """(from x, to x, rail) of each stretch of ``x`` on the same rail body."""
    spans, start = [], 0
    for i in range(1, len(rails) + 1):
        if i == len(rails) or rails[i] != rails[start]:
            spans.append((float(x[start]), float(x[i - 1]), rails[start]))
            start = i
    return spans


def draw(runs: dict[str, MovingLoadRun], path: Path, crossing_point_m: float) -> Path:
    fe = runs["fe"]
    x = fe.leading_x_m  # leading axle = leading right wheel position
    figure = new_figure((10.0, 6.5))
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for name, run in runs.items():
        kw = {"color": COLOURS.get(name), "ls": STYLES.get(name, "-"), "lw": 1.0, "label": name}
        top.plot(x, 1e3 * run.displacement_m[:, LEADING_RIGHT, 1], **kw)
        if name != "fe":
            diff = run.displacement_m[:, LEADING_RIGHT, 1] - fe.displacement_m[:, LEADING_RIGHT, 1]
            bottom.plot(x, 1e6 * diff, **kw)
    bottom.axhline(0.0, color="black", lw=0.8)
    spans = rail_spans(x, [r[LEADING_RIGHT] for r in fe.rails])
    shades = ("0.93", "1.0")
    for i, (a, b, rail) in enumerate(spans):
        for axes in (top, bottom):
            axes.axvspan(a, b, color=shades[i % 2], zorder=0, lw=0)
            if i:
                axes.axvline(a, color="0.4", lw=0.8, ls=":")
        narrow = b - a < 0.1 * (x[-1] - x[0])  # a short last stretch: label it from its end
        top.text(
            b if narrow else 0.5 * (a + b), 1.01, rail.replace("_", " "),
            transform=top.get_xaxis_transform(), ha="right" if narrow else "center",
            va="bottom", fontsize=8,
        )  # fmt: skip
    if x[0] <= crossing_point_m <= x[-1]:
        for axes in (top, bottom):
            axes.axvline(crossing_point_m, color="tab:purple", lw=0.8, ls="-.")
        top.text(
            crossing_point_m, 0.02, f" theoretical crossing point {crossing_point_m:.2f} m",
            color="tab:purple",
            transform=top.get_xaxis_transform(), fontsize=8, rotation=90, va="bottom",
        )  # fmt: skip
    top.invert_yaxis()
    top.set_ylabel("(a) vertical rail displacement\nunder the leading right wheel [mm]")
    top.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    bottom.set_ylabel("(b) difference to fe [µm]\n(negative: less deflection)")
    bottom.set_xlabel("leading axle (right wheel) position along the through route x [m]")
    for axes in (top, bottom):
        axes.grid(alpha=0.3)
        axes.set_xlim(x[0], x[-1])
    return save_png(figure, path)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--formulations", default=",".join(FORMULATIONS))
    parser.add_argument("--distance-m", type=float, default=3.0)
    parser.add_argument("--start-m", type=float, default=0.0, help="leading axle's start [m]")
    parser.add_argument(
        "--run-in-m",
        type=float,
        default=0.0,
        help="start the loads this far before --start-m (from their static equilibrium) and "
        "leave the start-up transient out of the comparison [m]",
    )
    parser.add_argument("--dt", type=float, default=1e-5)
    parser.add_argument(
        "--coupling-hz",
        type=float,
        default=500.0,
        help="modal-complex: modes coupled by the FE damping below this",
    )
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--name", default="compare_moving_loads", help="figure / JSON stem")
    parser.add_argument("--save-runs", type=Path, help="keep the raw runs in this .npz")
    parser.add_argument("--load-runs", type=Path, help="redraw from a --save-runs file")
    args = parser.parse_args()
    model = load_model("turnout")
    route = route_for(model)
    steps = round(args.distance_m / (SPEED_M_PER_S * args.dt))
    run_in_steps = round(args.run_in_m / (SPEED_M_PER_S * args.dt))
    lead = args.start_m + SPEED_M_PER_S * args.dt * np.arange(-run_in_steps, steps + 1)
    check_on_model(model, route, lead[:, None] - np.asarray(MANCHESTER_AXLES_M)[None, :])
    if args.load_runs is not None:
        done = load_runs(args.load_runs)
    else:
        if "fe" not in args.formulations.split(","):
            parser.error("--formulations must include fe (the reference)")
        done = simulate(args, model, route, steps, run_in_steps)
        if args.save_runs is not None:
            save_runs(args.save_runs, done["runs"], done["setup_s"])
    runs = done["runs"]
    fe = runs["fe"]
    print(
        f"{fe.time_s.size - 1} steps of {fe.time_s[1] - fe.time_s[0]:g} s, leading axle "
        f"x = {fe.leading_x_m[0]:.2f} → {fe.leading_x_m[-1]:.2f} m at 160 km/h, "
        f"{WHEEL_LOAD_N / 1e3:g} kN per wheel; fe max deflection "
        f"{1e3 * np.abs(fe.displacement_m[:, :, 1]).max():.3f} mm"
    )
    table = compare(runs, done["setup_s"])
    print_table(table)
    _, design = design_from("turnout")
    figure = draw(runs, args.out / f"{args.name}.png", design.crossing_point)
    summary = {
        "command": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "steps": int(fe.time_s.size - 1),
        "dt_s": float(fe.time_s[1] - fe.time_s[0]),
        "leading_x_m": [float(fe.leading_x_m[0]), float(fe.leading_x_m[-1])],
        "speed_m_per_s": SPEED_M_PER_S,
        "wheel_load_N": WHEEL_LOAD_N,
        "axle_offsets_m": list(MANCHESTER_AXLES_M),
        "panels": {
            "switch": f"wheel x < {SWITCH_PANEL_END_M} m",
            "crossing": f"wheel x >= {CROSSING_PANEL_START_M} m",
        },
        "differences": "vertical rail displacement minus fe's, RMS and max |.| over the "
        "panel's wheel samples, in % of fe's largest |deflection| over the same samples",
        "leading_right_wheel_rails": [
            {"from_x_m": a, "to_x_m": b, "rail": r}
            for a, b, r in rail_spans(fe.leading_x_m, [r[LEADING_RIGHT] for r in fe.rails])
        ],
        "formulations": table,
    }
    target = figure.with_suffix(".json")
    target.write_text(json.dumps(summary, indent=2) + "\n")
    print("wrote", figure, "and", target)


if __name__ == "__main__":
    main()

"""``turnout run CASE.toml`` and ``turnout plot RESULT.nc``: the coupled simulation's commands."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from turnout import cli_support as cs
from turnout.errors import InputError

JsonOption = Annotated[
    bool, typer.Option("--json", help="Print key figures as one JSON object on stdout, only.")
]


def run_case(
    case_file: Annotated[Path, typer.Argument(help="Case TOML file (see cases/).")],
    formulation: Annotated[
        str | None,
        typer.Option(
            help="Override the case's formulation: fe, cosim, modal, modal-complex, corunning."
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Result netCDF file (default: the case's).")
    ] = None,
    distance: Annotated[
        float | None, typer.Option("--distance-m", help="Override the distance run [m].")
    ] = None,
    json_: JsonOption = False,
) -> None:
    """Run the vehicle over the track of a case: wheel-rail forces, contact, rail and vehicle
    motion to netCDF (written atomically; Ctrl-C keeps what was computed, flagged incomplete)."""
    from dataclasses import replace

    from turnout.results.netcdf import write_dataset
    from turnout.results.simulation import simulation_dataset
    from turnout.simulation.case import load_case
    from turnout.simulation.run import Runner, build_simulation
    from turnout.track.registry import FORMULATIONS
    from turnout.validation import require_choice

    case = load_case(case_file)
    if formulation is not None:
        require_choice("--formulation", formulation, FORMULATIONS)
        case = case.with_formulation(formulation)
    if distance is not None:
        case = replace(case, distance_m=distance)
    path = out or Path(case.output.replace("{formulation}", case.formulation))
    sim = build_simulation(case)
    try:
        with cs.progress_bar(f"run {case.formulation}", cs.show_progress(json_)) as progress:
            record = Runner(sim).run(progress)
    finally:
        close = getattr(sim.track, "close", None)
        if close is not None:
            close()
    ds = simulation_dataset(
        record, case, sim.vehicle.axle_offsets, {"n_track_dofs": sim.model.dofs.n_dofs}
    )
    write_dataset(ds, path)
    peaks = {str(w): float(ds["Q"].sel(wheel=w).max()) for w in ds.wheel.values}
    summary: dict[str, Any] = {
        "output": str(path),
        "complete": record.complete,
        "steps": record.steps_done,
        "cpu_s_per_simulated_s": ds.attrs["cpu_s_per_simulated_s"],
        "max_Q_N": peaks,
        "static_Q_N": float(np.asarray(record.Q[0]).mean()),
    }
    if json_:
        cs.emit_json(summary)
    else:
        cs.print_table("Run", [(k, v) for k, v in summary.items() if k != "output"], [path])
    if not record.complete:
        raise typer.Exit(130)


def plot_result(
    result: Annotated[Path, typer.Argument(help="netCDF file written by `turnout run`.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="PNG file (default: beside it).")
    ] = None,
    axle: Annotated[int, typer.Option(help="Axle to draw, 1 = leading.")] = 1,
) -> None:
    """Q and Y of an axle against position (the paper's Figs 8-9)."""
    from turnout.plots.forces import plot_wheel_rail_forces
    from turnout.results.netcdf import read_dataset

    if axle not in (1, 2, 3, 4):
        raise InputError("--axle", axle, "1, 2, 3 or 4")
    if not result.exists():
        raise InputError("result", str(result), "an existing netCDF file from `turnout run`")
    ds = read_dataset(result)
    if "Q" not in ds:
        raise InputError("result", str(result), "a netCDF file written by `turnout run`")
    path = out or result.with_suffix(".png")
    title = f"{ds.attrs.get('formulation', '')}, {ds.attrs.get('speed_kmh', '')} km/h"
    plot_wheel_rail_forces(ds, path, axle=axle, title=title)
    typer.echo(str(path))


def register(app: typer.Typer) -> None:
    """Add the simulation commands to the CLI."""
    app.command("run")(run_case)
    app.command("plot")(plot_result)
    app.command("compare")(compare)


def compare(
    route: Annotated[str, typer.Option(help="through, diverging or both.")] = "through",
    formulations: Annotated[
        str, typer.Option(help="Comma-separated: fe,cosim,modal,modal-complex,corunning.")
    ] = "fe,cosim,modal,modal-complex,corunning",
    cutoffs: Annotated[
        str, typer.Option(help="Modal cut-offs of the study on the through route [Hz].")
    ] = "100,250,500,750,1000,2000",
    quick: Annotated[bool, typer.Option(help="A short plain-line version (for tests).")] = False,
    scheduler: Annotated[
        str | None, typer.Option(help="Address of a running Dask scheduler (default: local).")
    ] = None,
    workers: Annotated[
        int | None, typer.Option(help="Local Dask workers (default: one per core; 0: none).")
    ] = None,
    out: Annotated[Path, typer.Option("--out", file_okay=False)] = Path("results"),
    json_: JsonOption = False,
) -> None:
    """Run the formulations side by side on Dask and write results/report.html."""
    from turnout.report.compare import plan, prepare_modes, run_tasks
    from turnout.report.html import write_report

    started = time.perf_counter()
    routes = ["through", "diverging"] if route == "both" else [route]
    names = [n.strip() for n in formulations.split(",") if n.strip()]
    try:
        cut = [float(c) for c in cutoffs.split(",") if c.strip()]
    except ValueError:
        raise InputError("--cutoffs", cutoffs, "comma-separated frequencies in Hz") from None
    tasks = plan(routes, names, cut, out, quick=quick)
    prepare_modes(tasks)
    with cs.progress_bar("compare", cs.show_progress(json_)) as progress:
        summaries = run_tasks(tasks, scheduler=scheduler, workers=workers, progress=progress)
    wall_s = time.perf_counter() - started  # modes, cluster start-up and runs
    report = write_report(summaries, out, wall_s=wall_s)
    if json_:
        cs.emit_json({"report": str(report), "runs": summaries, "wall_s": wall_s})
    else:
        import json

        from turnout.report.agreement import agreement_rows

        rows = [(s["label"], f"{s['cpu_s_per_simulated_s']:.1f} CPU s/s") for s in summaries]
        rows.append(("wall time of the comparison", f"{wall_s:.0f} s"))
        cs.print_table("Compare", rows)
        numbers = json.loads(report.with_name("agreement.json").read_text(encoding="utf-8"))
        cs.print_table("Agreement with fe", agreement_rows(numbers), [report])

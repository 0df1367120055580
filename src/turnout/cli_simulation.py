"""``turnout run``, ``turnout plot`` and ``turnout compare``: the coupled simulation's commands,
each a call of the Python API (:class:`turnout.Simulation`, :class:`turnout.Result`,
:class:`turnout.Study`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from turnout import cli_support as cs
from turnout.track.registry import FORMULATIONS

JsonOption = Annotated[
    bool, typer.Option("--json", help="Print key figures as one JSON object on stdout, only.")
]


def run_case(
    case_file: Annotated[Path, typer.Argument(help="Case TOML file (see cases/).")],
    formulation: Annotated[
        str | None,
        typer.Option(help="Override the case's formulation: " + ", ".join(FORMULATIONS) + "."),
    ] = None,
    option: Annotated[
        list[str] | None,
        typer.Option(
            "--option",
            metavar="NAME=VALUE",
            help="Formulation option, repeatable (modal_cutoff_hz=750; see track/options.py).",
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
    from turnout.api.simulation import Simulation
    from turnout.atomic import require_writable_file
    from turnout.validation import require_choice

    if formulation is not None:
        require_choice("--formulation", formulation, FORMULATIONS)
    with Simulation(case_file, formulation, distance_m=distance, **cs.options(option)) as sim:
        path = require_writable_file("--out", out or sim.case.output_path)
        result = sim.run(progress=cs.progress(json_))
    path = result.save(path)  # an interrupted run goes beside a complete one: NAME.partial.nc
    summary: dict[str, Any] = {"output": str(path), **result.summary()}
    if json_:
        cs.emit_json(summary)
    else:
        cs.print_table("Run", [(k, v) for k, v in summary.items() if k != "output"], [path])
    if result.stopped:  # a failure, its partial result kept for a look at where and why
        from turnout.errors import TurnoutError

        raise TurnoutError(f"{result.stopped} (what it computed is in {path})")
    if not result.complete:
        raise typer.Exit(130)


def plot_result(
    result: Annotated[Path, typer.Argument(help="netCDF file written by `turnout run`.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="PNG file (default: beside it).")
    ] = None,
    axle: Annotated[int, typer.Option(help="Axle to draw, 1 = leading.")] = 1,
) -> None:
    """Q and Y of an axle against position (the paper's Figs 8-9)."""
    from turnout.api.result import Result
    from turnout.errors import InputError
    from turnout.plots import save_png

    if axle not in (1, 2, 3, 4):
        raise InputError("--axle", axle, "1, 2, 3 or 4")
    path = save_png(Result.load(result).plot_axle(axle), out or result.with_suffix(".png"))
    typer.echo(str(path))


def compare(
    route: Annotated[str, typer.Option(help="through, diverging or both.")] = "through",
    formulations: Annotated[
        str, typer.Option(help="Comma-separated: " + ",".join(FORMULATIONS) + ".")
    ] = ",".join(FORMULATIONS),
    cutoffs: Annotated[
        str, typer.Option(help="Modal cut-offs of the study on the through route [Hz].")
    ] = "100,250,500,750,1000,2000",
    quick: Annotated[bool, typer.Option(help="A short plain-line version (for tests).")] = False,
    executor: Annotated[
        str, typer.Option(help="dask (independent tasks on a cluster) or serial (here).")
    ] = "dask",
    scheduler: Annotated[
        str | None, typer.Option(help="Address of a running Dask scheduler (default: local).")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="Local Dask workers, >= 1 (default: one per core)."),
    ] = None,
    out: Annotated[Path, typer.Option("--out", file_okay=False)] = Path("results"),
    reuse: Annotated[
        bool,
        typer.Option(
            help="Read a run's complete result from --out where the same case, files and code "
            "wrote it (--no-reuse: run every one again)."
        ),
    ] = True,
    json_: JsonOption = False,
) -> None:
    """Run the formulations side by side on Dask and write results/report.html."""
    from turnout.api.study import Study
    from turnout.errors import InputError

    if workers is not None and workers < 1:  # before any case is read or cluster started
        raise InputError("--workers", workers, "≥ 1 worker processes (--executor serial: none)")
    study = Study.comparison(
        route, cs.names(formulations), cs.frequencies("--cutoffs", cutoffs), quick=quick, out=out
    )
    done = study.run(
        executor, scheduler=scheduler, workers=workers, progress=cs.progress(json_), reuse=reuse
    )
    report = done.report(out)
    if json_:
        cs.emit_json({"report": str(report), "runs": done.summaries, "wall_s": done.wall_s})
        return
    from turnout.report.agreement import agreement_rows

    read = " (read from an earlier run)"
    rows = [
        (s["label"], f"{s['cpu_s_per_simulated_s']:.1f} CPU s/s" + (read if s["reused"] else ""))
        for s in done.summaries
    ]
    rows.append(("wall time of the comparison", f"{done.wall_s:.0f} s"))
    cs.print_table("Compare", rows)
    cs.print_table("Agreement with fe", agreement_rows(done.agreement(out)), [report])


def register(app: typer.Typer) -> None:
    """Add the simulation commands to the CLI."""
    app.command("run")(run_case)
    app.command("plot")(plot_result)
    app.command("compare")(compare)

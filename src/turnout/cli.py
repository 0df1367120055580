"""The ``turnout`` command line: track analyses of an FE model, written as netCDF and PNG.

Every command takes ``--model`` (a generator name: ``plain-line``, ``turnout``; a .toml design
file; an Abaqus .inp deck), repeated ``--set KEY=VALUE`` design overrides and ``--json`` (key
figures as one JSON object on stdout, nothing else there). Bad input ends with one line
``error: ...`` on stderr and exit code 2. ``model export`` writes a model as an Abaqus deck or a
VTU file for ParaView, ``model plot`` draws its top view (the paper's Figure A1).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from typer.core import TyperGroup

from turnout import cli_support as cs
from turnout.cli_cache import register as register_cache
from turnout.cli_simulation import register as register_simulation
from turnout.errors import InputError, TurnoutError
from turnout.track.registry import FORMULATIONS, frequency_formulations

_FORMULATIONS = FORMULATIONS
_FREQUENCY_FORMULATIONS = frequency_formulations()


def _click_exception_type() -> type[Exception]:
    # typer ≥ 0.2x vendors click privately, older typer uses click: reach ClickException through
    # a public subclass of it instead of importing either
    for cls in typer.BadParameter.__mro__:
        if cls.__name__ == "ClickException":
            return cls
    return typer.BadParameter


_CLICK_EXCEPTION = _click_exception_type()


def _fail(message: str, code: int) -> NoReturn:
    sys.stderr.write(f"error: {cs.one_line(message)}\n")
    sys.exit(code)


class _Group(TyperGroup):
    """Turns bad input into one stderr line ``error: ...`` and exit code 2, no traceback."""

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        def run() -> Any:
            return super(_Group, self).main(
                args, prog_name, complete_var, False, windows_expand_args, **extra
            )

        if not standalone_mode:  # an embedding caller handles exceptions itself
            return run()
        try:
            result = run()
        except InputError as error:
            _fail(str(error), 2)
        except _CLICK_EXCEPTION as error:
            message = getattr(error, "format_message", error.__str__)()
            if type(error).__name__ == "NoArgsIsHelpError":  # the help text, not an error line
                sys.stderr.write(f"{message}\n")
                sys.exit(2)
            _fail(message, int(getattr(error, "exit_code", 1)))
        except typer.Abort:
            _fail("aborted", 1)
        except (TurnoutError, OSError) as error:
            _fail(str(error), 1)
        sys.exit(result if isinstance(result, int) else 0)


app = typer.Typer(
    cls=_Group,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,  # help texts carry units in brackets, [m/N], not markup
    help="Railway track dynamics: FE track models, stiffness, receptance and eigenmodes.",
)
model_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Inspect FE models.")
app.add_typer(model_app, name="model")
register_simulation(app)
register_cache(app)


class ExportFormat(StrEnum):
    """File format of ``model export``: an Abaqus input deck or a VTU file (ParaView)."""

    abaqus = "abaqus"
    vtk = "vtk"


EXPORT_SUFFIXES = {".inp": ExportFormat.abaqus, ".vtu": ExportFormat.vtk}


class Direction(StrEnum):
    """Load and response direction: z vertical (positive downwards), y lateral."""

    z = "z"
    y = "y"


ModelOption = Annotated[
    str,
    typer.Option(
        "--model",
        help="Generator name (plain-line, turnout), a .toml design file or an Abaqus .inp deck.",
    ),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set", metavar="KEY=VALUE", help="Design override, repeatable (length=120, gauge=1.435)."
    ),
]
JsonOption = Annotated[
    bool, typer.Option("--json", help="Print key figures as one JSON object on stdout, only.")
]
OutOption = Annotated[
    Path, typer.Option("--out", file_okay=False, help="Folder for the netCDF and PNG files.")
]
DirectionOption = Annotated[
    Direction, typer.Option("--direction", help="z vertical (downwards) or y lateral.")
]
FmaxOption = Annotated[float, typer.Option("--fmax", help="Highest frequency [Hz].")]
CacheOption = Annotated[
    Path | None, typer.Option("--cache-dir", file_okay=False, help="Cache folder for eigenmodes.")
]
OptionOption = Annotated[
    list[str] | None,
    typer.Option(
        "--option",
        metavar="NAME=VALUE",
        help="Track formulation option, repeatable (modal_cutoff_hz=750, coupling_hz=500).",
    ),
]


_NAMES = {"z": "vertical", "y": "lateral"}


def _mn(value: float) -> str:
    return f"{value / 1e6:.1f} MN/m"


@app.command()
def stiffness(
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    rail: Annotated[str | None, typer.Option(help="Rail body (default left_rail).")] = None,
    direction: DirectionOption = Direction.z,
    out: OutOption = Path("results"),
) -> None:
    """Point stiffness [N/m] of a rail above every rail pad and at every mid-span."""
    from turnout.analysis.points import default_rail
    from turnout.analysis.static import stiffness_along
    from turnout.plots import plot_stiffness, save_png
    from turnout.results import stiffness_dataset, write_dataset

    loaded = cs.load(model, set_)
    rail = rail or default_rail(loaded.model)
    ts = stiffness_along(loaded.model, loaded.matrices, rail, direction=direction.value)
    stem = f"stiffness_{rail}_{direction.value}"
    files = [
        write_dataset(
            stiffness_dataset(ts), cs.output_path(out, stem, ".nc"), loaded.attrs("stiffness")
        ),
        save_png(plot_stiffness(ts), cs.output_path(out, stem, ".png")),
    ]
    k = ts.stiffness_N_per_m
    if json_:
        cs.emit_json(
            {
                "rail": rail,
                "direction": direction.value,
                "position_m": ts.position_m.round(9),  # mesh coordinates to the nanometre
                "stiffness_N_per_m": k,
                "files": files,
            }
        )
        return
    rows = [("rail", f"{rail} ({direction.value})"), ("positions", k.size)]
    rows += [("minimum", _mn(k.min())), ("mean", _mn(k.mean())), ("maximum", _mn(k.max()))]
    cs.print_table("Track stiffness", rows, files)


@app.command()
def receptance(
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    at: Annotated[
        list[str] | None,
        typer.Option("--at", metavar="RAIL:X", help="Point on a rail at x [m], repeatable."),
    ] = None,
    node: Annotated[
        list[str] | None,
        typer.Option("--node", metavar="NAME_OR_ID", help="A rail node, repeatable."),
    ] = None,
    direction: DirectionOption = Direction.z,
    fmin: Annotated[float, typer.Option(help="Lowest frequency [Hz].")] = 10.0,
    fmax: FmaxOption = 2000.0,
    n: Annotated[int, typer.Option(help="Number of frequencies (log spaced).")] = 400,
    out: OutOption = Path("results"),
    formulation: Annotated[
        str,
        typer.Option(
            help="Track formulation whose own frequency response is wanted: "
            + ", ".join(_FREQUENCY_FORMULATIONS)
            + " (fe: the direct FE receptance)."
        ),
    ] = "fe",
    modal_cutoff_hz: Annotated[
        float, typer.Option("--modal-cutoff-hz", help="Modal cut-off frequency [Hz].")
    ] = 2000.0,
) -> None:
    """Point (and transfer) receptance [m/N] of rail points over a frequency range."""
    from turnout.analysis.points import collect_points
    from turnout.analysis.receptance import frequency_grid
    from turnout.analysis.receptance import receptance as compute
    from turnout.plots import plot_receptance, save_png
    from turnout.progress import reporting
    from turnout.results import receptance_dataset, write_dataset
    from turnout.track.frequency import formulation_receptance
    from turnout.track.registry import options_type
    from turnout.validation import require_choice

    if not at and not node:
        raise typer.BadParameter(
            "give at least one --at RAIL:X or --node NAME_OR_ID", param_hint="'--at'"
        )
    require_choice("--formulation", formulation, _FREQUENCY_FORMULATIONS)
    frequencies = frequency_grid(fmin, fmax, n)
    loaded = cs.load(model, set_)
    points = collect_points(loaded.model, at or [], node or [], direction.value)
    if formulation == "fe":
        with reporting(cs.progress(json_), "receptance") as progress:
            rec = compute(
                loaded.matrices,
                [p.mapping(loaded.model) for p in points],
                frequencies,
                labels=[p.label for p in points],
                progress=progress,
            )
    else:
        takes_cutoff = "modal_cutoff_hz" in options_type(formulation).names()
        options = {"modal_cutoff_hz": modal_cutoff_hz} if takes_cutoff else {}
        rec = formulation_receptance(
            loaded.model, points, frequencies, formulation, options, matrices=loaded.matrices
        )
    stem = "receptance_" + points[0].label.replace(":", "_")
    stem += f"_{len(points)}points" if len(points) > 1 else ""
    stem += "" if formulation == "fe" else f"_{formulation}"
    attrs = {
        **loaded.attrs("receptance"),
        "points": [p.as_dict() for p in points],
        "formulation": formulation,
    }
    title = f"{_NAMES[direction.value]} receptance"
    files = [
        write_dataset(receptance_dataset(rec), cs.output_path(out, stem, ".nc"), attrs),
        save_png(plot_receptance(rec, title=title), cs.output_path(out, stem, ".png")),
    ]
    if json_:
        data: dict[str, Any] = {
            "frequency_hz": rec.frequency_hz,
            "amplitude_m_per_N": rec.amplitude_m_per_N[:, 0, 0],
            "phase_deg": rec.phase_deg[:, 0, 0],
        }
        if len(points) > 1:
            data["points"] = [p.label for p in points]
        cs.emit_json({**data, "files": files})
        return
    from turnout.api.analyses import point_figures

    rows: list[tuple[str, Any]] = [("frequencies", f"{fmin:g}–{fmax:g} Hz, {n} log spaced")]
    for index in range(len(points)):
        rows.append((points[index].label, cs.describe_point(point_figures(rec, index), fmin)))
    cs.print_table("Receptance", rows, files)


@app.command("compare-receptance")
def compare_receptance(
    model: ModelOption = "turnout",
    set_: SetOption = None,
    json_: JsonOption = False,
    node: Annotated[
        list[str] | None,
        typer.Option("--node", metavar="NAME_OR_ID", help="Rail node, repeatable."),
    ] = None,
    direction: DirectionOption = Direction.z,
    formulations: Annotated[
        str, typer.Option(help="Comma-separated: " + ", ".join(_FREQUENCY_FORMULATIONS) + ".")
    ] = ",".join(_FREQUENCY_FORMULATIONS),
    cutoffs: Annotated[
        str, typer.Option(help="Modal cut-offs [Hz] for the cut-off study (Figure 16).")
    ] = "100,250,500,750,1000,2000",
    fmin: Annotated[float, typer.Option(help="Lowest frequency [Hz].")] = 10.0,
    fmax: FmaxOption = 2000.0,
    n: Annotated[int, typer.Option(help="Number of frequencies (log spaced).")] = 300,
    out: OutOption = Path("results"),
) -> None:
    """The paper's Figures 5–6 for every formulation (one figure per node), the modal damping
    law (Figure 4) and the modal cut-off study at the last node (Figure 16)."""
    from turnout.api.analyses import compare_receptance as compare

    summary = compare(
        model,
        overrides=cs.overrides(set_),
        nodes=node,
        direction=direction.value,
        formulations=cs.names(formulations),
        cutoffs=cs.frequencies("--cutoffs", cutoffs),
        fmin_hz=fmin,
        fmax_hz=fmax,
        n=n,
        out=out,
    )
    if json_:
        cs.emit_json(summary)
        return
    errors = summary["rms_amplitude_difference_to_fe_dB"]
    rows = [(f"{node} {f}", f"{e:.2f} dB RMS vs fe") for node, d in errors.items()
            for f, e in d.items()]  # fmt: skip
    cs.print_table("Receptance comparison", rows, [Path(p) for p in summary["files"]])


@app.command("moving-load")
def moving_load(
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    formulation: Annotated[str, typer.Option(help=", ".join(_FORMULATIONS) + ".")] = "fe",
    speed_kmh: Annotated[float, typer.Option("--speed-kmh", help="Speed [km/h].")] = 160.0,
    load_kn: Annotated[float, typer.Option("--load-kN", help="Load per wheel [kN].")] = 54.55,
    axles: Annotated[
        str, typer.Option(help="vehicle (the Manchester vehicle's 4 axles) or single.")
    ] = "vehicle",
    dt: Annotated[float, typer.Option(help="Time step [s].")] = 1e-5,
    distance: Annotated[float, typer.Option("--distance-m", help="Distance run [m].")] = 1.0,
    start: Annotated[
        float | None,
        typer.Option("--start-m", help="Leading axle's start [m]; default: all wheels on track."),
    ] = None,
    option: OptionOption = None,
    out: OutOption = Path("results"),
) -> None:
    """Constant wheel loads moving along the straight (through) route: rail displacement under
    each wheel and the formulation's CPU seconds per simulated second."""
    from turnout.plots import save_png
    from turnout.plots.moving_load import plot_moving_load
    from turnout.progress import reporting
    from turnout.results.netcdf import moving_load_dataset, write_dataset
    from turnout.track.moving_load import (
        MANCHESTER_AXLES_M,
        moving_load_track,
        route_for,
        run_moving_loads,
    )
    from turnout.validation import require_choice, require_positive

    require_choice("--axles", axles, ("vehicle", "single"))
    speed = require_positive("--speed-kmh", speed_kmh) / 3.6
    require_positive("--load-kN", load_kn)
    require_positive("--distance-m", distance)
    offsets = MANCHESTER_AXLES_M if axles == "vehicle" else (0.0,)
    loaded = cs.load(model, set_)
    route = route_for(loaded.model)
    x_min = min(
        float(loaded.model.coords[loaded.model.rail(r).nodes, 0].min()) for r in route.rails
    )
    x0 = x_min + offsets[-1] + 1.0 if start is None else start
    track = moving_load_track(
        formulation, loaded.model, dt, route, cs.options(option), matrices=loaded.matrices
    )
    steps = max(round(distance / (speed * dt)), 1)
    try:
        with reporting(cs.progress(json_), "moving load") as progress:
            run = run_moving_loads(
                track, route, start_x_m=x0, speed_m_per_s=speed, wheel_load_N=1e3 * load_kn,
                steps=steps, axles=offsets, progress=progress,
            )  # fmt: skip
    finally:
        track.close()
    stem = f"moving_load_{formulation}"
    attrs = {**loaded.attrs("moving-load"), "formulation": formulation, "speed_kmh": speed_kmh,
             "load_kN": load_kn, "dt_s": dt}  # fmt: skip
    title = f"{formulation}: {speed_kmh:g} km/h, {load_kn:g} kN per wheel"
    files = [
        write_dataset(moving_load_dataset(run), cs.output_path(out, stem, ".nc"), attrs),
        save_png(plot_moving_load(run, title=title), cs.output_path(out, stem, ".png")),
    ]
    summary = {
        "formulation": formulation,
        "steps": steps,
        "max_deflection_m": float(run.displacement_m[:, :, 1].max()),
        "cpu_s_per_simulated_s": run.cpu_s_per_simulated_s,
        "files": files,
    }
    if json_:
        cs.emit_json(summary)
        return
    rows = [(k, v) for k, v in summary.items() if k != "files"]
    cs.print_table("Moving load", rows, files)


@app.command()
def modes(
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    fmax: FmaxOption = 2000.0,
    count_only: Annotated[
        bool, typer.Option("--count-only", help="Only count the modes (inertia, fast).")
    ] = False,
    cache_dir: CacheOption = None,
    vtk: Annotated[
        bool, typer.Option("--vtk", help="Also write the mode shapes as modes.vtu (ParaView).")
    ] = False,
    max_vtk_modes: Annotated[
        int, typer.Option("--max-vtk-modes", help="Mode shapes written with --vtk.")
    ] = 100,
    out: OutOption = Path("results"),
) -> None:
    """Eigenfrequencies [Hz] of the undamped track below --fmax (or only their number)."""
    from turnout.analysis import modal  # lazily: the CLI works while modal is being changed
    from turnout.api.analyses import compute_modes
    from turnout.validation import require_positive, require_positive_int

    require_positive("fmax", fmax)
    loaded = cs.load(model, set_)
    K, M = loaded.matrices.K, loaded.matrices.M
    if count_only:
        count = modal.count_eigenvalues_below(K, M, fmax)
        if json_:
            cs.emit_json({"n_modes": count})
        else:
            cs.print_table("Eigenmodes", [(f"modes below {fmax:g} Hz", count)])
        return
    if vtk:
        require_positive_int("max-vtk-modes", max_vtk_modes)
    result, path = compute_modes(loaded, fmax, cache_dir, out, cs.progress(json_))
    files = [path]
    if vtk:
        from turnout.results.vtk import write_modes_vtk

        vtu = cs.output_path(out, "modes", ".vtu")
        files.append(write_modes_vtk(loaded.model, result, vtu, max_modes=max_vtk_modes))
    f = result.frequencies_hz
    if json_:
        cs.emit_json({"n_modes": int(f.size), "frequencies_hz": f, "files": files})
        return
    rows: list[tuple[str, Any]] = [(f"modes below {fmax:g} Hz", f.size)]
    if f.size:
        rows.append(("lowest, highest", f"{f.min():.2f} Hz, {f.max():.2f} Hz"))
    cs.print_table("Eigenmodes", rows, files)


@model_app.command("info")
def model_info(
    model: ModelOption = "plain-line", set_: SetOption = None, json_: JsonOption = False
) -> None:
    """Size and make-up of a model: nodes, elements by type, active dofs, rails, length."""
    from turnout.analysis.points import model_info as info_of

    built, _ = cs.build(model, set_)
    info = info_of(built)
    if json_:
        cs.emit_json(info)
        return
    rows: list[tuple[str, Any]] = [(key, info[key]) for key in ("model", "nodes", "active_dofs")]
    rows += [(f"elements: {kind}", count) for kind, count in info["elements"].items()]
    rows += [("rails", ", ".join(info["rails"])), ("length", f"{info['length_m']:.3f} m")]
    rows += [(f"node {name}", node) for name, node in info["named_nodes"].items()]
    cs.print_table("Model", rows)


@model_app.command("export")
def model_export(
    output: Annotated[
        Path,
        typer.Option(
            "-o", "--output", dir_okay=False, help="File to write (.inp for abaqus, .vtu for vtk)."
        ),
    ],
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    format_: Annotated[
        ExportFormat | None,
        typer.Option(
            "--format",
            help="abaqus (input deck) or vtk (VTU for ParaView); default from the suffix of -o.",
        ),
    ] = None,
) -> None:
    """Write the model as an Abaqus input deck or a VTU file (beams, bushings, node ids)."""
    if format_ is None:
        if output.suffix.lower() not in EXPORT_SUFFIXES:
            raise InputError("--format", None, "abaqus or vtk (the suffix of -o is neither)")
        format_ = EXPORT_SUFFIXES[output.suffix.lower()]
    built, _ = cs.build(model, set_)
    if format_ is ExportFormat.abaqus:
        from turnout.fe.abaqus import write_deck  # lazily: the deck writer may be absent

        path = Path(write_deck(built, output))
    else:
        from turnout.results.vtk import write_model_vtk

        path = write_model_vtk(built, output)
    if json_:
        cs.emit_json(
            {
                "model": built.name,
                "format": format_.value,
                "nodes": built.n_nodes,
                "active_dofs": built.dofs.n_dofs,
                "files": [path],
            }
        )
        return
    rows: list[tuple[str, Any]] = [("model", built.name), ("format", format_.value)]
    rows += [("nodes", built.n_nodes), ("active_dofs", built.dofs.n_dofs)]
    cs.print_table("Model export", rows, [path])


@model_app.command("plot")
def model_plot(
    output: Annotated[
        Path, typer.Option("-o", "--output", dir_okay=False, help="PNG file to write.")
    ],
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    panel: Annotated[
        list[str] | None,
        typer.Option(
            "--panel",
            metavar="NAME_OR_X0:X1",
            help="Panel, repeatable: switch, crossing, all or X0:X1 [m]."
            " Default: switch and crossing for a turnout, all otherwise.",
        ),
    ] = None,
) -> None:
    """Top view of the model: rails (named, one colour each), sleepers and named nodes."""
    from turnout.plots import save_png
    from turnout.plots.layout import plot_layout

    built, _ = cs.build(model, set_)
    panels = [cs.parse_panel(text) for text in panel] if panel else "auto"
    path = save_png(plot_layout(built, panels=panels), output)
    if json_:
        cs.emit_json({"model": built.name, "files": [path]})
        return
    cs.print_table("Model plot", [("model", built.name)], [path])


@app.command()
def analyse(
    model: ModelOption = "plain-line",
    set_: SetOption = None,
    json_: JsonOption = False,
    out: OutOption = Path("results"),
    fmin: Annotated[float, typer.Option(help="Lowest receptance frequency [Hz].")] = 10.0,
    fmax: Annotated[
        float, typer.Option(help="Highest receptance frequency and mode cut-off [Hz].")
    ] = 2000.0,
    n: Annotated[int, typer.Option(help="Number of receptance frequencies.")] = 400,
    mode_count_only: Annotated[
        bool, typer.Option("--mode-count-only", help="Count the modes, skip computing them.")
    ] = False,
    cache_dir: CacheOption = None,
) -> None:
    """The standard track analyses: stiffness along a rail, point receptances (at the model's
    named reference nodes, the paper's Table 2, where it has them; else above a sleeper and at
    mid-span at mid-length), and all modes below --fmax with their count."""
    from turnout.api.analyses import analyse as run_analyses

    summary = run_analyses(
        model,
        overrides=cs.overrides(set_),
        out=out,
        fmin_hz=fmin,
        fmax_hz=fmax,
        n=n,
        mode_count_only=mode_count_only,
        cache_dir=cache_dir,
        progress=cs.progress(json_),
    )
    if json_:
        cs.emit_json(summary)
        return
    _print_summary(summary, [*map(Path, summary["files"]), out / "summary.json"])


def _print_summary(summary: dict[str, Any], files: Sequence[Path]) -> None:
    k = summary["stiffness"]
    rows: list[tuple[str, Any]] = [
        (
            "model",
            f"{summary['model']}, {summary['length_m']:.1f} m, {summary['active_dofs']} dofs",
        ),
        (f"stiffness {k['rail']} (z)", f"{_mn(k['min_N_per_m'])} – {_mn(k['max_N_per_m'])}"),
        (
            "  above sleeper, mid-span",
            f"{_mn(k['above_sleeper_N_per_m'] or float('nan'))}, "
            f"{_mn(k['mid_span_N_per_m'] or float('nan'))}",
        ),
    ]
    for name, points in summary["receptance"].items():
        for where, figures in points.items():
            label = f"{name} receptance, {where.replace('_', ' ')}"
            rows.append((label, cs.describe_point(figures, summary["fmin_hz"])))
    m = summary["modes"]
    rows.append((f"modes below {m['fmax_hz']:g} Hz", m["n_modes"]))
    cs.print_table("Track analysis", rows, files)


if __name__ == "__main__":
    app()

"""The ``turnout`` command line: track analyses of an FE model, written as netCDF and PNG.

Every command takes ``--model`` (a generator name: ``plain-line``, ``turnout``; a .toml design
file; an Abaqus .inp deck), repeated ``--set KEY=VALUE`` design overrides and ``--json`` (key
figures as one JSON object on stdout, nothing else there). Bad input ends with one line
``error: ...`` on stderr and exit code 2. ``model export`` writes a model as an Abaqus deck or a
VTU file for ParaView, ``model plot`` draws its top view (the paper's Figure A1).

Each command parses its options, makes one call into the package (:mod:`turnout.api`,
:func:`turnout.model.model_info`) and prints what it returns: a table, or its ``summary()``
with ``--json``. An :class:`~turnout.errors.InputError` of the call names the command's option
where one takes the parameter (``speed_kmh`` → ``--speed-kmh``).
"""

from __future__ import annotations

import signal
import sys
import warnings
from collections.abc import Sequence
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from typer.core import TyperGroup

from turnout import cli_support as cs
from turnout.cache import CacheWarning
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


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """A warning as one line ``warning: ...`` on stderr (a cache rebuilt, a cache not
    writable), not Python's two lines with the source file and line."""
    text = cs.one_line(str(message))
    if not issubclass(category, CacheWarning):
        text = f"{category.__name__}: {text}"
    sys.stderr.write(f"warning: {text}\n")


def _terminate_as_interrupt(signum: int, frame: Any) -> None:
    """SIGTERM (what Slurm, systemd and container runtimes send) as Ctrl-C: a run stops at its
    next block of steps and keeps what it computed, marked incomplete."""
    raise KeyboardInterrupt


class _Group(TyperGroup):
    """Turns bad input into one stderr line ``error: ...`` and exit code 2, no traceback; a
    SIGTERM is handled as Ctrl-C."""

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
        previous = signal.signal(signal.SIGTERM, _terminate_as_interrupt)
        shown = warnings.showwarning
        warnings.showwarning = _warning_line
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
        except typer.Abort as error:
            if isinstance(error.__cause__, EOFError):  # click's word for a file that ended early
                _fail(f"a file ended early, truncated? ({error.__cause__ or 'EOFError'})", 1)
            _fail("aborted", 1)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM before a run had anything to keep
            _fail("interrupted", 130)
        except (TurnoutError, OSError) as error:
            _fail(str(error), 1)
        finally:
            signal.signal(signal.SIGTERM, previous)
            warnings.showwarning = shown
        sys.exit(result if isinstance(result, int) else 0)

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except InputError as error:
            name = ctx.invoked_subcommand
            renamed = cs.option_error(error, self.get_command(ctx, name) if name else None)
            if renamed is error:
                raise
            raise renamed from error


app = typer.Typer(
    cls=_Group,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
    rich_markup_mode=None,  # help texts carry units in brackets, [m/N], not markup
    help="Railway track dynamics: FE track models, stiffness, receptance and eigenmodes.",
)
model_app = typer.Typer(
    cls=_Group, no_args_is_help=True, rich_markup_mode=None, help="Inspect FE models."
)
app.add_typer(model_app, name="model")
register_simulation(app)
register_cache(app)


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
    Path | None,
    typer.Option(
        "--cache-dir",
        file_okay=False,
        help="Root of the disk cache for this command, as $TURNOUT_CACHE_DIR (default: that, "
        "else ~/.cache/turnout).",
    ),
]
OptionOption = Annotated[
    list[str] | None,
    typer.Option(
        "--option",
        metavar="NAME=VALUE",
        help="Track formulation option, repeatable (modal_cutoff_hz=750, coupling_hz=500).",
    ),
]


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
    from turnout.api.analyses import analyse_stiffness

    done = analyse_stiffness(
        model, overrides=cs.overrides(set_), rail=rail, direction=direction.value, out=out
    )
    if json_:
        cs.emit_json(done.summary())
        return
    ts = done.stiffness
    k = ts.stiffness_N_per_m
    rows = [("rail", f"{ts.rail} ({ts.direction})"), ("positions", k.size)]
    rows += [("minimum", _mn(k.min())), ("mean", _mn(k.mean())), ("maximum", _mn(k.max()))]
    cs.print_table("Track stiffness", rows, done.files)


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
    from turnout.api.analyses import analyse_receptance

    done = analyse_receptance(
        model,
        at=at or [],
        nodes=node or [],
        overrides=cs.overrides(set_),
        direction=direction.value,
        fmin_hz=fmin,
        fmax_hz=fmax,
        n=n,
        formulation=formulation,
        modal_cutoff_hz=modal_cutoff_hz,
        out=out,
        progress=cs.progress(json_),
    )
    if json_:
        cs.emit_json(done.summary())
        return
    rows: list[tuple[str, Any]] = [("frequencies", f"{fmin:g}–{fmax:g} Hz, {n} log spaced")]
    rows += [(f["label"], cs.describe_point(f, fmin)) for f in done.figures()]
    cs.print_table("Receptance", rows, done.files)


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


@app.command("contact-patch")
def contact_patch(
    shift_mm: Annotated[
        float, typer.Option("--shift-mm", help="Lateral shift of the wheelset [mm].")
    ] = 0.0,
    load_kn: Annotated[float, typer.Option("--load-kN", help="Wheel load [kN].")] = 54.55,
    json_: JsonOption = False,
    out: OutOption = Path("results"),
) -> None:
    """The right wheel's tread contact (S1002 on UIC60 1:40): the Kik–Piotrowski patches
    beside the Hertz ellipse of the same load, and their figure."""
    from turnout.api.contact import contact_patch as patch_of

    done = patch_of(shift_mm, load_kn, out=out)
    summary = done.summary()
    if json_:
        cs.emit_json(summary)
        return
    rows: list[tuple[str, object]] = []
    for i, p in enumerate(summary["kik_piotrowski"], 1):
        rows.append((f"Kik–Piotrowski patch {i}", (
            f"{p['load_kN']:.1f} kN, {p['area_mm2']:.1f} mm², {p['width_mm']:.1f} mm wide, "
            f"p_max {p['pmax_MPa']:.0f} MPa"
        )))  # fmt: skip
    h = summary["hertz"]
    rows.append(("Hertz", f"a {h['a_mm']:.2f} mm, b {h['b_mm']:.2f} mm, {h['area_mm2']:.1f} mm²"))
    cs.print_table("Contact patch", rows, done.files)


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
    from turnout.api.moving_load import analyse_moving_load

    done = analyse_moving_load(
        model,
        overrides=cs.overrides(set_),
        formulation=formulation,
        speed_kmh=speed_kmh,
        load_kN=load_kn,
        axles=axles,
        dt=dt,
        distance_m=distance,
        start_m=start,
        options=cs.options(option),
        out=out,
        progress=cs.progress(json_),
    )
    summary = done.summary()
    if json_:
        cs.emit_json(summary)
        return
    rows = [(k, v) for k, v in summary.items() if k != "files"]
    cs.print_table("Moving load", rows, done.files)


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
    from turnout.api.analyses import analyse_modes

    done = analyse_modes(
        model,
        overrides=cs.overrides(set_),
        fmax_hz=fmax,
        count_only=count_only,
        cache_dir=cache_dir,
        vtk=vtk,
        max_vtk_modes=max_vtk_modes,
        out=out,
        progress=cs.progress(json_),
    )
    if json_:
        cs.emit_json(done.summary())
        return
    rows: list[tuple[str, Any]] = [(f"modes below {fmax:g} Hz", done.n_modes)]
    if done.modes is not None and done.modes.n_modes:
        f = done.modes.frequencies_hz
        rows.append(("lowest, highest", f"{f.min():.2f} Hz, {f.max():.2f} Hz"))
    cs.print_table("Eigenmodes", rows, done.files)


@model_app.command("info")
def model_info(
    model: ModelOption = "plain-line", set_: SetOption = None, json_: JsonOption = False
) -> None:
    """Size and make-up of a model: nodes, elements by type, active dofs, rails, length."""
    from turnout.model import model_info as info_of

    info = info_of(model, cs.overrides(set_))
    if json_:
        cs.emit_json(info.as_dict())
        return
    rows: list[tuple[str, Any]] = [
        ("model", info.model), ("nodes", info.nodes), ("active_dofs", info.active_dofs)
    ]  # fmt: skip
    rows += [(f"elements: {kind}", count) for kind, count in info.elements.items()]
    rows += [("rails", ", ".join(info.rails)), ("length", f"{info.length_m:.3f} m")]
    rows += [(f"node {name}", node) for name, node in info.named_nodes.items()]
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
        str | None,
        typer.Option(
            "--format",
            help="abaqus (input deck) or vtk (VTU for ParaView); default from the suffix of -o.",
        ),
    ] = None,
) -> None:
    """Write the model as an Abaqus input deck or a VTU file (beams, bushings, node ids)."""
    from turnout.api.model import export_model

    done = export_model(model, output, overrides=cs.overrides(set_), format=format_)
    _print_model_file("Model export", done.summary(), json_)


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
    from turnout.api.model import plot_model

    panels = [cs.parse_panel(text) for text in panel] if panel else "auto"
    done = plot_model(model, output, overrides=cs.overrides(set_), panels=panels)
    _print_model_file("Model plot", done.summary(), json_)


def _print_model_file(title: str, summary: dict[str, Any], json_: bool) -> None:
    if json_:
        cs.emit_json(summary)
        return
    rows = [(k, v) for k, v in summary.items() if k != "files"]
    cs.print_table(title, rows, [Path(p) for p in summary["files"]])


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

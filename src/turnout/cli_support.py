"""Helpers of :mod:`turnout.cli`: model loading, point parsing, progress bars, output."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from turnout.analysis.receptance import Receptance
from turnout.analysis.static import support_and_midspan_positions
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.interpolation import PointMap, point_map, rail_positions
from turnout.fe.model import FEModel
from turnout.model import load_model, parse_override

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Loaded:
    """A model built from the command line, its matrices and the overrides that shaped it."""

    spec: str
    overrides: dict[str, Any]
    model: FEModel
    matrices: SystemMatrices

    def attrs(self, command: str) -> dict[str, Any]:
        """Global attributes that say how a result file was made."""
        return {
            "model": self.spec,
            "model_name": self.model.name,
            "overrides": json.dumps(self.overrides, sort_keys=True),
            "turnout_command": command,
        }


def build(spec: str, settings: Sequence[str] | None) -> tuple[FEModel, dict[str, Any]]:
    """The model ``spec`` (generator name, .toml design, .inp deck) built with ``--set
    KEY=VALUE`` overrides, and the overrides; the string goes to :func:`load_model` as given."""
    overrides = dict(parse_override(text) for text in settings or ())
    return load_model(spec, overrides), overrides


def load(spec: str, settings: Sequence[str] | None) -> Loaded:
    """Build the model ``spec`` with ``--set KEY=VALUE`` overrides and assemble it."""
    model, overrides = build(spec, settings)
    return Loaded(spec, overrides, model, assemble(model))


@dataclass(frozen=True)
class RailPoint:
    """A point on a rail: body name, position x along the track [m] and direction (y or z)."""

    rail: str
    x_m: float
    direction: str

    @property
    def label(self) -> str:
        return f"{self.rail}:{self.x_m:g}:{self.direction}"

    def mapping(self, model: FEModel) -> PointMap:
        return point_map(model, self.rail, self.x_m, self.direction)

    def as_dict(self) -> dict[str, Any]:
        # mesh coordinates carry rounding noise (15.299999999999999): nanometres suffice
        return {"rail": self.rail, "x_m": round(self.x_m, 9), "direction": self.direction}


AT_FORMAT = "RAIL:X with X the position along the track in m, e.g. left_rail:30"


def parse_at(model: FEModel, text: str, direction: str) -> RailPoint:
    """``RAIL:X`` → a point, checked against the model (rail exists, X lies on it)."""
    rail, sep, position = text.partition(":")
    if not sep or not rail.strip() or not position.strip():
        raise InputError("--at", text, AT_FORMAT)
    try:
        x = float(position)
    except ValueError:
        raise InputError("--at", text, AT_FORMAT) from None
    if not math.isfinite(x):
        raise InputError("--at", text, AT_FORMAT)
    point = RailPoint(rail.strip(), x, direction)
    point.mapping(model)  # raises for an unknown rail or a position off the rail
    return point


def node_point(model: FEModel, node: str, direction: str) -> RailPoint:
    """The rail point at node ``node`` (id or name); the node must belong to a rail body."""
    row = model.node_row(node)
    for body in model.bodies.values():
        if body.kind == "rail" and np.any(body.nodes == row):
            return RailPoint(body.name, float(model.coords[row, 0]), direction)
    rails = ", ".join(model.rail_names)
    raise InputError("--node", node, f"a node of a rail body ({rails})")


def collect_points(
    model: FEModel, at: Sequence[str], nodes: Sequence[str], direction: str
) -> list[RailPoint]:
    """Points from ``--at`` and ``--node`` options, in that order, all distinct."""
    points = [parse_at(model, text, direction) for text in at]
    points += [node_point(model, node, direction) for node in nodes]
    labels = [p.label for p in points]
    for label in labels:
        if labels.count(label) > 1:
            raise InputError("--at", label, "distinct points (this one is given twice)")
    return points


DEFAULT_RAILS = ("left_rail", "straight_stock_rail")
"""Rails a command uses when none is given, in order of preference (plain line, turnout)."""


PANEL_FORMAT = "switch, crossing, all or X0:X1 with x in m, e.g. 40:55"


def parse_panel(text: str) -> str | tuple[float, float]:
    """``--panel`` of ``model plot``: a panel name or an ``X0:X1`` range [m]."""
    name = text.strip()
    if name in ("switch", "crossing", "all"):
        return name
    start, sep, end = name.partition(":")
    try:
        x0, x1 = float(start), float(end)
    except ValueError:
        raise InputError("--panel", text, PANEL_FORMAT) from None
    if not sep or not (math.isfinite(x0) and math.isfinite(x1)) or x0 >= x1:
        raise InputError("--panel", text, PANEL_FORMAT + " (X0 < X1)")
    return x0, x1


def default_rail(model: FEModel) -> str:
    """``left_rail`` (plain line) or ``straight_stock_rail`` (turnout), else the first rail."""
    for name in DEFAULT_RAILS:
        if name in model.rail_names:
            return name
    return model.rail_names[0]


def track_length(model: FEModel) -> float:
    """Extent of the rails along the track [m]."""
    xs = np.concatenate([rail_positions(model, model.rail(name)) for name in model.rail_names])
    return float(xs.max() - xs.min())


def mid_length_positions(model: FEModel, rail: str) -> tuple[float, float]:
    """(above the rail pad nearest mid-length, the mid-span nearest mid-length) on ``rail`` [m]."""
    positions = support_and_midspan_positions(model, rail)
    supports, spans = positions[0::2], positions[1::2]  # sorted: pad, mid-span, pad, ...
    s = rail_positions(model, model.rail(rail))
    middle = 0.5 * (s.min() + s.max())
    if spans.size == 0:
        raise InputError("rail", rail, "a rail on at least two rail pads")
    above = supports[np.argmin(np.abs(supports - middle))]
    between = spans[np.argmin(np.abs(spans - middle))]
    return float(above), float(between)


def model_info(model: FEModel) -> dict[str, Any]:
    """Key figures of a model (the ``model info`` JSON)."""
    return {
        "model": model.name,
        "nodes": model.n_nodes,
        "elements": model.element_counts(),
        "active_dofs": model.dofs.n_dofs,
        "rails": list(model.rail_names),
        "length_m": track_length(model),
        "named_nodes": {name: int(node) for name, node in model.named_nodes.items()},
    }


def point_figures(rec: Receptance, index: int) -> dict[str, Any]:
    """Lowest-frequency amplitude and the highest resonance peak (the largest interior local
    maximum of the amplitude; None without one) of the point receptance of point ``index``."""
    amplitude = np.abs(rec.point(index))
    inner = amplitude[1:-1]
    peaks = np.flatnonzero((inner > amplitude[:-2]) & (inner >= amplitude[2:])) + 1
    peak = int(peaks[np.argmax(amplitude[peaks])]) if peaks.size else None
    return {
        "label": rec.load_labels[index],
        "amplitude_at_fmin_m_per_N": float(amplitude[0]),
        "resonance_frequency_hz": None if peak is None else float(rec.frequency_hz[peak]),
        "resonance_amplitude_m_per_N": None if peak is None else float(amplitude[peak]),
    }


def describe_point(figures: Mapping[str, Any], fmin_hz: float) -> str:
    """One table cell for :func:`point_figures`."""
    text = f"{figures['amplitude_at_fmin_m_per_N']:.3e} m/N at {fmin_hz:g} Hz"
    if figures["resonance_frequency_hz"] is not None:
        text += (
            f", resonance {figures['resonance_amplitude_m_per_N']:.3e} m/N"
            f" at {figures['resonance_frequency_hz']:.0f} Hz"
        )
    return text


def output_path(out: Path, stem: str, suffix: str) -> Path:
    """``out/stem.suffix`` with characters awkward in file names replaced."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)
    return out / f"{safe}{suffix}"


@contextmanager
def progress_bar(description: str, enabled: bool) -> Iterator[Progress | None]:
    """A rich progress bar on stderr fed by an analysis' ``progress(done, total)`` callback.

    Yields None when disabled, so the analysis skips the callback altogether.
    """
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


def show_progress(json_output: bool) -> bool:
    """Progress bars only for a person watching: not with --json, only if stderr is a terminal."""
    return not json_output and sys.stderr.isatty()


def jsonable(value: Any) -> Any:
    """``value`` with numpy types made plain and non-finite floats made null (strict JSON)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    return value


def emit_json(data: Mapping[str, Any]) -> None:
    """Print ``data`` as one JSON object on one line of stdout."""
    sys.stdout.write(json.dumps(jsonable(data), allow_nan=False) + "\n")
    sys.stdout.flush()


def write_json(data: Mapping[str, Any], path: Path) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    from turnout.atomic import write_text

    return write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n", path)


def one_line(message: str) -> str:
    """A message folded onto one line for ``error: ...``."""
    return " ".join(str(message).split())


def print_table(title: str, rows: Sequence[tuple[str, Any]], files: Sequence[Path] = ()) -> None:
    """Key figures as a two-column rich table on stdout, then the files written."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column(style="bold")
    table.add_column()
    for name, value in rows:
        table.add_row(name, str(value))
    console = Console()
    console.print(table)
    for path in files:
        console.print(f"wrote {path}", highlight=False)


FREQUENCY_FORMULATIONS = ("fe", "modal", "modal-complex", "corunning")


def formulation_receptance(
    loaded: Loaded,
    points: Sequence[RailPoint],
    frequency_hz: np.ndarray,
    formulation: str,
    cutoff_hz: float,
) -> Receptance:
    """The receptance of ``points`` from a track formulation's own frequency response."""
    from turnout.track import ContactPoints
    from turnout.track.registry import build_formulation

    if formulation not in FREQUENCY_FORMULATIONS:
        raise InputError(
            "--formulation", formulation, "one of " + ", ".join(FREQUENCY_FORMULATIONS)
        )
    options: dict[str, Any] = {}
    if formulation.startswith("modal"):
        options["modal_cutoff_hz"] = cutoff_hz
    if formulation == "corunning":
        options["rails"] = sorted({p.rail for p in points})
        options["positions"] = {p.rail: np.array([p.x_m - 0.3, p.x_m, p.x_m + 0.3]) for p in points}
    track = build_formulation(formulation, loaded.model, 1e-5, options, matrices=loaded.matrices)
    contact = ContactPoints(tuple(p.rail for p in points), np.array([p.x_m for p in points]))
    full = track.frequency_response(contact, frequency_hz)
    rows = np.array([2 * i + (0 if p.direction == "y" else 1) for i, p in enumerate(points)])
    return Receptance(
        frequency_hz=np.asarray(frequency_hz, dtype=float),
        values=full[:, rows][:, :, rows],
        response_labels=tuple(p.label for p in points),
        load_labels=tuple(p.label for p in points),
    )

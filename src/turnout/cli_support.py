"""Helpers of :mod:`turnout.cli`: parsing command-line values, output as tables and JSON.

The work itself is the package's (:mod:`turnout.api`, :mod:`turnout.analysis`, …); what is here
turns command-line text into its arguments and its results into what the commands print.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from turnout.api.analyses import Loaded
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model import load_model, parse_override
from turnout.progress import ProgressArgument


def overrides(settings: Sequence[str] | None) -> dict[str, Any]:
    """``--set KEY=VALUE`` design overrides as a mapping (TOML values)."""
    return dict(parse_override(text) for text in settings or ())


def options(settings: Sequence[str] | None) -> dict[str, Any]:
    """``--option NAME=VALUE`` formulation options as a mapping (TOML values)."""
    out: dict[str, Any] = {}
    for text in settings or ():
        try:
            key, value = parse_override(text)
        except InputError:
            raise InputError("--option", text, "NAME=VALUE, e.g. modal_cutoff_hz=750") from None
        out[key] = value
    return out


def build(spec: str, settings: Sequence[str] | None) -> tuple[FEModel, dict[str, Any]]:
    """The model ``spec`` (generator name, .toml design, .inp deck) built with ``--set
    KEY=VALUE`` overrides, and the overrides; the string goes to :func:`load_model` as given."""
    given = overrides(settings)
    return load_model(spec, given), given


def load(spec: str, settings: Sequence[str] | None) -> Loaded:
    """Build the model ``spec`` with ``--set KEY=VALUE`` overrides and assemble it."""
    return Loaded.of(spec, overrides(settings))


def names(text: str, parameter: str = "--formulations") -> list[str]:
    """Comma-separated names (``fe,modal``), blanks dropped; at least one."""
    out = [name.strip() for name in text.split(",") if name.strip()]
    if not out:
        raise InputError(parameter, text, "comma-separated names, e.g. fe,modal")
    return out


def frequencies(parameter: str, text: str) -> list[float]:
    """Comma-separated frequencies [Hz] (``750,2000``)."""
    try:
        return [float(c) for c in text.split(",") if c.strip()]
    except ValueError:
        raise InputError(parameter, text, "comma-separated frequencies in Hz") from None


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


def describe_point(figures: Mapping[str, Any], fmin_hz: float) -> str:
    """One table cell for :func:`turnout.api.analyses.point_figures`."""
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


def progress(json_output: bool) -> ProgressArgument:
    """The commands' progress: reported on stderr (a bar on a terminal, lines with the time
    left otherwise: :mod:`turnout.progress`), not with --json (stdout is for the JSON and
    a script reading it wants no noise on stderr either)."""
    return None if json_output else True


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

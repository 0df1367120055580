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

from turnout.api.analyses import jsonable
from turnout.errors import InputError
from turnout.model import parse_override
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


def progress(json_output: bool) -> ProgressArgument:
    """The commands' progress: reported on stderr (a bar on a terminal, lines with the time
    left otherwise: :mod:`turnout.progress`), not with --json (stdout is for the JSON and
    a script reading it wants no noise on stderr either)."""
    return None if json_output else True


def emit_json(data: Mapping[str, Any]) -> None:
    """Print ``data`` as one JSON object on one line of stdout."""
    sys.stdout.write(json.dumps(jsonable(data), allow_nan=False) + "\n")
    sys.stdout.flush()


def option_error(error: InputError, command: Any) -> InputError:
    """``error`` with its parameter named as the option of ``command`` (a click command) that
    takes it: the option's name (``rail`` → ``--rail``) or its flag (``speed_kmh`` →
    ``--speed-kmh``); ``error`` itself where no option takes it."""
    if type(error) is not InputError or command is None:  # subclasses word their own message
        return error
    wanted = {error.parameter, "--" + error.parameter.replace("_", "-")}
    for param in getattr(command, "params", ()):
        flags = [flag for flag in getattr(param, "opts", ()) if flag.startswith("--")]
        if not flags or not (param.name in wanted or wanted & set(flags)):
            continue
        if flags[0] == error.parameter:
            return error
        return InputError(flags[0], error.value, error.allowed)
    return error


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

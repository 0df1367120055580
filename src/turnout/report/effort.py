"""Computational effort of the runs (the paper's Table 3) and the machine they ran on."""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from turnout.results.simulation import dofs_of

CPUINFO = Path("/proc/cpuinfo")


def cpu_model(cpuinfo: Path = CPUINFO) -> str | None:
    """The CPU's "model name" from ``cpuinfo`` (Linux), None where it cannot be read."""
    try:
        lines = cpuinfo.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return None
    for line in lines:
        key, _, value = line.partition(":")
        if key.strip() == "model name" and value.strip():
            return value.strip()
    return None


def machine(cpuinfo: Path = CPUINFO) -> str:
    """This machine in words: CPU model, core count, operating system."""
    cpu = cpu_model(cpuinfo) or platform.processor() or platform.machine() or "unknown CPU"
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}".strip()


def _seconds(value: Any, digits: int = 1) -> str:
    return "–" if value is None else f"{float(value):.{digits}f}"


EFFORT_HEADER = (
    "run", "formulation", "modal cut-off [Hz]", "dofs in the track model",
    "CPU s per simulated s", "CPU s", "wall s", "complete",
)  # fmt: skip


def dofs_text(summary: Mapping[str, Any], attrs: Mapping[str, Any] | None = None) -> str:
    """The run's "dofs in the track model" (the formulation's own: FE dofs, modes, dofs per
    wheelset) from its result's ``attrs`` where given, else its summary's ``track_dofs``; a
    file from before the runs recorded it gives the FE model's dofs, so named."""
    dofs = None if attrs is None else dofs_of(attrs)
    if dofs is not None:
        return dofs.text()
    if summary.get("track_dofs") is not None:
        return str(summary["track_dofs"])
    if attrs is not None and "n_track_dofs" in attrs:
        return f"{int(attrs['n_track_dofs'])} (the FE model's)"
    return "–"


def effort_rows(
    summaries: Sequence[Mapping[str, Any]], attrs: Mapping[str, Mapping[str, Any]] | None = None
) -> list[tuple[str, ...]]:
    """One row of text per run (columns as :data:`EFFORT_HEADER`); ``wall_s`` is optional;
    ``attrs`` the runs' result attributes by label, where the dofs are read first."""
    attrs = attrs or {}
    return [
        (
            str(s["label"]),
            str(s["formulation"]),
            "–" if s.get("cutoff_hz") is None else f"{s['cutoff_hz']:g}",
            dofs_text(s, attrs.get(str(s["label"]))),
            _seconds(s["cpu_s_per_simulated_s"]),
            _seconds(s["cpu_s"]),
            _seconds(s.get("wall_s")),
            "yes" if s["complete"] else "NO (stopped early)",
        )
        for s in summaries
    ]


def total_wall_s(summaries: Sequence[Mapping[str, Any]]) -> float | None:
    """The sum of the runs' wall times [s] (None unless every summary has ``wall_s``)."""
    walls = [s.get("wall_s") for s in summaries]
    if not walls or any(w is None for w in walls):
        return None
    return float(sum(float(w) for w in walls if w is not None))

"""The modal cut-off study in the report, without and with the static correction of the
truncated modes: P1 and P2 at the crossing against the cut-off relative to fe (the paper's
Fig 15 in numbers), and the table of the peaks and the cost of each run."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from turnout.plots._common import new_figure, save_png
from turnout.report.agreement import (
    CONVERGENCE_TOLERANCE,
    PEAKS,
    VARIANTS,
    CutoffKey,
    kilonewtons,
    percent,
)
from turnout.report.tables import html_table

STYLE = {False: {"color": "tab:blue", "marker": "o"},
         True: {"color": "tab:orange", "marker": "s", "ls": "--"}}  # fmt: skip


def _by_variant(study: Mapping[str, Mapping[str, Any]]) -> dict[bool, list[tuple[float, Any]]]:
    out: dict[bool, list[tuple[float, Any]]] = {}
    for entry in study.values():
        if "cutoff_hz" in entry:
            flag = bool(entry.get("static_correction", False))
            out.setdefault(flag, []).append((float(entry["cutoff_hz"]), entry))
    return {flag: sorted(runs, key=lambda r: r[0]) for flag, runs in sorted(out.items())}


def convergence_figure(
    route: str, study: Mapping[str, Mapping[str, Any]], out: Path
) -> tuple[str, str] | None:
    """P1 and P2 of the wheel crossing the nose against the modal cut-off, relative to fe,
    one curve per variant (without, with the static correction), the ±5 % band shaded;
    None where no run has a difference to fe (no fe run, or no peaks)."""
    variants = _by_variant(study)
    if not any(
        e.get("relative to fe", {}).get(p) is not None
        for runs in variants.values()
        for _, e in runs
        for p in PEAKS
    ):
        return None
    figure = new_figure((10.0, 4.0))
    axes = figure.subplots(1, len(PEAKS), sharex=True, squeeze=False)[0]
    band = 100 * CONVERGENCE_TOLERANCE
    for ax, peak in zip(axes, PEAKS, strict=True):
        ax.axhspan(-band, band, color="0.9", label=f"±{band:g} % of fe")
        ax.axhline(0.0, color="k", lw=0.8)
        for flag, runs in variants.items():
            rel = [e.get("relative to fe", {}).get(peak) for _, e in runs]
            y = np.array([np.nan if v is None else 100 * v for v in rel])
            x = np.array([c for c, _ in runs])
            name = "static correction" if flag else "modes only"
            ax.plot(x, y, label=name, **STYLE[flag])
        ax.set_xscale("log")
        ax.set_xlabel("modal cut-off [Hz]")
        ax.set_ylabel(f"{peak} relative to fe [%]")
        ax.set_title(f"{peak} at the crossing")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    caption = (
        f"{route} route: P1 and P2 at the crossing against the modal cut-off, relative to fe, "
        "without and with the static correction of the truncated modes (Fig 15)"
    )
    figure.suptitle(caption)
    name = f"{route}_cutoff_convergence.png"
    save_png(figure, out / name)
    return caption, name


def cutoff_table(
    study: Mapping[str, Mapping[str, Any]], cost: Mapping[CutoffKey, float | None]
) -> str:
    """Per cut-off: P1 and P2 [kN] and relative to fe, and the cost [CPU s per simulated s],
    without and with the static correction side by side ("–" where a variant was not run)."""
    by_key = {
        (float(e["cutoff_hz"]), bool(e.get("static_correction", False))): e
        for e in study.values()
        if "cutoff_hz" in e
    }
    flags = sorted({flag for _, flag in by_key})
    header = ["cut-off [Hz]"]
    for flag in flags:
        v = VARIANTS[flag]
        header += [f"P1 {v}", "vs fe", f"P2 {v}", "vs fe", f"CPU s / simulated s {v}"]
    rows = []
    for cutoff in sorted({c for c, _ in by_key}):
        row = [f"{cutoff:g}"]
        for flag in flags:
            entry = by_key.get((cutoff, flag))
            if entry is None:
                row += ["–"] * 5
                continue
            rel = entry.get("relative to fe", {})
            for peak, key in PEAKS.items():
                row += [kilonewtons(entry["crossing"][key]), percent(rel.get(peak))]
            spent = cost.get((cutoff, flag))
            row.append("–" if spent is None else f"{spent:.1f}")
        rows.append(row)
    return html_table(header, rows)


def cutoff_costs(
    summaries: Sequence[Mapping[str, Any]], route: str
) -> dict[CutoffKey, float | None]:
    """(cut-off, static correction) → CPU s per simulated s of the route's cut-off runs."""
    out: dict[CutoffKey, float | None] = {}
    for s in summaries:
        if s["route"] == route and s.get("cutoff_hz") is not None:
            value = s.get("cpu_s_per_simulated_s")
            key = (float(s["cutoff_hz"]), bool(s.get("static_correction", False)))
            out[key] = None if value is None else float(value)
    return out

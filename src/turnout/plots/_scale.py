"""Axis limits that keep rare outliers (a single-sample spike of a force) from flattening every
other curve, and the note that names what was left off the axes."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib.axes import Axes

Curve = tuple[str, np.ndarray, np.ndarray]
"""(run label, x [m], values in the axis' unit) of one drawn line."""


def robust_limits(
    values: Iterable[np.ndarray], *, share: float = 0.5, reach: float = 4.0
) -> tuple[float, float] | None:
    """Limits for the axis of ``values`` where some lie far out, else None (autoscale).

    The bulk is the range between the ``share`` and 100 − ``share`` percentiles (in percent of
    the finite samples; its width at least 5 % of its magnitude). A side is clipped, at half a
    bulk width beyond the bulk, only where samples reach more than ``reach`` bulk widths beyond
    it, i.e. where they would squeeze the bulk into a fifth of the axis: a physical peak (P1
    at the nose) stays on the axes, a numerical spike many times larger is left off."""
    parts = [np.asarray(v, dtype=float).ravel() for v in values]
    v = np.concatenate(parts) if parts else np.empty(0)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = (float(p) for p in np.percentile(v, [share, 100.0 - share]))
    width = max(hi - lo, 0.05 * max(abs(lo), abs(hi)), 1e-12)
    full_lo, full_hi = float(v.min()), float(v.max())
    clip_lo, clip_hi = full_lo < lo - reach * width, full_hi > hi + reach * width
    if not (clip_lo or clip_hi):
        return None
    pad = 0.05 * (hi - lo + width)
    bottom = lo - 0.5 * width if clip_lo else full_lo - pad
    top = hi + 0.5 * width if clip_hi else full_hi + pad
    return bottom, top


def off_scale(curves: Sequence[Curve], limits: tuple[float, float], unit: str) -> list[str]:
    """Per run label, the extremes of ``curves`` outside ``limits``: "↑ label: value unit at
    x = … m" (and ↓ below)."""
    notes: list[str] = []
    for label in dict.fromkeys(c[0] for c in curves):
        mine = [(x, y) for name, x, y in curves if name == label and np.isfinite(y).any()]
        for sign, arrow in ((1.0, "↑"), (-1.0, "↓")):
            best = None
            for x, y in mine:
                k = int(np.nanargmax(sign * y))
                if sign * y[k] > sign * limits[1 if sign > 0 else 0]:
                    if best is None or sign * y[k] > sign * best[0]:
                        best = (float(y[k]), float(x[k]))
            if best is not None:
                notes.append(f"{arrow} {label}: {best[0]:.0f} {unit} at x = {best[1]:.2f} m")
    return notes


def apply_robust_limits(drawn: Sequence[tuple[Axes, Sequence[Curve]]], unit: str) -> None:
    """Give the axes of ``drawn`` (axes, their curves; the axes share one y axis) robust
    limits of all the curves, and write into each axes the note of its curves off scale."""
    limits = robust_limits(y for _, curves in drawn for _, _, y in curves)
    if limits is None:
        return
    for axes, curves in drawn:
        axes.set_ylim(*limits)
        notes = off_scale(curves, limits, unit)
        if notes:
            axes.text(
                0.01, 0.98, "off scale:\n" + "\n".join(notes), transform=axes.transAxes,
                va="top", ha="left", fontsize=7,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
            )  # fmt: skip

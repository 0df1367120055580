"""Peaks of the vertical wheel–rail force Q of one wheel: P1 and P2 at the crossing nose, and
the peak at the switch transition.

* **P1-type peak**: the maximum of the unfiltered Q [N] while the wheel is in
  ``[nose tip − 0.5 m, nose tip + 2.5 m]`` of model x (the short, high-frequency impact as the
  wheel lands on the nose).
* **P2-type peak**: the maximum in the same window of Q low-pass filtered at 100 Hz (a 4th-order
  Butterworth applied forwards and backwards, so zero phase: the peaks stay where they are). The
  whole run is filtered before the window is cut, so the window sees no filter start-up.
* **switch transition**: the maximum unfiltered Q over the switch panel.

A peak is only given (else None) where the run covers its whole stretch: a run that stops half
way through the window would otherwise report a smaller peak as if it were the peak.

:func:`panel_peaks` gives both peaks of every wheel over a panel, and of the force on each rail
body a wheel touches there, as a :class:`PanelPeaks` (what ``turnout.Result.peaks`` returns).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import xarray as xr
from scipy.signal import butter, sosfiltfilt

from turnout.errors import InputError
from turnout.plots.body_forces import forces_per_body

NOSE_TIP_X_M = 46.9
"""Model x of the nose tip of the crossing [m from the switch toe]."""
CROSSING_WINDOW_M = (-0.5, 2.5)
"""Stretch of the P1 and P2 peaks relative to the nose tip [m]."""
P2_CUTOFF_HZ = 100.0
"""Cut-off of the low-pass filter that turns Q into its P2-type part [Hz]."""
P2_ORDER = 4
"""Order of that Butterworth filter (applied twice: forwards and backwards)."""
SWITCH_PANEL_M = (0.0, 25.0)
"""The switch panel [m of model x from the switch toe]: the stretch of the switch peaks."""
CROSSING_PANEL_M = (40.0, 55.0)
"""The crossing panel [m of model x] (its figures; the peaks are taken in the nose window)."""


def sampling_rate_hz(time_s: np.ndarray) -> float:
    """Sampling rate of the recorded steps [Hz] (median step: robust to one odd step)."""
    steps = np.diff(np.asarray(time_s, dtype=float))
    if steps.size == 0 or not np.median(steps) > 0:
        raise ValueError("need at least two samples at increasing times")
    return float(1.0 / np.median(steps))


def lowpass(
    signal: np.ndarray, rate_hz: float, cutoff_hz: float = P2_CUTOFF_HZ, order: int = P2_ORDER
) -> np.ndarray:
    """``signal`` low-pass filtered at ``cutoff_hz`` [Hz] with zero phase (Butterworth of
    ``order`` in second-order sections, forwards and backwards); ``rate_hz`` its sampling rate.

    Raises ValueError where the cut-off is not below the Nyquist frequency or the signal is too
    short for the filter's padding."""
    sos = butter(order, cutoff_hz, btype="low", fs=rate_hz, output="sos")
    return np.asarray(sosfiltfilt(sos, np.asarray(signal, dtype=float)))


def window_peak(
    x: np.ndarray, values: np.ndarray, span: tuple[float, float]
) -> tuple[float, float] | None:
    """(maximum of ``values``, its x) over ``x`` ∈ ``span`` [m]; None unless the samples cover
    the whole span (to within one sample step)."""
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return None
    step = float(np.max(np.abs(np.diff(x))))
    if x.min() > span[0] + step or x.max() < span[1] - step:
        return None
    inside = np.flatnonzero((x >= span[0]) & (x <= span[1]))
    if inside.size == 0:
        return None
    k = inside[np.argmax(np.asarray(values)[inside])]
    return float(values[k]), float(x[k])


def crossing_peaks(
    ds: xr.Dataset,
    wheel: str,
    *,
    nose_tip_x_m: float = NOSE_TIP_X_M,
    window_m: tuple[float, float] = CROSSING_WINDOW_M,
    cutoff_hz: float = P2_CUTOFF_HZ,
) -> dict[str, Any]:
    """P1- and P2-type peaks of Q of ``wheel`` at the crossing: ``P1_N``, ``P1_x_m``, ``P2_N``,
    ``P2_x_m`` (forces [N], wheel positions in model x [m]; None where not available)."""
    x = ds["wheel_x"].sel(wheel=wheel).values
    q = ds["Q"].sel(wheel=wheel).values
    span = (nose_tip_x_m + window_m[0], nose_tip_x_m + window_m[1])
    out: dict[str, Any] = {"wheel": wheel, "P1_N": None, "P1_x_m": None}
    out |= {"P2_N": None, "P2_x_m": None}
    p1 = window_peak(x, q, span)
    if p1 is None:
        return out
    out["P1_N"], out["P1_x_m"] = p1
    try:
        filtered = lowpass(q, sampling_rate_hz(ds["time"].values), cutoff_hz)
    except ValueError:  # too short a run, or too coarse a sampling, for the filter
        return out
    p2 = window_peak(x, filtered, span)
    if p2 is not None:
        out["P2_N"], out["P2_x_m"] = p2
    return out


def switch_peak(ds: xr.Dataset, wheel: str, span: tuple[float, float]) -> dict[str, Any]:
    """Peak Q [N] of ``wheel`` over the switch panel ``span`` [m of model x] and its position:
    ``peak_Q_N``, ``x_m`` (None where the run does not cover the panel)."""
    peak = window_peak(ds["wheel_x"].sel(wheel=wheel).values, ds["Q"].sel(wheel=wheel).values, span)
    value, x = peak if peak is not None else (None, None)
    return {"wheel": wheel, "peak_Q_N": value, "x_m": x}


@dataclass(frozen=True)
class Peaks:
    """The P1-type (unfiltered) and P2-type (low-pass filtered at 100 Hz) peak of a vertical
    force Q over a stretch: force [N] and the wheel's model x there [m]; None where the run does
    not cover the whole stretch (or, for P2, is too short for the filter)."""

    P1_N: float | None = None
    P1_x_m: float | None = None
    P2_N: float | None = None
    P2_x_m: float | None = None


@dataclass(frozen=True)
class WheelPeaks(Peaks):
    """The peaks of Q of one wheel (its total over the rail bodies it touches) and, in
    ``bodies``, of the force on each rail body it touches in the stretch (body name → peaks;
    empty for a run without per-body forces, a plain line)."""

    wheel: str = ""
    bodies: dict[str, Peaks] = field(default_factory=dict)


@dataclass(frozen=True)
class PanelPeaks:
    """The peaks of every wheel over a panel: ``panel`` (``crossing`` or ``switch``), the
    stretch ``span_m`` of model x [m] and per wheel (``axle1_left`` … ``axle4_right``) its
    :class:`WheelPeaks`; ``peaks["axle1_right"].P1_N`` is the P1 of the leading right wheel."""

    panel: str
    span_m: tuple[float, float]
    wheels: dict[str, WheelPeaks]

    def __getitem__(self, wheel: str) -> WheelPeaks:
        return self.wheels[wheel]

    def to_dict(self) -> dict[str, Any]:
        """The peaks as plain data (for JSON)."""
        return asdict(self)


PEAK_PANELS = ("crossing", "switch")
"""The panels :func:`panel_peaks` knows."""


def _peaks_of(
    x: np.ndarray, q: np.ndarray, time_s: np.ndarray, span: tuple[float, float], cutoff_hz: float
) -> Peaks:
    p1 = window_peak(x, q, span)
    if p1 is None:
        return Peaks()
    try:
        p2 = window_peak(x, lowpass(q, sampling_rate_hz(time_s), cutoff_hz), span)
    except ValueError:  # too short a run, or too coarse a sampling, for the filter
        p2 = None
    return Peaks(p1[0], p1[1], *(p2 if p2 is not None else (None, None)))


def panel_peaks(
    ds: xr.Dataset,
    panel: str = "crossing",
    *,
    nose_tip_x_m: float = NOSE_TIP_X_M,
    window_m: tuple[float, float] = CROSSING_WINDOW_M,
    switch_panel_m: tuple[float, float] = SWITCH_PANEL_M,
    cutoff_hz: float = P2_CUTOFF_HZ,
) -> PanelPeaks:
    """P1- and P2-type peaks of Q of every wheel of a coupled run ``ds`` over ``panel``:
    ``crossing`` (the nose window, ``nose_tip_x_m`` + ``window_m`` [m]: P1 and P2 as the module
    defines them) or ``switch`` (``switch_panel_m``; P1 there is the switch transition's
    peak), and of the force on each rail body a wheel touches within it."""
    if panel not in PEAK_PANELS:
        raise InputError("panel", panel, "one of " + ", ".join(map(repr, PEAK_PANELS)))
    if panel == "crossing":
        span = (nose_tip_x_m + window_m[0], nose_tip_x_m + window_m[1])
    else:
        span = (float(switch_panel_m[0]), float(switch_panel_m[1]))
    time_s = ds["time"].values
    wheels: dict[str, WheelPeaks] = {}
    for wheel in (str(w) for w in ds["wheel"].values):
        x = ds["wheel_x"].sel(wheel=wheel).values
        total = _peaks_of(x, ds["Q"].sel(wheel=wheel).values, time_s, span, cutoff_hz)
        inside = (x >= span[0]) & (x <= span[1])
        bodies = {
            name: _peaks_of(x, np.nan_to_num(curve, nan=0.0), time_s, span, cutoff_hz)
            for name, curve in forces_per_body(ds, wheel).items()
            if np.isfinite(curve[inside]).any()
        }
        wheels[wheel] = WheelPeaks(**asdict(total), wheel=wheel, bodies=bodies)
    return PanelPeaks(panel, span, wheels)

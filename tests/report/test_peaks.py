"""P1- and P2-type peaks at the crossing and the peak at the switch transition."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_runs import BUMP, SPIKE, STATIC_N, SWITCH, synthetic_run

from turnout.report.peaks import (
    crossing_peaks,
    lowpass,
    sampling_rate_hz,
    switch_peak,
    window_peak,
)


def test_p1_is_the_spike_and_p2_the_slow_bump():
    peaks = crossing_peaks(synthetic_run(), "axle1_right")
    assert peaks["wheel"] == "axle1_right"
    # P1: the unfiltered maximum, the spike (the bump adds ~0.5 kN there)
    assert peaks["P1_N"] == pytest.approx(STATIC_N + SPIKE["amplitude_N"], abs=1.5e3)
    assert peaks["P1_x_m"] == pytest.approx(SPIKE["x_m"], abs=0.01)
    # P2: the spike is filtered away, the bump stays (zero phase: where it was)
    assert peaks["P2_N"] == pytest.approx(STATIC_N + BUMP["amplitude_N"], rel=0.02)
    assert peaks["P2_x_m"] == pytest.approx(BUMP["x_m"], abs=0.03)


def test_the_diverging_route_looks_at_the_left_wheel():
    run = synthetic_run(route="diverging")
    assert crossing_peaks(run, "axle1_left")["P1_x_m"] == pytest.approx(SPIKE["x_m"], abs=0.01)
    assert crossing_peaks(run, "axle1_right")["P1_N"] == pytest.approx(STATIC_N)


def test_the_window_follows_the_nose_tip():
    # a nose tip 1.5 m further on: the window [48.0, 51.0] m misses the spike, holds the bump
    peaks = crossing_peaks(synthetic_run(), "axle1_right", nose_tip_x_m=48.4)
    assert peaks["P1_x_m"] == pytest.approx(BUMP["x_m"], abs=0.01)


def test_no_peak_where_the_run_misses_the_window():
    short = synthetic_run(end_m=47.0)  # stops inside the window [46.4, 49.4] m
    peaks = crossing_peaks(short, "axle1_right")
    assert peaks["P1_N"] is None and peaks["P2_N"] is None and peaks["P1_x_m"] is None
    plain = synthetic_run(start_m=27.0, end_m=27.3, per_body=False)  # a quick plain-line run
    assert crossing_peaks(plain, "axle1_right")["P1_N"] is None
    assert switch_peak(plain, "axle1_right", (0.0, 25.0))["peak_Q_N"] is None


def test_switch_peak_over_the_switch_panel():
    peak = switch_peak(synthetic_run(), "axle1_right", (0.0, 25.0))
    assert peak["peak_Q_N"] == pytest.approx(STATIC_N + SWITCH["amplitude_N"], rel=1e-3)
    assert peak["x_m"] == pytest.approx(SWITCH["x_m"], abs=0.01)


def test_lowpass_is_zero_phase_and_cuts_above_100_hz():
    t = np.arange(0.0, 1.0, 1e-4)
    slow, fast = np.sin(2 * np.pi * 10 * t), np.sin(2 * np.pi * 1000 * t)
    rate = sampling_rate_hz(t)
    assert rate == pytest.approx(1e4)
    out = lowpass(slow + fast, rate)
    inner = slice(2000, 8000)  # away from the ends
    np.testing.assert_allclose(out[inner], slow[inner], atol=2e-3)
    with pytest.raises(ValueError):
        lowpass(slow, 150.0)  # 100 Hz is above the Nyquist frequency of 75 Hz


def test_window_peak_needs_samples_over_the_whole_span():
    x = np.linspace(0.0, 10.0, 101)
    assert window_peak(x, x**2, (2.0, 5.0)) == (pytest.approx(25.0), pytest.approx(5.0))
    assert window_peak(x, x, (8.0, 12.0)) is None
    assert window_peak(x[:1], x[:1], (0.0, 1.0)) is None

"""The paper's main result, tested: every track formulation agrees with ``fe`` on the wheel–rail
force Q at the crossing and in the switch panel (issue 12, "Agreement, tested").

What is asserted, per formulation against ``fe`` (bounds from the issue, i.e. the paper's claim
of "good agreement" put in numbers: 5 % for ``cosim``, ``modal``, ``modal-complex``, 10 % for
``corunning``; they are checks, not regression guards set above what the code printed, and a
formulation that misses them fails):

* through route, 160 km/h, crossing panel: P1 and P2 of the leading right wheel as
  :func:`turnout.report.peaks.crossing_peaks` takes them (nose window 46.4–49.4 m), and the RMS
  of the dynamic wheel load (Q less the static wheel load) of both leading wheels over the
  panel, its difference to ``fe``'s relative to the static wheel load
  (:func:`turnout.report.agreement.panel_figures`, over the part of 40–55 m the run covers);
* diverging route, 80 km/h, switch panel: the peak Q of the leading left wheel, which passes
  from the stock rail to the curved switch rail (:func:`turnout.report.peaks.switch_peak`, from
  the toe to 8.15 m, where the switch rail's head reaches full height), and the RMS difference
  of Q of both leading wheels over the part of 0–25 m the run covers.

The runs are the paper's two passages (``cases/through-160.toml``, ``cases/diverging-80.toml``:
vehicle, speed, time step, output, the formulations' default options, the modal cut-off of
2 kHz) cut to those panels: on the through route the leading wheelset from 45 m to 50 m (over
the throat's kink, the wing rail and the nose), on the diverging route from 1 m before the toe
to 8.5 m past it (:mod:`agreement_runs`, the same directory). Each starts from static
equilibrium where it starts, as every run does.

What is shortened, and why the agreement found on it stands for the full model's. The track is
the turnout model of the design, cut by the design's ``window`` to the stretch the vehicle
stands on: 21–54 m of model x for the through run (the crossing panel and the closure rails
under the trailing bogie: 9,306 dofs, 1,594 modes below 2 kHz), −24–12 m for the diverging run
(the front plain line and the switch panel's first 12 m: 6,917 dofs, 1,198 modes), instead of
−46.8–61.8 m (the 47 m front extension and the whole turnout, 24,804 dofs). Inside the window
the model is the full model's: the same rail bodies (stock, switch and closure rails, wing
rails, the crossing rail with its nose, check rails), the same sections (the switch rail's
taper, the crossing's 3 × 60E1), the same sleepers carrying every rail above them, pads and
ballast, the same mesh, the same node ids; the contact uses the same switch and crossing
cross-sections. What is left out is track more than 2.4 m behind the last wheel and 3.5–4 m
ahead of the first, and the rails end free there, half a span beyond the last sleeper, as at
the full model's ends; within a few metres the rail's bending deflection under a wheel has
decayed to nothing (the characteristic length of a rail on pads and ballast is below 1 m), and
``fe`` on the short through model gives P1 and P2 within 1 % of ``fe`` on the full route
(230.7 / 184.9 kN against 228.6 / 185.0 kN in ``results/agreement.json``, both with the
Kik–Piotrowski contact of the cases). Every formulation is built from the short model
itself, as ``make run`` builds it from the full one: its modes below the cut-off, its complex
modes, its co-running tuning along the rails the wheels reach.
So the check compares the formulations on one FE model, which is what the paper's claim is
about, and the features that test each formulation are all there: the impact at the nose
(modal truncation and damping), wheels on two rail bodies at once on shared sleepers (wing
rail and nose, stock and switch rail: co-running's independent chains), the transfer to the
switch rail.

Cost (measured with ``-n 2`` on a 2-core machine shared with other jobs, numba's cache cold):
about 270 CPU s in all, the larger of the two processes ~130 CPU s; the co-running tuning,
the complex modes and the compiled loop of each formulation (compiled once per process) are
most of it. Everything is computed once per session, by two processes with one BLAS thread each
(OpenBLAS's threads made the Lanczos of the modes four times slower on 2 cores), whose runs
xdist's workers share (the first to get here makes them under a file lock, the other waits
and reads them); the cache (modes, complex modes, co-running tunings, contact tables) is a
folder of the session's temporary directory, so a user's cache is neither read nor evicted.
"""

from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from turnout.report.agreement import panel_figures, relative
from turnout.report.peaks import crossing_peaks, switch_peak

sys.path.insert(0, str(Path(__file__).resolve().parent))
from agreement_runs import ROUTES, SWITCH_PEAK_SPAN_M

BOUNDS = {"cosim": 0.05, "modal": 0.05, "modal-complex": 0.05, "corunning": 0.10}
"""The issue's bounds per formulation: |peak / fe's − 1| and, for the RMS of Q over a panel,
|RMS(Q − Q_static) − fe's| / fe's static load."""
FORMULATIONS = ("fe", *BOUNDS)
LEADING = ("axle1_left", "axle1_right")
QUANTITIES = (
    ("through", "P1"),
    ("through", "P2"),
    ("through", "RMS axle1_left"),
    ("through", "RMS axle1_right"),
    ("diverging", "switch peak"),
    ("diverging", "RMS axle1_left"),
    ("diverging", "RMS axle1_right"),
)
"""(route, quantity) checked for each formulation."""
CROSSING_WHEEL, SWITCH_WHEEL = "axle1_right", "axle1_left"
KNOWN_MISSES = {
    ("through", "RMS axle1_right", "modal"): (
        "−6.62 % measured (Kik–Piotrowski contact): after the nose impact the crossing wheel "
        "leaves the nose (our assumed crossing geometry, issue 15); with modal's diagonal "
        "damping law the flight lasts 14.2 ms against fe's 16.4 ms and the landing peaks at "
        "149 kN against 176 kN, while modal-complex (the same modes, the whole ΦᵀCΦ) flies "
        "16.4 ms and lands with 178 kN"
    ),
}
"""The checks the formulations do not meet yet (issue 12 stays open on them), each marked a
strict expected failure: a fix that makes it pass turns the mark into a failure to remove."""

JOBS = (
    # two processes, each a formulation's compiled loop once for both routes; the modes of
    # both models are made by the first (modal) before the second needs them (modal-complex)
    ("modal", "fe", "corunning"),
    ("cosim", "modal-complex"),
)
CHILD_TIMEOUT_S = 900


# -- the runs, once per session --------------------------------------------------------------
@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, xr.Dataset]]:
    """route → formulation → the run's dataset."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # shared by the session's workers
    folder = base / "formulation-agreement"
    folder.mkdir(exist_ok=True)
    with _locked(folder / "lock"):
        failed = folder / "failed.txt"
        if failed.exists():
            pytest.fail(failed.read_text(), pytrace=False)
        if not (folder / "done.json").exists():
            _make_runs(folder)
    return {
        route: {f: xr.open_dataset(folder / f"{route}-{f}.nc").load() for f in FORMULATIONS}
        for route in ROUTES
    }


@pytest.fixture(scope="module")
def figures(runs: dict[str, dict[str, xr.Dataset]]) -> dict[str, dict[str, dict[str, Any]]]:
    """route → formulation → quantity → (value, as checked) with the peaks in N."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for route, by_formulation in runs.items():
        fe = by_formulation["fe"]
        out[route] = {}
        for name, ds in by_formulation.items():
            out[route][name] = _measure(route, ds, None if name == "fe" else fe)
        for name in BOUNDS:
            entry, ref = out[route][name], out[route]["fe"]
            for peak in ("P1", "P2", "switch peak"):
                if f"{peak} N" in entry:
                    entry[peak] = relative(entry[f"{peak} N"], ref[f"{peak} N"])
    return out


def _measure(route: str, ds: xr.Dataset, fe: xr.Dataset | None) -> dict[str, Any]:
    run = ROUTES[route]
    entry: dict[str, Any] = {}
    if route == "through":
        peaks = crossing_peaks(ds, CROSSING_WHEEL)
        entry["P1 N"], entry["P2 N"] = peaks["P1_N"], peaks["P2_N"]
    else:
        entry["switch peak N"] = switch_peak(ds, SWITCH_WHEEL, SWITCH_PEAK_SPAN_M)["peak_Q_N"]
    if fe is not None:
        panel = panel_figures(ds, fe, run.span_m)
        for wheel in LEADING:
            entry[f"RMS {wheel}"] = panel.get(f"rms_Q_{wheel}_rel")
            entry[f"ΔQ history {wheel}"] = panel.get(f"rms_dQ_{wheel}_rel")  # shown, no bound
    return entry


def _make_runs(folder: Path) -> None:
    env = {
        **os.environ,
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "TURNOUT_CACHE_DIR": str(folder / "cache"),
    }
    script = Path(__file__).with_name("agreement_runs.py")
    started = time.perf_counter()
    children = []
    for index, formulations in enumerate(JOBS):
        jobs = [f"{route}:{f}" for f in formulations for route in ROUTES]
        log = (folder / f"log-{index}.txt").open("w")
        child = subprocess.Popen(
            [sys.executable, str(script), str(folder), *jobs],
            stdout=log, stderr=subprocess.STDOUT, env=env,
        )  # fmt: skip
        children.append((child, log))
    problems = []
    for index, (child, log) in enumerate(children):
        try:
            rc = child.wait(timeout=max(1.0, CHILD_TIMEOUT_S - (time.perf_counter() - started)))
        except subprocess.TimeoutExpired:
            child.kill()
            rc = child.wait()
        log.close()
        if rc != 0:
            tail = (folder / f"log-{index}.txt").read_text()[-4000:]
            problems.append(f"runs {JOBS[index]} ended with exit status {rc}:\n{tail}")
    if problems:
        (folder / "failed.txt").write_text("\n\n".join(problems))
        pytest.fail("\n\n".join(problems), pytrace=False)
    times = {p.stem: json.loads(p.read_text()) for p in sorted(folder.glob("*-*.json"))}
    times["all_wall_s"] = {"wall_s": time.perf_counter() - started}
    (folder / "done.json").write_text(json.dumps(times, indent=1))


class _locked:
    """An exclusive lock on ``path`` (flock: released when the holder dies, too)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __enter__(self) -> None:
        self.stream = self.path.open("a")
        fcntl.flock(self.stream, fcntl.LOCK_EX)

    def __exit__(self, *exc: object) -> None:
        fcntl.flock(self.stream, fcntl.LOCK_UN)
        self.stream.close()


# -- the checks ------------------------------------------------------------------------------
def _table(figures: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Every measured value, for the failure message (compare with make run's full routes)."""
    lines = ["measured on the short runs (peaks relative to fe; RMS relative to static load):"]
    for route, by_formulation in figures.items():
        for name, entry in by_formulation.items():
            parts = []
            for key, value in entry.items():
                if value is None:
                    parts.append(f"{key} –")
                elif key.endswith(" N"):
                    parts.append(f"{key[:-2]} {value / 1e3:.1f} kN")
                elif key.startswith(("RMS", "ΔQ")):
                    parts.append(f"{key} {100 * value:.2f} %")
                else:
                    parts.append(f"{key} {100 * value:+.2f} %")
            lines.append(f"  {route:9s} {name:13s} " + ", ".join(parts))
    return "\n".join(lines)


@pytest.mark.parametrize("formulation", list(BOUNDS))
@pytest.mark.parametrize(("route", "quantity"), QUANTITIES, ids=[f"{r}-{q}" for r, q in QUANTITIES])
def test_formulation_agrees_with_fe(
    figures: dict[str, dict[str, dict[str, Any]]],
    formulation: str,
    route: str,
    quantity: str,
    request: pytest.FixtureRequest,
) -> None:
    known = KNOWN_MISSES.get((route, quantity, formulation))
    if known is not None:
        request.applymarker(pytest.mark.xfail(strict=True, reason=known))
    bound = BOUNDS[formulation]
    value = figures[route][formulation][quantity]
    where = f"{formulation}, {route} route, {quantity}"
    assert value is not None, f"{where}: not measured (a run misses its stretch)\n{_table(figures)}"
    what = "ΔRMS(Q − Q_static) / static load" if quantity.startswith("RMS") else "relative to fe"
    shown = f"{100 * value:+.2f} %"
    assert abs(value) <= bound, f"{where}: {what} {shown}, bound {bound:.0%}\n{_table(figures)}"


def test_fe_runs_cover_their_panels(figures: dict[str, dict[str, dict[str, Any]]]) -> None:
    """The short runs reach what they are checked on: both crossing peaks well above the
    static load (an impact at the nose) and a switch peak above it (the transfer)."""
    through, diverging = figures["through"]["fe"], figures["diverging"]["fe"]
    static = 44_482 * 9.81 / 8
    assert through["P1 N"] > through["P2 N"] > 1.5 * static, _table(figures)
    assert diverging["switch peak N"] > 1.1 * static, _table(figures)


def test_corunning_carries_the_switch_rail_ahead_of_its_toe(
    runs: dict[str, dict[str, xr.Dataset]],
) -> None:
    """The paper's Figure 13: the co-running section has the switch rail on board throughout,
    so it moves before the wheel reaches the toe (x = 0), where fe's switch rail does not
    exist yet; both carry it past the toe."""
    from turnout.results.body_displacement import displacement_per_body

    for name, ahead in (("corunning", True), ("fe", False)):
        ds = runs["diverging"][name]
        x = ds["wheel_x"].sel(wheel="axle1_left").values
        switch = displacement_per_body(ds, "axle1_left", "z")["curved_switch_rail"]
        before = (x < -0.3) & np.isfinite(switch)
        assert bool(np.any(before)) is ahead, name
        if ahead:
            assert np.abs(switch[before]).max() > 1e-5  # m: it moves with the sleeper
        assert np.all(np.isfinite(switch[x > 0.5]))

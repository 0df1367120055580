"""Cost of one wheel's contact in the step with each normal model (``[contact] normal``).

    python benchmarks/kp_step.py

The right wheel of the centred Manchester wheelset (S1002 on UIC60 1:40, one slice) at 10, 40
and 60 µm approach (two tread valleys merging: a 9–21 mm wide patch), each call the whole
:func:`~turnout.contact.sliced_contact.sliced_wheel_contact` (pose, table lookup, the normal
problem, creepages, tabulated FASTSIM), timed inside compiled code: µs per wheel evaluation,
Hertz and Kik–Piotrowski alternating, best of 7 batches. A coupled step evaluates each active
wheel/rail-body pair about three times (Newton iterations, Jacobian refreshes).
"""

from __future__ import annotations

import time

import numba
import numpy as np

from turnout.contact.geometry import N_FIELDS, SEP
from turnout.contact.kp_step import kp_work
from turnout.contact.model import Material
from turnout.contact.profiles import manchester_rail, manchester_wheel
from turnout.contact.sliced_contact import SlicedContact, sliced_wheel_contact
from turnout.contact.slices import RailSlices
from turnout.contact.wheel_rail import N_CAND, N_TOTAL, N_WS, WS_OMEGA, WS_Z
from turnout.contact.wheelset import local_pose

REPEAT = 5000


@numba.njit(cache=True)
def _calls(n, args, ws, rail, cand, total, geo, work, kw):  # pragma: no cover - compiled
    positions, data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, surfaces = args
    acc = 0.0
    for _ in range(n):
        ws[1] += 1e-13  # keep the compiler from hoisting the call
        sliced_wheel_contact(
            positions, data, dy0, ddy, phi0, dphi, htab, hdu, ftab, params, surfaces, 1, 44.4,
            0.0, 0.0, ws, rail, cand, total, geo, work, kw,
        )  # fmt: skip
        acc += total[10]
    return acc


def _time(contact: SlicedContact, ws: np.ndarray) -> float:
    args = contact.kernel_args()
    scratch = (
        np.zeros(5), np.empty((2, N_CAND)), np.empty(N_TOTAL), np.empty((2, N_FIELDS)),
        np.empty((2, N_FIELDS)), kp_work(args[-1]),
    )  # fmt: skip
    _calls(10, args, ws.copy(), *scratch)
    best = np.inf
    for _ in range(7):
        start = time.perf_counter()
        _calls(REPEAT, args, ws.copy(), *scratch)
        best = min(best, time.perf_counter() - start)
    return best / REPEAT * 1e6


def main() -> None:
    slices = RailSlices.from_pairs([(0.0, manchester_rail())], "uic60")
    models = {
        normal: SlicedContact(manchester_wheel(), slices, material=Material(normal=normal))
        for normal in ("hertz", "kik-piotrowski")
    }
    hertz = models["hertz"]
    layout = hertz.layout
    dy, dz0, phi = local_pose(
        1, 0.0, 0.0, 0.0, layout.wheel_offset, layout.nominal_radius, hertz.rail_offset
    )
    sep = hertz.geometry(0.0, dy, phi)[0][0, SEP]
    print("approach   hertz [µs]   kik-piotrowski [µs]   (one wheel's contact, compiled)")
    for approach in (10e-6, 40e-6, 60e-6):
        ws = np.zeros(N_WS)
        ws[WS_OMEGA] = 44.4 / 0.46
        ws[WS_Z] = sep - dz0 + approach
        times = {name: _time(model, ws) for name, model in models.items()}
        print(f"{approach * 1e6:5.0f} µm   {times['hertz']:9.2f}   {times['kik-piotrowski']:12.2f}")


if __name__ == "__main__":
    main()

"""Draw generated rail cross-sections along the turnout to docs/sc_profiles.png.

    python benchmarks/sc_profiles.py

Switch rail at the toe, mid-switch and full section (with its stock rail), crossing nose at the
tip, +0.2 m and +1 m, a wing rail and a check rail; default :class:`ScProfiles`, vertical rails.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from turnout.contact.profiles import Profile
from turnout.contact.sc_curves import nose_curves, switch_curves
from turnout.contact.sc_slices import sc_slices
from turnout.design.sc_profiles import ScProfiles
from turnout.design.turnout import TurnoutDesign

OUT = Path(__file__).resolve().parents[1] / "docs" / "sc_profiles.png"


def at(slices: list[tuple[float, Profile]], x: float) -> tuple[float, Profile]:
    """The slice nearest ``x``."""
    return min(slices, key=lambda s: abs(s[0] - x))


def main() -> None:
    design, params = TurnoutDesign(), ScProfiles()
    slices = sc_slices(design, params)
    switch = switch_curves(design, params, "straight_switch_rail")
    nose = nose_curves(design, params)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)

    ax = axes[0]
    stock = slices["curved_stock_rail"][0][1]
    for x in (0.0, 0.5 * switch.x_height, switch.x_height, switch.x_width):
        xs, p = at(slices["straight_switch_rail"], x)
        ax.plot(p.y * 1e3, p.z * 1e3, label=f"switch rail x = {xs:.2f} m")
    # the curved stock rail at the toe: the model puts it on the same line as the switch rail
    # there (tangential switch), its gauge line on the switch rail's running edge
    ax.plot(stock.y * 1e3, stock.z * 1e3, "k--", lw=0.8, label="stock rail at the toe")
    ax.set_title("straight switch rail (through route, right)")

    ax = axes[1]
    for dx in (0.0, 0.2, 1.0):
        xs, p = at(slices["crossing_rail"], nose.x_tip + dx)
        ax.plot(p.y * 1e3, p.z * 1e3, label=f"nose tip + {xs - nose.x_tip:.2f} m")
    xs, p = slices["crossing_rail"][-1]
    ax.plot(p.y * 1e3, p.z * 1e3, ":", label=f"crossing x = {xs:.2f} m")
    ax.set_title("crossing rail / nose (through route, right)")

    ax = axes[2]
    xs, wing = at(slices["through_wing_rail"], nose.x_tip)
    ax.plot(wing.y * 1e3, wing.z * 1e3, label=f"through wing rail x = {xs:.2f} m")
    xs, check = at(slices["through_check_rail"], design.crossing_point)
    ax.plot(check.y * 1e3, check.z * 1e3, label=f"through check rail x = {xs:.2f} m")
    running = slices["straight_stock_rail"][0][1]
    ax.plot(running.y * 1e3, running.z * 1e3, "k--", lw=0.8, label="running rail (60E1)")
    ax.set_title("wing rail, check rail (own frames)")

    for ax in axes:
        ax.invert_yaxis()
        ax.set_aspect("equal")
        ax.set_xlabel("side-local y [mm] (field side →)")
        ax.set_ylabel("z [mm] (down)")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="lower left")
    axes[0].set_ylim(65, -5)
    fig.suptitle(
        "Generated rail sections (assumed design curves, ScProfiles defaults): "
        f"switch full height at {switch.x_height:.2f} m, full width at {switch.x_width:.2f} m; "
        f"nose full height at tip + {nose.x_height - nose.x_tip:.2f} m",
        fontsize=9,
    )
    OUT.parent.mkdir(exist_ok=True)
    fig.savefig(OUT, dpi=130)
    counts = {name: len(s) for name, s in slices.items()}
    print(f"wrote {OUT}; slices per body: {counts}")
    print("nose width at the tip [mm]:", float(np.round(nose.width(np.array(nose.x_tip)) * 1e3, 2)))


if __name__ == "__main__":
    main()

"""One wheel's contact patch for inspection (``turnout contact-patch``): the Kik–Piotrowski
patches of the wheelset at rest on its rails, shifted sideways and loaded, beside the Hertz
ellipse of the same load, as numbers and a PNG.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from turnout.atomic import require_writable_folder
from turnout.contact.geometry import contact_candidates
from turnout.contact.hertz import hertz
from turnout.contact.kik_piotrowski import (
    KikPiotrowskiContact,
    KikPiotrowskiPatch,
    kik_piotrowski_patch,
)
from turnout.contact.model import Material
from turnout.contact.profiles import Profile, manchester_rail, manchester_wheel
from turnout.contact.sampling import sample
from turnout.contact.wheelset import Layout, local_pose, rigid_contact
from turnout.errors import InputError
from turnout.plots import save_png
from turnout.plots.contact_patch import plot_contact_patch
from turnout.validation import require_finite, require_positive

MAX_SHIFT_MM = 12.0
"""The largest lateral shift asked for [mm]: beyond it an S1002 wheel climbs its flange."""


@dataclass(frozen=True)
class ContactPatch:
    """The right wheel's contact at ``shift_mm`` lateral shift of the wheelset and ``load_N``.

    Attributes:
        kp: the Kik–Piotrowski patches (outlines, loads, pressures) of the tread candidate.
        hertz: (a, b, approach) [m] of the Hertz ellipse on the tread candidate's curvatures.
        files: the PNG written.
    """

    shift_mm: float
    load_N: float
    kp: KikPiotrowskiContact
    hertz: tuple[float, float, float]
    files: tuple[Path, ...]

    def summary(self) -> dict[str, Any]:
        """Loads, areas, widths and maximum pressures of each model (``--json``)."""
        a, b, approach = self.hertz
        return {
            "shift_mm": self.shift_mm,
            "load_kN": self.load_N / 1e3,
            "kik_piotrowski": [_patch_summary(p) for p in self.kp.patches],
            "kik_piotrowski_approach_um": self.kp.approach * 1e6,
            "hertz": _hertz_summary(a, b, approach),
            "files": [str(p) for p in self.files],
        }


def _patch_summary(patch: KikPiotrowskiPatch) -> dict[str, float]:
    return {
        "load_kN": patch.load / 1e3,
        "area_mm2": patch.area * 1e6,
        "width_mm": patch.width * 1e3,
        "pmax_MPa": patch.pmax / 1e6,
    }


def _hertz_summary(a: float, b: float, approach: float) -> dict[str, float]:
    return {
        "a_mm": a * 1e3,
        "b_mm": b * 1e3,
        "area_mm2": math.pi * a * b * 1e6,
        "approach_um": approach * 1e6,
    }


def contact_patch(
    shift_mm: float = 0.0,
    load_kN: float = 54.55,
    *,
    wheel: Profile | None = None,
    rail: Profile | None = None,
    material: Material | None = None,
    out: str | Path = "results",
) -> ContactPatch:
    """The tread contact of the right wheel of a wheelset at rest on its rails (the Manchester
    S1002 / UIC60 1:40 set-up unless ``wheel`` and ``rail`` are given), shifted sideways by
    ``shift_mm`` [mm] and pressed with ``load_kN`` [kN]: the Kik–Piotrowski patches and the Hertz
    ellipse of the same load, drawn into ``out`` as ``contact_patch_SHIFTmm.png``.

    >>> import tempfile, turnout
    >>> done = turnout.contact_patch(0.0, 54.55, out=tempfile.mkdtemp())
    >>> len(done.kp.patches), round(done.kp.load / 1e3, 2)   # the two tread valleys merged
    (1, 54.55)
    """
    shift = require_finite("shift_mm", shift_mm)
    if abs(shift) > MAX_SHIFT_MM:
        raise InputError("shift_mm", shift_mm, f"|shift| ≤ {MAX_SHIFT_MM:g} mm")
    load = require_positive("load_kN", load_kN) * 1e3
    folder = require_writable_folder("out", out)
    material = material or Material()
    layout = Layout()
    wheel_s = sample(wheel or manchester_wheel())
    rail_profile = rail or manchester_rail()
    rail_s = sample(rail_profile)
    rail_offset = layout.rail_offset(rail_profile)
    rest = rigid_contact(wheel_s, rail_s, layout, rail_offset, shift * 1e-3)
    dy, _, phi = local_pose(
        1, shift * 1e-3, rest.z, rest.phi, layout.wheel_offset, layout.nominal_radius, rail_offset
    )
    kp = kik_piotrowski_patch(
        wheel_s, rail_s, dy, phi, load=load, nominal_radius=layout.nominal_radius,
        shear_modulus=material.shear_modulus, poisson=material.poisson,
    )  # fmt: skip
    tread, _ = contact_candidates(wheel_s, rail_s, dy, phi)
    if tread is None:
        raise InputError("shift_mm", shift_mm, "a shift where the tread touches the rail")
    A = 0.5 * math.cos(tread.gamma) / tread.rolling_radius(layout.nominal_radius)
    B = 0.5 * (tread.curv_wheel + tread.curv_rail)
    a, b, approach, _ = hertz(A, B, material.shear_modulus, material.poisson, load)
    figure = plot_contact_patch(
        kp, (a, b, tread.y_rail),
        title=f"right wheel, {shift:+.1f} mm lateral shift, {load / 1e3:.1f} kN",
    )  # fmt: skip
    path = save_png(figure, folder / f"contact_patch_{shift:+.1f}mm.png")
    return ContactPatch(shift, load, kp, (a, b, approach), (path,))


__all__ = ["ContactPatch", "contact_patch"]

"""Data lines of the property keywords: sections, materials, connectors, orientations.

Each function reads one keyword's data lines into numbers, checking what turnout can represent
(one shear factor, no Rayleigh damping, linear uncoupled connector behaviour) and reporting
anything else as a DeckError on its line.
"""

from __future__ import annotations

import numpy as np

from turnout.fe.abaqus.raw import RawBehavior, RawComponent, RawMaterial
from turnout.fe.abaqus.syntax import DataLine, Keyword, integer, normalise_name, number


def numbers_of(line: DataLine, count: int, what: str) -> list[float]:
    values = [number(f, line.where, what) if f else 0.0 for f in line.fields]
    if len(values) < count:
        raise line.where.error(f"expected {count} numbers ({what}), found {len(values)}")
    return values


def single_table_value(kw: Keyword, what: str) -> float:
    lines = [line for line in kw.data if any(line.fields)]
    if not lines:
        raise kw.where.error(f"{what} needs a data line")
    if len(lines) > 1:
        raise lines[1].where.error(f"temperature- or field-dependent {what} is not supported")
    return numbers_of(lines[0], 1, what)[0]


def elastic(kw: Keyword, material: RawMaterial) -> None:
    kind = kw.get("TYPE", "ISOTROPIC") or "ISOTROPIC"
    if normalise_name(kind) != "ISOTROPIC":
        raise kw.where.error(f"*ELASTIC, TYPE={kind} is not supported (isotropic only)")
    lines = [line for line in kw.data if any(line.fields)]
    if len(lines) != 1:
        raise kw.where.error("*ELASTIC needs one data line E, nu (no temperature table)")
    material.youngs_modulus, material.poissons_ratio = numbers_of(lines[0], 2, "E, nu")[:2]


def transverse_shear(kw: Keyword) -> float:
    lines = [line for line in kw.data if any(line.fields)]
    if not lines:
        raise kw.where.error("*TRANSVERSE SHEAR STIFFNESS needs K11, K22")
    values = numbers_of(lines[0], 2, "K11, K22")
    k11, k22 = values[0], values[1]
    if abs(k11 - k22) > 1e-12 * max(abs(k11), abs(k22)):
        raise lines[0].where.error(
            "K11 != K22: turnout uses one shear factor for both bending planes"
        )
    if len(values) > 2 and values[2] != 0.0:
        raise lines[0].where.error("a coupling shear stiffness K12 != 0 is not supported")
    return k11


def require_no_damping(kw: Keyword) -> None:
    # Rayleigh or structural damping of a section or material would add to C
    for key in ("ALPHA", "BETA", "STRUCTURAL"):
        value = kw.get(key)
        if value and number(value, kw.where, key) != 0.0:
            raise kw.where.error(f"*DAMPING, {key}={value} is not supported (C from bushings)")


def connector_component(kw: Keyword, behavior: RawBehavior) -> None:
    for flag in ("NONLINEAR", "RIGID"):
        if kw.flag(flag):
            raise kw.where.error(f"*{kw.name}, {flag} is not supported (linear only)")
    kind = kw.get("TYPE", "VISCOUS") or "VISCOUS"
    if kw.name == "CONNECTOR DAMPING" and normalise_name(kind) != "VISCOUS":
        raise kw.where.error(f"*CONNECTOR DAMPING, TYPE={kind} is not supported")
    component = kw.get("COMPONENT")
    lines = [line for line in kw.data if any(line.fields)]
    if not lines:
        raise kw.where.error(f"*{kw.name} needs a data line")
    if component:
        if len(lines) > 1:
            raise lines[1].where.error(f"dependent *{kw.name} tables are not supported")
        values = [numbers_of(lines[0], 1, "the coefficient")[0]]
    else:
        values = [value for value, _ in kw.numbers()]
    entry = RawComponent(
        integer(component, kw.where, "COMPONENT=") if component else None, values, kw.where
    )
    target = behavior.elasticity if kw.name == "CONNECTOR ELASTICITY" else behavior.damping
    target.append(entry)


def orientation_axes(kw: Keyword) -> np.ndarray:
    """Local axes of a rectangular *ORIENTATION given by points a (on 1) and b (in 1-2)."""
    lines = [line for line in kw.data if any(line.fields)]
    if not lines:
        raise kw.where.error("*ORIENTATION needs the points a and b")
    values = numbers_of(lines[0], 6, "a, b[, c]")
    origin = np.array(values[6:9] if len(values) >= 9 else [0.0, 0.0, 0.0])
    with np.errstate(over="ignore", invalid="ignore"):  # points of 1e300 overflow: no plane
        a, b = np.array(values[0:3]) - origin, np.array(values[3:6]) - origin
        a, b = (v / np.abs(v).max() if np.abs(v).max() > 0 else v for v in (a, b))  # directions
        e1 = a / np.linalg.norm(a) if np.linalg.norm(a) > 0 else a
        e3 = np.cross(e1, b)
    if not (np.all(np.isfinite(e3)) and np.linalg.norm(e1) > 0 and np.linalg.norm(e3) > 0):
        raise lines[0].where.error("*ORIENTATION points a and b do not span a plane")
    e3 = e3 / np.linalg.norm(e3)
    axes = np.array([e1, np.cross(e3, e1), e3])
    if len(lines) > 1:
        extra = numbers_of(lines[1], 1, "axis, angle")
        axis, angle = int(extra[0]), (extra[1] if len(extra) > 1 else 0.0)
        if angle != 0.0:
            if axis not in (1, 2, 3):
                raise lines[1].where.error("the additional rotation axis must be 1, 2 or 3")
            axes = _rotate_about(axes, axis - 1, np.radians(angle))
    return axes


def _rotate_about(axes: np.ndarray, index: int, angle: float) -> np.ndarray:
    i, j = [k for k in range(3) if k != index]
    c, s = np.cos(angle), np.sin(angle)
    out = axes.copy()
    out[i] = c * axes[i] + s * axes[j]
    out[j] = -s * axes[i] + c * axes[j]
    return out

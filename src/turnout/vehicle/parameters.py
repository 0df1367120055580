"""Vehicle parameters: frozen dataclasses, validation and the TOML loader.

A vehicle is one car body on two identical bogie frames, each on two identical wheelsets, with
a primary suspension per axlebox, a secondary suspension per bogie side, an anti-roll bar and
a lateral bump stop per bogie. The built-in ``manchester`` vehicle is the Manchester Benchmark
passenger vehicle (Iwnicki 1998), ``vehicle/data/manchester.toml``. SI units throughout; heights
are above the rail top in the static state.
"""

from __future__ import annotations

import itertools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from turnout.design.toml_io import read_utf8
from turnout.errors import InputError
from turnout.validation import require_non_negative, require_positive, set_validated
from turnout.vehicle._tables import apply_overrides, dataclass_from_table

__all__ = [
    "BUILT_IN_VEHICLES",
    "AntiRollBar",
    "BumpStop",
    "Layout",
    "PrimarySuspension",
    "RigidBody",
    "SecondarySuspension",
    "VehicleParameters",
    "Wheelset",
    "load_vehicle",
    "vehicle_from_dict",
]

BUILT_IN_VEHICLES = ("manchester",)


def _positive(obj: object, *names: str) -> None:
    for name in names:
        set_validated(obj, name, require_positive(name, getattr(obj, name)))


def _non_negative(obj: object, *names: str) -> None:
    for name in names:
        set_validated(obj, name, require_non_negative(name, getattr(obj, name)))


@dataclass(frozen=True)
class RigidBody:
    """Mass, principal inertias about the CoG and CoG height of a car body or bogie frame.

    Attributes:
        mass [kg]; roll_inertia Ixx, pitch_inertia Iyy, yaw_inertia Izz [kg m²];
        cog_height: centre of gravity above the rail top [m].
    """

    mass: float
    roll_inertia: float
    pitch_inertia: float
    yaw_inertia: float
    cog_height: float

    def __post_init__(self) -> None:
        _positive(self, "mass", "roll_inertia", "pitch_inertia", "yaw_inertia", "cog_height")


@dataclass(frozen=True)
class Wheelset:
    """One wheelset; its CoG is the axle centre, ``wheel_radius`` above the rail top.

    Attributes:
        mass [kg]; roll_inertia, pitch_inertia (spin axis), yaw_inertia [kg m²];
        wheel_radius: nominal rolling radius r0 [m];
        contact_semi_spacing: lateral semi-distance of the nominal contact points [m];
        back_to_back: wheel back-to-back distance [m] (for the contact model; unused here).
    """

    mass: float
    roll_inertia: float
    pitch_inertia: float
    yaw_inertia: float
    wheel_radius: float
    contact_semi_spacing: float
    back_to_back: float

    def __post_init__(self) -> None:
        _positive(self, "mass", "roll_inertia", "pitch_inertia", "yaw_inertia", "wheel_radius")
        _positive(self, "contact_semi_spacing", "back_to_back")

    @property
    def cog_height(self) -> float:
        """Axle height above the rail top [m] (= nominal wheel radius)."""
        return self.wheel_radius


@dataclass(frozen=True)
class PrimarySuspension:
    """Primary suspension of one axlebox (8 on the vehicle), between wheelset and bogie frame.

    Attributes:
        kx, ky, kz [N/m]; cx, cy, cz [N s/m]: along track axes x, y, z;
        semi_spacing: lateral distance of each axlebox from the track centre line [m];
        height: height of the springs above the rail top [m].
    """

    kx: float
    ky: float
    kz: float
    cx: float
    cy: float
    cz: float
    semi_spacing: float
    height: float

    def __post_init__(self) -> None:
        _non_negative(self, "kx", "ky", "kz", "cx", "cy", "cz")
        _positive(self, "semi_spacing", "height")


@dataclass(frozen=True)
class SecondarySuspension:
    """Secondary suspension of one bogie side (4 on the vehicle), between bogie and car body.

    Attributes:
        kx, ky, kz [N/m]; cx, cy, cz [N s/m];
        yaw_stiffness: yaw (bending) stiffness of the side's spring [N m/rad];
        semi_spacing: lateral distance of each side from the centre line [m];
        height: height of the springs above the rail top [m].
    """

    kx: float
    ky: float
    kz: float
    cx: float
    cy: float
    cz: float
    yaw_stiffness: float
    semi_spacing: float
    height: float

    def __post_init__(self) -> None:
        _non_negative(self, "kx", "ky", "kz", "cx", "cy", "cz", "yaw_stiffness")
        _positive(self, "semi_spacing", "height")


@dataclass(frozen=True)
class AntiRollBar:
    """Anti-roll bar of one bogie: ``stiffness`` [N m/rad] on car body roll minus bogie roll."""

    stiffness: float

    def __post_init__(self) -> None:
        _non_negative(self, "stiffness")


@dataclass(frozen=True)
class BumpStop:
    """Lateral bump stop of one bogie, between car body and bogie frame.

    The force is zero while |deflection| <= ``free_play``, then follows the table (linear
    interpolation; from 0 N at the free play to the first point if the table starts later)
    and beyond the last point the last segment's slope. It is odd in the deflection.

    Attributes:
        height: height of the stop above the rail top [m];
        free_play: clearance on each side [m];
        deflection: table deflections [m], increasing, the first >= ``free_play``;
        force: table forces [N], non-decreasing, >= 0.
    """

    height: float
    free_play: float
    deflection: tuple[float, ...]
    force: tuple[float, ...]

    def __post_init__(self) -> None:
        _positive(self, "height")
        _non_negative(self, "free_play")
        for name in ("deflection", "force"):
            values = getattr(self, name)
            if isinstance(values, str) or not hasattr(values, "__len__") or len(values) < 1:
                raise InputError(name, values, "a non-empty list of numbers")
            set_validated(self, name, tuple(require_non_negative(name, v) for v in values))
        d, f = self.deflection, self.force
        if len(d) != len(f):
            raise InputError("force", f, f"as many values as deflection ({len(d)})")
        if d[0] < self.free_play or any(b <= a for a, b in itertools.pairwise(d)):
            raise InputError("deflection", d, "strictly increasing values from free_play on")
        if any(b < a for a, b in itertools.pairwise(f)):
            raise InputError("force", f, "non-decreasing values")
        if d[0] == self.free_play and f[0] != 0.0:
            raise InputError("force", f, "0 N at the free play (no jump in the force)")


@dataclass(frozen=True)
class Layout:
    """Longitudinal layout: ``wheelbase`` of a bogie and ``bogie_centre_distance`` [m]."""

    wheelbase: float
    bogie_centre_distance: float

    def __post_init__(self) -> None:
        _positive(self, "wheelbase", "bogie_centre_distance")
        if self.bogie_centre_distance <= self.wheelbase:
            raise InputError(
                "bogie_centre_distance",
                self.bogie_centre_distance,
                f"longer than the wheelbase {self.wheelbase} m",
            )


@dataclass(frozen=True)
class VehicleParameters:
    """A complete vehicle (one car body, two bogies, four wheelsets); see the module doc."""

    name: str
    car_body: RigidBody
    bogie_frame: RigidBody
    wheelset: Wheelset
    primary: PrimarySuspension
    secondary: SecondarySuspension
    anti_roll_bar: AntiRollBar
    bump_stop: BumpStop
    layout: Layout
    gravity: float = 9.81
    description: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        _positive(self, "gravity")
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", self.name, "a non-empty string")

    @property
    def total_mass(self) -> float:
        """Mass of the whole vehicle [kg]."""
        return self.car_body.mass + 2.0 * self.bogie_frame.mass + 4.0 * self.wheelset.mass

    @property
    def static_wheel_load(self) -> float:
        """Static vertical load of one wheel on tangent track [N]: weight / 8."""
        return self.total_mass * self.gravity / 8.0


def vehicle_from_dict(
    data: Mapping[str, Any], overrides: Mapping[str, Any] | None = None
) -> VehicleParameters:
    """:class:`VehicleParameters` from a TOML-like mapping, with dotted ``overrides``."""
    table = apply_overrides(dict(data), overrides or {})
    return dataclass_from_table(VehicleParameters, table)


def load_vehicle(
    name_or_path: str | Path = "manchester", overrides: Mapping[str, Any] | None = None
) -> VehicleParameters:
    """Load a built-in vehicle by name (``"manchester"``) or a vehicle TOML file.

    ``overrides`` sets dotted keys, e.g. ``{"primary.kz": 1.2e6}``. Errors (unknown key with
    the nearest allowed one, missing key, bad value) are :class:`~turnout.errors.InputError`
    naming the file and the dotted key.
    """
    text, source = _read(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError("vehicle file", source, f"valid TOML ({error})") from None
    try:
        return vehicle_from_dict(data, overrides)
    except InputError as error:
        raise InputError(f"{source}: {error.parameter}", error.value, error.allowed) from None


def _read(name_or_path: str | Path) -> tuple[str, str]:
    if isinstance(name_or_path, str) and name_or_path in BUILT_IN_VEHICLES:
        resource = resources.files("turnout.vehicle") / "data" / f"{name_or_path}.toml"
        return resource.read_text(encoding="utf-8"), f"{name_or_path}.toml"
    path = Path(name_or_path)
    if path.is_file():
        return read_utf8(path, "vehicle", "vehicle TOML file"), str(path)
    raise InputError(
        "vehicle",
        str(name_or_path),
        "a built-in vehicle (" + ", ".join(BUILT_IN_VEHICLES) + ") or an existing TOML file",
    )

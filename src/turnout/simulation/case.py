"""A simulation case: vehicle, track, formulation, speed, irregularities, outputs (TOML).

    [vehicle]
    name = "manchester"            # built-in name or a vehicle TOML file
    set = { "primary.kz" = 1.2e6 } # optional overrides

    [track]
    model = "plain-line"           # plain-line | turnout | design .toml | Abaqus .inp
    set = { length = 90.0 }        # design overrides
    route = "through"              # through | diverging (turnout; facing move)
    formulation = "fe"             # fe | cosim | modal | modal-complex | corunning
    options = { modal_cutoff_hz = 2000.0 }   # the formulation's options (track/options.py)
    geometry = { radius = 760.0, cant = 0.05, transition_length = 20.0, tangent_length = 0.0 }
                                   # on the diverging route the turnout's curve by default

    [[track.irregularity]]
    kind = "cosine-dip"            # cosine-dip | dipped-joint
    position_m = 50.0
    length_m = 1.0                 # wavelength of the dip / total length of the joint's ramps
    depth_m = 0.5e-3
    rail = "both"                  # both | left | right

    [run]
    speed_kmh = 160.0
    dt_s = 1e-5
    start_m = 35.0                 # leading axle at t = 0
    distance_m = 10.0

    [contact]
    friction = 0.3
    tangential = "fastsim"         # fastsim (tabulated, the default) | polach
    normal = "hertz"               # hertz (the default) | kik-piotrowski
    traction_bound = "parabolic"   # FASTSIM's: parabolic | elliptic
    wheel_profile = "my_wheel.prw" # Simpack .prw; default: the bundled S1002
    rail_profile = "my_rail.prr"   # Simpack .prr, upright; default: the bundled UIC60
    rail_inclination = 0.025       # the rail's cant towards the track centre (1:40)

    [output]
    path = "results/plain-line-160.nc"
    every = 10                     # record every n-th step

Every key is checked: an unknown one is an error naming it and the nearest known key. The
options are the formulation's typed options (:mod:`turnout.track.options`): ``Case.options``
holds them as such, made from a table (or keywords) by the same check. Input files (a vehicle
or design TOML, an Abaqus deck, the profiles) are found relative to the case file, the output
relative to the working directory.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from turnout.contact.model import NORMAL_MODELS, TANGENTIAL_MODELS, TRACTION_BOUNDS
from turnout.design.toml_io import read_utf8
from turnout.errors import InputError
from turnout.model.registry import GENERATORS
from turnout.track.options import FormulationOptions
from turnout.track.registry import FORMULATIONS, options_for
from turnout.validation import (
    require_choice,
    require_finite,
    require_positive,
    require_positive_int,
    require_time_steps,
    set_validated,
    unknown_key,
)
from turnout.vehicle.parameters import BUILT_IN_VEHICLES

ROUTE_NAMES = ("through", "diverging")
IRREGULARITY_KINDS = ("cosine-dip", "dipped-joint")


@dataclass(frozen=True)
class Irregularity:
    """An isolated vertical rail irregularity: the rail top lies ``depth_m`` lower at its middle.

    ``cosine-dip``: (depth/2)(1 − cos 2π(x − x₀)/L) over L = ``length_m`` from x₀ =
    ``position_m`` − L/2; ``dipped-joint``: a V of two straight ramps, each L/2 long, meeting at
    ``position_m`` (the joint), so the dip angle on each side is 2·depth/L [rad].
    """

    kind: str = "cosine-dip"
    position_m: float = 0.0
    length_m: float = 1.0
    depth_m: float = 1e-3
    rail: str = "both"

    def __post_init__(self) -> None:
        require_choice("irregularity.kind", self.kind, IRREGULARITY_KINDS)
        require_finite("irregularity.position_m", self.position_m)
        require_positive("irregularity.length_m", self.length_m)
        require_choice("irregularity.rail", self.rail, ("both", "left", "right"))
        if abs(require_finite("irregularity.depth_m", self.depth_m)) > 0.05:
            raise InputError("irregularity.depth_m", self.depth_m, "|depth| ≤ 0.05 m")


@dataclass(frozen=True)
class Case:
    """Everything a run needs; defaults: Manchester vehicle at 160 km/h on plain line, fe.

    >>> import turnout
    >>> case = turnout.Case(formulation="modal", options={"modal_cutoff_hz": 750})
    >>> case.options.modal_cutoff_hz, case.n_steps
    (750.0, 22500)
    >>> case.with_formulation("fe").options
    FEOptions(integrator='newmark', integrator_parameter=None)
    """

    vehicle: str = "manchester"
    vehicle_set: dict[str, Any] = field(default_factory=dict)
    model: str = "plain-line"
    model_set: dict[str, Any] = field(default_factory=lambda: {"length": 90.0})
    route: str = "through"
    formulation: str = "fe"
    # the formulation's typed options; None (its defaults) or a mapping is read into them
    options: FormulationOptions = None  # type: ignore[assignment]
    geometry: dict[str, float] = field(default_factory=dict)
    irregularities: tuple[Irregularity, ...] = ()
    speed_kmh: float = 160.0
    dt_s: float = 1e-5
    start_m: float = 35.0
    distance_m: float = 10.0
    friction: float = 0.3
    tangential: str = "fastsim"
    traction_bound: str = "parabolic"
    normal: str = "hertz"
    wheel_profile: str = ""
    rail_profile: str = ""
    rail_inclination: float = 1.0 / 40.0
    output: str = "results/run.nc"
    every: int = 10
    source: str = ""  # the case file, if any

    def __post_init__(self) -> None:
        require_choice("track.formulation", self.formulation, FORMULATIONS)
        set_validated(
            self, "options", options_for(self.formulation, self.options, "track.options.")
        )
        require_choice("track.route", self.route, ROUTE_NAMES)
        require_time_steps(
            self.distance_m, self.speed_kmh, self.dt_s,
            ("run.distance_m", "run.speed_kmh", "run.dt_s"),
        )  # fmt: skip
        require_finite("run.start_m", self.start_m)
        for key, value in self.geometry.items():  # inf is meaningful here (tangent track)
            if isinstance(value, float) and math.isnan(value):
                raise InputError(f"track.geometry.{key}", value, "a number, not NaN")
        require_positive_int("output.every", self.every)
        for name in re.findall(r"{([^{}]*)}", self.output):
            if name != "formulation":  # a typo would become a literal file name
                raise InputError(
                    "output.path", self.output,
                    f"no placeholder but {{formulation}} (found {{{name}}})",
                )  # fmt: skip
        if not 0.0 <= self.friction <= 1.0:
            raise InputError("contact.friction", self.friction, "0 ≤ μ ≤ 1")
        if not 0.0 <= self.rail_inclination <= 0.1:
            raise InputError("contact.rail_inclination", self.rail_inclination, "0 to 0.1 (1:10)")
        require_choice("contact.tangential", self.tangential, TANGENTIAL_MODELS)
        require_choice("contact.traction_bound", self.traction_bound, tuple(TRACTION_BOUNDS))
        require_choice("contact.normal", self.normal, tuple(NORMAL_MODELS))

    @property
    def speed_m_per_s(self) -> float:
        return self.speed_kmh / 3.6

    @property
    def output_path(self) -> Path:
        """The result file: ``output`` with ``{formulation}`` replaced by the formulation."""
        return Path(self.output.replace("{formulation}", self.formulation))

    @property
    def n_steps(self) -> int:
        return require_time_steps(self.distance_m, self.speed_kmh, self.dt_s)

    def with_formulation(self, formulation: str | None) -> Case:
        """The case with another formulation (its options kept only if it is the same, else
        the new one's defaults)."""
        if formulation is None or formulation == self.formulation:
            return self
        require_choice("track.formulation", formulation, FORMULATIONS)
        return replace(self, formulation=formulation, options=options_for(formulation))

    def with_options(self, **options: Any) -> Case:
        """The case with some of its formulation's options changed (checked by name and
        value: an unknown name is an error naming the nearest known one)."""
        if not options:
            return self
        return replace(self, options=self.options.with_changes(**options))

    def to_dict(self) -> dict[str, Any]:
        """The case as plain data (stored in the results' attributes)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["options"] = self.options.to_dict()
        out["irregularities"] = [vars(i) for i in self.irregularities]
        return out


_TABLES: dict[str, dict[str, str]] = {
    "vehicle": {"name": "vehicle", "set": "vehicle_set"},
    "track": {
        "model": "model",
        "set": "model_set",
        "route": "route",
        "formulation": "formulation",
        "options": "options",
        "geometry": "geometry",
        "irregularity": "irregularities",
    },
    "run": {
        "speed_kmh": "speed_kmh",
        "dt_s": "dt_s",
        "start_m": "start_m",
        "distance_m": "distance_m",
    },
    "contact": {
        "friction": "friction",
        "tangential": "tangential",
        "traction_bound": "traction_bound",
        "normal": "normal",
        "wheel_profile": "wheel_profile",
        "rail_profile": "rail_profile",
        "rail_inclination": "rail_inclination",
    },
    "output": {"path": "output", "every": "every"},
}
_GEOMETRY_KEYS = (
    "tangent_length",
    "transition_length",
    "radius",
    "cant",
    "curve_length",
    "cant_base",
)


_BUILT_IN = {"name": BUILT_IN_VEHICLES, "model": tuple(GENERATORS)}
"""Values of the input-file keys that are names, not files."""

_FIELD_TYPES = {f.name: str(f.type) for f in fields(Case)}
"""Each case field's declared type, as text (``float``, ``str``, ``dict[str, Any]``, …)."""


def _require_type(parameter: str, value: Any, declared: str) -> None:
    """A TOML value of the wrong type is an error naming it, not a traceback later: numbers
    for ``float`` and ``int`` fields (not text, not booleans), text for ``str``, a table for
    ``dict``."""
    if declared.startswith(("float", "int")):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(parameter, value, 'a number (not text: write 0.3, not "0.3")')
    elif declared.startswith("str"):
        if not isinstance(value, str):
            raise InputError(parameter, value, "text in quotes")
    elif declared.startswith("dict") and not isinstance(value, dict):
        raise InputError(parameter, value, "a table of keys, e.g. { length = 90.0 }")


def case_from_dict(data: dict[str, Any], source: str = "") -> Case:
    """A :class:`Case` from parsed TOML; unknown tables and keys name the nearest known one."""
    kwargs: dict[str, Any] = {"source": source}
    for table, content in data.items():
        if table not in _TABLES:
            raise unknown_key(table, list(_TABLES), "")
        if not isinstance(content, dict):
            raise InputError(table, content, "a table")
        for key, value in content.items():
            if key not in _TABLES[table]:
                raise unknown_key(key, list(_TABLES[table]), f"{table}.")
            _require_type(f"{table}.{key}", value, _FIELD_TYPES.get(_TABLES[table][key], ""))
            kwargs[_TABLES[table][key]] = value
    for key in kwargs.get("geometry", {}):
        if key not in _GEOMETRY_KEYS:
            raise unknown_key(key, list(_GEOMETRY_KEYS), "track.geometry.")
    raw = kwargs.get("irregularities", [])
    if isinstance(raw, dict):
        raw = [raw]
    if not isinstance(raw, list) or not all(isinstance(item, dict) for item in raw):
        raise InputError("track.irregularity", raw, "a table, or a list of tables, of keys")
    irregularities = []
    for item in raw:
        known = [f.name for f in fields(Irregularity)]
        for key in item:
            if key not in known:
                raise unknown_key(key, known, "track.irregularity.")
        irregularities.append(Irregularity(**item))
    kwargs["irregularities"] = tuple(irregularities)
    return Case(**kwargs)


_INPUT_FILES = {"vehicle": ("name",), "track": ("model",),
                "contact": ("wheel_profile", "rail_profile")}  # fmt: skip
"""The keys of a case that may name input files."""


def _resolve_inputs(data: dict[str, Any], folder: Path) -> None:
    """Input files named in a case, relative to the case file's ``folder`` (so a case runs the
    same from any working directory; absolute paths and built-in names are kept). The output
    path stays relative to the working directory: results go where the user runs."""
    for table, keys in _INPUT_FILES.items():
        content = data.get(table)
        if not isinstance(content, dict):
            continue  # not a table: named later, by case_from_dict
        for key in keys:
            value = content.get(key)
            if not isinstance(value, str) or not value or value in _BUILT_IN.get(key, ()):
                continue  # a built-in name, or a wrong type (named later)
            path = Path(value).expanduser()
            content[key] = str(path if path.is_absolute() else folder / path)


def load_case(path: str | Path) -> Case:
    """Read a case TOML file (the module docstring lists its keys).

    >>> import turnout
    >>> case = turnout.load_case("cases/plain-line-160.toml")
    >>> case.formulation, case.speed_kmh, case.distance_m
    ('fe', 160.0, 20.0)
    """
    path = Path(path)
    try:
        data = tomllib.loads(read_utf8(path, "case", "case TOML file"))
    except tomllib.TOMLDecodeError as error:
        raise InputError("case", str(path), f"valid TOML ({error})") from None
    if not data:  # would run the 22,500-step default case without a word
        raise InputError("case", str(path), "a case TOML file with at least one table ([track], …)")
    _resolve_inputs(data, path.absolute().parent)
    try:
        return case_from_dict(data, str(path))
    except InputError as error:
        raise InputError(f"{path}: {error.parameter}", error.value, error.allowed) from None

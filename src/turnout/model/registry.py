"""Models by name or file: what every ``--model`` option accepts.

``plain-line`` (the default) is the paper's track type without the turnout, ``turnout`` the
paper's common 60E1-760-1:15 model; a ``.toml`` file is a design whose ``model`` key names the
generator (``plain-line`` if absent), and a ``.inp`` file an Abaqus
input deck. Generators register here, so the CLI and case files never list them by hand.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from turnout.design.plain_line import PlainLineDesign
from turnout.design.toml_io import dataclass_from_dict, read_utf8
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model.plain_line import build_plain_line
from turnout.model.turnout import build_turnout


@dataclass(frozen=True)
class Generator:
    """A design class and the function that builds its FE model."""

    design: type
    build: Callable[[Any], FEModel]


GENERATORS: dict[str, Generator] = {
    "plain-line": Generator(PlainLineDesign, build_plain_line),
    "turnout": Generator(TurnoutDesign, build_turnout),
}


def design_from(spec: str, overrides: Mapping[str, Any] | None = None) -> tuple[str, Any]:
    """(generator name, design) for a model name or a TOML design file, with overrides."""
    data: dict[str, Any] = {}
    name = spec
    if spec.endswith(".toml"):
        path = Path(spec)
        try:
            data = tomllib.loads(read_utf8(path, "model", "TOML design file"))
        except tomllib.TOMLDecodeError as error:
            raise InputError("model", spec, f"valid TOML ({error})") from None
        name = str(data.pop("model", "plain-line"))
    if name not in GENERATORS:
        raise InputError("model", spec, "one of " + ", ".join(GENERATORS) + " or a .toml file")
    generator = GENERATORS[name]
    try:
        return name, dataclass_from_dict(generator.design, _merge(data, dict(overrides or {})))
    except InputError as error:
        if not spec.endswith(".toml"):
            raise
        raise InputError(f"{spec}: {error.parameter}", error.value, error.allowed) from None


def load_model(spec: str = "plain-line", overrides: Mapping[str, Any] | None = None) -> FEModel:
    """Build the FE model named by ``spec`` (a generator name or a design TOML file).

    ``overrides`` are design parameters; dotted keys reach nested tables
    (``rail_pad.stiffness_vertical``).

    >>> import turnout
    >>> model = turnout.load_model("plain-line", {"length": 30.0})
    >>> list(model.rail_names)
    ['left_rail', 'right_rail']
    >>> turnout.load_model("turnout").named_nodes["crossing"]   # the paper's reference node
    25000079
    """
    if spec.lower().endswith(".inp"):
        if overrides:
            raise InputError("--set", dict(overrides), "no design overrides for an Abaqus deck")
        from turnout.fe.abaqus import read_deck

        return read_deck(spec)
    name, design = design_from(spec, overrides)
    return GENERATORS[name].build(design)


def as_model(spec: str | FEModel, overrides: Mapping[str, Any] | None = None) -> FEModel:
    """``spec`` built by :func:`load_model` with ``overrides``, or ``spec`` itself where it is a
    model already built (which takes no overrides)."""
    if isinstance(spec, FEModel):
        if overrides:
            raise InputError("overrides", dict(overrides), "none for a model already built")
        return spec
    return load_model(spec, overrides)


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` with a TOML value (``length=120``, ``end_treatment="clamped"``)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise InputError("--set", text, "KEY=VALUE, e.g. length=120")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()  # a bare word is taken as a string
    return key.strip(), parsed


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for dotted, value in overrides.items():
        head, _, rest = dotted.partition(".")
        if rest:
            out[head] = _merge(dict(out.get(head, {})), {rest: value})
        else:
            out[head] = value
    return out

"""Write an :class:`~turnout.fe.model.FEModel` as a flat Abaqus/Standard input deck.

The deck is model data only (no parts, no step), in the subset :mod:`turnout.fe.abaqus.reader`
reads back to the same M, C and K:

* ``*HEADING``, ``*NODE`` (the model's node ids and coordinates);
* ``*ELEMENT, TYPE=B31`` per body (element ids: beam index + 1), ``*BEAM GENERAL SECTION,
  SECTION=GENERAL`` per (body, section, orientation) group with ``DENSITY`` = m/A,
  ``LUMPED=YES|NO``, data ``A, I11, I12, I22, J`` / n1 / ``E, G``, and ``*TRANSVERSE SHEAR
  STIFFNESS`` κGA in both directions. I11 is the second moment about n1, the section's 1-axis
  (Abaqus "Beam cross-section orientation"); turnout's I11 is about the vertical axis and the
  model's beam orientation is that axis, so n1 is written as ``beams.orientation``;
* bushings as ``CONN3D2`` elements (ids after the beams; one node for node-to-ground) with a
  ``BUSHING`` ``*CONNECTOR SECTION`` in an ``*ORIENTATION`` equal to the global axes, so that
  components 1–6 are ux…θz; one element set and ``*CONNECTOR BEHAVIOR`` per distinct
  (kind, stiffness, damping), named ``<kind>_<n>``;
* ``*NSET`` per body, node set and named node; ``*BOUNDARY`` on one node set per distinct set
  of constrained dofs;
* ``** turnout ...`` comments (see :mod:`.metadata`) for what B31 cannot express: the beam
  formulation and mass lumping, body names/kinds/codes, exact section values.

Sets use ``GENERATE`` for arithmetic runs; a set split into several runs is written as several
``*NSET``/``*ELSET`` blocks of the same name, which Abaqus merges.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from turnout._version import __version__
from turnout.atomic import atomic_output
from turnout.design.sections import BeamSection
from turnout.errors import InputError
from turnout.fe.abaqus.metadata import record
from turnout.fe.model import GROUND, Body, FEModel

MAX_PER_LINE = 16  # Abaqus reads at most 16 entries per set data line
MAX_LABEL = 80  # Abaqus label length limit
GLOBAL_AXES = "GLOBAL_AXES"


def write_deck(model: FEModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` (an Abaqus ``.inp``) and return the path.

    The deck is written to a temporary file in the same folder and renamed over ``path``
    only when complete, so a failure never leaves a partial deck behind.
    """
    target = Path(path)
    with (
        atomic_output(target) as temporary,
        temporary.open("w", encoding="utf-8", newline="\n") as out,
    ):
        for line in deck_lines(model):
            out.write(line + "\n")
    return target


def deck_lines(model: FEModel) -> Iterator[str]:
    """The lines of the deck of ``model``, without line ends."""
    names = _Names()
    ids = model.node_ids
    yield from _header(model)
    yield "*HEADING"
    yield model.name or "turnout model"
    yield "**"
    yield "** Nodes: id = body code x 10^6 + running index along the body [m]"
    yield "*NODE"
    for node_id, (x, y, z) in zip(ids, model.coords, strict=True):
        yield f"{int(node_id)}, {_num(x)}, {_num(y)}, {_num(z)}"
    yield from _beam_lines(model, names)
    yield from _bushing_lines(model, names)
    yield from _set_lines(model, names)
    yield from _boundary_lines(model, names)


def _header(model: FEModel) -> Iterator[str]:
    yield f"** Abaqus/Standard input deck written by turnout {__version__}"
    yield f"** Model {model.name!r}: a linear railway track FE model. Rails and sleepers are B31"
    yield "** beams (*BEAM GENERAL SECTION; I11 is about n1, the model's vertical axis), rail pads"
    yield "** and ballast are CONN3D2 BUSHING connectors with linear elasticity and viscous"
    yield "** damping in global axes (components 1-6 = ux, uy, uz, rx, ry, rz)."
    yield "** SI units (N, m, s, kg); x along the track, y lateral, z vertical positive downwards."
    yield "** Model data only: add a *STEP (e.g. *FREQUENCY) to run it in Abaqus."
    yield "** Lines starting '** turnout' carry what the keywords cannot (read by turnout)."
    yield record(
        "",
        element_formulation=model.element_formulation,
        lumped_mass=bool(model.lumped_mass),
    )
    for index, kind in enumerate(model.bushing_kinds):
        yield record("bushing kind", name=kind, index=index)


def _body_of_elements(model: FEModel) -> list[str | None]:
    owner: list[str | None] = [None] * len(model.beams)
    for body in model.bodies.values():
        for element in body.elements:
            if owner[int(element)] is not None:
                raise InputError(
                    "model.bodies",
                    body.name,
                    f"beam {int(element)} already belongs to body {owner[int(element)]!r}; "
                    "an Abaqus deck needs each beam in one body",
                )
            owner[int(element)] = body.name
    return owner


def _beam_lines(model: FEModel, names: _Names) -> Iterator[str]:
    owner = _body_of_elements(model)
    ids = model.node_ids
    conn = model.beams.connectivity
    groups: list[tuple[str, list[int], bool]] = []
    yield "**"
    yield "** Beam elements: one element set per body (element id = beam index + 1)"
    bodies: list[tuple[str, list[int], Body | None]] = [
        (body.name, [int(e) for e in body.elements], body) for body in model.bodies.values()
    ]
    loose = [index for index, name in enumerate(owner) if name is None]
    if loose:
        bodies.append(("beams", loose, None))
    for name, elements, body in bodies:
        elset = names.elset(name) if elements else None
        if body is not None:
            nset = names.nset(name, tuple(int(ids[r]) for r in body.nodes))
            yield record(
                "body", name=body.name, kind=body.kind, code=int(body.code), elset=elset, nset=nset
            )
        if elset is None:
            continue
        yield f"*ELEMENT, TYPE=B31, ELSET={elset}"
        for e in elements:
            yield f"{e + 1}, {int(ids[conn[e, 0]])}, {int(ids[conn[e, 1]])}"
        groups.extend(_section_groups(model, elset, elements, names))
    yield from _section_lines(model, groups)


def _section_groups(
    model: FEModel, elset: str, elements: list[int], names: _Names
) -> list[tuple[str, list[int], bool]]:
    """(element set, beams, whether the set still needs writing) per section assignment."""
    # Abaqus assigns sections per element set: one set per (section, n1) within a body
    by_key: dict[tuple[int, tuple[float, ...]], list[int]] = {}
    for e in elements:
        key = (int(model.beams.section[e]), tuple(float(v) for v in model.beams.orientation[e]))
        by_key.setdefault(key, []).append(e)
    if len(by_key) == 1:
        return [(elset, elements, False)]
    return [
        (names.elset(f"{elset}_sec{number}"), members, True)
        for number, members in enumerate(by_key.values(), start=1)
    ]


def _section_lines(model: FEModel, groups: list[tuple[str, list[int], bool]]) -> Iterator[str]:
    lumped = "YES" if model.lumped_mass else "NO"
    yield "**"
    yield "** Beam sections: A, I11, I12, I22, J / n1 / E, G; transverse shear k = kappa G A"
    for elset, members, needs_set in groups:
        first = members[0]
        index = int(model.beams.section[first])
        section = model.sections[index]
        if needs_set:
            yield from _set_blocks("ELSET", elset, [m + 1 for m in members])
        yield record(
            "section",
            elset=elset,
            name=section.name,
            index=index,
            mass_per_length=section.mass_per_length,
            poissons_ratio=section.poissons_ratio,
            shear_factor=section.shear_factor,
        )
        yield from _general_section(section, elset, model.beams.orientation[first], lumped)


def _general_section(
    section: BeamSection, elset: str, n1: np.ndarray, lumped: str
) -> Iterator[str]:
    g = section.shear_modulus
    shear = section.shear_factor * g * section.area
    yield (
        f"*BEAM GENERAL SECTION, ELSET={elset}, SECTION=GENERAL, "
        f"DENSITY={_num(section.density)}, LUMPED={lumped}"
    )
    yield ", ".join(
        _num(v)
        for v in (
            section.area,
            section.second_moment_vertical_axis,
            0.0,
            section.second_moment_horizontal_axis,
            section.torsion_constant,
        )
    )
    yield ", ".join(_num(v) for v in n1)
    yield f"{_num(section.youngs_modulus)}, {_num(g)}"
    yield "*TRANSVERSE SHEAR STIFFNESS"
    yield f"{_num(shear)}, {_num(shear)}"


def _bushing_lines(model: FEModel, names: _Names) -> Iterator[str]:
    bushings = model.bushings
    if len(bushings) == 0:
        return
    groups: dict[tuple[int, tuple[float, ...], tuple[float, ...]], list[int]] = {}
    for i in range(len(bushings)):
        key = (
            int(bushings.kind[i]),
            tuple(float(v) for v in bushings.stiffness[i]),
            tuple(float(v) for v in bushings.damping[i]),
        )
        groups.setdefault(key, []).append(i)
    ids = model.node_ids
    first_id = len(model.beams) + 1
    counts: dict[int, int] = {}
    yield "**"
    yield "** Bushings: CONN3D2 connectors (one node: to ground), one set per distinct property"
    yield f"*ORIENTATION, NAME={GLOBAL_AXES}"
    yield "1.0, 0.0, 0.0, 0.0, 1.0, 0.0"
    for (kind, stiffness, damping), members in groups.items():
        counts[kind] = counts.get(kind, 0) + 1
        kind_name = model.bushing_kinds[kind]
        elset = names.elset(f"{kind_name}_{counts[kind]}")
        yield record("bushings", elset=elset, kind=kind_name)
        yield f"*ELEMENT, TYPE=CONN3D2, ELSET={elset}"
        for i in members:
            nodes = [int(ids[r]) for r in bushings.nodes[i] if r != GROUND]
            yield ", ".join(str(v) for v in [first_id + i, *nodes])
        yield f"*CONNECTOR SECTION, ELSET={elset}, BEHAVIOR={elset}"
        yield "BUSHING,"
        yield GLOBAL_AXES
        yield f"*CONNECTOR BEHAVIOR, NAME={elset}"
        for keyword, values in (("ELASTICITY", stiffness), ("DAMPING", damping)):
            for component, value in enumerate(values, start=1):
                if value != 0.0:
                    yield f"*CONNECTOR {keyword}, COMPONENT={component}"
                    yield f"{_num(value)},"


def _set_lines(model: FEModel, names: _Names) -> Iterator[str]:
    ids = model.node_ids
    yield "**"
    yield "** Node sets: bodies, the model's node sets and named nodes"
    yield from _flush_nsets(names)
    for name, rows in model.node_sets.items():
        labels = tuple(int(ids[r]) for r in rows)
        nset = names.nset(name, labels)
        yield record("node set", name=name, nset=nset)
        yield from _flush_nsets(names)
    for name, node_id in model.named_nodes.items():
        nset = names.nset(name, (int(node_id),))
        yield record("named node", name=name, nset=nset)
        yield from _flush_nsets(names)


def _flush_nsets(names: _Names) -> Iterator[str]:
    for _, nset, labels in names.pending_nsets():
        yield from _set_blocks("NSET", nset, labels)


def _boundary_lines(model: FEModel, names: _Names) -> Iterator[str]:
    groups: dict[tuple[int, ...], list[int]] = {}
    for row in range(model.n_nodes):
        fixed = tuple(int(d) + 1 for d in np.flatnonzero(~model.active[row]))
        if fixed:
            groups.setdefault(fixed, []).append(int(model.node_ids[row]))
    if not groups:
        return
    yield "**"
    yield "** Constrained dofs (1-6 = ux, uy, uz, rx, ry, rz), one node set per dof pattern"
    sets = []
    for dofs, labels in groups.items():
        nset = names.nset("fixed_" + "_".join(map(str, dofs)), tuple(labels))
        sets.append((nset, dofs))
        yield from _flush_nsets(names)
    yield "*BOUNDARY"
    for nset, dofs in sets:
        for first, last in _ranges(dofs):
            yield f"{nset}, {first}, {last}"


def _ranges(values: Sequence[int]) -> list[tuple[int, int]]:
    """Consecutive runs of sorted integers as (first, last)."""
    runs: list[tuple[int, int]] = []
    for value in values:
        if runs and value == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], value)
        else:
            runs.append((value, value))
    return runs


def _set_blocks(kind: str, name: str, labels: Sequence[int]) -> Iterator[str]:
    """``*NSET``/``*ELSET`` blocks of ``labels`` in order: GENERATE for runs of 3 or more."""
    if len(labels) == 0:
        yield f"*{kind}, {kind}={name}"
        return
    for block in _blocks(labels):
        if isinstance(block, tuple):
            yield f"*{kind}, {kind}={name}, GENERATE"
            yield ", ".join(map(str, block))
        else:
            yield f"*{kind}, {kind}={name}"
            for start in range(0, len(block), MAX_PER_LINE):
                yield ", ".join(map(str, block[start : start + MAX_PER_LINE]))


def _blocks(labels: Sequence[int]) -> Iterator[tuple[int, int, int] | list[int]]:
    loose: list[int] = []
    i, n = 0, len(labels)
    while i < n:
        j = i + 1
        if j < n and labels[j] > labels[i]:
            step = labels[j] - labels[i]
            while j + 1 < n and labels[j + 1] - labels[j] == step:
                j += 1
            if j - i + 1 >= 3:
                if loose:
                    yield loose
                    loose = []
                yield (labels[i], labels[j], step)
                i = j + 1
                continue
        loose.append(labels[i])
        i += 1
    if loose:
        yield loose


def _num(value: float) -> str:
    # repr is the shortest text that reads back to the same double: the round trip is exact
    return repr(float(value))


class _Names:
    """Unique Abaqus labels per namespace; node sets queued for writing once each."""

    def __init__(self) -> None:
        self._elsets: dict[str, str] = {}
        self._nsets: dict[str, tuple[str, tuple[int, ...]]] = {}
        self._pending: list[tuple[str, str, tuple[int, ...]]] = []

    def elset(self, wanted: str) -> str:
        name = _unique(_label(wanted), self._elsets)
        self._elsets[name.upper()] = name
        return name

    def nset(self, wanted: str, labels: tuple[int, ...]) -> str:
        """A set name for ``labels``: an existing set of that name and content is reused."""
        base = _label(wanted)
        known = self._nsets.get(base.upper())
        if known is not None and known[1] == labels:
            return known[0]
        name = _unique(base, self._nsets)
        self._nsets[name.upper()] = (name, labels)
        self._pending.append((wanted, name, labels))
        return name

    def pending_nsets(self) -> Iterable[tuple[str, str, tuple[int, ...]]]:
        pending, self._pending = self._pending, []
        return pending


def _label(wanted: str) -> str:
    # Abaqus labels start with a letter and hold letters, digits and underscores unquoted
    text = re.sub(r"[^A-Za-z0-9_]", "_", wanted) or "set"
    if not text[0].isalpha():
        text = "S_" + text
    return text[:MAX_LABEL]


def _unique(base: str, used: Mapping[str, object]) -> str:
    if base.upper() not in used:
        return base
    number = 2
    while True:
        suffix = f"_{number}"
        name = base[: MAX_LABEL - len(suffix)] + suffix
        if name.upper() not in used:
            return name
        number += 1

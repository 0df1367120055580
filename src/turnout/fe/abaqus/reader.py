"""Read an Abaqus input deck into an :class:`~turnout.fe.model.FEModel`.

Reads decks written by turnout, by Abaqus/CAE (parts, one instance) and by scripts such as the
reference paper's Matlab generator; see :mod:`turnout.fe.abaqus` for the keyword subset. The
deck's model is rebuilt so that :func:`turnout.fe.assembly.assemble` gives its M, C and K:

* beams (B31, B31H; B33, B33H) with ``*BEAM GENERAL SECTION, SECTION=GENERAL`` become
  :class:`~turnout.design.sections.BeamSection` s: E from the deck, ν = E/(2G) − 1,
  κ = K_ts/(G A) from ``*TRANSVERSE SHEAR STIFFNESS`` (else Abaqus' default 1), m = ρA, J;
  I11 (about n1) is the second moment about the vertical axis, n1 the beam orientation;
* CONN3D2 connectors (BUSHING, or CARTESIAN with ROTATION/CARDAN, in an orientation whose axes
  keep the properties diagonal in global axes) and SPRING1/2 + DASHPOT1/2 (merged per node pair
  into one Kelvin bushing) become :class:`~turnout.fe.model.Bushings`; the bushing kind is the
  element set's name without a trailing ``_<n>``;
* dofs are active where Abaqus would create them (every dof of a beam or connector node, the
  spring's dof of a spring node) and not fixed by ``*BOUNDARY``.

Labels are kept: node ids are the deck's node labels. turnout's own ``** turnout`` comments
(:mod:`.metadata`) restore the formulation, mass lumping, bodies, sets and exact section values.
"""

from __future__ import annotations

import logging
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, TypeVar

import numpy as np

from turnout.design.sections import BeamSection
from turnout.errors import InputError
from turnout.fe.abaqus.bodies import infer_bodies
from turnout.fe.abaqus.metadata import Record, as_bool, parse_records
from turnout.fe.abaqus.parser import BEAM_TYPES, SPRING_TYPES, DeckParser
from turnout.fe.abaqus.raw import (
    ROOT,
    IgnoredKeyword,
    NamedSet,
    RawBeamSection,
    RawElement,
    Ref,
    Scope,
)
from turnout.fe.abaqus.syntax import (
    Where,
    is_label,
    label_number,
    normalise_name,
    read_keywords,
)
from turnout.fe.abaqus.values import connector_values, spring_dof
from turnout.fe.assembly import BeamOverflowError, beam_matrices
from turnout.fe.elements.beam import BEAM_FORMULATIONS, too_short
from turnout.fe.model import GROUND, BeamElements, Body, Bushings, FEModel

logger = logging.getLogger(__name__)


class _Bushing(NamedTuple):
    order: tuple[int, int]  # (scope rank, label) of its first element: keeps the deck's order
    first: int
    second: int
    stiffness: np.ndarray
    damping: np.ndarray
    kind: str


ABAQUS_DEFAULT_N1 = (0.0, 0.0, -1.0)  # n1 of a beam in space when the section gives none


@dataclass(frozen=True)
class DeckReport:
    """A read deck: the model, the keywords skipped and notes on what was assumed."""

    model: FEModel
    ignored: tuple[IgnoredKeyword, ...]
    notes: tuple[str, ...]


def read_deck(
    path: str | Path,
    *,
    element_formulation: str | None = None,
    lumped_mass: bool | None = None,
) -> FEModel:
    """The FE model of the Abaqus deck at ``path``.

    ``element_formulation`` (``b31``, ``timoshenko``, ``euler``) and ``lumped_mass`` override
    what the deck says: turnout's comment if present, else ``b31`` (``euler`` for B33 only)
    and the sections' ``LUMPED`` (Abaqus' default ``YES``). Malformed or unsupported input is
    a :class:`~turnout.errors.DeckError` naming the file and line; skipped keywords are logged.
    """
    report = read_deck_report(
        path, element_formulation=element_formulation, lumped_mass=lumped_mass
    )
    if report.ignored:
        counts = Counter(item.keyword for item in report.ignored)
        listing = ", ".join(f"*{name} ({n})" for name, n in counts.items())
        logger.info("%s: ignored keywords that do not change M, C, K: %s", path, listing)
    for note in report.notes:
        logger.info("%s: %s", path, note)
    return report.model


def read_deck_report(
    path: str | Path,
    *,
    element_formulation: str | None = None,
    lumped_mass: bool | None = None,
) -> DeckReport:
    """Like :func:`read_deck`, also returning the ignored keywords and notes."""
    if element_formulation is not None and element_formulation not in BEAM_FORMULATIONS:
        raise InputError(
            "element_formulation", element_formulation, "one of " + ", ".join(BEAM_FORMULATIONS)
        )
    if lumped_mass is not None and not isinstance(lumped_mass, bool):
        raise InputError("lumped_mass", lumped_mass, "True, False or None")
    deck = Path(path)
    keywords, comments = read_keywords(deck)
    parser = DeckParser(Where(deck, 0))
    for keyword in keywords:
        parser.feed(keyword)
    resolver = _Resolver(deck, parser, parse_records(comments))
    model = resolver.model(element_formulation, lumped_mass)
    return DeckReport(model, tuple(parser.ignored), tuple(resolver.notes))


def bushing_kind(elset: str) -> str:
    """Kind of the bushings of an element set: its name, lower case, without ``_<n>``."""
    return re.sub(r"_\d+$", "", elset).lower()


class _Resolver:
    """Resolves the parsed tables' references into the arrays of an FEModel."""

    def __init__(self, deck: Path, parser: DeckParser, records: list[Record]) -> None:
        self.deck, self.p = deck, parser
        self.notes: list[str] = []
        self.records = records
        self.scopes = self._scopes()
        self.scope_rank = {scope.name: rank for rank, scope in enumerate(self.scopes)}
        self._nodes()
        self._elements()

    def _meta(self, kind: str, key: str = "elset") -> dict[str, Record]:
        return {normalise_name(r.require(key)): r for r in self.records if r.kind == kind}

    # ------------------------------------------------------------------ scopes and labels
    def _scopes(self) -> list[Scope]:
        if not self.p.parts:
            return [self.p.root]
        if self.p.instance is None:
            part = next(iter(self.p.parts.values()))
            raise part.where.error(f"part {part.name} is never instanced (no *INSTANCE)")
        used = self.p.parts[self.p.instance[1]]
        for name in self.p.parts:
            if name != used.name:
                self.notes.append(f"part {name} has no instance and is not part of the model")
        return [used, self.p.root]

    def _scope(self, name: str) -> Scope:
        return self.p.root if name == ROOT else self.p.parts[name]

    def _nodes(self) -> None:
        entries = sorted(
            (node.order, scope.name, label, node)
            for scope in self.scopes
            for label, node in scope.nodes.items()
        )
        self.row: dict[Ref, int] = {}
        owner: dict[int, str] = {}
        ids: list[int] = []
        coords: list[tuple[float, float, float]] = []
        for _, scope, label, node in entries:
            if label in owner:
                raise node.where.error(f"node label {label} is used in the part and the assembly")
            owner[label] = scope
            self.row[(scope, label)] = len(ids)
            ids.append(label)
            coords.append(node.coords)
        self.node_ids = np.array(ids, dtype=np.int64)
        self.coords = np.array(coords, dtype=float).reshape(-1, 3)

    def _node_row(self, ref: Ref, where: Where, owner: str) -> int:
        row = self.row.get(ref)
        if row is None:
            raise where.error(f"{owner} references node {ref[1]}, which is not defined")
        return row

    def _elements(self) -> None:
        self.elements = sorted(
            ((self.scope_rank[scope.name], label), (scope.name, label), element)
            for scope in self.scopes
            for label, element in scope.elements.items()
        )
        self.element_of = {ref: element for _, ref, element in self.elements}
        self.order_of = {ref: key for key, ref, _ in self.elements}

    def _set(self, scope_name: str, table: str, name: str, where: Where, what: str) -> NamedSet:
        scope = self._scope(scope_name)
        if "." in name and scope_name == ROOT and self.p.instance is not None:
            inst, _, rest = name.rpartition(".")
            if normalise_name(inst) == self.p.instance[0]:
                scope, name = self.p.parts[self.p.instance[1]], rest
        found = getattr(scope, table).get(normalise_name(name))
        if found is None:
            raise where.error(f"{what} assigned to unknown {table[:-1].upper()} {name!r}")
        return found

    # ------------------------------------------------------------------ beams
    def _beams(self) -> None:
        beams = [(ref, el) for _, ref, el in self.elements if el.type in BEAM_TYPES]
        self.beam_list = beams
        self.beam_index = {ref: i for i, (ref, _) in enumerate(beams)}
        self.beam_types = {el.type for _, el in beams}
        self.connectivity = np.array(
            [
                [self._node_row(n, el.where, f"element {ref[1]}") for n in el.nodes if n]
                for ref, el in beams
            ],
            dtype=np.int64,
        ).reshape(-1, 2)
        section_of = np.full(len(beams), -1, dtype=np.int64)
        orientation = np.zeros((len(beams), 3))
        table: dict[BeamSection, int] = {}
        rank: dict[BeamSection, tuple[float, int]] = {}
        meta = self._meta("section")
        self.lumped_flags: list[tuple[bool, Where]] = []
        for raw in self.p.beam_sections:
            if raw.scope not in self.scope_rank:
                continue
            members = self._set(raw.scope, "elsets", raw.elset, raw.where, "section").members
            record = meta.get(normalise_name(raw.elset))
            section = self._section(raw, record)
            index = table.setdefault(section, len(table))
            position = _float(record, "index") if record and "index" in record.fields else 1e300
            rank.setdefault(section, (position, index))
            self.lumped_flags.append((raw.lumped, raw.where))
            for ref, where in members:
                i = self.beam_index.get(ref)
                if i is None:
                    problem = "is not a beam" if ref in self.element_of else "is not defined"
                    raise where.error(f"element {ref[1]} of set {raw.elset!r} {problem}")
                if section_of[i] >= 0:
                    raise raw.where.error(f"element {ref[1]} has a beam section already")
                section_of[i] = index
                orientation[i] = raw.n1 if raw.n1 is not None else ABAQUS_DEFAULT_N1
        for (ref, element), given in zip(beams, section_of, strict=True):
            if given < 0:
                raise element.where.error(f"beam element {ref[1]} has no *BEAM GENERAL SECTION")
            if element.orientation_node is not None:
                row = self._node_row(element.orientation_node, element.where, f"element {ref[1]}")
                orientation[self.beam_index[ref]] = (
                    self.coords[row] - self.coords[self.connectivity[self.beam_index[ref], 0]]
                )
        self._check_axes(beams, orientation)
        ordered = sorted(table, key=lambda s: rank[s])
        remap = np.array([ordered.index(s) for s in table], dtype=np.int64)
        self.sections = tuple(ordered)
        self.beams = BeamElements(
            connectivity=self.connectivity,
            section=remap[section_of] if len(beams) else section_of,
            orientation=orientation,
        )

    def _check_axes(self, beams: list[tuple[Ref, RawElement]], orientation: np.ndarray) -> None:
        # found here, a degenerate beam is reported on its deck line, not later in assembly
        if not beams:
            return
        with np.errstate(over="ignore", invalid="ignore"):  # coordinates of 1e200: inf
            axis = self.coords[self.connectivity[:, 1]] - self.coords[self.connectivity[:, 0]]
            length = np.linalg.norm(axis, axis=1)
            normal = np.linalg.norm(np.cross(axis, orientation), axis=1)
            scale = np.linalg.norm(orientation, axis=1) * length
        short = too_short(
            self.coords[self.connectivity[:, 0]], self.coords[self.connectivity[:, 1]]
        )
        bad = short | ~np.isfinite(length) | ~(normal > 1e-8 * scale)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            ref, element = beams[first]
            problem = (
                "has zero length" if short[first]
                else "is longer than floating point holds" if not np.isfinite(length[first])
                else "is parallel to its n1"
            )  # fmt: skip
            raise element.where.error(f"beam element {ref[1]} {problem}")

    def _section(self, raw: RawBeamSection, record: Record | None) -> BeamSection:
        youngs, shear, density = raw.youngs_modulus, raw.shear_modulus, raw.density
        nu: float | None = None
        if raw.material:
            material = self.p.materials.get(normalise_name(raw.material))
            if material is None:
                raise raw.where.error(f"section uses unknown material {raw.material!r}")
            if youngs is None and material.youngs_modulus is not None:
                youngs, nu = material.youngs_modulus, material.poissons_ratio or 0.0
                if not -1.0 < nu < 0.5:
                    raise material.where.error(f"Poisson's ratio {nu:g} outside -1 < ν < 0.5")
                shear = youngs / (2.0 * (1.0 + nu))
            if density is None:
                density = material.density
        if not raw.area > 0.0:
            raise raw.where.error(f"the section needs an area A > 0, found {raw.area:g}")
        if youngs is None or shear is None or not (youngs > 0.0 and shear > 0.0):
            raise raw.where.error("the section needs E and G > 0")
        if density is None:
            raise raw.where.error("the section needs DENSITY= (its beams would have no mass)")
        if nu is None:
            nu = youngs / (2.0 * shear) - 1.0
        mass = density * raw.area
        kappa = 1.0 if raw.transverse_shear is None else raw.transverse_shear / (shear * raw.area)
        name = raw.elset
        if record is not None:
            # the deck's derived values (ρ = m/A, G) lose the last bit; turnout's comment has
            # the exact ones, used where they agree, i.e. where nobody edited the deck
            name = record.fields.get("name", name)
            mass = _exact(record, "mass_per_length", mass)
            nu = _exact(record, "poissons_ratio", nu)
            kappa = _exact(record, "shear_factor", kappa)
        try:
            return BeamSection(
                name=name,
                mass_per_length=mass,
                area=raw.area,
                second_moment_vertical_axis=raw.i11,
                second_moment_horizontal_axis=raw.i22,
                torsion_constant=raw.torsion,
                youngs_modulus=youngs,
                poissons_ratio=nu,
                shear_factor=kappa,
            )
        except InputError as error:
            raise raw.where.error(f"section on {raw.elset!r}: {error}") from None

    # ------------------------------------------------------------------ bushings
    def _bushings(self) -> None:
        found: list[_Bushing] = []
        meta = self._meta("bushings")
        assigned: set[Ref] = set()
        for raw in self.p.connector_sections:
            if raw.scope not in self.scope_rank:
                continue
            members = self._set(raw.scope, "elsets", raw.elset, raw.where, "connector section")
            stiffness, damping = connector_values(raw, self.p, self.notes)
            record = meta.get(normalise_name(raw.elset))
            kind = record.require("kind") if record else bushing_kind(raw.elset)
            for ref, where in members.members:
                element = self.element_of.get(ref)
                if element is None or element.type != "CONN3D2":
                    problem = "is not defined" if element is None else "is not a CONN3D2"
                    raise where.error(f"element {ref[1]} of set {raw.elset!r} {problem}")
                if ref in assigned:
                    raise raw.where.error(f"connector {ref[1]} has a connector section already")
                assigned.add(ref)
                rows = self._rows_of(ref, element)
                second = rows[1] if len(rows) > 1 else GROUND
                found.append(
                    _Bushing(self.order_of[ref], rows[0], second, stiffness, damping, kind)
                )
        for _, ref, element in self.elements:
            if element.type == "CONN3D2" and ref not in assigned:
                raise element.where.error(f"connector {ref[1]} has no *CONNECTOR SECTION")
        found.extend(self._springs())
        found.sort(key=lambda bushing: bushing.order)
        declared = sorted(
            (r for r in self.records if r.kind == "bushing kind"),
            key=lambda r: _float(r, "index") if "index" in r.fields else 0.0,
        )
        kinds = [r.require("name") for r in declared]
        kinds += [k for k in dict.fromkeys(b.kind for b in found) if k not in kinds]
        self.bushing_kinds = tuple(kinds)
        self.bushings = Bushings(
            nodes=np.array([[b.first, b.second] for b in found], dtype=np.int64).reshape(-1, 2),
            stiffness=np.array([b.stiffness for b in found], dtype=float).reshape(-1, 6),
            damping=np.array([b.damping for b in found], dtype=float).reshape(-1, 6),
            kind=np.array([kinds.index(b.kind) for b in found], dtype=np.int64),
        )

    def _rows_of(self, ref: Ref, element: RawElement) -> list[int]:
        return [self._node_row(n, element.where, f"element {ref[1]}") for n in element.nodes if n]

    def _springs(self) -> list[_Bushing]:
        # springs and dashpots on the same node pair (and dof) are one Kelvin bushing
        merged: dict[tuple[int, int], _Bushing] = {}
        assigned: set[Ref] = set()
        for raw in self.p.springs:
            if raw.scope not in self.scope_rank:
                continue
            what = f"*{raw.family.upper()}"
            if not np.isfinite(raw.value) or raw.value < 0.0:  # unstable, not softer
                raise raw.where.error(f"{what} value must be finite and >= 0, found {raw.value:g}")
            members = self._set(raw.scope, "elsets", raw.elset, raw.where, what)
            for ref, where in members.members:
                element = self.element_of.get(ref)
                family = SPRING_TYPES.get(element.type) if element else None
                if element is None or family is None or family[0] != raw.family:
                    problem = "is not defined" if element is None else f"is not a {raw.family}"
                    raise where.error(f"element {ref[1]} of set {raw.elset!r} {problem}")
                if ref in assigned:
                    raise raw.where.error(f"element {ref[1]} has a {raw.family} property already")
                assigned.add(ref)
                dof = spring_dof(raw, family[1], self.p)
                rows = self._rows_of(ref, element)
                pair = (min(rows), max(rows)) if len(rows) == 2 else (rows[0], GROUND)
                if pair[0] == pair[1]:
                    raise element.where.error(f"{element.type} {ref[1]} joins a node to itself")
                entry = merged.get(pair)
                if entry is None:
                    zero = np.zeros(6)
                    entry = _Bushing(
                        self.order_of[ref], *pair, zero, zero.copy(), bushing_kind(raw.elset)
                    )
                entry = entry._replace(order=min(entry.order, self.order_of[ref]))
                (entry.stiffness if raw.family == "spring" else entry.damping)[dof] += raw.value
                merged[pair] = entry
                self.spring_dofs.extend((row, dof) for row in pair if row != GROUND)
        for _, ref, element in self.elements:
            if element.type in SPRING_TYPES and ref not in assigned:
                raise element.where.error(f"{element.type} {ref[1]} has no *SPRING or *DASHPOT")
        return list(merged.values())

    # ------------------------------------------------------------------ dofs, bodies, sets
    def _active(self) -> np.ndarray:
        # Abaqus creates the dofs its elements use: all six at beam and connector nodes, the
        # spring's dof at a spring node; a node of no element has none
        active = np.zeros((self.node_ids.shape[0], 6), dtype=bool)
        active[self.connectivity.ravel()] = True
        for _, _, element in self.elements:
            if element.type == "CONN3D2":
                for node in element.nodes:
                    if node is not None:
                        active[self.row[node]] = True
        for row, dof in self.spring_dofs:
            active[row, dof] = True
        self.created = active.copy()
        for raw in self.p.boundaries:
            if raw.scope in self.scope_rank:
                for row in self._target_rows(raw.scope, raw.target, raw.where):
                    active[row, raw.first - 1 : raw.last] = False
        return active

    def _require_supports(self, active: np.ndarray) -> None:
        # without a fixed dof or a spring to ground K is singular in every direction: a static
        # solve would report a stiffness of roundoff (4e-8 N/m), not an error
        grounded = self.bushings.nodes[:, 1] == GROUND
        if np.any(self.bushings.stiffness[grounded] > 0.0):
            return
        if np.any(self.created & ~active):
            return
        raise Where(self.deck, 0).error(
            "the model has no supports: no *BOUNDARY fixes a dof of its elements and no "
            "connector or spring to ground has a stiffness, so its stiffness matrix is singular"
        )

    def _target_rows(self, scope_name: str, target: str, where: Where) -> list[int]:
        scope, text = scope_name, target
        if "." in text and scope_name == ROOT and self.p.instance is not None:
            inst, _, rest = text.rpartition(".")
            if normalise_name(inst) == self.p.instance[0]:
                scope, text = self.p.instance[1], rest
        if is_label(text):
            return [self._node_row((scope, label_number(text, where, "node")), where, "*BOUNDARY")]
        nset = self._set(scope, "nsets", text, where, "*BOUNDARY")
        return [self._node_row(ref, w, f"node set {nset.name!r}") for ref, w in nset.members]

    def _set_rows(self, name: str, where: Where, table: str = "nsets") -> list[int]:
        for scope in self.scopes:
            found = getattr(scope, table).get(normalise_name(name))
            if found is not None:
                if table == "elsets":
                    return [
                        self.beam_index[ref] for ref, _ in found.members if ref in self.beam_index
                    ]
                return [self._node_row(ref, w, f"set {found.name!r}") for ref, w in found.members]
        raise where.error(f"turnout comment names unknown {table[:-1].upper()} {name!r}")

    def _bodies(self) -> dict[str, Body]:
        records = [r for r in self.records if r.kind == "body"]
        if not records:
            elsets: dict[frozenset[int], str] = {}
            for scope in self.scopes:
                for named in scope.elsets.values():
                    indices = [self.beam_index.get(ref) for ref, _ in named.members]
                    if indices and None not in indices:
                        elsets.setdefault(
                            frozenset(i for i in indices if i is not None), named.name
                        )
            return infer_bodies(self.node_ids, self.coords, self.connectivity, elsets)
        bodies = {}
        for r in records:
            name = r.require("name")
            elset, nset = r.fields.get("elset"), r.fields.get("nset")
            bodies[name] = Body(
                name=name,
                kind=r.require("kind"),
                code=_int(r, "code"),
                nodes=np.array(self._set_rows(nset, r.where) if nset else [], dtype=np.int64),
                elements=np.array(
                    self._set_rows(elset, r.where, "elsets") if elset else [], dtype=np.int64
                ),
            )
        return bodies

    def _node_sets(self, turnout_deck: bool) -> tuple[dict[str, np.ndarray], dict[str, int]]:
        if turnout_deck:
            sets = {
                r.require("name"): np.array(
                    self._set_rows(r.require("nset"), r.where), dtype=np.int64
                )
                for r in self.records
                if r.kind == "node set"
            }
            named = {}
            for r in (r for r in self.records if r.kind == "named node"):
                rows = self._set_rows(r.require("nset"), r.where)
                if len(rows) != 1:
                    raise r.where.error(f"named node {r.require('name')!r} is not a single node")
                named[r.require("name")] = int(self.node_ids[rows[0]])
            return sets, named
        sets, named = {}, {}
        for scope in self.scopes:
            for nset in scope.nsets.values():
                rows = [
                    self._node_row(ref, w, f"node set {nset.name!r}") for ref, w in nset.members
                ]
                if len(rows) == 1:
                    named[nset.name] = int(self.node_ids[rows[0]])
                else:
                    sets[nset.name] = np.array(rows, dtype=np.int64)
        return sets, named

    # ------------------------------------------------------------------ the model
    def model(self, element_formulation: str | None, lumped_mass: bool | None) -> FEModel:
        self.spring_dofs: list[tuple[int, int]] = []
        if not self.elements:
            what = "no *ELEMENT" if len(self.node_ids) else "no *NODE and no *ELEMENT"
            raise Where(self.deck, 0).error(
                f"the deck defines no model: {what} (beams, connectors or springs)"
            )
        self._beams()
        self._bushings()
        active = self._active()
        self._require_supports(active)
        head = next((r for r in self.records if r.kind == ""), None)
        formulation = element_formulation or self._formulation(head)
        lumped = lumped_mass if lumped_mass is not None else self._lumped(head)
        node_sets, named_nodes = self._node_sets(head is not None)
        heading = self.p.heading[0].strip() if self.p.heading else ""
        model = FEModel(
            name=heading or self.deck.stem,
            node_ids=self.node_ids,
            coords=self.coords,
            active=active,
            beams=self.beams,
            sections=self.sections,
            bushings=self.bushings,
            bushing_kinds=self.bushing_kinds,
            bodies=self._bodies(),
            element_formulation=formulation,
            lumped_mass=lumped,
            node_sets=node_sets,
            named_nodes=named_nodes,
        )
        try:
            beam_matrices(model)  # found here, an overflowing beam is reported on its line
        except BeamOverflowError as error:
            ref, element = self.beam_list[error.element]
            raise element.where.error(
                f"beam element {ref[1]}: its stiffness or mass overflows floating point "
                "(section values or length too large)"
            ) from None
        return model

    def _formulation(self, head: Record | None) -> str:
        if head is not None and "element_formulation" in head.fields:
            value = head.fields["element_formulation"]
            if value not in BEAM_FORMULATIONS:
                raise head.where.error(f"unknown element_formulation {value!r}")
            return value
        kinds = {BEAM_TYPES[t] for t in self.beam_types}
        if kinds == {"euler"}:
            return "euler"
        if len(kinds) > 1:
            self.notes.append("B31 and B33 beams mixed: all are read as b31")
        return "b31"

    def _lumped(self, head: Record | None) -> bool:
        if head is not None and "lumped_mass" in head.fields:
            return as_bool(head, "lumped_mass")
        flags = {flag for flag, _ in self.lumped_flags}
        if len(flags) > 1:
            where = next(w for flag, w in self.lumped_flags if flag != self.lumped_flags[0][0])
            raise where.error("LUMPED differs between sections: pass lumped_mass= to choose one")
        return flags.pop() if flags else True


def _exact(record: Record, key: str, derived: float) -> float:
    text = record.fields.get(key)
    if text is None:
        return derived
    try:
        value = float(text)
    except ValueError:
        raise record.where.error(f"bad number {text!r} for {key}") from None
    return value if abs(value - derived) <= 1e-9 * max(abs(value), abs(derived)) else derived


T = TypeVar("T")


def _parsed(record: Record, key: str, parse: Callable[[str], T], what: str) -> T:
    text = record.require(key)
    try:
        return parse(text)
    except ValueError:
        raise record.where.error(f"bad {what} {text!r} for {key}") from None


def _float(record: Record, key: str) -> float:
    return _parsed(record, key, float, "number")


def _int(record: Record, key: str) -> int:
    return _parsed(record, key, int, "integer")

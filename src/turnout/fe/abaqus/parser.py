"""Keyword by keyword, the model-relevant content of an Abaqus deck into :mod:`.raw` tables.

Handled: ``*HEADING``, ``*NODE``, ``*ELEMENT``, ``*NSET``, ``*ELSET`` (with ``GENERATE``,
``INSTANCE=``, set names in data lines), ``*BEAM GENERAL SECTION`` (``SECTION=GENERAL``) with
``*TRANSVERSE SHEAR STIFFNESS``, ``*MATERIAL`` / ``*ELASTIC`` / ``*DENSITY``,
``*CONNECTOR SECTION`` / ``*CONNECTOR BEHAVIOR`` / ``*CONNECTOR ELASTICITY`` /
``*CONNECTOR DAMPING``, ``*ORIENTATION``, ``*SPRING``, ``*DASHPOT``, ``*BOUNDARY`` (model data
and the first step), ``*PART`` / ``*ASSEMBLY`` / ``*INSTANCE`` with one instance.

Keywords that would change M, C or K but cannot be represented (constraints, point masses,
node transformations, section offsets, non-zero material damping, ...) are a DeckError on
their line; every other keyword is skipped and listed as ignored.
"""

from __future__ import annotations

from turnout.fe.abaqus.options import (
    connector_component,
    elastic,
    numbers_of,
    orientation_axes,
    require_no_damping,
    single_table_value,
    transverse_shear,
)
from turnout.fe.abaqus.raw import (
    ROOT,
    IgnoredKeyword,
    NamedSet,
    RawBeamSection,
    RawBehavior,
    RawBoundary,
    RawConnectorSection,
    RawElement,
    RawMaterial,
    RawNode,
    RawOrientation,
    RawSpring,
    Ref,
    Scope,
)
from turnout.fe.abaqus.syntax import (
    DataLine,
    Keyword,
    Where,
    integer,
    is_label,
    label_number,
    normalise_name,
    number,
)

BEAM_TYPES = {"B31": "b31", "B31H": "b31", "B33": "euler", "B33H": "euler"}
"""Beam element types read, and the turnout formulation nearest to each."""
SPRING_TYPES = {
    "SPRING1": ("spring", 1),
    "SPRING2": ("spring", 2),
    "DASHPOT1": ("dashpot", 1),
    "DASHPOT2": ("dashpot", 2),
}
CONNECTOR_TYPES = {"CONN3D2"}
ELEMENT_NODES = {**{t: (2, 3) for t in BEAM_TYPES}, "CONN3D2": (1, 2)} | {
    t: (n, n) for t, (_, n) in SPRING_TYPES.items()
}

# These change M, C or K in ways an FEModel (beams, diagonal Kelvin bushings, dof activity)
# cannot hold: reading on would give wrong matrices, so they stop the reading.
UNSUPPORTED = {
    "BEAM ADDED INERTIA", "CENTROID", "CONNECTOR DERIVED COMPONENT", "CONNECTOR FRICTION",
    "CONNECTOR LOCK", "CONNECTOR PLASTICITY", "CONNECTOR STOP", "CONNECTOR UNIAXIAL BEHAVIOR",
    "COUPLING", "DISTRIBUTING", "DISTRIBUTING COUPLING", "ELCOPY", "ELGEN", "EQUATION",
    "KINEMATIC", "KINEMATIC COUPLING", "MASS", "MATRIX ASSEMBLE", "MATRIX INPUT", "MPC", "NCOPY",
    "NFILL", "NGEN", "NMAP", "NONSTRUCTURAL MASS", "RIGID BODY", "ROTARY INERTIA",
    "SHEAR CENTER", "SYSTEM", "TIE", "TRANSFORM",
}  # fmt: skip

MAX_GENERATED = 10_000_000
"""The most labels one GENERATE line may give (a typo in a label must not fill the memory)."""

BOUNDARY_SHORTHAND = {
    "ENCASTRE": (1, 2, 3, 4, 5, 6),
    "PINNED": (1, 2, 3),
    "XSYMM": (1, 5, 6),
    "YSYMM": (2, 4, 6),
    "ZSYMM": (3, 4, 5),
    "XASYMM": (2, 3, 4),
    "YASYMM": (1, 3, 5),
    "ZASYMM": (1, 2, 6),
}


class DeckParser:
    """Feed keywords in deck order with :meth:`feed`; read the tables afterwards."""

    def __init__(self, deck: Where) -> None:
        self.root = Scope(ROOT, deck)
        self.parts: dict[str, Scope] = {}
        self.instance: tuple[str, str, Where] | None = None  # (name, part, where)
        self.heading: list[str] = []
        self.beam_sections: list[RawBeamSection] = []
        self.connector_sections: list[RawConnectorSection] = []
        self.behaviors: dict[str, RawBehavior] = {}
        self.springs: list[RawSpring] = []
        self.boundaries: list[RawBoundary] = []
        self.materials: dict[str, RawMaterial] = {}
        self.orientations: dict[str, RawOrientation] = {}
        self.ignored: list[IgnoredKeyword] = []
        self._scope = self.root
        self._steps = 0
        self._in_step = False
        self._context: tuple[str, object] | None = None
        self._order = 0

    # ------------------------------------------------------------------ dispatch
    def feed(self, kw: Keyword) -> None:
        if self._in_step:
            if kw.name == "END STEP":
                self._in_step = False
            elif kw.name == "BOUNDARY" and self._steps == 1:
                # boundary conditions of the first step constrain the dofs of its matrices
                self._boundary(kw)
            else:
                self._ignore(kw)
            return
        if self._context is not None and self._suboption(kw):
            return
        self._context = None
        handler = getattr(self, "_kw_" + kw.name.replace(" ", "_").lower(), None)
        if handler is not None:
            handler(kw)
        elif kw.name in UNSUPPORTED:
            raise kw.where.error(f"*{kw.name} changes M, C or K and is not supported")
        else:
            self._ignore(kw)

    def _ignore(self, kw: Keyword) -> None:
        self.ignored.append(IgnoredKeyword(kw.name, kw.where))

    def _suboption(self, kw: Keyword) -> bool:
        """Handle ``kw`` as an option of the open section, material or behavior, if it is one."""
        assert self._context is not None
        kind, owner = self._context
        name = kw.name
        if kind == "beam" and isinstance(owner, RawBeamSection):
            if name == "TRANSVERSE SHEAR STIFFNESS":
                owner.transverse_shear = transverse_shear(kw)
                return True
            if name == "DAMPING":
                require_no_damping(kw)
                return True
            if name == "SECTION POINTS":
                self._ignore(kw)  # output locations only
                return True
            return False
        if kind == "material" and isinstance(owner, RawMaterial):
            if name == "ELASTIC":
                elastic(kw, owner)
            elif name == "DENSITY":
                owner.density = single_table_value(kw, "*DENSITY")
            elif name == "DAMPING":
                require_no_damping(kw)
            elif hasattr(self, "_kw_" + name.replace(" ", "_").lower()) or name in UNSUPPORTED:
                return False
            else:
                self._ignore(kw)  # other material options (expansion, plasticity, ...)
            return True
        if kind == "behavior" and isinstance(owner, RawBehavior):
            if name in ("CONNECTOR ELASTICITY", "CONNECTOR DAMPING"):
                connector_component(kw, owner)
                return True
            if name == "CONNECTOR CONSTITUTIVE REFERENCE":
                self._ignore(kw)  # reference lengths shift forces, not stiffness
                return True
        return False

    # ------------------------------------------------------------------ structure
    def _kw_heading(self, kw: Keyword) -> None:
        self.heading.extend(line.text for line in kw.data)  # free text, commas included

    def _kw_part(self, kw: Keyword) -> None:
        name = kw.require("NAME")
        key = normalise_name(name)
        if key in self.parts:
            raise kw.where.error(f"part {name!r} defined twice")
        self.parts[key] = Scope(key, kw.where)
        self._scope = self.parts[key]

    def _kw_end_part(self, kw: Keyword) -> None:
        self._scope = self.root

    def _kw_assembly(self, kw: Keyword) -> None:
        self._scope = self.root

    def _kw_end_assembly(self, kw: Keyword) -> None:
        self._scope = self.root

    def _kw_instance(self, kw: Keyword) -> None:
        name, part = kw.require("NAME"), normalise_name(kw.require("PART"))
        if self.instance is not None:
            raise kw.where.error(
                f"a second *INSTANCE ({name!r}): only a single instance is supported"
            )
        if part not in self.parts:
            raise kw.where.error(f"*INSTANCE of unknown part {kw.require('PART')!r}")
        for line, expected in zip(kw.data, (3, 7), strict=False):
            values = [number(f, line.where, "*INSTANCE placement") for f in line.fields if f]
            moving = values[:3] if expected == 3 else values[6:7]
            if any(v != 0.0 for v in moving):
                raise line.where.error(
                    "*INSTANCE with a translation or rotation is not supported "
                    "(node coordinates are read as the part's)"
                )
        self.instance = (normalise_name(name), part, kw.where)

    def _kw_end_instance(self, kw: Keyword) -> None:
        pass

    def _kw_step(self, kw: Keyword) -> None:
        self._steps += 1
        self._in_step = True
        self._ignore(kw)

    # ------------------------------------------------------------------ references
    def _split_instance(self, text: str, where: Where) -> tuple[Scope, str]:
        """The scope a (possibly ``instance.``-qualified) reference lives in, and the rest."""
        if "." in text and self._scope is self.root:
            inst, _, rest = text.rpartition(".")
            if self.instance is None or normalise_name(inst) != self.instance[0]:
                raise where.error(f"reference {text!r} names an unknown instance {inst!r}")
            return self.parts[self.instance[1]], rest
        return self._scope, text

    def _instance_scope(self, kw: Keyword) -> Scope:
        inst = kw.get("INSTANCE")
        if not inst:
            return self._scope
        if self.instance is None or normalise_name(inst) != self.instance[0]:
            raise kw.where.error(f"INSTANCE={inst} is not the deck's instance")
        return self.parts[self.instance[1]]

    def _node_ref(self, text: str, where: Where) -> Ref:
        scope, label = self._split_instance(text, where)
        return scope.name, label_number(label, where, "node label")

    # ------------------------------------------------------------------ nodes, elements, sets
    def _kw_node(self, kw: Keyword) -> None:
        system = kw.get("SYSTEM", "R") or "R"
        if system.upper() != "R":
            raise kw.where.error(f"*NODE, SYSTEM={system} is not supported (only rectangular)")
        nset = self._set(self._scope.nsets, kw.get("NSET"), kw.where)
        for line in kw.data:
            if not line.fields or not line.fields[0]:
                raise line.where.error("*NODE data line without a node label")
            label = label_number(line.fields[0], line.where, "*NODE label")
            xyz = [
                number(f, line.where, "*NODE coordinates") if f else 0.0 for f in line.fields[1:4]
            ]
            xyz += [0.0] * (3 - len(xyz))
            known = self._scope.nodes.get(label)
            if known is not None:
                raise line.where.error(
                    f"node {label} defined twice (first at line {known.where.line})"
                )
            self._order += 1
            self._scope.nodes[label] = RawNode((xyz[0], xyz[1], xyz[2]), line.where, self._order)
            if nset is not None:
                nset.add((self._scope.name, label), line.where)

    def _kw_element(self, kw: Keyword) -> None:
        etype = normalise_name(kw.require("TYPE"))
        if etype not in ELEMENT_NODES:
            supported = ", ".join(sorted(ELEMENT_NODES))
            raise kw.where.error(f"element type {etype} cannot be represented ({supported})")
        fewest, most = ELEMENT_NODES[etype]
        elset = self._set(self._scope.elsets, kw.get("ELSET"), kw.where)
        for fields, where in _joined_element_lines(kw.data, fewest):
            label = label_number(fields[0], where, "element label")
            nodes: list[Ref | None] = [
                self._node_ref(f, where) if f else None for f in fields[1 : 1 + most]
            ]
            if len(fields) > 1 + most:
                raise where.error(f"{etype} element {label} has more than {most} nodes")
            extra = None
            if etype in BEAM_TYPES and len(nodes) == 3:
                extra = nodes.pop()  # B31's optional third node sets the n1 direction
            given = [n for n in nodes if n is not None]
            if len(given) < fewest or (etype not in CONNECTOR_TYPES and len(given) != len(nodes)):
                raise where.error(f"{etype} element {label} needs {fewest} node(s)")
            if label in self._scope.elements:
                first = self._scope.elements[label].where.line
                raise where.error(f"element {label} defined twice (first at line {first})")
            self._scope.elements[label] = RawElement(etype, tuple(nodes), extra, where)
            if elset is not None:
                elset.add((self._scope.name, label), where)

    def _set(self, table: dict[str, NamedSet], name: str | None, where: Where) -> NamedSet | None:
        if not name:
            return None
        key = normalise_name(name)
        if key not in table:
            table[key] = NamedSet(name, where)
        return table[key]

    def _kw_nset(self, kw: Keyword) -> None:
        scope = self._instance_scope(kw)
        target = self._set(self._scope.nsets, kw.require("NSET"), kw.where)
        assert target is not None
        from_elset = kw.get("ELSET")
        if from_elset:
            source = self._find_set(scope.elsets, scope, from_elset, kw.where, "element")
            for (scope_name, label), where in source.members:
                element = self._scope_named(scope_name).elements.get(label)
                if element is None:
                    raise where.error(f"element {label} of set {from_elset!r} is not defined")
                for node in element.nodes:
                    if node is not None:
                        target.add(node, where)
            return
        self._fill_set(kw, target, scope, scope.nsets)

    def _kw_elset(self, kw: Keyword) -> None:
        scope = self._instance_scope(kw)
        target = self._set(self._scope.elsets, kw.require("ELSET"), kw.where)
        assert target is not None
        self._fill_set(kw, target, scope, scope.elsets)

    def _fill_set(
        self, kw: Keyword, target: NamedSet, scope: Scope, table: dict[str, NamedSet]
    ) -> None:
        generate = kw.flag("GENERATE")
        for line in kw.data:
            fields = [f for f in line.fields if f]
            if generate:
                values = [integer(f, line.where, f"*{kw.name}, GENERATE") for f in fields]
                if len(values) not in (2, 3) or (len(values) == 3 and values[2] <= 0):
                    raise line.where.error("GENERATE needs first, last[, increment > 0]")
                first, last = (label_number(f, line.where, "GENERATE label") for f in fields[:2])
                step = values[2] if len(values) == 3 else 1
                if (last - first) // step + 1 > MAX_GENERATED:
                    raise line.where.error(
                        f"GENERATE {first}, {last}, {step} gives {(last - first) // step + 1:,} "
                        f"labels, more than {MAX_GENERATED:,}"
                    )
                for label in range(first, last + 1, step):
                    target.add((scope.name, label), line.where)
                continue
            nodes = table is scope.nsets
            for text in fields:
                # an assembly-level set may name "instance.label" or "instance.set"
                owner, member = (
                    self._split_instance(text, line.where)
                    if scope is self._scope
                    else (scope, text)
                )
                if is_label(member):
                    target.add((owner.name, label_number(member, line.where, "label")), line.where)
                else:
                    found = self._find_set(
                        owner.nsets if nodes else owner.elsets,
                        owner,
                        member,
                        line.where,
                        "node" if nodes else "element",
                    )
                    for ref, where in found.members:
                        target.add(ref, where)

    def _find_set(
        self, table: dict[str, NamedSet], scope: Scope, name: str, where: Where, kind: str
    ) -> NamedSet:
        found = table.get(normalise_name(name))
        if found is None:
            raise where.error(f"{name!r} is neither a label nor a known {kind} set")
        return found

    def _scope_named(self, name: str) -> Scope:
        return self.root if name == ROOT else self.parts[name]

    # ------------------------------------------------------------------ properties
    def _kw_beam_general_section(self, kw: Keyword) -> None:
        section = kw.get("SECTION", "GENERAL") or "GENERAL"
        if normalise_name(section) != "GENERAL":
            raise kw.where.error(
                f"unsupported section: *BEAM GENERAL SECTION, SECTION={section} "
                "(only SECTION=GENERAL, with A, I11, I12, I22, J given)"
            )
        lines = [line for line in kw.data if any(line.fields)]
        material = kw.get("MATERIAL")
        if not lines or (len(lines) < 3 and not material):
            raise kw.where.error(
                "*BEAM GENERAL SECTION needs the lines A, I11, I12, I22, J / n1 / E, G"
            )
        props = numbers_of(lines[0], 5, "A, I11, I12, I22, J")
        if props[2] != 0.0:
            raise lines[0].where.error("a product of inertia I12 != 0 is not supported")
        n1 = None
        if len(lines) > 1:
            n1v = numbers_of(lines[1], 3, "the n1 direction")
            n1 = (n1v[0], n1v[1], n1v[2])
        youngs = shear = None
        if len(lines) > 2:
            youngs, shear = numbers_of(lines[2], 2, "E, G")[:2]
        density = kw.get("DENSITY")
        raw = RawBeamSection(
            scope=self._scope.name,
            elset=kw.require("ELSET"),
            where=kw.where,
            area=props[0],
            i11=props[1],
            i22=props[3],
            torsion=props[4],
            n1=n1,
            youngs_modulus=youngs,
            shear_modulus=shear,
            density=number(density, kw.where, "DENSITY=") if density else None,
            material=material,
            lumped=(kw.get("LUMPED", "YES") or "YES").upper() != "NO",
        )
        self.beam_sections.append(raw)
        self._context = ("beam", raw)

    def _kw_beam_section(self, kw: Keyword) -> None:
        raise kw.where.error(
            f"unsupported section: *BEAM SECTION, SECTION={kw.get('SECTION', '?')} "
            "(integrated sections are not read; give *BEAM GENERAL SECTION, SECTION=GENERAL)"
        )

    def _kw_transverse_shear_stiffness(self, kw: Keyword) -> None:
        raise kw.where.error("*TRANSVERSE SHEAR STIFFNESS must follow *BEAM GENERAL SECTION")

    def _kw_material(self, kw: Keyword) -> None:
        name = kw.require("NAME")
        material = RawMaterial(name, kw.where)
        self.materials[normalise_name(name)] = material
        self._context = ("material", material)

    def _kw_orientation(self, kw: Keyword) -> None:
        name = kw.require("NAME")
        for key, allowed in (("SYSTEM", "RECTANGULAR"), ("DEFINITION", "COORDINATES")):
            value = kw.get(key, allowed) or allowed
            if normalise_name(value) != allowed:
                raise kw.where.error(f"*ORIENTATION, {key}={value} is not supported")
        self.orientations[normalise_name(name)] = RawOrientation(orientation_axes(kw), kw.where)

    def _kw_connector_section(self, kw: Keyword) -> None:
        lines = [line for line in kw.data if any(line.fields)]
        types = tuple(normalise_name(f) for f in lines[0].fields) if lines else ()
        orientations = tuple(lines[1].fields) if len(lines) > 1 else ()
        inline = RawBehavior("", kw.where)
        self.connector_sections.append(
            RawConnectorSection(
                self._scope.name,
                kw.require("ELSET"),
                kw.where,
                kw.get("BEHAVIOR"),
                types,
                orientations,
                inline,
            )
        )
        # older decks give *CONNECTOR ELASTICITY directly under the section
        self._context = ("behavior", inline)

    def _kw_connector_behavior(self, kw: Keyword) -> None:
        behavior = RawBehavior(kw.require("NAME"), kw.where)
        self.behaviors[normalise_name(behavior.name)] = behavior
        self._context = ("behavior", behavior)

    def _kw_connector_elasticity(self, kw: Keyword) -> None:
        raise kw.where.error(f"*{kw.name} must follow *CONNECTOR BEHAVIOR")

    _kw_connector_damping = _kw_connector_elasticity

    def _kw_spring(self, kw: Keyword) -> None:
        if kw.flag("NONLINEAR"):
            raise kw.where.error(f"*{kw.name}, NONLINEAR is not supported (linear only)")
        lines = [line for line in kw.data if any(line.fields)]
        if len(lines) < 2:
            raise kw.where.error(f"*{kw.name} needs a dof line and a value line")
        dofs = tuple(integer(f, lines[0].where, "a dof") for f in lines[0].fields if f)
        value = numbers_of(lines[1], 1, "the spring or dashpot coefficient")[0]
        if len(lines) > 2:
            raise lines[2].where.error(f"dependent *{kw.name} tables are not supported")
        family = "spring" if kw.name == "SPRING" else "dashpot"
        self.springs.append(
            RawSpring(
                self._scope.name,
                kw.require("ELSET"),
                kw.where,
                family,
                dofs,
                lines[0].where,
                value,
                kw.get("ORIENTATION"),
            )
        )

    _kw_dashpot = _kw_spring

    def _kw_boundary(self, kw: Keyword) -> None:
        self._boundary(kw)

    def _boundary(self, kw: Keyword) -> None:
        for line in kw.data:
            fields = list(line.fields)
            if len(fields) < 2 or not fields[0]:
                raise line.where.error("*BOUNDARY needs a node or node set and dofs")
            shorthand = BOUNDARY_SHORTHAND.get(normalise_name(fields[1]))
            if shorthand is None and not is_label(fields[1]):
                known = ", ".join(BOUNDARY_SHORTHAND)
                raise line.where.error(f"bad *BOUNDARY dof {fields[1]!r} (a number or {known})")
            if shorthand is not None:
                pieces = [(d, d) for d in shorthand]
            else:
                first = integer(fields[1], line.where, "first dof")
                last = (
                    integer(fields[2], line.where, "last dof")
                    if len(fields) > 2 and fields[2]
                    else first
                )
                pieces = [(first, last)]
            for first, last in pieces:
                if not 1 <= first <= last <= 6:
                    raise line.where.error(f"*BOUNDARY dofs {first}..{last} outside 1..6")
                self.boundaries.append(
                    RawBoundary(self._scope.name, fields[0], first, last, line.where)
                )


# ---------------------------------------------------------------------- helpers


def _joined_element_lines(lines: list[DataLine], fewest: int) -> list[tuple[list[str], Where]]:
    """Element data lines; one ending with a comma before it names its nodes continues."""
    out: list[tuple[list[str], Where]] = []
    pending: list[str] | None = None
    where: Where | None = None
    for line in lines:
        if pending is None:
            pending, where = list(line.fields), line.where
        else:
            pending.extend(line.fields)
        assert where is not None
        if line.trailing_comma and len([f for f in pending if f]) < 1 + fewest:
            continue
        out.append((pending, where))
        pending = None
    if pending is not None and where is not None:
        out.append((pending, where))
    return out

"""Abaqus decks: exact round trips, a hand-written foreign deck, malformed decks, atomic writes."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from turnout.design import PlainLineDesign
from turnout.errors import DeckError
from turnout.fe.abaqus import read_deck, read_deck_report, write_deck
from turnout.fe.abaqus import writer as writer_module
from turnout.fe.assembly import assemble
from turnout.fe.elements.beam import BeamProperties, local_beam_matrices
from turnout.fe.model import BeamElements, FEModel
from turnout.model import build_plain_line


def assert_same_matrices(a: FEModel, b: FEModel) -> None:
    ma, mb = assemble(a), assemble(b)
    assert ma.n_dofs == mb.n_dofs == a.dofs.n_dofs
    for name in ("M", "C", "K"):
        x, y = getattr(ma, name), getattr(mb, name)
        assert abs(x - y).max() <= 1e-12 * abs(x).max(), name


def assert_same_bodies(a: FEModel, b: FEModel) -> None:
    assert list(a.bodies) == list(b.bodies)
    for name, body in a.bodies.items():
        other = b.bodies[name]
        assert (other.name, other.kind, other.code) == (body.name, body.kind, body.code)
        np.testing.assert_array_equal(other.nodes, body.nodes)
        np.testing.assert_array_equal(other.elements, body.elements)


def round_trip(model: FEModel, tmp_path: Path) -> FEModel:
    path = write_deck(model, tmp_path / "model.inp")
    assert path == tmp_path / "model.inp"
    return read_deck(path)


# ---------------------------------------------------------------------- round trips

DESIGNS = {
    "default": {},
    "b31-lumped": {"element_formulation": "b31", "lumped_mass": True},
    "clamped": {"end_treatment": "clamped"},
    "euler": {"element_formulation": "euler"},
}


@pytest.fixture(scope="module", params=list(DESIGNS), ids=list(DESIGNS))
def plain(request) -> FEModel:
    return build_plain_line(PlainLineDesign(length=12.0, **DESIGNS[request.param]))


def test_round_trip_is_exact(plain, tmp_path):
    back = round_trip(plain, tmp_path)
    assert_same_matrices(plain, back)
    np.testing.assert_array_equal(back.node_ids, plain.node_ids)
    np.testing.assert_array_equal(back.coords, plain.coords)
    np.testing.assert_array_equal(back.active, plain.active)
    assert_same_bodies(plain, back)
    assert back.sections == plain.sections
    assert back.bushing_kinds == plain.bushing_kinds
    for field in ("nodes", "stiffness", "damping", "kind"):
        np.testing.assert_array_equal(getattr(back.bushings, field), getattr(plain.bushings, field))
    np.testing.assert_array_equal(back.beams.connectivity, plain.beams.connectivity)
    assert (back.element_formulation, back.lumped_mass) == (
        plain.element_formulation,
        plain.lumped_mass,
    )
    assert back.name == plain.name
    assert set(back.node_sets) == set(plain.node_sets)
    for name, rows in plain.node_sets.items():
        np.testing.assert_array_equal(back.node_sets[name], rows)


def test_named_node_and_node_set_survive(tmp_path):
    model = build_plain_line(PlainLineDesign(length=12.0))
    rail = model.bodies["left_rail"]
    model = dataclasses.replace(
        model,
        node_sets={**model.node_sets, "pads at 1.2 m": rail.nodes[[7, 8, 9]]},
        named_nodes={"mid span": int(model.node_ids[rail.nodes[40]]), "left_rail": 11000001},
    )
    back = round_trip(model, tmp_path)
    assert back.named_nodes == model.named_nodes
    np.testing.assert_array_equal(back.node_sets["pads at 1.2 m"], rail.nodes[[7, 8, 9]])
    assert back.node_row("mid span") == rail.nodes[40]
    assert_same_matrices(model, back)


def test_sections_varying_within_a_body(tmp_path):
    model = build_plain_line(PlainLineDesign(length=12.0))
    rail = model.bodies["right_rail"]
    heavy = model.sections[0].scaled("crossing", 3.0)
    section = model.beams.section.copy()
    section[rail.elements[: len(rail.elements) // 2]] = len(model.sections)
    model = dataclasses.replace(
        model,
        sections=(*model.sections, heavy),
        beams=BeamElements(model.beams.connectivity, section, model.beams.orientation),
    )
    back = round_trip(model, tmp_path)
    assert_same_matrices(model, back)
    assert back.sections == model.sections
    np.testing.assert_array_equal(back.beams.section, model.beams.section)


def test_deck_content(tmp_path):
    model = build_plain_line(PlainLineDesign(length=12.0, lumped_mass=True))
    text = (write_deck(model, tmp_path / "d.inp")).read_text()
    assert "** Abaqus/Standard input deck written by turnout" in text
    assert "** turnout: element_formulation=timoshenko lumped_mass=true" in text
    assert "** turnout body: name=left_rail kind=rail code=11" in text
    assert "*ELEMENT, TYPE=B31, ELSET=left_rail" in text
    assert "SECTION=GENERAL" in text and "LUMPED=YES" in text
    assert "*NSET, NSET=left_rail, GENERATE\n11000001, 11000081, 1\n" in text
    assert "*BOUNDARY\nfixed_1_4, 1, 1\nfixed_1_4, 4, 4\n" in text
    # ballast comes in a few lumped values: one behavior each, not one per bushing
    assert 1 < text.count("*CONNECTOR BEHAVIOR") < 20
    assert all(len(line.split(",")) <= 16 for line in text.splitlines() if line[:1].isdigit())


def test_deck_without_turnout_comments_infers_bodies(tmp_path):
    model = build_plain_line(PlainLineDesign(length=12.0))
    path = write_deck(model, tmp_path / "d.inp")
    bare = tmp_path / "bare.inp"
    bare.write_text("".join(x for x in path.open() if not x.startswith("** turnout")))
    back = read_deck(bare)
    # Abaqus' meaning of the deck: B31 with the sections' LUMPED=NO
    assert (back.element_formulation, back.lumped_mass) == ("b31", False)
    assert back.bushing_kinds == ("rail_pad", "ballast")
    assert_same_bodies(model, back)
    assert_same_matrices(model, read_deck(bare, element_formulation="timoshenko"))


def test_read_arguments_override_the_deck(tmp_path):
    model = build_plain_line(PlainLineDesign(length=12.0))
    path = write_deck(model, tmp_path / "d.inp")
    back = read_deck(path, element_formulation="b31", lumped_mass=True)
    assert (back.element_formulation, back.lumped_mass) == ("b31", True)
    b31 = build_plain_line(
        PlainLineDesign(length=12.0, element_formulation="b31", lumped_mass=True)
    )
    assert_same_matrices(b31, back)


# ---------------------------------------------------------------------- a foreign deck

FOREIGN = """\
** A two-element rail on two Kelvin supports, in the style of Abaqus/CAE and Matlab decks
*Heading
 tiny rail on springs
*Preprint, echo=NO, model=NO
*Part, name=TRACK
*Node
*include, input=nodes.inp
*ELEMENT, TYPE=b31, ELSET=Rail
1, 11000001,
   11000002
2, 11000002, 11000003
*Nset, nset=RAIL_NODES, generate
 11000001, 11000003, 1
*Elset, elset=all_beams
Rail
*Element, type=Spring2,
     elset=PadK
10, 11000001, 21000001
11, 11000003, 21000002
*element, type=DASHPOT2, elset=padC
20, 11000001, 21000001
21, 21000002, 11000003
*Beam General Section, elset=rail, section=GENERAL, density=7850.
 0.00767, 5.1e-06, 0., 3.03e-05, 2.1e-06
 0., 0., 1.
 2.1e11, 8.1e10
*Spring, elset=PADK
3, 3
 1.2E8,
*Dashpot, elset=PadC
3,3,
2.5D4
*End Part
*Assembly, name=Assembly
*Instance, name=TRACK-1, part=TRACK
*End Instance
*Nset, nset=Supports, instance=TRACK-1
 21000001, 21000002
*Nset, nset=Mid, instance=TRACK-1
 11000002
*End Assembly
*Boundary
TRACK-1.RAIL_NODES, 1, 1
TRACK-1.RAIL_NODES, 4,4
Supports, ENCASTRE
*Step, name=modes
*Frequency, eigensolver=Lanczos
10,
*Output, field
*Node Output
U,
*End Step
"""

NODES = """\
** rail nodes along x, then the two support points below them
11000001, 0.0, 0.0, 0.0
11000002, 0.3, 0., 0.
11000003, 0.6, 0.0, 0.0
21000001, 0.0, 0.0, 0.2
21000002, 0.6, 0.0, 0.2
"""


def write_foreign(tmp_path: Path, deck: str = FOREIGN) -> Path:
    (tmp_path / "nodes.inp").write_text(NODES)
    path = tmp_path / "track.inp"
    path.write_text(deck)
    return path


def test_foreign_deck_gives_hand_computed_matrices(tmp_path):
    report = read_deck_report(write_foreign(tmp_path))
    model = report.model
    assert model.name == "tiny rail on springs"
    assert (model.element_formulation, model.lumped_mass) == ("b31", True)
    np.testing.assert_array_equal(
        model.node_ids, [11000001, 11000002, 11000003, 21000001, 21000002]
    )
    assert list(model.bodies) == ["Rail"]
    assert model.bodies["Rail"].kind == "rail" and model.bodies["Rail"].code == 11
    assert model.named_nodes == {"Mid": 11000002}
    assert set(model.node_sets) == {"RAIL_NODES", "Supports"}
    assert model.bushing_kinds == ("padk",) and len(model.bushings) == 2
    assert {item.keyword for item in report.ignored} >= {"STEP", "FREQUENCY", "PREPRINT"}

    area, density = 0.00767, 7850.0
    props = BeamProperties(
        youngs_modulus=np.full(2, 2.1e11),
        shear_modulus=np.full(2, 8.1e10),
        area=np.full(2, area),
        shear_area_y=np.full(2, area),
        shear_area_z=np.full(2, area),
        second_moment_y=np.full(2, 3.03e-5),  # I22, about the horizontal axis: vertical bending
        second_moment_z=np.full(2, 5.1e-6),  # I11, about n1 = the vertical axis
        torsion_constant=np.full(2, 2.1e-6),
        mass_per_length=np.full(2, density * area),
    )
    # the beams run along x with n1 = z: local axes are the global ones
    k_el, m_el = local_beam_matrices(np.full(2, 0.3), props, "b31", lumped_mass=True)
    K, M, C = np.zeros((18, 18)), np.zeros((18, 18)), np.zeros((18, 18))
    for e in range(2):
        K[6 * e : 6 * e + 12, 6 * e : 6 * e + 12] += k_el[e]
        M[6 * e : 6 * e + 12, 6 * e : 6 * e + 12] += m_el[e]
    for node in (0, 2):  # the supports are fixed: springs and dashpots act to ground
        K[6 * node + 2, 6 * node + 2] += 1.2e8
        C[6 * node + 2, 6 * node + 2] += 2.5e4
    keep = [6 * n + d for n in range(3) for d in (1, 2, 4, 5)]  # ux, rx fixed
    system = assemble(model)
    assert system.n_dofs == 12
    for mine, theirs in ((system.K, K), (system.M, M), (system.C, C)):
        expected = theirs[np.ix_(keep, keep)]
        assert abs(mine.toarray() - expected).max() <= 1e-12 * abs(expected).max()


CAE = """\
*Heading
** Job name: Job-1 Model name: Model-1
** Generated by: Abaqus/CAE 2021
*Preprint, echo=NO, model=NO, history=NO, contact=NO
**
** PARTS
**
*Part, name=Rail
*Node
      1,           0.,           0.,           0.
      2,         0.15,           0.,           0.
      3,          0.3,           0.,           0.
*Element, type=B31
1, 1, 2
2, 2, 3
*Nset, nset=_PickedSet2, internal, generate
 1,  3,  1
*Elset, elset=_PickedSet2, internal, generate
 1,  2,  1
** Section: Section-1  Profile: Profile-1
*Beam General Section, elset=_PickedSet2, poisson = 0.3,
 density=7850., section=GENERAL, material=Steel
0.00767, 5.1e-06, 0., 3.03e-05, 2.1e-06
0.,0.,1.
*End Part
**
** ASSEMBLY
**
*Assembly, name=Assembly
**
*Instance, name=Rail-1, part=Rail
*End Instance
**
*Nset, nset=Set-1
 Rail-1.1, Rail-1.3
*Element, type=CONN3D2, elset=Wire-1-Set-1
1, Rail-1.1
2, Rail-1.3
*Connector Section, elset=Wire-1-Set-1, behavior=ConnProp-1
Bushing,
"Datum csys-1",
*Orientation, name="Datum csys-1"
          1.,           0.,           0.,           0.,           1.,           0.
1, 0.
*End Assembly
**
** CONNECTOR BEHAVIORS
**
*Connector Behavior, name=ConnProp-1
*Connector Elasticity, component=3
 1.2e+08,
*Connector Damping, component=3
 25000.,
**
** MATERIALS
**
*Material, name=Steel
*Density
 7850.,
*Elastic
 2.1e+11, 0.3
** ----------------------------------------------------------------
**
** STEP: Step-1
**
*Step, name=Step-1, nlgeom=NO, perturbation
*Frequency, eigensolver=Lanczos, sim, acoustic coupling=on, normalization=displacement
20, , , , ,
**
** BOUNDARY CONDITIONS
**
** Name: BC-1 Type: Displacement/Rotation
*Boundary
Set-1, 1, 1
Set-1, 4, 4
*Output, field, variable=PRESELECT
*End Step
"""


def test_abaqus_cae_deck(tmp_path):
    """Abaqus/CAE habits: internal sets, material section, quoted datum, step boundaries."""
    path = tmp_path / "Job-1.inp"
    path.write_text(CAE)
    report = read_deck_report(path)
    model = report.model
    assert model.name == "Job-1"  # the heading holds only comments
    section = model.sections[0]
    assert section.poissons_ratio == 0.3 and section.youngs_modulus == 2.1e11
    assert section.mass_per_length == pytest.approx(7850.0 * 0.00767)
    np.testing.assert_array_equal(model.bushings.stiffness[:, 2], [1.2e8, 1.2e8])
    np.testing.assert_array_equal(model.bushings.damping[:, 2], [25e3, 25e3])
    # the boundary of the step fixes ux and rx at the two end nodes
    np.testing.assert_array_equal(model.active.sum(axis=1), [4, 6, 4])
    assert {i.keyword for i in report.ignored} >= {"PREPRINT", "STEP", "FREQUENCY", "OUTPUT"}


def test_b33_deck_reads_as_euler(tmp_path):
    model = read_deck(write_foreign(tmp_path, FOREIGN.replace("TYPE=b31", "TYPE=B33")))
    assert model.element_formulation == "euler"


def test_beam_parallel_to_n1_is_a_deck_error(tmp_path):
    deck = FOREIGN.replace(" 0., 0., 1.\n 2.1e11", " 1., 0., 0.\n 2.1e11")
    check_error(write_foreign(tmp_path, deck), line_of(deck, "1, 11000001,"), "parallel")


def test_mixed_lumping_needs_a_choice(tmp_path):
    deck = FOREIGN.replace("*Elset, elset=all_beams\nRail\n", "").replace(
        "*ELEMENT, TYPE=b31, ELSET=Rail\n1, 11000001,\n   11000002\n2,",
        "*ELEMENT, TYPE=b31, ELSET=Rail\n1, 11000001,\n   11000002\n"
        "*ELEMENT, TYPE=b31, ELSET=Rail2\n2,",
    )
    section = deck[deck.index("*Beam General Section") : deck.index("*Spring,")]
    deck = deck.replace(
        section, section + section.replace("elset=rail,", "elset=rail2, lumped=NO,")
    )
    path = write_foreign(tmp_path, deck)
    check_error(path, line_of(deck, "elset=rail2"), "LUMPED differs")
    assert read_deck(path, lumped_mass=False).lumped_mass is False


def test_unicode_names_round_trip(tmp_path):
    model = build_plain_line(PlainLineDesign(length=3.0))
    model = dataclasses.replace(
        model, name="Växel 60E1, 1:15", named_nodes={"korsning spets": 11000003}
    )
    back = round_trip(model, tmp_path)
    assert back.name == model.name and back.named_nodes == model.named_nodes


def test_foreign_connector_deck(tmp_path):
    """CAE-style CONN3D2 bushings at assembly level: grounded, rotated axes, table form."""
    deck = """\
*Part, name=P
*Node
1, 0., 0., 0.
2, 1., 0., 0.
*Element, type=B31, elset=beam
1, 1, 2
*Beam General Section, elset=beam, section=GENERAL, density=1000., lumped=NO
 0.01, 2e-06, 0., 3e-06, 1e-06
 0., 0., -1.
 1e10, 4e9
*Transverse Shear Stiffness
 2e7, 2e7
*End Part
*Assembly, name=A
*Instance, name=P-1, part=P
 0., 0., 0.
*End Instance
*Element, type=CONN3D2, elset=Wire-1-Set-1
1, P-1.1
2, , P-1.2
*Connector Section, elset=Wire-1-Set-1, behavior=Pad
Cartesian, Cardan
"Datum csys-1",
*Orientation, name="Datum csys-1"
0., 1., 0., -1., 0., 0.
1, 0.
*End Assembly
*Connector Behavior, name=Pad
** the coupled (upper-triangle) form over the 6 available components: D11, D12, D22, D13, ...
*Connector Elasticity
 1., 0., 2., 0., 0., 3., 0., 0.,
 0., 0., 0., 0., 0., 0., 0., 0.,
 0., 0., 0., 0., 0.
*Connector Elasticity, component=4
 40.,
*Connector Damping, component=1
 0.5
"""
    path = tmp_path / "conn.inp"
    path.write_text(deck)
    model = read_deck(path)
    assert model.element_formulation == "b31" and model.lumped_mass is False
    section = model.sections[0]
    assert section.shear_factor == pytest.approx(2e7 / (4e9 * 0.01))
    assert section.poissons_ratio == pytest.approx(0.25)
    assert section.mass_per_length == pytest.approx(10.0)
    # local 1 = global y, local 2 = -x: component 1 acts along y, 2 along x, 4 about y
    np.testing.assert_allclose(model.bushings.stiffness, [[2.0, 1.0, 3.0, 0.0, 40.0, 0.0]] * 2)
    np.testing.assert_allclose(model.bushings.damping, [[0.0, 0.5, 0.0, 0.0, 0.0, 0.0]] * 2)
    assert model.bushings.nodes.tolist() == [[0, -1], [1, -1]]
    assert model.bushing_kinds == ("wire-1-set-1",)


def test_section_n1_sign_does_not_change_matrices(tmp_path):
    model = build_plain_line(PlainLineDesign(length=3.0))
    flipped = dataclasses.replace(
        model,
        beams=BeamElements(model.beams.connectivity, model.beams.section, -model.beams.orientation),
    )
    assert_same_matrices(model, round_trip(flipped, tmp_path))


# ---------------------------------------------------------------------- malformed decks


def line_of(text: str, marker: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), start=1) if marker in line)


def check_error(path: Path, line: int, fragment: str, name: str | None = None) -> None:
    with pytest.raises(DeckError) as caught:
        read_deck(path)
    message = str(caught.value)
    assert (name or path.name) in message
    assert f":{line}:" in message and caught.value.line == line
    assert fragment in message


@pytest.mark.parametrize(
    ("old", "new", "marker", "fragment"),
    [
        ("2, 11000002, 11000003", "2, 11000002, 11000009", "2, 11000002, 11000009", "11000009"),
        ("type=DASHPOT2", "type=SPRINGA", "type=SPRINGA", "element type SPRINGA"),
        ("*Spring, elset=PADK", "*Spring, elset=PADX", "*Spring, elset=PADX", "'PADX'"),
        ("elset=rail, section", "elset=track, section", "elset=track, section", "'track'"),
        (" 1.2E8,", " 1.2E8x,", " 1.2E8x,", "bad number"),
        ("*Beam General", "*Tie, name=t\n*Beam General", "*Tie", "*TIE"),
        ("*Spring, elset=PADK\n3, 3", "*Spring, elset=PADK\n3,  2", "3,  2", "different dofs"),
        (
            "*Beam General Section, elset=rail, section=GENERAL",
            "*Beam Section, elset=rail, section=RECT",
            "*Beam Section",
            "unsupported section",
        ),
    ],
    ids=[
        "missing-node",
        "element-type",
        "spring-elset",
        "section-elset",
        "bad-number",
        "constraint",
        "spring-dofs",
        "beam-section",
    ],
)
def test_malformed_deck_names_file_and_line(tmp_path, old, new, marker, fragment):
    assert old in FOREIGN
    deck = FOREIGN.replace(old, new, 1)
    check_error(write_foreign(tmp_path, deck), line_of(deck, marker), fragment)


def test_bad_number_in_included_file_names_that_file(tmp_path):
    path = write_foreign(tmp_path)
    (tmp_path / "nodes.inp").write_text(NODES.replace("0.3, 0., 0.", "0.3, O.0, 0."))
    check_error(path, 3, "bad number 'O.0'", name="nodes.inp")


def test_missing_files(tmp_path):
    check_error(tmp_path / "absent.inp", 0, "does not exist")
    path = write_foreign(tmp_path, FOREIGN.replace("nodes.inp", "knots.inp"))
    check_error(path, line_of(FOREIGN, "*include"), "knots.inp")


def test_second_instance_is_refused(tmp_path):
    deck = FOREIGN.replace("*End Instance", "*End Instance\n*Instance, name=T2, part=TRACK", 1)
    check_error(write_foreign(tmp_path, deck), line_of(deck, "name=T2"), "single instance")


def test_bad_arguments():
    with pytest.raises(ValueError, match="element_formulation"):
        read_deck("x.inp", element_formulation="shell")


# ---------------------------------------------------------------------- atomic writes


def test_failed_write_leaves_no_partial_deck(tmp_path, monkeypatch):
    model = build_plain_line(PlainLineDesign(length=3.0))
    target = tmp_path / "model.inp"

    def broken(*args, **kwargs):
        yield "** half a bushing section"
        raise OSError("disk full")

    monkeypatch.setattr(writer_module, "_bushing_lines", broken)
    with pytest.raises(OSError, match="disk full"):
        write_deck(model, target)
    assert list(tmp_path.iterdir()) == []

    monkeypatch.undo()
    write_deck(model, target)
    before = target.read_text()
    monkeypatch.setattr(writer_module, "_bushing_lines", broken)
    with pytest.raises(OSError):
        write_deck(model, target)
    assert target.read_text() == before  # the old deck is intact
    assert [p.name for p in tmp_path.iterdir()] == ["model.inp"]


def test_failed_rename_cleans_up(tmp_path, monkeypatch):
    model = build_plain_line(PlainLineDesign(length=3.0))

    def refuse(src, dst):
        raise PermissionError("read-only target")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(PermissionError):
        write_deck(model, tmp_path / "model.inp")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "keyword", ["*CONNECTOR ELASTICITY, COMPONENT=3", "*CONNECTOR DAMPING, COMPONENT=3"]
)
def test_a_negative_bushing_value_is_a_deck_error_at_its_line(tmp_path, keyword):
    """A negative stiffness or damping makes the track unstable, not softer (issue 14, item 3):
    the reader names the file and the line, as the --set path does for its values."""
    model = build_plain_line(PlainLineDesign(length=3.0))
    text = write_deck(model, tmp_path / "d.inp").read_text()
    start = text.index(keyword)
    end = text.index("\n", text.index("\n", start) + 1)
    value_line = text[text.index("\n", start) + 1 : end]
    broken = text[: text.index("\n", start) + 1] + "-" + value_line + text[end:]
    path = tmp_path / "broken.inp"
    path.write_text(broken)
    check_error(path, line_of(broken, keyword), ">= 0")  # the line of the keyword


def test_a_negative_spring_is_a_deck_error(tmp_path):
    deck = FOREIGN.replace(
        "*Spring, elset=PADK\n3, 3\n 1.2E8,", "*Spring, elset=PADK\n3, 3\n -1.2E8,"
    )
    check_error(write_foreign(tmp_path, deck), line_of(deck, "*Spring, elset=PADK"), ">= 0")


# ---------------------------------------------------------------------- no model, no supports


@pytest.mark.parametrize(
    "text", ["", "\n\n", "** a comment only\n", "*HEADING\n", "*Heading\n title only\n"]
)
def test_an_empty_or_heading_only_deck_is_a_deck_error(tmp_path, text):
    """Issue 14, item 11: a deck without elements was a model of no dofs, and the first
    analysis ended in a ValueError far from the cause."""
    path = tmp_path / "empty.inp"
    path.write_text(text)
    check_error(path, 0, "the deck defines no model")


def test_nodes_without_elements_are_a_deck_error(tmp_path):
    path = tmp_path / "nodes_only.inp"
    path.write_text("*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n")
    check_error(path, 0, "no *ELEMENT")


@pytest.mark.parametrize(
    ("old", "new", "marker"),
    [
        ("11000002, 0.3, 0., 0.", "1234567890123456789012345, 0.3, 0., 0.", "12345678901234"),
        ("11000002, 0.3, 0., 0.", "0, 0.3, 0., 0.", "0, 0.3"),
        ("11000002, 0.3, 0., 0.", "-5, 0.3, 0., 0.", "-5, 0.3"),
    ],
    ids=["25-digits", "zero", "negative"],
)
def test_a_node_label_outside_the_ids_is_a_deck_error_at_its_line(tmp_path, old, new, marker):
    """A 25-digit label gave an OverflowError; zero and negative ones are no Abaqus labels."""
    path = write_foreign(tmp_path)
    nodes = NODES.replace(old, new)
    (tmp_path / "nodes.inp").write_text(nodes)
    check_error(path, line_of(nodes, marker), "outside 1", name="nodes.inp")


@pytest.mark.parametrize(
    ("old", "new", "marker", "fragment"),
    [
        ("2, 11000002, 11000003", "1234567890123456789012345, 11000002, 11000003",
         "1234567890123456789012345, 11000002", "element label"),
        ("TRACK-1.RAIL_NODES, 4,4", "TRACK-1.RAIL_NODES, --4,4", "--4", "bad *BOUNDARY dof"),
        ("TRACK-1.RAIL_NODES, 4,4", "TRACK-1.RAIL_NODES, 4,--4", "--4", "bad integer '--4'"),
        (" 11000001, 11000003, 1", " 11000001, 911000003, 1", "911000003", "more than 10,000,000"),
        ("density=7850.", "density=-7850.", "density=-7850.", "0 is required"),
        (" 0.00767, 5.1e-06", " 0., 5.1e-06", "*Beam General", "area A > 0"),
    ],
    ids=["element-label", "first-dof", "last-dof", "generate-range", "mass", "area"],
)  # fmt: skip
def test_out_of_range_numbers_are_deck_errors(tmp_path, old, new, marker, fragment):
    """Found by the fuzz test (tests/test_fuzz_decks.py): a doubled sign, a label typo that
    would generate 900 million set members, values whose products overflow (a NaN in K)."""
    assert old in FOREIGN
    deck = FOREIGN.replace(old, new, 1)
    check_error(write_foreign(tmp_path, deck), line_of(deck, marker), fragment)


def test_a_beam_whose_matrices_overflow_is_a_deck_error_at_its_line(tmp_path):
    """E = 1e308 on a 1 µm beam: 12 EI / L³ is beyond floating point, and K would hold inf."""
    deck = """\
*NODE
1, 0., 0., 0.
2, 1e-6, 0., 0.
*ELEMENT, TYPE=B31, ELSET=RAIL
7, 1, 2
*BEAM GENERAL SECTION, ELSET=RAIL, SECTION=GENERAL, DENSITY=7850.
0.00767, 5.1e-06, 0., 3.03e-05, 2.1e-06
0., 0., -1.
1e308, 4e307
*BOUNDARY
1, ENCASTRE
"""
    path = tmp_path / "stiff.inp"
    path.write_text(deck)
    check_error(path, line_of(deck, "7, 1, 2"), "beam element 7: its stiffness or mass overflows")
    path.write_text(deck.replace("1e308, 4e307", "2.1e11, 8.1e10"))
    assert np.isfinite(assemble(read_deck(path)).K.data).all()


def test_a_deck_without_supports_is_a_deck_error(tmp_path):
    """Issue 14, item 3: no *BOUNDARY and no bushing to ground with a stiffness: K is singular
    in every direction (a stiffness of roundoff, 4e-8 N/m, was reported)."""
    deck = FOREIGN[: FOREIGN.index("*Boundary")]  # the supports' ENCASTRE gone, and the rest
    check_error(write_foreign(tmp_path, deck), 0, "the model has no supports")
    # ground springs of zero stiffness hold nothing either
    grounded = deck.replace(
        "10, 11000001, 21000001\n11, 11000003, 21000002", "10, 11000001\n11, 11000003"
    )
    grounded = grounded.replace("Spring2,", "Spring1,").replace("3, 3\n 1.2E8,", "3\n 0.,")
    grounded = grounded.replace(
        "type=DASHPOT2, elset=padC\n20, 11000001, 21000001\n21, 21000002, 11000003\n",
        "type=DASHPOT2, elset=padC\n",
    )
    check_error(write_foreign(tmp_path, grounded), 0, "the model has no supports")
    model = read_deck(write_foreign(tmp_path, grounded.replace("3\n 0.,", "3\n 1.2E8,")))
    assert model.bushings.nodes[:, 1].tolist() == [-1, -1]  # springs to ground are supports


def test_latin1_bytes_in_a_deck_are_read_in_comments_and_an_error_in_numbers(tmp_path):
    """Decks are ASCII; a Latin-1 comment (Abaqus/CAE on Windows) must not stop the reading,
    a Latin-1 byte in a number is a bad number at its line."""
    path = write_foreign(tmp_path)
    path.write_bytes(
        FOREIGN.replace("** A two-element", "** V\xe4xel: a two-element").encode("latin-1")
    )
    assert read_deck(path).n_nodes == 5
    deck = FOREIGN.replace(" 1.2E8,", " 1.2\xb7E8,")
    path.write_bytes(deck.encode("latin-1"))
    check_error(path, line_of(deck, "1.2\xb7E8"), "bad number")

"""Design parameters: the paper's defaults (Tables A1, A3), TOML loading, validation messages."""

from __future__ import annotations

import dataclasses

import pytest

from turnout.design import Ballast, BeamSection, PlainLineDesign, RailPad, rail_60e1
from turnout.design.sections import sleeper_concrete
from turnout.design.track_base import MAX_MODEL_NODES
from turnout.design.turnout import TurnoutDesign
from turnout.errors import DeckError, InputError
from turnout.model import load_model

# ---------------------------------------------------------------------------------------------
# defaults = the paper's Appendix (values typed in from Tables A1 and A3, in SI units)


def test_rail_defaults_are_table_a1_60e1():
    rail = PlainLineDesign().rail
    assert rail.mass_per_length == 60.0  # kg/m
    assert rail.second_moment_vertical_axis == 5.1e-6  # I11, m^4 (lateral bending)
    assert rail.second_moment_horizontal_axis == 30.3e-6  # I22, m^4 (vertical bending)
    assert rail.shear_factor == 1.0  # Abaqus' default shear factor (Table A2)


def test_sleeper_defaults_are_table_a1():
    sleeper = PlainLineDesign().sleeper
    assert sleeper.mass_per_length == 131.0
    assert sleeper.second_moment_vertical_axis == 278e-6
    assert sleeper.second_moment_horizontal_axis == 224e-6


def test_rail_pad_defaults_are_table_a3():
    pad = PlainLineDesign().rail_pad
    assert pad.stiffness_vertical == 120e6  # N/m
    assert pad.stiffness_lateral == 25e6
    assert pad.damping_vertical == 25e3  # N s/m
    assert pad.damping_lateral == 10e3
    assert pad.stiffness_rotational == 100e3  # N m/rad
    assert pad.damping_rotational == 20.0  # N m s/rad


def test_ballast_defaults_are_table_a3():
    ballast = PlainLineDesign().ballast
    assert ballast.stiffness_vertical == 20e6  # N/m per m of sleeper
    assert ballast.stiffness_lateral == 10e6
    assert ballast.damping_vertical == 200e3
    assert ballast.damping_lateral == 100e3
    # "corresponds to a bed modulus of ~67 MN/m^3 and a sleeper base width of 0.3 m"
    assert ballast.stiffness_vertical / 0.3 == pytest.approx(67e6, rel=0.01)


def test_discretisation_defaults_are_table_a2():
    design = PlainLineDesign()
    assert design.sleeper_spacing == 0.6
    assert design.rail_elements_per_span == 4
    # "typical element length 0.15 m, four beam elements per sleeper span"
    assert design.sleeper_spacing / design.rail_elements_per_span == pytest.approx(0.15)
    assert design.sleeper_element_length == 0.125
    assert design.end_treatment == "free"


# ---------------------------------------------------------------------------------------------
# TOML


def write(tmp_path, text: str, name: str = "design.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_toml_nested_partial_override_keeps_other_defaults(tmp_path):
    path = write(
        tmp_path,
        """
length = 30.0
element_formulation = "b31"
[rail_pad]
stiffness_vertical = 200e6
[ballast]
damping_vertical = 150e3
[rail]
mass_per_length = 61.0
""",
    )
    design = PlainLineDesign.from_toml(path)
    default = PlainLineDesign()
    assert design.length == 30.0
    assert design.element_formulation == "b31"
    assert design.rail_pad == dataclasses.replace(default.rail_pad, stiffness_vertical=200e6)
    assert design.ballast == dataclasses.replace(default.ballast, damping_vertical=150e3)
    assert design.rail == dataclasses.replace(default.rail, mass_per_length=61.0)
    assert design.sleeper == default.sleeper
    assert design.sleeper_spacing == default.sleeper_spacing


def test_toml_empty_file_is_the_default(tmp_path):
    assert PlainLineDesign.from_toml(write(tmp_path, "")) == PlainLineDesign()


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("lenght = 30.0\n", "lenght"),
        ("[rail_pad]\nstiffnes_vertical = 1e8\n", "rail_pad.stiffnes_vertical"),
        ("[ballast]\nbed_modulus = 67e6\n", "ballast.bed_modulus"),
    ],
)
def test_toml_unknown_key_names_key_and_file(tmp_path, text, key):
    path = write(tmp_path, text, "typo.toml")
    with pytest.raises(InputError) as info:
        PlainLineDesign.from_toml(path)
    message = str(info.value)
    assert key in message
    assert str(path) in message


def test_toml_missing_file_and_bad_syntax(tmp_path):
    with pytest.raises(InputError, match=r"nothere\.toml"):
        PlainLineDesign.from_toml(tmp_path / "nothere.toml")
    path = write(tmp_path, "length = = 3\n", "broken.toml")
    with pytest.raises(InputError, match=r"broken\.toml"):
        PlainLineDesign.from_toml(path)


def test_toml_that_is_not_utf8_or_a_folder_is_one_error_naming_the_file(tmp_path):
    """Issue 14, item 11: a design saved as Latin-1 gave a UnicodeDecodeError traceback."""
    path = tmp_path / "latin1.toml"
    path.write_bytes("length = 30.0\n# Växel 1:15\n".encode("latin-1"))
    with pytest.raises(
        DeckError, match=r"latin1\.toml:2: not UTF-8 text \(byte 0xe4 at column 4\)"
    ):
        PlainLineDesign.from_toml(path)
    with pytest.raises(DeckError, match=r"latin1\.toml:2: not UTF-8"):
        load_model(str(path))
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(InputError, match=r"model = '.*folder\.toml' .*readable"):
        load_model(str(tmp_path / "folder.toml"))


@pytest.mark.parametrize(
    ("design", "changes", "parameter"),
    [
        (PlainLineDesign, {"length": 1e9}, "length"),
        (PlainLineDesign, {"sleeper_spacing": 1e-7}, "sleeper_spacing"),
        (PlainLineDesign, {"rail_elements_per_span": 10**8}, "rail_elements_per_span"),
        (PlainLineDesign, {"sleeper_element_length": 1e-9}, "sleeper_element_length"),
        (TurnoutDesign, {"extension_front": 1e8}, "extension_front"),
    ],
)
def test_a_design_too_big_to_mesh_is_refused_up_front(design, changes, parameter):
    """``--set length=1e9`` ran into a MemoryError while meshing (issue 14, item 11): the model
    size is estimated first and refused above the stated limit, naming the parameter."""
    with pytest.raises(InputError, match=rf"^{parameter} = .*at most 1,000,000 nodes"):
        design(**changes)
    assert MAX_MODEL_NODES == 1_000_000
    PlainLineDesign(length=10_000.0)  # 10 km of plain line (330,000 nodes) is a model


def test_toml_scalar_where_table_expected(tmp_path):
    path = write(tmp_path, "rail_pad = 120e6\n", "flat.toml")
    with pytest.raises(InputError, match="rail_pad"):
        PlainLineDesign.from_toml(path)


def test_toml_invalid_value_names_parameter_and_file(tmp_path):
    path = write(tmp_path, "[rail]\nmass_per_length = -60.0\n", "neg.toml")
    with pytest.raises(InputError) as info:
        PlainLineDesign.from_toml(path)
    assert "mass_per_length" in str(info.value)
    assert str(path) in str(info.value)
    assert "-60.0" in str(info.value)


@pytest.mark.parametrize("table", ["rail", "sleeper"])
def test_toml_invalid_nested_value_names_its_table(tmp_path, table):
    path = write(tmp_path, f"[{table}]\nmass_per_length = -1.0\n", "nested.toml")
    with pytest.raises(InputError, match=rf"{table}\.mass_per_length"):
        PlainLineDesign.from_toml(path)


# ---------------------------------------------------------------------------------------------
# validation: every bad value is an InputError whose message names the parameter and the value


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"length": 0.0}, "length"),
        ({"length": -30.0}, "length"),
        ({"length": float("nan")}, "length"),
        ({"length": 0.5}, "length"),  # less than two sleeper spans
        ({"sleeper_spacing": 0.0}, "sleeper_spacing"),
        ({"sleeper_spacing": -0.6}, "sleeper_spacing"),
        ({"rail_elements_per_span": 0}, "rail_elements_per_span"),
        ({"rail_elements_per_span": 2.5}, "rail_elements_per_span"),
        ({"sleeper_element_length": 0.0}, "sleeper_element_length"),
        ({"sleeper_length": -2.6}, "sleeper_length"),
        ({"sleeper_length": 1.4}, "sleeper_length"),  # shorter than the rail centre distance
        ({"sleeper_length": 1.507}, "sleeper_length"),  # equal to it
        ({"gauge": 0.0}, "gauge"),
        ({"element_formulation": "b32"}, "element_formulation"),
        ({"element_formulation": "Timoshenko"}, "element_formulation"),
        ({"end_treatment": "fixed"}, "end_treatment"),
    ],
)
def test_bad_design_values_raise_input_error_naming_the_parameter(kwargs, name):
    with pytest.raises(InputError) as info:
        PlainLineDesign(**kwargs)
    error = info.value
    assert isinstance(error, ValueError)
    assert name in error.parameter
    assert name in str(error)
    assert repr(next(iter(kwargs.values()))) in str(error)


@pytest.mark.parametrize(
    ("factory", "field"),
    [
        (RailPad, "stiffness_vertical"),
        (RailPad, "stiffness_lateral"),
        (RailPad, "damping_vertical"),
        (RailPad, "stiffness_rotational"),
        (Ballast, "stiffness_vertical"),
        (Ballast, "damping_lateral"),
    ],
)
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_bushing_values(factory, field, value):
    with pytest.raises(InputError, match=field):
        factory(**{field: value})


@pytest.mark.parametrize(
    "field",
    [
        "mass_per_length",
        "area",
        "second_moment_vertical_axis",
        "second_moment_horizontal_axis",
        "youngs_modulus",
        "shear_factor",
    ],
)
@pytest.mark.parametrize("value", [0.0, -5.0])
def test_non_positive_section_values(field, value):
    with pytest.raises(InputError, match=field):
        dataclasses.replace(rail_60e1(), **{field: value})


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: RailPad(stiffness_vertical="abc"), "stiffness_vertical"),
        (lambda: RailPad(stiffness_vertical=True), "stiffness_vertical"),
        (lambda: Ballast(damping_vertical="1e5"), "damping_vertical"),
        (lambda: dataclasses.replace(rail_60e1(), mass_per_length="60"), "mass_per_length"),
        (lambda: PlainLineDesign(length="30"), "length"),
    ],
)
def test_non_numeric_values_raise_input_error(build, name):
    with pytest.raises(InputError, match=name):
        build()


@pytest.mark.parametrize("value", ["no", "false", 0.0])
def test_lumped_mass_must_be_a_bool(value):
    with pytest.raises(InputError, match="lumped_mass"):
        PlainLineDesign(lumped_mass=value)


def test_poissons_ratio_bounds():
    with pytest.raises(InputError, match="poissons_ratio"):
        dataclasses.replace(sleeper_concrete(), poissons_ratio=0.5)


def test_sections_derived_quantities():
    rail = rail_60e1()
    assert rail.shear_modulus == pytest.approx(210e9 / 2.6, rel=1e-15)
    assert rail.density == pytest.approx(60.0 / 7.67e-3, rel=1e-15)
    crossing = rail.scaled("crossing", 3.0)  # Table A1: three times 60E1
    assert isinstance(crossing, BeamSection)
    assert crossing.mass_per_length == pytest.approx(180.0)
    assert crossing.second_moment_vertical_axis == pytest.approx(3 * 5.1e-6)
    assert crossing.second_moment_horizontal_axis == pytest.approx(3 * 30.3e-6)
    assert crossing.density == pytest.approx(rail.density)


def test_n_sleepers_and_rail_centre_distance():
    design = PlainLineDesign(length=30.0)
    assert design.n_sleepers == 50
    assert design.rail_centre_distance == pytest.approx(1.435 + 0.072)

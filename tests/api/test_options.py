"""Typed formulation options: checked on construction, read from tables and keywords with the
nearest known name for an unknown one, mapped onto the formulations' constructors."""

from __future__ import annotations

import inspect
import json

import numpy as np
import pytest

import turnout
from turnout.errors import InputError
from turnout.simulation.case import Case, case_from_dict
from turnout.track.corunning_wheelset import WheelsetCoRunning
from turnout.track.options import (
    OPTION_TYPES,
    CoRunningOptions,
    CoSimOptions,
    FEOptions,
    ModalComplexOptions,
    ModalOptions,
)
from turnout.track.registry import (
    FORMULATIONS,
    formulation_class,
    frequency_formulations,
    options_for,
    options_type,
)


def test_one_list_of_names_in_the_papers_order():
    assert FORMULATIONS == ("fe", "cosim", "modal", "modal-complex", "corunning")
    assert turnout.FORMULATIONS is FORMULATIONS
    for name, cls in zip(FORMULATIONS, OPTION_TYPES, strict=True):
        assert cls.formulation == name and options_type(name) is cls
        assert formulation_class(name).name == name
    assert frequency_formulations() == ("fe", "modal", "modal-complex", "corunning")


@pytest.mark.parametrize("name", FORMULATIONS)
def test_the_options_map_onto_the_constructor(name):
    accepted = inspect.signature(formulation_class(name).__init__).parameters
    kwargs = options_for(name, {"variant": "chains"} if name == "corunning" else None).kwargs()
    kwargs.pop("variant", None)  # co-running's registry factory takes it: the class it builds
    assert set(kwargs) <= set(accepted), set(kwargs) - set(accepted)
    assert "matrices" in accepted  # build_formulation passes the assembled model's


def test_the_corunning_section_options_map_onto_its_constructor():
    accepted = inspect.signature(WheelsetCoRunning.__init__).parameters
    kwargs = CoRunningOptions().kwargs()
    assert kwargs.pop("variant") == "section" and kwargs["fmax_hz"] == 2000.0
    assert set(kwargs) <= set(accepted), set(kwargs) - set(accepted)
    assert CoRunningOptions(variant="chains").kwargs()["fmax_hz"] == 1000.0
    assert CoRunningOptions().for_points().variant == "chains"
    with pytest.raises(InputError, match="variant"):
        CoRunningOptions(variant="section-per-rail")
    with pytest.raises(InputError, match="tuning"):
        CoRunningOptions(tuning="zone")


def test_an_unknown_option_names_the_nearest_known_one():
    with pytest.raises(InputError, match=r"cutoff_hz.*did you mean 'modal_cutoff_hz'"):
        ModalOptions.from_dict({"cutoff_hz": 750.0})
    with pytest.raises(InputError, match=r"track\.options\.cuttoff_hz.*'modal_cutoff_hz'"):
        case_from_dict({"track": {"formulation": "modal", "options": {"cuttoff_hz": 750.0}}})
    with pytest.raises(InputError, match=r"placment.*did you mean 'placement'"):
        Case(formulation="cosim").with_options(placment="inline")
    # keywords of the façade go the same way, before anything is built
    with pytest.raises(InputError, match=r"did you mean 'modal_cutoff_hz'"):
        turnout.Simulation(Case(), "modal", cutoff_hz=750)


@pytest.mark.parametrize(
    ("make", "parameter"),
    [
        (lambda: ModalOptions(modal_cutoff_hz=-1.0), "modal_cutoff_hz"),
        (lambda: ModalOptions(modal_cutoff_hz="high"), "modal_cutoff_hz"),
        (lambda: ModalOptions(damping_ratio=(1.0, -0.1)), "damping_ratio"),
        (lambda: ModalOptions(damping_frequency_hz=(2000.0, 50.0)), "damping_frequency_hz"),
        (lambda: ModalComplexOptions(coupling_hz=0.0), "coupling_hz"),
        (lambda: CoSimOptions(placement="remote"), "placement"),
        (lambda: CoSimOptions(timeout_s=0), "timeout_s"),
        (lambda: CoSimOptions(start_method="fork"), "start_method"),
        (lambda: FEOptions(integrator="euler"), "integrator"),
        (lambda: FEOptions(integrator="hht", integrator_parameter=0.5), "integrator_parameter"),
        (lambda: FEOptions(integrator_parameter=0.1), "integrator_parameter"),  # newmark
        (lambda: CoRunningOptions(fmin_hz=500.0, fmax_hz=100.0), "fmax_hz"),
        (lambda: CoRunningOptions(n_frequencies=0), "n_frequencies"),
        (lambda: CoRunningOptions(rails="left_rail"), "rails"),
        (lambda: CoRunningOptions(positions=[1.0, np.nan]), "positions"),
        (lambda: CoRunningOptions(positions={"left_rail": []}), "positions.left_rail"),
    ],
)
def test_a_bad_value_names_the_option(make, parameter):
    with pytest.raises(InputError) as error:
        make()
    assert error.value.parameter == parameter


def test_a_table_names_where_the_bad_value_is():
    with pytest.raises(InputError, match=r"^track\.options\.modal_cutoff_hz = -5"):
        Case(formulation="modal", options={"modal_cutoff_hz": -5})
    with pytest.raises(InputError, match=r"track\.options.*FEOptions"):
        Case(formulation="fe", options=ModalOptions())


def test_values_are_normalised_and_round_trip():
    options = CoRunningOptions(
        variant="chains", rails=["left_rail"], positions={"left_rail": np.arange(3.0)}
    )
    assert options.rails == ("left_rail",) and options.positions == {"left_rail": (0.0, 1.0, 2.0)}
    assert CoRunningOptions.from_dict(options.to_dict()) == options
    json.dumps(options.to_dict())
    kwargs = options.kwargs()
    assert kwargs["rails"] == ["left_rail"]
    np.testing.assert_array_equal(kwargs["positions"]["left_rail"], [0.0, 1.0, 2.0])
    modal = ModalComplexOptions(modal_cutoff_hz=750, coupling_hz=500)
    assert modal.kwargs()["cutoff_hz"] == 750.0 and modal.kwargs()["coupling_hz"] == 500.0
    assert modal.modes_below_hz == 750.0 and FEOptions().modes_below_hz is None
    assert modal.with_changes(modal_cutoff_hz=2000).modal_cutoff_hz == 2000.0


def test_corunning_is_tuned_where_told_else_along_the_rails_given():
    chains = CoRunningOptions(variant="chains")
    filled = chains.along(["left_rail", "right_rail"], {"left_rail": [1.0, 2.0]})
    assert filled.rails == ("left_rail",) and filled.positions == {"left_rail": (1.0, 2.0)}
    mine = CoRunningOptions(variant="chains", positions=(5.0,))
    assert mine.along(["left_rail"], {"left_rail": [1.0]}) is mine
    assert chains.along(["left_rail"]).rails == ("left_rail",)
    assert FEOptions().along(["left_rail"]) == FEOptions()
    slots = object()  # the section takes the route's slots, and nothing else from along()
    section = CoRunningOptions().along(["left_rail"], {"left_rail": [1.0]}, slots)
    assert (
        section.slots is slots
        and section.rails is None
        and section.to_dict() == (CoRunningOptions().to_dict())
    )


def test_the_case_holds_typed_options():
    case = case_from_dict(
        {"track": {"formulation": "modal-complex", "options": {"modal_cutoff_hz": 750.0}}}
    )
    assert case.options == ModalComplexOptions(modal_cutoff_hz=750.0)
    assert case.with_options(coupling_hz=500).options.coupling_hz == 500.0
    assert case.with_formulation("modal").options == ModalOptions()
    assert Case().options == FEOptions()
    assert json.loads(json.dumps(case.to_dict()))["options"]["modal_cutoff_hz"] == 750.0
    with pytest.raises(InputError, match=r"track\.formulation"):
        case.with_formulation("abaqus")

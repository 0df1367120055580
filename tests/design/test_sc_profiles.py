"""The assumed switch and crossing rail geometry's parameters (ScProfiles) are validated."""

from __future__ import annotations

import pytest

from turnout.design.sc_profiles import ScProfiles
from turnout.errors import InputError


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"switch_toe_lowering": -0.001}, "switch_toe_lowering"),
        ({"switch_toe_width": 0.0}, "switch_toe_width"),
        ({"switch_full_height_width": 0.005}, "switch_full_height_width"),
        ({"transition": "spline"}, "transition"),
        ({"inclination": 0.05}, "inclination"),
        ({"check_flangeway": float("nan")}, "check_flangeway"),
        ({"check_corner_radius": 0.03}, "check_corner_radius"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"nose_tip_lowering": "20"}, "nose_tip_lowering"),
    ],
)
def test_parameters_are_validated(kwargs: dict[str, object], parameter: str) -> None:
    with pytest.raises(InputError) as error:
        ScProfiles(**kwargs)  # type: ignore[arg-type]
    assert error.value.parameter == parameter

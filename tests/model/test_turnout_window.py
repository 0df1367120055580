"""A turnout model of one stretch (the design's ``window``): the whole layout's rail bodies,
sleepers, sections and node ids there, cut at the window's ends."""

from __future__ import annotations

import numpy as np
import pytest

from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.model import load_model
from turnout.model.turnout import build_turnout


@pytest.fixture(scope="module")
def whole():
    return build_turnout(TurnoutDesign())


def test_the_crossing_panel_alone_is_the_whole_models_stretch(whole) -> None:
    part = load_model("turnout", {"extension_front": 0.0, "window": [21.1, 53.9]})
    assert part.coords[:, 0].min() == pytest.approx(21.0)  # rounded to whole sleeper spans
    assert part.coords[:, 0].max() == pytest.approx(54.0)
    assert not {"front_left_rail", "straight_switch_rail"} & set(part.rail_names)
    assert {"crossing_rail", "through_wing_rail", "through_check_rail"} <= set(part.rail_names)
    assert part.named_nodes == {"crossing": whole.named_nodes["crossing"]}  # the switch's is out
    for name in part.rail_names:
        nodes, full = part.rail(name).nodes, whole.rail(name).nodes
        inside = (whole.coords[full, 0] >= 21.0 - 1e-9) & (whole.coords[full, 0] <= 54.0 + 1e-9)
        np.testing.assert_allclose(part.coords[nodes], whole.coords[full][inside])
        # the node ids too, but for a first node the whole model shares with a body now cut
        # out (the closure rail's with the switch rail at the heel, 21 m)
        np.testing.assert_array_equal(part.node_ids[nodes][1:], whole.node_ids[full][inside][1:])
    # the crossing rail still continues the closure rail: one node at the weld
    assert part.rail("crossing_rail").nodes[0] == part.rail("straight_closure_rail").nodes[-1]
    # rails end half a span beyond the outermost sleepers, as at the whole model's ends
    sleepers = [b for b in part.bodies.values() if b.kind == "sleeper"]
    xs = sorted(float(part.coords[b.nodes[0], 0]) for b in sleepers)
    assert (xs[0], xs[-1]) == pytest.approx((21.3, 53.7))


def test_a_window_is_checked() -> None:
    with pytest.raises(InputError, match="window"):
        TurnoutDesign(window=(5.0, 5.1))
    with pytest.raises(InputError, match="window"):
        TurnoutDesign(window=(1.0, 2.0, 3.0))  # type: ignore[arg-type]
    with pytest.raises(InputError, match="window"):
        build_turnout(TurnoutDesign(extension_front=0.0, window=(-30.0, -20.0)))

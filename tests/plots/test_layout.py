"""Layout figure (top view, Figure A1): PNG written atomically, and no figure left open."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from turnout.design import PlainLineDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model import build_plain_line, build_turnout
from turnout.plots import save_png
from turnout.plots.layout import is_turnout, panel_extent, plot_layout


@pytest.fixture(scope="module")
def turnout() -> FEModel:
    return build_turnout()


@pytest.fixture(scope="module")
def plain() -> FEModel:
    return build_plain_line(PlainLineDesign(length=12.0))


def assert_png(path: Path) -> np.ndarray:
    assert path.is_file() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary left behind
    image = matplotlib.image.imread(path)
    assert image[..., :3].std() > 0.05  # not blank
    return image


def test_turnout_layout_has_two_stacked_panels(tmp_path: Path, turnout: FEModel) -> None:
    open_before = plt.get_fignums()
    path = save_png(plot_layout(turnout), tmp_path / "layout.png")
    assert path == tmp_path / "layout.png"
    image = assert_png(path)
    height, width = image.shape[:2]
    assert width == 2250 and height > width * 0.7  # two panels, stacked
    assert plt.get_fignums() == open_before


def test_panels_of_a_turnout(turnout: FEModel) -> None:
    assert is_turnout(turnout)
    assert panel_extent(turnout, "switch") == (-2.0, 25.0)
    assert panel_extent(turnout, "crossing") == (38.0, 62.0)
    assert panel_extent(turnout, (40, 50)) == (40.0, 50.0)


def test_plain_line_layout_is_one_panel(tmp_path: Path, plain: FEModel) -> None:
    open_before = plt.get_fignums()
    image = assert_png(save_png(plot_layout(plain), tmp_path / "plain.png"))
    assert image.shape[0] < 0.5 * image.shape[1]  # one panel
    assert plt.get_fignums() == open_before
    assert not is_turnout(plain)


def test_whole_turnout_and_explicit_panels(tmp_path: Path, turnout: FEModel) -> None:
    one = assert_png(save_png(plot_layout(turnout, panels=None), tmp_path / "a" / "whole.png"))
    figure = Figure(figsize=(15.0, 12.0))
    assert plot_layout(turnout, fig=figure, panels=["all", (44, 52)]) is figure
    three = assert_png(save_png(figure, tmp_path / "b" / "three.png"))
    assert one.shape[0] < three.shape[0]


def test_bad_panels_are_refused(tmp_path: Path, plain: FEModel, turnout: FEModel) -> None:
    with pytest.raises(InputError, match="panels"):
        plot_layout(plain, panels=["switch"])  # no turnout
    with pytest.raises(InputError, match="panels"):
        plot_layout(turnout, panels=["nose"])
    with pytest.raises(InputError, match="panels"):
        plot_layout(turnout, panels=[(5.0, 1.0)])
    with pytest.raises(InputError, match="panels"):
        plot_layout(turnout, panels=[])
    assert list(tmp_path.iterdir()) == []

"""Figures: drawn on the axes or figure given (else their own), PNG files written atomically,
valid, and no figure left open."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from turnout.analysis.receptance import Receptance
from turnout.analysis.static import TrackStiffness
from turnout.errors import InputError
from turnout.plots import plot_receptance, plot_stiffness, save_png
from turnout.plots.damping import plot_damping_law
from turnout.results import receptance_dataset
from turnout.track.damping import ModalDampingLaw

LABELS = ("left_rail:6.3:z", "left_rail:6:z")


def make_receptance() -> Receptance:
    f = np.geomspace(10.0, 2000.0, 50)
    omega = 2 * np.pi * f
    point = 1.0 / (6e7 - 200.0 * omega**2 + 1j * 2e4 * omega)  # a damped single resonance
    values = np.zeros((f.size, 2, 2), dtype=complex)
    values[:, 0, 0], values[:, 1, 1] = point, 1.05 * point
    values[:, 0, 1] = values[:, 1, 0] = 0.5 * point
    return Receptance(f, values, LABELS, LABELS)


def assert_png(path: Path, width_px: int, height_px: int) -> None:
    assert path.is_file() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert matplotlib.image.imread(path).shape[:2] == (height_px, width_px)
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary left behind


@pytest.mark.parametrize("xscale", ["linear", "log"])
def test_plot_receptance_writes_png_and_closes(tmp_path: Path, xscale: str) -> None:
    open_before = plt.get_fignums()
    figure = plot_receptance(make_receptance(), title="test", xscale=xscale)
    path = save_png(figure, tmp_path / "r.png")
    assert path == tmp_path / "r.png"
    assert_png(path, 1050, 900)
    assert plt.get_fignums() == open_before


def test_plot_receptance_from_dataset_and_selected_points(tmp_path: Path) -> None:
    ds = receptance_dataset(make_receptance())
    assert_png(save_png(plot_receptance(ds, points=[LABELS[1]]), tmp_path / "r.png"), 1050, 900)


def test_plot_receptance_rejects_bad_options(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="xscale"):
        plot_receptance(make_receptance(), xscale="symlog")
    with pytest.raises(InputError, match="points"):
        plot_receptance(make_receptance(), points=["nowhere"])
    assert list(tmp_path.iterdir()) == []


def test_plot_stiffness_writes_png_and_closes(tmp_path: Path) -> None:
    x = np.linspace(0.3, 11.7, 39)
    ts = TrackStiffness("left_rail", "z", x, 6e7 + 1e6 * np.cos(2 * np.pi * x / 0.6))
    open_before = plt.get_fignums()
    assert_png(save_png(plot_stiffness(ts), tmp_path / "sub" / "k.png"), 1200, 525)
    assert plt.get_fignums() == open_before


def test_figures_draw_on_the_axes_or_figure_given() -> None:
    x = np.linspace(0.3, 11.7, 39)
    ts = TrackStiffness("left_rail", "z", x, 6e7 + 1e6 * np.cos(2 * np.pi * x / 0.6))
    figure = Figure()
    left, right = figure.subplots(1, 2)
    assert plot_stiffness(ts, ax=left) is figure
    assert plot_damping_law(ModalDampingLaw(), ax=right) is figure
    assert left.get_lines() and right.get_lines()
    other = Figure()
    assert plot_receptance(make_receptance(), fig=other) is other
    assert len(other.axes) == 2

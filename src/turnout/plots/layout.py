"""Layout figure: a top view of the model's rails and sleepers with body names (Figure A1).

The plan is drawn as seen from above with x (along the track, the facing direction) to the
right. The model's y axis is positive to the right in the facing direction (z points down), so
y increases *downwards* on the page and a right-hand turnout's diverging route curves down. The
lateral axis is stretched (the aspect is not equal) so that rails a few centimetres apart can be
told apart; the crossing panel of a turnout gets an inset that zooms on the crossing nose.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backend_bases import RendererBase
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.transforms import Bbox
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.plots._common import figure_of

PanelSpec = str | tuple[float, float]
TURNOUT_PANELS: tuple[str, ...] = ("switch", "crossing")
"""Named panels of a turnout: the switch panel and the crossing panel."""
SLEEPER_LABEL_EVERY = 10
"""Every how many sleepers a sleeper number is written (and sleeper 1)."""

_TURNOUT_BODIES = ("straight_stock_rail", "straight_switch_rail", "through_wing_rail")
_CHECK = "check"  # rails with this in their name overlap a stock rail: drawn as a wide band
# distinct qualitative colours (tab10, then darker extras), so neighbouring rails differ
_PALETTE = (
    "#1f77b4",  # blue
    "#ff7f0e",  # orange
    "#2ca02c",  # green
    "#d62728",  # red
    "#9467bd",  # purple
    "#8c564b",  # brown
    "#e377c2",  # pink
    "#17becf",  # cyan
    "#bcbd22",  # olive
    "#ff00ff",  # magenta
    "#000080",  # navy
    "#b8860b",  # dark goldenrod
    "#008080",  # teal
    "#800000",  # maroon
    "#2f4f4f",  # dark slate
    "#7f7f7f",  # grey
    "#00c86e",  # spring green
    "#6a5acd",  # slate blue
)
# a fixed colour per body code, so that a rail keeps its colour whatever else the design has
_CODE_COLOURS = dict(
    zip(
        (11, 12, 21, 22, 23, 24, 26, 27, 28, 29, 25, 30, 31, 32, 33, 13, 14), _PALETTE, strict=False
    )
)
_INSET = (0.05, 0.04, 0.36, 0.36)  # crossing nose inset: left, bottom, width, height (axes)
Colour = tuple[float, float, float]


@dataclass(frozen=True)
class _Rail:
    name: str
    code: int
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    colour: str
    overlapping: bool

    def visible_range(self, x0: float, x1: float) -> tuple[float, float] | None:
        lo, hi = max(x0, float(self.x[0])), min(x1, float(self.x[-1]))
        return (lo, hi) if hi > lo else None


@dataclass
class _Label:
    text: str
    x: NDArray[np.float64]  # candidate anchors along the item (data coordinates)
    y: NDArray[np.float64]
    colour: Colour
    anchor_weight: float  # penalty per step away from the preferred (first) anchor


def is_turnout(model: FEModel) -> bool:
    """Whether ``model`` has the bodies of a turnout (switch and crossing panels)."""
    return all(name in model.bodies for name in _TURNOUT_BODIES)


def _ends(model: FEModel, name: str) -> tuple[float, float]:
    nodes = model.bodies[name].nodes
    return float(model.coords[nodes[0], 0]), float(model.coords[nodes[-1], 0])


def panel_extent(model: FEModel, panel: PanelSpec) -> tuple[float, float]:
    """x range [m] of a panel: ``"switch"``, ``"crossing"``, ``"all"`` or an (x0, x1) pair.

    The switch panel runs from 2 m before the switch toe to 4 m past the switch rail heel, the
    crossing panel from 8 m before the crossing throat to the turnout end (whole metres).
    """
    if not isinstance(panel, str):
        try:
            x0, x1 = (float(v) for v in panel)
        except (TypeError, ValueError):
            raise InputError("panels", panel, "a panel name or an (x0, x1) pair [m]") from None
        if not (math.isfinite(x0) and math.isfinite(x1) and x0 < x1):
            raise InputError("panels", panel, "an (x0, x1) pair with x0 < x1 [m]")
        return x0, x1
    x = model.coords[:, 0]
    if panel == "all":
        return float(x.min()) - 1.0, float(x.max()) + 1.0
    if panel not in TURNOUT_PANELS:
        raise InputError("panels", panel, "switch, crossing, all or an (x0, x1) pair [m]")
    if not is_turnout(model):
        raise InputError("panels", panel, "'all' or an (x0, x1) pair: the model is no turnout")
    if panel == "switch":
        toe, heel = _ends(model, "straight_switch_rail")
        return float(math.floor(toe - 2.0)), float(math.ceil(heel + 4.0))
    throat = _ends(model, "through_wing_rail")[0]
    end = _ends(model, "straight_stock_rail")[1]
    return float(math.floor(throat - 8.0)), float(math.ceil(end))


def plot_layout(
    model: FEModel,
    *,
    fig: Figure | None = None,
    panels: Sequence[PanelSpec] | Literal["auto"] | None = "auto",
    title: str | None = None,
) -> Figure:
    """Top view of the rails (one colour and label each) and sleepers (grey), on ``fig`` (else
    a new figure, sized to the panels); returns the figure.

    ``panels``: ``"auto"`` draws a turnout's switch and crossing panels stacked (Figure A1) and
    any other model in one panel; None draws the whole model in one panel; otherwise a sequence
    of panel names (``switch``, ``crossing``, ``all``) or (x0, x1) ranges [m]. A crossing panel
    gets an inset zoomed on the crossing nose. The named nodes (``switch``, ``crossing``) are
    marked and labelled with their ids, the sleepers numbered every tenth.
    """
    if isinstance(panels, str):
        if panels != "auto":
            raise InputError("panels", panels, "'auto', None or a sequence of panels")
        specs: list[PanelSpec] = list(TURNOUT_PANELS) if is_turnout(model) else ["all"]
    elif panels is None:
        specs = ["all"]
    else:
        specs = list(panels)
        if not specs:
            raise InputError("panels", panels, "at least one panel")
    extents = [panel_extent(model, spec) for spec in specs]
    rails = _rails(model)
    if not rails:
        raise InputError("model", model.name, "a model with rail bodies")
    zooms = [spec == "crossing" for spec in specs]
    ratios = [1.3 if zoom else 1.0 for zoom in zooms]

    figure = figure_of(fig, (15.0, 4.9 * sum(ratios) + 1.0))
    grid = figure.subplots(len(specs), 1, squeeze=False, gridspec_kw={"height_ratios": ratios})
    axes_list: list[Axes] = list(grid[:, 0])
    insets: list[tuple[Axes, Axes, tuple[float, float]] | None] = []
    for index, (axes, spec, extent) in enumerate(zip(axes_list, specs, extents, strict=True)):
        zoom = _nose_extent(model) if zooms[index] else None
        _draw_panel(axes, model, rails, extent, _panel_title(spec, extent), zoom is not None)
        if zoom is None:
            insets.append(None)
            continue
        inset = axes.inset_axes(_INSET)
        _draw_rails(inset, model, rails, zoom[0], sleeper_width=2.0, marker_size=7)
        inset.set_xlim(*zoom[0])
        inset.set_ylim(zoom[1][1], zoom[1][0])  # y downwards
        inset.tick_params(labelsize="small")
        inset.set_title("crossing nose (the boxed area; labels: body codes)", fontsize="medium")
        inset.grid(True, alpha=0.25, linewidth=0.5)
        indicator: Any = axes.indicate_inset_zoom(inset, edgecolor="0.35", alpha=0.9)
        # matplotlib ≥ 3.10 returns an InsetIndicator, older ones (rectangle, connectors)
        connectors = getattr(indicator, "connectors", None)
        if connectors is None and isinstance(indicator, tuple):
            connectors = indicator[1]
        for connector in connectors or ():  # lines across the panel would cross labels
            connector.set_visible(False)
        insets.append((axes, inset, zoom[0]))
    _coordinate_triad(axes_list[0])
    figure.suptitle(title or _default_title(model), fontsize="x-large")
    note = (
        "Rails: one colour each, ticks at the body ends, labelled body name (code; node id = code"
        " × 10⁶ + index). Sleepers: grey, numbered."
    )
    if is_turnout(model):
        note += (
            " Closed switch rails lie on the stock rails at the toe and the check rails (wide"
            " bands) overlap the stock rails, as in the model."
        )
    figure.text(
        0.01,
        0.005,
        note,
        fontsize="small",
        color="0.3",
        va="bottom",
    )
    engine = figure.get_layout_engine()
    if isinstance(engine, ConstrainedLayoutEngine):
        engine.set(rect=(0.0, 0.025, 1.0, 0.975))  # room for the note at the bottom
    # settle the layout once, then freeze it: the labels are placed in display coordinates
    figure.draw_without_rendering()
    figure.set_layout_engine("none")
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]
    for axes, extent, inset_info in zip(axes_list, extents, insets, strict=True):
        blocked = [_triad_box(axes, renderer)] if axes is axes_list[0] else []
        if inset_info is not None:
            box = inset_info[1].get_tightbbox(renderer)
            if box is not None:
                blocked.append(box.expanded(1.02, 1.02))
        blocked += _sleeper_numbers(axes, model, extent, renderer)
        labels = _node_labels(model, extent, long=True) + _rail_labels(rails, extent, long=True)
        _place_labels(axes, labels, rails, extent, renderer, blocked)
        if inset_info is not None:
            _, inset, zoom_x = inset_info
            labels = _node_labels(model, zoom_x, long=False)
            labels += _rail_labels(rails, zoom_x, long=False)
            _place_labels(inset, labels, rails, zoom_x, renderer, [], fontsize="medium")
    return figure


def _default_title(model: FEModel) -> str:
    n_sleepers = sum(1 for body in model.bodies.values() if body.kind == "sleeper")
    return (
        f"{model.name}: top view of the FE model, {len(model.rail_names)} rail bodies and "
        f"{n_sleepers} sleepers"
    )


def _panel_title(spec: PanelSpec, extent: tuple[float, float]) -> str:
    names = {"switch": "switch panel", "crossing": "crossing panel", "all": "whole model"}
    name = names.get(spec, "panel") if isinstance(spec, str) else "panel"
    return f"{name}, x = {extent[0]:g} … {extent[1]:g} m"


def _rails(model: FEModel) -> list[_Rail]:
    rails = []
    for index, name in enumerate(model.rail_names):
        body = model.bodies[name]
        xy = model.coords[body.nodes, :2]
        order = np.argsort(xy[:, 0], kind="stable")
        rails.append(
            _Rail(
                name=name,
                code=body.code,
                x=xy[order, 0],
                y=xy[order, 1],
                colour=_CODE_COLOURS.get(body.code, _PALETTE[index % len(_PALETTE)]),
                overlapping=_CHECK in name,
            )
        )
    return rails


def _nose_extent(model: FEModel) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """(x range, y range) [m] around the crossing nose: wing rails and the crossing rail."""
    names = ("through_wing_rail", "diverging_wing_rail", "crossing_rail")
    if not all(name in model.bodies for name in names):
        return None
    start, end = _ends(model, "through_wing_rail")
    x0, x1 = start - 0.8, end + 1.6
    ys = []
    for name in names:
        xy = model.coords[model.bodies[name].nodes, :2]
        ys.append(xy[(xy[:, 0] >= x0) & (xy[:, 0] <= x1), 1])
    y = np.concatenate(ys)
    pad = 0.35 * float(y.max() - y.min()) + 0.05
    return (x0, x1), (float(y.min()) - pad, float(y.max()) + pad)


def _sleepers(model: FEModel, x0: float, x1: float) -> Iterable[tuple[str, float, float, float]]:
    """(name, x, y min, y max) of every sleeper between x0 and x1."""
    for body in model.bodies.values():
        if body.kind != "sleeper":
            continue
        xy = model.coords[body.nodes, :2]
        if x0 <= xy[0, 0] <= x1:
            yield body.name, float(xy[0, 0]), float(xy[:, 1].min()), float(xy[:, 1].max())


def _draw_rails(
    axes: Axes,
    model: FEModel,
    rails: list[_Rail],
    extent: tuple[float, float],
    *,
    sleeper_width: float,
    marker_size: float,
) -> list[NDArray[np.float64]]:
    """Sleepers, rails and named nodes; returns the y of everything drawn in the x range."""
    x0, x1 = extent
    seen: list[NDArray[np.float64]] = []
    for _, x, y_min, y_max in _sleepers(model, x0, x1):
        axes.plot(
            [x, x],
            [y_min, y_max],
            color="0.75",
            linewidth=sleeper_width,
            solid_capstyle="butt",
            zorder=1,
        )
        seen.append(np.array([y_min, y_max]))
    for rail in rails:
        if rail.visible_range(x0, x1) is None:
            continue
        inside = (rail.x >= x0) & (rail.x <= x1)
        if inside.any():
            seen.append(rail.y[inside])
        if rail.overlapping:  # a check rail on top of a stock rail: a translucent wide band
            axes.plot(rail.x, rail.y, color=rail.colour, linewidth=9.0, alpha=0.4, zorder=2)
        else:
            axes.plot(rail.x, rail.y, color=rail.colour, linewidth=2.2, zorder=3)
        axes.plot(
            rail.x[[0, -1]], rail.y[[0, -1]], "|", color=rail.colour, ms=10, mew=1.8, zorder=4
        )
    for node in model.named_nodes.values():
        x, y = model.coords[model.node_row(node), :2]
        if x0 <= x <= x1:
            axes.plot([x], [y], "o", ms=marker_size, mfc="black", mec="white", mew=1.5, zorder=6)
    return seen


def _draw_panel(
    axes: Axes,
    model: FEModel,
    rails: list[_Rail],
    extent: tuple[float, float],
    title: str,
    room_for_inset: bool,
) -> None:
    seen = _draw_rails(axes, model, rails, extent, sleeper_width=1.1, marker_size=8)
    y = np.concatenate(seen) if seen else np.array([-1.0, 1.0])
    span = max(float(y.max() - y.min()), 1.0)
    top, bottom = float(y.min()) - 0.3 * span, float(y.max()) + 0.28 * span
    x0, x1 = extent
    if room_for_inset:
        # the inset sits in the lower left corner: push the lower limit until it is free there
        left, low, width, height = _INSET
        xa, xb = x0 + (left - 0.01) * (x1 - x0), x0 + (left + width + 0.01) * (x1 - x0)
        obstacles = [rail.y[(rail.x >= xa) & (rail.x <= xb)] for rail in rails]
        obstacles += [np.array([y_max]) for _, _, _, y_max in _sleepers(model, xa, xb)]
        y_obstacle = max((float(o.max()) for o in obstacles if o.size), default=top)
        f = low + height + 0.1  # inset top plus room for labels below the obstacle
        bottom = max(bottom, (y_obstacle - f * top) / (1.0 - f))
    axes.set_xlim(x0, x1)
    axes.set_ylim(bottom, top)  # y downwards
    step = 0.5 if span <= 2.5 else 1.0 if span <= 6.0 else 2.0
    lo, hi = step * math.floor(float(y.min()) / step), step * math.ceil(float(y.max()) / step)
    axes.set_yticks(np.arange(lo, hi + 0.5 * step, step))  # no ticks in the empty margins
    axes.set_xlabel("x along the track (facing direction) [m]")
    axes.set_ylabel("y lateral [m]\n(positive to the right, drawn downwards)")
    axes.grid(True, alpha=0.25, linewidth=0.5)
    axes.set_title(title, loc="left", fontsize="large")


def _sleeper_number(name: str) -> str | None:
    match = re.fullmatch(r"(front_|rear_)?sleeper_0*(\d+)", name)
    if match is None:
        return None
    number, prefix = int(match.group(2)), match.group(1) or ""
    if number % SLEEPER_LABEL_EVERY and not (number == 1 and not prefix):
        return None
    return {"front_": "F", "rear_": "R"}.get(prefix, "") + str(number)


def _sleeper_numbers(
    axes: Axes, model: FEModel, extent: tuple[float, float], renderer: RendererBase
) -> list[Bbox]:
    """Sleeper numbers above (on the page) the sleepers' ends; returns their boxes."""
    boxes = []
    for name, x, y_min, _ in _sleepers(model, *extent):
        label = _sleeper_number(name)
        if label is None:
            continue
        text = axes.annotate(
            label,
            (x, y_min),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize="small",
            color="0.4",
            zorder=4,
        )
        boxes.append(text.get_window_extent(renderer).expanded(1.1, 1.15))
    return boxes


def _node_labels(model: FEModel, extent: tuple[float, float], *, long: bool) -> list[_Label]:
    labels = []
    for name, node in model.named_nodes.items():
        row = model.node_row(node)
        x, y = model.coords[row, :2]
        if extent[0] <= x <= extent[1]:
            text = f"{name} node {int(model.node_ids[row])}" if long else name
            labels.append(_Label(text, np.array([x]), np.array([y]), (0.0, 0.0, 0.0), 0.0))
    return labels


def _rail_labels(rails: list[_Rail], extent: tuple[float, float], *, long: bool) -> list[_Label]:
    """One label per rail seen in ``extent``, the shortest visible part first."""
    from matplotlib.colors import to_rgb

    fractions = np.array([0.5, 0.35, 0.65, 0.2, 0.8, 0.1, 0.9, 0.04, 0.96])
    ranked = []
    for rail in rails:
        visible = rail.visible_range(*extent)
        if visible is None:
            continue
        lo, hi = visible
        x = lo + fractions * (hi - lo)
        text = f"{rail.name} ({rail.code})" if long else str(rail.code)
        r, g, b = to_rgb(rail.colour)
        colour = (0.8 * r, 0.8 * g, 0.8 * b)
        ranked.append((hi - lo, _Label(text, x, np.interp(x, rail.x, rail.y), colour, 1.0)))
    ranked.sort(key=lambda item: item[0])
    return [label for _, label in ranked]


_OFFSETS = [(0.0, float(dy)) for dy in (-16, 16, -30, 30, -44, 44, -58, 58, -72, 72, -86, 86)]
_OFFSETS += [(float(dx), float(dy)) for dy in (-30, 30, -58, 58) for dx in (-80, 80)]


def _place_labels(
    axes: Axes,
    labels: list[_Label],
    rails: list[_Rail],
    extent: tuple[float, float],
    renderer: RendererBase,
    blocked: list[Bbox],
    *,
    fontsize: str = "medium",
) -> None:
    """Put each label where it covers no other label and few rails, with a leader line."""
    frame = axes.get_window_extent(renderer)
    x0, x1 = extent
    points = []
    for rail in rails:
        visible = rail.visible_range(x0, x1)
        if visible is not None:
            x = np.linspace(*visible, 300)
            xy = np.column_stack([x, np.interp(x, rail.x, rail.y)])
            points.append(axes.transData.transform(xy))
    rail_points = np.concatenate(points) if points else np.zeros((0, 2))
    placed = list(blocked)
    to_pixels = float(renderer.points_to_pixels(1.0))  # type: ignore[arg-type]
    for label in labels:
        text = axes.annotate(
            label.text,
            (float(label.x[0]), float(label.y[0])),
            xytext=(0.0, 0.0),
            textcoords="offset points",
            ha="center",
            va="center",
            fontsize=fontsize,
            color=label.colour,
            zorder=8,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
        )
        size = text.get_window_extent(renderer)
        half_w, half_h = 0.5 * size.width + 3.0, 0.5 * size.height + 2.0
        anchors = axes.transData.transform(np.column_stack([label.x, label.y]))
        best = (math.inf, 0, 0.0, 0.0)
        for k, (ax, ay) in enumerate(anchors):
            for dx, dy in _OFFSETS:
                cx, cy = ax + dx * to_pixels, ay + dy * to_pixels
                box = (cx - half_w, cy - half_h, cx + half_w, cy + half_h)
                score = _score(box, frame, placed, rail_points)
                score += 0.4 * abs(dy) + 0.15 * abs(dx) + label.anchor_weight * 20.0 * k
                if score < best[0]:
                    best = (score, k, dx, dy)
        _, k, dx, dy = best
        text.xy = (float(label.x[k]), float(label.y[k]))
        text.set_position((dx, dy))
        axes.annotate(
            "",
            text.xy,
            xytext=(dx, dy),
            textcoords="offset points",
            arrowprops={
                "arrowstyle": "-",
                "color": label.colour,
                "linewidth": 0.9,
                "shrinkA": 0.0,
                "shrinkB": 1.5,
            },
            zorder=7,
        )
        cx, cy = anchors[k][0] + dx * to_pixels, anchors[k][1] + dy * to_pixels
        placed.append(Bbox.from_extents(cx - half_w, cy - half_h, cx + half_w, cy + half_h))


def _score(
    box: tuple[float, float, float, float],
    frame: Bbox,
    placed: list[Bbox],
    rail_points: NDArray[np.float64],
) -> float:
    bx0, by0, bx1, by1 = box
    if bx0 < frame.x0 + 2 or bx1 > frame.x1 - 2 or by0 < frame.y0 + 2 or by1 > frame.y1 - 2:
        return math.inf
    overlap = 0.0
    for other in placed:
        w = min(bx1, other.x1) - max(bx0, other.x0)
        h = min(by1, other.y1) - max(by0, other.y0)
        if w > 0 and h > 0:
            overlap += w * h
    covered = np.count_nonzero(
        (rail_points[:, 0] > bx0)
        & (rail_points[:, 0] < bx1)
        & (rail_points[:, 1] > by0)
        & (rail_points[:, 1] < by1)
    )
    return 1e4 * overlap / ((bx1 - bx0) * (by1 - by0)) + 40.0 * covered


_TRIAD_ORIGIN = (0.035, 0.27)


def _coordinate_triad(axes: Axes) -> None:
    """Arrows x → right and y → down (page) in the lower left corner of ``axes``."""
    ox, oy = _TRIAD_ORIGIN
    style = {"arrowstyle": "-|>", "color": "black", "linewidth": 1.3}
    for tip in ((ox + 0.04, oy), (ox, oy - 0.16)):
        axes.annotate(
            "", tip, xytext=(ox, oy), xycoords="axes fraction", arrowprops=style, gid="triad"
        )
    axes.text(ox + 0.045, oy, "x", transform=axes.transAxes, va="center", gid="triad")
    axes.text(ox, oy - 0.17, "y", transform=axes.transAxes, ha="center", va="top", gid="triad")
    axes.text(
        ox + 0.01,
        oy - 0.08,
        "z down\n(into the page)",
        transform=axes.transAxes,
        fontsize="small",
        va="center",
        gid="triad",
    )


def _triad_box(axes: Axes, renderer: RendererBase) -> Bbox:
    artists = [a for a in (*axes.texts, *axes.patches) if a.get_gid() == "triad"]
    if not artists:
        return Bbox.from_extents(0, 0, 0, 0)
    return Bbox.union([a.get_window_extent(renderer) for a in artists]).expanded(1.1, 1.1)

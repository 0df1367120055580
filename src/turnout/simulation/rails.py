"""Which rail bodies a wheel can touch along a route, and where they lie: multi-body contact.

A coupled run on the turnout lets one wheel touch several rail bodies at once: the stock rail and
the switch rail in the switch panel, the wing rail and the crossing nose in the crossing panel,
a running rail and its check rail. :class:`RouteRails` gives, for each wheel side and track
position ``x``, the bodies within reach and the lateral position of each body's rail profile
origin, together with each body's cross-sections (:class:`~turnout.contact.slices.RailSlices`,
from :func:`~turnout.contact.sc_slices.sc_slices`).

Frames
------
The vehicle moves by arc length s along the route's centre line (s = 0 at the switch toe);
:meth:`RouteRails.wheel_x` gives the wheel's ``x`` on its side's rail line (on the diverging
route ρ sin(s/R), ρ = R ∓ e that rail line's radius; s itself on the through route).
``x`` is the model's abscissa (the through-route abscissa, as :mod:`turnout.contact.sc_slices`
uses it on both routes) of the route's rail line on the wheel's side. The route's *nominal* rail
profile origin on side σ (σ = −1 left, +1 right; ``side`` index 0 left, 1 right) is the route's
rail centre line (TL/TR on the through route, the circles DL/DR of radius R ± e on the
diverging one; e = (gauge + head width)/2): there the full 60E1 head of ``sc_profiles`` has its
gauge point on the route's gauge line, so :meth:`RouteRails.rail_offset_m` is the contact
layout's ``rail_offset`` (0.7535 m for 1435 mm gauge, 72 mm heads).

``BodyAt.offset_m`` is the lateral distance from that nominal origin to the body's profile
origin (its centre line in the model), in the wheel's side-local axes: positive towards the
field side, measured along the route's normal (straight on the through route, radial on the
diverging one). The body's centre line comes from the model's rail node coordinates, linear
between nodes. In the track axes of :mod:`turnout.contact.wheelset` (y right) the body's profile
origin then lies at ``σ·(rail_offset_m + offset_m) + u_y``, with ``u_y`` the body's own lateral
displacement, so the rail state a contact evaluation needs is ``rail[RAIL_DY] = σ·offset_m +
u_y`` (:func:`rail_dy`; the rail state is a displacement in TRACK axes, see ``pose_kernel``).

Reach
-----
A body is within reach of a wheel where ``|offset_m| <= reach_m`` (default :data:`REACH_M`,
110 mm). The S1002 wheel spans side-local η ≈ −72 mm (flange back) to +63 mm (outer rim) about
the route's rail origin (its origin is 70 mm from the flange back, 2.5 mm inside the rail
origin), ±10 mm more with the flangeway play. A 72 mm head centred at ``offset`` on the field
side has its gauge corner at offset − 36 mm, under the outer tread up to offset ≈ 63 + 10 + 36
mm: a wing rail flaring away from the wheel still carries it there while the crossing nose rises
(cutting it off at 75 mm dropped the wheel onto a nose still ~8 mm low). Bodies that leave a
route leave towards its field side; one on the gauge side (the other flank of a flangeway, 112
mm away for the 40 mm flangeway) is only touched by a flange back, which the check rail on the
other wheel prevents. The band keeps at most two bodies per wheel on this turnout.

Slots
-----
:meth:`RouteRails.table` gives each wheel two *slots*. A body keeps its slot for as long as it
is within reach, and a body that enters takes the slot of one that has just left, preferring
the one it is welded to (sharing the end node): the stock rail after the front plain line, the
rail behind the crossing after the nose. So the same slot follows a running line through the
turnout, as the co-running track needs (its chain travels with the slot), and either slot may
be the empty one.

Bodies per route (facing move)
------------------------------
Every rail body of the model is a candidate, except the switch rail of the *other* route: the
model puts both switch rails in their closed position, but in the route's setting the other
route's switch rail lies open, out of the wheel's way. The crossing rail's slices start at the
nose tip (no running surface before it). ``crossing_rail`` profiles are in the through route's
right-side axes; for the diverging route's left wheel the V nose is used as it is: it is
symmetric about its mid-line and its other flank is the diverging gauge line, so in the
diverging left wheel's axes the same profile data lie with their origin on the diverging rail
line (offset 0). The *primary* body (first in :meth:`RouteRails.bodies_at`) is the running
body (not a check rail)
with the smallest ``|offset_m|``, ties going to the body of the route's own side of
:data:`~turnout.design.sc_profiles.BODY_SIDES`: the route line's body (switch rail at the toe,
crossing rail from the nose tip, the wing rail between the throat and the nose tip).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from turnout.contact.profiles import Profile
from turnout.contact.sc_curves import rail_head
from turnout.contact.sc_slices import full_profile, sc_slices
from turnout.contact.slices import RailSlices
from turnout.design.sc_profiles import BODY_SIDES, ScProfiles
from turnout.design.track_base import TrackDesign
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.track.corunning_section import SectionSlots
from turnout.validation import require_choice, require_positive

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

REACH_M = 0.110
"""Half-width of the band around the route's rail line where a body is within reach [m]."""

MAX_BODIES = 2
"""Most bodies within reach of one wheel (:meth:`RouteRails.table` has this many slots)."""

ROUTES = ("through", "diverging")
SIDES = (-1, 1)  # σ of side index 0 (left) and 1 (right)
PLAIN_RAILS = ("left_rail", "right_rail")
OPEN_SWITCH_RAIL = {"through": "curved_switch_rail", "diverging": "straight_switch_rail"}
CHECK_RAILS = ("through_check_rail", "diverging_check_rail")
MIRRORED_NOSE = "crossing_rail"  # used by the diverging route's left wheel (module docstring)


@dataclass(frozen=True)
class BodyAt:
    """A rail body within reach of a wheel: ``name``, ``offset_m`` [m] of its profile origin
    from the route's nominal one (side-local, towards the field side), ``slices_index`` its
    index in :attr:`RouteRails.names` (and :meth:`RouteRails.slices_list`)."""

    name: str
    offset_m: float
    slices_index: int


@dataclass(frozen=True)
class SideTable:
    """Bodies within reach of one wheel side, piecewise constant in x, for a time loop.

    Interval k is ``x[k] <= x < x[k + 1]``; its slots j = 0, 1 (module docstring) hold the body
    index ``index[k, j]`` into ``names`` (−1: none; at least one slot holds a body) whose
    offset [m] is linear from ``offset_start[k, j]`` at ``x[k]`` to ``offset_end[k, j]`` at
    ``x[k + 1]``. Outside ``x[0] … x[-1]`` no body.
    """

    x: FloatArray
    index: IntArray
    offset_start: FloatArray
    offset_end: FloatArray
    names: tuple[str, ...]

    def lookup(self, x: FloatArray | float) -> tuple[IntArray, FloatArray]:
        """(index (n, 2), offset_m (n, 2)) at positions ``x`` (n,): one ``searchsorted``."""
        xq = np.atleast_1d(np.asarray(x, dtype=float))
        k = np.searchsorted(self.x, xq, side="right") - 1
        outside = (k < 0) | (k >= self.x.size - 1)
        k = np.clip(k, 0, self.x.size - 2)
        w = ((xq - self.x[k]) / (self.x[k + 1] - self.x[k]))[:, None]
        offset = self.offset_start[k] + w * (self.offset_end[k] - self.offset_start[k])
        index = np.where(outside[:, None], -1, self.index[k])
        return index, np.where(index >= 0, offset, 0.0)

    def segment_names(self, k: int) -> list[str]:
        """Names of the bodies of interval ``k``, by slot."""
        return [self.names[i] for i in self.index[k] if i >= 0]


@dataclass(frozen=True)
class _Line:
    """One candidate body: its centre line y(x) (the model's nodes) and where it carries."""

    name: str
    x: FloatArray  # node x, increasing
    y: FloatArray
    start: float  # presence [start, end) (the slices' range within the body)
    end: float
    check: bool
    own_side: bool  # the body's profiles use this route's side-local axes
    mirrored: bool = False
    nominal: bool = False  # on the route's rail line by definition (offset 0)
    ends: tuple[int, int] = (-1, -1)  # model node at its smallest and largest x


@dataclass(frozen=True)
class _Route:
    """The route's rail lines: nominal origin P(x) and the field-ward unit normal f(x)."""

    radius: float | None  # None: straight (y = σ·rail_offset)
    rail_offset: float
    x_end: float  # the route's bodies end here (diverging: the turnout end)

    def frame(self, sigma: int, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(P_y, f_x, f_y) at x: P = (x, P_y) the nominal origin, f the field-ward normal."""
        x = np.asarray(x, dtype=float)
        straight = np.full_like(x, sigma * self.rail_offset)
        if self.radius is None:
            return straight, np.zeros_like(x), np.full_like(x, float(sigma))
        R = self.radius
        rho = R - sigma * self.rail_offset  # right (σ = +1) is the inner rail
        xc = np.maximum(x, 0.0)  # the route is straight before the toe (tangential entry)
        root = np.sqrt(rho**2 - xc**2)
        py = np.where(x > 0.0, R - root, straight)
        # u = (P − C)/ρ points away from the centre C = (0, R): the left wheel's field side
        ux, uy = xc / rho, -root / rho
        return py, -sigma * ux, -sigma * uy

    def x_along(self, sigma: int, s: FloatArray) -> FloatArray:
        """x of the point of side σ's rail line abreast of arc length ``s`` along the route's
        centre line (on its normal): ``s`` itself where the route is straight, ρ sin(s/R) on
        the curve (ρ = R − σ e that rail line's radius)."""
        s = np.asarray(s, dtype=float)
        if self.radius is None:
            return s
        rho = self.radius - sigma * self.rail_offset
        return np.where(s > 0.0, rho * np.sin(np.maximum(s, 0.0) / self.radius), s)


def rail_dy(side: int, offset_m: FloatArray | float, u_y: FloatArray | float = 0.0) -> FloatArray:
    """The rail state's lateral displacement ``rail[RAIL_DY]`` (track axes) of a body at
    ``offset_m`` whose own lateral displacement is ``u_y`` [m], for side index 0/1."""
    return SIDES[side] * np.asarray(offset_m) + np.asarray(u_y)


@dataclass(frozen=True)
class RouteRails:
    """Rail bodies within reach of each wheel along a route (module docstring).

    Build with :meth:`build`. ``names`` are the bodies that can carry a wheel on this route
    (``BodyAt.slices_index`` and :class:`SideTable` index them); ``rail_offset_m`` the nominal
    distance of each side's rail profile origin from the route centre line.
    """

    route: str
    names: tuple[str, ...]
    rail_offset_m: float
    reach_m: float
    _route: _Route = field(repr=False)
    _lines: tuple[tuple[_Line, ...], tuple[_Line, ...]] = field(repr=False)
    _slices: dict[str, RailSlices] = field(repr=False)
    _tables: dict[int, SideTable] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def build(
        cls,
        model: FEModel,
        design: TrackDesign | None = None,
        route: str = "through",
        *,
        params: ScProfiles | None = None,
        reach_m: float = REACH_M,
        rail_profile: Profile | None = None,
    ) -> RouteRails:
        """The route's bodies on ``model`` (a turnout built from ``design``, or a plain line).

        ``route``: ``through`` or ``diverging`` (turnout only), facing move. ``params``: the
        assumed switch and crossing geometry of :func:`~turnout.contact.sc_slices.sc_slices`.
        ``rail_profile``: a plain line's cross-section (default: the design's 60E1 head).
        """
        require_choice("route", route, ROUTES)
        reach_m = require_positive("reach_m", reach_m)
        names = set(model.rail_names)
        if set(PLAIN_RAILS) <= names:
            return cls._plain(model, design, route, reach_m, rail_profile)
        windowed = isinstance(design, TurnoutDesign) and design.window is not None
        if "crossing_rail" not in names and not windowed:  # a window may leave it out
            raise InputError("model", model.name, "a plain line or a turnout model")
        if not isinstance(design, TurnoutDesign):
            raise InputError("design", type(design).__name__, "the model's TurnoutDesign")
        pairs = sc_slices(design, params)
        e = design.track_centre_offset
        rail_end = max(float(model.coords[model.rail(n).nodes, 0].max()) for n in names)
        shape = _Route(
            None if route == "through" else design.radius,
            e,
            rail_end if route == "through" else design.length,
        )
        sides: list[tuple[_Line, ...]] = []
        used: set[str] = set()
        for sigma in SIDES:
            wheel_side = "left" if sigma < 0 else "right"
            lines = []
            for name in model.rail_names:
                if name == OPEN_SWITCH_RAIL[route] or name not in pairs:
                    continue
                body_route, body_side = BODY_SIDES[name]
                mirrored = name == MIRRORED_NOSE and route == "diverging" and sigma < 0
                if body_side != wheel_side and not mirrored:
                    continue  # a head seen from its gauge side only: beyond the wheel's reach
                xs = model.coords[model.rail(name).nodes, :2]
                order = np.argsort(xs[:, 0], kind="stable")
                positions = [p for p, _ in pairs[name]]
                lines.append(
                    _Line(
                        name,
                        np.ascontiguousarray(xs[order, 0]),
                        np.ascontiguousarray(xs[order, 1]),
                        max(positions[0], float(xs[:, 0].min())),
                        min(positions[-1], float(xs[:, 0].max())),
                        name in CHECK_RAILS,
                        body_route == route and not mirrored,
                        mirrored,
                        ends=_ends(model, name),
                    )
                )
            sides.append(tuple(lines))
            used.update(line.name for line in lines)
        ordered = tuple(n for n in model.rail_names if n in used)
        slices = {n: RailSlices.from_pairs(pairs[n], n) for n in ordered}
        return cls(route, ordered, e, reach_m, shape, (sides[0], sides[1]), slices)

    @classmethod
    def _plain(
        cls,
        model: FEModel,
        design: TrackDesign | None,
        route: str,
        reach_m: float,
        rail_profile: Profile | None,
    ) -> RouteRails:
        if route != "through":
            raise InputError("route", route, "'through' on a plain line")
        if rail_profile is None:  # the design's own 60E1 head
            head_width = design.rail_head_width if design is not None else 0.072
            rail_profile = full_profile(
                rail_head(round(0.5 * head_width, 12)), "rail", ScProfiles()
            )
        left = model.coords[model.rail("left_rail").nodes, 1].mean()
        right = model.coords[model.rail("right_rail").nodes, 1].mean()
        rail_offset = 0.5 * float(right - left)
        sides = (((-np.inf, "left_rail"),), ((-np.inf, "right_rail"),))
        return cls.along(model, sides, rail_profile, rail_offset=rail_offset, reach_m=reach_m)

    @classmethod
    def along(
        cls,
        model: FEModel,
        sides: tuple[Sequence[tuple[float, str]], Sequence[tuple[float, str]]],
        rail_profile: Profile,
        *,
        rail_offset: float,
        reach_m: float = REACH_M,
    ) -> RouteRails:
        """One body per wheel along a route given by the rails of each side (left, right): a
        sequence of (x where the rail starts carrying [m], rail body name), the first from
        −∞; each body has the one cross-section ``rail_profile`` and lies on the route's rail
        line (offset 0, ``rail_offset`` [m] from the centre line): a plain line, or the through
        route of a model read from an Abaqus deck (:func:`~turnout.track.moving_load.route_for`).
        """
        all_lines: list[tuple[_Line, ...]] = []
        for entries in sides:
            lines = []
            for k, (start, name) in enumerate(entries):
                xs = model.coords[model.rail(name).nodes, :2]
                order = np.argsort(xs[:, 0], kind="stable")
                x, y = xs[order, 0], xs[order, 1]
                end = entries[k + 1][0] if k + 1 < len(entries) else float(x[-1])
                lines.append(
                    _Line(
                        name, np.ascontiguousarray(x), np.ascontiguousarray(y),
                        max(float(start), float(x[0])), min(float(end), float(x[-1])), False,
                        True, nominal=True, ends=_ends(model, name),
                    )
                )  # fmt: skip
            all_lines.append(tuple(lines))
        names = tuple(
            n for n in model.rail_names if any(n == ln.name for s in all_lines for ln in s)
        )
        slices = {n: RailSlices.from_pairs([(0.0, rail_profile)], n) for n in names}
        end = float(max(line.x[-1] for s in all_lines for line in s))
        shape = _Route(None, rail_offset, end)
        return cls(
            "through", names, rail_offset, reach_m, shape, (all_lines[0], all_lines[1]), slices
        )

    # ------------------------------------------------------------------ geometry
    @property
    def radius_m(self) -> float | None:
        """Radius of the route's centre line from the switch toe on [m] (None: straight)."""
        return self._route.radius

    def wheel_x(self, side: int, s: FloatArray | float) -> FloatArray:
        """Model x [m] of the wheel on ``side`` (0 left, 1 right) at arc length ``s`` [m]
        along the route's centre line (the vehicle's path coordinate, 0 at the switch toe):
        the abscissa :meth:`table` and the track formulations take (module docstring)."""
        return self._route.x_along(SIDES[side], np.asarray(s, dtype=float))

    def path_s(self, side: int, x: FloatArray | float) -> FloatArray:
        """Arc length s [m] along the route's centre line of the wheel on ``side`` at model
        ``x`` (the inverse of :meth:`wheel_x`)."""
        x = np.asarray(x, dtype=float)
        radius = self._route.radius
        if radius is None:
            return x
        rho = radius - SIDES[side] * self._route.rail_offset
        return np.where(x > 0.0, radius * np.arcsin(np.clip(x / rho, -1.0, 1.0)), x)

    def section_slots(self, x_left: FloatArray) -> SectionSlots:
        """What a wheelset's co-running section carries with its left wheel at ``x_left``
        (increasing) [m]: per slot 2·side + j the body of the side table's slot j and its
        lateral position σ (rail_offset + offset) from the route's centre line."""
        x_left = np.asarray(x_left, dtype=float)
        s = self.path_s(0, x_left)
        side_x = np.column_stack([x_left, self.wheel_x(1, s)])
        body = np.full((x_left.size, 4), -1, dtype=np.int64)
        lateral = np.zeros((x_left.size, 4))
        for side in (0, 1):
            index, offset = self.table(side).lookup(side_x[:, side])
            body[:, 2 * side : 2 * side + 2] = index
            lateral[:, 2 * side : 2 * side + 2] = SIDES[side] * (self.rail_offset_m + offset)
        return SectionSlots(
            x_left, side_x, body, lateral, self.names, self.rail_offset_m, self.route,
            self.zone_breaks(),
        )  # fmt: skip

    def zone_breaks(self) -> tuple[float, ...]:
        """Where the paper's co-running zones meet, in left-wheel x [m]: 2 m ahead of the
        switch toe (the first switch rail), 2 m ahead of the crossing panel (the first wing
        rail) and 2 m behind the crossing rail's end, as UoB placed their zone breaks "a
        distance before the regions of interest"; none on a plain line."""
        lines = [line for side in self._lines for line in side]
        switch = [ln.start for ln in lines if "switch_rail" in ln.name]
        wing = [ln.start for ln in lines if "wing_rail" in ln.name]
        nose = [ln.end for ln in lines if ln.name == "crossing_rail"]
        if not (switch and wing and nose):
            return ()
        breaks = np.array([min(switch) - 2.0, min(wing) - 2.0, max(nose) + 2.0])
        return tuple(float(x) for x in self.wheel_x(0, breaks))

    def section_grid(self, model: FEModel, reach: tuple[float, float]) -> FloatArray:
        """Positions of the left wheel [m] where a co-running section is tuned while the
        wheelsets run over ``reach`` (arc length s along the route [m]): where either wheel
        stands above a support of a body on its side or midway between two (the extremes of
        the stiffness variation between sleepers), or at a body's end, merged within 1 mm."""
        ends = np.asarray(reach, dtype=float)
        found = []
        for side in (0, 1):
            lo, hi = self.wheel_x(side, ends)
            for i in {int(i) for i in self.table(side).index.ravel() if i >= 0}:
                body = model.rail(self.names[i])
                x = model.coords[body.nodes, 0]
                tips = x[[np.argmin(x), np.argmax(x)]]  # a wheel may stand beyond a support
                x = np.unique(x[np.isin(body.nodes, model.bushings.nodes)])
                x = np.concatenate([x, 0.5 * (x[:-1] + x[1:]), tips])
                x = x[(x >= lo - 0.6) & (x <= hi + 0.6)]
                found.append(self.wheel_x(0, self.path_s(side, x)))
        x = np.unique(np.round(np.concatenate(found), 3))
        lo, hi = self.wheel_x(0, ends)
        keep = x[(x >= lo - 0.6) & (x <= hi + 0.6)]
        return keep[np.r_[True, np.diff(keep) > 0.02]]  # sleepers skewed by < 2 cm: one

    def _offset(self, sigma: int, line: _Line, x: FloatArray) -> FloatArray:
        """Offset [m] of ``line`` from the nominal origin along the field-ward normal at x."""
        x = np.asarray(x, dtype=float)
        if line.mirrored or line.nominal:  # the V nose's other flank is the diverging
            return np.zeros_like(x)  # gauge line (module docstring); a nominal line is the route's
        py, fx, fy = self._route.frame(sigma, x)
        t = np.zeros_like(x)
        for _ in range(4):  # fixed point of P_y + t f_y = y_body(x + t f_x); |f_x/f_y| < 0.1
            t = (np.interp(x + t * fx, line.x, line.y) - py) / fy
        return t

    def _present(self, line: _Line, x: FloatArray) -> NDArray[np.bool_]:
        end = line.end if line.end < self._route.x_end else np.inf
        return (x >= line.start) & (x < end) & (x <= self._route.x_end)

    def bodies_at(self, side: int, x: float) -> list[BodyAt]:
        """The bodies within reach of the wheel on ``side`` (0 left, 1 right) at ``x`` [m],
        primary first (module docstring)."""
        require_choice("side", side, (0, 1))
        sigma = SIDES[side]
        xq = np.array([float(x)])
        found = []
        for line in self._lines[side]:
            if not self._present(line, xq)[0]:
                continue
            offset = float(self._offset(sigma, line, xq)[0])
            if abs(offset) <= self.reach_m:
                found.append((line, offset))
        found.sort(key=lambda item: _rank(item[0], item[1]))
        if len(found) > MAX_BODIES:
            names = [line.name for line, _ in found]
            raise InputError("rail bodies within reach", names, f"at most {MAX_BODIES}")
        return [BodyAt(line.name, off, self.names.index(line.name)) for line, off in found]

    def slices(self, name: str) -> RailSlices:
        """The cross-sections of body ``name``."""
        if name not in self._slices:
            raise InputError("rail body", name, "one of " + ", ".join(self.names))
        return self._slices[name]

    def slices_list(self) -> list[RailSlices]:
        """The slices of every body, in the order of :attr:`names`."""
        return [self._slices[n] for n in self.names]

    # ------------------------------------------------------------------ fast path
    def table(self, side: int) -> SideTable:
        """:class:`SideTable` of ``side`` (0 left, 1 right), built on first use and cached."""
        require_choice("side", side, (0, 1))
        if side not in self._tables:
            self._tables[side] = self._build_table(side)
        return self._tables[side]

    def _build_table(self, side: int) -> SideTable:
        sigma = SIDES[side]
        lines = self._lines[side]
        breaks: list[float] = []
        for line in lines:
            inside = line.x[(line.x >= line.start) & (line.x <= line.end)]
            breaks.extend(inside.tolist())
            breaks.extend([line.start, min(line.end, self._route.x_end)])
            breaks.extend(self._band_edges(sigma, line))
        x = np.unique(np.round(np.asarray(breaks), 12))
        mid = 0.5 * (x[:-1] + x[1:])
        n = mid.size
        index = np.full((n, MAX_BODIES), -1, dtype=np.int64)
        start = np.zeros((n, MAX_BODIES))
        end = np.zeros((n, MAX_BODIES))
        members: list[list[tuple[tuple[bool, float, bool], int, FloatArray]]] = [
            [] for _ in range(n)
        ]
        for line in lines:
            offsets = self._offset(sigma, line, np.concatenate([x, mid]))
            at_x, at_mid = offsets[: x.size], offsets[x.size :]
            keep = self._present(line, mid) & (np.abs(at_mid) <= self.reach_m)
            i = self.names.index(line.name)
            for m in np.nonzero(keep)[0].tolist():
                key = _rank(line, float(at_mid[m]))
                members[m].append((key, i, np.array([at_x[m], at_x[m + 1]])))
        ends = {self.names.index(line.name): line.ends for line in lines}
        previous = [-1] * MAX_BODIES
        for k, found in enumerate(members):
            found.sort(key=lambda item: item[0])
            if len(found) > MAX_BODIES:
                names = [self.names[i] for _, i, _ in found]
                raise InputError("rail bodies within reach", names, f"at most {MAX_BODIES}")
            slots = _assign_slots(previous, [i for _, i, _ in found], ends)
            for (_, i, at), j in zip(found, slots, strict=True):
                index[k, j], start[k, j], end[k, j] = i, at[0], at[1]
            if found:
                previous = index[k].tolist()
        return SideTable(x, index, start, end, self.names)

    def _band_edges(self, sigma: int, line: _Line) -> list[float]:
        """Where ``|offset|`` crosses the reach (bisection on the body's node grid)."""
        if line.mirrored or line.nominal:
            return []
        x = line.x[(line.x >= line.start) & (line.x <= line.end)]
        if x.size < 2:
            return []

        def excess(v: FloatArray) -> FloatArray:
            return np.abs(self._offset(sigma, line, v)) - self.reach_m

        g = excess(x)
        edges = []
        for k in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
            edges.append(_bisect(excess, float(x[k]), float(x[k + 1])))
        return edges


def _ends(model: FEModel, name: str) -> tuple[int, int]:
    nodes = np.asarray(model.rail(name).nodes)
    x = model.coords[nodes, 0]
    return int(nodes[np.argmin(x)]), int(nodes[np.argmax(x)])


def _assign_slots(
    previous: list[int], found: list[int], ends: dict[int, tuple[int, int]]
) -> list[int]:
    """Slot of each body of ``found`` given the slots' bodies before (``previous``, −1 empty):
    a body stays in its slot; one entering takes a slot just vacated, first the one of the body
    it continues (that body's last node is its first), then any other (module docstring)."""
    slots = [previous.index(b) if b in previous else -1 for b in found]
    vacated = [j for j, b in enumerate(previous) if b >= 0 and b not in found]
    for n, b in enumerate(found):
        if slots[n] < 0:
            welded = [j for j in vacated if ends[previous[j]][1] == ends[b][0]]
            if welded:
                slots[n] = welded[0]
                vacated.remove(welded[0])
    for n in range(len(found)):
        if slots[n] < 0:
            free = vacated or [j for j in range(len(previous)) if j not in slots]
            free = [j for j in free if j not in slots]
            slots[n] = free[0]
            if slots[n] in vacated:
                vacated.remove(slots[n])
    return slots


def _rank(line: _Line, offset: float) -> tuple[bool, float, bool]:
    """Sort key, primary first: running rails, then |offset| to 0.1 mm (the model's chords
    between nodes differ from the design curves by µm), then the route's own bodies."""
    return (line.check, round(abs(offset), 4), not line.own_side)


def _bisect(f: Callable[[FloatArray], FloatArray], a: float, b: float) -> float:
    fa = float(f(np.array([a]))[0])
    for _ in range(50):
        m = 0.5 * (a + b)
        fm = float(f(np.array([m]))[0])
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
        if b - a < 1e-9:
            break
    return 0.5 * (a + b)


__all__ = ["MAX_BODIES", "REACH_M", "BodyAt", "RouteRails", "SideTable", "rail_dy"]

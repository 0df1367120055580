"""Rails whose cross-section varies along the track: slices, their interpolation and readers.

A :class:`RailSlices` is a list of rail :class:`~turnout.contact.profiles.Profile` cross-sections
("slices") at increasing track positions x [m]; every profile is in the usual side-local axes
(y towards the field side, z down, metres). :meth:`RailSlices.profile_at` gives the cross-section
at any x by linear interpolation between the two neighbouring slices (the end slices beyond the
range). Two interpolation rules, both well defined for slices with different point sets and
lateral extents:

* ``"arc"`` — CONTACT's rule (its documentation of variable rail profiles, .slcs files): the
  slices are divided into *parts* by feature points given as arc-length positions s_F along each
  slice (measured from the profile's first point, at the smallest y). Within part f a point at
  fraction τ of that part's arc length is matched with the point at the same fraction on the
  neighbouring slice, and the matched points are interpolated linearly. This follows a rail
  whose head shifts sideways (a wing rail, 1:10) or grows (a nose) without smearing the flanks:
  a lateral shift, a vertical shift and a stretch of one part are all reproduced exactly. The
  common parameter grid is the union of both slices' vertices, so each slice's polyline is kept
  exactly; the blended y stays strictly increasing because both slices' y are.
* ``"lateral"`` — both slices resampled on a common lateral grid (the union of their points'
  y) over the overlap of their lateral extents and their heights z(y) blended at fixed y. It
  needs no features; a vertical shift is exact, a lateral shift d is smeared by about
  z''·d²/8 (tens of µm on a 13 mm gauge-corner radius for d = 1 mm), and the blended profile is
  cut to the overlap of the two slices' extents.

The default (``method=None``) is ``"arc"`` when the slices carry features (all CONTACT test-bank
files with NFEAT > 0) and ``"lateral"`` otherwise: matching by the *whole* profile's normalised
arc length, without features, would slide points along the profile wherever one end of a slice
grows (the cross_nose slices extend by 2 mm per slice on their field side), which is worse than
the lateral rule. At a slice's own position both rules return that slice unchanged.

File formats, read by :func:`read_slices` according to the suffix:

* ``.slcs`` (CONTACT, :func:`read_slcs`): ``%`` starts a comment; trailing words after the
  numbers of a header line are labels. Header: ``U_OFFSET S_SCALE`` (positions are
  x [mm] = S_SCALE · (U_SLC + U_OFFSET)), ``NSLC``, ``NFEAT NKINK NACCEL``, ``U_INTPOL`` (1
  interpolate, 2 approximate: both read, turnout always interpolates linearly); then NSLC lines
  ``U_SLC 'profile file'``; then, when NKINK > 0 and NACCEL > 0, one line each with those part
  numbers (read, not used: they control CONTACT's smoothing along the track); then, when
  NFEAT > 0, NSLC lines ``U_SLC S_1 … S_NFEAT`` with the feature arc lengths [mm] (values beyond
  a slice's length mean its end). Profile files are relative to the .slcs file: Simpack
  ``.prr``/``.prw`` (their own ``units.len.f``) or plain text columns ``y z`` (see
  :func:`read_columns_profile`).
* ``.toml`` (turnout's own form)::

      name = "my crossing"          # optional, default: the file's stem
      [[slice]]
      position_m = -0.10            # track position [m], increasing
      profile = "nose_1.prr"        # relative to the .toml file
      features_mm = [0.0, 33.05]    # optional, the same count on every slice

Every malformed input raises :class:`~turnout.errors.DeckError` naming the file and the line.
"""

from __future__ import annotations

import itertools
import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from turnout.contact.profiles import DATA, Profile, read_simpack_profile
from turnout.design.toml_io import read_utf8
from turnout.errors import DeckError, InputError

METHODS = ("arc", "lateral")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?$")


@dataclass(frozen=True, eq=False)
class RailSlices:
    """Rail cross-sections ``profiles`` (kind 'rail') at track positions ``positions`` [m].

    ``positions`` (n,) strictly increasing, n >= 1; ``features`` optional (n, n_feat) arc-length
    positions [m] of each slice's feature points (non-decreasing along each row), which select
    CONTACT's part-wise interpolation (module docstring).
    """

    positions: np.ndarray
    profiles: tuple[Profile, ...]
    name: str
    features: np.ndarray | None = None

    def __post_init__(self) -> None:
        x = np.array(self.positions, dtype=float)
        profiles = tuple(self.profiles)
        if x.ndim != 1 or x.size < 1 or x.size != len(profiles):
            raise InputError(
                "slice positions", x.shape, f"one position per profile ({len(profiles)})"
            )
        if not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0.0):
            raise InputError("slice positions", x.tolist(), "finite, strictly increasing values")
        for p in profiles:
            if not isinstance(p, Profile) or p.kind != "rail":
                raise InputError("slice profile", getattr(p, "name", p), "a rail Profile")
        x.flags.writeable = False
        object.__setattr__(self, "positions", x)
        object.__setattr__(self, "profiles", profiles)
        if self.features is not None:
            f = np.array(self.features, dtype=float)
            if f.ndim != 2 or f.shape[0] != x.size or f.shape[1] < 2:
                raise InputError("features", f.shape, f"({x.size}, n_feat >= 2) arc lengths")
            if not np.all(np.isfinite(f)) or np.any(np.diff(f, axis=1) < 0.0):
                raise InputError("features", self.name, "finite arc lengths, non-decreasing")
            f.flags.writeable = False
            object.__setattr__(self, "features", f)

    @classmethod
    def from_pairs(
        cls,
        pairs: Sequence[tuple[float, Profile]],
        name: str,
        features: Sequence[Sequence[float]] | None = None,
    ) -> RailSlices:
        """Slices from (position [m], profile) pairs in increasing position."""
        if len(pairs) < 1:
            raise InputError("pairs", pairs, "at least one (position, profile) pair")
        positions = np.array([float(x) for x, _ in pairs])
        f = None if features is None else np.array(features, dtype=float)
        return cls(positions, tuple(p for _, p in pairs), name, f)

    def __len__(self) -> int:
        return len(self.profiles)

    @property
    def x_range(self) -> tuple[float, float]:
        """First and last slice position [m]."""
        return float(self.positions[0]), float(self.positions[-1])

    def interval(self, x: float) -> tuple[int, float]:
        """(i, w): x lies between slices i and i + 1 at weight w ∈ [0, 1] of slice i + 1.

        Clamped: x before the first slice gives (0, 0), after the last (n − 2, 1); a single
        slice gives (0, 0).
        """
        n = self.positions.size
        if n == 1:
            return 0, 0.0
        x = float(x)
        i = int(np.searchsorted(self.positions, x, side="right")) - 1
        i = min(max(i, 0), n - 2)
        x0, x1 = self.positions[i], self.positions[i + 1]
        return i, float(min(max((x - x0) / (x1 - x0), 0.0), 1.0))

    def profile_at(self, x: float, method: str | None = None) -> Profile:
        """The cross-section at track position ``x`` [m] (module docstring: ``method``)."""
        if method is None:
            method = "arc" if self.features is not None else "lateral"
        if method not in METHODS:
            raise InputError("method", method, f"one of {METHODS}")
        if method == "arc" and self.features is None:
            raise InputError("method", method, "'arc' needs slices with features")
        i, w = self.interval(x)
        if w == 0.0:
            return self.profiles[i]
        if w == 1.0:
            return self.profiles[i + 1]
        a, b = self.profiles[i], self.profiles[i + 1]
        name = f"{self.name} at x = {float(x):.6g} m"
        if method == "lateral":
            return _blend_lateral(a, b, w, name)
        assert self.features is not None
        return _blend_arc(a, b, self.features[i], self.features[i + 1], w, name)


def _arc_length(p: Profile) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(p.y), np.diff(p.z)))))


def _part_parameter(s: np.ndarray, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(τ of each vertex, knots (2, n_f): feature arc lengths and their τ = 0 … n_f − 1).

    τ = f + the fraction of part f's arc length. Features are clamped to [0, length]; the
    first is moved to 0 and the last to the end so the parts cover the whole slice. An empty
    part (coinciding features) maps its whole τ range onto that one point.
    """
    sf = np.clip(np.asarray(features, dtype=float), 0.0, s[-1])
    sf[0], sf[-1] = 0.0, s[-1]
    sf = np.maximum.accumulate(sf)
    tau_f = np.arange(sf.size, dtype=float)
    first = np.concatenate(([True], np.diff(sf) > 0.0))  # s → τ needs increasing abscissae
    return np.interp(s, sf[first], tau_f[first]), np.stack((sf, tau_f))


def _point_at(p: Profile, s: np.ndarray, knots: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Points (2, m) of profile ``p`` at part parameters ``tau``."""
    s_tau = np.interp(tau, knots[1], knots[0])
    return np.stack((np.interp(s_tau, s, p.y), np.interp(s_tau, s, p.z)))


def _strictly_increasing(
    y: np.ndarray, z: np.ndarray, tol: float = 1e-12
) -> tuple[np.ndarray, ...]:
    keep = np.concatenate(([True], np.diff(y) > tol))
    return y[keep], z[keep]


def _blend_arc(
    a: Profile, b: Profile, fa: np.ndarray, fb: np.ndarray, w: float, name: str
) -> Profile:
    sa, sb = _arc_length(a), _arc_length(b)
    tau_a, knots_a = _part_parameter(sa, fa)
    tau_b, knots_b = _part_parameter(sb, fb)
    tau = np.union1d(tau_a, tau_b)
    pa = _point_at(a, sa, knots_a, tau)
    pb = _point_at(b, sb, knots_b, tau)
    y, z = _strictly_increasing(*((1.0 - w) * pa + w * pb))
    return Profile(y, z, name, "rail")


def _blend_lateral(a: Profile, b: Profile, w: float, name: str) -> Profile:
    low, high = max(a.y[0], b.y[0]), min(a.y[-1], b.y[-1])
    grid = np.union1d(a.y, b.y)
    grid = grid[(grid >= low) & (grid <= high)]
    if grid.size < 4:
        raise InputError(
            "slices", (a.name, b.name), "neighbouring slices whose lateral extents overlap"
        )
    z = (1.0 - w) * np.interp(grid, a.y, a.z) + w * np.interp(grid, b.y, b.z)
    y, z = _strictly_increasing(grid, z)
    return Profile(y, z, name, "rail")


# ------------------------------------------------------------------ readers
def _numbers(text: str) -> list[float]:
    """The leading numeric tokens of ``text`` (labels after them are ignored)."""
    values = []
    for token in text.replace(",", " ").split():
        if not _NUMBER.match(token):
            break
        values.append(float(token.replace("d", "e").replace("D", "e")))
    return values


def read_columns_profile(path: str | Path, scale: float | None = None) -> Profile:
    """A rail profile from a plain text file of ``y z`` columns (``%``, ``#``, ``!`` comments).

    ``scale`` is metres per file unit; ``None`` detects it: metres when every |value| < 1
    (a rail cross-section is well under 1 m wide), millimetres otherwise. Points are sorted to
    increasing y (a file listed from the field side is reversed); y must be strictly monotonic.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise DeckError(path, 0, f"cannot read the file: {exc.strerror}") from exc
    rows: list[tuple[float, float, int]] = []
    for number, raw in enumerate(lines, start=1):
        text = re.split(r"[%#!]", raw, maxsplit=1)[0].strip()
        if not text:
            continue
        values = _numbers(text)
        if len(values) < 2 or len(values) != len(text.replace(",", " ").split()):
            raise DeckError(path, number, f"a point needs 'y z', got {raw.strip()!r}")
        rows.append((values[0], values[1], number))
    if len(rows) < 4:
        raise DeckError(path, len(lines), f"{len(rows)} points; at least 4 are needed")
    y = np.array([r[0] for r in rows])
    z = np.array([r[1] for r in rows])
    lines_of = np.array([r[2] for r in rows])
    if scale is None:
        scale = 1.0 if max(np.abs(y).max(), np.abs(z).max()) < 1.0 else 1.0e-3
    if y[-1] < y[0]:
        y, z, lines_of = y[::-1], z[::-1], lines_of[::-1]
    steps = np.diff(y)
    if np.any(steps <= 0.0):
        bad = int(np.argmax(steps <= 0.0)) + 1
        raise DeckError(path, int(lines_of[bad]), "lateral positions must be strictly monotonic")
    return Profile(y * scale, z * scale, path.stem, "rail")


def read_rail_profile(path: str | Path) -> Profile:
    """A rail profile file: Simpack (.prr, .prw) or plain columns (anything else)."""
    path = Path(path)
    if path.suffix.lower() in (".prr", ".prw"):
        return read_simpack_profile(path, kind="rail")
    return read_columns_profile(path)


class _Lines:
    """The non-comment lines of a .slcs file with their line numbers."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            raw = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError as exc:
            raise DeckError(path, 0, f"cannot read the file: {exc.strerror}") from exc
        self.total = len(raw)
        self.items = [
            (number, text)
            for number, line in enumerate(raw, start=1)
            if (text := line.split("%", 1)[0].strip())
        ]
        self.index = 0

    def next(self, what: str) -> tuple[int, str]:
        if self.index >= len(self.items):
            raise DeckError(self.path, self.total, f"the file ends before {what}")
        item = self.items[self.index]
        self.index += 1
        return item

    def numbers(self, what: str, count: int, integer: bool = False) -> tuple[int, list[float]]:
        number, text = self.next(what)
        values = _numbers(text)
        if len(values) < count:
            raise DeckError(self.path, number, f"{what}: {count} numbers expected, got {text!r}")
        if integer and any(v != int(v) for v in values[:count]):
            raise DeckError(self.path, number, f"{what}: integers expected, got {text!r}")
        return number, values[:count]


def read_slcs(path: str | Path) -> RailSlices:
    """Read a CONTACT slices file (.slcs; format in the module docstring). Positions in m."""
    path = Path(path)
    lines = _Lines(path)
    _, (u_offset, s_scale) = lines.numbers("U_OFFSET, S_SCALE", 2)
    line, (n_slc,) = lines.numbers("NSLC", 1, integer=True)
    if n_slc < 1:
        raise DeckError(path, line, f"NSLC = {n_slc:g}: at least one slice is needed")
    line, (n_feat, n_kink, n_accel) = lines.numbers("NFEAT, NKINK, NACCEL", 3, integer=True)
    if min(n_feat, n_kink, n_accel) < 0 or n_feat == 1:
        raise DeckError(path, line, "NFEAT (0 or >= 2), NKINK, NACCEL must be >= 0")
    line, (u_intpol,) = lines.numbers("U_INTPOL", 1, integer=True)
    if u_intpol not in (1.0, 2.0):
        raise DeckError(path, line, f"U_INTPOL = {u_intpol:g}: 1 (interpolate) or 2 (approximate)")
    if s_scale <= 0.0:
        raise DeckError(path, 1, f"S_SCALE = {s_scale:g} must be > 0")
    to_m = 1.0e-3 * s_scale
    u_values: list[float] = []
    profiles: list[Profile] = []
    for k in range(int(n_slc)):
        line, text = lines.next(f"slice {k + 1} of {int(n_slc)}")
        match = re.match(r"^(\S+)\s+(['\"])(.+?)\2", text) or re.match(r"^(\S+)\s+(\S+)$", text)
        if match is None or not _NUMBER.match(match.group(1)):
            raise DeckError(path, line, f"a slice needs \"U_SLC 'profile file'\", got {text!r}")
        u = float(match.group(1).replace("d", "e").replace("D", "e"))
        if u_values and u <= u_values[-1]:
            raise DeckError(path, line, f"slice position {u:g} does not increase")
        target = path.parent / match.group(match.lastindex or 2)
        if not target.is_file():
            raise DeckError(path, line, f"profile file {str(target)!r} not found")
        u_values.append(u)
        profiles.append(read_rail_profile(target))
    for count, what in ((n_kink, "P_KINK"), (n_accel, "P_ACCEL")):
        if count > 0:
            lines.numbers(what, int(count), integer=True)
    features = None
    if n_feat > 0:
        rows = []
        for k, u in enumerate(u_values):
            line, values = lines.numbers(f"features of slice {k + 1}", int(n_feat) + 1)
            if not math.isclose(values[0], u, rel_tol=1e-9, abs_tol=1e-6 * max(1.0, abs(u))):
                raise DeckError(path, line, f"feature line at {values[0]:g}, slice at {u:g}")
            if any(b < a for a, b in itertools.pairwise(values[1:])):
                raise DeckError(path, line, "feature arc lengths must not decrease")
            rows.append([1.0e-3 * s for s in values[1:]])
        features = np.array(rows)
    positions = to_m * (np.array(u_values) + u_offset)
    return RailSlices(positions, tuple(profiles), path.stem, features)


def _toml_line(text: str, occurrence: int) -> int:
    """Line of the ``occurrence``-th (0-based) ``[[slice]]`` header in ``text``."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if line.strip() == "[[slice]]"]
    return hits[occurrence] if occurrence < len(hits) else 1


def _key_line(text: str, key: str) -> int:
    """Line of the first ``key = ...`` in ``text`` (1 if none is found)."""
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    return next((i for i, line in enumerate(text.splitlines(), 1) if pattern.match(line)), 1)


def read_slices_toml(path: str | Path) -> RailSlices:
    """Read turnout's TOML slice file (module docstring)."""
    path = Path(path)
    text = read_utf8(path, "slice file")
    try:
        deck = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = re.search(r"line (\d+)", str(exc))
        raise DeckError(path, int(found.group(1)) if found else 1, str(exc)) from exc
    entries = deck.get("slice")
    if entries is None or entries == []:
        raise DeckError(path, 1, "no [[slice]] tables")
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise DeckError(
            path, _key_line(text, "slice"),
            f"slice = {entries!r}: the slices are [[slice]] tables (position_m, profile)",
        )  # fmt: skip
    if not isinstance(deck.get("name", ""), str):
        raise DeckError(path, _key_line(text, "name"), "name must be text in quotes")
    pairs: list[tuple[float, Profile]] = []
    features: list[list[float]] = []
    for k, entry in enumerate(entries):
        line = _toml_line(text, k)
        position = entry.get("position_m")
        profile = entry.get("profile")
        if isinstance(position, bool) or not isinstance(position, int | float):
            raise DeckError(path, line, "position_m must be a number [m]")
        if not isinstance(profile, str):
            raise DeckError(path, line, "profile must be a file name (a string)")
        if pairs and position <= pairs[-1][0]:
            raise DeckError(path, line, f"position_m = {position} does not increase")
        target = path.parent / profile
        if not target.is_file():
            raise DeckError(path, line, f"profile file {str(target)!r} not found")
        pairs.append((float(position), read_rail_profile(target)))
        if "features_mm" in entry:
            values = entry["features_mm"]
            if not isinstance(values, list) or not all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in values
            ):
                raise DeckError(path, line, "features_mm must be a list of numbers [mm]")
            if features and len(values) != len(features[0]):
                raise DeckError(path, line, "features_mm: the same count on every slice")
            features.append([1.0e-3 * float(v) for v in values])
    if features and len(features) != len(pairs):
        raise DeckError(path, 1, "features_mm on some slices but not all")
    name = deck.get("name", path.stem)
    try:
        return RailSlices.from_pairs(pairs, str(name), features or None)
    except InputError as exc:
        raise DeckError(path, 1, str(exc)) from exc


def read_slices(path: str | Path) -> RailSlices:
    """Read a slice file, by suffix: ``.slcs`` (CONTACT) or ``.toml`` (turnout)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".slcs":
        return read_slcs(path)
    if suffix == ".toml":
        return read_slices_toml(path)
    raise InputError("slice file", str(path), "a .slcs (CONTACT) or .toml file")


def bundled_slices(name: str) -> RailSlices:
    """One of the bundled CONTACT slice files: 'cross_nose', 'wing_rail', 'cross+wing',
    'uk_crossing' (see ``contact/data/README.md``)."""
    choices = ("cross_nose", "wing_rail", "cross+wing", "uk_crossing")
    if name not in choices:
        raise InputError("slices", name, f"one of {choices}")
    return read_slcs(Path(str(DATA / f"{name}.slcs")))

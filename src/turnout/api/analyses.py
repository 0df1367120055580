"""The track-only analyses as files: the stiffness along a rail (``turnout stiffness``), the
receptance at rail points (``turnout receptance``), the eigenmodes (``turnout modes``), the
standard analysis of a model (``turnout analyse``) and the receptance of every formulation
against the FE model's (``turnout compare-receptance``).

Each writes netCDF and PNG files (and JSON) into a folder. :func:`analyse_stiffness`,
:func:`analyse_receptance` and :func:`analyse_modes` return a result object with what was
computed, the ``files`` written and its ``summary()`` (what the command prints with
``--json``); :func:`analyse` and :func:`compare_receptance` return their summary (plain data,
the files written under ``files``).

>>> import tempfile, turnout
>>> summary = turnout.analyse("plain-line", overrides={"length": 12.0}, out=tempfile.mkdtemp(),
...                           n=20, mode_count_only=True)
>>> summary["model"], summary["stiffness"]["rail"]
('plain-line', 'left_rail')
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from turnout import cache
from turnout.analysis import modal
from turnout.analysis.points import (
    RailPoint,
    collect_points,
    default_rail,
    mid_length_positions,
    reference_points,
    resolve_point,
)
from turnout.analysis.receptance import Receptance, frequency_grid, receptance
from turnout.analysis.static import TrackStiffness, stiffness_along
from turnout.atomic import write_text
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.model import as_model, model_info
from turnout.plots import plot_receptance, plot_stiffness, save_png
from turnout.plots.damping import plot_damping_law
from turnout.progress import ProgressArgument, reporting
from turnout.results import (
    modes_dataset,
    receptance_dataset,
    stiffness_dataset,
    write_dataset,
)
from turnout.track.damping import ModalDampingLaw
from turnout.track.frequency import formulation_receptance, rms_db_difference
from turnout.track.registry import frequency_formulations, options_type
from turnout.validation import require_choice, require_positive, require_positive_int

CUTOFFS_HZ = (100.0, 250.0, 500.0, 750.0, 1000.0, 2000.0)
"""The modal cut-offs of the receptance cut-off study (the paper's Figure 16) [Hz]."""
DIRECTION_NAMES = {"z": "vertical", "y": "lateral"}


@dataclass(frozen=True)
class Loaded:
    """A model built from its name (or file) and overrides, with its assembled matrices."""

    spec: str
    overrides: dict[str, Any]
    model: FEModel
    matrices: SystemMatrices

    @classmethod
    def of(cls, spec: str | FEModel, overrides: Mapping[str, Any] | None = None) -> Loaded:
        """``spec`` (a generator name, a .toml design, an Abaqus .inp deck, or a built
        model) with ``overrides`` (design key → value), assembled."""
        model = as_model(spec, overrides)
        name = spec.name if isinstance(spec, FEModel) else spec
        return cls(name, dict(overrides or {}), model, assemble(model))

    def attrs(self, command: str) -> dict[str, Any]:
        """Global attributes that say how a result file was made."""
        return {
            "model": self.spec,
            "model_name": self.model.name,
            "overrides": json.dumps(self.overrides, sort_keys=True, default=str),
            "turnout_command": command,
        }


def point_figures(rec: Receptance, index: int) -> dict[str, Any]:
    """Lowest-frequency amplitude and the highest resonance peak (the largest interior local
    maximum of the amplitude; None without one) of the point receptance of point ``index``."""
    amplitude = np.abs(rec.point(index))
    inner = amplitude[1:-1]
    peaks = np.flatnonzero((inner > amplitude[:-2]) & (inner >= amplitude[2:])) + 1
    peak = int(peaks[np.argmax(amplitude[peaks])]) if peaks.size else None
    return {
        "label": rec.load_labels[index],
        "amplitude_at_fmin_m_per_N": float(amplitude[0]),
        "resonance_frequency_hz": None if peak is None else float(rec.frequency_hz[peak]),
        "resonance_amplitude_m_per_N": None if peak is None else float(amplitude[peak]),
    }


def jsonable(value: Any) -> Any:
    """``value`` with numpy types made plain and non-finite floats made null (strict JSON)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    return value


def write_json(data: Mapping[str, Any], path: str | Path) -> Path:
    """``data`` as indented JSON in ``path``, atomically (numpy values made plain)."""
    return write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n", path)


def output_path(out: str | Path, stem: str, suffix: str) -> Path:
    """``out/stem.suffix`` with characters awkward in file names replaced by ``_``."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)
    return Path(out) / f"{safe}{suffix}"


def _files(paths: Sequence[Path]) -> list[str]:
    return [str(p) for p in paths]


# -- stiffness ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StiffnessAnalysis:
    """What :func:`analyse_stiffness` computed and wrote.

    Attributes:
        stiffness: the point stiffness [N/m] above every rail pad and at every mid-span.
        files: the netCDF file and the PNG figure written.
    """

    stiffness: TrackStiffness
    files: tuple[Path, ...]

    def summary(self) -> dict[str, Any]:
        """Rail, direction, positions [m], stiffness [N/m] and the files (``--json``)."""
        ts = self.stiffness
        return {
            "rail": ts.rail,
            "direction": ts.direction,
            "position_m": ts.position_m.round(9),  # mesh coordinates to the nanometre
            "stiffness_N_per_m": ts.stiffness_N_per_m,
            "files": _files(self.files),
        }


def _stiffness(
    loaded: Loaded, rail: str, direction: str, out: Path, command: str
) -> StiffnessAnalysis:
    ts = stiffness_along(loaded.model, loaded.matrices, rail, direction=direction)
    stem = f"stiffness_{rail}_{direction}"
    attrs = loaded.attrs(command)
    files = (
        write_dataset(stiffness_dataset(ts), output_path(out, stem, ".nc"), attrs),
        save_png(plot_stiffness(ts), output_path(out, stem, ".png")),
    )
    return StiffnessAnalysis(ts, files)


def analyse_stiffness(
    model: str | FEModel = "plain-line",
    *,
    overrides: Mapping[str, Any] | None = None,
    rail: str | None = None,
    direction: str = "z",
    out: str | Path = "results",
) -> StiffnessAnalysis:
    """The point stiffness [N/m] of ``rail`` (default: ``left_rail`` or the turnout's
    ``straight_stock_rail``) of ``model`` (with design ``overrides``) in ``direction`` (``z``
    vertical, ``y`` lateral) above every rail pad and at every mid-span, written into ``out``
    as ``stiffness_RAIL_DIRECTION.nc`` and ``.png`` (``turnout stiffness``).

    >>> import tempfile, turnout
    >>> done = turnout.analyse_stiffness(overrides={"length": 12.0}, out=tempfile.mkdtemp())
    >>> done.stiffness.rail, done.stiffness.position_m.size, [p.suffix for p in done.files]
    ('left_rail', 39, ['.nc', '.png'])
    >>> bool(30e6 < done.stiffness.stiffness_N_per_m.mean() < 150e6)
    True
    """
    require_choice("direction", direction, DIRECTION_NAMES)
    loaded = Loaded.of(model, overrides)
    chosen = rail or default_rail(loaded.model)
    return _stiffness(loaded, chosen, direction, Path(out), "stiffness")


# -- receptance -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReceptanceAnalysis:
    """What :func:`analyse_receptance` computed and wrote.

    Attributes:
        receptance: point and transfer receptances [m/N] between the points.
        points: the rail points, in the order given (``at`` first, then ``nodes``).
        formulation: whose frequency response it is (``fe``: the direct FE solve).
        files: the netCDF file and the PNG figure written.
    """

    receptance: Receptance
    points: tuple[RailPoint, ...]
    formulation: str
    files: tuple[Path, ...]

    def figures(self) -> list[dict[str, Any]]:
        """Per point: its lowest-frequency amplitude and highest resonance
        (:func:`point_figures`)."""
        return [point_figures(self.receptance, i) for i in range(len(self.points))]

    def summary(self) -> dict[str, Any]:
        """Frequencies [Hz], amplitude [m/N] and phase [deg] of the first point's point
        receptance, the point labels where there are several, and the files (``--json``)."""
        rec = self.receptance
        data: dict[str, Any] = {
            "frequency_hz": rec.frequency_hz,
            "amplitude_m_per_N": rec.amplitude_m_per_N[:, 0, 0],
            "phase_deg": rec.phase_deg[:, 0, 0],
        }
        if len(self.points) > 1:
            data["points"] = [p.label for p in self.points]
        return {**data, "files": _files(self.files)}


def _write_receptance(
    loaded: Loaded,
    rec: Receptance,
    points: Sequence[RailPoint],
    path: Path,
    title: str,
    attrs: Mapping[str, Any],
) -> tuple[Path, Path]:
    """``rec`` as ``path`` (netCDF, with the points among its attributes) and its figure beside
    it (PNG)."""
    all_attrs = {**attrs, "points": [p.as_dict() for p in points]}
    return (
        write_dataset(receptance_dataset(rec), path, all_attrs),
        save_png(plot_receptance(rec, title=title), path.with_suffix(".png")),
    )


def analyse_receptance(
    model: str | FEModel = "plain-line",
    *,
    at: str | Sequence[str] = (),
    nodes: str | int | Sequence[str | int] = (),
    overrides: Mapping[str, Any] | None = None,
    direction: str = "z",
    fmin_hz: float = 10.0,
    fmax_hz: float = 2000.0,
    n: int = 400,
    formulation: str = "fe",
    modal_cutoff_hz: float = 2000.0,
    options: Mapping[str, Any] | None = None,
    out: str | Path = "results",
    progress: ProgressArgument = None,
) -> ReceptanceAnalysis:
    """Point and transfer receptances [m/N] of ``model`` (with design ``overrides``) between
    the rail points ``at`` (``RAIL:X`` texts, x [m] along the track) and ``nodes`` (rail node
    names or ids; one or a sequence each), in ``direction``, at ``n`` log-spaced frequencies
    from ``fmin_hz`` to ``fmax_hz`` [Hz]: by the direct FE solve (``formulation="fe"``) or from
    a track formulation's own frequency response (``modal``, ``modal-complex``, ``corunning``;
    with ``modal_cutoff_hz`` where it takes a cut-off and further ``options`` by name). Written
    into ``out`` as ``receptance_<first point>[_<k>points][_<formulation>].nc`` and ``.png``
    (``turnout receptance``); ``progress`` as in :func:`turnout.progress.reporting`.

    >>> import tempfile, turnout
    >>> done = turnout.analyse_receptance(overrides={"length": 12.0}, at=["left_rail:6"],
    ...                                   fmax_hz=500.0, n=10, out=tempfile.mkdtemp())
    >>> done.files[0].name, done.receptance.frequency_hz.size
    ('receptance_left_rail_6_z.nc', 10)
    >>> bool(1e-9 < done.figures()[0]["amplitude_at_fmin_m_per_N"] < 1e-7)
    True
    """
    require_choice("formulation", formulation, frequency_formulations())
    require_choice("direction", direction, DIRECTION_NAMES)
    texts = [at] if isinstance(at, str) else list(at)
    node_specs = [nodes] if isinstance(nodes, str | int) else list(nodes)
    if not texts and not node_specs:
        raise InputError("at", texts, "at least one rail point: a RAIL:X position or a node")
    frequencies = frequency_grid(fmin_hz, fmax_hz, n)
    loaded = Loaded.of(model, overrides)
    points = collect_points(loaded.model, texts, node_specs, direction)
    if formulation == "fe":
        with reporting(progress, "receptance") as report:
            rec = receptance(
                loaded.matrices,
                [p.mapping(loaded.model) for p in points],
                frequencies,
                labels=[p.label for p in points],
                progress=report,
            )
    else:
        takes_cutoff = "modal_cutoff_hz" in options_type(formulation).names()
        chosen = {"modal_cutoff_hz": modal_cutoff_hz} if takes_cutoff else {}
        rec = formulation_receptance(
            loaded.model,
            points,
            frequencies,
            formulation,
            {**chosen, **(options or {})},
            matrices=loaded.matrices,
        )
    stem = "receptance_" + points[0].label.replace(":", "_")
    stem += f"_{len(points)}points" if len(points) > 1 else ""
    stem += "" if formulation == "fe" else f"_{formulation}"
    attrs = {**loaded.attrs("receptance"), "formulation": formulation}
    title = f"{DIRECTION_NAMES[direction]} receptance"
    files = _write_receptance(loaded, rec, points, output_path(out, stem, ".nc"), title, attrs)
    return ReceptanceAnalysis(rec, tuple(points), formulation, files)


# -- eigenmodes -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModesAnalysis:
    """What :func:`analyse_modes` computed and wrote.

    Attributes:
        fmax_hz: the cut-off [Hz].
        n_modes: the number of modes below it.
        modes: the modes themselves (None where they were only counted).
        files: ``modes.nc`` (their frequencies) and, with mode shapes, ``modes.vtu``; none
            where the modes were only counted.
    """

    fmax_hz: float
    n_modes: int
    modes: modal.Modes | None
    files: tuple[Path, ...]

    def summary(self) -> dict[str, Any]:
        """The number of modes and, where computed, their frequencies [Hz] and the files
        (``--json``)."""
        if self.modes is None:
            return {"n_modes": self.n_modes}
        return {
            "n_modes": self.n_modes,
            "frequencies_hz": self.modes.frequencies_hz,
            "files": _files(self.files),
        }


def _modes(
    loaded: Loaded,
    fmax_hz: float,
    cache_dir: str | Path | None,
    out: Path,
    progress: ProgressArgument,
    command: str,
) -> tuple[modal.Modes, Path]:
    """Eigenmodes below ``fmax_hz`` [Hz] through the disk cache (its root ``cache_dir`` where
    given, else ``$TURNOUT_CACHE_DIR``: :func:`turnout.cache.root_at`) and the file
    ``out/modes.nc`` of their frequencies."""
    K, M = loaded.matrices.K, loaded.matrices.M
    with cache.root_at(cache_dir), reporting(progress, "eigenmodes") as report:
        modes = modal.cached_eigenmodes_below(K, M, fmax_hz, progress=report)
    attrs = {**loaded.attrs(command), "fmax_hz": fmax_hz}
    return modes, write_dataset(modes_dataset(modes), out / "modes.nc", attrs)


def analyse_modes(
    model: str | FEModel = "plain-line",
    *,
    overrides: Mapping[str, Any] | None = None,
    fmax_hz: float = 2000.0,
    count_only: bool = False,
    cache_dir: str | Path | None = None,
    vtk: bool = False,
    max_vtk_modes: int = 100,
    out: str | Path = "results",
    progress: ProgressArgument = None,
) -> ModesAnalysis:
    """The undamped eigenmodes of ``model`` (with design ``overrides``) below ``fmax_hz`` [Hz]
    (``turnout modes``): with ``count_only`` only their number (Sylvester inertia, fast;
    nothing written), else the modes (through the disk cache, its root ``cache_dir`` where
    given, else ``$TURNOUT_CACHE_DIR`` or ~/.cache/turnout), their
    frequencies written to ``out/modes.nc`` and, with ``vtk``, the first ``max_vtk_modes``
    mode shapes to ``out/modes.vtu`` (ParaView); ``progress`` as in
    :func:`turnout.progress.reporting`.

    >>> import tempfile, turnout
    >>> counted = turnout.analyse_modes(overrides={"length": 12.0}, fmax_hz=300.0,
    ...                                 count_only=True)
    >>> done = turnout.analyse_modes(overrides={"length": 12.0}, fmax_hz=300.0,
    ...                              out=tempfile.mkdtemp())
    >>> counted.n_modes == done.n_modes == done.modes.n_modes > 0, done.files[0].name
    (True, 'modes.nc')
    """
    require_positive("fmax", fmax_hz)
    if vtk:
        require_positive_int("max_vtk_modes", max_vtk_modes)
    loaded = Loaded.of(model, overrides)
    if count_only:
        count = modal.count_eigenvalues_below(loaded.matrices.K, loaded.matrices.M, fmax_hz)
        return ModesAnalysis(fmax_hz, count, None, ())
    modes, path = _modes(loaded, fmax_hz, cache_dir, Path(out), progress, "modes")
    files = [path]
    if vtk:
        from turnout.results.vtk import write_modes_vtk  # lazily: meshio only where wanted

        vtu = output_path(out, "modes", ".vtu")
        files.append(write_modes_vtk(loaded.model, modes, vtu, max_modes=max_vtk_modes))
    return ModesAnalysis(fmax_hz, modes.n_modes, modes, tuple(files))


# -- the standard analyses ------------------------------------------------------------------------
def analyse(
    model: str | FEModel = "plain-line",
    *,
    overrides: Mapping[str, Any] | None = None,
    out: str | Path = "results",
    fmin_hz: float = 10.0,
    fmax_hz: float = 2000.0,
    n: int = 400,
    mode_count_only: bool = False,
    cache_dir: str | Path | None = None,
    progress: ProgressArgument = None,
) -> dict[str, Any]:
    """The standard track analyses of ``model`` (with design ``overrides``), written into
    ``out``: the vertical stiffness along the default rail, the vertical and lateral point
    receptances from ``fmin_hz`` to ``fmax_hz`` [Hz] (``n`` log-spaced frequencies) at the
    model's named reference nodes (the paper's Table 2) where it has them, else above a sleeper
    and at mid-span at mid-length, the number of modes below ``fmax_hz`` and (unless
    ``mode_count_only``) the modes themselves (through the disk cache, its root ``cache_dir``
    where given).
    Returns the summary, also written to ``out/summary.json``; its ``files`` are the other
    files written.

    >>> import tempfile, turnout
    >>> out = tempfile.mkdtemp()
    >>> s = turnout.analyse(overrides={"length": 12.0}, out=out, n=20, mode_count_only=True)
    >>> s["receptance"]["vertical"]["mid_span"]["x_m"], s["modes"]["n_modes"] > 0
    (6.0, True)
    >>> sorted(p.rsplit("/", 1)[-1] for p in s["files"])[:2]
    ['receptance_lateral.nc', 'receptance_lateral.png']
    """
    frequencies = frequency_grid(fmin_hz, fmax_hz, n)
    loaded = Loaded.of(model, overrides)
    built, folder = loaded.model, Path(out)
    rail = default_rail(built)
    stiffness = _stiffness(loaded, rail, "z", folder, "analyse")
    files = list(stiffness.files)
    ts = stiffness.stiffness
    above, between = mid_length_positions(built, rail)
    k_at = dict(zip(ts.position_m.tolist(), ts.stiffness_N_per_m.tolist(), strict=True))
    summary: dict[str, Any] = {**model_info(built).as_dict(), "overrides": loaded.overrides}
    summary["fmin_hz"], summary["fmax_hz"] = fmin_hz, fmax_hz
    summary["stiffness"] = {
        "rail": rail,
        "direction": "z",
        "min_N_per_m": float(ts.stiffness_N_per_m.min()),
        "mean_N_per_m": float(ts.stiffness_N_per_m.mean()),
        "max_N_per_m": float(ts.stiffness_N_per_m.max()),
        "above_sleeper_N_per_m": k_at.get(above),
        "mid_span_N_per_m": k_at.get(between),
    }
    summary["receptance"] = {}
    for direction, name in DIRECTION_NAMES.items():
        points = reference_points(built, direction)
        with reporting(progress, f"{name} receptance") as report:
            rec = receptance(
                loaded.matrices,
                [p.mapping(built) for p in points.values()],
                frequencies,
                labels=[p.label for p in points.values()],
                progress=report,
            )
        title = f"{name} point receptance at " + ", ".join(points).replace("_", " ")
        path = folder / f"receptance_{name}.nc"
        attrs = loaded.attrs("analyse")
        files += _write_receptance(loaded, rec, list(points.values()), path, title, attrs)
        summary["receptance"][name] = {
            where: {**p.as_dict(), **point_figures(rec, i)}
            for i, (where, p) in enumerate(points.items())
        }
    count = modal.count_eigenvalues_below(loaded.matrices.K, loaded.matrices.M, fmax_hz)
    summary["modes"] = {"fmax_hz": fmax_hz, "n_modes": count}
    if not mode_count_only:
        modes, path = _modes(loaded, fmax_hz, cache_dir, folder, progress, "analyse")
        files.append(path)
        summary["modes"]["n_modes_computed"] = modes.n_modes
        if modes.n_modes != count:
            sys.stderr.write(f"warning: {modes.n_modes} modes computed, {count} counted\n")
    summary["files"] = _files(files)
    write_json(summary, folder / "summary.json")
    return summary


# -- every formulation's receptance against fe ----------------------------------------------------
def _combined(frequencies: np.ndarray, curves: Mapping[str, np.ndarray]) -> Receptance:
    """Point receptance curves (label → values) as one receptance of independent points."""
    labels = tuple(curves)
    values = np.zeros((frequencies.size, len(labels), len(labels)), dtype=complex)
    for i, curve in enumerate(curves.values()):
        values[:, i, i] = curve
    return Receptance(frequencies, values, labels, labels)


def compare_receptance(
    model: str | FEModel = "turnout",
    *,
    overrides: Mapping[str, Any] | None = None,
    nodes: Sequence[str] | None = None,
    direction: str = "z",
    formulations: Sequence[str] | None = None,
    cutoffs: Sequence[float] = CUTOFFS_HZ,
    fmin_hz: float = 10.0,
    fmax_hz: float = 2000.0,
    n: int = 300,
    out: str | Path = "results",
) -> dict[str, Any]:
    """Each formulation's own receptance at rail ``nodes`` (node names or ids, or ``RAIL:X``
    points; default: the model's named reference nodes) against the FE model's: one figure per
    node (the paper's Figures 5-6), the RMS amplitude difference of each to ``fe`` [dB], the
    modal cut-off study at the last node (Figure 16, at ``cutoffs`` [Hz]) and the modal damping
    law (Figure 4), written into ``out``.
    Returns the summary (``rms_amplitude_difference_to_fe_dB``: node → formulation → dB; the
    ``files``).

    >>> import tempfile, turnout
    >>> s = turnout.compare_receptance("plain-line", overrides={"length": 12.0},
    ...     nodes=["left_rail:6"], formulations=["fe", "corunning"], cutoffs=[500.0],
    ...     fmax_hz=500.0, n=20, out=tempfile.mkdtemp())
    >>> bool(s["rms_amplitude_difference_to_fe_dB"]["left_rail:6"]["fe"] == 0.0)
    True
    """
    names = list(frequency_formulations() if formulations is None else formulations)
    frequencies = frequency_grid(fmin_hz, fmax_hz, n)
    loaded = Loaded.of(model, overrides)
    chosen = list(nodes) if nodes else list(loaded.model.named_nodes)
    if not chosen:
        raise InputError("nodes", nodes, "rail nodes: this model has no named nodes")
    folder = Path(out)
    label = DIRECTION_NAMES.get(direction, direction)
    files: list[Path] = []
    errors: dict[str, dict[str, float]] = {}

    def curve(point: RailPoint, name: str, options: Mapping[str, Any] | None = None) -> Any:
        rec = formulation_receptance(
            loaded.model, [point], frequencies, name, options, matrices=loaded.matrices
        )
        return rec.point()

    for node in chosen:
        point = resolve_point(loaded.model, node, direction)
        curves = {name: curve(point, name) for name in names}
        if "fe" in curves:
            errors[node] = {f: rms_db_difference(c, curves["fe"]) for f, c in curves.items()}
        figure = plot_receptance(
            _combined(frequencies, curves),
            title=f"{label} receptance at {node} ({point.label})",
        )
        files.append(save_png(figure, output_path(folder, f"compare_receptance_{node}", ".png")))
    last = resolve_point(loaded.model, chosen[-1], direction)
    cuts = [float(c) for c in cutoffs]
    study = {f"{c:g} Hz": curve(last, "modal", {"modal_cutoff_hz": c}) for c in cuts}
    figure = plot_receptance(
        _combined(frequencies, study),
        title=f"modal model, cut-off study at {chosen[-1]} (Figure 16)",
    )
    files.append(save_png(figure, output_path(folder, f"modal_cutoffs_{chosen[-1]}", ".png")))
    files.append(save_png(plot_damping_law(ModalDampingLaw()), folder / "damping_law.png"))
    return {
        "nodes": chosen,
        "formulations": names,
        "cutoffs_hz": cuts,
        "rms_amplitude_difference_to_fe_dB": errors,
        "files": _files(files),
    }

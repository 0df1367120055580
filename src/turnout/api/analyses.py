"""The track-only analyses as files: the standard analysis of a model (``turnout analyse``) and
the receptance of every formulation against the FE model's (``turnout compare-receptance``).

Both write netCDF, PNG and JSON files into a folder and return a summary (plain data, the
files written under ``files``).

>>> import tempfile, turnout
>>> summary = turnout.analyse("plain-line", overrides={"length": 12.0}, out=tempfile.mkdtemp(),
...                           n=20, mode_count_only=True)
>>> summary["model"], summary["stiffness"]["rail"]
('plain-line', 'left_rail')
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from turnout.analysis import modal
from turnout.analysis.points import (
    RailPoint,
    default_rail,
    mid_length_positions,
    model_info,
    reference_points,
    resolve_point,
)
from turnout.analysis.receptance import Receptance, frequency_grid, receptance
from turnout.analysis.static import stiffness_along
from turnout.atomic import write_text
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.model import load_model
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
from turnout.track.registry import frequency_formulations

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
        if isinstance(spec, FEModel):
            if overrides:
                raise InputError("overrides", dict(overrides), "none for a model already built")
            return cls(spec.name, {}, spec, assemble(spec))
        model = load_model(spec, dict(overrides or {}))
        return cls(spec, dict(overrides or {}), model, assemble(model))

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


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def write_json(data: Mapping[str, Any], path: str | Path) -> Path:
    """``data`` as indented JSON in ``path``, atomically (numpy values made plain)."""
    return write_text(json.dumps(_jsonable(data), indent=2, allow_nan=False) + "\n", path)


def compute_modes(
    loaded: Loaded,
    fmax_hz: float,
    cache_dir: str | Path | None,
    out: str | Path,
    progress: ProgressArgument = None,
) -> tuple[modal.Modes, Path]:
    """Eigenmodes below ``fmax_hz`` [Hz] (through the disk cache where ``cache_dir`` is given)
    and the file ``out/modes.nc`` of their frequencies."""
    K, M = loaded.matrices.K, loaded.matrices.M
    with reporting(progress, "eigenmodes") as report:
        if cache_dir is not None:
            modes = modal.cached_eigenmodes_below(
                K, M, fmax_hz, cache_dir=cache_dir, progress=report
            )
        else:
            modes = modal.eigenmodes_below(K, M, fmax_hz, progress=report)
    attrs = {**loaded.attrs("modes"), "fmax_hz": fmax_hz}
    path = write_dataset(modes_dataset(modes), Path(out) / "modes.nc", attrs)
    return modes, path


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
    ``mode_count_only``) the modes themselves (cached under ``cache_dir`` where given).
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
    files: list[Path] = []
    ts = stiffness_along(built, loaded.matrices, rail, direction="z")
    stem = f"stiffness_{rail}_z"
    attrs = loaded.attrs("analyse")
    files.append(write_dataset(stiffness_dataset(ts), folder / f"{stem}.nc", attrs))
    files.append(save_png(plot_stiffness(ts), folder / f"{stem}.png"))
    above, between = mid_length_positions(built, rail)
    k_at = dict(zip(ts.position_m.tolist(), ts.stiffness_N_per_m.tolist(), strict=True))
    summary: dict[str, Any] = {**model_info(built), "overrides": loaded.overrides}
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
        attrs = {**loaded.attrs("analyse"), "points": [p.as_dict() for p in points.values()]}
        files.append(
            write_dataset(receptance_dataset(rec), folder / f"receptance_{name}.nc", attrs)
        )
        title = f"{name} point receptance at " + ", ".join(points).replace("_", " ")
        files.append(save_png(plot_receptance(rec, title=title), folder / f"receptance_{name}.png"))
        summary["receptance"][name] = {
            where: {**p.as_dict(), **point_figures(rec, i)}
            for i, (where, p) in enumerate(points.items())
        }
    count = modal.count_eigenvalues_below(loaded.matrices.K, loaded.matrices.M, fmax_hz)
    summary["modes"] = {"fmax_hz": fmax_hz, "n_modes": count}
    if not mode_count_only:
        modes, path = compute_modes(loaded, fmax_hz, cache_dir, folder, progress)
        files.append(path)
        summary["modes"]["n_modes_computed"] = int(modes.frequencies_hz.size)
        if modes.frequencies_hz.size != count:
            sys.stderr.write(
                f"warning: {modes.frequencies_hz.size} modes computed, {count} counted\n"
            )
    summary["files"] = [str(p) for p in files]
    write_json(summary, folder / "summary.json")
    return summary


def _combined(frequencies: np.ndarray, curves: Mapping[str, np.ndarray]) -> Receptance:
    """Point receptance curves (label → values) as one receptance of independent points."""
    labels = tuple(curves)
    values = np.zeros((frequencies.size, len(labels), len(labels)), dtype=complex)
    for i, curve in enumerate(curves.values()):
        values[:, i, i] = curve
    return Receptance(frequencies, values, labels, labels)


def _safe(stem: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)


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
        files.append(save_png(figure, folder / f"{_safe(f'compare_receptance_{node}')}.png"))
    last = resolve_point(loaded.model, chosen[-1], direction)
    cuts = [float(c) for c in cutoffs]
    study = {f"{c:g} Hz": curve(last, "modal", {"modal_cutoff_hz": c}) for c in cuts}
    figure = plot_receptance(
        _combined(frequencies, study),
        title=f"modal model, cut-off study at {chosen[-1]} (Figure 16)",
    )
    files.append(save_png(figure, folder / f"{_safe(f'modal_cutoffs_{chosen[-1]}')}.png"))
    files.append(save_png(plot_damping_law(ModalDampingLaw()), folder / "damping_law.png"))
    return {
        "nodes": chosen,
        "formulations": names,
        "cutoffs_hz": cuts,
        "rms_amplitude_difference_to_fe_dB": errors,
        "files": [str(p) for p in files],
    }

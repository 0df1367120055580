"""Analysis results as xarray Datasets, written to netCDF4 (HDF5, via h5netcdf) atomically.

Every file gets provenance in its global attributes: ``turnout_version``, ``git_revision`` and
``created_utc``, plus whatever the caller adds (model, overrides, command line). netCDF has no
complex type, so complex receptances are stored as ``receptance_real`` and ``receptance_imag``.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import subprocess
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any, Final, Protocol

import dask
import numpy as np
import xarray as xr
from numpy.typing import NDArray

from turnout._version import __version__
from turnout.analysis.receptance import Receptance
from turnout.analysis.static import TrackStiffness
from turnout.atomic import atomic_output
from turnout.track.moving_load import MovingLoadRun

ENGINE: Final = "h5netcdf"

IN_MEMORY_BYTES: Final = 1 << 30
"""A dataset up to this size [bytes] is encoded in memory and written with one plain write: a
full disk is then an ordinary OSError, whereas HDF5 meeting it halfway through a file prints
pages of tracebacks and crashes the interpreter while h5py frees its objects (measured:
segmentation fault, 3 of 3 tries). A larger one is written by HDF5 directly, after the check
of the free space."""
_OVERHEAD_BYTES: Final = 1 << 20  # HDF5's metadata and attributes (~30 kB on a 73 MB run)


class HasFrequencies(Protocol):
    """Anything with eigenfrequencies [Hz], e.g. ``turnout.analysis.modal.Modes``."""

    @property
    def frequencies_hz(self) -> NDArray[np.float64]: ...


@lru_cache(maxsize=1)
def git_revision() -> str:
    """Commit of the turnout source tree (``git rev-parse HEAD``), or ``"unknown"``; never fails."""
    try:
        result = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parents[1],  # the package folder, in its checkout
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError, ValueError):
        return "unknown"
    revision = result.stdout.strip()
    return revision if result.returncode == 0 and revision else "unknown"


def provenance() -> dict[str, str]:
    """The global attributes every turnout file carries."""
    return {
        "turnout_version": __version__,
        "git_revision": git_revision(),
        "created_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }


def netcdf_attribute(value: Any) -> Any:
    """``value`` as something netCDF can store: numbers, strings and numeric arrays pass; bool
    becomes 0/1, None an empty string, paths strings, mappings and other lists JSON text."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, str | int | float | np.integer | np.floating):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return value
    if (
        isinstance(value, list | tuple)
        and value
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        return np.asarray(value)
    return json.dumps(value, default=str)


def write_dataset(ds: xr.Dataset, path: str | Path, attrs: Mapping[str, Any] | None = None) -> Path:
    """Write ``ds`` to netCDF4 file ``path`` atomically, with provenance attributes added; a
    disk without the space is a :class:`~turnout.errors.DiskFullError` naming ``path`` and the
    space needed (checked first, see :data:`IN_MEMORY_BYTES`).

    ``attrs`` are further global attributes (values converted by :func:`netcdf_attribute`);
    the provenance attributes always describe this write. The dataset passed in is not
    modified. Returns the path written.
    """
    target = Path(path)
    out = ds.copy(deep=False)
    merged = {**ds.attrs, **dict(attrs or {}), **provenance()}
    out.attrs = {str(key): netcdf_attribute(value) for key, value in merged.items()}
    size = int(out.nbytes)
    if size > IN_MEMORY_BYTES:
        with atomic_output(target, size=size + size // 100 + _OVERHEAD_BYTES) as temporary:
            out.to_netcdf(temporary, engine=ENGINE)
        return target
    encoded = io.BytesIO()
    # inside a Dask worker xarray would take a distributed lock named after the target, which
    # the scheduler cannot know for an in-memory file; the dataset is in memory: no Dask here
    with dask.config.set(scheduler="synchronous"):
        out.to_netcdf(encoded, engine=ENGINE)
    data = encoded.getbuffer()
    with atomic_output(target, size=data.nbytes) as temporary:
        temporary.write_bytes(data)
    return target


def read_dataset(path: str | Path) -> xr.Dataset:
    """A turnout netCDF file, fully loaded into memory and closed (so it can be replaced)."""
    with xr.open_dataset(path, engine=ENGINE) as ds:
        return ds.load()


def read_attributes(path: str | Path) -> dict[str, Any]:
    """The global attributes of a netCDF file, its variables left unread."""
    with xr.open_dataset(path, engine=ENGINE) as ds:
        return dict(ds.attrs)


def receptance_dataset(rec: Receptance, attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Receptance [m/N] on dims ``frequency`` [Hz] × ``response`` × ``load`` (point labels).

    ``values[f, i, j]`` is the displacement of response point i per unit force at load point j
    (z positive downwards); the diagonal i = j holds the point receptances.
    """
    dims = ("frequency", "response", "load")
    values = np.asarray(rec.values)
    ds = xr.Dataset(
        {
            "amplitude_m_per_N": (
                dims,
                rec.amplitude_m_per_N,
                {"units": "m/N", "long_name": "receptance amplitude"},
            ),
            "phase_deg": (
                dims,
                rec.phase_deg,
                {"units": "degree", "long_name": "phase of displacement relative to force"},
            ),
            "receptance_real": (dims, values.real, {"units": "m/N", "long_name": "real part"}),
            "receptance_imag": (dims, values.imag, {"units": "m/N", "long_name": "imaginary part"}),
        },
        coords={
            "frequency": ("frequency", rec.frequency_hz, {"units": "Hz"}),
            "response": ("response", list(rec.response_labels), {"long_name": "response point"}),
            "load": ("load", list(rec.load_labels), {"long_name": "load point"}),
        },
        attrs={"quantity": "receptance", "z_axis": "positive downwards"},
    )
    ds.attrs.update(attrs or {})
    return ds


def receptance_from_dataset(ds: xr.Dataset) -> Receptance:
    """The :class:`Receptance` stored in ``ds`` (complex values rebuilt from real/imag parts)."""
    values = ds["receptance_real"].values + 1j * ds["receptance_imag"].values
    return Receptance(
        frequency_hz=np.asarray(ds["frequency"].values, dtype=float),
        values=np.asarray(values, dtype=complex),
        response_labels=tuple(str(v) for v in ds["response"].values),
        load_labels=tuple(str(v) for v in ds["load"].values),
    )


def read_receptance(path: str | Path) -> xr.Dataset:
    """A receptance file written from :func:`receptance_dataset`."""
    return read_dataset(path)


def stiffness_dataset(ts: TrackStiffness, attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Track point stiffness [N/m] on dim ``position`` [m along the track]."""
    ds = xr.Dataset(
        {
            "stiffness_N_per_m": (
                "position",
                np.asarray(ts.stiffness_N_per_m, dtype=float),
                {"units": "N/m", "long_name": "point stiffness (load / own deflection)"},
            )
        },
        coords={"position": ("position", np.asarray(ts.position_m, dtype=float), {"units": "m"})},
        attrs={"quantity": "track stiffness", "rail": ts.rail, "direction": ts.direction},
    )
    ds.attrs.update(attrs or {})
    return ds


def moving_load_dataset(run: MovingLoadRun, attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Rail displacement under each wheel [m] on dims ``time`` [s] and ``wheel``."""
    n_wheels = run.displacement_m.shape[1]
    wheel_x = run.leading_x_m[:, None] - np.repeat(run.axle_offsets_m, 2)[None, :]
    ds = xr.Dataset(
        {
            "rail_displacement_z": (
                ("time", "wheel"),
                run.displacement_m[:, :, 1],
                {"units": "m", "long_name": "vertical rail displacement under the wheel (z down)"},
            ),
            "rail_displacement_y": (
                ("time", "wheel"),
                run.displacement_m[:, :, 0],
                {"units": "m", "long_name": "lateral rail displacement under the wheel"},
            ),
            "wheel_position": (("time", "wheel"), wheel_x, {"units": "m"}),
            "rail": (("time", "wheel"), np.array(run.rails, dtype=str)),
        },
        coords={
            "time": ("time", run.time_s, {"units": "s"}),
            "wheel": ("wheel", np.arange(n_wheels)),
        },
        attrs={"quantity": "moving load", "cpu_s": run.cpu_s},
    )
    ds.attrs.update(attrs or {})
    return ds


def stiffness_from_dataset(ds: xr.Dataset) -> TrackStiffness:
    """The :class:`TrackStiffness` stored in ``ds``."""
    return TrackStiffness(
        rail=str(ds.attrs.get("rail", "")),
        direction=str(ds.attrs.get("direction", "")),
        position_m=np.asarray(ds["position"].values, dtype=float),
        stiffness_N_per_m=np.asarray(ds["stiffness_N_per_m"].values, dtype=float),
    )


def modes_dataset(modes: HasFrequencies, attrs: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Eigenfrequencies [Hz] on dim ``mode`` (numbered from 1); the shapes are not stored."""
    frequencies = np.asarray(modes.frequencies_hz, dtype=float)
    ds = xr.Dataset(
        {"frequency_hz": ("mode", frequencies, {"units": "Hz", "long_name": "eigenfrequency"})},
        coords={"mode": ("mode", np.arange(1, frequencies.size + 1))},
        attrs={"quantity": "eigenfrequencies", "n_modes": int(frequencies.size)},
    )
    ds.attrs.update(attrs or {})
    return ds

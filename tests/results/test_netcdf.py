"""netCDF results: round trips, provenance attributes and atomic writes."""

from __future__ import annotations

import io
import subprocess
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import xarray as xr

import turnout
from turnout.analysis.receptance import Receptance
from turnout.analysis.static import TrackStiffness
from turnout.results import (
    git_revision,
    modes_dataset,
    read_dataset,
    read_receptance,
    receptance_dataset,
    receptance_from_dataset,
    stiffness_dataset,
    stiffness_from_dataset,
    write_dataset,
)
from turnout.results.netcdf import netcdf_attribute


def make_receptance(n_frequencies: int = 7) -> Receptance:
    rng = np.random.default_rng(3)
    shape = (n_frequencies, 2, 2)
    values = 1e-8 * (rng.standard_normal(shape) + 1j * rng.standard_normal(shape))
    labels = ("left_rail:6.3:z", "left_rail:6:z")
    return Receptance(np.geomspace(10.0, 2000.0, n_frequencies), values, labels, labels)


def test_receptance_round_trip_rebuilds_complex_values(tmp_path: Path) -> None:
    rec = make_receptance()
    path = write_dataset(receptance_dataset(rec), tmp_path / "r.nc", {"model": "plain-line"})
    ds = read_receptance(path)
    assert ds["amplitude_m_per_N"].dims == ("frequency", "response", "load")
    assert ds["frequency"].attrs["units"] == "Hz"
    assert ds["amplitude_m_per_N"].attrs["units"] == "m/N"
    assert ds["phase_deg"].attrs["units"] == "degree"
    assert list(ds["response"].values) == list(rec.response_labels)
    stored = ds["receptance_real"].values + 1j * ds["receptance_imag"].values
    np.testing.assert_array_equal(stored, rec.values)
    back = receptance_from_dataset(ds)
    np.testing.assert_array_equal(back.values, rec.values)
    np.testing.assert_array_equal(back.frequency_hz, rec.frequency_hz)
    assert back.load_labels == rec.load_labels
    np.testing.assert_allclose(ds["amplitude_m_per_N"].values, rec.amplitude_m_per_N)
    np.testing.assert_allclose(ds["phase_deg"].values, rec.phase_deg)


def test_global_attributes_carry_provenance_and_caller_values(tmp_path: Path) -> None:
    attrs = {"model": "plain-line", "overrides": {"length": 12}, "flag": True, "note": None}
    path = write_dataset(receptance_dataset(make_receptance()), tmp_path / "a.nc", attrs)
    ds = read_dataset(path)
    assert ds.attrs["turnout_version"] == turnout.__version__
    assert isinstance(ds.attrs["git_revision"], str) and ds.attrs["git_revision"]
    assert ds.attrs["created_utc"].endswith("Z")
    assert ds.attrs["model"] == "plain-line"
    assert ds.attrs["overrides"] == '{"length": 12}'
    assert ds.attrs["flag"] == 1
    assert ds.attrs["note"] == ""


def test_git_revision_is_unknown_without_git(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_git(*args: object, **kwargs: object) -> None:
        raise FileNotFoundError("git")

    git_revision.cache_clear()
    monkeypatch.setattr(subprocess, "run", no_git)
    try:
        assert git_revision() == "unknown"
    finally:
        git_revision.cache_clear()


@pytest.mark.parametrize(
    ("value", "expected"),
    [(True, 1), (None, ""), (3, 3), ("a", "a"), ({"k": 1}, '{"k": 1}'), (Path("x"), "x")],
)
def test_netcdf_attribute_conversion(value: object, expected: object) -> None:
    assert netcdf_attribute(value) == expected


def _failing_writer(error: BaseException):
    def to_netcdf(self: xr.Dataset, path: Any, *args: object, **kwargs: object) -> None:
        half = b"\x89HDF half a file"  # the writer gets part way, then fails
        if isinstance(path, io.IOBase):  # encoded in memory first (a full disk: test_disk_full)
            path.write(half)
        else:
            Path(path).write_bytes(half)
        raise error

    return to_netcdf


@pytest.mark.parametrize("error", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_failed_write_leaves_no_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, error: BaseException
) -> None:
    monkeypatch.setattr(xr.Dataset, "to_netcdf", _failing_writer(error))
    with pytest.raises(type(error)):
        write_dataset(receptance_dataset(make_receptance()), tmp_path / "r.nc")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_previous_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_dataset(receptance_dataset(make_receptance(5)), tmp_path / "r.nc")
    before = path.read_bytes()
    monkeypatch.setattr(xr.Dataset, "to_netcdf", _failing_writer(RuntimeError("disk full")))
    with pytest.raises(RuntimeError):
        write_dataset(receptance_dataset(make_receptance(9)), path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.nc"]


def test_stiffness_and_modes_round_trip(tmp_path: Path) -> None:
    ts = TrackStiffness("left_rail", "z", np.array([0.3, 0.6, 0.9]), np.array([5e7, 6e7, 6.3e7]))
    ds = read_dataset(write_dataset(stiffness_dataset(ts), tmp_path / "k.nc"))
    assert ds["stiffness_N_per_m"].attrs["units"] == "N/m"
    assert ds["position"].attrs["units"] == "m"
    back = stiffness_from_dataset(ds)
    assert (back.rail, back.direction) == ("left_rail", "z")
    np.testing.assert_array_equal(back.stiffness_N_per_m, ts.stiffness_N_per_m)
    modes = SimpleNamespace(frequencies_hz=np.array([39.6, 40.1, 120.0]))
    ds = read_dataset(write_dataset(modes_dataset(modes), tmp_path / "m.nc"))
    np.testing.assert_array_equal(ds["frequency_hz"].values, modes.frequencies_hz)
    assert ds["frequency_hz"].attrs["units"] == "Hz"
    assert list(ds["mode"].values) == [1, 2, 3]
    assert ds.attrs["n_modes"] == 3

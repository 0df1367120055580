"""A model as a file from Python (turnout.export_model, turnout.plot_model), and
`turnout model export|plot` printing what the functions return."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import turnout
from turnout.errors import InputError

CliJson = Callable[..., dict[str, Any]]

SHORT = {"length": 12.0}


def test_export_as_abaqus_deck_and_vtu(tmp_path: Path, cli_json: CliJson) -> None:
    deck = turnout.export_model("plain-line", tmp_path / "plain.inp", overrides=SHORT)
    assert deck.format == "abaqus" and deck.path.read_text().upper().count("*NODE") >= 1
    again = turnout.load_model(str(deck.path))
    assert turnout.model_info(again) == turnout.model_info(deck.model)
    vtu = turnout.export_model(deck.model, tmp_path / "plain.data", format="vtk")
    assert vtu.format == "vtk" and vtu.path.stat().st_size > 0
    printed = cli_json("model", "export", "-o", str(tmp_path / "plain.inp"))
    assert printed == deck.summary()
    assert printed["files"] == [str(tmp_path / "plain.inp")]


def test_export_format_from_the_suffix_or_named(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="format = None"):
        turnout.export_model("plain-line", tmp_path / "plain.txt")
    with pytest.raises(InputError, match="format = 'step'"):
        turnout.export_model("plain-line", tmp_path / "plain.vtu", format="step")
    assert list(tmp_path.iterdir()) == []


def test_plot_from_python_and_the_command(tmp_path: Path, cli_json: CliJson) -> None:
    done = turnout.plot_model("plain-line", tmp_path / "layout.png", overrides=SHORT)
    assert done.format == "png" and done.path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = cli_json("model", "plot", "-o", str(tmp_path / "layout.png"), "--panel", "2:6")
    assert printed == done.summary()
    with pytest.raises(InputError, match="panels"):
        turnout.plot_model("plain-line", tmp_path / "x.png", overrides=SHORT, panels=["switch"])

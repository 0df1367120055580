"""Bad files and absurd sizes through the command line: one line, exit 2, no traceback.

Issue 14, item 11 (each was a raw traceback: UnicodeDecodeError, ValueError, OverflowError,
MemoryError) and item 3 (a model without supports reported a stiffness of 4e-8 N/m, rc 0).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from turnout.cli import app
from turnout.design import PlainLineDesign
from turnout.fe.abaqus import write_deck
from turnout.fe.model import FEModel
from turnout.model import build_plain_line

runner = CliRunner()


def without_stiffness(model: FEModel, kind: str) -> FEModel:
    """``model`` with the bushings of ``kind`` (rail_pad, ballast) of no stiffness."""
    stiffness = model.bushings.stiffness.copy()
    stiffness[model.bushings.kind == model.bushing_kinds.index(kind)] = 0.0
    return dataclasses.replace(
        model, bushings=dataclasses.replace(model.bushings, stiffness=stiffness)
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("bad")
    (folder / "case.toml").write_bytes(b'[track]\nmodel = "plain-line"\n# V\xe4xel\n')
    (folder / "design.toml").write_bytes(b"length = 12.0\n# V\xe4xel 1:15\n")
    (folder / "empty.inp").write_text("")
    (folder / "heading.inp").write_text("*HEADING\n title only\n")
    short = build_plain_line(PlainLineDesign(length=3.0))
    deck = write_deck(short, folder / "short.inp").read_text()
    first = next(line for line in deck.splitlines() if line.startswith("11000001,"))
    (folder / "label.inp").write_text(deck.replace(first, "1" * 25 + first[8:], 1))
    (folder / "latin1.inp").write_bytes(deck.replace(first, first + "\xb5", 1).encode("latin-1"))
    write_deck(without_stiffness(short, "rail_pad"), folder / "floating_rails.inp")
    write_deck(without_stiffness(short, "ballast"), folder / "no_ballast.inp")
    (folder / "free_beam.inp").write_text(FREE_BEAM)
    (folder / "adir.toml").mkdir()
    return folder


FREE_BEAM = """\
*NODE
1, 0., 0., 0.
2, 1., 0., 0.
*ELEMENT, TYPE=B31, ELSET=RAIL
1, 1, 2
*BEAM GENERAL SECTION, ELSET=RAIL, SECTION=GENERAL, DENSITY=7850.
0.00767, 5.1e-06, 0., 3.03e-05, 2.1e-06
0., 0., -1.
2.1e11, 8.1e10
"""
"""A rail with no *BOUNDARY and no bushing: it floats (the reader refuses it)."""


def line_of(path: Path, marker: str) -> int:
    text = path.read_bytes().decode("utf-8", errors="replace")
    return next(i for i, line in enumerate(text.splitlines(), 1) if marker in line)


CASES = [
    (["run", "{case.toml}"], "{case.toml}:3: not UTF-8 text (byte 0xe4"),
    (["run", "{adir.toml}"], "case = '{adir.toml}' is not allowed: an existing, readable"),
    (["stiffness", "--model", "{design.toml}"], "{design.toml}:2: not UTF-8 text (byte 0xe4"),
    (["stiffness", "--model", "{empty.inp}"], "{empty.inp}:0: the deck defines no model"),
    (["stiffness", "--model", "{heading.inp}"], "{heading.inp}:0: the deck defines no model"),
    (["stiffness", "--model", "{label.inp}"], "{label.inp}:LINE: *NODE label 1111111111"),
    (["stiffness", "--model", "{latin1.inp}"], "{latin1.inp}:LINE: bad number"),
    (["stiffness", "--model", "{free_beam.inp}"], "{free_beam.inp}:0: the model has no supp"),
    (["stiffness", "--model", "{floating_rails.inp}"], "no supports against this load"),
    (["stiffness", "--model", "{no_ballast.inp}"], "no supports against this load"),
    (["receptance", "--node", "11000001", "--n", "1000000000000"], "at most 100,000 frequencies"),
    (["receptance", "--node", "11000001", "--set", "length=1e9"], "at most 1,000,000 nodes"),
    (["model", "info", "--set", "length=1e9"], "length = 1000000000.0 is not allowed"),
]


@pytest.mark.parametrize(("args", "expected"), CASES, ids=[" ".join(a[:3]) for a, _ in CASES])
def test_a_bad_file_or_size_is_one_line_and_exit_2(files, tmp_path, args, expected):
    names = {f"{{{p.name}}}": str(p) for p in files.iterdir()}
    args = [names.get(a, a) for a in args]
    for key, value in names.items():
        expected = expected.replace(key, value)
    if "LINE" in expected:
        deck = Path(args[-1])
        marker = "1111111111" if "label" in deck.name else "\ufffd"
        expected = expected.replace("LINE", str(line_of(deck, marker)))
    out = [] if args[0] in ("run", "model") else ["--out", str(tmp_path)]
    result = runner.invoke(app, [*args, *out])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert expected in lines[0], lines[0]
    assert "Traceback" not in result.output
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_floating_rails_error_names_the_rail_nodes_and_direction(files, tmp_path):
    result = runner.invoke(app, ["stiffness", "--model", str(files / "floating_rails.inp"),
                                 "--out", str(tmp_path)])  # fmt: skip
    message = result.stderr.strip()
    found = [int(n) for n in message.split("nodes ")[1].split(" move")[0].split(" … ")]
    assert 11000001 <= found[0] < found[1] < 13000000  # one rail's nodes (code 11 or 12)
    assert "move freely in uz" in message and np.isfinite(found).all()

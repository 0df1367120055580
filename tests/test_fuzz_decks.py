"""Fuzz: mutated Abaqus decks read to a clean DeckError at their line or to a sound model.

Bases: decks of small plain lines written by the package's own writer (consistent and lumped
mass, clamped ends, Euler beams) and the hand-written foreign and Abaqus/CAE decks of
tests/fe/test_abaqus.py (springs and dashpots in a part with an ``*INCLUDE``, connectors at
assembly level, boundary conditions in a step). Each mutant (tests/fuzz_mutations.py, seeded)
either fails with a :class:`~turnout.errors.DeckError` on one line that names the file and a
line, or reads to a model whose M, C and K are finite, symmetric and positive semi-definite,
whose static factorisation has positive pivots wherever the model is supported, and whose
static solve under a unit load either holds (K u = f) or is an ``UnsupportedLoadError``.
Anything else (another exception, a NaN, a negative eigenvalue) fails the test with the
mutant's name; the file is kept in pytest's tmp_path to look at.

What it found (issue 14), all fixed in src: on the reader of main before the fix, 70 of these
320 mutants failed (62 empty, comment-only or ``*HEADING``-only decks read to a model of no
dofs and a ValueError in the first analysis; 8 25-digit labels, an OverflowError). Longer runs
(3,000 mutants on several seeds, and 15,000 number substitutions) found: a bad number in
turnout's own ``** turnout`` comments (ValueError); a zero area with a transverse shear
stiffness and Poisson's ratio -1 (ZeroDivisionError); section values or coordinates whose
products overflow (inf and NaN in M and K, numpy RuntimeWarnings); ``--1`` as a *BOUNDARY dof
(ValueError); a beam shorter than 1e-12 of its coordinates (an InputError of the element code,
not at the deck's line); orientation points of 1e300 (overflow); a deck left with springs only
(ValueError assembling no beams); a deck without supports (a singular K, now refused by the
reader or, per load, by the static solve).
"""

from __future__ import annotations

import importlib.util
import re
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from fuzz_mutations import DECK, mutants
from turnout.design import PlainLineDesign
from turnout.errors import DeckError
from turnout.fe.abaqus import read_deck, write_deck
from turnout.fe.assembly import assemble
from turnout.fe.dofs import UZ
from turnout.fe.model import FEModel
from turnout.fe.solvers import UnsupportedLoadError, factorize_stiffness
from turnout.model import build_plain_line

N_DECKS = 320
SEED = 14
SMALL = {"length": 1.2, "rail_elements_per_span": 2, "sleeper_element_length": 0.6}


def _test_abaqus_decks() -> tuple[str, str, str]:
    """FOREIGN (with its included NODES) and CAE, the decks tests/fe/test_abaqus.py checks."""
    spec = importlib.util.spec_from_file_location(
        "abaqus_deck_texts", Path(__file__).parent / "fe" / "test_abaqus.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.FOREIGN, module.NODES, module.CAE


@pytest.fixture(scope="module")
def bases(tmp_path_factory) -> tuple[Path, list[bytes]]:
    folder = tmp_path_factory.mktemp("bases")
    decks = []
    for extra in ({}, {"element_formulation": "b31", "lumped_mass": True},
                  {"end_treatment": "clamped"}, {"element_formulation": "euler"}):  # fmt: skip
        path = write_deck(build_plain_line(PlainLineDesign(**SMALL, **extra)), folder / "w.inp")
        decks.append(path.read_bytes())
    foreign, _, cae = _test_abaqus_decks()
    decks += [foreign.encode(), cae.encode()]
    return folder, decks


def check_error(error: DeckError, path: Path, name: str) -> None:
    message = str(error)
    assert "\n" not in message, f"{name}: more than one line: {message!r}"
    found = re.match(r"^(.*):(\d+): \S", message)
    assert found, f"{name}: no file:line: {message!r}"
    assert Path(found.group(1)).name in (path.name, "nodes.inp"), f"{name}: {message!r}"


def check_model(model: FEModel, name: str) -> None:
    system = assemble(model)
    n = system.n_dofs
    assert n > 0, f"{name}: a model without dofs"
    for label in ("M", "C", "K"):
        A = getattr(system, label)
        assert A.shape == (n, n)
        assert np.all(np.isfinite(A.data)), f"{name}: {label} not finite"
        scale = abs(A).max() if A.nnz else 0.0
        assert abs(A - A.T).max() <= 1e-12 * scale, f"{name}: {label} not symmetric"
        if n <= 1500:  # every deck here is small: the spectrum itself, densely
            eig = sla.eigvalsh(A.toarray())
            assert eig.min() >= -1e-9 * max(scale, 1e-300), f"{name}: {label} not PSD ({eig[0]})"
    static = factorize_stiffness(system.K, model)
    held = np.ones(n, dtype=bool)
    held[static.factor.zero_pivots] = False
    assert np.all(static.factor.D[held] > 0.0), f"{name}: K not positive definite where supported"
    vertical = model.dofs.index[:, UZ]
    f = np.zeros(n)  # a unit vertical force on the first node that has uz (else on dof 0)
    f[vertical[vertical >= 0][0] if np.any(vertical >= 0) else 0] = 1.0
    try:
        u = static.solve(f)
    except UnsupportedLoadError as error:
        assert "\n" not in str(error) and "move freely" in str(error), name
        return
    assert np.all(np.isfinite(u)), f"{name}: static solve not finite"
    with np.errstate(over="ignore"):  # a deck may hold 1e300: the test's products may overflow
        scale = abs(system.K).max() * np.abs(u).max()
        residual = np.abs(system.K @ u - f).max()
    assert not np.isfinite(scale) or residual <= 1e-9 * scale + 1e-9, f"{name}: K u != f"


def test_mutated_decks_read_cleanly_or_not_at_all(bases, tmp_path):
    _, decks = bases
    foreign_nodes = _test_abaqus_decks()[1]
    (tmp_path / "nodes.inp").write_text(foreign_nodes)
    started = time.perf_counter()
    outcomes = {"deck error": 0, "model": 0}
    for name, data in mutants(decks, DECK, N_DECKS, SEED):
        path = tmp_path / f"{name}.inp"
        path.write_bytes(data)
        try:
            model = read_deck(path)
        except DeckError as error:
            check_error(error, path, name)
            outcomes["deck error"] += 1
            continue
        check_model(model, name)
        outcomes["model"] += 1
    assert sum(outcomes.values()) == N_DECKS >= 300
    # the mutations are not all harmless, nor all fatal: both outcomes are exercised
    assert outcomes["deck error"] >= 100 and outcomes["model"] >= 30, outcomes
    assert time.perf_counter() - started < 60.0

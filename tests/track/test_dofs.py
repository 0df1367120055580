"""Table 3's "dofs in the track model": each formulation's own size through the contract."""

from __future__ import annotations

import numpy as np
import pytest

from turnout.design import PlainLineDesign
from turnout.fe.assembly import assemble
from turnout.model import build_plain_line
from turnout.track import ContactPoints, FEDirect
from turnout.track.base import POINTS_PER_WHEELSET, TrackDofs, TrackFormulation
from turnout.track.corunning import DOFS_PER_POINT, CoRunning
from turnout.track.corunning_tuning import tune_corunning
from turnout.track.modal import ModalSuperposition


@pytest.fixture(scope="module")
def line():
    model = build_plain_line(PlainLineDesign(length=12.0))
    return model, assemble(model)


def test_fe_says_its_fe_dofs_and_modal_its_modes_at_each_cutoff(line, tmp_path_factory):
    model, matrices = line
    fe = FEDirect(model, 1e-4, matrices=matrices)
    assert fe.dofs(4) == TrackDofs(model.dofs.n_dofs, "FE dofs")
    assert fe.dofs(4).text() == f"{model.dofs.n_dofs} FE dofs" and fe.dofs_per_wheelset is None
    cache = tmp_path_factory.mktemp("modes")
    counts = []
    for cutoff in (500.0, 1000.0):
        modal = ModalSuperposition(
            model, 1e-4, cutoff_hz=cutoff, matrices=matrices, cache_dir=cache
        )
        dofs = modal.dofs(4)
        assert dofs == TrackDofs(modal.n_modes, "modes") and dofs.per_wheelset is None
        counts.append(dofs.count)
    assert 0 < counts[0] < counts[1] < model.dofs.n_dofs  # fewer modes below the lower cut-off


def test_corunning_says_its_dofs_per_wheelset_and_in_all(line):
    model, matrices = line
    positions = np.array([5.0, 6.0, 7.0])
    table = tune_corunning(model, rails=["left_rail"], positions=positions, matrices=matrices)
    track = CoRunning.from_table(table, dt=1e-4)
    n = 4 * POINTS_PER_WHEELSET  # the loop's points under four wheelsets
    track.static(ContactPoints(("left_rail",) * n, np.full(n, 6.0)), np.zeros((n, 2)))
    dofs = track.dofs(4)
    per_wheelset = DOFS_PER_POINT * POINTS_PER_WHEELSET
    assert dofs == TrackDofs(4 * per_wheelset, "dofs", per_wheelset)
    assert dofs.text() == f"{per_wheelset} per wheelset ({4 * per_wheelset} in all)"


class _Section(TrackFormulation):
    """A stand-in for a model moving with each wheelset (the co-running section)."""

    name = "section"

    @property
    def dofs_per_wheelset(self) -> int | None:
        return 19

    static = state = predict = compliance = advance = lambda *a: None  # type: ignore[assignment]


class _Silent(_Section):
    name = "silent"

    @property
    def dofs_per_wheelset(self) -> int | None:
        return None


def test_the_contracts_default_reads_dofs_per_wheelset_and_refuses_to_guess():
    assert _Section(1e-5).dofs(3) == TrackDofs(57, "dofs", 19)
    assert _Section(1e-5).dofs(3).text() == "19 per wheelset (57 in all)"
    with pytest.raises(NotImplementedError, match="silent does not say its dofs"):
        _Silent(1e-5).dofs(4)

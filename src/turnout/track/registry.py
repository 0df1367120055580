"""Track formulations by name: the one list of names, their options and their constructors.

:data:`FORMULATIONS` is the list every other part of turnout takes the names from (in the
paper's order); :func:`options_for` makes a formulation's typed options
(:mod:`turnout.track.options`) and :func:`build_formulation` the formulation itself.

>>> import turnout
>>> turnout.FORMULATIONS
('fe', 'cosim', 'modal', 'modal-complex', 'corunning')
>>> from turnout.track.registry import options_for
>>> options_for("modal", {"modal_cutoff_hz": 750}).modal_cutoff_hz
750.0
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from turnout import cache
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track.base import TrackFormulation
from turnout.track.corunning import CoRunning
from turnout.track.corunning_wheelset import WheelsetCoRunning
from turnout.track.cosim import FECoSimulation
from turnout.track.fe_direct import FEDirect
from turnout.track.modal import ModalSuperposition
from turnout.track.modal_complex import ComplexModalSuperposition
from turnout.track.options import OPTION_TYPES, FormulationOptions
from turnout.validation import require_choice

FORMULATIONS: tuple[str, ...] = ("fe", "cosim", "modal", "modal-complex", "corunning")
"""The track formulations by name, in the paper's order."""

_CLASSES: dict[str, type[TrackFormulation]] = {
    cls.name: cls
    for cls in (FEDirect, FECoSimulation, ModalSuperposition, ComplexModalSuperposition, CoRunning)
}
_OPTIONS: dict[str, type[FormulationOptions]] = {cls.formulation: cls for cls in OPTION_TYPES}
if not tuple(_CLASSES) == tuple(_OPTIONS) == FORMULATIONS:  # pragma: no cover (a coding error)
    raise ImportError("FORMULATIONS, the formulation classes and their options disagree")


def formulation_class(name: str) -> type[TrackFormulation]:
    """The class of the formulation ``name``."""
    return _CLASSES[require_choice("formulation", name, FORMULATIONS)]


def frequency_formulations() -> tuple[str, ...]:
    """The formulations with a frequency response of their own (all but the co-simulation,
    whose track is the FE model's)."""
    base = TrackFormulation.frequency_response
    return tuple(n for n in FORMULATIONS if _CLASSES[n].frequency_response is not base)


def options_type(name: str) -> type[FormulationOptions]:
    """The options class of the formulation ``name``."""
    return _OPTIONS[require_choice("formulation", name, FORMULATIONS)]


def options_for(
    name: str,
    options: FormulationOptions | Mapping[str, Any] | None = None,
    where: str = "",
) -> FormulationOptions:
    """The typed options of formulation ``name``: its defaults (None), read from a mapping
    (unknown keys name the nearest known one; ``where`` prefixes names in errors), or
    ``options`` itself when it already is the formulation's options."""
    cls = options_type(name)
    if options is None or isinstance(options, Mapping):
        return cls.from_dict(options, where)
    if type(options) is not cls:
        raise InputError(
            where.rstrip(".") or "options", type(options).__name__, f"{cls.__name__} ({name})"
        )
    return options


def build_formulation(
    name: str,
    model: FEModel,
    dt: float,
    options: FormulationOptions | Mapping[str, Any] | None = None,
    *,
    matrices: SystemMatrices | None = None,
) -> TrackFormulation:
    """The formulation ``name`` of ``model`` with time step ``dt`` [s] and its ``options``
    (typed, a mapping of option names, or None for the defaults); ``matrices`` the model's
    assembled matrices where they are at hand (else assembled here)."""
    typed = options_for(name, options)
    factory: Callable[..., TrackFormulation] = _FACTORIES.get(name, _CLASSES[name])
    with cache.root_at(typed.cache_root):
        return factory(model, dt, **typed.kwargs(), matrices=matrices)


def _corunning(model: FEModel, dt: float, *, variant: str, **kwargs: Any) -> TrackFormulation:
    """Co-running: the shared-sleeper section per wheelset, or the chain per point."""
    if variant == "section":
        return WheelsetCoRunning(model, dt, **kwargs)
    return CoRunning(model, dt, **kwargs)


_FACTORIES: dict[str, Callable[..., TrackFormulation]] = {"corunning": _corunning}

"""Typed options of the track formulations: one frozen dataclass per formulation.

Each class holds what its formulation's constructor takes besides the model, the time step and
the assembled matrices, as plain values a TOML case file can give (``[track] options = {
modal_cutoff_hz = 750.0 }``) or a caller can pass as keywords (``turnout.Simulation(case,
formulation="modal", modal_cutoff_hz=750)``). Every value is checked when the object is made:
a bad one raises :class:`~turnout.errors.InputError` naming the option, the value and what is
allowed, and :meth:`FormulationOptions.from_dict` names the nearest known option for an unknown
one (``cutoff_hz`` → ``modal_cutoff_hz``).

:meth:`FormulationOptions.kwargs` turns the options into the constructor's keyword arguments
(:func:`turnout.track.registry.build_formulation` uses it); :meth:`~FormulationOptions.to_dict`
gives them back as plain data (for the results' attributes).

>>> from turnout.track.options import ModalOptions
>>> ModalOptions(modal_cutoff_hz=750.0).kwargs()["cutoff_hz"]
750.0
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, ClassVar, Self

import numpy as np

from turnout.errors import InputError
from turnout.track.cosim import PLACEMENTS
from turnout.track.cosim_transport import START_METHODS
from turnout.track.damping import ModalDampingLaw
from turnout.track.integrators import SCHEMES, GeneralizedAlpha
from turnout.validation import (
    require_choice,
    require_positive,
    require_positive_int,
    set_validated,
    unknown_key,
)

CORUNNING_VARIANTS = ("section", "chains")
"""The co-running track models: a shared-sleeper section per wheelset, or a chain per point."""
CORUNNING_TUNINGS = ("continuous", "zones")
"""How the section's parameters vary along the route: tuned everywhere, or per zone."""

_DEFAULT_DAMPING = ModalDampingLaw()
DAMPING_LAWS = ("tuned", "paper", "projected", "table")
"""The modal damping laws by name (:class:`ModalOptions`)."""


def _plain(value: Any) -> Any:
    """``value`` as plain data: tuples as lists, mappings as dicts (for JSON and TOML)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def _floats(name: str, value: Any, allowed: str) -> tuple[float, ...]:
    """A non-empty sequence of finite numbers as a tuple of floats."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise InputError(name, value, allowed)
    try:
        out = tuple(float(v) for v in np.asarray(value, dtype=float).ravel())
    except (TypeError, ValueError):
        raise InputError(name, value, allowed) from None
    if not out or not all(math.isfinite(v) for v in out):
        raise InputError(name, value, allowed)
    return out


def _optional_positive(name: str, value: Any) -> float | None:
    return None if value is None else require_positive(name, value)


def _optional_path(name: str, value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str | Path) or not str(value):
        raise InputError(name, value, "a folder or file path")
    return str(value)


@dataclass(frozen=True)
class FormulationOptions:
    """The options of one track formulation (a subclass per formulation)."""

    #: the registry name of the formulation these options belong to
    formulation: ClassVar[str] = ""

    def kwargs(self) -> dict[str, Any]:
        """The formulation constructor's keyword arguments for these options."""
        return {}

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in declaration order (not the internal fields a run sets)."""
        return tuple(f.name for f in fields(cls) if not f.metadata.get("internal"))

    def to_dict(self) -> dict[str, Any]:
        """The options as plain data (lists for tuples): what ``from_dict`` reads back."""
        return {name: _plain(getattr(self, name)) for name in self.names()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None = None, where: str = "") -> Self:
        """Options from a mapping (a TOML table, keywords); an unknown key is an
        :class:`InputError` naming the nearest known one; ``where`` prefixes the names in
        errors (``track.options.``)."""
        data = dict(data or {})
        known = cls.names()
        for key in data:
            if key not in known:
                raise unknown_key(str(key), known, where)
        try:
            return cls(**data)
        except InputError as error:
            raise InputError(f"{where}{error.parameter}", error.value, error.allowed) from None

    def with_changes(self, where: str = "", **changes: Any) -> Self:
        """A copy with ``changes`` applied, checked as :meth:`from_dict` checks."""
        current = {name: getattr(self, name) for name in self.names()}
        return type(self).from_dict({**current, **changes}, where)

    @property
    def modes_below_hz(self) -> float | None:
        """The cut-off [Hz] of the eigenmodes the formulation needs (None: it needs none)."""
        return None

    @property
    def cache_root(self) -> Path | None:
        """The disk cache's root for a run with these options (None: ``$TURNOUT_CACHE_DIR``,
        else ~/.cache/turnout): see :func:`turnout.cache.root_at`."""
        return None

    def for_points(self) -> Self:
        """The options for an analysis that loads single rail points (receptance, moving
        loads) rather than a vehicle's wheelsets: co-running becomes a chain under each point
        (a wheelset section needs a route and four points per wheelset), the others stay."""
        return self

    def along(self, rails: Sequence[str], positions: Any = None, slots: Any = None) -> Self:
        """The options for a run on ``rails`` (tuning ``positions`` [m] where the formulation
        is tuned along the rails; ``slots`` the
        :class:`~turnout.track.corunning_section.SectionSlots` of a coupled run's route):
        co-running fills what it was not given, the others ignore it."""
        return self


@dataclass(frozen=True)
class _Integrated(FormulationOptions):
    """Options of a formulation with an implicit time integrator of the generalised-α family."""

    integrator: str = "newmark"
    """``newmark`` (average acceleration), ``hht`` or ``generalized-alpha``."""
    integrator_parameter: float | None = None
    """``hht``: α (0 … 1/3, default 0.05); ``generalized-alpha``: ρ∞ (0 … 1, default 0.9)."""

    def __post_init__(self) -> None:
        require_choice("integrator", self.integrator, SCHEMES)
        if self.integrator_parameter is not None:
            if self.integrator == "newmark":
                raise InputError(
                    "integrator_parameter", self.integrator_parameter,
                    "none for newmark (hht: α, generalized-alpha: ρ∞)",
                )  # fmt: skip
            value = self.integrator_parameter
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InputError("integrator_parameter", value, "a number")
            try:
                self.scheme()
            except InputError as error:
                raise InputError("integrator_parameter", value, error.allowed) from None

    def scheme(self) -> GeneralizedAlpha:
        """The integrator's parameters."""
        return GeneralizedAlpha.named(self.integrator, self.integrator_parameter)


@dataclass(frozen=True)
class FEOptions(_Integrated):
    """``fe``: the FE track (M, C, K) in the vehicle simulation (:class:`FEDirect`)."""

    formulation: ClassVar[str] = "fe"

    def kwargs(self) -> dict[str, Any]:
        return {"scheme": self.scheme()}


@dataclass(frozen=True)
class CoSimOptions(_Integrated):
    """``cosim``: the FE track behind a pipe, staggered exchange (:class:`FECoSimulation`)."""

    formulation: ClassVar[str] = "cosim"

    placement: str = "process"
    """``process`` (a worker process) or ``inline`` (the same exchange in this process)."""
    timeout_s: float = 120.0
    """How long to wait for a reply of the worker process before giving up [s]."""
    start_method: str = "spawn"
    """How the worker process starts: ``spawn`` or ``forkserver``."""

    def __post_init__(self) -> None:
        super().__post_init__()
        require_choice("placement", self.placement, PLACEMENTS)
        set_validated(self, "timeout_s", require_positive("timeout_s", self.timeout_s))
        require_choice("start_method", self.start_method, START_METHODS)

    def kwargs(self) -> dict[str, Any]:
        return {
            "scheme": self.scheme(),
            "placement": self.placement,
            "timeout_s": self.timeout_s,
            "start_method": self.start_method,
        }


@dataclass(frozen=True)
class ModalOptions(FormulationOptions):
    """``modal``: undamped modes below a cut-off with a modal damping law
    (:class:`ModalSuperposition`)."""

    formulation: ClassVar[str] = "modal"

    modal_cutoff_hz: float = 2000.0
    """The modes kept: every undamped mode below this frequency [Hz]."""
    damping_law: str = "paper"
    """The modal damping law ζ(f): ``paper`` (the paper's Figure 4: ζ = 1 to 50 Hz, 0.0125 at
    2 kHz), ``tuned`` (fitted to this FE model's receptance at its reference nodes over
    20 Hz–2 kHz, as Chalmers tuned theirs; cached) or ``table`` (the table below). The paper's
    is the default because it gives the better crossing impact on both routes: with the tuned
    law `make run` measured P1 +9.4 % (through) and +13.2 % (diverging) of fe, with the paper's
    +1.0 % and +7.3 %, though the tuned law is closer to the FE receptance."""
    damping_frequency_hz: tuple[float, ...] | None = None
    """``table``: the law's frequencies [Hz], increasing (missing: the paper's) …"""
    damping_ratio: tuple[float, ...] | None = None
    """… and the modal damping ratio ζ at each (log-log interpolation, constant outside)."""
    static_correction: bool = False
    """Add the residual flexibility of the truncated modes at the contact points (the static
    correction of modal truncation; beyond the paper)."""
    cache_dir: str | None = None
    """The disk cache's root for the run, every kind in it (modes, complex modes, damping law,
    contact tables) in the layout of ``$TURNOUT_CACHE_DIR`` (default: that, or
    ~/.cache/turnout)."""

    def __post_init__(self) -> None:
        cutoff = require_positive("modal_cutoff_hz", self.modal_cutoff_hz)
        set_validated(self, "modal_cutoff_hz", cutoff)
        require_choice("damping_law", self.damping_law, DAMPING_LAWS)
        table = self.damping_frequency_hz is not None or self.damping_ratio is not None
        if table:
            allowed = "a list of finite numbers"
            given_f, given_z = self.damping_frequency_hz, self.damping_ratio
            f = _DEFAULT_DAMPING.frequency_hz if given_f is None else given_f
            z = _DEFAULT_DAMPING.damping_ratio if given_z is None else given_z
            f = _floats("damping_frequency_hz", f, allowed)
            zeta = _floats("damping_ratio", z, allowed)
            try:
                ModalDampingLaw(frequency_hz=f, damping_ratio=zeta)
            except InputError as error:
                bad = (
                    "damping_ratio"
                    if error.parameter == "damping_ratio"
                    else "damping_frequency_hz"
                )
                raise InputError(bad, error.value, error.allowed) from None
            set_validated(self, "damping_frequency_hz", f)
            set_validated(self, "damping_ratio", zeta)
        if table != (self.damping_law == "table"):
            raise InputError(
                "damping_law", self.damping_law,
                "'table' with damping_frequency_hz/damping_ratio, and only with them",
            )  # fmt: skip
        if not isinstance(self.static_correction, bool):
            raise InputError("static_correction", self.static_correction, "true or false")
        set_validated(self, "cache_dir", _optional_path("cache_dir", self.cache_dir))

    @property
    def damping(self) -> ModalDampingLaw | str:
        """The modal damping law ζ(f), or ``"tuned"`` (fitted when the formulation is made)."""
        if self.damping_law != "table":
            return self.damping_law
        assert self.damping_frequency_hz is not None and self.damping_ratio is not None
        return ModalDampingLaw(
            frequency_hz=self.damping_frequency_hz, damping_ratio=self.damping_ratio
        )

    @property
    def modes_below_hz(self) -> float | None:
        return self.modal_cutoff_hz

    @property
    def cache_root(self) -> Path | None:
        return None if self.cache_dir is None else Path(self.cache_dir)

    def kwargs(self) -> dict[str, Any]:
        return {
            "cutoff_hz": self.modal_cutoff_hz,
            "damping": self.damping,
            "static_correction": self.static_correction,
        }  # cache_dir is the cache's root for the whole run: registry.build_formulation


@dataclass(frozen=True)
class ModalComplexOptions(ModalOptions):
    """``modal-complex``: the same modes with the FE model's full damping, complex modes
    (:class:`ComplexModalSuperposition`)."""

    formulation: ClassVar[str] = "modal-complex"

    coupling_hz: float | None = None
    """Modes below this frequency [Hz] are coupled by the full damping ΦᵀCΦ, those above keep
    the damping law (None: all are coupled)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        set_validated(self, "coupling_hz", _optional_positive("coupling_hz", self.coupling_hz))

    def kwargs(self) -> dict[str, Any]:
        return {**super().kwargs(), "coupling_hz": self.coupling_hz}


@dataclass(frozen=True)
class CoRunningOptions(_Integrated):
    """``corunning``: a lumped track moving with the vehicle, tuned to the FE model.

    ``variant = "section"`` (default, UoB's model of the paper's Figure 2): one shared-sleeper
    cross-section per wheelset carrying every rail body the wheelset can touch, tuned to the FE
    receptance matrix along the route (:class:`~turnout.track.corunning_wheelset.
    WheelsetCoRunning`); the coupled simulation gives it the route's slots (:meth:`along`).
    ``variant = "chains"``: an independent three-layer chain under each contact point, tuned
    to the FE *point* receptance only (:class:`~turnout.track.corunning.CoRunning`): what the
    point analyses (receptance, moving load at one point per rail) use; ``rails`` and
    ``positions`` say where it is tuned."""

    formulation: ClassVar[str] = "corunning"

    variant: str = "section"
    """``section`` (a shared-sleeper section per wheelset) or ``chains`` (a chain per point)."""
    tuning: str = "continuous"
    """``section``: ``continuous`` (parameters tuned at every support and mid-span along the
    route) or ``zones`` (the paper's own: constant per zone, plain line, switch panel,
    crossing panel)."""
    table: str | None = None
    """A saved tuning table (``.npz``) to use instead of tuning (of the chosen variant)."""
    rails: tuple[str, ...] | None = None
    """The rail bodies to tune (None: every rail body of the model)."""
    positions: Mapping[str, tuple[float, ...]] | tuple[float, ...] | None = None
    """Tuning positions [m]: one list for every rail or a table rail → list (None: the rail
    pads, mid-spans and body ends)."""
    fmin_hz: float = 20.0
    """The tuned receptance's lowest frequency [Hz] …"""
    fmax_hz: float | None = None
    """… and highest [Hz] (None: 2 kHz for the section, whose crossing impact P1 lies near
    1 kHz and needs the rail's response above it fitted too; 1 kHz for the chains)."""
    n_frequencies: int = 60
    """Frequencies of the tuning (log spaced)."""
    slots: Any = field(default=None, repr=False, compare=False, metadata={"internal": True})
    """The route's :class:`~turnout.track.corunning_section.SectionSlots` (set by
    :meth:`along` in a coupled run; not an option a case gives)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        require_choice("variant", self.variant, CORUNNING_VARIANTS)
        require_choice("tuning", self.tuning, CORUNNING_TUNINGS)
        set_validated(self, "table", _optional_path("table", self.table))
        if self.rails is not None:
            rails = self.rails
            if isinstance(rails, str) or not isinstance(rails, Sequence) or not rails:
                raise InputError("rails", rails, "a non-empty list of rail body names")
            if not all(isinstance(r, str) and r for r in rails):
                raise InputError("rails", rails, "rail body names")
            set_validated(self, "rails", tuple(rails))
        positions = self.positions
        allowed = "positions along the track [m]: a list, or a table rail → list"
        if isinstance(positions, Mapping):
            if not positions:
                raise InputError("positions", positions, allowed)
            table = {str(k): _floats(f"positions.{k}", v, allowed) for k, v in positions.items()}
            set_validated(self, "positions", table)
        elif positions is not None:
            set_validated(self, "positions", _floats("positions", positions, allowed))
        fmin = require_positive("fmin_hz", self.fmin_hz)
        fmax = require_positive("fmax_hz", self.tuned_up_to_hz)
        if fmax <= fmin:
            raise InputError("fmax_hz", self.fmax_hz, f"greater than fmin_hz = {fmin:g} Hz")
        set_validated(self, "fmin_hz", fmin)
        if self.fmax_hz is not None:
            set_validated(self, "fmax_hz", fmax)
        require_positive_int("n_frequencies", self.n_frequencies)

    @property
    def tuned_up_to_hz(self) -> float:
        """The tuning band's highest frequency [Hz]: ``fmax_hz``, or the variant's default."""
        if self.fmax_hz is not None:
            return float(self.fmax_hz)
        return 2000.0 if self.variant == "section" else 1000.0

    def for_points(self) -> Self:
        return self.with_changes(variant="chains") if self.variant == "section" else self

    def along(self, rails: Sequence[str], positions: Any = None, slots: Any = None) -> Self:
        if self.variant == "section":
            return self if slots is None else replace(self, slots=slots)
        if self.table is not None or self.positions is not None:
            return self
        if positions is None:
            return self if self.rails is not None else self.with_changes(rails=tuple(rails))
        names = self.rails
        if names is None:
            names = tuple(positions) if isinstance(positions, Mapping) else tuple(rails)
        return self.with_changes(rails=names, positions=positions)

    def kwargs(self) -> dict[str, Any]:
        positions: Any = self.positions
        if isinstance(positions, Mapping):
            positions = {k: np.asarray(v, dtype=float) for k, v in positions.items()}
        elif positions is not None:
            positions = np.asarray(positions, dtype=float)
        if self.variant == "section":
            return {
                "variant": "section", "table": self.table, "scheme": self.scheme(),
                "slots": self.slots, "fmin_hz": self.fmin_hz, "fmax_hz": self.tuned_up_to_hz,
                "n_frequencies": self.n_frequencies, "zones": self.tuning == "zones",
            }  # fmt: skip
        return {
            "variant": "chains",
            "table": self.table,
            "scheme": self.scheme(),
            "rails": None if self.rails is None else list(self.rails),
            "positions": positions,
            "fmin_hz": self.fmin_hz,
            "fmax_hz": self.tuned_up_to_hz,
            "n_frequencies": self.n_frequencies,
        }


OPTION_TYPES: tuple[type[FormulationOptions], ...] = (
    FEOptions,
    CoSimOptions,
    ModalOptions,
    ModalComplexOptions,
    CoRunningOptions,
)
"""One options class per formulation (the registry orders them by its names)."""

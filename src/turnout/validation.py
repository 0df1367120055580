"""Small checks shared by every dataclass and analysis entry point."""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable, Sequence
from typing import Any

from turnout.errors import InputError


def _real(name: str, value: Any, allowed: str) -> float:
    # bool is an int and str converts with float(): neither is a number a user meant
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(name, value, allowed)
    return float(value)


def require_finite(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite number (no NaN, no ±inf), else raise
    :class:`InputError`."""
    number = _real(name, value, "a finite number is required")
    if not math.isfinite(number):
        raise InputError(name, value, "a finite number is required (not NaN or inf)")
    return number


def require_positive(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite number > 0, else raise :class:`InputError`."""
    number = _real(name, value, "a positive number is required")
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(name, value, "a finite value > 0 is required")
    return number


def require_non_negative(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite number >= 0, else raise :class:`InputError`."""
    number = _real(name, value, "a non-negative number is required")
    if not math.isfinite(number) or number < 0.0:
        raise InputError(name, value, "a finite value >= 0 is required")
    return number


SPEED_RANGE_KMH = (1.0, 400.0)
"""Speeds a time-stepped run takes [km/h]: below walking pace a run of metres takes millions
of steps (and the creepages, slip over V, lose their meaning); above, beyond any railway."""
DT_RANGE_S = (1e-7, 1e-4)
"""Time steps allowed [s]: the contact and the track's modes up to 2 kHz need ≲ 1e-4 s; below
1e-7 s a run never ends."""
MAX_STEPS = 10_000_000
"""The most time steps a run may take (100 s simulated at dt = 1e-5 s: far beyond any model's
length, and hours of CPU): more is a mistake in distance, speed or time step (issue 14)."""
MAX_RESULT_BYTES = 2 * 1024**3
"""The most memory a run's recorded result may take [bytes]; it is held about twice while
the result is made and written."""


def require_time_steps(
    distance_m: float,
    speed_kmh: float,
    dt_s: float,
    names: tuple[str, str, str] = ("distance_m", "speed_kmh", "dt"),
) -> int:
    """The number of time steps of a run over ``distance_m`` [m] at ``speed_kmh`` [km/h] with
    the step ``dt_s`` [s], each checked (``names`` are their parameters, in that order):
    finite and within :data:`SPEED_RANGE_KMH` and :data:`DT_RANGE_S`, and at most
    :data:`MAX_STEPS` steps, before a run that would never end starts."""
    distance_name, speed_name, dt_name = names
    distance = require_positive(distance_name, distance_m)
    speed = require_positive(speed_name, speed_kmh)
    low, high = SPEED_RANGE_KMH
    if not low <= speed <= high:
        raise InputError(speed_name, speed_kmh, f"{low:g} km/h ≤ speed ≤ {high:g} km/h")
    dt = require_positive(dt_name, dt_s)
    if not DT_RANGE_S[0] <= dt <= DT_RANGE_S[1]:
        raise InputError(dt_name, dt_s, f"{DT_RANGE_S[0]:g} s ≤ dt ≤ {DT_RANGE_S[1]:g} s")
    steps = max(1, round(distance / (speed / 3.6 * dt)))
    if steps > MAX_STEPS:
        raise InputError(
            distance_name, distance_m,
            f"at most {MAX_STEPS:,} time steps: {distance:g} m at {speed:g} km/h with "
            f"{dt_name} = {dt:g} s is {steps:,}",
        )  # fmt: skip
    return steps


def require_result_size(name: str, value: Any, nbytes: float, what: str, hint: str) -> None:
    """Refuse, naming ``name`` (the parameter to change) and its ``value``, a result of
    ``nbytes`` above :data:`MAX_RESULT_BYTES`; ``what`` says what it holds, ``hint`` what
    would fit."""
    if nbytes > MAX_RESULT_BYTES:
        raise InputError(
            name, value,
            f"a result within {MAX_RESULT_BYTES / 2**30:g} GiB of memory: {what} would take "
            f"{nbytes / 2**30:.1f} GiB ({hint})",
        )  # fmt: skip


def require_positive_int(name: str, value: int) -> int:
    """Return ``value`` if it is an integer >= 1, else raise :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(name, value, "an integer >= 1 is required")
    return value


def require_choice(name: str, value: Any, choices: Iterable[Any]) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise :class:`InputError`."""
    options = tuple(choices)
    if value not in options:
        raise InputError(name, value, "one of " + ", ".join(repr(c) for c in options))
    return value


def require_bool(name: str, value: Any) -> bool:
    """Return ``value`` if it is ``True`` or ``False``, else raise :class:`InputError`."""
    if not isinstance(value, bool):
        raise InputError(name, value, "true or false")
    return value


def set_validated(obj: object, name: str, value: Any) -> None:
    """Store a validated (converted) value on a frozen dataclass during ``__post_init__``."""
    object.__setattr__(obj, name, value)


def unknown_key(key: str, known: Sequence[str], where: str = "") -> InputError:
    """The error for a key that is not among ``known``: it names the key (prefixed by
    ``where``, e.g. ``track.options.``), every known one and the nearest known one."""
    near = difflib.get_close_matches(key, list(known), n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return InputError(f"{where}{key}", "unknown key", "one of " + ", ".join(known) + hint)

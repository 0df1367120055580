"""Progress of long computations, for the Python API and the command line alike.

Every long computation in turnout takes ``progress``: a callable ``progress(done, total)``
called as the work advances. :func:`reporting` turns what a caller passed into such a callable:

* ``None`` (or ``False``): no reporting at all;
* a callable: used as it is;
* ``True``: a reporter on ``sys.stderr`` (or the ``stream`` given): a rich progress bar where
  the stream is a terminal, else plain lines (for a log file) with the percentage done, the
  time elapsed and the estimated time left, one at every tenth of the work and at most every
  ``interval_s`` seconds in between.

>>> import io
>>> from turnout.progress import reporting
>>> log = io.StringIO()
>>> with reporting(True, "demo", stream=log) as progress:
...     for done in range(1, 11):
...         progress(done, 10)
>>> log.getvalue().splitlines()[-1].startswith("demo: 100 % (10/10)")
True
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TextIO

from turnout.errors import InputError

Progress = Callable[[int, int], None]
"""``progress(done, total)``: ``done`` of ``total`` units of work are finished."""

ProgressArgument = bool | Progress | None
"""What the API's ``progress=`` takes: None/False (silent), True (a reporter), a callable."""


def _duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    if seconds < 60.0:
        return f"{seconds:.0f} s"
    minutes, rest = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {rest:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class LineReporter:
    """Progress as plain lines on ``stream``: ``description: 40 % (400/1000), 12 s elapsed,
    ~18 s left``, at every tenth of the work and at most every ``interval_s`` in between."""

    def __init__(self, description: str, stream: TextIO, interval_s: float = 30.0) -> None:
        self.description = description
        self.stream = stream
        self.interval_s = interval_s
        self.start = time.monotonic()
        self._last_time = self.start
        self._last_tenth = 0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        tenth = int(10 * done / total) if total > 0 else 0
        final = 0 < total <= done
        if not final and tenth <= self._last_tenth and now - self._last_time < self.interval_s:
            return
        self._last_tenth, self._last_time = tenth, now
        elapsed = now - self.start
        if total > 0:
            line = f"{self.description}: {100.0 * done / total:.0f} % ({done}/{total})"
        else:
            line = f"{self.description}: {done} done"
        line += f", {_duration(elapsed)} elapsed"
        if 0 < done < total:
            line += f", ~{_duration(elapsed * (total - done) / done)} left"
        self.stream.write(line + "\n")
        self.stream.flush()


def _is_terminal(stream: TextIO) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if isatty is not None else False
    except (OSError, ValueError):  # a closed stream
        return False


@contextmanager
def progress_reporter(
    description: str, stream: TextIO | None = None, *, interval_s: float = 30.0
) -> Iterator[Progress]:
    """A ``progress(done, total)`` reporter on ``stream`` (default ``sys.stderr``): a rich bar
    (removed when done) on a terminal, plain lines otherwise (:class:`LineReporter`)."""
    out = sys.stderr if stream is None else stream
    if not _is_terminal(out):
        yield LineReporter(description, out, interval_s)
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(file=out), transient=True) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


@contextmanager
def reporting(
    progress: ProgressArgument, description: str, stream: TextIO | None = None
) -> Iterator[Progress | None]:
    """The callable for an API's ``progress`` argument (see the module docstring): None when
    silent, so the computation can skip the calls altogether."""
    if progress is None or progress is False:
        yield None
    elif progress is True:
        with progress_reporter(description, stream) as reporter:
            yield reporter
    elif callable(progress):
        yield progress
    else:
        raise InputError("progress", progress, "None, True or a callable progress(done, total)")

"""The track side of :class:`~turnout.track.cosim.FECoSimulation` and its message interface.

The track side is a :class:`TrackServer`: an FE solver (:class:`~turnout.track.fe_direct.FEDirect`
and its generalised-α integrator, not a copy of it) that answers three requests, each carrying
contact points and returning the rail displacement and velocity at them:

==========  =======================  ===================================================
request     payload                  the server
==========  =======================  ===================================================
static      points, forces (n, 2)    solves K u = Hᵀ F, v = a = 0, t = 0
evaluate    points                   reads u, v at the points (the track does not move)
advance     points, forces (n, 2)    integrates t_n → t_n+1 with the forces at t_n+1
==========  =======================  ===================================================

With u and v at the points each reply carries their values at the points' *slots* (the 2n × 4
dofs of the Hermite map: translations and rotations of the loaded elements' nodes), so the load
side can re-read the rail at points that moved within their elements itself, without a round
trip (:class:`~turnout.track.cosim.FECoSimulation` does).

Two transports carry the requests, with identical arithmetic on the server:

* :class:`InlineChannel`: method calls on a server in this process;
* :class:`ProcessChannel`: a worker process (``multiprocessing``, spawned by default) that gets
  the FE model and its matrices once, pickled at start-up, and then one binary frame per request
  over a :func:`multiprocessing.Pipe`: float64 words ``[kind, n, rail index × n, x × n, lateral
  offset × n, force × 2n]`` out and ``[status, u × 2n, v × 2n, slot u × 8n, slot v × 8n]``
  back, with no pickling per step.

Round trip of a two-point frame to an echo worker (``python benchmarks/cosim_lag.py
--transports``), best of four to six 5,000-trip runs on a 2-core machine shared with other jobs
(the spread across runs in brackets): pipe with pickled tuples of arrays 73 µs (73–350); shared
memory with the pipe as the doorbell 29 µs (29–156); shared memory with both sides spinning on a
flag 34 µs (34–74, and it burns a core the FE solve may need); pipe with raw float64 frames 29 µs
(29–233). The raw-frame pipe is as fast as shared memory, needs no segment life cycle (creation,
unlinking, resource tracker), takes any number of points, and gives crash detection for free: a
dead worker closes its end, so the parent reads end-of-file instead of hanging. Every wait for a
reply polls with a timeout and checks that the worker is alive. Errors raised on the track side
come back as the same exception type (:class:`~turnout.errors.InputError` included), or as a
:class:`~turnout.errors.TurnoutError` carrying the worker's traceback.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
import time
import traceback
import weakref
from multiprocessing.connection import Connection
from typing import Any, NoReturn, Protocol

import numpy as np

from turnout.errors import InputError, TurnoutError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track.base import ContactPoints, FloatArray
from turnout.track.fe_direct import FEDirect
from turnout.track.integrators import GeneralizedAlpha
from turnout.track.loads import LoadMap, as_vector
from turnout.track.slots import hermite_rows
from turnout.validation import require_choice, require_positive

KINDS = ("static", "evaluate", "advance", "quit")
START_METHODS = ("spawn", "forkserver")
STARTUP_TIMEOUT_S = 120.0
"""Least wait for the worker's start-up (a fresh interpreter, imports, the model unpickled)."""
DAEMONIC_FIX = (
    "start the Dask workers with DASK_DISTRIBUTED__WORKER__DAEMON=False (or `dask worker "
    "--no-nanny`), or run cosim with the option placement = 'inline'"
)
"""What to do where the track's process cannot be started (:func:`may_start_processes`)."""
_OK, _ERROR = 0.0, 1.0

Reply = tuple[FloatArray, FloatArray, FloatArray, FloatArray]
"""u, v at the points (n, 2) each, and u, v at their slots (8n,) each."""


# -- the track side ---------------------------------------------------------------------------
class TrackServer:
    """The FE track behind the message interface: answers :data:`KINDS` requests."""

    def __init__(
        self,
        model: FEModel,
        dt: float,
        scheme: GeneralizedAlpha | None = None,
        matrices: SystemMatrices | None = None,
    ) -> None:
        self.fe = FEDirect(model, dt, scheme=scheme, matrices=matrices)
        self._H: dict[tuple[Any, ...], LoadMap] = {}

    def handle(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> Reply:
        """Serve one request; returns u, v at ``points`` (n, 2) and at their slots (8n,)."""
        H = self._interpolation(points)
        if kind == "static":
            self.fe.static(points, _forces(points, forces))
        elif kind == "advance":
            self.fe.advance_known(H, _forces(points, forces))
        elif kind != "evaluate":
            raise InputError("request", kind, "one of static, evaluate, advance")
        u = self.fe.u[H.dofs].ravel()
        v = self.fe.v[H.dofs].ravel()
        return (
            hermite_rows(u, H.weights).reshape(-1, 2),
            hermite_rows(v, H.weights).reshape(-1, 2),
            u,
            v,
        )

    def _interpolation(self, points: ContactPoints) -> LoadMap:
        key = (points.rails, points.x.tobytes(), points.lateral_offset.tobytes())
        H = self._H.get(key)
        if H is None:
            if len(self._H) >= 4:  # a step asks at most twice (evaluate, advance) per point set
                self._H.clear()
            H = self._H[key] = self.fe.load_map(points)
        return H


def may_start_processes() -> bool:
    """Whether this process may start the track's worker process: a daemonic one may not
    (multiprocessing forbids it), and a Dask worker under a nanny is daemonic by default."""
    return not mp.current_process().daemon


def _forces(points: ContactPoints, forces: FloatArray | None) -> FloatArray:
    F = np.asarray(forces, dtype=float)
    if F.size != 2 * len(points):
        raise InputError("forces", F.shape, f"an ({len(points)}, 2) array, columns (y, z)")
    return F.reshape(-1, 2)


# -- channels -----------------------------------------------------------------------------------
class Channel(Protocol):
    """What :class:`~turnout.track.cosim.FECoSimulation` needs of a transport."""

    placement: str

    def request(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> Reply: ...

    def exchange(self, frame: FloatArray, reply: FloatArray) -> int: ...

    def close(self) -> None: ...


class InlineChannel:
    """Direct calls on a :class:`TrackServer` in this process."""

    placement = "inline"

    def __init__(self, server: TrackServer) -> None:
        self.server: TrackServer | None = server
        self._rails = server.fe.model.rail_names

    def request(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> Reply:
        if self.server is None:
            raise TurnoutError("the co-simulation track side is closed")
        return self.server.handle(kind, points, forces)

    def exchange(self, frame: FloatArray, reply: FloatArray) -> int:
        """One request as a raw frame (the module docstring's format); the reply's words after
        the status into ``reply``; returns their number."""
        if self.server is None:
            raise TurnoutError("the co-simulation track side is closed")
        return _unpack(answer(self.server, self._rails, frame), reply)

    def close(self) -> None:
        self.server = None


class ProcessChannel:
    """A :class:`TrackServer` in a worker process, reached through a pipe.

    Args:
        timeout_s: longest wait for a reply before the worker is declared hung, stopped, and a
            :class:`~turnout.errors.TurnoutError` raised (the start-up may take up to
            :data:`STARTUP_TIMEOUT_S` if that is longer). A worker that dies is noticed at once.
        start_method: ``spawn`` (default: a fresh interpreter) or ``forkserver``. A script must
            guard its entry point with ``if __name__ == "__main__":``, as for any
            :mod:`multiprocessing` program. ``fork`` is not offered: the worker would inherit the
            client's end of the pipe (so a dead client would not read as end-of-file to it) and
            any threads' locks in whatever state they were.
    """

    placement = "process"

    def __init__(
        self,
        model: FEModel,
        dt: float,
        scheme: GeneralizedAlpha | None = None,
        matrices: SystemMatrices | None = None,
        *,
        timeout_s: float = 120.0,
        start_method: str = "spawn",
    ) -> None:
        self.timeout_s = require_positive("timeout_s", timeout_s)
        require_choice("start_method", start_method, START_METHODS)
        if not may_start_processes():  # rather than multiprocessing's bare AssertionError
            raise InputError(
                "placement", "process", f"not in a daemonic process, which cannot start the "
                f"track's process: {DAEMONIC_FIX}",
            )  # fmt: skip
        self.rails = model.rail_names
        self._rail_index = {name: i for i, name in enumerate(self.rails)}
        context: Any = mp.get_context(start_method)
        self._conn, child = context.Pipe(duplex=True)
        core, restore = _share_a_core()
        self.process = context.Process(
            target=_serve,
            args=(child, model, dt, scheme, matrices, core),
            name="turnout-cosim-track",
            daemon=True,
        )
        self.process.start()
        child.close()  # the worker holds the only other end: its death reads as end-of-file
        self._broken: str | None = None
        self._polite = [True]  # ask the worker to quit first; not once it failed
        self._finalizer = weakref.finalize(
            self, _shutdown, self.process, self._conn, os.getpid(), self._polite, restore
        )
        try:
            # the worker's "ready" (or the error that kept it from starting)
            self._receive(max(self.timeout_s, STARTUP_TIMEOUT_S))
        except BaseException:
            self._polite[0] = False
            self._finalizer()
            raise

    @property
    def alive(self) -> bool:
        return self._finalizer.alive and self.process.is_alive()

    def worker_cpu_s(self) -> float | None:
        """CPU time [s] the worker has used so far (user + system; Linux ``/proc``), or None
        where it cannot be read: the co-simulation's cost is both processes'."""
        try:
            with open(f"/proc/{self.process.pid}/stat") as stream:
                fields = stream.read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError, IndexError):
            return None

    def request(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> Reply:
        reply = np.frombuffer(self._round_trip(self._encode(kind, points, forces)), np.float64)
        n = 2 * len(points)
        return (
            reply[1 : n + 1].reshape(-1, 2),
            reply[n + 1 : 2 * n + 1].reshape(-1, 2),
            reply[2 * n + 1 : 6 * n + 1],
            reply[6 * n + 1 : 10 * n + 1],
        )

    def _round_trip(self, frame: bytes) -> bytes:
        """Send ``frame``, return the reply's bytes (an error reply raised as its exception)."""
        if self._broken is not None:
            raise TurnoutError(self._broken)
        if not self._finalizer.alive:
            raise TurnoutError("the co-simulation track worker has been closed")
        try:
            try:
                self._conn.send_bytes(frame)
            except OSError as exc:
                self._fail(f"the co-simulation track worker is gone ({exc})")
            return self._receive()
        except (KeyboardInterrupt, SystemExit):  # a reply may still be on its way: out of step
            self._broken = "a co-simulation exchange was interrupted; the track state is unknown"
            self._polite[0] = False
            self._finalizer()
            raise

    def exchange(self, frame: FloatArray, reply: FloatArray) -> int:
        """One request as a raw frame (the module docstring's format, as the compiled step
        builds it); the reply's words after the status into ``reply``; returns their number."""
        return _unpack(self._round_trip(frame.tobytes()), reply)

    def close(self) -> None:
        """Stop the worker (asks it to quit, then terminates it if it does not)."""
        self._finalizer()

    def _encode(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> bytes:
        n = len(points)
        try:
            rails = [float(self._rail_index[name]) for name in points.rails]
        except KeyError as exc:
            raise InputError("rail", exc.args[0], "one of " + ", ".join(self.rails)) from None
        F = np.zeros(2 * n) if forces is None else as_vector(_forces(points, forces))
        frame = np.concatenate(
            ([float(KINDS.index(kind)), float(n)], rails, points.x, points.lateral_offset, F)
        )
        return frame.tobytes()

    def _receive(self, timeout_s: float | None = None) -> bytes:
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while not self._conn.poll(0.05):
            if not self.process.is_alive():
                code = self.process.exitcode
                self._fail(f"the co-simulation track worker died (exit code {code})")
            if time.monotonic() > deadline:
                self._fail(f"the co-simulation track worker sent no reply in {timeout_s:g} s")
        try:
            data = self._conn.recv_bytes()
        except (EOFError, OSError) as exc:
            code = self.process.exitcode
            self._fail(f"the co-simulation track worker died (exit code {code}): {exc!r}")
        if np.frombuffer(data[:8], dtype=np.float64)[0] == _ERROR:
            raise _rebuild_error(data[8:])
        return data

    def _fail(self, message: str) -> NoReturn:
        self._broken = message
        self._polite[0] = False
        self._finalizer()
        raise TurnoutError(message)


def _shutdown(
    process: Any, conn: Connection, owner: int, polite: list[bool], restore: set[int] | None
) -> None:
    """Finaliser (explicit close, garbage collection or interpreter exit): stop the worker,
    give this process back the cores it had."""
    if os.getpid() != owner:  # a forked copy of the client: the worker is not ours to stop
        conn.close()
        return
    if restore is not None:
        os.sched_setaffinity(0, restore)
    if polite[0] and process.is_alive():
        try:
            conn.send_bytes(np.array([float(KINDS.index("quit")), 0.0]).tobytes())
            process.join(5.0)
        except (OSError, ValueError):
            pass
    if process.is_alive() and polite[0]:
        process.terminate()
        process.join(5.0)
    if process.is_alive():
        process.kill()
        process.join()
    conn.close()
    process.close()


# -- the worker ---------------------------------------------------------------------------------
def _serve(
    conn: Connection,
    model: FEModel,
    dt: float,
    scheme: GeneralizedAlpha | None,
    matrices: SystemMatrices | None,
    core: int | None = None,
) -> None:
    """Worker main loop: build the server once, then answer frames until told to quit."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the client decides when the track stops
    if core is not None:
        os.sched_setaffinity(0, {core})
    try:
        server = TrackServer(model, dt, scheme, matrices)
    except Exception as exc:
        conn.send_bytes(_error_frame(exc))
        return
    rails = model.rail_names
    conn.send_bytes(np.array([_OK]).tobytes())
    while True:
        try:
            frame = np.frombuffer(conn.recv_bytes(), dtype=np.float64)
        except (EOFError, OSError):  # the client is gone
            break
        if KINDS[int(frame[0])] == "quit":
            break
        try:
            conn.send_bytes(answer(server, rails, frame))
        except OSError:  # the client is gone
            break
    conn.close()


def answer(server: TrackServer, rails: tuple[str, ...], frame: FloatArray) -> bytes:
    """The reply to one request frame (module docstring), an error reply if it fails."""
    n = int(frame[1])
    body = frame[2:]
    try:
        kind = KINDS[int(frame[0])]
        points = ContactPoints(
            tuple(rails[int(i)] for i in body[:n]), body[n : 2 * n].copy(), body[2 * n : 3 * n]
        )
        u, v, us, vs = server.handle(kind, points, body[3 * n : 5 * n].reshape(-1, 2))
        return np.concatenate(([_OK], u.ravel(), v.ravel(), us, vs)).tobytes()
    except Exception as exc:
        return _error_frame(exc)


def _unpack(data: bytes, reply: FloatArray) -> int:
    """The words of a reply after its status into ``reply`` (an error reply raised)."""
    words = np.frombuffer(data, dtype=np.float64)
    if words[0] == _ERROR:
        raise _rebuild_error(data[8:])
    reply[: words.size - 1] = words[1:]
    return int(words.size - 1)


def _share_a_core() -> tuple[int | None, set[int] | None]:
    """Put this process and the worker on one core (the one this process runs on now):
    (that core, this process's cores before), or (None, None) where affinity is not available.

    The staggered exchange alternates strictly (one side waits while the other works), so the
    two sides never need two cores at once, and on one core a hand-over is a local context
    switch, next to the caches, instead of a wake-up on another core. Measured on this 2-core
    virtual machine (the turnout with the 47 m extension, 8 moving loads, the kernels alone:
    ``benchmarks/formulations.py``): 70–75 CPU s per simulated s for both processes on one
    core, 85–96 on two, 77–88 with this process unpinned. The cores are given back when the
    channel closes."""
    getaffinity = getattr(os, "sched_getaffinity", None)
    if getaffinity is None:
        return None, None
    before = set(getaffinity(0))
    core = _current_core()
    if core is None or core not in before:
        core = max(before)
    os.sched_setaffinity(0, {core})
    return core, before


def _current_core() -> int | None:
    """The core this process last ran on (Linux ``/proc``), or None."""
    try:
        with open("/proc/self/stat") as stream:
            return int(stream.read().rsplit(")", 1)[1].split()[36])
    except (OSError, ValueError, IndexError):
        return None


def _error_frame(exc: Exception) -> bytes:
    """The exception itself if it survives pickling, else its class, message and traceback."""
    text = "".join(traceback.format_exception(exc))
    try:
        payload = pickle.dumps(("exception", exc, text))
        pickle.loads(payload)
    except Exception:
        if isinstance(exc, InputError):
            details = (exc.parameter, repr(exc.value), exc.allowed)
            payload = pickle.dumps(("input", details, text))
        else:
            payload = pickle.dumps(("text", f"{type(exc).__name__}: {exc}", text))
    return np.array([_ERROR]).tobytes() + payload


def _rebuild_error(payload: bytes) -> Exception:
    kind, detail, text = pickle.loads(payload)
    exc: Exception
    if kind == "exception":
        exc = detail
    elif kind == "input":
        exc = InputError(*detail)
    else:
        exc = TurnoutError(f"the co-simulation track worker raised {detail}")
    exc.add_note("raised in the co-simulation track worker:\n" + text)
    return exc

"""``turnout.Study``: the formulations side by side, each run an independent task.

:meth:`Study.comparison` plans the comparison of ``turnout compare``: every (route,
formulation) pair and, on the through route, the modal cut-off study (``modal`` at each cut-off
over the crossing panel), each one run of :class:`~turnout.api.simulation.Simulation` written to
its own netCDF file. :meth:`Study.run` runs them in this process one after the other
(``executor="serial"``) or on Dask (``executor="dask"``): a local cluster on this machine's cores
by default (one single-threaded worker process per core: the runs are CPU-bound), or an
existing cluster given by its scheduler address. The eigenmodes of each track model are
computed once before the runs start, so the modal runs find them in the disk cache instead of
computing them side by side. A run whose complete result is already in its file, computed from
the same inputs (case, the files it names, the code: :func:`inputs_digest`, kept in the
result's attributes), is read instead of run again: a task Dask recomputes after losing a
worker, or a comparison started again after an interruption, keeps what was finished.
:meth:`StudyResult.report` writes the figures, the numbers and ``report.html``
(:mod:`turnout.report.html`).

>>> import turnout                                                        # doctest: +SKIP
>>> study = turnout.Study.comparison(route="through", cutoffs=[750, 2000])  # doctest: +SKIP
>>> study.run(executor="dask").report("results/")                         # doctest: +SKIP
PosixPath('results/report.html')
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

from turnout import cache
from turnout._version import code_digest
from turnout.api.result import Result
from turnout.api.simulation import Simulation
from turnout.atomic import require_writable_folder
from turnout.cache import digest
from turnout.errors import InputError
from turnout.progress import ProgressArgument, reporting
from turnout.results.netcdf import read_attributes
from turnout.simulation.case import Case, load_case
from turnout.track.registry import FORMULATIONS

ROUTES = ("through", "diverging")
CUTOFFS_HZ = (100.0, 250.0, 500.0, 750.0, 1000.0, 2000.0)
CORRECTIONS = (False, True)
"""The cut-off study's variants of :meth:`Study.comparison` (``make run``): without (False)
and/or with (True) the static correction of the truncated modes (``static_correction``)."""
CORRECTED_CUTOFFS_HZ = (250.0, 500.0, 750.0, 2000.0)
"""The cut-offs run with the static correction by default (of those asked for): 2 kHz, the
production cut-off the issue's receptance target is set at; 500 and 750 Hz, where the
uncorrected model reaches fe and Fig 15 finds the higher modes hardly matter (750–2000 Hz
is also the pair of the 3 % target); 250 Hz, to show whether the correction brings fe's
peaks within reach of a low cut-off. Not 100 Hz (the crossing impact near 1 kHz is not a
quasi-static effect a static correction could restore) nor 1 kHz (between 750 Hz and 2 kHz,
which change by < 3 %): four runs of the crossing panel instead of six (~7 CPU s each)."""
CASES = Path(str(resources.files("turnout") / "cases"))
"""The route cases, shipped with the package (the repository's ``cases/`` links to them), so
``turnout compare`` finds them from any working directory."""
CUTOFF_START_M = 40.0
CUTOFF_DISTANCE_M = 10.0
"""The cut-off study's stretch (leading axle from 40 m to 50 m): the crossing panel, where
Fig 15 compares Q, after 6 m of run-in from the static start on the closure rails before the
throat (46.05 m)."""
QUICK_OPTIONS: Mapping[str, Mapping[str, Any]] = {"modal-complex": {"coupling_hz": 500.0}}
"""Options of the quick comparison's runs (the complex modes of the short plain line coupled
below 500 Hz only: its set-up would take longer than the run)."""
COST_CPU_S_PER_S = {"cosim": 90.0, "fe": 65.0, "modal-complex": 47.0, "modal": 30.0,
                    "corunning": 4.0}  # fmt: skip
"""Rough coupled costs on the turnout (README): the longest runs are submitted first."""
EXECUTORS = ("dask", "serial")
SCHEDULER_TIMEOUT_S = 10.0
INPUTS_ATTRIBUTE = "inputs_digest"
"""The result attribute with the digest of the task's inputs (:func:`inputs_digest`)."""


@dataclass(frozen=True)
class Task:
    """One run: a label, its case and where its result goes."""

    label: str
    route: str
    formulation: str
    cutoff_hz: float | None
    case: Case
    output: Path
    static_correction: bool = False


def route_case(route: str, quick: bool, cases_dir: str | Path = CASES) -> Case:
    """The case of ``route``: ``cases/<route>-*.toml``, or a short plain-line run (``quick``)."""
    if route not in ROUTES:
        raise InputError("route", route, "through, diverging or both")
    if quick:
        return Case(
            model_set={"length": 40.0}, start_m=27.0, distance_m=0.3, every=5,
            source=f"quick ({route})",
        )  # fmt: skip
    files = sorted(Path(cases_dir).glob(f"{route}-*.toml"))
    if not files:
        raise InputError("route", route, f"a case file {cases_dir}/{route}-*.toml")
    return load_case(files[0])


def plan(
    routes: Sequence[str],
    formulations: Sequence[str],
    cutoffs_hz: Sequence[float],
    out: str | Path,
    *,
    quick: bool = False,
    cases_dir: str | Path = CASES,
    corrections: Sequence[bool] = (False,),
    corrected_cutoffs_hz: Sequence[float] | None = None,
) -> list[Task]:
    """The runs of a comparison: every formulation on every route, and the modal cut-off
    study (``modal`` at each cut-off, without and/or with the static correction as
    ``corrections`` says; with it only at those of ``corrected_cutoffs_hz`` where given) on
    the through route: ``<route>-modal-cutoff-<f>Hz`` and
    ``<route>-modal-cutoff-<f>Hz-corrected``."""
    out = Path(out)
    for name in formulations:
        if name not in FORMULATIONS:
            raise InputError("formulations", name, "names among " + ", ".join(FORMULATIONS))
    cuts = []
    for cutoff in cutoffs_hz:
        try:
            cuts.append(float(cutoff))
        except (TypeError, ValueError):
            raise InputError("cutoffs", cutoff, "frequencies in Hz") from None
    flags = []
    for flag in corrections:
        if not isinstance(flag, bool):
            raise InputError("corrections", list(corrections), "a list of true/false")
        if flag not in flags:
            flags.append(flag)
    tasks = []
    for route in routes:
        base = route_case(route, quick, cases_dir)
        for name in formulations:
            options = QUICK_OPTIONS.get(name, {}) if quick else {}
            case = base.with_formulation(name).with_options(**options)
            label = f"{route}-{name}"
            tasks.append(Task(label, route, name, None, case, out / f"{label}.nc"))
        if route == "through":
            stretch = base if quick else replace(base, start_m=CUTOFF_START_M,
                                                 distance_m=CUTOFF_DISTANCE_M)  # fmt: skip
            for flag in flags:
                for cutoff in cuts:
                    if (
                        flag
                        and corrected_cutoffs_hz is not None
                        and not any(abs(cutoff - float(c)) < 1e-9 for c in corrected_cutoffs_hz)
                    ):
                        continue
                    case = stretch.with_formulation("modal").with_options(
                        modal_cutoff_hz=cutoff, static_correction=flag
                    )
                    label = f"{route}-modal-cutoff-{cutoff:g}Hz" + ("-corrected" if flag else "")
                    output = out / f"{label}.nc"
                    tasks.append(Task(label, route, "modal", cutoff, case, output, flag))
    return tasks


def inputs_digest(task: Task) -> str:
    """Digest of what ``task``'s result depends on: its case (less the case file's name and
    the output path), the contents of the files the case names (vehicle, model, profiles), its
    label and the package's code (:func:`~turnout._version.code_digest`)."""
    data = task.case.to_dict()
    del data["source"], data["output"]
    parts: list[str | bytes] = [json.dumps(data, sort_keys=True, default=str), task.label]
    for key in ("vehicle", "model", "wheel_profile", "rail_profile"):
        path = Path(str(data[key]))
        parts.append(path.read_bytes() if data[key] and path.is_file() else b"")
    return digest(*parts, code_digest())


def finished(task: Task, inputs: str) -> dict[str, Any] | None:
    """The attributes of ``task``'s result on disk if it is complete and was computed from
    the same ``inputs`` (:func:`inputs_digest`), else None (no file, another case or code, an
    interrupted run, or a file that cannot be read: it is computed again and replaced)."""
    if not task.output.is_file():
        return None
    try:
        attrs = read_attributes(task.output)  # the digest first, without the data
        if attrs.get(INPUTS_ATTRIBUTE) != inputs or not int(attrs.get("complete", 0)):
            return None
        return dict(Result.load(task.output).dataset.attrs)  # and every variable reads back
    except (OSError, ValueError, InputError):
        return None


def run_task(task: Task, reuse: bool = True) -> dict[str, Any]:
    """Run one task (on a Dask worker or here) and write its netCDF; returns its summary
    (``wall_s``: wall time of the time stepping [s], like ``cpu_s`` without the build).

    With ``reuse``, a complete result already at the task's output and computed from the same
    inputs is read instead (``reused`` in the summary, with the times of the run that wrote
    it): a task Dask computes again after losing its worker, or a study run again after an
    interruption, keeps what was finished."""
    inputs = inputs_digest(task)
    attrs = finished(task, inputs) if reuse else None
    reused = attrs is not None
    if attrs is None:
        with Simulation(task.case) as sim:
            result = sim.run(
                attrs={"label": task.label, "route": task.route, INPUTS_ATTRIBUTE: inputs}
            )
        written = result.save(task.output)  # NAME.partial.nc if the run was interrupted
        attrs = dict(result.dataset.attrs)
    else:
        written = task.output
    return {
        "label": task.label,
        "route": task.route,
        "formulation": task.formulation,
        "cutoff_hz": task.cutoff_hz,
        "static_correction": task.static_correction,
        "output": str(written),
        "complete": bool(int(attrs["complete"])),
        "cpu_s": float(attrs["cpu_s"]),
        "cpu_s_per_simulated_s": float(attrs["cpu_s_per_simulated_s"]),
        "track_dofs": attrs.get("track_dofs_text"),
        "wall_s": float(attrs["wall_s"]),
        "reused": reused,
    }


def prepare_modes(tasks: Sequence[Task], progress: ProgressArgument = None) -> None:
    """Compute (or find cached) the eigenmodes every task needs, once per track model;
    ``progress`` (:mod:`turnout.progress`) counts the modes found (~15 min for the 47 m
    turnout below 2 kHz on 2 cores, when they are not cached)."""
    from turnout.analysis.modal import cached_eigenmodes_below
    from turnout.fe.assembly import assemble
    from turnout.model import load_model

    needs: dict[str, tuple[Case, float]] = {}
    for task in tasks:
        cutoff = task.case.options.modes_below_hz
        if cutoff is not None:
            where = task.case.options.cache_root
            key = repr((task.case.model, sorted(task.case.model_set.items()), where))
            case, highest = needs.get(key, (task.case, 0.0))
            needs[key] = (case, max(highest, cutoff))
    for case, cutoff in needs.values():
        matrices = assemble(load_model(case.model, case.model_set))
        title = f"modes of {case.model} below {cutoff:g} Hz"
        with cache.root_at(case.options.cache_root), reporting(progress, title) as report:
            cached_eigenmodes_below(matrices.K, matrices.M, cutoff, progress=report)


def _expected_cost(task: Task) -> float:
    """Expected CPU seconds of ``task``: simulated time × a rough cost per simulated second."""
    simulated = task.case.distance_m / task.case.speed_m_per_s
    return simulated * COST_CPU_S_PER_S.get(task.formulation, 100.0)


def _connect(client_type: Any, address: str | None) -> Any:
    """A client of the scheduler at ``address``; an unreachable one is an input error (no
    silent fallback to a local cluster: a user who names a cluster means to use it)."""
    try:
        return client_type(address, timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(
            "scheduler",
            address,
            f"the address of a running Dask scheduler, e.g. tcp://host:8786 (could not "
            f"connect within {SCHEDULER_TIMEOUT_S:g} s: {type(error).__name__})",
        ) from None


def _require_process_workers(client: Any, address: str | None, tasks: Sequence[Task]) -> None:
    """Before any run: the cosim runs that start a track process need workers that may start
    processes, which a stock `dask worker` (daemonic under its nanny) may not."""
    from turnout.track.cosim_transport import DAEMONIC_FIX, may_start_processes

    if not any(getattr(t.case.options, "placement", None) == "process" for t in tasks):
        return
    daemonic = [w for w, may in client.run(may_start_processes).items() if not may]
    if daemonic:
        raise InputError(
            "scheduler", address, f"a cluster whose workers may start processes, for the "
            f"cosim runs' track process ({len(daemonic)} of its workers cannot): {DAEMONIC_FIX}",
        )  # fmt: skip


def _run_serial(tasks: Sequence[Task], reuse: bool, progress: Any) -> list[dict[str, Any]]:
    out = []
    for i, task in enumerate(tasks):
        out.append(run_task(task, reuse))
        if progress is not None:
            progress(i + 1, len(tasks))
    return out


def _run_dask(
    tasks: Sequence[Task], scheduler: str | None, workers: int | None, reuse: bool, progress: Any
) -> list[dict[str, Any]]:
    import dask
    from dask.distributed import Client, LocalCluster, as_completed

    # the co-simulation starts its own track process: workers must be allowed children. A
    # call that holds the GIL for minutes stops a worker's heartbeat: the scheduler's default
    # 5-minute time-to-live then kills a busy, healthy worker and recomputes its task
    # elsewhere (seen in make run, when the complex modes' dense eig held it). The compiled
    # kernels and that eig now release it (tests/test_jit_nogil.py, test_modal_complex.py),
    # a recomputed task reads a finished result from disk (run_task), and on a loaded machine
    # a heartbeat can still be late: our own cluster's nannies notice a dead worker, so the
    # time-to-live stays off for it.
    config: dict[str, object] = {"distributed.worker.daemon": False}
    if scheduler is None:
        config["distributed.scheduler.worker-ttl"] = None
    with dask.config.set(config):
        cluster = None
        if scheduler is None:
            n = workers or min(len(tasks), os.cpu_count() or 1)
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
            )
        client = _connect(Client, scheduler) if cluster is None else Client(cluster)
        try:
            if cluster is None:
                _require_process_workers(client, scheduler, tasks)
            # longest first, so that the last task to finish is a short one (Dask takes them
            # in submission order; `priority` makes it so on a busy remote cluster too)
            order = sorted(range(len(tasks)), key=lambda i: _expected_cost(tasks[i]), reverse=True)
            futures = {
                client.submit(run_task, tasks[i], reuse, pure=False, priority=-rank): i
                for rank, i in enumerate(order)
            }
            results: list[dict[str, Any] | None] = [None] * len(tasks)
            for done, future in enumerate(as_completed(futures), start=1):
                results[futures[future]] = future.result()
                if progress is not None:
                    progress(done, len(tasks))
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return [r for r in results if r is not None]


class Study:
    """A set of independent runs (:class:`Task`), planned by :meth:`comparison`.

    >>> import tempfile, turnout
    >>> study = turnout.Study.comparison(formulations=["fe", "corunning"], cutoffs=[],
    ...                                  quick=True, out=tempfile.mkdtemp())
    >>> [task.label for task in study.tasks]
    ['through-fe', 'through-corunning']
    >>> done = study.run(executor="serial")
    >>> done.report().name
    'report.html'
    """

    def __init__(self, tasks: Sequence[Task], out: str | Path = "results") -> None:
        if not tasks:
            raise InputError("tasks", list(tasks), "at least one run")
        self.tasks: tuple[Task, ...] = tuple(tasks)
        self.out = Path(out)

    def __repr__(self) -> str:
        return f"<turnout.Study of {len(self.tasks)} runs into {self.out}>"

    @classmethod
    def comparison(
        cls,
        route: str = "through",
        formulations: Sequence[str] = FORMULATIONS,
        cutoffs: Sequence[float] = CUTOFFS_HZ,
        *,
        quick: bool = False,
        out: str | Path = "results",
        cases_dir: str | Path = CASES,
        corrections: Sequence[bool] = CORRECTIONS,
        corrected_cutoffs: Sequence[float] | None = CORRECTED_CUTOFFS_HZ,
    ) -> Study:
        """The formulations side by side on ``route`` (``through``, ``diverging`` or
        ``both``: ``cases_dir/<route>-*.toml``), with the modal cut-off study at ``cutoffs``
        [Hz] on the through route, without and/or with the static correction of the
        truncated modes (``corrections``: ``(False, True)``, the default, for both; the
        corrected runs only at those of the cut-offs in ``corrected_cutoffs``, by default
        :data:`CORRECTED_CUTOFFS_HZ`, None for all; they are
        ``<route>-modal-cutoff-<f>Hz-corrected``, summaries with ``static_correction``);
        ``quick``: a short plain-line version (seconds). Each run goes to
        ``out/<route>-<formulation>.nc``."""
        if route not in (*ROUTES, "both"):
            raise InputError("route", route, "through, diverging or both")
        require_writable_folder("out", out)  # before hours of runs, not after
        routes = list(ROUTES) if route == "both" else [route]
        if isinstance(formulations, str):
            formulations = [f.strip() for f in formulations.split(",") if f.strip()]
        tasks = plan(
            routes, formulations, cutoffs, out, quick=quick, cases_dir=cases_dir,
            corrections=corrections, corrected_cutoffs_hz=corrected_cutoffs,
        )  # fmt: skip
        return cls(tasks, out)

    def run(
        self,
        executor: str = "dask",
        scheduler: str | None = None,
        workers: int | None = None,
        progress: ProgressArgument = None,
        reuse: bool = True,
    ) -> StudyResult:
        """Run every task: on Dask (``executor="dask"``: a local cluster of ``workers``
        processes, default one per core, or the running cluster at ``scheduler``; one that
        does not answer within 10 s is an :class:`InputError`), or here one after the other
        (``"serial"``). The eigenmodes the modal runs need are computed first, once per
        model. ``progress`` counts the finished runs (:mod:`turnout.progress`). ``reuse``: a
        run whose complete result is already in its output file, computed from the same case,
        files and code, is read, not run again (:func:`run_task`; False runs every one)."""
        if executor not in EXECUTORS:
            raise InputError("executor", executor, "one of " + ", ".join(map(repr, EXECUTORS)))
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise InputError("workers", workers, "a number of worker processes >= 1")
        if not isinstance(reuse, bool):
            raise InputError("reuse", reuse, "True or False")
        if executor == "serial" and (scheduler is not None or workers is not None):
            raise InputError("executor", executor, "'dask' with a scheduler or workers")
        started = time.perf_counter()
        prepare_modes(self.tasks, progress if progress is True else None)
        with reporting(progress, "runs") as report:
            if executor == "serial":
                summaries = _run_serial(self.tasks, reuse, report)
            else:
                summaries = _run_dask(self.tasks, scheduler, workers, reuse, report)
        cases = {task.label: task.case for task in self.tasks}
        return StudyResult(summaries, time.perf_counter() - started, self.out, cases=cases)


class StudyResult:
    """The runs of a :class:`Study`: their ``summaries`` (label, route, formulation,
    cut-off, output file, CPU and wall times), the study's wall time ``wall_s`` [s] (modes,
    cluster start-up and runs) and the folder ``out`` of its files.

    >>> import tempfile, turnout
    >>> study = turnout.Study.comparison(formulations=["corunning"], cutoffs=[], quick=True,
    ...                                  out=tempfile.mkdtemp())
    >>> done = study.run(executor="serial")
    >>> done.labels
    ['through-corunning']
    >>> done.result("through-corunning").complete
    True
    """

    def __init__(
        self,
        summaries: Sequence[Mapping[str, Any]],
        wall_s: float,
        out: str | Path,
        *,
        cases: Mapping[str, Case] | None = None,
    ) -> None:
        self.summaries = [dict(s) for s in summaries]
        self.wall_s = float(wall_s)
        self.out = Path(out)
        self.cases = dict(cases or {})
        """The runs' cases by label, where known (else read from their files)."""

    def __repr__(self) -> str:
        return f"<turnout.StudyResult of {len(self.summaries)} runs, {self.wall_s:.0f} s>"

    @property
    def labels(self) -> list[str]:
        """The runs' labels (``through-fe``, ``through-modal-cutoff-750Hz``, …)."""
        return [s["label"] for s in self.summaries]

    def result(self, label: str) -> Result:
        """The :class:`Result` of the run ``label`` (read from its file)."""
        for summary in self.summaries:
            if summary["label"] == label:
                return Result.load(summary["output"])
        raise InputError("label", label, "one of " + ", ".join(self.labels))

    def report(self, out_dir: str | Path | None = None) -> Path:
        """Figures, ``agreement.json`` and ``report.html`` in ``out_dir`` (default: the
        study's folder), with the co-running section's tuning error per route where a
        co-running run is in the study (its tuned table from the cache; one that cannot be
        had is warned about and left out); returns the report's path."""
        from turnout.report.html import write_report
        from turnout.report.section_tuning import section_tunings

        tunings = section_tunings(self._corunning_cases())
        return write_report(
            self.summaries, Path(out_dir or self.out), wall_s=self.wall_s,
            section_tunings=tunings,
        )  # fmt: skip

    def _corunning_cases(self) -> dict[str, Case]:
        """Route → case of the study's co-running run on it (the first), from the plan or
        from the run's file; a case that cannot be read is warned about and left out."""
        import warnings

        from turnout.simulation.case import case_from_dict

        out: dict[str, Case] = {}
        for s in self.summaries:
            if s["formulation"] != "corunning" or s.get("cutoff_hz") is not None:
                continue
            if s["route"] in out:
                continue
            case = self.cases.get(s["label"])
            if case is None:
                try:
                    case = case_from_dict(Result.load(s["output"]).case, source=s["output"])
                except Exception as error:
                    warnings.warn(
                        f"the case of {s['label']} could not be read ({error}): its co-running "
                        "tuning error is left out of the report",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                    continue
            out[s["route"]] = case
        return out

    def agreement(self, out_dir: str | Path | None = None) -> dict[str, Any]:
        """The numbers of the report (``agreement.json``; :mod:`turnout.report.agreement`),
        read from ``out_dir`` after :meth:`report`."""
        import json

        path = Path(out_dir or self.out) / "agreement.json"
        if not path.is_file():
            raise InputError("agreement", str(path), "a report written first (report())")
        return dict(json.loads(path.read_text(encoding="utf-8")))

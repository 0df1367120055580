"""`turnout compare`: the formulations side by side, each run an independent Dask task.

Every (route, formulation) pair, and on the through route every modal cut-off of the study, is
one run of :mod:`turnout.simulation` written to its own netCDF file. The runs go to a Dask
cluster: a local one on this machine's cores by default (one single-threaded worker process
per core: the runs are CPU-bound and hold the GIL), or an existing cluster given by its
scheduler address. The eigenmodes of each track model are computed once before the runs are
submitted, so the modal runs find them in the disk cache instead of computing them side by
side.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from turnout.errors import InputError
from turnout.simulation.case import Case, load_case
from turnout.track.registry import FORMULATIONS

ROUTES = ("through", "diverging")
CUTOFFS_HZ = (100.0, 250.0, 500.0, 750.0, 1000.0, 2000.0)
CASES = Path("cases")
CUTOFF_START_M = 40.0
CUTOFF_DISTANCE_M = 10.0
"""The cut-off study's stretch (leading axle from 40 m to 50 m): the crossing panel, where
Fig 15 compares Q, after 6 m of run-in from the static start on the closure rails before the
throat (46.05 m)."""
COST_CPU_S_PER_S = {"cosim": 170.0, "fe": 105.0, "modal-complex": 80.0, "modal": 62.0,
                    "corunning": 30.0}  # fmt: skip
"""Rough coupled costs on the turnout (README): the longest runs are submitted first."""


@dataclass(frozen=True)
class Task:
    """One run: a label, its case and where its result goes."""

    label: str
    route: str
    formulation: str
    cutoff_hz: float | None
    case: Case
    output: Path


def route_case(route: str, quick: bool, cases_dir: Path = CASES) -> Case:
    """The case of ``route``: ``cases/<route>-*.toml``, or a short plain-line run (``quick``)."""
    if route not in ROUTES:
        raise InputError("--route", route, "through, diverging or both")
    if quick:
        return Case(
            model_set={"length": 40.0}, start_m=27.0, distance_m=0.3, every=5,
            source=f"quick ({route})",
        )  # fmt: skip
    files = sorted(cases_dir.glob(f"{route}-*.toml"))
    if not files:
        raise InputError("--route", route, f"a case file {cases_dir}/{route}-*.toml")
    return load_case(files[0])


def plan(
    routes: Sequence[str],
    formulations: Sequence[str],
    cutoffs_hz: Sequence[float],
    out: Path,
    *,
    quick: bool = False,
    cases_dir: Path = CASES,
) -> list[Task]:
    """The runs of a comparison: every formulation on every route, and the modal cut-off
    study (``modal`` at each cut-off) on the through route."""
    for name in formulations:
        if name not in FORMULATIONS:
            raise InputError("--formulations", name, "names among " + ", ".join(FORMULATIONS))
    tasks = []
    for route in routes:
        base = route_case(route, quick, cases_dir)
        for name in formulations:
            options = {"coupling_hz": 500.0} if name == "modal-complex" and quick else {}
            case = base.with_formulation(name).with_options(**options)
            label = f"{route}-{name}"
            tasks.append(Task(label, route, name, None, case, out / f"{label}.nc"))
        if route == "through":
            stretch = base if quick else replace(base, start_m=CUTOFF_START_M,
                                                 distance_m=CUTOFF_DISTANCE_M)  # fmt: skip
            for cutoff in cutoffs_hz:
                cut = {"modal_cutoff_hz": float(cutoff)}
                case = replace(stretch, formulation="modal", options=cut)
                label = f"{route}-modal-cutoff-{cutoff:g}Hz"
                tasks.append(Task(label, route, "modal", float(cutoff), case, out / f"{label}.nc"))
    return tasks


def run_task(task: Task) -> dict[str, Any]:
    """Run one task (on a Dask worker or here) and write its netCDF; returns its summary
    (``wall_s``: wall time of the time stepping [s], like ``cpu_s`` without the build)."""
    from turnout.results.netcdf import write_dataset
    from turnout.results.simulation import simulation_dataset
    from turnout.simulation.run import Runner, build_simulation

    sim = build_simulation(task.case)
    try:
        start = time.perf_counter()
        record = Runner(sim).run()
        wall_s = time.perf_counter() - start
    finally:
        getattr(sim.track, "close", lambda: None)()
    extra = {"n_track_dofs": sim.model.dofs.n_dofs, "label": task.label, "route": task.route}
    ds = simulation_dataset(record, task.case, sim.vehicle.axle_offsets, extra)
    write_dataset(ds, task.output)
    return {
        "label": task.label,
        "route": task.route,
        "formulation": task.formulation,
        "cutoff_hz": task.cutoff_hz,
        "output": str(task.output),
        "complete": record.complete,
        "cpu_s": record.cpu_s,
        "cpu_s_per_simulated_s": float(ds.attrs["cpu_s_per_simulated_s"]),
        "n_track_dofs": sim.model.dofs.n_dofs,
        "wall_s": wall_s,
    }


def prepare_modes(tasks: Sequence[Task]) -> None:
    """Compute (or find cached) the eigenmodes every modal task needs, once per track model."""
    from turnout.analysis.modal import cached_eigenmodes_below
    from turnout.fe.assembly import assemble
    from turnout.model import load_model

    needs: dict[tuple[str, str], float] = {}
    for task in tasks:
        cutoff = task.case.options.modes_below_hz
        if cutoff is not None:
            key = (task.case.model, repr(sorted(task.case.model_set.items())))
            needs[key] = max(needs.get(key, 0.0), cutoff)
    for (model_name, _), cutoff in needs.items():
        case = next(t.case for t in tasks if t.case.model == model_name)
        matrices = assemble(load_model(case.model, case.model_set))
        cached_eigenmodes_below(matrices.K, matrices.M, cutoff)


def run_tasks(
    tasks: Sequence[Task],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``tasks`` on Dask (a local cluster, or the one at ``scheduler``); summaries in the
    order of ``tasks``. With ``workers=0`` they run one after the other in this process."""
    if workers == 0:
        out = []
        for i, task in enumerate(tasks):
            out.append(run_task(task))
            if progress is not None:
                progress(i + 1, len(tasks))
        return out
    import dask
    from dask.distributed import Client, LocalCluster, as_completed

    # the co-simulation starts its own track process: workers must be allowed children
    with dask.config.set({"distributed.worker.daemon": False}):
        cluster = None
        if scheduler is None:
            n = workers or min(len(tasks), os.cpu_count() or 1)
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            )
        client = _connect(Client, scheduler) if cluster is None else Client(cluster)
        try:
            # longest first, so that the last task to finish is a short one (Dask takes them
            # in submission order; `priority` makes it so on a busy remote cluster too)
            order = sorted(range(len(tasks)), key=lambda i: _expected_cost(tasks[i]), reverse=True)
            futures = {
                client.submit(run_task, tasks[i], pure=False, priority=-rank): i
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


def _expected_cost(task: Task) -> float:
    """Expected CPU seconds of ``task``: simulated time × a rough cost per simulated second."""
    simulated = task.case.distance_m / task.case.speed_m_per_s
    return simulated * COST_CPU_S_PER_S.get(task.formulation, 100.0)


SCHEDULER_TIMEOUT_S = 10.0


def _connect(client_type: Any, address: str | None) -> Any:
    """A client of the scheduler at ``address``; an unreachable one is an input error (no
    silent fallback to a local cluster: a user who names a cluster means to use it)."""
    try:
        return client_type(address, timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(
            "--scheduler",
            address,
            f"the address of a running Dask scheduler, e.g. tcp://host:8786 (could not "
            f"connect within {SCHEDULER_TIMEOUT_S:g} s: {type(error).__name__})",
        ) from None

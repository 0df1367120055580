"""Speed-up of `turnout compare` from Dask: the same runs one after the other in this process
and as tasks on a local cluster with one worker per core, in one go.

    python benchmarks/compare_dask.py [--cutoffs 100,250,500,750,1000,2000] [--workers N]

The runs are the modal cut-off study of the through route (the leading axle over the crossing
panel, 40-50 m, at 160 km/h): six independent runs of 10-25 s each, a fair sample of what
`make run` hands to Dask. Printed: wall time of each way and their ratio, and the CPU time of
the runs (their own accounting, summed), which Dask does not reduce. The modes must be cached
(run `make run` or `turnout modes --model turnout --set extension_front=47` once).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from turnout.api.study import Study, plan, prepare_modes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cutoffs", default="100,250,500,750,1000,2000")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    cutoffs = [float(c) for c in args.cutoffs.split(",")]
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        tasks = [t for t in plan(["through"], [], cutoffs, out) if t.cutoff_hz is not None]
        prepare_modes(tasks)
        figures = {}
        study = Study(tasks, out)
        dask_way = (f"Dask, {args.workers} workers", "dask", args.workers)
        ways = (("in sequence", "serial", None), dask_way)
        for label, executor, workers in ways:
            start = time.perf_counter()
            summaries = study.run(executor, workers=workers, reuse=False).summaries  # both run
            wall = time.perf_counter() - start
            cpu = sum(s["cpu_s"] for s in summaries)
            figures[label] = wall
            print(f"{label:20s} wall {wall:7.1f} s   CPU of the runs {cpu:7.1f} s")
        sequential, parallel = figures.values()
        print(f"speed-up {sequential / parallel:.2f} on {args.workers} workers ({len(tasks)} runs)")


if __name__ == "__main__":
    main()

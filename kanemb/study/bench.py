"""Study throughput benchmark: runs per second of the demo study on the local pool (or a scheduler).

>>> from kanemb.study.bench import bench_study_definition
>>> bench_study_definition(runs=4)["runs"]
4

Used by the benchmarks::

    from kanemb.study.bench import measure_throughput
    r = measure_throughput(runs=40, workers=2)   # {"runs_per_s": ..., "per_run_s": ..., ...}

or from the shell: ``python -m kanemb.study.bench --runs 40 --workers 2``.
"""

from __future__ import annotations

import os
import tempfile
import time

from kanemb.study.runner import Progress, run_study
from kanemb.study.spec import Study
from kanemb.study.store import read_study


def bench_study_definition(
    runs: int = 40, seed: int = 1, altitude: float = 100.0, factory: str = "kanemb.study.demo:prps"
) -> dict:
    """The benchmark study: the demo parachute-payload model with four dispersions and five outputs."""
    return {
        "name": "bench",
        "factory": factory,
        "seed": seed,
        "runs": runs,
        "parameters": {
            "bodies.payload.mass": {"normal": {"mean": 100.0, "std": 8.0}},
            "forces.canopy_drag.cds": {"uniform": {"low": 27.0, "high": 33.0}},
            "environment.wind.velocity[0]": {
                "truncated_normal": {"mean": 5.0, "std": 3.0, "low": 0.0, "high": 12.0}
            },
            "environment.wind.velocity[1]": {"normal": {"mean": 0.0, "std": 2.0}},
            "initial.altitude": altitude,
            "forces.riser.stiffness": 5000.0,
        },
        "outputs": {
            "peak_riser_tension": {"max": "forces/riser/tension"},
            "descent_rate_20m": {
                "at": "bodies/payload/descent_rate",
                "when": "bodies/payload/altitude",
                "crosses": 20.0,
            },
            "landing": {"landing": "payload"},
            "t_ground": {"event_time": "ground"},
        },
    }


def measure_throughput(
    runs: int = 40,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    altitude: float = 100.0,
    path: str | None = None,
) -> dict:
    """Run the benchmark study from scratch and return timings.

    Returns {runs, workers, wall_s (whole sweep incl. warm-up and pool start), startup_s (time to the
    first finished run), steady_runs_per_s (after the first run), runs_per_s (runs / wall_s),
    per_run_s (mean wall time of one run inside its worker), failed}.
    """

    study = Study.from_dict(bench_study_definition(runs=runs, altitude=altitude))
    tmpdir = None
    if path is None:
        tmpdir = tempfile.mkdtemp(prefix="kanemb-bench-")
        path = os.path.join(tmpdir, "bench.h5")
    t0 = time.time()
    s = run_study(
        study,
        path,
        workers=workers,
        scheduler=scheduler,
        client=client,
        restart=True,
        progress=Progress(study.n_runs, stream=open(os.devnull, "w")),
    )
    T = read_study(path)
    fin = sorted(t for t in T.runs["finished_at"] if t > 0)
    wall = s["wall_time"]
    startup = fin[0] - t0 if fin else float("nan")
    steady = (len(fin) - 1) / (fin[-1] - fin[0]) if len(fin) > 1 and fin[-1] > fin[0] else float("nan")
    out = {
        "runs": runs,
        "workers": workers or os.cpu_count(),
        "wall_s": wall,
        "startup_s": startup,
        "steady_runs_per_s": steady,
        "runs_per_s": runs / wall if wall > 0 else float("nan"),
        "per_run_s": float(T.runs["wall_time"][T.ok].mean()) if T.ok.any() else float("nan"),
        "failed": s["failed"],
    }
    if tmpdir:
        for p in os.listdir(tmpdir):
            os.remove(os.path.join(tmpdir, p))
        os.rmdir(tmpdir)
    return out


if __name__ == "__main__":
    import argparse
    import json

    ap = argparse.ArgumentParser(description="kanemb study throughput (demo model)")
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args()
    print(json.dumps(measure_throughput(a.runs, a.workers, a.scheduler), indent=2))

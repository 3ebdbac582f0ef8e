"""The Python side of one study run of the PRPS drop: CPU outside the compiled integrator calls.

    python benchmarks/run_overhead.py [--rounds 3] [--reps 15] [--ref DIR]
    python benchmarks/run_all.py --only run_overhead

Run 0 of examples/prps_dispersion.yaml, as a worker runs it (`kanemb.study.runner.run_one`), in a
fresh interpreter per round: `per_run_cpu` of benchmarks/prps_study.py (CPU-time minima of `reps`
repeats: the whole run, the compiled integrator calls inside it, and what is left: the model build,
the Python between the calls, the event actions, the recording and the outputs), and the CPU of the
pieces of that rest (minima over the same repeats). `--ref DIR` runs another checkout of kanemb (its
root, put first on PYTHONPATH) on the same example and model file, round by round interleaved with
this one, so both see the same load; the figures are minima over all rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

_PROBE = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
import kanemb
from prps_study import _study, per_run_cpu
from kanemb.simulate import run as R
from kanemb.study import runner

reps = int(sys.argv[2])
out = per_run_cpu(reps)
out["kanemb"] = kanemb.__file__
# the pieces of what is outside the integrator (CPU minima over the repeats)
study = _study()
task = runner.make_task(study, 0)
acc = {}

def timed(owner, name, key):
    f = getattr(owner, name)

    def g(*a, **k):
        c = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[key] = acc.get(key, 0.0) + time.process_time() - c

    setattr(owner, name, g)

timed(runner, "build_model", "build_model_cpu_s")
timed(R, "apply_actions", "event_actions_cpu_s")
timed(R._Sink, "append", "recording_cpu_s")
timed(R._Sink, "result", "results_cpu_s")
timed(runner, "_evaluate_outputs", "outputs_cpu_s")
best = {}
for _ in range(reps):
    acc.clear()
    runner.run_one(task)
    for k, v in acc.items():
        best[k] = min(best.get(k, float("inf")), v)
out["pieces"] = best
print(json.dumps(out))
"""


def _round(pythonpath: str | None, reps: int) -> dict:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (pythonpath, env.get("PYTHONPATH")) if p)
    # run from outside any checkout: the current folder comes first on sys.path
    p = subprocess.run(
        [sys.executable, "-c", _PROBE, HERE, str(reps)],
        env=env,
        capture_output=True,
        text=True,
        cwd=os.path.dirname(ROOT),
    )
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-800:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def _merge(rows: list[dict]) -> dict:
    out = {k: min(r[k] for r in rows) for k in rows[0] if isinstance(rows[0][k], float)}
    out["integrator_calls"] = rows[0]["integrator_calls"]
    out["pieces"] = {k: min(r["pieces"][k] for r in rows) for k in rows[0]["pieces"]}
    out["kanemb"] = rows[0]["kanemb"]
    return out


def run_overhead(rounds: int = 3, reps: int = 15, ref: str | None = None) -> dict:
    """Per-run CPU of run 0 of the example (see the module docstring), this tree and optionally a
    reference checkout, interleaved; minima over `rounds` fresh interpreters of `reps` repeats."""
    sides = {"this": ROOT} | ({"ref": os.path.abspath(ref)} if ref else {})
    rows: dict[str, list] = {k: [] for k in sides}
    load0 = os.getloadavg()
    for _ in range(rounds):
        for k, pp in sides.items():
            rows[k].append(_round(pp, reps))
    out = {k: _merge(v) for k, v in rows.items()}
    out.update(rounds=rounds, reps=reps, loadavg_before=load0, loadavg_after=os.getloadavg())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--ref", default=None, help="another checkout's root, measured interleaved")
    a = ap.parse_args(argv)
    print(json.dumps(run_overhead(a.rounds, a.reps, a.ref), indent=2))


if __name__ == "__main__":
    main()

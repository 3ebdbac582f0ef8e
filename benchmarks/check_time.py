"""Wall time of `kanemb check FILE` in a fresh process (what an editor or CI pays per file).

    python benchmarks/check_time.py [--reps 15] [--ref DIR]

Each repeat starts a new interpreter that runs the CLI's check of one shipped model file; the figure
is the minimum over the repeats (a shared machine: minima over many short runs). `--ref DIR` times
another checkout of kanemb (its package directory's parent, put first on PYTHONPATH) interleaved with
this one, run by run, so both see the same load. `import numba` alone is timed the same way.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MODEL = os.path.join(ROOT, "models", "prps", "ringsail_reefed.yaml")
_RUN = (
    "import sys, json\n"
    "from kanemb.cli import main\n"
    "code = main(['check', sys.argv[1]])\n"
    "print(json.dumps({'code': code, 'numba': 'numba' in sys.modules}), file=sys.stderr)\n"
)


def _once(args, pythonpath=None) -> tuple[float, str]:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (pythonpath, env.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    # run from outside any checkout: the current folder comes first on sys.path
    p = subprocess.run(
        [sys.executable, *args], env=env, capture_output=True, text=True, cwd=os.path.dirname(ROOT)
    )
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-400:])
    return dt, p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""


def check_time(reps: int = 15, ref: str | None = None, model: str = MODEL) -> dict:
    """Minimum wall time [s] of a fresh-process `kanemb check` of `model` (and of a reference checkout,
    interleaved), with whether numba was imported, and of `python -c "import numba"`."""
    sides = {"this": ROOT} | ({"ref": os.path.abspath(ref)} if ref else {})
    times: dict[str, list] = {k: [] for k in sides}
    info: dict[str, dict] = {}
    numba_t = []
    for _ in range(reps):
        for k, pp in sides.items():
            dt, line = _once(["-c", _RUN, model], pp)
            times[k].append(dt)
            info[k] = json.loads(line)
        numba_t.append(_once(["-c", "import numba"])[0])
    out = {
        "model": os.path.relpath(model, ROOT),
        "reps": reps,
        "check_s": min(times["this"]),
        "check_imports_numba": info["this"]["numba"],
        "import_numba_s": min(numba_t),
        "loadavg": os.getloadavg(),
    }
    if ref:
        out["ref_check_s"] = min(times["ref"])
        out["ref_check_imports_numba"] = info["ref"]["numba"]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--ref", default=None, help="another checkout's root, timed interleaved")
    a = ap.parse_args(argv)
    print(json.dumps(check_time(a.reps, a.ref), indent=2))


if __name__ == "__main__":
    main()

"""What a new user sees: fresh clone, fresh venv, `pip install -e .`, first run, later runs.

    python benchmarks/coldstart.py            # prints the figures as JSON (about 6 min on 2 cores)

Steps, each a subprocess timed by wall clock:
1. `git clone` of this checkout's HEAD into a temporary directory (no numba cache in it);
2. `python -m venv` and `pip install -e .` (the package registry as configured; the build backend
   warms numba's cache up): `install_s`;
3. `kanemb run models/prps/flat_circular_drop.yaml -o out.h5` (the whole drop, as the README says):
   `first_run_s`, and `first_run_compiled` = whether it printed the compile notice;
4. the same run twice more: `warm_run_s` (the faster), and `python -c "import kanemb, numba"`;
5. the cache removed (`git clean` of the package), a second venv and `pip install -e .` with
   `KANEMB_BUILD_WARMUP=0`: `install_no_warmup_s`, and its first run, which compiles the kernels
   (`first_run_no_warmup_s`: the first run before the warm-up existed, and whenever the install's
   cache misses).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DROP = os.path.join("models", "prps", "flat_circular_drop.yaml")
COMPILING = "compiling kernels (first run after install)"


def _timed(cmd, **kw):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    return time.perf_counter() - t0, p


def first_run(python=sys.executable, keep=None) -> dict:
    """The figures of the module docstring; `keep`: a directory to build in (kept), else a temp one."""
    out = {"model": DROP, "loadavg_start": os.getloadavg()}
    with tempfile.TemporaryDirectory(prefix="kanemb-coldstart-") as tmp:
        base = keep or tmp
        src = os.path.join(base, "kanemb")
        head = subprocess.run(
            ["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        subprocess.run(["git", "clone", "-q", ROOT, src], check=True)
        subprocess.run(["git", "-C", src, "checkout", "-q", head], check=True)
        out["commit"] = head
        venv = os.path.join(base, "venv")
        env = {
            k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "VIRTUAL_ENV", "PYTHONPATH")
        }
        out["venv_s"], p = _timed([python, "-m", "venv", venv], env=env)
        pip = [os.path.join(venv, "bin", "python"), "-m", "pip", "install", "-q", "-e", "."]
        out["install_s"], p = _timed(pip, cwd=src, env=env)
        if p.returncode != 0:
            out["error"] = (p.stderr or p.stdout)[-800:]
            return out
        exe = os.path.join(venv, "bin", "kanemb")
        run = [exe, "run", DROP, "-o", os.path.join(base, "out.h5"), "--overwrite"]
        out["first_run_s"], p = _timed(run, cwd=src, env=env)
        out["first_run_compiled"] = COMPILING in p.stderr
        if p.returncode != 0:
            out["error"] = (p.stderr or p.stdout)[-800:]
            return out
        warm = []
        for _ in range(2):
            t, p = _timed(run + ["--quiet"], cwd=src, env=env)
            warm.append(t)
        out["warm_run_s"] = min(warm)
        out["import_only_s"] = min(
            _timed([os.path.join(venv, "bin", "python"), "-c", "import kanemb, numba"], cwd=src, env=env)[0]
            for _ in range(2)
        )
        # the same without the warm-up: what an install cost and a first run took before it (and
        # what a first run takes when the install's cache misses: another numba, another CPU)
        venv0 = os.path.join(base, "venv-no-warmup")
        subprocess.run([python, "-m", "venv", venv0], env=env, check=True)
        env0 = dict(env, KANEMB_BUILD_WARMUP="0")
        pip0 = [os.path.join(venv0, "bin", "python"), "-m", "pip", "install", "-q", "-e", "."]
        subprocess.run(["git", "-C", src, "clean", "-qfdx", "kanemb"], check=True)  # the cache goes
        out["install_no_warmup_s"], p = _timed(pip0, cwd=src, env=env0)
        if p.returncode != 0:
            out["error"] = (p.stderr or p.stdout)[-800:]
            return out
        run0 = [os.path.join(venv0, "bin", "kanemb")] + run[1:]
        out["first_run_no_warmup_s"], p = _timed(run0, cwd=src, env=env0)
        out["first_run_no_warmup_compiled"] = COMPILING in p.stderr
    out["loadavg_end"] = os.getloadavg()
    return out


if __name__ == "__main__":
    print(json.dumps(first_run(), indent=1))

"""MuJoCo at its best for the peer rows: a C loop compiled against the wheel's libmujoco, and the Python
bindings with their profiler timer removed.

The Python bindings install a timer callback (`mjcb_time`) on import that costs 25-30 % of `mj_step` on a
12-DoF chain, and `mujoco.set_mjcb_time(None)` does not clear it; the raw pointer is cleared here through
ctypes. The C loop (`mujoco_loop.c`) never installs one.
"""

from __future__ import annotations

import atexit
import ctypes
import glob
import json
import os
import shutil
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def _wheel_paths(mujoco):
    d = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(d, "libmujoco.so*")))
    if not libs:
        raise RuntimeError(f"no libmujoco.so in {d}")
    return d, libs[0]


def clear_profiler_timer(mujoco) -> bool:
    """Set libmujoco's global `mjcb_time` to NULL; returns True if it was set before."""
    _, lib = _wheel_paths(mujoco)
    handle = ctypes.CDLL(lib)  # the library the bindings already loaded: dlopen returns the same handle
    cb = ctypes.c_void_p.in_dll(handle, "mjcb_time")
    was_set = cb.value is not None
    cb.value = None
    return was_set


_BUILD = {}


def _harness(mujoco) -> str:
    """Compile benchmarks/mujoco_loop.c against the installed wheel once per process; its path (the
    build directory is removed at exit)."""
    if "exe" in _BUILD:
        return _BUILD["exe"]
    d, lib = _wheel_paths(mujoco)
    tmp = tempfile.mkdtemp(prefix="kanemb-mujoco-loop-")
    atexit.register(shutil.rmtree, tmp, True)
    exe = os.path.join(tmp, "mujoco_loop")
    cmd = ["cc", "-O2", "-o", exe, os.path.join(HERE, "mujoco_loop.c"), "-I", os.path.join(d, "include"), lib]
    r = subprocess.run(cmd + [f"-Wl,-rpath,{d}"], capture_output=True, text=True, check=False)
    if r.returncode:
        raise RuntimeError(f"compiling mujoco_loop.c failed: {r.stderr.strip()[:500]}")
    _BUILD["exe"] = exe
    return exe


def c_loop(mujoco, xml: str, n_forward=2000, n_steps=2000, reps=20, processes=1) -> dict:
    """Time mj_forward / mj_step of the MJCF text xml in the C harness (best per call, us), best over
    `processes` fresh processes: the same loop's figure varies by process (1.26 to 2.2 us for the
    rigid 12-DoF mj_forward in runs of one day), so MuJoCo gets its best process, as it would
    with a lucky placement of its buffers."""
    exe = _harness(mujoco)
    best: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "model.xml")
        with open(path, "w") as f:
            f.write(xml)
        for _ in range(processes):
            r = subprocess.run(
                [exe, path, str(n_forward), str(n_steps), str(reps)],
                capture_output=True,
                text=True,
                check=False,
            )
            if r.returncode:
                raise RuntimeError(f"mujoco_loop failed: {r.stderr.strip()[:500]}")
            one = json.loads(r.stdout)
            if not best:
                best = one
            for key in ("forward_us", "step_us"):
                best[key] = min(best[key], one[key])
        best["processes"] = processes
        return best

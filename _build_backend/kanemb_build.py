"""kanemb's PEP 517 build backend: setuptools, plus a numba warm-up after an editable build.

`pip install -e .` builds through `build_editable`; after setuptools has built the editable wheel,
the warm-up (`python -m kanemb.warmup`) runs from the source tree and compiles every kernel entry
point into numba's in-tree cache (`kanemb/**/__pycache__`), which the installed package then reads:
the first `kanemb run` loads compiled kernels instead of compiling them for minutes.

The warm-up runs in pip's isolated build environment, so the runtime dependencies that a run
imports (numba among them, read from `[project] dependencies` of pyproject.toml, less
NOT_FOR_WARMUP) are the build requirements of editable builds, with numba pinned to the version the
target environment already has when the requirement accepts it (pip keeps that one there). numba's
cache is keyed on the numba version, the CPU and the kernel sources; if the run differs (another
numba, another machine), the cache misses and the first run compiles as before, saying so. The
warm-up never fails the install: on any error it prints one warning line. `KANEMB_BUILD_WARMUP=0`
skips it. Wheels and sdists are built by setuptools unchanged (a wheel's kernels are compiled at
its first run, or by `python -m kanemb.warmup`).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

from setuptools import build_meta as _setuptools
from setuptools.build_meta import (  # the hooks this backend does not change are setuptools' own
    build_sdist,
    build_wheel,
    get_requires_for_build_sdist,
    get_requires_for_build_wheel,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

__all__ = [
    "build_editable",
    "build_sdist",
    "build_wheel",
    "get_requires_for_build_editable",
    "get_requires_for_build_sdist",
    "get_requires_for_build_wheel",
    "prepare_metadata_for_build_editable",
    "prepare_metadata_for_build_wheel",
]

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Environment variable: "0", "no", "false" or "off" skips the warm-up of an editable build.
SWITCH = "KANEMB_BUILD_WARMUP"


def warmup_enabled() -> bool:
    return os.environ.get(SWITCH, "1").strip().lower() not in ("0", "no", "false", "off")


#: Runtime dependencies a run does not import (the viewer, the plots): not needed to warm up, and
#: leaving them out of the build environment saves installing them twice.
NOT_FOR_WARMUP = ("viser", "matplotlib")


def requirement_name(req: str) -> str:
    return re.split(r"[\s<>=!~;\[(]", req.strip(), maxsplit=1)[0].lower()


def runtime_requirements() -> list[str]:
    """`[project] dependencies` of pyproject.toml that the warm-up imports to run the models."""
    path = os.path.join(ROOT, "pyproject.toml")
    try:
        import tomllib
    except ImportError:  # Python 3.10: setuptools' own reader
        from setuptools.config.pyprojecttoml import read_configuration

        deps = read_configuration(path)["project"]["dependencies"]
    else:
        with open(path, "rb") as f:
            deps = tomllib.load(f)["project"]["dependencies"]
    reqs = [d for d in deps if requirement_name(d) not in NOT_FOR_WARMUP]
    pin = numba_pin([d for d in reqs if requirement_name(d) == "numba"])
    return reqs + ([pin] if pin else [])


def installed_version(dist: str):
    """Version of `dist` in the environment being installed into, or None: the interpreter running
    this hook in isolated mode (`-I`), which drops pip's build-environment path."""
    code = f"import importlib.metadata as m; print(m.version({dist!r}))"
    try:
        p = subprocess.run([sys.executable, "-I", "-c", code], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.SubprocessError):
        return None
    v = p.stdout.strip()
    return v if p.returncode == 0 and v else None


def numba_pin(reqs: list[str]):
    """`numba==V` when the target environment already has a numba V that the requirements accept:
    pip keeps that one there, and numba's cache only serves the numba version that wrote it (the
    build environment would otherwise get the newest release). None otherwise."""
    v = installed_version("numba")
    if v is None:
        return None
    try:
        from packaging.requirements import Requirement
    except ImportError:
        try:
            from setuptools._vendor.packaging.requirements import Requirement
        except ImportError:
            return None
    try:
        ok = all(Requirement(r).specifier.contains(v, prereleases=True) for r in reqs)
    except Exception:  # noqa: BLE001 - an unreadable requirement or version: no pin
        return None
    return f"numba=={v}" if ok else None


def get_requires_for_build_editable(config_settings=None):
    reqs = list(_setuptools.get_requires_for_build_editable(config_settings))
    return reqs + runtime_requirements() if warmup_enabled() else reqs


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    name = _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
    if warmup_enabled():
        warm_up()
    return name


def warm_up() -> bool:
    """Run `python -m kanemb.warmup` on the source tree; True when it succeeded."""
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    print(
        f"kanemb: compiling the numba kernels into the cache, once (about 3 minutes on 2 cores; {SWITCH}=0 skips it)",
        file=sys.stderr,
        flush=True,
    )
    try:
        done = subprocess.run([sys.executable, "-m", "kanemb.warmup"], cwd=ROOT, env=env, timeout=3600)
    except (OSError, subprocess.SubprocessError) as e:
        print(f"kanemb: warm-up not run ({e}); the first run compiles the kernels", file=sys.stderr)
        return False
    if done.returncode != 0:
        print("kanemb: warm-up failed; the first run compiles the kernels", file=sys.stderr)
    return done.returncode == 0

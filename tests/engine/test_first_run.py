"""The first run after install: the warm-up fills numba's cache, and a run says when it compiles.

* A run whose kernels are not in numba's cache (an empty `NUMBA_CACHE_DIR`) says `compiling kernels
  (first run after install)` on its progress line, once, before compiling.
* A run whose kernels are cached says nothing of the kind and compiles nothing.
* The warm-up (`python -m kanemb.warmup`, run by the build backend at `pip install -e .`) calls every
  kernel signature that a `kanemb run` of the shipped drop model calls, so after it the run loads
  everything from the cache (numba saves every signature it compiles, nested ones included). The
  whole path, fresh venv -> install -> first run, is measured by benchmarks/coldstart.py, which
  records whether that first run compiled.
* The build backend asks for the runtime dependencies only when it warms up, and never fails an
  install because the warm-up failed.
"""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time

import pytest

from kanemb.kernels.jit import COMPILING

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DROP = os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml")

# prints the kernel signatures this process compiled or loaded, as JSON, on the last stdout line
SIGNATURES = "import json, kanemb.warmup as w; print(json.dumps(sorted(w.kernel_signatures())))"


def _env(**extra):
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    env.update(extra)
    return env


def _signatures(stdout: str) -> set:
    return {tuple(s) for s in json.loads(stdout.strip().splitlines()[-1])}


def _run_script(out):
    return (
        "import sys, kanemb.cli; "
        f"rc = kanemb.cli.main(['run', {DROP!r}, '-o', {str(out)!r}, '--overwrite']); "
        f"{SIGNATURES}; sys.exit(rc)"
    )


def test_cold_run_says_it_compiles_kernels(tmp_path):
    """Empty cache: the progress line says so before the compile (the run is stopped once it has)."""
    cache = tmp_path / "numba"
    cache.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "kanemb.cli", "run", DROP, "-o", str(tmp_path / "out.h5")],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        env=_env(NUMBA_CACHE_DIR=str(cache)),
    )
    seen = b""
    deadline = time.monotonic() + 300
    try:
        while COMPILING.encode() not in seen and time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], 1.0)
            if ready:
                chunk = os.read(proc.stderr.fileno(), 4096)
                if not chunk:
                    break
                seen += chunk
    finally:
        proc.kill()
        proc.wait()
    assert COMPILING.encode() in seen, seen.decode(errors="replace")
    assert seen.count(COMPILING.encode()) == 1


@pytest.fixture(scope="module")
def warm_up_signatures():
    """Run the warm-up in a fresh process (in the default cache: cheap when it is warm already)."""
    proc = subprocess.run(
        [sys.executable, "-c", f"import kanemb.warmup as w; w.warm_up(); {SIGNATURES}"],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=1800,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return _signatures(proc.stdout)


def test_warm_up_calls_every_kernel_signature_of_a_run(warm_up_signatures, tmp_path):
    """Every (kernel, argument types) that `kanemb run` of the drop model compiles or loads is one the
    warm-up called too; and with a warm cache the run prints no compile notice."""
    proc = subprocess.run(
        [sys.executable, "-c", _run_script(tmp_path / "out.h5")],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=1800,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    run = _signatures(proc.stdout)
    names = {name for name, _sig in run}
    assert "kanemb.simulate.integrators.integrate_segment" in names
    assert run <= warm_up_signatures, sorted(run - warm_up_signatures)
    assert "t =" in proc.stderr  # the progress line is on
    assert COMPILING not in proc.stderr


def test_compile_notice_fires_once_and_only_on_a_compile():
    """In process: a new signature calls back (once for several compiles); a compiled one does not."""
    import numpy as np

    from kanemb.kernels.jit import kernel, notify_compile

    @kernel(cache=False)
    def scale(a, k, out):
        for i in range(a.shape[0]):
            out[i] = k * a[i]

    calls = []
    out = np.zeros(2)
    with notify_compile(lambda: calls.append(1)) as notice:
        scale(np.ones(2), 2.0, out)
        scale(np.ones(2), 3, out)  # an int k: a second signature, a second compile
    assert calls == [1] and notice.compiles == 2
    with notify_compile(lambda: calls.append(2)) as notice:
        scale(np.ones(2), 4.0, out)
    assert calls == [1] and notice.compiles == 0
    assert out.tolist() == [4.0, 4.0]


def _backend():
    sys.path.insert(0, os.path.join(ROOT, "_build_backend"))
    try:
        import kanemb_build
    finally:
        sys.path.pop(0)
    return kanemb_build


def test_backend_requires_the_runtime_dependencies_only_to_warm_up(monkeypatch):
    tomllib = pytest.importorskip("tomllib", reason="Python 3.11 reads pyproject.toml with tomllib")

    b = _backend()
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        deps = tomllib.load(f)["project"]["dependencies"]
    assert any(d.startswith("numba") for d in deps)
    needed = {d for d in deps if b.requirement_name(d) not in b.NOT_FOR_WARMUP}
    assert any(d.startswith("numba") for d in needed) and len(needed) < len(deps)
    monkeypatch.setenv(b.SWITCH, "1")
    assert needed <= set(b.get_requires_for_build_editable())
    assert not (set(deps) - needed) & set(b.get_requires_for_build_editable())
    monkeypatch.setenv(b.SWITCH, "0")
    assert not set(deps) & set(b.get_requires_for_build_editable())
    assert not set(deps) & set(b.get_requires_for_build_wheel())


def test_backend_pins_the_numba_the_target_environment_keeps(monkeypatch):
    """numba's cache serves only the version that wrote it: a numba already in the target environment
    that satisfies the requirement (pip keeps it) is the one the warm-up must use."""
    b = _backend()
    monkeypatch.setattr(b, "installed_version", lambda dist: "0.68.1")
    assert b.numba_pin(["numba>=0.58"]) == "numba==0.68.1"
    assert "numba==0.68.1" in b.runtime_requirements()
    monkeypatch.setattr(b, "installed_version", lambda dist: "0.50.0")  # pip will upgrade it
    assert b.numba_pin(["numba>=0.58"]) is None
    monkeypatch.setattr(b, "installed_version", lambda dist: None)  # a fresh venv
    assert b.numba_pin(["numba>=0.58"]) is None
    assert not [r for r in b.runtime_requirements() if r.startswith("numba==")]


def test_backend_reads_the_target_environment_not_its_own(monkeypatch, tmp_path):
    """installed_version asks the interpreter in isolated mode: PYTHONPATH (how pip's build
    environment is put on the path) does not leak into the answer."""
    import numba

    b = _backend()
    fake = tmp_path / "numba-0.0.1.dist-info"  # another numba first on PYTHONPATH
    fake.mkdir()
    (fake / "METADATA").write_text("Metadata-Version: 2.1\nName: numba\nVersion: 0.0.1\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    assert b.installed_version("numba") == numba.__version__
    assert b.installed_version("no-such-distribution-kanemb") is None


def test_warm_up_imports_none_of_the_dependencies_the_build_leaves_out():
    """The build environment lacks NOT_FOR_WARMUP (viser, matplotlib): the warm-up must not need them
    (run in a process where importing them fails)."""
    b = _backend()
    blocker = (
        "import sys, importlib.abc\n"
        "class Block(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path, target=None):\n"
        f"        if name.split('.')[0] in {list(b.NOT_FOR_WARMUP)!r}:\n"
        "            raise ImportError('not in the build environment: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import kanemb.warmup as w\n"
        "w.warm_up(t_end=0.05)\n"
    )
    proc = subprocess.run([sys.executable, "-c", blocker], capture_output=True, text=True, env=_env())
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_backend_warm_up_failure_does_not_fail_the_install(monkeypatch, capsys):
    b = _backend()
    monkeypatch.setattr(b.sys, "executable", sys.executable)
    monkeypatch.setenv("PYTHONPATH", os.path.join(ROOT, "no-such-dir"))
    monkeypatch.setattr(
        b.subprocess, "run", lambda *a, **k: subprocess.CompletedProcess(a, 1, "", "")
    )  # the warm-up process exits with an error
    assert b.warm_up() is False
    assert "first run compiles" in capsys.readouterr().err

    def missing(*a, **k):
        raise FileNotFoundError("no interpreter")

    monkeypatch.setattr(b.subprocess, "run", missing)
    assert b.warm_up() is False
    assert "first run compiles" in capsys.readouterr().err


def test_a_failing_warm_up_run_does_not_stop_the_others(monkeypatch):
    """A method that cannot run a model is reported, and every other run still warms up."""
    import kanemb.warmup as w

    monkeypatch.setattr(w, "solver_methods", lambda: ("not-a-method", "rk4"))
    monkeypatch.setattr(w, "starter_kinds", lambda: ("drop",))
    lines = []
    with pytest.raises(RuntimeError, match="drop: not-a-method"):
        w.warm_up(t_end=0.05, log=lines.append)
    assert any(s.startswith("drop: rk4") and s.endswith(" s") for s in lines), lines
    assert any(s.startswith("drop: xdot") for s in lines), lines


def test_warm_up_compiles_the_largest_run_in_a_second_process(monkeypatch):
    """With two jobs, the first starter's run with the default method is compiled by one second
    process (`--only` that label) while this one runs the steps that compile other kernels; then it
    and the steps that share its integrator run here (loading its kernels into this process); with
    one job no process is started."""
    import kanemb.warmup as w

    started = []

    class Second:
        def __init__(self, cmd, **kw):
            started.append(cmd)

        def wait(self):
            return 0

    monkeypatch.setattr(w.subprocess, "Popen", Second)
    monkeypatch.setattr(w, "starter_kinds", lambda: ("drop",))
    monkeypatch.setattr(w, "solver_methods", lambda: ("dopri5", "rk4"))
    monkeypatch.setattr(w, "shipped_models", lambda: [])
    lines = []
    times = w.warm_up(t_end=0.05, log=lines.append, jobs=2)
    assert len(started) == 1
    cmd = started[0]
    assert (
        cmd[:3] == [sys.executable, "-m", "kanemb.warmup"] and cmd[cmd.index("--only") + 1] == "drop: dopri5"
    )
    assert set(times) == {"drop: xdot", "drop: dopri5", "drop: rk4"}
    # rk4 shares dopri5's integrator: it runs after the second process, as dopri5 does here
    assert [ln.split()[1] for ln in lines] == ["xdot", "dopri5", "rk4"], lines
    assert lines[1].endswith("(compiled in a second process)")
    started.clear()
    assert set(w.warm_up(t_end=0.05, jobs=1)) == set(times) and started == []


def test_an_interrupted_warm_up_stops_its_second_process(monkeypatch):
    import kanemb.warmup as w

    events = []

    class Second:
        def __init__(self, cmd, **kw):
            events.append("started")

        def kill(self):
            events.append("killed")

        def wait(self):
            events.append("waited")

    def interrupt():
        raise KeyboardInterrupt

    monkeypatch.setattr(w.subprocess, "Popen", Second)
    monkeypatch.setattr(w, "starter_kinds", lambda: ("drop",))
    monkeypatch.setattr(w, "import_kernel_modules", lambda: None)
    monkeypatch.setattr(
        w,
        "_plan",
        lambda d, t_end: [("drop: xdot", "xdot", interrupt, ()), ("drop: dopri5", "seg", print, ())],
    )
    with pytest.raises(KeyboardInterrupt):
        w.warm_up(jobs=2)
    assert events == ["started", "killed", "waited"]


def test_warm_up_of_an_unknown_step_says_so():
    proc = subprocess.run(
        [sys.executable, "-m", "kanemb.warmup", "--quiet", "--only", "drop: no-such-method"],
        capture_output=True,
        text=True,
        env=_env(),
    )
    assert proc.returncode == 1
    assert "no warm-up step 'drop: no-such-method'" in proc.stderr


def test_run_start_up_leaves_out_the_other_commands_heavy_options():
    """`kanemb run` does not import the viewer (viser) or the study and fit packages to build its
    parser; every command keeps its own options when it is the one run."""
    code = (
        "import sys, kanemb.cli as c\n"
        "p = c._parser('run')\n"
        "print(sorted(m for m in ('viser', 'kanemb.viewer.app', 'kanemb.study.cli', 'kanemb.fit.cli') if m in sys.modules))\n"
        "print(p.parse_args(['run', 'm.yaml', '-o', 'o.h5', '--quiet']).quiet)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["[]", "True"]
    from kanemb.cli import _parser

    assert _parser("view").parse_args(["view", "o.h5", "--port", "8091"]).port == 8091
    assert _parser("fit").parse_args(["fit", "f.yaml", "-o", "fit.h5"]).output == "fit.h5"
    assert _parser("sweep").parse_args(["sweep", "s.yaml", "-o", "s.h5"]).output == "s.h5"
    assert _parser().parse_args(["view", "o.h5", "--port", "8092"]).port == 8092

"""Nothing lost or corrupted under faults: disk full, crashes, two writers, overwrites, bad output paths,
slow steps, signals, long runs, killed studies."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import kanemb
from kanemb.description.errors import ModelError, SimulationError
from kanemb.results import open_results
from kanemb.results import recorder as recmod
from kanemb.results.recorder import OutputPathError, Recorder, WriteError
from kanemb.simulate import run as runmod

from .conftest import DROP, REPO, assert_one_line_error, popen_kanemb
from .conftest import kanemb as cli

M = REPO / "models" / "prps" / "flat_circular_drop.yaml"


def _wait_for(pred, timeout=60.0, step=0.1):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(step)
    return False


def _progress_shown(proc, timeout=60.0):
    """True once proc (a `kanemb run` without --quiet) has printed its progress line on stderr."""
    seen, t0 = b"", time.monotonic()
    while b"] t = " not in seen and time.monotonic() - t0 < timeout:
        ready, _, _ = select.select([proc.stderr], [], [], 0.5)
        if ready:
            chunk = os.read(proc.stderr.fileno(), 4096)
            if not chunk:
                break
            seen += chunk
    return b"] t = " in seen


def _readable_rows(path):
    with open_results(path) as r:
        return len(r.time), r.status


# ------------------------------------------------------------------------------------ 1. disk full
@pytest.fixture
def small_fs(tmp_path):
    """A 3 MiB tmpfs (needs root and mount rights); skipped with the reason where it cannot mount."""
    d = tmp_path / "small"
    d.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(d)], capture_output=True, text=True
    )
    if r.returncode != 0:
        pytest.skip(
            f"cannot mount a tmpfs here ({r.stderr.strip() or r.returncode}); the ENOSPC shim test covers it"
        )
    yield d
    subprocess.run(["umount", "-l", str(d)], capture_output=True)


def test_disk_full_on_a_small_tmpfs_fails_cleanly_and_keeps_what_was_flushed(small_fs):
    out = small_fs / "o.h5"
    r = cli("run", M, "-o", out, "--quiet")
    assert r.returncode == 1, r.stderr  # not 139 (the segfault HDF5 gives when a write hits ENOSPC)
    assert "Traceback" not in r.stderr
    assert str(out) in r.stderr and "no space left" in r.stderr
    with open_results(out) as res:
        assert res.opened_as == "plain"  # closed properly, with its status
        assert res.status.startswith("failed: ") and "no space left" in res.status
        n = len(res.time)
        assert n > 100
        t = res.time
        assert np.all(np.diff(t) > 0) and np.all(np.isfinite(res.body("payload").position))
    assert not os.path.exists(str(out) + ".lock")


def test_disk_full_through_a_statvfs_shim(tmp_path, monkeypatch):
    """The same failure without a small file system: statvfs reports the space running out."""
    p = tmp_path / "o.h5"
    real = os.statvfs
    state = {"free": 64 * 2**20}

    class Fake:
        def __init__(self, st):
            self.f_bavail = state["free"] // 4096
            self.f_frsize = 4096
            self.f_flag = st.f_flag

    monkeypatch.setattr(recmod.os, "statvfs", lambda d: Fake(real(d)))
    rec = Recorder(p, {"model_name": "x"}, flush_interval=0)
    rec.declare("bodies/b/position", (3,), "m")
    k = 0
    with pytest.raises(WriteError, match="no space left"):
        while True:
            t = np.arange(1000) + 1000.0 * k
            rec.append(t, {"bodies/b/position": np.tile(t[:, None], (1, 3))})
            k += 1
            state["free"] = max(0, 64 * 2**20 - os.path.getsize(p) * 20)  # runs out after about 3 MB
    flushed = rec.rows_flushed
    assert flushed > 0
    rec.close("complete")
    with open_results(p) as res:
        assert res.status.startswith("failed: cannot write") and "no space left" in res.status
        assert len(res.time) == flushed
        np.testing.assert_array_equal(res.body("b").position[:, 0], np.arange(flushed, dtype=float))


# --------------------------------------------------------------------------- 2. a crash is not 'complete'
def test_python_force_that_raises_marks_the_file_failed(tmp_path):
    mod = tmp_path / "boom_force.py"
    mod.write_text(
        "def load(t, p, v, R, w):\n    if t > 0.5:\n        raise ValueError('sensor model broke')\n    return [0.0, 0.0, 0.0]\n"
    )
    m = tmp_path / "m.yaml"
    text = DROP.replace(
        "forces:\n", "forces:\n  push: {type: python_force, body: payload, function: 'boom_force:load'}\n"
    )
    m.write_text(text)
    out = tmp_path / "o.h5"
    r = cli(
        "run",
        m,
        "-o",
        out,
        "--allow-python",
        "--quiet",
        extra_env={"PYTHONPATH": f"{tmp_path}{os.pathsep}{REPO}"},
    )
    assert r.returncode == 1, r.stderr
    assert "sensor model broke" in r.stderr and "Traceback" not in r.stderr
    with open_results(out) as res:
        assert res.status.startswith("failed: ") and "ValueError: sensor model broke" in res.status
        assert len(res.time) == 0 or res.time[-1] <= 0.5 + 1e-9  # nothing after the failure


def test_any_exception_in_a_run_is_recorded_as_failed(tmp_path, monkeypatch):
    """An error no one foresaw (here in the sampling code) still leaves 'failed: <reason>'."""
    m = tmp_path / "m.yaml"
    m.write_text(DROP)
    model = kanemb.load_model(m)

    def broken(*a, **k):
        raise RuntimeError("unforeseen")

    monkeypatch.setattr(runmod, "environment_series", broken)
    with pytest.raises(SimulationError, match="RuntimeError: unforeseen"):
        model.simulate(output=tmp_path / "o.h5")
    with open_results(tmp_path / "o.h5") as res:
        assert res.status == "failed: RuntimeError: unforeseen"


@pytest.mark.parametrize(
    "setting, fragment",
    [
        ("output.interval=1e-12", "output.max_size"),
        ("solver.max_steps=1e30", "max_steps"),
        ("output.max_size=0.01", "output.max_size"),
    ],
)
def test_absurd_settings_are_refused_before_simulating(drop, tmp_path, setting, fragment):
    out = tmp_path / "o.h5"
    r = cli("run", drop, "-o", out, "--set", setting, "--quiet")
    assert_one_line_error(r, fragment)
    assert not out.exists()


def test_a_run_past_the_size_limit_fails_and_says_how_to_raise_it():
    sink = runmod._Sink(None, keep=False, max_bytes=8 * 2 * 100)
    sink._declare("/bodies/b/mass", (), "kg")
    with pytest.raises(SimulationError, match="output.max_size"):
        sink.append(np.zeros((101, 2)), [("/bodies/b/mass", 1, 1, "kg")], None)


# ------------------------------------------------------------------------------------ 3. two writers
def test_a_second_writer_is_refused_while_the_first_runs(drop, tmp_path):
    out = tmp_path / "o.h5"
    # steps small enough that the first run is still writing when the second starts (it is stopped
    # below): with 1e-5 s the drop could finish first, in a few seconds, on a fast core
    first = popen_kanemb("run", drop, "-o", out, "--set", "solver.max_step=1e-7")
    try:
        assert _wait_for(lambda: os.path.exists(str(out) + ".lock") and recmod._Lock.held(str(out)))
        r = cli("run", drop, "-o", out, "--overwrite", "--quiet")
        assert_one_line_error(r, "another process is writing it", f"pid {first.pid}")
        # the API refuses too, and a plain Recorder as well
        with pytest.raises(OutputPathError, match="another process is writing it"):
            Recorder(out, {})
        # stopped only once it has recorded rows: its progress line follows each recorded call (the
        # lock is taken before the integrator starts, and the refusals above can take less time)
        assert _progress_shown(first), "the first run printed no progress line"
    finally:
        first.send_signal(signal.SIGTERM)
        first.wait(60)
    assert first.returncode == 143
    n, status = _readable_rows(out)
    assert status == "interrupted" and n > 0
    with h5py.File(out, "r") as f:  # a plain open works: the file was closed properly
        assert f["time"].shape[0] == f["bodies/payload/position"].shape[0]


def test_two_recorders_in_one_process_exclude_each_other(tmp_path):
    p = tmp_path / "o.h5"
    a = Recorder(p, {})
    with pytest.raises(OutputPathError, match="another process is writing it"):
        Recorder(p, {})
    a.close()
    Recorder(p, {}).close()  # free again after close


# ----------------------------------------------------------------------------------- 4. overwriting
def test_the_model_file_is_never_overwritten(drop):
    before = drop.read_bytes()
    r = cli("run", drop, "-o", drop, "--overwrite", "--quiet")
    assert_one_line_error(r, "not a kanemb results file", "never overwritten")
    assert drop.read_bytes() == before


def test_an_existing_results_file_needs_overwrite(drop, tmp_path):
    out = tmp_path / "o.h5"
    assert cli("run", drop, "-o", out, "--quiet").returncode == 0
    first = out.read_bytes()
    r = cli("run", drop, "-o", out, "--quiet")
    assert_one_line_error(r, "--overwrite")
    assert out.read_bytes() == first
    r = cli("run", drop, "-o", out, "--overwrite", "--quiet", "--set", "bodies.payload.mass=20")
    assert r.returncode == 0, r.stderr
    with open_results(out) as res:
        assert res.status == "complete" and float(res.body("payload").mass[0]) == 20.0
    # the API asks for overwrite=True too
    with pytest.raises(OutputPathError, match="overwrite=True"):
        kanemb.load_model(drop).simulate(output=out)


def test_other_hdf5_files_are_never_overwritten(drop, tmp_path):
    other = tmp_path / "data.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3.0)
    r = cli("run", drop, "-o", other, "--overwrite", "--quiet")
    assert_one_line_error(r, "not a kanemb results file")
    with h5py.File(other, "r") as f:
        assert list(f) == ["x"]


# -------------------------------------------------------------------------------- 5. bad output paths
@pytest.mark.parametrize(
    "where, fragment",
    [
        ("missing_dir/o.h5", "does not exist"),
        (".", "is a directory"),
        ("/dev/full", "not a regular file"),
    ],
)
def test_unusable_output_paths_give_one_line_and_exit_2(drop, tmp_path, where, fragment):
    out = where if where.startswith("/") else tmp_path / where
    r = cli("run", drop, "-o", out, "--quiet")
    assert_one_line_error(r, fragment)
    assert len(r.stderr.strip().splitlines()) == 1


def test_read_only_file_system(drop, tmp_path):
    d = tmp_path / "ro"
    d.mkdir()
    m = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(d)], capture_output=True, text=True
    )
    if m.returncode != 0:
        pytest.skip(f"cannot mount a read-only tmpfs here ({m.stderr.strip()})")
    try:
        r = cli("run", drop, "-o", d / "o.h5", "--quiet")
        assert_one_line_error(r, "read-only")
    finally:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


# ------------------------------------------------------------- 6. flushing and signals at any step size
def test_tiny_steps_still_flush_and_sigterm_closes_the_file(drop, tmp_path):
    out = tmp_path / "o.h5"
    p = popen_kanemb(
        "run",
        drop,
        "-o",
        out,
        "--set",
        "solver.max_step=1e-7",
        "--set",
        "output.flush_interval=0.5",
        "--quiet",
    )
    try:

        def some_rows():
            try:
                return _readable_rows(out)[0] > 0
            except OSError:
                return False

        assert _wait_for(some_rows, timeout=120), "no rows were flushed while the compiled loop ran"
        n1 = _readable_rows(out)[0]
        assert _wait_for(lambda: _readable_rows(out)[0] > n1, timeout=30), "flushes stopped"
    finally:
        p.send_signal(signal.SIGTERM)
        p.wait(30)
    assert p.returncode == 143, p.stderr.read()
    with h5py.File(out, "r") as f:  # a plain open: closed, not killed
        assert f.attrs["status"] == "interrupted"
        assert f["time"].shape[0] > n1
    assert not os.path.exists(str(out) + ".lock")


def test_kill_9_right_after_start_leaves_a_readable_file(drop, tmp_path):
    out = tmp_path / "o.h5"
    p = popen_kanemb("run", drop, "-o", out, "--set", "solver.max_step=1e-7", "--quiet")
    try:
        assert _wait_for(lambda: os.path.exists(str(out) + ".lock"), timeout=120)
        time.sleep(1.0)
    finally:
        p.kill()
        p.wait(30)
    with open_results(out) as res:  # SWMR from the first flush on, before any sample
        assert res.status == "running" and res.writer_alive() is False
        assert "payload" in res.body_names
    # a new run may replace it: the lock died with the writer
    assert cli("run", drop, "-o", out, "--overwrite", "--quiet").returncode == 0


def test_slicing_the_compiled_loop_does_not_change_the_results(tmp_path, monkeypatch):
    """Returning to Python every few steps (wall-time slices) and small sample buffers resume exactly."""
    m = tmp_path / "m.yaml"
    m.write_text(DROP.replace("cds: 1.0}", "cds: 1.0, point: [0.1, 0, 0.3]}"))
    model = kanemb.load_model(m)
    ref = model.simulate(t_end=8.0)
    monkeypatch.setattr(runmod, "SLICE_SECONDS", 1e-9)  # 20 steps per call
    monkeypatch.setattr(runmod, "BUFFER_BYTES", 64 * 8 * 40)
    cut = model.simulate(t_end=8.0)
    assert cut.solver_stats["segments"] > 3 * ref.solver_stats["segments"]
    for c in ref.channels():
        np.testing.assert_array_equal(cut.channel(c)[0], ref.channel(c)[0], err_msg=c)


# ----------------------------------------------------------------------------------- 7. bounded memory
PEAK = textwrap.dedent("""
    import resource, sys, kanemb
    m = kanemb.load_model(sys.argv[1])
    r = m.simulate(t_end=float(sys.argv[3]), output=sys.argv[2])
    assert r.status == "complete", r.status
    print(len(r.time), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
""")


def _peak(model, out, t_end):
    r = subprocess.run(
        [sys.executable, "-c", PEAK, str(model), str(out), str(t_end)],
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert r.returncode == 0, r.stderr
    n, kb = r.stdout.split()
    return int(n), int(kb) / 1024.0


def test_memory_does_not_grow_with_the_length_of_the_run(tmp_path):
    # no ground: the body falls for the whole run (constant density, so nothing depends on altitude)
    m = tmp_path / "m.yaml"
    m.write_text(DROP.split("events:")[0] + "output: {interval: 0.001}\n")
    n_short, rss_short = _peak(m, tmp_path / "a.h5", 20.0)
    n_long, rss_long = _peak(m, tmp_path / "b.h5", 1000.0)
    assert n_long == 1_000_001 and n_short == 20_001
    # keeping the samples would take > 300 MB (1e6 rows x ~40 columns x 8 bytes); streaming keeps the
    # peak within the flush buffer (16 MiB) and HDF5's caches of the short run
    assert rss_long - rss_short < 80.0, (rss_short, rss_long)


def test_with_an_output_file_the_result_reads_from_the_file(drop, tmp_path):
    res = kanemb.load_model(drop).simulate(output=tmp_path / "o.h5")
    try:
        assert res.opened_as == "plain" and res.path == str(tmp_path / "o.h5")
        assert res.status == "complete" and len(res.time) > 100
    finally:
        res.close()


# ------------------------------------------------------------------------- 8. workers die with parent
def _children(pid):
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d))
    return out


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_kill_9_of_a_sweep_takes_its_workers_along(tmp_path):
    p = popen_kanemb(
        "sweep", REPO / "examples" / "dispersion_study.yaml", "-o", tmp_path / "s.h5", "--workers", "2"
    )
    try:
        assert _wait_for(lambda: len(_children(p.pid)) >= 3, timeout=120), "pool workers did not start"
        time.sleep(3.0)  # workers busy importing or simulating
        kids = _children(p.pid)
    finally:
        os.kill(p.pid, signal.SIGKILL)
        p.wait(30)
    assert _wait_for(lambda: not any(_alive(k) for k in kids), timeout=20), [k for k in kids if _alive(k)]


def test_recorder_refuses_when_space_runs_out_before_the_first_write(tmp_path, monkeypatch):
    class Fake:
        f_bavail, f_frsize, f_flag = 10, 4096, 0

    monkeypatch.setattr(recmod.os, "statvfs", lambda d: Fake())
    with pytest.raises(OutputPathError, match="KiB free"):
        Recorder(tmp_path / "o.h5", {})
    assert not (tmp_path / "o.h5").exists()


def test_model_error_at_run_start_writes_nothing(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text(DROP)
    with pytest.raises(ModelError, match="output.max_size"):  # known when the model is loaded
        kanemb.load_model(m, overrides={"output.max_size": 1e-6})
    # a model built in Python is refused before its first step
    s = kanemb.System("api")
    s.add_body(kanemb.Body("b", mass=1.0, inertia=[1.0, 1.0, 1.0]))
    s.add_joint(kanemb.Joint("j", type="free", parent="world", child="b"))
    s.set_output(interval=1e-12)
    with pytest.raises(ModelError, match="output.max_size"):
        s.compile().simulate(t_end=10.0, output=tmp_path / "o.h5")
    assert not (tmp_path / "o.h5").exists()


# ------------------------------------------------------------------ the README test command without Chromium
@pytest.mark.parametrize("ci, outcome", [("", "skipped"), ("true", "failed")])
def test_browser_tests_skip_without_chromium_unless_ci(ci, outcome):
    e = dict(os.environ, KANEMB_CHROMIUM="/nonexistent/chromium", CI=ci, PYTHONPATH=str(REPO))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rsf",
            "-p",
            "no:cacheprovider",
            "tests/viewer/test_browser.py",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
        env=e,
    )
    out = r.stdout
    assert "/nonexistent/chromium not found" in out, out[-2000:]
    if outcome == "skipped":
        assert r.returncode == 0 and " skipped" in out and "failed" not in out, out[-2000:]
    else:
        # a failure in setup: pytest counts it as an error, and the run fails
        assert r.returncode == 1 and ("error" in out or "failed" in out) and "CI=true" in out, out[-2000:]
        assert "skipped" not in out, out[-2000:]

"""A study run records only what its outputs read, builds its model without the resolved-model YAML,
and fills its sample buffer in few integrator calls: the outputs stay bit-identical to a full
recording of the same run."""

import os

import numpy as np

import kanemb
from kanemb.modelfile.loader import load_system
from kanemb.simulate import run as simrun
from kanemb.study import Study, runner

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE = os.path.join(ROOT, "examples", "prps_dispersion.yaml")
DROP = os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml")
TWO_MAINS = os.path.join(ROOT, "models", "clusters", "two_mains.yaml")


def _full_outputs(study, i):
    """The outputs of run i from the path that records everything and keeps the resolved YAML."""
    params = dict(study.overrides)
    params.update(study.inputs(i))
    res = kanemb.load_model(study.source[1], overrides=params).simulate(t_end=study.t_end, **study.solver)
    out = {}
    for o in study.outputs:
        out.update(o.evaluate(res))
    return out


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert (np.isnan(a[k]) and np.isnan(b[k])) or a[k] == b[k], (k, a[k], b[k])


def test_study_outputs_bit_identical_to_a_full_recording():
    study = Study.load(EXAMPLE)
    for i in (0, 1, 2):
        rec = runner.run_one(runner.make_task(study, i))
        assert rec["status"] == "ok", rec["error"]
        _same(rec["outputs"], _full_outputs(study, i))


def test_channels_keep_only_the_series_they_read_with_the_same_values():
    m = kanemb.load_model(DROP)
    full = m.simulate(t_end=3.0)
    part = m.simulate(t_end=3.0, channels=["forces/main/force[norm]", "bodies/payload/descent_rate"])
    assert sorted(part.channels()) == ["bodies/payload/velocity", "forces/main/force", "time"]
    assert np.array_equal(part.time, full.time)
    assert part.events == full.events
    for spec in ("forces/main/force[norm]", "bodies/payload/descent_rate", "bodies/payload/velocity"):
        a, ua = part.channel(spec)
        b, ub = full.channel(spec)
        assert ua == ub
        assert np.array_equal(a, b)
    # the full recording has far more: nothing is lost without `channels`
    assert "bodies/payload/orientation" in full.channels()
    assert "environment/wind" in full.channels()


def test_derived_and_environment_series_are_recorded_when_read():
    m = kanemb.load_model(TWO_MAINS)
    full = m.simulate(t_end=1.0)
    specs = [
        "cluster/drag_efficiency",
        "cluster/riser_tension_max",
        "environment/wind[norm]",
        "environment/density",
    ]
    part = m.simulate(t_end=1.0, channels=specs)
    assert set(part.channels()) == {"time", "cluster/drag_efficiency", "cluster/riser_tension_max"} | {
        "environment/wind",
        "environment/density",
    }
    for spec in specs:
        a, b = part.channel(spec)[0], full.channel(spec)[0]
        assert a.shape == b.shape and a.shape[0] > 10
        assert np.array_equal(a, b, equal_nan=True)


def test_a_study_output_on_a_derived_channel_still_records_it(tmp_path):
    study = Study.from_dict(
        {
            "base": TWO_MAINS,
            "seed": 3,
            "runs": 2,
            "t_end": 1.0,
            "parameters": {"parameters.payload_mass": {"uniform": {"low": 5000.0, "high": 5800.0}}},
            "outputs": {
                "eff": {"min": "cluster/drag_efficiency"},
                "tmax": {"max": "cluster/riser_tension_max"},
                "wind": {"max": "environment/wind[norm]"},
                "rho": {"final": "environment/density"},
                "z": {"final": "bodies/payload/altitude"},
            },
        },
        str(tmp_path / "s.yaml"),
    )
    for i in range(2):
        rec = runner.run_one(runner.make_task(study, i))
        assert rec["status"] == "ok", rec["error"]
        assert all(np.isfinite(v) for v in rec["outputs"].values()), rec["outputs"]
        _same(rec["outputs"], _full_outputs(study, i))
        assert rec["units"]["tmax"] == "N" and rec["units"]["z"] == "m"


def test_a_misspelt_channel_is_reported_with_every_channel_of_the_run(tmp_path):
    study = Study.from_dict(
        {"base": DROP, "runs": 1, "t_end": 0.5, "outputs": {"peak": {"max": "forces/riser/tensio"}}},
        str(tmp_path / "s.yaml"),
    )
    rec = runner.run_one(runner.make_task(study, 0))
    assert rec["status"] == "failed"
    assert "did you mean 'forces/riser/tension'" in rec["error"]
    # listed from a full recording, not from the few series the outputs asked for
    assert "bodies/payload/orientation" in rec["error"]


def test_trajectories_record_every_series():
    study = Study.from_dict(
        {"base": DROP, "runs": 1, "t_end": 0.5, "outputs": {"peak": {"max": "forces/riser/tension"}}}, EXAMPLE
    )
    rec = runner.run_one(runner.make_task(study, 0, trajectories=True))
    assert rec["status"] == "ok", rec["error"]
    assert "bodies/payload/orientation" in rec["trajectory"]
    assert "environment/wind" in rec["trajectory"]


def test_loader_without_resolved_text_builds_the_same_model():
    ov = {"parameters.payload_mass": 93.0}
    a = load_system(DROP, overrides=ov)
    b = load_system(DROP, overrides=ov, resolved_text=False)
    assert a.source_text.startswith("# Fully resolved model") and b.source_text == ""
    assert a.source_hash == b.source_hash
    ra, rb = a.compile().simulate(t_end=1.0), b.compile().simulate(t_end=1.0)
    assert np.array_equal(ra.time, rb.time)
    for spec in ("bodies/payload/position", "forces/riser/tension", "forces/main/force"):
        assert np.array_equal(ra.channel(spec)[0], rb.channel(spec)[0])
    assert ra.attrs["model_text"] == a.source_text and rb.attrs["model_text"] == ""


def test_sample_buffer_size_does_not_change_the_run(monkeypatch):
    """Large buffers (one call per segment) and small ones (many resumed calls) give the same run."""
    m = kanemb.load_model(DROP)
    ref = m.simulate(t_end=30.0)  # 1500 samples: one buffer
    monkeypatch.setattr(simrun, "BUFFER_ROWS", 0)  # the 512-row floor: the buffer fills 3 times
    got = m.simulate(t_end=30.0)
    assert got.solver_stats["segments"] > ref.solver_stats["segments"]
    assert np.array_equal(got.time, ref.time)
    assert got.events == ref.events
    for p in ref.channels():
        assert np.array_equal(got.channel(p)[0], ref.channel(p)[0], equal_nan=True), p

"""Event actions build the next Model cheaply and get the Model a full compile gives.

* A `set` of force parameters re-packs only those forces' families (`Model.with_forces`): for every
  event of every shipped model, the Model is array for array the one `system.compile()` gives.
* Actions copy the description with its own containers and shared items
  (``copy_system(share_items=True)``): the Models are those of a deep copy, and the Model the event
  started from is unchanged.
* The sample buffer is not zeroed: buffers of zeros and of NaN record the same run, bit for bit.
* The PRPS drop (a `set` at line stretch, a `release` at separation) gives bit-identical Results
  with the cheap paths and with a deep copy and a full compile at every event.
"""

import copy
import glob
import os

import numpy as np
import pytest

import kanemb
from kanemb.description.packing import ModelArrays, pack_system, repack_forces
from kanemb.model.model import Model
from kanemb.simulate import run as simrun
from kanemb.simulate.actions import apply_actions

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = sorted(p for d in ("prps", "clusters") for p in glob.glob(os.path.join(ROOT, "models", d, "*.yaml")))
DROP = os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml")


def _full_paths(monkeypatch):
    """Every event action deep-copies the description and compiles it (the reference path)."""
    monkeypatch.setattr(Model, "with_forces", lambda self, system, names: system.compile())
    monkeypatch.setattr(Model, "copy_system", lambda self, share_items=False: self.system.copy())


def _same_array(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, (what, a.dtype, b.dtype, a.shape, b.shape)
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), what


def _same_model(a, b):
    for name in ModelArrays._fields:
        _same_array(getattr(a.arrays, name), getattr(b.arrays, name), name)
    _same_array(a.x0, b.x0, "x0")
    assert a.body_names == b.body_names and a.body_link == b.body_link
    assert list(a.joint_info) == list(b.joint_info)
    for jn, ja in a.joint_info.items():
        jb = b.joint_info[jn]
        assert {k: v for k, v in ja.items() if k != "joint"} == {k: v for k, v in jb.items() if k != "joint"}
    assert [(n, fam.name, row, f.name) for n, (fam, row, f) in a.force_index.items()] == [
        (n, fam.name, row, f.name) for n, (fam, row, f) in b.force_index.items()
    ]
    assert [f.name for f in a.forces] == [f.name for f in b.forces]
    for fa, fb in zip(a.forces, b.forces):
        assert fa.params.keys() == fb.params.keys()
        for k in fa.params:
            _same_array(fa.params[k], fb.params[k], f"{fa.name}.{k}")
    assert a.event_names == b.event_names and len(a.python_loads) == len(b.python_loads)


def _snapshot(model):
    return (
        {name: np.array(getattr(model.arrays, name), copy=True) for name in ModelArrays._fields},
        [(f.name, copy.deepcopy(f.params)) for f in model.forces],
        [(j.name, j.type, j.parent, j.child) for j in model.system.joints],
        sorted(model.bodies),
        model.event_names,
    )


def _same_snapshot(a, b):
    for name in a[0]:
        _same_array(a[0][name], b[0][name], name)
    assert [n for n, _ in a[1]] == [n for n, _ in b[1]]
    for (n, pa), (_, pb) in zip(a[1], b[1]):
        for k in pa:
            _same_array(pa[k], pb[k], f"{n}.{k}")
    assert a[2:] == b[2:]


def _events_with_actions(model):
    return [i for i, e in enumerate(model.events) if any(k != "stop" for k, _ in e.actions)]


def _fire(model, i):
    x = model.initial_state()
    return apply_actions(
        model,
        model.events[i],
        0.0,
        x,
        model.arrays.locked0.copy(),
        np.ones(len(model.events), np.int64),
        None,
    )


def test_the_shipped_models_have_sets_and_releases():
    kinds = set()
    for path in MODELS:
        for e in kanemb.load_model(path).events:
            kinds |= {k for k, _ in e.actions}
    assert {"set", "release"} <= kinds, kinds


@pytest.mark.parametrize("path", MODELS, ids=[os.path.relpath(p, ROOT) for p in MODELS])
def test_event_actions_give_the_model_a_full_compile_gives(path, monkeypatch):
    model = kanemb.load_model(path)
    for i in _events_with_actions(model):
        before = _snapshot(model)
        fast = _fire(model, i)
        _same_snapshot(before, _snapshot(model))  # the model the event started from is unchanged
        with monkeypatch.context() as mp:
            _full_paths(mp)
            full = _fire(model, i)
        _same_model(fast[0], full[0])
        for a, b in zip(fast[1:4], full[1:4]):
            _same_array(a, b, "x, locked, active")
        assert fast[4] == full[4]
        if not any(k in ("release", "remove") for k, _ in model.events[i].actions):
            assert fast[0].links is model.links  # re-packed, not compiled: the tree is the old one's


def test_repack_forces_refuses_a_changed_force_list():
    model = kanemb.load_model(DROP)
    s = model.copy_system(share_items=True)
    s.forces = s.forces[:-1]
    assert repack_forces(model, s, [model.forces[0].name]) is None
    s = model.copy_system(share_items=True)
    s.forces = list(reversed(s.forces))
    assert repack_forces(model, s, [model.forces[0].name]) is None


def test_repack_of_a_set_equals_a_pack_of_every_parameter_of_the_parachute():
    """Each scalar parameter of the PRPS parachute set to another value: the re-pack of its family is
    the full packing of the changed description."""
    model = kanemb.load_model(DROP)
    main = model.force_by_name["main"]
    changed = {"t_line_stretch": 1.25, "v_line_stretch": 47.5, "fill_constant": 9.0, "cds_initial": 0.4}
    for k, v in changed.items():
        s = model.copy_system(share_items=True)
        g = copy.copy(main)
        g.params = main.TABLE.resolve(dict(main.params, **{k: v}), item=main.name)
        s.forces = [g if f is main else f for f in s.forces]
        p = repack_forces(model, s, ["main"])
        q = pack_system(s)
        for name in ModelArrays._fields:
            _same_array(getattr(p.arrays, name), getattr(q.arrays, name), f"{k}: {name}")
        assert not all(
            np.array_equal(getattr(p.arrays, n), getattr(model.arrays, n))
            for n in ModelArrays._fields
            if np.asarray(getattr(p.arrays, n)).dtype.kind == "f"
        ), k  # the set did change the packed arrays


def _results(model, **kw):
    res = model.simulate(**kw)
    return res, {p: np.asarray(res.channel(p)[0]) for p in res.channels()}


def _same_results(a, b):
    ra, ca = a
    rb, cb = b
    _same_array(ra.time, rb.time, "time")
    assert ra.events == rb.events
    assert ra.status == rb.status
    assert sorted(ca) == sorted(cb)
    for p in ca:
        _same_array(ca[p], cb[p], p)


def test_the_drop_is_bit_identical_with_a_full_compile_at_every_event(monkeypatch):
    model = kanemb.load_model(DROP, ["parameters.drop_altitude=300 m"])
    fast = _results(model)
    assert [name for _t, name, _d in fast[0].events] == ["line_stretch", "full_open", "separation", "ground"]
    with monkeypatch.context() as mp:
        _full_paths(mp)
        full = _results(model)
    _same_results(fast, full)


def test_an_unzeroed_sample_buffer_records_the_same_run(monkeypatch):
    """Every sample row the integrator reports is written whole: a buffer of zeros and one of NaN
    record the same run, bit for bit."""
    model = kanemb.load_model(DROP, ["parameters.drop_altitude=300 m"])
    runs = []
    for fill in (0.0, np.nan):
        with monkeypatch.context() as mp:
            mp.setattr(simrun, "sample_buffer", lambda rows, ncol, fill=fill: np.full((rows, ncol), fill))
            runs.append(_results(model))
    _same_results(*runs)
    _same_results(runs[0], _results(model))

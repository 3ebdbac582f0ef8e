"""What a process keeps between model loads (parsed files, parsed expressions and units, suggestions),
the loader's packing and the Model's Data template change no result and no message.

* Every file of the bad-input corpora gives the same messages with empty and with warm caches.
* A file is parsed anew when its bytes change, even with the same size and modification time.
* A load never changes the parsed tree it shares; runs with different overrides get their values.
* `load_packed` is the packing `pack_system` makes of `load_system`'s System, for every shipped model.
* `Model.make_data` gives the Data `kanemb.kernels.rhs.make_data` makes, fresh arrays each call.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest

import kanemb
from kanemb.description import errors
from kanemb.description.packing import ModelArrays, pack_system
from kanemb.kernels.rhs import make_data
from kanemb.model.compile import model_of
from kanemb.modelfile import expressions, units, yamlmarks
from kanemb.modelfile.expressions import ExprError, Scope, evaluate, parse
from kanemb.modelfile.loader import check_file, load_packed, load_system

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CORPORA = sorted(
    glob.glob(os.path.join(ROOT, "tests", "data", "**", "*.yaml"), recursive=True)
    + glob.glob(os.path.join(ROOT, "tests", "modelfile", "models", "**", "*.yaml"), recursive=True)
)
SHIPPED = sorted(
    p for d in ("prps", "clusters") for p in glob.glob(os.path.join(ROOT, "models", d, "*.yaml"))
)
DROP = os.path.join(ROOT, "models", "prps", "flat_circular_drop.yaml")


def _empty_caches():
    yamlmarks._PARSED.clear()
    expressions._PARSED.clear()
    units._PARSED.clear()
    errors._closest.cache_clear()


def test_the_corpora_give_the_same_messages_with_warm_caches():
    assert len(CORPORA) > 20
    _empty_caches()
    cold = {p: check_file(p) for p in CORPORA}
    assert sum(bool(m) for m in cold.values()) > 20  # the corpora hold bad files
    for _ in range(2):
        assert {p: check_file(p) for p in CORPORA} == cold
    _empty_caches()
    for p in reversed(CORPORA):  # another order: what one file leaves in the caches changes no other
        assert check_file(p) == cold[p], p


def _write(path, text, mtime=None):
    with open(path, "w") as fh:
        fh.write(text)
    if mtime is not None:
        os.utime(path, ns=(mtime, mtime))


MODEL = "bodies:\n  box: {{mass: {m} kg, inertia: [1, 1, 1]}}\njoints:\n  free: {{type: free, parent: world, child: box}}\n"


def test_an_edited_file_is_parsed_anew_even_with_the_same_size_and_time(tmp_path):
    p = str(tmp_path / "m.yaml")
    _write(p, MODEL.format(m=2))
    st = os.stat(p)
    assert load_system(p).bodies["box"].mass == 2.0
    _write(p, MODEL.format(m=3), mtime=st.st_mtime_ns)
    assert os.stat(p).st_size == st.st_size and os.stat(p).st_mtime_ns == st.st_mtime_ns
    assert load_system(p).bodies["box"].mass == 3.0
    _write(p, "bodies: [\n", mtime=st.st_mtime_ns)
    msgs = [check_file(p) for _ in range(2)]
    assert msgs[0] == msgs[1] and "YAML syntax error" in msgs[0][0]


def test_a_load_leaves_the_shared_tree_as_parsed_and_each_load_gets_its_overrides():
    _empty_caches()
    tree = yamlmarks.load_file_shared(DROP, DROP)[0]
    before = (yamlmarks.plain(tree), repr(tree.vmarks), repr(tree["bodies"]["payload"].vmarks))
    masses = []
    for m in (80.0, 120.0, None):
        ov = {} if m is None else {"parameters.payload_mass": m, "bodies.canopy.mass": 7.0}
        s = load_system(DROP, overrides=ov, resolved_text=False)
        masses.append((s.bodies["payload"].mass, s.bodies["canopy"].mass))
    assert masses == [(80.0, 7.0), (120.0, 7.0), (100.0, 5.0)]
    assert yamlmarks.load_file_shared(DROP, DROP)[0] is tree
    assert (yamlmarks.plain(tree), repr(tree.vmarks), repr(tree["bodies"]["payload"].vmarks)) == before
    assert tree["parameters"].scope is None  # the scopes are set on the loader's own copy


def test_a_kept_expression_evaluates_in_each_scope_and_a_bad_one_raises_again():
    assert parse("2 * D0 + n") is parse("2 * D0 + n")
    assert evaluate("2 * D0 + n", Scope({"D0": 1.0, "n": 3})) == 5.0
    assert evaluate("2 * D0 + n", Scope({"D0": 4.0, "n": 0})) == 8.0
    for bad in ("2 *", "28 ft", "a.b", "open('x')"):
        got = []
        for _ in range(2):
            with pytest.raises(ExprError) as e:
                parse(bad)
            got.append(str(e.value))
        _empty_caches()
        with pytest.raises(ExprError) as e:
            parse(bad)
        assert got == [str(e.value)] * 2, bad


def _same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, what
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), what


@pytest.mark.parametrize("path", SHIPPED, ids=[os.path.relpath(p, ROOT) for p in SHIPPED])
def test_load_packed_is_the_packing_of_the_loaded_system(path):
    for ov in ({}, {"parameters.drop_altitude": "900 m"} if "drop" in path else {"solver.rtol": 1e-5}):
        packed = load_packed(path, overrides=ov, resolved_text=False)
        ref = pack_system(load_system(path, overrides=ov, resolved_text=False))
        for name in ModelArrays._fields:
            _same(getattr(packed.arrays, name), getattr(ref.arrays, name), name)
        _same(packed.x0, ref.x0, "x0")
        assert packed.body_names == ref.body_names and list(packed.joint_info) == list(ref.joint_info)
        assert packed.system.source_hash == load_system(path, overrides=ov).source_hash
        model = model_of(packed)
        assert model.nu == ref.nu and model.event_names == [e.name for e in ref.system.events]


@pytest.mark.parametrize("path", SHIPPED, ids=[os.path.relpath(p, ROOT) for p in SHIPPED])
def test_model_make_data_is_a_fresh_copy_of_what_the_kernels_make(path):
    model = kanemb.load_model(path)
    locked = np.ones(model.nu, dtype=np.int64)
    for lk in (None, locked):
        ref = make_data(model.arrays, lk)
        a, b = model.make_data(lk), model.make_data(lk)
        assert a._fields == ref._fields
        for f in ref._fields:
            x, y = getattr(ref, f), getattr(a, f)
            _same(x, y, f)
            assert y.flags.c_contiguous == x.flags.c_contiguous and y.flags.writeable, f
            assert not np.shares_memory(getattr(a, f), getattr(b, f)) or getattr(a, f).size == 0, f
    a = model.make_data()
    a.Mm[:] = 7.0
    a.locked[:] = 1
    b = model.make_data()
    assert not b.Mm.any() and not b.locked.any()


def test_loads_in_threads_share_the_parse_and_keep_their_own_values():
    from concurrent.futures import ThreadPoolExecutor

    _empty_caches()
    masses = [60.0 + i for i in range(16)]

    def load(m):
        return (
            load_system(DROP, overrides={"parameters.payload_mass": m}, resolved_text=False)
            .bodies["payload"]
            .mass
        )

    with ThreadPoolExecutor(4) as pool:
        assert list(pool.map(load, masses)) == masses

"""Checking a model file is description-layer work: it imports no numba and no kernel module, and it
finds what a full compile finds."""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import kanemb.modelfile.loader as loader
from kanemb.description.params import INVALID, PARAM_TYPES, Param, ParamTable
from kanemb.description.rotations import rotation_matrix
from kanemb.modelfile.validate import Normalizer
from kanemb.modelfile.yamlmarks import Problems, load_text

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FILES = sorted(
    glob.glob(os.path.join(REPO, "models", "**", "*.yaml"), recursive=True)
    + glob.glob(os.path.join(REPO, "tests", "data", "**", "*.yaml"), recursive=True)
    + glob.glob(os.path.join(REPO, "tests", "modelfile", "models", "**", "*.yaml"), recursive=True)
)
#: modules a check must not load: numba, the kernels, the model and simulate layers, and the
#: atmosphere library with scipy (the standard day's table is not needed to find errors)
FORBIDDEN = (
    "numba",
    "ambiance",
    "scipy",
    "kanemb.kernels",
    "kanemb.environment",
    "kanemb.model",
    "kanemb.simulate",
    "kanemb.results",
    "kanemb.parachute.canopy",
    "kanemb.parachute.cluster",
    "kanemb.parachute.fill",
) + tuple(f"kanemb.forces.{m}" for m in ("gravity", "drag", "springs", "applied", "massflow"))

_CHECK = """
import json, sys
from kanemb.modelfile.loader import check_file
out = {f: check_file(f) for f in sys.argv[1:]}
print(json.dumps({"messages": out, "modules": sorted(sys.modules)}))
"""


def _forbidden(modules):
    return [m for m in modules if any(m == f or m.startswith(f + ".") for f in FORBIDDEN)]


@pytest.fixture(scope="module")
def fresh_check():
    r = subprocess.run([sys.executable, "-c", _CHECK, *FILES], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_corpora_are_there():
    assert len(FILES) >= 30
    assert any("tests/data" in f for f in FILES) and any(os.sep + "models" + os.sep in f for f in FILES)


def test_checking_every_shipped_model_and_bad_input_loads_no_kernel(fresh_check):
    assert _forbidden(fresh_check["modules"]) == []
    bad = {f: m for f, m in fresh_check["messages"].items() if "tests/data" in f}
    assert sum(1 for m in bad.values() if m) >= 20  # the bad-input corpus is reported, file by file


def test_the_check_finds_what_a_full_compile_finds(fresh_check, monkeypatch):
    """The same messages when the loader compiles a Model (kernels loaded) instead of packing."""
    from kanemb.model.compile import compile_system

    monkeypatch.setattr(loader, "pack_system", lambda system, tabulate=True: compile_system(system))
    for f in FILES:
        assert loader.check_file(f) == fresh_check["messages"][f], f


def test_shipped_models_check_clean(fresh_check):
    for f, msgs in fresh_check["messages"].items():
        if os.sep + "models" + os.sep in f and os.sep + "parts" + os.sep not in f and "canopy_riser" not in f:
            assert msgs == [], (f, msgs)


def test_rotation_matrix_is_the_kernels_bit_for_bit():
    from kanemb.kernels.rotation import rotation_matrix as compiled

    rng = np.random.default_rng(7)
    for q in rng.normal(size=(200, 4)):
        assert np.array_equal(rotation_matrix(q), compiled(q))


def test_packed_environment_and_model_arrays_equal_the_compiled_ones():
    from kanemb.description.packing import pack_system
    from kanemb.model.compile import compile_system

    system = loader.load_system(os.path.join(REPO, "models", "prps", "ringsail_reefed.yaml"))
    packed, model = pack_system(system), compile_system(system)
    for name, a in zip(packed.arrays._fields, packed.arrays):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(getattr(model.arrays, name)), err_msg=name)
    np.testing.assert_array_equal(packed.x0, model.x0)


# -- one interpretation of each parameter type ---------------------------------------------------
SAMPLES = [
    1.5,
    2,
    -3.0,
    True,
    "word",
    [1, 2, 3],
    [1, 2, 3, 4],
    [[1, 0, 0], [0, 2, 0], [0, 0, 3]],
    [[0, 1], [1, 2]],
]
CHECKED = ("float", "int", "bool", "str", "vec3", "vec4", "mat3", "table")


def _yaml_accepts(p: Param, value) -> bool:
    doc = load_text(json.dumps({"v": value}), "<t>")
    P = Problems()
    return Normalizer(P).param(p, doc["v"], doc, "v", "v", "item") is not INVALID and not P.messages


def _api_accepts(p: Param, value) -> bool:
    try:
        ParamTable("item", [p]).resolve({p.name: value}, item="x")
    except Exception:  # noqa: BLE001  (ModelError; what matters is accepted or not)
        return False
    return True


@pytest.mark.parametrize("type_", CHECKED)
def test_the_api_and_the_model_file_accept_the_same_plain_values(type_):
    p = Param("v", type_, None, "-", "A value.")
    for value in SAMPLES:
        if type_ == "float" and value == "word":
            continue  # a model file reads strings as expressions; "word" is an unknown name there
        assert _api_accepts(p, value) == _yaml_accepts(p, value), (type_, value)


def test_every_table_row_names_a_registered_type_and_unknown_types_are_refused():
    from kanemb.forces.registry import FORCE_CLASSES

    for cls in FORCE_CLASSES.values():
        for p in cls.TABLE.params:
            assert p.kind is PARAM_TYPES[p.type]
    with pytest.raises(ValueError, match="unknown type 'vector3'"):
        Param("x", "vector3", None, "", "")
    with pytest.raises(ValueError, match="unknown check 'posiitve'"):
        Param("x", "float", 1.0, "", "", check="posiitve")


def test_a_named_check_reads_the_same_in_both():
    p = Param("mass", "float", None, "kg", "Mass.", check="positive")
    with pytest.raises(Exception, match=r"mass must be > 0 \(got -1.0\) \[kg\]"):
        ParamTable("body", [p]).resolve({"mass": -1.0}, item="b")
    doc = load_text("v: -1 kg\n", "m.yaml")
    P = Problems()
    assert Normalizer(P).param(p, doc["v"], doc, "v", "bodies.b.mass", "body 'b'") is INVALID
    assert P.messages == ["m.yaml:1:4: bodies.b.mass: body 'b': mass must be > 0 (got -1) [kg]"]


def test_an_impossible_atmosphere_is_still_reported_by_the_check(tmp_path):
    """The check leaves out the standard day's table, not the check of an offset day."""
    src = open(os.path.join(REPO, "tests", "modelfile", "models", "drop.yaml")).read()
    f = tmp_path / "cold.yaml"
    assert "atmosphere: {model: isa}" in src
    f.write_text(
        src.replace("atmosphere: {model: isa}", "atmosphere: {model: isa, offset_temperature: -400}")
    )
    msgs = loader.check_file(str(f))
    assert any("offset_temperature -400.0 K gives a non-positive temperature" in m for m in msgs), msgs
    assert all(m.startswith(str(f)) for m in msgs), msgs

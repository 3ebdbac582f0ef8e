"""The layer rule (docs/architecture.md, "Layers"): every module imports downward at module level,
and importing a layer in a fresh interpreter loads no module of a layer above it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from layers import MAY_IMPORT, ORDER, UPWARD_ENTRIES, all_modules, imports_of, layer_of  # noqa: E402

MODULES = all_modules()


def test_every_module_has_a_layer_and_the_map_names_real_modules():
    layers = {layer_of(m) for m in MODULES}
    assert layers == set(ORDER)
    for (mod, target), why in UPWARD_ENTRIES.items():
        assert mod in MODULES and why, mod
        assert any(t == target for _line, t in imports_of(mod)[1]), (mod, target)


@pytest.mark.parametrize("module", [m for m in MODULES if layer_of(m) != "apps"])
def test_module_level_imports_go_down(module):
    layer = layer_of(module)
    top, _local = imports_of(module)
    bad = [
        (line, t, layer_of(t)) for line, t in top if t != "kanemb" and layer_of(t) not in MAY_IMPORT[layer]
    ]
    assert not bad, f"{module} ({layer}) imports at module level: {bad}"
    # the facade (kanemb/__init__.py) is above every layer: import the module itself
    assert not [t for _line, t in top if t == "kanemb"], f"{module} imports the package facade"


@pytest.mark.parametrize("module", [m for m in MODULES if layer_of(m) != "apps"])
def test_imports_inside_functions_that_go_up_are_documented_entries(module):
    layer = layer_of(module)
    _top, local = imports_of(module)
    bad = [
        (line, t)
        for line, t in local
        if t != "kanemb" and layer_of(t) not in MAY_IMPORT[layer] and (module, t) not in UPWARD_ENTRIES
    ]
    assert not bad, f"{module} ({layer}) reaches up inside functions: {bad}"


_PROBE = """
import importlib, json, sys
for m in sys.argv[1:]:
    importlib.import_module(m)
print(json.dumps(sorted(m for m in sys.modules if m == "numba" or m.startswith(("kanemb.", "numba.")))))
"""


def _loaded_after_importing(modules: list[str]) -> list[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.dirname(__file__), env.get("PYTHONPATH")) if p)
    r = subprocess.run(
        [sys.executable, "-c", _PROBE, *modules], capture_output=True, text=True, env=env, timeout=600
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("layer", ["tables", "description", "kernels", "results", "simulate", "modelfile"])
def test_importing_a_layer_loads_no_layer_above_it(layer):
    """In a fresh interpreter, import every module of the layer; what gets loaded is in the layers it
    may import (numba only from the kernels up)."""
    mine = [m for m in MODULES if layer_of(m) == layer]
    loaded = _loaded_after_importing(mine)
    above = [m for m in loaded if not m.startswith("numba") and layer_of(m) not in MAY_IMPORT[layer]]
    assert not above, f"importing the {layer} layer loaded {above}"
    numba_ok = "kernels" in MAY_IMPORT[layer]
    assert numba_ok or "numba" not in loaded, f"importing the {layer} layer loaded numba"


def test_the_simulate_and_fit_layers_read_the_model_not_its_description():
    """`model.system` is read in kanemb.model only; the others use the Model's named attributes."""
    import re

    from layers import ROOT, module_file

    reach = re.compile(r"\bmodel\.system\b")
    bad = []
    for m in MODULES:
        if layer_of(m) == "model":
            continue
        with open(module_file(m)) as f:
            bad += [f"{m}:{i}" for i, line in enumerate(f, 1) if reach.search(line)]
    assert os.path.isdir(ROOT) and not bad, bad


def test_model_attributes_follow_the_description():
    import kanemb as kb

    s = kb.System("ball")
    s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
    s.add_force(kb.forces.Drag("d", body="ball", cds=0.5))
    s.add_event(kb.Event("low", condition="bodies.ball.altitude <= -1", actions=[{"stop": "low"}]))
    s.set_solver(t_end=3.5)
    m = s.compile()
    assert m.t_end == 3.5 and m.event_names == ["low"] and m.force_by_name["d"].params["cds"] == 0.5
    assert m.source_text == "" and m.source_hash == ""
    c = m.copy_system()
    c.set_solver(t_end=1.0)
    assert c is not s and m.t_end == 3.5
    s.set_solver(t_end=2.0)  # settings changed after compiling still apply (the Model reads its description)
    assert m.t_end == 2.0

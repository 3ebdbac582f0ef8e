"""The layers of kanemb (docs/architecture.md, "Layers") as data: which layer each module is in and
which layers it may import at module level."""

from __future__ import annotations

import ast
import os
import pkgutil

import kanemb

ROOT = os.path.dirname(os.path.abspath(kanemb.__file__))

# Exact modules first, then package prefixes; the first match decides.
_EXACT = {
    "kanemb.description": "tables",  # the package itself holds no code
    "kanemb.forces": "tables",
    "kanemb.parachute": "tables",
    "kanemb.environment": "kernels",
    "kanemb.compile": "model",
    "kanemb.parachute.fill": "simulate",
}
for _m in (
    "errors",
    "params",
    "joint_types",
    "environment_tables",
    "environment_array",
    "rotations",
    "solver_paths",
):
    _EXACT[f"kanemb.description.{_m}"] = "tables"
for _m in ("base", "family", "registry", "python_force"):
    _EXACT[f"kanemb.forces.{_m}"] = "tables"
for _m in ("gravity", "drag", "springs", "applied", "massflow"):
    _EXACT[f"kanemb.forces.{_m}"] = "kernels"
for _m in ("description", "library"):
    _EXACT[f"kanemb.parachute.{_m}"] = "tables"
for _m in ("canopy", "cluster"):
    _EXACT[f"kanemb.parachute.{_m}"] = "kernels"
_PREFIX = (
    ("kanemb.forces.descriptions", "tables"),
    ("kanemb.description", "description"),
    ("kanemb.kernels", "kernels"),
    ("kanemb.results", "results"),
    ("kanemb.simulate", "simulate"),
    ("kanemb.model", "model"),
    ("kanemb.modelfile", "modelfile"),
)

#: layer -> the layers its modules may import at module level (apps: the facade, CLI, fit, studies,
#: viewer, analysis, the PRPS builder and the old re-export paths may import anything)
MAY_IMPORT = {
    "tables": {"tables"},
    "description": {"tables", "description"},
    "kernels": {"tables", "kernels"},
    "results": {"results"},
    "simulate": {"tables", "description", "kernels", "results", "simulate"},
    "model": {"tables", "description", "kernels", "results", "simulate", "model"},
    "modelfile": {"tables", "description", "modelfile"},
}
ORDER = ("tables", "description", "kernels", "results", "simulate", "model", "modelfile", "apps")

#: Imports inside functions that go up the layers, each a documented entry (module, imported): why.
UPWARD_ENTRIES = {
    (
        "kanemb.description.system",
        "kanemb.model.compile",
    ): "System.compile: the description's one entry into the model layer",
}


def layer_of(module: str) -> str:
    if module in _EXACT:
        return _EXACT[module]
    for prefix, layer in _PREFIX:
        if module == prefix or module.startswith(prefix + "."):
            return layer
    return "apps"


def all_modules() -> list[str]:
    names = ["kanemb"]
    for info in pkgutil.walk_packages([ROOT], "kanemb."):
        names.append(info.name)
    return sorted(names)


def module_file(module: str) -> str:
    rel = module.split(".")[1:]
    path = os.path.join(ROOT, *rel)
    return os.path.join(path, "__init__.py") if os.path.isdir(path) else path + ".py"


def _target(node, module: str, is_pkg: bool) -> list[str]:
    """The kanemb modules an import statement names (from A import b: A.b when that is a module)."""
    out = []
    if isinstance(node, ast.Import):
        out = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:
            parts = module.split(".")
            if not is_pkg:
                parts = parts[:-1]
            parts = parts[: len(parts) - (node.level - 1)]
            base = ".".join(parts + ([base] if base else []))
        for a in node.names:
            sub = f"{base}.{a.name}"
            out.append(sub if os.path.exists(module_file(sub)) and sub.startswith("kanemb.") else base)
    return [m for m in out if m == "kanemb" or m.startswith("kanemb.")]


def imports_of(module: str) -> tuple[list, list]:
    """(module-level imports, imports inside functions) of a kanemb module: [(line, imported module)];
    `if TYPE_CHECKING:` blocks are left out (they never run)."""
    path = module_file(module)
    is_pkg = path.endswith("__init__.py")
    with open(path) as f:
        tree = ast.parse(f.read())
    top, local = [], []

    def walk(nodes, in_function):
        for n in nodes:
            if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test):
                walk(n.orelse, in_function)
                continue
            if isinstance(n, (ast.Import, ast.ImportFrom)):
                for m in _target(n, module, is_pkg):
                    (local if in_function else top).append((n.lineno, m))
                continue
            inner = in_function or isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            walk(list(ast.iter_child_nodes(n)), inner)

    walk(tree.body, False)
    return top, local

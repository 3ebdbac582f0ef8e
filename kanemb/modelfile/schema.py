"""JSON Schema of model files, generated from the parameter tables (and the file structure).

Shipped as kanemb/schema/model.schema.json; regenerate with ``python -m kanemb.modelfile.schema --write``
(a test checks that the shipped file agrees with the tables).

>>> s = json_schema()
>>> sorted(s["properties"])[:4]
['bodies', 'doc', 'environment', 'events']
>>> "mass" in s["definitions"]["body"]["properties"]
True
"""

from __future__ import annotations

import json
import os
import sys

import yaml

from kanemb.description.body import BODY_TABLE
from kanemb.description.environment_tables import ATMOSPHERE_TABLE, WIND_TABLE
from kanemb.description.events import ACTIONS, EVENT_TABLE
from kanemb.description.params import Param
from kanemb.description.system import ENVIRONMENT_TABLE, OUTPUT_TABLE, SOLVER_TABLE
from kanemb.modelfile.validate import GUST_TABLE, JOINT_KEYS, TOP_KEYS, force_classes, force_params

SCHEMA_PATH = os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "schema", "model.schema.json"
)
MODELINE_PREFIX = "# yaml-language-server: $schema="
EXPR = {"type": "string", "description": "expression, optionally with a unit, or $parameter"}
REF = {
    "type": "string",
    "pattern": "^\\s*\\$[A-Za-z_][A-Za-z0-9_]*\\s*$",
    "description": "$name: the value of a parameter of this file",
}
_NUMERIC = {"anyOf": [{"type": "number"}, EXPR]}


def _numeric(s):
    """Allow expression strings wherever the table says number/integer."""
    if isinstance(s, dict):
        if s.get("type") in ("number", "integer") and len(s) == 1:
            return {"anyOf": [{"type": s["type"]}, EXPR]}
        return {k: _numeric(v) for k, v in s.items()}
    if isinstance(s, list):
        return [_numeric(v) for v in s]
    return s


def param_schema(p: Param) -> dict:
    """Schema of one table parameter: its type (numbers may be expressions with units), its enum,
    or a whole-value $parameter; description with the unit and the default (hover text)."""
    s = p.json_schema()
    desc = s.pop("description", "")
    default = s.pop("default", None) if "default" in s else None
    has_default = not p.required and p.default is not None and not callable(p.default)
    if p.type in ("float", "int") and not isinstance(p.check, tuple):
        num = {"type": "number" if p.type == "float" else "integer", **_BOUNDS.get(p.check, {})}
        core = {"anyOf": [num, EXPR]}
    elif p.type == "any" and p.unit == "m":  # a point: a name or [x, y, z]
        core = {"anyOf": [{"type": "string"}, _numeric(_JSON_VEC3)]}
    elif p.type == "str" and not isinstance(p.check, tuple):
        core = {"type": "string"}
    elif p.type == "any":
        core = {}
    elif p.type == "list" and p.unit not in ("", "-"):  # a list of quantities in that unit
        core = {"anyOf": [{"type": "array", "items": _NUMERIC}, REF]}
    elif p.type == "mat3":  # 3 principal values or a 3x3 matrix
        core = {"anyOf": [_numeric(_JSON_VEC3), _numeric(s), REF]}
    else:
        core = {"anyOf": [_numeric(s), REF]}
    out = dict(core)
    out["description"] = desc + (f" Default: {_fmt_default(default)}." if has_default else "")
    if has_default and default is not None:
        out["default"] = default
    return out


_BOUNDS = {  # the checks of the parameter tables on plain numbers (expressions are checked by kanemb check)
    "positive": {"exclusiveMinimum": 0},
    "nonnegative": {"minimum": 0},
    "unit_interval": {"minimum": 0, "maximum": 1},
    "at_least_one": {"minimum": 1},
}
_JSON_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}


def _fmt_default(d) -> str:
    return json.dumps(d) if not isinstance(d, str) else d


def table_schema(params, doc: str = "", extra: dict | None = None, required=None) -> dict:
    props = {p.name: param_schema(p) for p in params}
    props.update(extra or {})
    req = [p.name for p in params if p.required] if required is None else required
    out = {"type": "object", "description": doc, "properties": props, "additionalProperties": False}
    if "template" in props:  # a template may give the required values
        out["if"] = {"not": {"required": ["template"]}}
        out["then"] = {"required": req}
    else:
        out["required"] = req
    return out


def _vec(n):
    return {
        "anyOf": [
            _numeric({"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n}),
            REF,
        ]
    }


_ACTION_DOC = {
    "stop": "Stop the run; the value is the reason recorded with the event.",
    "lock": "Lock a joint (its rates become 0, its coordinates keep their values): the joint's name.",
    "unlock": "Unlock a joint locked before: the joint's name.",
    "release": "Release a joint: its child flies on as a free body. The joint's name.",
    "remove": "Remove a body, the bodies attached below it, and their joints and forces: the body's name.",
    "set": "Set force parameters: {forces.<force>.<parameter>: value, time or a signal}.",
}


def json_schema() -> dict:

    template_ref = {
        "type": "string",
        "description": "Name of a template (see templates) giving default values.",
    }
    body = table_schema(BODY_TABLE.params, BODY_TABLE.doc, {"template": template_ref})
    body["properties"]["points"] = {
        "type": "object",
        "additionalProperties": _vec(3),
        "description": BODY_TABLE.get("points").doc + " [m]",
    }
    initial = {
        "type": "object",
        "description": "Initial conditions: free/ball joints position, attitude, velocity, angular_velocity; 1-2 DoF joints q, u.",
        "properties": {
            "position": {**_vec(3), "description": "free: position of the child frame in parent axes [m]"},
            "velocity": {**_vec(3), "description": "free: velocity of the child frame in parent axes [m/s]"},
            "attitude": {
                "oneOf": [
                    {
                        "type": "object",
                        "properties": {"quaternion": _vec(4)},
                        "required": ["quaternion"],
                        "additionalProperties": False,
                    },
                    {
                        "type": "object",
                        "properties": {
                            "euler": _vec(3),
                            "sequence": {"type": "string", "pattern": "^[XYZxyz]{3}$", "default": "ZYX"},
                            "unit": {"enum": ["deg", "rad"]},
                        },
                        "required": ["euler", "unit"],
                        "additionalProperties": False,
                    },
                ],
                "description": "free/ball: orientation of the child frame in the parent frame; Euler angles need an explicit unit",
            },
            "angular_velocity": {
                "type": "object",
                "properties": {"value": _vec(3), "axes": {"enum": ["body", "parent"], "default": "body"}},
                "required": ["value"],
                "additionalProperties": False,
                "description": "free/ball: angular velocity of the child relative to the parent [rad/s]",
            },
            "q": {
                "anyOf": [
                    _numeric({"type": "number"}),
                    {"type": "array", "items": _numeric({"type": "number"}), "minItems": 1, "maxItems": 2},
                ],
                "description": "revolute/prismatic/universal: coordinates [rad or m; units such as '10 deg' allowed]",
            },
            "u": {
                "anyOf": [
                    _numeric({"type": "number"}),
                    {"type": "array", "items": _numeric({"type": "number"}), "minItems": 1, "maxItems": 2},
                ],
                "description": "revolute/prismatic/universal: rates [rad/s or m/s]",
            },
        },
        "additionalProperties": False,
    }
    joint = table_schema(
        JOINT_KEYS,
        "A joint between a parent and a child body.",
        {"template": template_ref, "initial": initial},
    )
    families = []
    for fam, cls in sorted(force_classes().items()):
        ps = force_params(cls)
        s = table_schema(
            ps,
            cls.TABLE.doc,
            {"type": {"const": fam, "description": cls.TABLE.doc}, "template": template_ref},
        )
        s["then"]["required"] = ["type"] + s["then"]["required"]
        s["required"] = ["type"]
        families.append(s)
    action = {
        "type": "object",
        "minProperties": 1,
        "maxProperties": 1,
        "properties": {
            a: {
                **({"type": "object"} if a == "set" else {"type": "string"}),
                "description": _ACTION_DOC.get(a, a),
            }
            for a in ACTIONS
        },
        "additionalProperties": False,
    }
    event = table_schema(EVENT_TABLE.params, EVENT_TABLE.doc, {"template": template_ref})
    event["properties"]["actions"] = {
        "type": "array",
        "items": action,
        "description": EVENT_TABLE.get("actions").doc,
    }
    wind = table_schema(WIND_TABLE.params, WIND_TABLE.doc)
    wind["properties"]["gust"] = table_schema(GUST_TABLE.params, GUST_TABLE.doc)
    env = table_schema(ENVIRONMENT_TABLE.params, ENVIRONMENT_TABLE.doc)
    env["properties"]["atmosphere"] = table_schema(ATMOSPHERE_TABLE.params, ATMOSPHERE_TABLE.doc)
    env["properties"]["wind"] = wind
    named = lambda ref: {
        "type": "object",
        "additionalProperties": {"$ref": f"#/definitions/{ref}"},  # noqa: E731
        "propertyNames": {"pattern": "^[A-Za-z_][A-Za-z0-9_\\-]*$"},
    }
    return {
        "$schema": "http://json-schema.org/draft-07/schema#",
        "$id": "https://kanemb.invalid/model.schema.json",
        "title": "kanemb model file",
        "description": "A kanemb multibody model (YAML). Generated from the parameter tables by kanemb.modelfile.schema.",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "name": {"type": "string", "description": "Model name (default: the file name)."},
            "doc": {"type": "string", "description": "Free text describing the model."},
            "parameters": {
                "type": "object",
                "additionalProperties": {
                    "anyOf": [
                        {"type": "number"},
                        {"type": "string"},
                        {"type": "array"},
                        {"type": "object"},
                        {"type": "boolean"},
                    ]
                },
                "propertyNames": {"pattern": "^[A-Za-z_][A-Za-z0-9_]*$"},
                "description": (
                    "Named values. Numbers and expressions, optionally with a unit ('28 ft', 'pi * D0**2 / 4'), "
                    "are used by name inside any numeric value; text (a single word such as ringsail), lists, "
                    "tables and mappings are used as a whole value: $name."
                ),
            },
            "templates": {
                "type": "object",
                "additionalProperties": {
                    "type": "object",
                    "properties": {
                        "inherit": {"type": "string", "description": "Name of the template this one extends."}
                    },
                },
                "description": "Default values with inheritance; items say template: <name>.",
            },
            "include": {
                "type": "array",
                "description": "Sub-models attached under a name prefix (each body, joint, force and event of the file becomes <prefix>_<name>).",
                "items": {
                    "type": "object",
                    "required": ["file", "prefix"],
                    "additionalProperties": False,
                    "properties": {
                        "file": {
                            "type": "string",
                            "description": "Path of the included model, relative to this file (inside this model's folder tree).",
                        },
                        "prefix": {
                            "type": "string",
                            "pattern": "^[A-Za-z][A-Za-z0-9_\\-]*$",
                            "description": "Name prefix of everything the file defines (required; lets one file be included several times).",
                        },
                        "parameters": {
                            "type": "object",
                            "description": (
                                "Values of the included file's parameters (any value its type allows: number or expression "
                                "with a unit, text, list, table; $name passes a parameter of this file), and names the "
                                "included file refers to (e.g. parent: payload)."
                            ),
                        },
                    },
                },
            },
            "bodies": named("body"),
            "joints": named("joint"),
            "forces": named("force"),
            "environment": env,
            "events": named("event"),
            "solver": table_schema(SOLVER_TABLE.params, SOLVER_TABLE.doc),
            "output": table_schema(OUTPUT_TABLE.params, OUTPUT_TABLE.doc),
        },
        "definitions": {
            "body": body,
            "joint": joint,
            # a force's family is its `type`; one given by a template is not checked here
            "force": {
                "if": {"required": ["template"], "not": {"required": ["type"]}},
                "then": {"type": "object"},
                "else": {"oneOf": families},
            },
            "event": event,
        },
    }


def schema_text() -> str:
    return json.dumps(json_schema(), indent=2, sort_keys=False) + "\n"


def write_schema(path: str = SCHEMA_PATH) -> str:
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(schema_text())
    return path


def schema_ref(from_dir: str) -> str:
    """Path of the installed schema file as seen from a folder: relative (POSIX separators) when it can
    be, else absolute. Used in the `# yaml-language-server: $schema=` line of files written by kanemb.

    >>> here = os.path.dirname(SCHEMA_PATH)
    >>> os.path.samefile(os.path.join(here, schema_ref(here)), SCHEMA_PATH)
    True
    """
    target = os.path.realpath(SCHEMA_PATH)
    try:
        rel = os.path.relpath(target, os.path.realpath(from_dir))
    except ValueError:  # another drive
        return target.replace(os.sep, "/")
    return rel.replace(os.sep, "/")


def modeline(from_dir: str) -> str:
    """The first line of a model file that lets YAML editors (yaml-language-server) find the schema."""
    return MODELINE_PREFIX + schema_ref(from_dir)


_SKIP_DIRS = {".git", ".venv", "venv", "node_modules", "__pycache__", ".tox", "build", "dist"}
MAX_SCAN = 5000


def find_model_files(folder: str) -> list[str]:
    """YAML files under folder (relative POSIX paths) that are kanemb model files: a mapping whose
    sections are model sections, with bodies, joints, forces or include."""

    out, seen = [], 0
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if d not in _SKIP_DIRS and not d.startswith("."))
        for fn in sorted(files):
            if not fn.endswith((".yaml", ".yml")):
                continue
            seen += 1
            if seen > MAX_SCAN:
                return out
            path = os.path.join(root, fn)
            try:
                with open(path, encoding="utf-8") as f:
                    d = yaml.safe_load(f)
            except (OSError, UnicodeDecodeError, yaml.YAMLError):
                continue
            if (
                isinstance(d, dict)
                and d
                and all(k in TOP_KEYS for k in d)
                and any(k in d for k in ("bodies", "joints", "forces", "include"))
            ):
                out.append(os.path.relpath(path, folder).replace(os.sep, "/"))
    return out


class InstallError(Exception):
    """The editor association cannot be written (the message says why and what to do)."""


def install(folder: str = ".", patterns: list[str] | None = None) -> tuple[str, str, list[str]]:
    """Associate the schema with the model files of `folder` for editors that read
    ``.vscode/settings.json`` (VS Code with the YAML extension, which runs yaml-language-server).

    Writes (or merges into) ``yaml.schemas``: {<installed schema file>: [file patterns]}. The patterns
    are the given globs, else every model file found under the folder (as ``/<path>``, relative to the
    folder opened as the editor's workspace). The schema is named by its absolute path. Entries of an older kanemb
    schema (another virtual environment) are replaced; every other setting is kept.
    Returns (settings path, schema path, patterns).
    """
    folder = os.path.abspath(folder)
    if not os.path.isdir(folder):
        raise InstallError(f"{folder}: not a folder")
    # found files as root-relative patterns ("/models/a.yaml": the folder is the editor's workspace root)
    pats = list(patterns or []) or ["/" + p for p in find_model_files(folder)]
    if not pats:
        raise InstallError(
            f"no kanemb model files found under {folder}; name the files with --pattern GLOB "
            "(e.g. --pattern 'models/**/*.yaml')"
        )
    settings_path = os.path.join(folder, ".vscode", "settings.json")
    settings = {}
    if os.path.exists(settings_path):
        try:
            with open(settings_path, encoding="utf-8") as f:
                text = f.read()
            settings = json.loads(text) if text.strip() else {}
        except (OSError, ValueError) as e:
            raise InstallError(
                f"{settings_path}: cannot read it as plain JSON ({e}); add by hand: "
                f'"yaml.schemas": {{"{SCHEMA_PATH}": {json.dumps(pats)}}}'
            ) from None
        if not isinstance(settings, dict):
            raise InstallError(f"{settings_path}: the settings are not a JSON object")
    schemas = settings.get("yaml.schemas", {})
    if not isinstance(schemas, dict):
        raise InstallError(f"{settings_path}: yaml.schemas is not a mapping (got {type(schemas).__name__})")
    ref = os.path.realpath(SCHEMA_PATH).replace(os.sep, "/")
    schemas = {k: v for k, v in schemas.items() if not str(k).endswith("kanemb/schema/model.schema.json")}
    schemas[ref] = pats
    settings["yaml.schemas"] = schemas
    try:
        os.makedirs(os.path.dirname(settings_path), exist_ok=True)
        with open(settings_path, "w", encoding="utf-8") as f:
            json.dump(settings, f, indent=4)
            f.write("\n")
    except OSError as e:
        raise InstallError(f"cannot write {settings_path}: {e.strerror or e}") from None
    return settings_path, ref, pats


def install_main(folder: str = ".", patterns: list[str] | None = None) -> int:
    """`kanemb schema --install`: write the editor association; 0 on success, 2 on a problem."""
    try:
        path, ref, pats = install(folder, patterns)
    except InstallError as e:
        print(f"kanemb schema --install: {e}", file=sys.stderr)
        return 2
    print(f"wrote {path}: yaml.schemas {ref} -> {len(pats)} pattern(s)")
    for p in pats:
        print(f"  {p}")
    print(f"files may also name the schema on their first line: {modeline(folder)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    if "--write" in sys.argv:
        print(write_schema())
    else:
        sys.stdout.write(schema_text())

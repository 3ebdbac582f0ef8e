"""`kanemb new KIND NAME`: commented, runnable starting files for the configurations designers build.

KIND is one of :data:`KINDS`:

* ``drop``: one canopy on a payload, deployment to touchdown (12-DoF parachute-riser-payload model);
* ``reefed``: a heavy payload under a main canopy reefed in two stages;
* ``cluster``: N canopies on one payload, each an include of one canopy-and-riser sub-model
  (written as ``parts/canopy_riser.yaml`` next to the model);
* ``dispersion``: a dispersion study of a model (``--model``, else a drop model written beside it),
  with dispersions and outputs chosen from what the model holds.

The parameters a designer changes first (payload mass, canopy type and D0, riser, deployment altitude
and speed, reefing stages, number of canopies) come first in each file. The starting files are package
data (``kanemb/modelfile/starters/``); the first line of every model names the installed JSON Schema
so that YAML editors complete and check it.

>>> text = model_text("drop", "my_drop", "/tmp")
>>> text.splitlines()[0].startswith("# yaml-language-server: $schema=")
True
>>> "canopy_type: flat_circular" in text and "name: my_drop" in text
True
"""

from __future__ import annotations

import math
import os
import sys
from importlib import resources

import yaml

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.modelfile.expressions import ExprError, quantity, value_of
from kanemb.modelfile.loader import load_system
from kanemb.modelfile.schema import modeline
from kanemb.modelfile.units import UnitError, convert
from kanemb.parachute.library import CANOPY_TYPES, canopy_defaults

KINDS = ("drop", "reefed", "cluster", "dispersion")
DEFAULTS = {
    "drop": {"type": "flat_circular", "D0": "28 ft"},
    "reefed": {"type": "ringsail", "D0": "25 m"},
    "cluster": {"type": "ringsail", "D0": "20 m"},
}
PART = "parts/canopy_riser.yaml"
MAX_CANOPIES = 12


class StarterError(Exception):
    """Bad arguments for `kanemb new` (the message says what is allowed)."""


def _template(name: str) -> str:
    return resources.files("kanemb.modelfile").joinpath("starters", name).read_text(encoding="utf-8")


def _fill(text: str, values: dict) -> str:
    """Replace @KEY@ by its value; a following run of spaces keeps a comment in its column."""
    import re

    for k, v in values.items():
        v = str(v)
        text = re.sub(
            rf"@{k}@( *)",
            lambda m, v=v: v + (" " * max(1, len(m.group(0)) - len(v)) if m.group(1) else ""),
            text,
        )
    return text


def _types() -> tuple:

    return tuple(CANOPY_TYPES)


def _check_type(t: str) -> str:

    if t not in _types():
        raise StarterError(
            f"--canopy-type {t!r} is not in the library{did_you_mean(t, _types())}; known: {', '.join(_types())}"
        )
    return t


def _check_diameter(d: str) -> str:

    try:
        v, unit = quantity(str(d), None)
        si = convert(v, unit, "m") if unit else v
    except (ExprError, UnitError) as e:
        raise StarterError(f"--diameter {d!r}: {e} (give a length such as '28 ft' or 8.5)") from None
    if not (math.isfinite(si) and si > 0):
        raise StarterError(f"--diameter must be a positive length (got {d!r})")
    return str(d) if unit else f"{si:g} m"


def _include_block(n: int, per_canopy: bool) -> str:
    lines = []
    for k in range(n):
        t = f"$type_c{k + 1}" if per_canopy else "$main_type"
        az = f"2 * pi * {k} / {n}"
        lines += [
            f"  - file: {PART}",
            f"    prefix: c{k + 1}",
            f"    parameters: {{parent: payload, canopy_type: {t}, D0: D0, reef_cds: $reef_cds, reef_times: $reef_times,",
            "                 riser_length: riser_length, canopy_mass: canopy_mass, attach_z: payload_size / 2,",
            f'                 deploy_gap: "deploy_gap + {k} * stagger",',
            f'                 swing_x: "atan2(-sin(splay) * sin({az}), cos(splay))", swing_y: "asin(sin(splay) * cos({az}))"}}',
        ]
    return "\n".join(lines)


def model_text(
    kind: str, name: str, out_dir: str, canopy_type: str | None = None, diameter=None, canopies: int = 3
) -> str:
    """Text of a starting model of `kind` (drop, reefed, cluster) named `name`, for a file in out_dir."""

    if kind not in DEFAULTS:
        raise StarterError(f"no model starter for {kind!r}; allowed: {', '.join(DEFAULTS)}")
    d = DEFAULTS[kind]
    types = [t.strip() for t in (canopy_type or d["type"]).split(",")]
    if len(types) > 1 and kind != "cluster":
        raise StarterError(
            f"one --canopy-type for a {kind} (a list of types is for a cluster, one per canopy)"
        )
    if len(types) > 1 and len(types) != int(canopies):
        raise StarterError(
            f"--canopy-type lists {len(types)} types for {canopies} canopies; give one per canopy"
        )
    for t in types:
        _check_type(t)
    canopy_type = types[0]
    values = {
        "MODELINE": modeline(out_dir),
        "NAME": name,
        "FILE": f"{name}.yaml",
        "TYPE": _check_type(canopy_type or d["type"]),
        "TYPES": ", ".join(_types()),
        "D0": _check_diameter(diameter) if diameter is not None else d["D0"],
        "N": canopies,
        "PART": PART,
    }
    if kind == "reefed":
        cd0 = canopy_defaults(values["TYPE"])["Cd0"]
        cds = cd0 * math.pi * value_of(values["D0"], None) ** 2 / 4
        values.update(
            CD0=f"{cd0:g}",
            CDS=f"{cds:.4g} m^2",
            REEF1=f"{0.08 * cds:.3g} m^2",
            REEF2=f"{0.25 * cds:.3g} m^2",
            PACK=f"{min(1.0, 0.02 * cds):.3g} m^2",
        )
    if kind == "cluster":
        if not 1 <= int(canopies) <= MAX_CANOPIES:
            raise StarterError(f"--canopies must be 1 .. {MAX_CANOPIES} (got {canopies})")
        per = len(types) > 1
        values["INCLUDES"] = _include_block(int(canopies), per)
        if per:
            tl = [
                f"  type_c{k + 1}: {t}".ljust(34) + f"# library type of canopy c{k + 1}"
                for k, t in enumerate(types)
            ]
            tl[0] += f": {values['TYPES']}"
        else:
            tl = [f"  main_type: {types[0]}".ljust(34) + f"# library type of the mains: {values['TYPES']}"]
        values["TYPELINES"] = "\n".join(tl)
    return _fill(_template(f"{kind}.yaml"), values)


def part_text(part_dir: str) -> str:
    """Text of the canopy-and-riser sub-model for a file in part_dir."""

    return _fill(_template("canopy_riser.yaml"), {"MODELINE": modeline(part_dir)})


def study_text(name: str, model_rel: str, model_path: str, runs: int = 20) -> str:
    """Text of a dispersion study of the model at model_path (written as `base: model_rel`).

    Dispersions are chosen from the model's own parameters (payload mass, deployment speed, diameter,
    wind) around their values; outputs from its bodies, risers, parachutes and events.
    """

    system = load_system(model_path)
    resolved = yaml.safe_load(system.source_text) or {}
    params = resolved.get("parameters") or {}
    lines = []

    def num(k):
        v = params.get(k)
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None

    spec = [
        (
            "payload_mass",
            lambda v: f"{{normal: {{mean: {v:.6g}, std: {0.03 * v:.3g}}}}}",
            "kg, 3 % (1 sigma)",
        ),
        (
            "deploy_speed",
            lambda v: f"{{uniform: {{low: {0.9 * v:.6g}, high: {1.1 * v:.6g}}}}}",
            "m/s, +-10 %",
        ),
        (
            "D0",
            lambda v: f"{{uniform: {{low: {0.98 * v:.6g}, high: {1.02 * v:.6g}}}}}",
            "m, manufacturing +-2 %",
        ),
        ("wind_x", lambda v: f"{{normal: {{mean: {v:.6g}, std: 3.0}}}}", "m/s"),
        ("wind_y", lambda v: f"{{normal: {{mean: {v:.6g}, std: 3.0}}}}", "m/s"),
    ]
    for k, fmt, note in spec:
        v = num(k)
        if v is not None:
            lines.append(f"  parameters.{k}: {fmt(v)}   # {note}")
    if not lines:
        raise StarterError(
            f"{model_path}: none of the parameters a starter study disperses "
            f"({', '.join(k for k, _, _ in spec)}) is a number in the model; write the study by hand "
            "(docs/studies.md)"
        )
    bodies = [b for b in system.bodies if b != "world"]
    payload = "payload" if "payload" in bodies else bodies[0]
    outs = [f"  landing: {{landing: {payload}}}                # touchdown point and time"]
    outs.append(
        f"  descent_rate_100m: {{at: bodies/{payload}/descent_rate, when: bodies/{payload}/altitude, "
        "crosses: 100, direction: down}"
    )
    for f in system.forces:
        if f.family in ("joint_spring_damper", "spring_damper"):
            outs.append(f"  peak_{f.name}_tension: {{max: forces/{f.name}/tension}}")
        elif f.family == "parachute":
            outs.append(f'  peak_{f.name}_force: {{max: "forces/{f.name}/force[norm]"}}')
    for e in system.events:
        if e.name == "full_open" or e.name.endswith("_line_stretch") or e.name == "line_stretch":
            outs.append(f"  time_{e.name}: {{event_time: {e.name}}}")
    t_end = float((resolved.get("solver") or {}).get("t_end", 600.0))
    return _fill(
        _template("dispersion.yaml"),
        {
            "NAME": name,
            "FILE": f"{name}.yaml",
            "MODEL": model_rel,
            "RUNS": int(runs),
            "TEND": f"{t_end:g}",
            "PARAMETERS": "\n".join(lines),
            "OUTPUTS": "\n".join(outs),
        },
    )


def _target(name: str) -> tuple[str, str]:
    """(path of NAME.yaml, model name) for a NAME given with or without .yaml."""
    path = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    base = os.path.splitext(os.path.basename(path))[0]
    if not base or not base.replace("_", "a").replace("-", "a").isalnum():
        raise StarterError(f"NAME {name!r}: use letters, digits, _ and - (the file is NAME.yaml)")
    return path, base


def _write(path: str, text: str, force: bool, written: list) -> None:
    if os.path.exists(path) and not force:
        raise StarterError(f"{path} exists; choose another NAME or pass --force to overwrite it")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    written.append(path)


def new(
    kind: str,
    name: str,
    canopy_type: str | None = None,
    diameter=None,
    canopies: int | None = None,
    model: str | None = None,
    runs: int = 20,
    force: bool = False,
) -> list[str]:
    """Write the starting file(s) of `kind` for NAME; returns the paths written (the main file first)."""
    if kind not in KINDS:
        raise StarterError(f"unknown KIND {kind!r}{did_you_mean(kind, KINDS)}; allowed: {', '.join(KINDS)}")
    path, base = _target(name)
    out_dir = os.path.dirname(os.path.abspath(path))
    written: list[str] = []
    if kind == "dispersion":
        if runs < 1:
            raise StarterError(f"--runs must be >= 1 (got {runs})")
        if model is None:
            mpath = os.path.join(os.path.dirname(path), f"{base}_drop.yaml")
            mtext = model_text("drop", f"{base}_drop", out_dir, canopy_type, diameter)
            for p in (path, mpath):
                if os.path.exists(p) and not force:
                    raise StarterError(f"{p} exists; choose another NAME or pass --force to overwrite it")
            _write(mpath, mtext, True, written)
            try:
                study = study_text(base, os.path.basename(mpath), mpath, runs)
            except BaseException:
                os.remove(mpath)
                raise
            _write(path, study, True, written)
            return [path, mpath]
        if not os.path.isfile(model):
            raise StarterError(f"--model {model}: no such file")

        try:
            rel = os.path.relpath(os.path.abspath(model), out_dir).replace(os.sep, "/")
            study = study_text(base, rel, model, runs)
        except ModelError as e:
            raise StarterError(
                f"--model {model} does not pass kanemb check:\n" + "\n".join(e.errors or [e.message])
            ) from None
        _write(path, study, force, written)
        return written
    if canopies is None:
        canopies = len((canopy_type or "").split(",")) if canopy_type and "," in canopy_type else 3
    text = model_text(kind, base, out_dir, canopy_type, diameter, canopies)
    if os.path.exists(path) and not force:
        raise StarterError(f"{path} exists; choose another NAME or pass --force to overwrite it")
    if kind == "cluster":
        ppath = os.path.join(os.path.dirname(path), PART)
        ptext = part_text(os.path.dirname(os.path.abspath(ppath)))
        _write(path, text, True, written)
        if not os.path.exists(ppath) or force:
            _write(ppath, ptext, True, written)
        else:
            with open(ppath, encoding="utf-8") as f:
                if f.read() != ptext:
                    print(
                        f"kept {ppath} (it differs from the starter's; --force replaces it)", file=sys.stderr
                    )
        return written
    _write(path, text, force, written)
    return written


NEXT = {
    "drop": "kanemb check {f}\n  kanemb run {f} -o {b}.h5\n  kanemb view {b}.h5",
    "reefed": "kanemb check {f}\n  kanemb run {f} -o {b}.h5\n  kanemb info {b}.h5",
    "cluster": "kanemb check {f}\n  kanemb run {f} -o {b}.h5\n  kanemb view {b}.h5",
    "dispersion": "kanemb sweep {f} -o {b}.h5 --workers 2\n  kanemb report {b}.h5 -o {b}_report/",
}


def add_new_arguments(p) -> None:
    """Arguments of `kanemb new`."""
    p.add_argument("kind", metavar="KIND", help=f"what to start: {', '.join(KINDS)}")
    p.add_argument("name", metavar="NAME", help="file to write: NAME.yaml (and the model name)")
    p.add_argument(
        "--canopy-type",
        default=None,
        help="library canopy type (default: per KIND); for a cluster also one per canopy: ringsail,ringslot",
    )
    p.add_argument("--diameter", default=None, metavar="D0", help="nominal diameter, e.g. '28 ft' or 8.5 (m)")
    p.add_argument(
        "--canopies",
        type=int,
        default=None,
        help="cluster: number of canopies (default 3, or one per --canopy-type)",
    )
    p.add_argument(
        "--model",
        default=None,
        help="dispersion: the model to study (default: a drop model written beside it)",
    )
    p.add_argument("--runs", type=int, default=20, help="dispersion: number of runs (default 20)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")


def new_main(args) -> int:
    """`kanemb new KIND NAME`: 0 on success, 2 on bad arguments (nothing written)."""
    try:
        written = new(
            args.kind,
            args.name,
            canopy_type=args.canopy_type,
            diameter=args.diameter,
            canopies=args.canopies,
            model=args.model,
            runs=args.runs,
            force=args.force,
        )
    except StarterError as e:
        print(f"kanemb new: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"kanemb new: cannot write {e.filename or args.name}: {e.strerror or e}", file=sys.stderr)
        return 2
    for w in written:
        print(f"wrote {w}")
    f = written[0]
    print("next:\n  " + NEXT[args.kind].format(f=f, b=os.path.splitext(f)[0]))
    return 0

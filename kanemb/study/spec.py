"""Study files: the model source, the parameters (dispersions and grids), the outputs, the sampling.

A study file is YAML (see docs/studies.md)::

    base: model.yaml            # or  factory: package.module:function
    seed: 2024
    runs: 200                   # dispersed samples per grid point
    t_end: 300                  # optional end time [s]
    solver: {rtol: 1.0e-6}      # optional solver overrides
    parameters:
      bodies.payload.mass: {normal: {mean: 1200, std: 30}}
      forces.main.cds:     {uniform: {low: 90, high: 110}}
      environment.wind.velocity[0]: {truncated_normal: {mean: 5, std: 3, low: 0, high: 12}}
      bodies.payload.cm[2]: {discrete: {values: [-0.1, 0, 0.1], weights: [1, 2, 1]}}
      forces.riser.stiffness: {grid: {values: [1.0e4, 2.0e4]}}
      initial.altitude: 1500    # a constant
    outputs:
      peak_tension:  {max: forces/riser/tension}
      descent_1000:  {at: bodies/payload/descent_rate, when: bodies/payload/altitude, crosses: 1000}
      landing:       {landing: payload}
      t_ground:      {event_time: ground}

Runs: the grid parameters form a full factorial (the product of their value lists, in file order, the
last one varying fastest); every grid point gets `runs` dispersed samples. Run i belongs to grid point
i // runs. Each dispersed parameter of run i draws from its own stream
``SeedSequence(seed, spawn_key=(i, crc32(name)))``, so a run's inputs depend only on (seed, i, name):
not on the worker count, the order runs finish in, or which other parameters the study disperses.

>>> s = Study.from_dict({"factory": "kanemb.study.demo:prps", "seed": 1, "runs": 3,
...     "parameters": {"bodies.payload.mass": {"uniform": {"low": 90, "high": 110}},
...                    "forces.riser.stiffness": {"grid": {"values": [1e4, 2e4]}}},
...     "outputs": {"peak": {"max": "forces/riser/tension"}}})
>>> s.n_runs
6
>>> [s.inputs(i)["forces.riser.stiffness"] for i in range(6)]
[10000.0, 10000.0, 10000.0, 20000.0, 20000.0, 20000.0]
>>> s.inputs(4) == s.inputs(4)
True
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
import zlib

import numpy as np
import yaml

from kanemb.description.errors import ModelError, did_you_mean

DISTRIBUTIONS = {
    "normal": ("mean", "std"),
    "uniform": ("low", "high"),
    "truncated_normal": ("mean", "std", "low", "high"),
    "discrete": ("values", "weights"),
    "grid": ("values",),
    "value": (),
}
OUTPUT_KINDS = ("final", "max", "min", "max_abs", "at", "event_time", "landing")
STUDY_KEYS = (
    "base",
    "factory",
    "overrides",
    "seed",
    "runs",
    "parameters",
    "outputs",
    "t_end",
    "solver",
    "trajectories",
    "name",
    "doc",
)


class StudyError(ModelError):
    """An invalid study file; the message names the item and says what is allowed."""


# ------------------------------------------------------------------------------------------- parameters
class Parameter:
    """One study parameter: a key path and a distribution (or grid, or constant)."""

    def __init__(self, key: str, spec):
        self.key = key
        item = f"parameters.{key}"
        if not isinstance(spec, dict):
            if isinstance(spec, (int, float, str, bool)) or spec is None:
                spec = {"value": spec}
            else:
                raise StudyError(
                    f"{item}: expected a number or a one-key mapping such as {{normal: {{mean, std}}}} (got {spec!r})"
                )
        if len(spec) != 1:
            raise StudyError(
                f"{item}: give exactly one distribution, one of {', '.join(DISTRIBUTIONS)} (got {list(spec)})"
            )
        ((kind, args),) = spec.items()
        if kind not in DISTRIBUTIONS:
            raise StudyError(
                f"{item}: unknown distribution '{kind}'{did_you_mean(kind, DISTRIBUTIONS)}; allowed: {', '.join(DISTRIBUTIONS)}"
            )
        self.kind = kind
        if kind == "value":
            self.args = {"value": _number(args)}
            return
        if not isinstance(args, dict):
            raise StudyError(
                f"{item}: {kind} takes a mapping of {', '.join(DISTRIBUTIONS[kind])} (got {args!r})"
            )
        allowed = DISTRIBUTIONS[kind]
        for k in args:
            if k not in allowed:
                raise StudyError(
                    f"{item}: {kind} has no argument '{k}'{did_you_mean(k, allowed)}; allowed: {', '.join(allowed)}"
                )
        need = [k for k in allowed if k not in args and not (kind == "discrete" and k == "weights")]
        if need:
            raise StudyError(f"{item}: {kind} needs {', '.join(need)}")
        a = dict(args)
        if kind in ("discrete", "grid"):
            vals = a["values"]
            if not isinstance(vals, (list, tuple)) or not vals:
                raise StudyError(f"{item}: {kind} values must be a non-empty list (got {vals!r})")
            a["values"] = [_number(v) for v in vals]
            if kind == "discrete":
                w = a.get("weights")
                w = np.ones(len(vals)) if w is None else np.asarray(w, dtype=float)
                if w.shape != (len(vals),) or np.any(w < 0) or not w.sum() > 0:
                    raise StudyError(
                        f"{item}: discrete weights must be {len(vals)} non-negative numbers, not all zero (got {a.get('weights')!r})"
                    )
                a["weights"] = (w / w.sum()).tolist()
        else:
            for k in allowed:
                try:
                    a[k] = float(a[k])
                except (TypeError, ValueError):
                    raise StudyError(f"{item}: {kind} {k} must be a number (got {a[k]!r})") from None
            if "std" in a and not a["std"] >= 0:
                raise StudyError(f"{item}: std must be >= 0 (got {a['std']})")
            if "low" in a and not a["high"] >= a["low"]:
                raise StudyError(f"{item}: high must be >= low (got low {a['low']}, high {a['high']})")
            if kind == "truncated_normal" and a["std"] == 0 and not a["low"] <= a["mean"] <= a["high"]:
                raise StudyError(f"{item}: with std 0 the mean must lie in [low, high]")
        self.args = a

    @property
    def is_grid(self) -> bool:
        return self.kind == "grid"

    @property
    def dispersed(self) -> bool:
        return self.kind in ("normal", "uniform", "truncated_normal", "discrete")

    def sample(self, rng: np.random.Generator):
        a = self.args
        if self.kind == "value":
            return a["value"]
        if self.kind == "normal":
            return float(a["mean"] + a["std"] * rng.standard_normal())
        if self.kind == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.kind == "truncated_normal":
            return _truncated_normal(rng.random(), a["mean"], a["std"], a["low"], a["high"])
        if self.kind == "discrete":
            return _plain(a["values"][int(rng.choice(len(a["values"]), p=a["weights"]))])
        raise AssertionError(self.kind)

    def to_dict(self):
        if self.kind == "value":
            return {"value": _plain(self.args["value"])}
        return {self.kind: {k: _plain(v) for k, v in self.args.items()}}


def _truncated_normal(u: float, mean: float, std: float, low: float, high: float) -> float:
    """Inverse-CDF draw from N(mean, std^2) restricted to [low, high] (u uniform in [0, 1))."""
    if std == 0:
        return float(mean)
    from scipy.special import ndtr, ndtri  # lazy: scipy only for truncated normals

    a = ndtr((low - mean) / std)
    b = ndtr((high - mean) / std)
    if b - a < 1e-300:  # the whole interval lies far in one tail: fall back to uniform on it
        return float(low + u * (high - low))
    x = mean + std * float(ndtri(a + u * (b - a)))
    return float(min(max(x, low), high))


_FLOAT = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


def _number(v):
    """A string that spells a number (YAML 1.1 reads 2.0e4 as a string) becomes a float."""
    return float(v) if isinstance(v, str) and _FLOAT.match(v) else v


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


# ------------------------------------------------------------------------------------------------ outputs
class Output:
    """A named scalar output (or two, for `landing`) computed from one run's Results."""

    def __init__(self, name: str, spec):
        self.name = name
        item = f"outputs.{name}"
        if not isinstance(spec, dict):
            raise StudyError(
                f"{item}: expected a mapping such as {{max: forces/riser/tension}} (got {spec!r})"
            )
        kinds = [k for k in spec if k in OUTPUT_KINDS]
        if len(kinds) != 1:
            bad = [
                k
                for k in spec
                if k not in OUTPUT_KINDS and k not in ("when", "crosses", "direction", "body", "doc")
            ]
            hint = did_you_mean(bad[0], OUTPUT_KINDS) if bad else ""
            raise StudyError(
                f"{item}: give exactly one of {', '.join(OUTPUT_KINDS)}{hint} (got {list(spec)})"
            )
        self.kind = kinds[0]
        self.doc = str(spec.get("doc", ""))
        extra = (
            set(spec)
            - {self.kind, "doc"}
            - ({"when", "crosses", "direction"} if self.kind == "at" else set())
        )
        if extra:
            raise StudyError(f"{item}: unexpected keys {sorted(extra)} for a '{self.kind}' output")
        v = spec[self.kind]
        if not isinstance(v, str) or not v:
            raise StudyError(
                f"{item}: {self.kind} takes a {'body' if self.kind == 'landing' else 'event' if self.kind == 'event_time' else 'channel'} name (got {v!r})"
            )
        self.target = v
        if self.kind == "at":
            if "when" not in spec or "crosses" not in spec:
                raise StudyError(
                    f"{item}: 'at' needs 'when' (a channel) and 'crosses' (a level), e.g. "
                    "{at: bodies/payload/descent_rate, when: bodies/payload/altitude, crosses: 1000}"
                )
            self.when = str(spec["when"])
            try:
                self.level = float(spec["crosses"])
            except (TypeError, ValueError):
                raise StudyError(f"{item}: crosses must be a number (got {spec['crosses']!r})") from None
            self.direction = str(spec.get("direction", "any"))
            if self.direction not in ("any", "down", "up"):
                raise StudyError(f"{item}: direction must be any, down or up (got {self.direction!r})")
        self.spec = {k: _plain(x) for k, x in spec.items()}

    @property
    def columns(self) -> list[str]:
        return [f"{self.name}_x", f"{self.name}_y"] if self.kind == "landing" else [self.name]

    @property
    def channel(self) -> str:
        """The channel the output is taken from ('' for event_time)."""
        if self.kind == "landing":
            return f"bodies/{self.target}/position"
        return "" if self.kind == "event_time" else self.target

    @property
    def reads(self) -> list[str]:
        """Every channel spec `evaluate` reads ([] for event_time, which reads the events).

        >>> Output("d", {"at": "bodies/p/descent_rate", "when": "bodies/p/altitude", "crosses": 100}).reads
        ['bodies/p/descent_rate', 'bodies/p/altitude']
        """
        if self.kind == "event_time":
            return []
        return [self.channel, self.when] if self.kind == "at" else [self.channel]

    def evaluate(self, res) -> dict:
        """{column: value [units of the channel]} for one run's Results (NaN when undefined)."""
        if self.kind == "event_time":
            ts = [t for (t, n, _) in res.events if n == self.target]
            return {self.name: float(ts[0]) if ts else math.nan}
        if self.kind == "landing":
            x = res.channel(f"bodies/{self.target}/position[0]")[0]
            y = res.channel(f"bodies/{self.target}/position[1]")[0]
            return {f"{self.name}_x": _last(x), f"{self.name}_y": _last(y)}
        vals = np.asarray(res.channel(self.target)[0], dtype=float)
        if vals.ndim != 1:
            raise StudyError(
                f"outputs.{self.name}: channel {self.target!r} has {vals.shape[1]} columns; pick one, "
                f"e.g. {self.target}[0] or {self.target}[norm]"
            )
        fin = vals[np.isfinite(vals)]
        if self.kind == "final":
            return {self.name: _last(vals)}
        if fin.size == 0:
            return {self.name: math.nan}
        # Extremes over every state the integration reached, not only the samples: a snatch
        # peak lasts milliseconds, output.interval is typically 20 ms (Results.extreme).
        if self.kind == "max":
            return {self.name: res.extreme(self.target, "max")[0]}
        if self.kind == "min":
            return {self.name: res.extreme(self.target, "min")[0]}
        if self.kind == "max_abs":
            return {
                self.name: max(
                    abs(res.extreme(self.target, "max")[0]), abs(res.extreme(self.target, "min")[0])
                )
            }
        w = np.asarray(res.channel(self.when)[0], dtype=float)
        return {self.name: crossing_value(vals, w, self.level, self.direction)}

    def units(self, res) -> str:
        if self.kind == "event_time":
            return "s"
        try:
            u = res.channel(self.channel if self.kind != "landing" else f"bodies/{self.target}/position[0]")[
                1
            ]
        except LookupError:
            return ""
        return u if isinstance(u, str) else ""


def _last(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(a[-1]) if a.size else math.nan


def crossing_value(values, when, level: float, direction: str = "any") -> float:
    """`values` interpolated linearly at the first sample interval where `when` crosses `level`.

    >>> crossing_value([1.0, 2.0, 3.0], [30.0, 20.0, 10.0], 15.0)
    2.5
    >>> import math; math.isnan(crossing_value([1.0, 2.0], [30.0, 20.0], 5.0))
    True
    """
    v = np.asarray(values, dtype=float)
    w = np.asarray(when, dtype=float) - level
    if v.shape != w.shape or v.size < 2:
        return math.nan
    a, b = w[:-1], w[1:]
    down = (a > 0) & (b <= 0)
    up = (a < 0) & (b >= 0)
    hit = down if direction == "down" else up if direction == "up" else (down | up)
    idx = np.flatnonzero(hit)
    if idx.size == 0:
        exact = np.flatnonzero(w == 0)
        return float(v[exact[0]]) if exact.size and direction == "any" else math.nan
    k = int(idx[0])
    f = a[k] / (a[k] - b[k])
    return float(v[k] + f * (v[k + 1] - v[k]))


# -------------------------------------------------------------------------------------------------- study
class Study:
    """A parsed, validated study. `source` is ('base', absolute path) or ('factory', 'module:function')."""

    def __init__(self, d: dict, path: str | None = None):
        if not isinstance(d, dict):
            raise StudyError(
                f"a study file must be a mapping with base/factory, parameters, outputs (got {type(d).__name__})"
            )
        for k in d:
            if k not in STUDY_KEYS:
                raise StudyError(
                    f"unknown study key '{k}'{did_you_mean(k, STUDY_KEYS)}; allowed: {', '.join(STUDY_KEYS)}"
                )
        self.path = os.path.abspath(path) if path else None
        if ("base" in d) == ("factory" in d):
            raise StudyError(
                "give exactly one model source: 'base: model.yaml' or 'factory: module:function'"
            )
        if "base" in d:
            base = str(d["base"])
            root = os.path.dirname(self.path) if self.path else os.getcwd()
            self.source = ("base", os.path.normpath(os.path.join(root, base)))
        else:
            fac = str(d["factory"])
            if fac.count(":") != 1 or not all(fac.split(":")):
                raise StudyError(f"factory must be 'module:function' (got {fac!r})")
            self.source = ("factory", fac)
        self.name = str(
            d.get("name") or (os.path.splitext(os.path.basename(self.path))[0] if self.path else "study")
        )
        self.doc = str(d.get("doc", ""))
        ov = d.get("overrides") or {}
        if isinstance(ov, list):
            ov = dict(_split_override(s) for s in ov)
        if not isinstance(ov, dict):
            raise StudyError(f"overrides must be a mapping or a list of 'key=value' (got {ov!r})")
        self.overrides = {str(k): _plain(v) for k, v in ov.items()}
        try:
            self.seed = int(d.get("seed", 0))
        except (TypeError, ValueError):
            raise StudyError(f"seed must be an integer (got {d.get('seed')!r})") from None
        if self.seed < 0:
            raise StudyError(f"seed must be >= 0 (got {self.seed})")
        runs = d.get("runs", 1)
        if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
            raise StudyError(f"runs must be a positive integer (got {runs!r})")
        self.runs = runs
        params = d.get("parameters") or {}
        if not isinstance(params, dict):
            raise StudyError("parameters must be a mapping 'key.path: distribution'")
        self.parameters = [Parameter(str(k), v) for k, v in params.items()]
        outs = d.get("outputs") or {}
        if not isinstance(outs, dict) or not outs:
            raise StudyError(
                "outputs must be a non-empty mapping 'name: {max: channel}' (kinds: "
                + ", ".join(OUTPUT_KINDS)
                + ")"
            )
        self.outputs = [Output(str(k), v) for k, v in outs.items()]
        cols = [c for o in self.outputs for c in o.columns]
        dup = {c for c in cols if cols.count(c) > 1}
        if dup:
            raise StudyError(f"outputs: column names used twice: {sorted(dup)}")
        self.t_end = None if d.get("t_end") is None else float(d["t_end"])
        solver = d.get("solver") or {}
        if not isinstance(solver, dict):
            raise StudyError(f"solver must be a mapping of solver settings (got {solver!r})")
        self.solver = {str(k): _plain(v) for k, v in solver.items()}
        self.trajectories = bool(d.get("trajectories", False))
        self.grid = [p for p in self.parameters if p.is_grid]
        self.grid_points = (
            list(itertools.product(*[p.args["values"] for p in self.grid])) if self.grid else [()]
        )

    # -- construction -----------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, path: str | None = None) -> Study:
        return cls(d, path)

    @classmethod
    def load(cls, path) -> Study:

        path = os.fspath(path)
        try:
            with open(path) as fh:
                d = yaml.safe_load(fh)
        except FileNotFoundError:
            raise StudyError(f"no study file {path!r}") from None
        except yaml.YAMLError as exc:
            raise StudyError(f"{path}: not valid YAML: {exc}") from None
        try:
            return cls(d, path)
        except StudyError as exc:
            raise StudyError(exc.message, where=path) from None

    def to_dict(self) -> dict:
        """The study as a plain mapping (the source as given, absolute for `base`)."""
        d = {
            "name": self.name,
            self.source[0]: self.source[1],
            "seed": self.seed,
            "runs": self.runs,
            "parameters": {p.key: p.to_dict() for p in self.parameters},
            "outputs": {o.name: o.spec for o in self.outputs},
        }
        if self.overrides:
            d["overrides"] = self.overrides
        if self.t_end is not None:
            d["t_end"] = self.t_end
        if self.solver:
            d["solver"] = self.solver
        if self.doc:
            d["doc"] = self.doc
        d["trajectories"] = self.trajectories
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    def fingerprint(self) -> str:
        """Hash of what determines the runs' inputs and outputs (not the name, doc or trajectories flag)."""
        d = self.to_dict()
        for k in ("name", "doc", "trajectories"):
            d.pop(k, None)
        if self.source[0] == "base":  # the model file's content, not where it lives
            d.pop("base")
            try:
                with open(self.source[1], "rb") as fh:
                    d["base_sha256"] = hashlib.sha256(fh.read()).hexdigest()
            except OSError:
                d["base_sha256"] = "missing"
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    # -- runs -------------------------------------------------------------------------------------
    @property
    def n_runs(self) -> int:
        return len(self.grid_points) * self.runs

    @property
    def columns(self) -> list[str]:
        return [c for o in self.outputs for c in o.columns]

    def inputs(self, i: int) -> dict:
        """The parameter values of run i (0 <= i < n_runs): grid point i // runs, dispersions drawn from
        streams derived from (seed, i, parameter name)."""
        if not 0 <= i < self.n_runs:
            raise IndexError(f"run {i} out of range 0..{self.n_runs - 1}")
        gp = dict(zip([p.key for p in self.grid], self.grid_points[i // self.runs]))
        out = {}
        for p in self.parameters:
            if p.is_grid:
                out[p.key] = _plain(gp[p.key])
            else:
                ss = np.random.SeedSequence(self.seed, spawn_key=(i, zlib.crc32(p.key.encode())))
                out[p.key] = p.sample(np.random.default_rng(ss))
        return out

    def grid_index(self, i: int) -> int:
        return i // self.runs


def _split_override(s: str):
    if not isinstance(s, str) or "=" not in s:
        raise StudyError(f"override must be 'key=value' (got {s!r})")
    k, v = s.split("=", 1)

    return k.strip(), yaml.safe_load(v)


def load_study(path) -> Study:
    """Read and validate a study file (raises StudyError, a ModelError, for invalid input)."""
    return Study.load(path)

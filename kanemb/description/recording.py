"""What a run records and the settings it refuses before its first step (the description layer: no numba).

`row_layout` gives the columns of the rows the integrator writes (kanemb.simulate.sampling
`write_row`): time; per body position (3), velocity (3), quaternion (4), angular velocity inertial
(3) and body axes (3), mass (1); the state x; then every family output array in registry order,
instance by instance. `check_settings` raises what `kanemb.simulate.run.simulate` would refuse (an
output larger than output.max_size, more samples per rk4 step than a buffer holds). Both read a
`Model` or a `kanemb.description.packing.PackedSystem`, so `kanemb check` runs them without kernels;
kanemb.simulate.run re-exports them.

>>> import kanemb as kb
>>> from kanemb.description.packing import pack_system
>>> s = kb.System("ball")
>>> s.add_body(kb.Body("ball", mass=2.0, inertia=[0.1, 0.1, 0.1]))
>>> s.add_joint(kb.Joint("free", type="free", parent="world", child="ball"))
>>> [path for path, *_ in row_layout(pack_system(s))[0]][-2:]
['/joints/free/q', '/joints/free/u']

Compiled into kernels: this file is in the kernel-source digest (kanemb.kernels.jit), since
numba freezes module-level constants (BODY_COLS and the rows of the extrema array) into the compiled code.
"""

from __future__ import annotations

import math

import numpy as np

from kanemb.description.errors import ModelError
from kanemb.description.joint import COORD_UNITS
from kanemb.description.system import SOLVER_TABLE
from kanemb.forces.registry import FAMILIES

BODY_SERIES = (
    ("position", 3, "m"),
    ("velocity", 3, "m/s"),
    ("orientation", 4, "-"),
    ("angular_velocity", 3, "rad/s"),
    ("angular_velocity_body", 3, "rad/s"),
    ("mass", 1, "kg"),
)

BODY_COLS = sum(w for _name, w, _unit in BODY_SERIES)
"""Columns per body in a recorded row (17)."""


def row_layout(model):
    """[(path, first column, width, units)] for the rows that write_row produces for this model."""
    out = []
    c = 1
    for b in model.body_names:
        for name, w, unit in BODY_SERIES:
            out.append((f"/bodies/{b}/{name}", c, w, unit))
            c += w
    assert c == 1 + BODY_COLS * len(model.body_names)
    for jn, j in model.joint_info.items():
        qu, uu = COORD_UNITS[j["type"]]
        if j["nq"]:
            out.append((f"/joints/{jn}/q", c + j["qadr"], j["nq"], qu))
    for jn, j in model.joint_info.items():
        qu, uu = COORD_UNITS[j["type"]]
        if j["nu"]:
            out.append((f"/joints/{jn}/u", c + model.nq + j["uadr"], j["nu"], uu))
    c += model.nq + model.nu
    for fam in FAMILIES:  # each output array, instance by instance (kanemb.simulate.sampling)
        mine = [f for f in model.forces if f.family in fam.names]
        for o in fam.outputs:
            for f in mine:
                col = c
                for ch in o.channels:
                    out.append((f"/forces/{f.name}/{ch.name}", col, ch.size, ch.unit))
                    col += ch.size
                c += o.width
    return out, c


# -- extrema: the largest and smallest value of every recorded column over the whole integration ---
#
# A sampled series shows a short load peak only if a sample happens to fall on it: the snatch at line
# stretch lasts a few milliseconds, output.interval is typically 20 ms. So the integrators also fold
# the row at every (re)start and at every accepted step's end into running extrema
# (kanemb.simulate.sampling.track_extrema): the exact value of the model's channel at a time the
# integration resolved, whatever the output grid (the reader adds the samples' own extremes,
# kanemb.results.reader.Results.extreme).

#: Rows of the extrema array (float64, EXTREMA_ROWS x ncol), one column per row column.
EXT_MAX, EXT_T_MAX, EXT_MIN, EXT_T_MIN, EXT_ROW, EXT_NORM_MAX, EXT_T_NORM_MAX, EXT_IS_VEC3 = range(8)
EXTREMA_ROWS = 8

#: The extrema kept per series (names of the HDF5 attributes; kanemb.results): per component
#: (max, time of max, min, time of min) and, for a 3-vector series, the largest norm and its time.
EXTREMA_KEYS = ("max", "time_of_max", "min", "time_of_min", "norm_max", "time_of_norm_max")


def new_extrema(layout, ncol):
    """The running extrema for rows of `layout` (from `row_layout`): max -inf, min +inf, times NaN,
    and row EXT_IS_VEC3 marking the first column of each 3-vector series (its norm is tracked).

    >>> import numpy as np
    >>> ext = new_extrema([("/forces/f/force", 1, 3, "N"), ("/forces/f/tension", 4, 1, "N")], 5)
    >>> ext.shape, ext[EXT_IS_VEC3].tolist()
    ((8, 5), [0.0, 1.0, 0.0, 0.0, 0.0])
    """
    ext = np.full((EXTREMA_ROWS, ncol), np.nan)
    ext[EXT_MAX] = -np.inf
    ext[EXT_MIN] = np.inf
    ext[EXT_NORM_MAX] = -np.inf
    ext[EXT_IS_VEC3] = 0.0
    for _path, c, w, _unit in layout:
        if w == 3:
            ext[EXT_IS_VEC3, c] = 1.0
    return ext


def fold_extrema(ext, layout, into):
    """Merge the running extrema `ext` of rows of `layout` into `into`, a dict
    {series path: {key: list of floats (per column) or float}} (keys EXTREMA_KEYS; norm keys only
    for 3-vectors); idempotent. Series never reached (no finite value) are left out.

    >>> ext = new_extrema([("/forces/f/tension", 1, 1, "N")], 2)
    >>> ext[:4, 1] = [5.0, 0.3, 0.0, 0.0]
    >>> fold_extrema(ext, [("/forces/f/tension", 1, 1, "N")], {})
    {'/forces/f/tension': {'max': [5.0], 'time_of_max': [0.3], 'min': [0.0], 'time_of_min': [0.0]}}
    """
    # Plain Python on lists: a fold runs once per row layout of a run, and numpy calls per series
    # cost about 35 us each (2.3 ms for the PRPS's 63 series).
    rows = (EXT_MAX, EXT_T_MAX, EXT_MIN, EXT_T_MIN, EXT_NORM_MAX, EXT_T_NORM_MAX)
    hi, thi, lo, tlo, nmax, tnmax = (ext[r].tolist() for r in rows)
    inf = math.inf
    for path, c, w, _unit in layout:
        h, l_ = hi[c : c + w], lo[c : c + w]
        if any(v in (inf, -inf) or v != v for v in h + l_):
            continue
        got = {"max": h, "time_of_max": thi[c : c + w], "min": l_, "time_of_min": tlo[c : c + w]}
        if w == 3 and nmax[c] != -inf:
            got["norm_max"], got["time_of_norm_max"] = nmax[c], tnmax[c]
        old = into.get(path)
        if old is None or len(old["max"]) != w:
            into[path] = got
            continue
        for i in range(w):
            if got["max"][i] > old["max"][i]:
                old["max"][i], old["time_of_max"][i] = got["max"][i], got["time_of_max"][i]
            if got["min"][i] < old["min"][i]:
                old["min"][i], old["time_of_min"][i] = got["min"][i], got["time_of_min"][i]
        if "norm_max" in got and got["norm_max"] > old.get("norm_max", -inf):
            old["norm_max"], old["time_of_norm_max"] = got["norm_max"], got["time_of_norm_max"]
    return into


#: Largest sample buffer of one integrator call [bytes].
BUFFER_BYTES = 32 * 2**20


def _precheck(model, settings, t_end, out_dt, method, ncol, buffer_bytes=BUFFER_BYTES):
    """Settings whose consequences are known before the first step; raises ModelError (nothing run)."""
    if not (math.isfinite(float(t_end)) and t_end >= 0):
        raise ModelError(f"solver.t_end must be a finite number >= 0 [s] (got {t_end!r})")
    if settings["max_steps"] >= 2**62:
        raise ModelError(f"solver.max_steps must be below 2^62 (got {settings['max_steps']!r})")
    rows_max = max(64, buffer_bytes // (8 * ncol))
    step = settings["step"] if method == 1 else settings["max_step"]
    if method == 1 and step / out_dt > rows_max // 4 - 3:
        raise ModelError(
            f"output.interval = {out_dt:g} s is {step / out_dt:.3g} times smaller than solver.step = "
            f"{step:g} s; at most {rows_max // 4 - 3} samples per rk4 step can be recorded: "
            "raise output.interval or lower solver.step"
        )
    limit = float(model.output.get("max_size", math.inf)) * 1e6
    rows = float(t_end) / out_dt + 1.0
    est = rows * 8.0 * (ncol + 4)
    if est > limit:
        msg = (
            f"t_end / output.interval = {rows:.4g} samples of about {8 * (ncol + 4)} bytes each "
            f"would record {est / 1e6:.4g} MB, more than output.max_size = {limit / 1e6:g} MB; "
            "raise output.max_size (MB) or output.interval, or lower solver.t_end"
        )
        raise ModelError(msg)
    return rows_max


def check_settings(model, t_end=None, **overrides) -> None:
    """Raise ModelError for solver and output settings that cannot work for this model (what
    :func:`simulate` refuses before its first step; ``kanemb check`` reports it too)."""
    settings = dict(model.solver)
    settings.update({k: v for k, v in overrides.items() if v is not None})
    settings = SOLVER_TABLE.resolve(settings, "solver")
    method = 1 if settings["method"] == "rk4" else 0
    _precheck(
        model,
        settings,
        settings["t_end"] if t_end is None else t_end,
        float(model.output["interval"]),
        method,
        row_layout(model)[1],
    )

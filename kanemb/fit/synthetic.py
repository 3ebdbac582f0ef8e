"""Synthetic measurements: simulate a model at known parameter values and add Gaussian noise of known
sigma (the data of the shipped example and of the recovery tests)."""

from __future__ import annotations

import numpy as np

import kanemb
from kanemb.modelfile.units import parse_unit


def make_data(
    model,
    overrides: dict,
    channels: dict,
    t_from: float,
    t_to: float,
    interval: float,
    seed: int,
    align: str | None = None,
    time_column: str = "t",
) -> dict:
    """Columns {name: array} of noisy samples of a simulated model.

    model: model file path; overrides: the true parameter values ({key path: SI value});
    channels: {column: (channel spec 'bodies/payload/altitude', sigma in the column's unit, unit)};
    samples every `interval` [s] of file time from `t_from` to `t_to` [s], where file time 0 is the
    first firing of event `align` (or model time 0); seed: numpy default_rng seed of the noise.
    The time column is `time_column` [s]. Values are in each column's unit (converted from SI).
    """

    ov = dict(overrides)
    ov["output.interval"] = min(float(interval), 5e-4)  # fine samples, interpolated at the data times
    m = kanemb.load_model(model, overrides=ov)
    t_ev = 0.0
    if align is not None:
        res0 = m.simulate(t_end=float(m.system.solver.get("t_end")))
        hits = [t for t, n, _ in res0.events if n == align]
        if not hits:
            raise ValueError(f"event '{align}' did not fire")
        t_ev = hits[0]
    res = m.simulate(t_end=t_ev + t_to + 1.0)
    t = np.asarray(res.time)
    keep = np.r_[t[1:] > t[:-1], True]
    tk = t[keep]
    tf = np.arange(round(t_from / interval), round(t_to / interval) + 1) * interval
    rng = np.random.default_rng(seed)
    cols = {time_column: tf}
    for name, (spec, sigma, unit) in channels.items():
        v = np.asarray(res.channel(spec)[0], float)[keep]
        y = np.interp(t_ev + tf, tk, v) / parse_unit(unit).scale
        cols[name] = y + rng.normal(0.0, sigma, tf.size)
    return cols


def write_csv(path, cols: dict, header: str = "") -> None:
    """Write columns {name: array} to a CSV file with a comment header (lines starting with #)."""
    names = list(cols)
    n = len(cols[names[0]])
    with open(path, "w", encoding="utf-8") as fh:
        for line in header.splitlines():
            fh.write(f"# {line}\n")
        fh.write(",".join(names) + "\n")
        for i in range(n):
            fh.write(",".join(f"{float(cols[k][i]):.10g}" for k in names) + "\n")

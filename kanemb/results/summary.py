"""Plain-text summary of a results file, the output of ``kanemb info OUT.h5``."""

from __future__ import annotations

import os

import numpy as np

from .reader import Results, open_results

__all__ = ["info_text", "peak", "peak_of"]


def peak(time: np.ndarray, values: np.ndarray) -> tuple[float, float] | None:
    """Largest magnitude of a series and the time [s] it occurs: rows of an (N,k) series are reduced
    to their Euclidean norm first. NaN samples are ignored; None when there is no finite sample.

    >>> peak(np.array([0.0, 1.0, 2.0]), np.array([1.0, -3.0, 2.0]))
    (3.0, 1.0)
    >>> peak(np.array([0.0, 1.0]), np.array([[3.0, 4.0], [0.0, 1.0]]))
    (5.0, 0.0)
    """
    v = np.asarray(values, dtype=float)
    mag = np.abs(v) if v.ndim == 1 else np.sqrt(np.sum(v * v, axis=tuple(range(1, v.ndim))))
    if mag.size == 0 or not np.any(np.isfinite(mag)):
        return None
    i = int(np.nanargmax(mag))
    return float(mag[i]), float(time[i])


def peak_of(res: Results, spec: str) -> tuple[float, float] | None:
    """Largest magnitude of a channel spec and its time [s], over every state the integration
    reached (:meth:`Results.extreme`: between samples too) for a scalar or a 3-vector (by its norm);
    other series by their samples (:func:`peak`). None when there is no finite value."""
    values = np.asarray(res.channel(spec)[0], dtype=float)
    if values.ndim == 2 and values.shape[1] == 3:
        got = [res.extreme(f"{spec}[norm]", "max")]
    elif values.ndim == 1:
        got = [res.extreme(spec, "max"), res.extreme(spec, "min")]
    else:
        return peak(res.time, values)
    got = [(abs(v), tv) for v, tv in got if np.isfinite(v)]
    return max(got, key=lambda g: g[0]) if got else None


def _model_name(attrs: dict) -> str:
    for key in ("model_name", "model", "name"):
        if isinstance(attrs.get(key), str) and attrs[key]:
            return attrs[key]
    text = attrs.get("model_text")
    if isinstance(text, str) and text.strip():
        try:
            import yaml

            doc = yaml.safe_load(text)
            if isinstance(doc, dict):
                for key in ("name", "model"):
                    if isinstance(doc.get(key), str):
                        return doc[key]
        except Exception:  # a summary must not fail on a malformed model text
            pass
    return "(unnamed)"


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _status_line(res: Results) -> str:
    status = res.status
    if status == "running":
        alive = res.writer_alive()
        if alive is False:
            return "running (writer process gone: killed or crashed; data up to its last flush)"
        if alive:
            return "running (writer still alive)"
    return status


def info_text(path: str | os.PathLike | Results) -> str:
    """Human-readable summary: status, model, version, duration, samples, bodies with mass, joints with
    DoF, forces and channels, events, and the peak |value| (and its time) of every force channel and
    of each body's speed.

    >>> import os, tempfile, numpy as np
    >>> from kanemb.results import Recorder, info_text
    >>> p = os.path.join(tempfile.mkdtemp(), "i.h5")
    >>> with Recorder(p, {"model_name": "drop"}) as rec:
    ...     rec.declare("bodies/payload/velocity", (3,), "m/s")
    ...     rec.append([0.0, 2.0], {"bodies/payload/velocity": [[0, 0, -1.0], [0, 0, -20.0]]})
    >>> print(info_text(p).splitlines()[1])
    status     complete
    """
    # Duck-typed check (see plot._is_results for why not only isinstance).
    res = path if isinstance(path, Results) or hasattr(path, "channel") else open_results(path)
    try:
        return _info(res)
    finally:
        if res is not path:
            res.close()


def _info(res: Results) -> str:
    a = res.attrs
    t = res.time
    out = [f"file       {res.path}" + (f"  (opened {res.opened_as})" if res.opened_as != "plain" else "")]
    out.append(f"status     {_status_line(res)}")
    out.append(
        f"model      {_model_name(a)}"
        + (f"  source sha256 {str(a['source_hash'])[:12]}" if a.get("source_hash") else "")
    )
    out.append(f"kanemb     {a.get('kanemb_version', 'unknown')}   created {a.get('created', '?')}")
    if len(t):
        out.append(f"time       {_fmt(t[0])} .. {_fmt(t[-1])} s  (duration {_fmt(t[-1] - t[0])} s)")
    else:
        out.append("time       (no samples)")
    out.append(f"samples    {len(t)}")
    stats = res.solver_stats
    if stats:
        out.append("solver     " + ", ".join(f"{k}={v}" for k, v in stats.items()))

    out.append("")
    out.append(f"bodies ({len(res.body_names)})")
    for name in res.body_names:
        b = res.body(name)
        m = b.mass
        if m is not None and np.any(np.isfinite(m)):
            fin = m[np.isfinite(m)]
            mass = f"{_fmt(fin[0])} kg" + (f" -> {_fmt(fin[-1])} kg" if fin[-1] != fin[0] else "")
        else:
            mass = "mass ?"
        role = b.attrs.get("role")
        out.append(f"  {name:<20} {mass}" + (f"  role {role}" if role else ""))

    out.append("")
    total = 0
    jlines = []
    for name in res.joint_names:
        j = res.joint(name)
        total += j.dof
        kind = j.attrs.get("type", "?")
        conn = f"{j.attrs.get('parent', '?')} -> {j.attrs.get('child', '?')}"
        cols = f"  [{', '.join(j.u_names or j.names or [])}]" if (j.u_names or j.names) else ""
        jlines.append(f"  {name:<20} {kind:<10} {j.dof} DoF  {conn}{cols}")
    out.append(f"joints ({len(res.joint_names)}, total {total} DoF)")
    out.extend(jlines)

    out.append("")
    out.append(f"forces ({len(res.force_names)})")
    for name in res.force_names:
        fd = res.force(name)
        fam = fd.attrs.get("family")
        out.append(
            f"  {name}"
            + (f"  ({fam})" if fam else "")
            + ": "
            + ", ".join(f"{c} [{_units(fd.units[c])}]" for c in fd)
        )

    ev = res.events
    out.append("")
    out.append(f"events ({len(ev)})")
    for te, name, detail in ev:
        out.append(f"  {te:>12.6g} s  {name:<20} {detail}")

    out.append("")
    out.append("peaks (max |x|; vectors by magnitude; between samples too)")
    rows = []
    for name in res.body_names:
        try:
            _v, u = res.channel(f"bodies/{name}/speed")
        except LookupError:
            continue
        rows.append((f"bodies/{name}/speed", peak_of(res, f"bodies/{name}/speed"), u))
    for name in res.force_names:
        fd = res.force(name)
        for c in fd:
            rows.append((f"forces/{name}/{c}", peak_of(res, f"forces/{name}/{c}"), _units(fd.units[c])))
    width = max([len(r[0]) for r in rows], default=0)
    for spec, pk, u in rows:
        if pk is None:
            out.append(f"  {spec:<{width}}  (no finite samples)")
        else:
            out.append(f"  {spec:<{width}}  {_fmt(pk[0]):>12} {u:<8} at t = {_fmt(pk[1])} s")
    return "\n".join(out) + "\n"


def _units(u) -> str:
    return u if isinstance(u, str) else ",".join(u)

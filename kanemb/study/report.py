"""`kanemb report`: plots and a Markdown summary of a study file.

Writes into the output folder:
  landing.png          landing footprint (scatter of every landing output's x, y) with the 1-, 2- and
                       3-sigma dispersion ellipses (Mahalanobis radius 1, 2, 3 of the sample covariance;
                       for a normal footprint they hold 39.3 %, 86.5 % and 98.9 % of the points)
  hist_<column>.png    histogram of each output with its P1, P50 and P99
  summary.md           the study, run counts, failures, statistics tables (peak loads, descent rates,
                       other outputs), the footprint, input statistics and rank correlations

Percentiles are numpy's linear-interpolation percentiles over the successful runs.
"""

from __future__ import annotations

import json
import math
import os
import re

import numpy as np

from kanemb.study.spec import StudyError
from kanemb.study.store import read_study

SIGMA_LEVELS = (1, 2, 3)


def percentiles(values, qs=(1, 50, 99)) -> dict:
    """{q: percentile} of the finite values (NaN when there are none).

    >>> percentiles(np.arange(101.0))
    {1: 1.0, 50: 50.0, 99: 99.0}
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return {q: (float(np.percentile(v, q)) if v.size else math.nan) for q in qs}


def stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    p = percentiles(v)
    if not v.size:
        return {
            "n": 0,
            "mean": math.nan,
            "std": math.nan,
            "min": math.nan,
            "P1": math.nan,
            "P50": math.nan,
            "P99": math.nan,
            "max": math.nan,
        }
    return {
        "n": int(v.size),
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
        "min": float(v.min()),
        "P1": p[1],
        "P50": p[50],
        "P99": p[99],
        "max": float(v.max()),
    }


def dispersion_ellipse(x, y, k: float = 1.0, n: int = 181):
    """Points (n, 2) of the k-sigma ellipse of the sample covariance of (x, y), and its parameters
    (mean, semi-axes a >= b [same units as x], angle of the major axis from +x [deg])."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    m = np.array([x.mean(), y.mean()])
    C = np.cov(np.vstack([x, y])) if x.size > 1 else np.zeros((2, 2))
    ev, V = np.linalg.eigh(C)
    ev = np.clip(ev, 0.0, None)
    order = np.argsort(ev)[::-1]
    ev, V = ev[order], V[:, order]
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.vstack([np.cos(t), np.sin(t)])
    pts = (V @ (k * np.sqrt(ev)[:, None] * circle)).T + m
    ang = math.degrees(math.atan2(V[1, 0], V[0, 0]))
    return pts, {"mean": m, "a": k * math.sqrt(ev[0]), "b": k * math.sqrt(ev[1]), "angle_deg": ang, "cov": C}


def _fraction_inside(x, y, k, C, m) -> float:
    d = np.vstack([x - m[0], y - m[1]])
    Ci = np.linalg.pinv(C)  # a degenerate footprint (e.g. no cross-wind) is a segment: use the pseudo-inverse
    r2 = np.einsum("in,ij,jn->n", d, Ci, d)
    return float(np.mean(r2 <= k * k * (1 + 1e-9)))


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    a = abs(v)
    if a != 0 and (a >= 1e5 or a < 1e-3):
        return f"{v:.4g}"
    return f"{v:.4g}" if a >= 100 else f"{v:.4f}".rstrip("0").rstrip(".") if a < 1 else f"{v:.3f}"


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s).strip("_") or "output"


def _table(rows, header) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def write_report(results, outdir="report", landing: str | None = None) -> dict:
    """Write the plots and summary.md for the study file `results` into `outdir`.

    Returns {"summary": path, "plots": [paths], "stats": {column: stats}, "landing": footprint or None}.
    """
    import matplotlib  # lazy: matplotlib only for reports

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib only for reports

    T = read_study(results)
    os.makedirs(outdir, exist_ok=True)
    ok = T.ok
    n_ok, n_fail = int(ok.sum()), int(T.failed.sum())
    n_pend = T.n_runs - n_ok - n_fail
    plots = []
    all_stats = {c: stats(T.outputs[c][ok]) for c in T.outputs}

    # ---- landing footprint
    land_outs = []
    for c, kind in T.kinds.items():
        if kind == "landing" and c.endswith("_x"):
            land_outs.append(T.output_of[c])
    if landing is not None:
        if landing not in land_outs:
            raise StudyError(
                f"no landing output {landing!r} in {T.path}; landing outputs: {land_outs or 'none'}"
            )
        land_outs = [landing]
    foot = None
    if land_outs:
        name = land_outs[0]
        x = T.outputs[f"{name}_x"][ok]
        y = T.outputs[f"{name}_y"][ok]
        fin = np.isfinite(x) & np.isfinite(y)
        x, y = x[fin], y[fin]
        fig, ax = plt.subplots(figsize=(7, 6.5))
        ax.scatter(x, y, s=12, alpha=0.7, label=f"landing points ({x.size} runs)")
        foot = {"output": name, "n": int(x.size), "ellipses": []}
        if x.size >= 3:
            for k, ls in zip(SIGMA_LEVELS, ("-", "--", ":")):
                pts, e = dispersion_ellipse(x, y, k)
                frac = _fraction_inside(x, y, k, e["cov"], e["mean"])
                ax.plot(
                    pts[:, 0],
                    pts[:, 1],
                    ls,
                    color="C3",
                    lw=1.4,
                    label=f"{k}-sigma ellipse ({100 * (1 - math.exp(-k * k / 2)):.1f} % expected, {100 * frac:.0f} % observed)",
                )
                foot["ellipses"].append(
                    {"k": k, "a": e["a"], "b": e["b"], "angle_deg": e["angle_deg"], "inside": frac}
                )
            foot["mean"] = e["mean"].tolist()
            ax.plot(
                *e["mean"], "k+", ms=14, mew=2, label=f"mean ({_fmt(e['mean'][0])}, {_fmt(e['mean'][1])}) m"
            )
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{name} x [{T.units.get(name + '_x') or 'm'}]")
        ax.set_ylabel(f"{name} y [{T.units.get(name + '_y') or 'm'}]")
        ax.set_title(f"Landing footprint: {T.study.get('name', '')}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        p = os.path.join(outdir, "landing.png")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        plots.append(p)

    # ---- histograms
    hist_of = {}
    for c, v in T.outputs.items():
        vals = v[ok]
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            continue
        s = all_stats[c]
        fig, ax = plt.subplots(figsize=(6.5, 4))
        ax.hist(vals, bins=max(5, min(40, int(np.sqrt(vals.size)) * 2)), color="C0", alpha=0.8)
        for q, ls in (("P1", ":"), ("P50", "-"), ("P99", "--")):
            ax.axvline(s[q], color="C3", ls=ls, lw=1.3, label=f"{q} = {_fmt(s[q])}")
        u = T.units.get(c) or "-"
        ax.set_xlabel(f"{c} [{u}]")
        ax.set_ylabel("runs")
        ax.set_title(f"{c}: {T.kinds.get(c, '')} of {T.channels.get(c) or 'event'}", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        p = os.path.join(outdir, f"hist_{_slug(c)}.png")
        fig.savefig(p, dpi=100)
        plt.close(fig)
        plots.append(p)
        hist_of[c] = os.path.basename(p)

    # ---- summary.md
    st = T.study
    src = st.get("factory") or st.get("base")
    L = [f"# Study report: {st.get('name', '')}", ""]
    if st.get("doc"):
        L += [st["doc"], ""]
    L += [
        f"- results file: `{os.path.abspath(T.path)}`",
        f"- model: `{src}`",
        f"- seed {st.get('seed')}, {T.n_runs} runs ({st.get('runs')} per grid point)",
        f"- **{n_ok} ok, {n_fail} failed, {n_pend} pending**",
        "",
    ]
    L += ["## Parameters", ""]
    rows = []
    for k, spec in st.get("parameters", {}).items():
        a = T.inputs.get(k)
        if a is not None and a.dtype != object:
            s = stats(a)
            rows.append(
                [
                    f"`{k}`",
                    f"`{json.dumps(spec)}`",
                    _fmt(s["mean"]),
                    _fmt(s["std"]),
                    _fmt(s["min"]),
                    _fmt(s["max"]),
                ]
            )
        else:
            rows.append([f"`{k}`", f"`{json.dumps(spec)}`", "-", "-", "-", "-"])
    L += _table(rows, ["parameter", "definition", "sample mean", "sample std", "min", "max"]) + [""]

    def section(title, cols):
        if not cols:
            return []
        rows = [
            [
                f"`{c}`",
                T.units.get(c) or "-",
                *(_fmt(all_stats[c][k]) for k in ("n", "mean", "std", "min", "P1", "P50", "P99", "max")),
            ]
            for c in cols
        ]
        out = (
            [f"## {title}", ""]
            + _table(rows, ["output", "units", "n", "mean", "std", "min", "P1", "P50", "P99", "max"])
            + [""]
        )
        out += [f"![{c}]({hist_of[c]})" for c in cols if c in hist_of] + [""]
        return out

    cols = list(T.outputs)
    peak = [c for c in cols if T.kinds[c] in ("max", "max_abs")]
    descent = [c for c in cols if c not in peak and "descent_rate" in T.channels.get(c, "")]
    landing_cols = [c for c in cols if T.kinds[c] == "landing"]
    other = [c for c in cols if c not in peak and c not in descent and c not in landing_cols]
    L += section("Peak loads and maxima", peak)
    L += section("Descent rate", descent)
    if foot is not None:
        L += ["## Landing footprint", "", f"Output `{foot['output']}`, {foot['n']} landing points."]
        if foot["ellipses"]:
            m = foot["mean"]
            L += [f"Mean landing point ({_fmt(m[0])}, {_fmt(m[1])}) m.", ""]
            rows = [
                [
                    f"{e['k']}-sigma",
                    _fmt(e["a"]),
                    _fmt(e["b"]),
                    _fmt(e["angle_deg"]),
                    f"{100 * (1 - math.exp(-(e['k'] ** 2) / 2)):.1f} %",
                    f"{100 * e['inside']:.1f} %",
                ]
                for e in foot["ellipses"]
            ]
            L += _table(
                rows,
                [
                    "ellipse",
                    "semi-major [m]",
                    "semi-minor [m]",
                    "major axis from +x [deg]",
                    "expected inside (normal)",
                    "observed inside",
                ],
            ) + [""]
        L += section("Landing coordinates", landing_cols)[2:] if landing_cols else []
        L += ["![landing footprint](landing.png)", ""]
    L += section("Other outputs", other)

    # rank correlations of outputs with numeric dispersed inputs
    num_inputs = (
        [k for k, a in T.inputs.items() if a.dtype != object and np.nanstd(a[ok]) > 0] if n_ok > 2 else []
    )
    if num_inputs and n_ok >= 5:
        from scipy.stats import spearmanr  # lazy: scipy only for the correlations

        rows = []
        for c in cols:
            v = T.outputs[c][ok]
            if np.sum(np.isfinite(v)) < 5 or np.nanstd(v) == 0:
                continue
            cells = []
            for k in num_inputs:
                a = T.inputs[k][ok]
                f = np.isfinite(v) & np.isfinite(a)
                r = spearmanr(a[f], v[f]).statistic if f.sum() >= 5 else math.nan
                cells.append(_fmt(float(r)))
            rows.append([f"`{c}`"] + cells)
        if rows:
            L += ["## Rank correlation (Spearman) of outputs with inputs", ""]
            L += _table(rows, ["output"] + [f"`{k}`" for k in num_inputs]) + [""]

    if n_fail:
        L += ["## Failed runs", ""]
        kinds = {}
        for i, s in enumerate(T.status):
            if s == "failed":
                key = T.error[i].split(":", 1)[0] or "unknown"
                kinds[key] = kinds.get(key, 0) + 1
        L += [", ".join(f"{k}: {v}" for k, v in sorted(kinds.items())), ""]
        rows = []
        for i, s in enumerate(T.status):
            if s == "failed" and len(rows) < 50:
                rows.append([str(i), T.error[i].replace("|", "\\|").replace("\n", " ")[:300]])
        L += _table(rows, ["run", "reason"]) + [""]
        if n_fail > 50:
            L += [f"... and {n_fail - 50} more.", ""]
    p = os.path.join(outdir, "summary.md")
    with open(p, "w") as fh:
        fh.write("\n".join(L))
    return {"summary": p, "plots": plots, "stats": all_stats, "landing": foot}

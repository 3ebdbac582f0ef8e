"""`kanemb report fit.h5 -o report/`: plots and a Markdown summary of a fit.

Writes into the output folder:
  overlay_<channel>.png   measured samples, the model at the initial values and the fitted model
  residual_<channel>.png  fitted - measured with the +-1 and +-3 sigma bands and a moving average
                          (structure in it means the model does not describe the data)
  correlation.png         the parameter correlation matrix
  convergence.png         cost of every residual evaluation
  summary.md              status and message, the estimates with 1-sigma, the correlation matrix and
                          the residual statistics per channel (rms, runs test z, lag-1 autocorrelation)

The runs test counts sign changes of a channel's residuals: for white residuals its z-score is about
N(0, 1); z < -3 (long runs of one sign) flags residuals with structure the model does not reproduce.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np


def read_fit(path) -> dict:
    """The contents of a fit file as plain arrays and attributes."""
    import h5py  # lazy: h5py only where a file is read or written

    with h5py.File(path, "r") as f:
        if f.attrs.get("kind") != "kanemb fit":
            raise ValueError(f"{path} is not a fit file written by kanemb fit")
        d = {"attrs": {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}}
        g = f["parameters"]
        d["parameters"] = {k: g[k][()] for k in g}
        for k in ("name", "path", "unit"):
            d["parameters"][k] = [x.decode() if isinstance(x, bytes) else str(x) for x in g[k][()]]
        d["channels"] = {}
        for name, h in f["channels"].items():
            c = {k: h[k][()] for k in h}
            c["attrs"] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in h.attrs.items()}
            d["channels"][name] = c
        d["history"] = f["history"][()]
        d["singular_values"] = f["singular_values"][()] if "singular_values" in f else np.zeros(0)
    return d


def _safe(name: str) -> str:
    return re.sub(r"[^\w\-]+", "_", name)


def write_fit_report(path, out_dir) -> dict:
    """Write the plots and summary.md of fit file `path` into `out_dir`; returns {'summary', 'plots'}."""
    import matplotlib  # lazy: matplotlib only for reports

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib only for reports

    d = read_fit(path)
    os.makedirs(out_dir, exist_ok=True)
    plots = []
    P = d["parameters"]
    n = len(P["name"])
    for name, c in d["channels"].items():
        a = c["attrs"]
        t = c["time"]
        w = c["in_window"].astype(bool)
        units = a.get("units", "")
        fig, ax = plt.subplots(figsize=(8, 4.2))
        ax.plot(t, c["measured"], ".", ms=2.5, color="0.55", label="measured")
        if np.any(np.isfinite(c["initial"])):
            ax.plot(t, c["initial"], "--", lw=1.0, color="tab:orange", label="initial values")
        ax.plot(t, c["fitted"], "-", lw=1.4, color="tab:blue", label="fitted")
        if not w.all():
            ax.plot(t[~w], c["measured"][~w], "x", ms=3, color="0.8", label="outside the windows")
        ax.set_xlabel("measurement time [s]")
        ax.set_ylabel(f"{a.get('channel', name)} [{units}]")
        ax.set_title(f"{name}: measured vs fitted")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        p = os.path.join(out_dir, f"overlay_{_safe(name)}.png")
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        plots.append(p)
        fig, ax = plt.subplots(figsize=(8, 3.6))
        r = c["residual"]
        s = float(a.get("sigma", math.nan))
        ax.plot(t[w], r[w], ".", ms=2.5, color="tab:blue", label="fitted - measured")
        k = max(3, int(w.sum() // 50))
        if w.sum() > k:
            ma = np.convolve(r[w], np.ones(k) / k, mode="same")
            ax.plot(t[w], ma, "-", color="tab:red", lw=1.2, label=f"moving average ({k} samples)")
        if math.isfinite(s):
            for m_, ls in ((1, ":"), (3, "--")):
                ax.axhline(m_ * s, color="0.4", ls=ls, lw=0.8)
                ax.axhline(-m_ * s, color="0.4", ls=ls, lw=0.8)
        ax.set_xlabel("measurement time [s]")
        ax.set_ylabel(f"residual [{units}]")
        ax.set_title(
            f"{name}: residuals (sigma {s:.4g} {units}, runs test z = {float(a.get('runs_z', math.nan)):.2f})"
        )
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        p = os.path.join(out_dir, f"residual_{_safe(name)}.png")
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        plots.append(p)
    corr = P["correlation"]
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * n, 1.0 + 0.8 * n))
    im = ax.imshow(np.nan_to_num(corr, nan=0.0), vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(n), P["name"], rotation=45, ha="right")
    ax.set_yticks(range(n), P["name"])
    for i in range(n):
        for j in range(n):
            v = corr[i, j]
            ax.text(j, i, "n/a" if not np.isfinite(v) else f"{v:.2f}", ha="center", va="center", fontsize=8)
    fig.colorbar(im, ax=ax, shrink=0.8)
    ax.set_title("parameter correlation")
    fig.tight_layout()
    p = os.path.join(out_dir, "correlation.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    plots.append(p)
    h = d["history"]
    if h.size:
        fig, ax = plt.subplots(figsize=(7, 3.4))
        for ps in np.unique(h[:, 0]):
            sel = h[:, 0] == ps
            ax.semilogy(h[sel, 1], np.maximum(h[sel, 2], 1e-300), "o-", ms=3, label=f"pass {int(ps) + 1}")
        ax.set_xlabel("residual evaluation")
        ax.set_ylabel("cost = sum r^2 / 2")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = os.path.join(out_dir, "convergence.png")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        plots.append(p)
    summary = os.path.join(out_dir, "summary.md")
    with open(summary, "w", encoding="utf-8") as fh:
        fh.write(summary_markdown(d, [os.path.basename(q) for q in plots]))
    return {"summary": summary, "plots": plots}


def _g(v, sc=1.0):
    v = float(v)
    return "n/a" if not math.isfinite(v) else f"{v / sc:.6g}"


def summary_markdown(d, plots) -> str:
    a = d["attrs"]
    P = d["parameters"]
    n = len(P["name"])
    L = [f"# Fit: {a.get('name', '')}", ""]
    L.append(f"- status: **{a['status']}**")
    if a.get("message"):
        L.append(f"- {a['message']}")
    L.append(
        f"- model: `{a.get('model_file', '')}`; fitted model: `{a.get('fitted_model_file', '') or '(not written)'}`"
    )
    L.append(
        f"- {int(a.get('samples', 0))} samples, {n} free parameters; {int(a.get('evaluations', 0))} residual evaluations and "
        f"{int(a.get('jacobians', 0))} Jacobians ({a.get('evaluator', '')}) in {float(a.get('wall_time', math.nan)):.1f} s"
    )
    L.append(
        f"- cost {float(a.get('cost', math.nan)):.6g}; residual variance s^2 = {float(a.get('residual_variance', math.nan)):.4g} "
        "(about 1 when the sigmas describe the scatter)"
    )
    L += [
        "",
        "## Estimates",
        "",
        "1-sigma from the Jacobian covariance s^2 (J^T J)^-1 (first order; log parameters: p sigma_ln p).",
        "",
    ]
    L.append("| parameter | path | initial | estimate | 1-sigma | bounds | unit | note |")
    L.append("|---|---|---|---|---|---|---|---|")
    for i in range(n):
        sc = float(P["scale"][i])
        note = []
        if P["at_bound"][i]:
            note.append("at a bound")
        if P["unresolved"][i]:
            note.append("not resolved by the data")
        if P["log"][i]:
            note.append("log")
        L.append(
            f"| {P['name'][i]} | `{P['path'][i]}` | {_g(P['initial'][i], sc)} | {_g(P['estimate'][i], sc)} | {_g(P['sigma'][i], sc)} | "
            f"[{_g(P['lower'][i], sc)}, {_g(P['upper'][i], sc)}] | {P['unit'][i] or 'SI'} | {', '.join(note)} |"
        )
    L += ["", "## Correlation", "", "| | " + " | ".join(P["name"]) + " |", "|---" * (n + 1) + "|"]
    for i in range(n):
        L.append(f"| {P['name'][i]} | " + " | ".join(_g(P["correlation"][i, j]) for j in range(n)) + " |")
    L += [
        "",
        "## Residuals",
        "",
        "rms and mean of fitted - measured inside the windows; runs test z (about N(0,1) for white residuals, "
        "below -3: structured residuals, the model does not describe the data to within the noise); "
        "lag-1 autocorrelation (about 0 for white residuals).",
        "",
        "| channel | model channel | samples | sigma | estimated | rms | mean | runs z | lag-1 | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in d["channels"].items():
        ca = c["attrs"]
        z = float(ca.get("runs_z", math.nan))
        verdict = "structured" if (np.isfinite(z) and z < -3) or z == -math.inf else "white"
        u = ca.get("units", "")
        L.append(
            f"| {name} | `{ca.get('channel', '')}` | {int(c['in_window'].sum())} | {_g(ca.get('sigma', math.nan))} {u} | "
            f"{'yes' if ca.get('sigma_estimated') else 'no'} | {_g(ca.get('rms', math.nan))} {u} | {_g(ca.get('mean', math.nan))} {u} | "
            f"{z:.2f} | {float(ca.get('lag1', math.nan)):.3f} | {verdict} |"
        )
    sv = d.get("singular_values", np.zeros(0))
    if sv.size:
        L += ["", f"Singular values of the column-normalised Jacobian: {', '.join(f'{v:.3g}' for v in sv)}."]
    L += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots]
    return "\n".join(L) + "\n"

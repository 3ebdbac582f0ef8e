"""The bounded least-squares fit with the simulator in the loop.

Residuals: for every channel, (model - measured) / sigma at the samples inside its windows, all
channels stacked. The fit variable is z = p, or z = ln p for `log: true` parameters; scipy's
``least_squares(method='trf')`` (trust-region reflective, bounds on z) minimises half the sum of
squares. The Jacobian is a forward difference, one simulation per free parameter, evaluated in
parallel (:class:`Evaluator`: a local spawn process pool, a Dask cluster, or in-process).

Channels with ``sigma: estimate`` start from a noise estimate of the data itself (the median absolute
deviation of successive differences, / sqrt 2) and are re-weighted after each pass with the rms of
their residuals (``sigma_passes`` passes at most, until no sigma changes by more than 2 %).

At the solution, with J the weighted Jacobian in z, m residuals and n parameters:
``cov_z = s^2 (J^T J)^-1`` with the residual variance ``s^2 = sum r^2 / (m - n)``; for log parameters
``sigma_p = p sigma_z`` (first order). The correlation matrix is cov_z scaled to unit diagonal. Rank:
singular values of J with its columns scaled to unit norm; one below ``rank_tolerance`` times the
largest means a direction in parameter space the data cannot see, reported with the parameters
that make it up (a zero column: a parameter the data cannot see at all).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from kanemb.fit.problem import Problem, evaluate_task, simulate_plan
from kanemb.study.runner import _worker_init


class EvaluationFailed(RuntimeError):
    """A simulation in the loop failed (the message names the parameter values)."""


# -------------------------------------------------------------------------------- parallel evaluation
class Evaluator:
    """Evaluates parameter vectors: in this process (workers=1), on a local spawn process pool (the
    study runner's worker start-up), or on a Dask distributed cluster (scheduler address)."""

    def __init__(self, plan, workers: int | None = None, scheduler: str | None = None, client=None):
        import os

        self.plan = plan
        self.workers = int(workers) if workers is not None else (os.cpu_count() or 1)
        self.scheduler = scheduler
        self.client = client
        self._own_client = False
        self.pool = None
        self.kind = "serial"
        if client is not None or scheduler is not None:
            from distributed import Client

            if client is None:
                self.client = Client(scheduler)
                self._own_client = True
            self.kind = f"dask ({scheduler or 'client'})"
        elif self.workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_worker_init,
            )
            self.kind = f"local pool ({self.workers} processes)"

    def one(self, x, t_hint=None) -> dict:
        """One evaluation in this process (the main iterate: the kernels are already loaded here)."""
        return simulate_plan(self.plan, x, t_hint)

    def many(self, xs, t_hint=None) -> list[dict]:
        tasks = [
            {"plan": self.plan, "x": np.asarray(x, float), "t_hint": t_hint, "index": i}
            for i, x in enumerate(xs)
        ]
        if self.client is not None:
            futs = self.client.map(evaluate_task, tasks, pure=False)
            return self.client.gather(futs)
        if self.pool is not None and len(tasks) > 1:
            return list(self.pool.map(evaluate_task, tasks))
        return [evaluate_task(t) for t in tasks]

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None
        if self._own_client and self.client is not None:
            self.client.close()
            self.client = None


# ------------------------------------------------------------------------------------------- helpers
def to_z(params, x):
    return np.array([math.log(v) if p["log"] else v for p, v in zip(params, x)], dtype=float)


def to_x(params, z):
    return np.array([math.exp(v) if p["log"] else v for p, v in zip(params, z)], dtype=float)


def z_bounds(params):
    lo = np.array(
        [(math.log(p["lower"]) if p["lower"] > 0 else -np.inf) if p["log"] else p["lower"] for p in params]
    )
    hi = np.array([math.log(p["upper"]) if p["log"] else p["upper"] for p in params])
    return lo, hi


def noise_estimate(y) -> float:
    """Noise sigma of a densely sampled smooth signal from its successive differences (robust).

    >>> rng = np.random.default_rng(1)
    >>> t = np.linspace(0, 10, 4001)
    >>> round(noise_estimate(100 * np.sin(t) + rng.normal(0, 2.0, t.size)), 1)
    2.0
    """
    y = np.asarray(y, float)
    y = y[np.isfinite(y)]
    if y.size < 3:
        return 1.0
    d = np.diff(y)
    s = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2.0)
    if not s > 0:
        s = float(np.std(y)) * 1e-3 or 1.0
    return s


def runs_test(r) -> float:
    """Wald-Wolfowitz runs test z-score of the residual signs (about N(0,1) for white residuals;
    strongly negative for structured residuals: long runs of one sign).

    >>> runs_test(np.r_[np.ones(50), -np.ones(50)]) < -9
    True
    """
    r = np.asarray(r, float)
    r = r[np.isfinite(r) & (r != 0)]
    npos = int((r > 0).sum())
    nneg = int((r < 0).sum())
    n = npos + nneg
    if npos == 0 or nneg == 0 or n < 3:
        return -math.inf if n >= 3 else math.nan
    runs = 1 + int(np.sum(np.sign(r[1:]) != np.sign(r[:-1])))
    mu = 2.0 * npos * nneg / n + 1.0
    var = (mu - 1.0) * (mu - 2.0) / (n - 1.0)
    return (runs - mu) / math.sqrt(var) if var > 0 else math.nan


def lag1(r) -> float:
    """Lag-1 autocorrelation of a residual series (about 0 for white residuals)."""
    r = np.asarray(r, float)
    r = r[np.isfinite(r)]
    if r.size < 3:
        return math.nan
    r = r - r.mean()
    den = float(r @ r)
    return float(r[1:] @ r[:-1]) / den if den > 0 else math.nan


# ----------------------------------------------------------------------------------------------- fit
class FitResult(dict):
    """Everything `kanemb fit` writes (see kanemb.fit.writer); a dict with attribute access."""

    __getattr__ = dict.__getitem__


def run_fit(
    problem: Problem, workers=None, scheduler=None, client=None, progress=None, evaluator=None
) -> FitResult:
    """Fit the free parameters of `problem`; returns a FitResult with status 'converged',
    'not converged', 'rank deficient' or 'failed' (and `message` naming the parameters involved).
    Never raises for a failing fit: what was computed is in the result."""
    from scipy.optimize import least_squares  # lazy: scipy only when fitting

    opts = problem.options
    params = problem.params
    names = problem.names
    n = len(params)
    chans = problem.channels
    m_total = sum(c.n_used for c in chans)
    sig = {}
    for c in chans:
        sig[c.name] = c.sigma if c.sigma is not None else noise_estimate(c.y[c.mask])
    sigma_given = {c.name: c.sigma is not None for c in chans}
    lo, hi = z_bounds(params)
    z0 = to_z(params, problem.x0)
    rng = np.where(np.isfinite(hi - lo), 1e-2 * (hi - lo), 1.0)
    history = []  # rows: pass, evaluation, cost, x...
    t0 = time.perf_counter()
    state = {"hint": None, "nfev": 0, "njev": 0, "last": None, "pass": 0, "best": None}
    own = evaluator is None
    ev = evaluator or Evaluator(problem.plan, workers=workers, scheduler=scheduler, client=client)
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)

    def residual_of(out, z):
        if not out["ok"]:
            raise EvaluationFailed(
                f"{out['error']} (at {', '.join(f'{k} = {v:.6g}' for k, v in zip(names, to_x(params, z)))})"
            )
        parts = []
        for c in chans:
            v = out["values"][c.name][c.mask]
            if not np.all(np.isfinite(v)):
                bad = c.t[c.mask][~np.isfinite(v)]
                raise EvaluationFailed(
                    f"channel '{c.name}': the model has no value at measurement time {bad[0]:.6g} s "
                    f"(the run ended at {out['t_run']:.6g} s or the item is gone); shorten the window"
                )
            parts.append((v - c.y[c.mask]) / sig[c.name])
        return np.concatenate(parts)

    def fun(z):
        out = ev.one(to_x(params, z), state["hint"])
        r = residual_of(out, z)
        ev_t = [t for g, t in out["events"].items() if problem.plan["groups"][g]["align"]]
        if ev_t:
            state["hint"] = max(ev_t)
        state["nfev"] += 1
        state["last"] = (z.tobytes(), r, out)
        cost = 0.5 * float(r @ r)
        history.append([state["pass"], state["nfev"], cost] + list(to_x(params, z)))
        if state["best"] is None or cost < state["best"][0]:
            state["best"] = (cost, z.copy(), out)
        say(
            f"[fit] pass {state['pass'] + 1} evaluation {state['nfev']}: cost {cost:.6g}  "
            + "  ".join(f"{k}={v:.6g}" for k, v in zip(names, to_x(params, z)))
        )
        return r

    def jac(z, *_):
        last = state["last"]
        r0 = last[1] if last is not None and last[0] == z.tobytes() else fun(z)
        h = float(opts["fd_step"]) * np.maximum(np.abs(z), rng)
        zs = []
        hs = []
        for i in range(n):
            zi = z.copy()
            step = h[i] if z[i] + h[i] <= hi[i] else -h[i]
            zi[i] += step
            zs.append(zi)
            hs.append(step)
        outs = ev.many([to_x(params, zi) for zi in zs], state["hint"])
        state["njev"] += 1
        J = np.empty((r0.size, n))
        for i, (out, zi) in enumerate(zip(outs, zs)):
            J[:, i] = (residual_of(out, zi) - r0) / hs[i]
        return J

    result = FitResult(
        names=names,
        params=params,
        status="failed",
        message="",
        channels=chans,
        sigma=sig,
        sigma_given=sigma_given,
        history=history,
        evaluator=ev.kind,
    )
    res = None
    z = z0.copy()
    try:
        init_out = ev.one(problem.x0, None)
        result["initial_values"] = init_out.get("values", {})
        if not init_out["ok"]:
            raise EvaluationFailed(f"at the initial values: {init_out['error']}")
        for ps in range(int(opts["sigma_passes"]) if any(not g for g in sigma_given.values()) else 1):
            state["pass"] = ps
            res = least_squares(
                fun,
                z,
                jac=jac,
                bounds=(lo, hi),
                method="trf",
                x_scale="jac",
                max_nfev=int(opts["max_evaluations"]),
                xtol=float(opts["xtol"]),
                ftol=float(opts["ftol"]),
                gtol=float(opts["gtol"]),
            )
            z = res.x.copy()
            if all(sigma_given.values()):
                break
            # re-weight the estimated channels with the rms of their residuals
            out = ev.one(to_x(params, z), state["hint"])
            r = residual_of(out, z)
            changed = False
            k = 0
            dof = max(1.0, (m_total - n) / m_total)
            for c in chans:
                rc = r[k : k + c.n_used] * sig[c.name]
                k += c.n_used
                if not sigma_given[c.name]:
                    new = math.sqrt(float(rc @ rc) / c.n_used / dof)
                    if new > 0 and abs(new / sig[c.name] - 1.0) > 0.02:
                        changed = True
                    sig[c.name] = new if new > 0 else sig[c.name]
            if not changed:
                break
            say(
                "[fit] sigmas re-estimated: "
                + ", ".join(f"{c.name} {sig[c.name]:.4g} {c.units}" for c in chans if not sigma_given[c.name])
            )
        # final Jacobian and residuals at the solution, with the final weights
        out = ev.one(to_x(params, z), state["hint"])
        r = residual_of(out, z)
        state["last"] = (z.tobytes(), r, out)
        J = jac(z)
        result.update(_statistics(problem, z, r, J, res, opts, out, sig))
    except EvaluationFailed as e:
        result["status"] = "failed"
        result["message"] = f"a simulation in the loop failed: {e}"
        best = state["best"]
        if best is not None:
            result["x"] = to_x(params, best[1])
            result["fitted_values"] = best[2]["values"]
    finally:
        if own:
            ev.close()
    result["nfev"] = state["nfev"]
    result["njev"] = state["njev"]
    result["wall_time"] = time.perf_counter() - t0
    result["m"] = m_total
    result["x0"] = problem.x0
    result.setdefault("x", to_x(params, z))
    result.setdefault("fitted_values", {})
    result["optimizer"] = (
        {
            "status": int(res.status),
            "message": str(res.message),
            "optimality": float(res.optimality),
            "active_mask": res.active_mask.tolist(),
        }
        if res is not None
        else {}
    )
    return result


def _statistics(problem, z, r, J, res, opts, out, sig) -> dict:
    params = problem.params
    names = problem.names
    n = len(params)
    m = r.size
    x = to_x(params, z)
    cost = 0.5 * float(r @ r)
    s2 = float(r @ r) / (m - n) if m > n else math.nan
    cn = np.linalg.norm(J, axis=0)
    tol = float(opts["rank_tolerance"])
    invisible = [names[i] for i in range(n) if not cn[i] > 0]
    safe = np.where(cn > 0, cn, 1.0)
    Jn = J / safe
    U, S, Vt = np.linalg.svd(Jn, full_matrices=False)
    smax = S[0] if S.size and S[0] > 0 else 1.0
    small = [k for k in range(S.size) if not S[k] > tol * smax]
    groups = []
    for k in small:
        v = np.abs(Vt[k])
        v = v / v.max() if v.max() > 0 else v
        involved = [names[i] for i in range(n) if v[i] > 0.2]
        groups.append(involved)
    keep = np.array([S[k] > tol * smax for k in range(S.size)])
    Sinv2 = np.where(keep, 1.0 / np.where(keep, S, 1.0) ** 2, 0.0)
    cov_n = (Vt.T * Sinv2) @ Vt
    cov_z = s2 * cov_n / np.outer(safe, safe)
    unresolved = sorted({p for g in groups for p in g} | set(invisible))
    for i, nm in enumerate(names):
        if nm in unresolved:
            cov_z[i, :] = np.nan
            cov_z[:, i] = np.nan
    sz = np.sqrt(np.diag(cov_z))
    dxdz = np.array([x[i] if p["log"] else 1.0 for i, p in enumerate(params)])
    sigma_x = np.abs(dxdz) * sz
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov_z / np.outer(sz, sz)
    cov_x = cov_z * np.outer(dxdz, dxdz)
    # remaining Gauss-Newton step, in sigmas (how far each parameter would still move)
    step = -np.linalg.lstsq(J, r, rcond=None)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        moving = np.abs(step) / np.where(sz > 0, sz, np.nan)
    at_bound = [names[i] for i in range(n) if res is not None and res.active_mask[i] != 0]
    status = "converged"
    msgs = []
    if res is not None and res.status <= 0:
        status = "not converged"
        still = [
            f"{names[i]} ({moving[i]:.2g} sigma)"
            for i in range(n)
            if np.isfinite(moving[i]) and moving[i] > 0.1
        ]
        msgs.append(
            f"not converged after {res.nfev} evaluations ({res.message}); "
            + (
                f"still moving: {', '.join(still)}"
                if still
                else "no parameter would move more than 0.1 sigma"
            )
        )
    if invisible or groups:
        status = "rank deficient" if status == "converged" else status + ", rank deficient"
        parts = []
        if invisible:
            parts.append(
                "the data cannot see " + ", ".join(invisible) + " (the residuals do not change with it)"
            )
        for g in groups:
            if len(g) > 1:
                parts.append("the data cannot separate " + " and ".join(g))
            elif g and g[0] not in invisible:
                parts.append(f"the data hardly sees {g[0]}")
        msgs.append("rank-deficient Jacobian: " + "; ".join(parts) + "; their sigmas are not defined")
    close = [
        f"{names[i]} and {names[j]} (r = {corr[i, j]:.4f})"
        for i in range(n)
        for j in range(i + 1, n)
        if np.isfinite(corr[i, j]) and abs(corr[i, j]) > 0.99
    ]
    if close:
        msgs.append("highly correlated (|r| > 0.99), the data hardly separate them: " + ", ".join(close))
    if at_bound:
        msgs.append("at a bound: " + ", ".join(at_bound) + " (its sigma assumes the bound is not active)")
    chan_stats = {}
    k = 0
    for c in problem.channels:
        rc = r[k : k + c.n_used] * sig[c.name]
        k += c.n_used
        chan_stats[c.name] = {
            "n": c.n_used,
            "sigma": sig[c.name],
            "rms": float(np.sqrt(np.mean(rc**2))),
            "mean": float(np.mean(rc)),
            "chi2_per_sample": float(np.mean((rc / sig[c.name]) ** 2)),
            "runs_z": runs_test(rc),
            "lag1": lag1(rc),
        }
    structured = [
        nm
        for nm, s in chan_stats.items()
        if np.isfinite(s["runs_z"]) and s["runs_z"] < -3.0 or s["runs_z"] == -math.inf
    ]
    if structured:
        msgs.append(
            "structured residuals (runs test z < -3) in "
            + ", ".join(structured)
            + ": the model does not describe these data to within the noise"
        )
    return {
        "status": status,
        "message": "; ".join(msgs),
        "x": x,
        "sigma_x": sigma_x,
        "cov": cov_x,
        "corr": corr,
        "cost": cost,
        "s2": s2,
        "jacobian": J,
        "singular_values": S,
        "residuals": r,
        "fitted_values": out["values"],
        "events": out["events"],
        "channel_stats": chan_stats,
        "structured": structured,
        "at_bound": at_bound,
        "unresolved": unresolved,
        "moving": moving,
    }

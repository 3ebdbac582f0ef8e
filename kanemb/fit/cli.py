"""`kanemb fit FIT.yaml -o fit.h5` and the fit side of `kanemb report`.

Exit codes: 0 converged (full rank); 1 not converged, rank-deficient or a simulation in the loop
failed (everything computed is written, the message names the parameters); 2 invalid input (every
problem as 'file:line:col: key.path: message', nothing fitted).
"""

from __future__ import annotations

import argparse
import os
import sys


def add_fit_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("fit", help="fit file (YAML): model, measurements, free parameters")
    parser.add_argument("-o", "--output", required=True, help="fit results file (.h5)")
    parser.add_argument(
        "--model-out",
        default=None,
        help="fitted model file (default: <output without .h5>.model.yaml next to the output)",
    )
    parser.add_argument(
        "--workers",
        "-j",
        type=int,
        default=None,
        help="local worker processes for the Jacobian (default: CPU count; 1: no pool)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="evaluate the Jacobian on an existing Dask distributed scheduler (e.g. tcp://host:8786)",
    )
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress lines")


def _fmt(v, unit_scale=1.0) -> str:
    import math

    return "nan" if not math.isfinite(v) else f"{v / unit_scale:.6g}"


# The subcommand's code is imported when it runs: `kanemb` builds every subcommand's arguments
# (this module) on each call, and `kanemb check` must not load the fit or study stack.
def fit_main(args) -> int:
    from kanemb.description.errors import ModelError
    from kanemb.fit.fitter import run_fit
    from kanemb.fit.problem import prepare
    from kanemb.fit.writer import fitted_model_text, write_fit

    try:
        problem = prepare(args.fit)
    except ModelError as exc:
        for m in exc.errors or [str(exc)]:
            print(str(m), file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{args.fit}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    out = args.output
    model_out = args.model_out or os.path.splitext(out)[0] + ".model.yaml"
    result = run_fit(problem, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    fitted = None
    if "x" in result:
        try:
            text, how = fitted_model_text(problem, result["x"], result.get("sigma_x"), model_out)
        except ModelError as exc:
            text, how = "", f"not written: {exc}"
        if text:
            with open(model_out, "w", encoding="utf-8") as fh:
                fh.write(text)
            fitted = (os.path.abspath(model_out), text)
            result["fitted_model_how"] = how
    write_fit(out, problem, result, fitted)
    print(summary_text(problem, result))
    print(f"wrote {out}" + (f" and {model_out}" if fitted else ""))
    if result["status"] != "converged":
        print(f"kanemb fit: {result['status']}: {result['message']}", file=sys.stderr)
        return 1
    return 0


def summary_text(problem, result) -> str:
    """A short table of the estimates (display units) and the status."""
    rows = [
        f"{problem.doc['name']}: {result['status']} ({result.get('nfev', 0)} evaluations, {result.get('njev', 0)} Jacobians, {result.get('wall_time', 0):.1f} s)"
    ]
    x = result.get("x", problem.x0)
    sig = result.get("sigma_x")
    for i, p in enumerate(problem.params):
        sc = p["scale"]
        s = _fmt(sig[i], sc) if sig is not None else "nan"
        rows.append(
            f"  {p['name']:<16} {p['path']:<34} {_fmt(x[i], sc):>12} +- {s:<10} {p['unit'] or '(SI)'}  (initial {_fmt(problem.x0[i], sc)})"
        )
    if result.get("message"):
        rows.append("  note: " + result["message"])
    return "\n".join(rows)


def report_main(args) -> int:
    """`kanemb report fit.h5 -o report/`."""
    from kanemb.fit.report import write_fit_report

    try:
        out = write_fit_report(args.results, args.output)
    except (OSError, KeyError, ValueError) as exc:
        print(f"kanemb report: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out['summary']} and {len(out['plots'])} plots")
    return 0

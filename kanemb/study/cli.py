"""`kanemb sweep` and `kanemb report`: argument definitions and entry points for the `kanemb` command.

kanemb/cli.py adds the sub-commands with::

    from kanemb.study.cli import add_sweep_arguments, sweep_main, add_report_arguments, report_main
    p = sub.add_parser("sweep", help=...); add_sweep_arguments(p); p.set_defaults(func=sweep_main)

``python -m kanemb.study sweep|report ...`` runs the same commands without the main CLI.
"""

from __future__ import annotations

import argparse
import sys

SWEEP_HELP = "run a dispersion or parameter study (resumable) into one HDF5 file"
REPORT_HELP = "plots and a Markdown summary of a study file"


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", help="study file (YAML): base or factory, parameters, outputs, seed, runs")
    parser.add_argument(
        "-o", "--output", default=None, help="results file (default: <study>.h5 next to the study file)"
    )
    parser.add_argument(
        "--workers", "-j", type=int, default=None, help="local worker processes (default: CPU count)"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="submit the runs to an existing Dask distributed scheduler (e.g. tcp://host:8786)",
    )
    parser.add_argument(
        "--trajectories",
        action="store_true",
        default=None,
        help="store every run's full time histories as well (large files)",
    )
    parser.add_argument(
        "--max-runs", type=int, default=None, help="compute at most N new runs, then stop (resumable)"
    )
    parser.add_argument(
        "--restart", action="store_true", help="discard an existing results file and start over"
    )
    parser.add_argument("--retry-failed", action="store_true", help="run again the runs recorded as failed")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress line")


# The subcommand's code is imported when it runs: `kanemb` builds every subcommand's arguments
# (this module) on each call, and `kanemb check` must not load the fit or study stack.
def sweep_main(args) -> int:
    import os

    from kanemb.description.errors import ModelError
    from kanemb.study.runner import run_study
    from kanemb.study.spec import Study

    try:
        study = Study.load(args.study)
        out = args.output or os.path.splitext(args.study)[0] + ".h5"
        s = run_study(
            study,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            trajectories=args.trajectories,
            max_runs=args.max_runs,
            restart=args.restart,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
        )
    except ModelError as exc:
        print(f"kanemb sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "\nkanemb sweep: interrupted; finished runs are saved, rerun the same command to resume",
            file=sys.stderr,
        )
        return 130
    pend = s["total"] - s["done"]
    print(
        f"{out}: {s['done']}/{s['total']} runs done ({s['failed']} failed; {s['computed']} computed now, "
        f"{s['skipped']} from before) in {s['wall_time']:.1f} s, {s['runs_per_s']:.2f} runs/s"
        + (f"; {pend} pending: rerun to resume" if pend else "")
    )
    return 0 if pend == 0 and s["failed"] == 0 else (1 if pend == 0 else 3)


def add_report_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", help="study results file written by `kanemb sweep`")
    parser.add_argument("-o", "--output", default="report", help="output folder (default: report/)")
    parser.add_argument(
        "--landing", default=None, help="landing output to plot (default: the first landing output)"
    )


def report_main(args) -> int:
    from kanemb.description.errors import ModelError
    from kanemb.study.report import write_report

    try:
        out = write_report(args.results, args.output, landing=args.landing)
    except (ModelError, OSError) as exc:
        print(f"kanemb report: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out['summary']} and {len(out['plots'])} plots")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m kanemb.study", description="kanemb dispersion studies")
    sub = p.add_subparsers(dest="command", required=True)
    ps = sub.add_parser("sweep", help=SWEEP_HELP)
    add_sweep_arguments(ps)
    ps.set_defaults(func=sweep_main)
    pr = sub.add_parser("report", help=REPORT_HELP)
    add_report_arguments(pr)
    pr.set_defaults(func=report_main)
    args = p.parse_args(argv)
    return args.func(args)

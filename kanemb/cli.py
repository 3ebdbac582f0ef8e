"""The `kanemb` command: a thin layer over the library.

Exit codes: 0 success, 2 invalid input (nothing simulated, nothing written: a bad model, a bad or
unusable output path, an unreadable results file), 1 the simulation failed (the results file is kept
with everything flushed up to the failure and the reason in its `status` attribute), 130 interrupted by
Ctrl-C and 143 by SIGTERM (status `interrupted`, file closed).
"""

from __future__ import annotations

import argparse
import sys

EXAMPLES = {
    "run": "kanemb run models/prps/flat_circular_drop.yaml -o out.h5\n  kanemb run model.yaml -o out.h5 --set bodies.payload.mass=1200 --t-end 60",
    "check": "kanemb check models/prps/flat_circular_drop.yaml\n  kanemb check model.yaml --set forces.main.D0=10",
    "info": "kanemb info out.h5",
    "plot": "kanemb plot out.h5 bodies/payload/altitude forces/riser/tension -o fig.png",
    "schema": "kanemb schema > model.schema.json\n  kanemb schema --install          # editor completion for the model files of this folder",
    "new": "kanemb new drop my_drop\n  kanemb new reefed my_main --canopy-type ringsail\n  kanemb new cluster my_cluster --canopies 3\n  kanemb new dispersion my_study --model my_drop.yaml",
    "view": "kanemb view out.h5\n  kanemb view run1.h5 run2.h5 --port 8090 --no-browser\n  kanemb view out.h5 --export playback.html\n  kanemb view model.yaml --watch --set forces.main.D0=10",
    "trim": "kanemb trim models/prps/flat_circular_steady.yaml",
    "linearize": "kanemb linearize models/prps/flat_circular_steady.yaml -o modes.h5",
    "sweep": "kanemb sweep examples/dispersion_study.yaml -o study.h5 --workers 2",
    "report": "kanemb report study.h5 -o report/\n  kanemb report fit.h5 -o fit_report/",
    "canopies": "kanemb canopies\n  kanemb canopies ringsail --estimates",
    "fit": "kanemb fit examples/fit_flat_circular.yaml -o fit.h5 --workers 2",
}


def _parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser; with `command`, the other commands' options that need heavy imports
    (the viewer, studies, fits) are left out, which keeps a warm `kanemb run` start-up short."""

    def wanted(*names):
        return command is None or command in names

    p = argparse.ArgumentParser(
        prog="kanemb",
        description="Multibody dynamics by Kane's method: parachute-riser-payload systems and clusters.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  " + "\n  ".join(v.split("\n")[0] for v in EXAMPLES.values()),
    )
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", required=True)

    def cmd(name, help_):
        return sub.add_parser(
            name,
            help=help_,
            description=help_,
            formatter_class=argparse.RawDescriptionHelpFormatter,
            epilog="examples:\n  " + EXAMPLES[name],
        )

    r = cmd("run", "Simulate a model file and write the results to HDF5.")
    r.add_argument("model", help="YAML model file")
    r.add_argument("-o", "--output", required=True, help="results file (.h5)")
    r.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a model value (repeatable)"
    )
    r.add_argument("--t-end", type=float, default=None, help="end time [s] (overrides solver.t_end)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--allow-outside", action="store_true", help="allow includes outside the model's folder tree"
    )
    r.add_argument(
        "--overwrite", action="store_true", help="replace an existing results file (other files never are)"
    )
    r.add_argument(
        "--allow-python",
        action="store_true",
        help="import and run the Python functions that python_force items name (runs their code)",
    )

    c = cmd("check", "Validate a model file (no simulation).")
    c.add_argument("model")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")

    i = cmd("info", "Summarise a results file: bodies, DoF, events, duration, peak values.")
    i.add_argument("results")

    pl = cmd("plot", "Plot channels of one or more results files.")
    pl.add_argument("results", nargs="+", help="results file(s) followed by channel specs")
    pl.add_argument("-o", "--output", required=True, help="PNG file")

    sc = cmd("schema", "Print the JSON Schema of model files, or install it for editors.")
    sc.add_argument(
        "--install",
        action="store_true",
        help="associate the schema with the model files of the folder (.vscode/settings.json, yaml.schemas)",
    )
    sc.add_argument("--folder", default=".", help="folder for --install (default: the current folder)")
    sc.add_argument(
        "--pattern",
        action="append",
        default=[],
        metavar="GLOB",
        help="file pattern for --install (repeatable; default: the model files found in the folder)",
    )

    from kanemb.modelfile.starter import add_new_arguments

    add_new_arguments(cmd("new", "Write a commented, runnable starting model or study."))

    from kanemb.parachute.cli import add_canopies_arguments

    add_canopies_arguments(cmd("canopies", "List the canopy library: values, units and their sources."))

    v = cmd("view", "Play results in the browser (viser).")
    if wanted("view"):
        from kanemb.viewer.app import add_view_arguments

        add_view_arguments(v)

    for name, help_ in (
        ("trim", "Find the steady-descent equilibrium of a model."),
        ("linearize", "Linearize about the steady descent: state matrix and mode table."),
    ):
        t = cmd(name, help_)
        t.add_argument("model")
        t.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
        t.add_argument("-o", "--output", default=None, help="HDF5 file for the trim state / modes")

    sweep = cmd("sweep", "Run a dispersion or parameter study.")
    report = cmd("report", "Plots and a Markdown summary of a study or a fit.")
    if wanted("sweep", "report"):
        try:
            from kanemb.study.cli import add_report_arguments, add_sweep_arguments

            add_sweep_arguments(sweep)
            add_report_arguments(report)
        except ImportError:  # pragma: no cover - the study package is optional at import time
            pass
    fit = cmd("fit", "Fit model parameters to measured time histories (flight-test reconstruction).")
    if wanted("fit"):
        from kanemb.fit.cli import add_fit_arguments

        add_fit_arguments(fit)
    return p


def _version() -> str:
    from kanemb import __version__

    return f"kanemb {__version__}"


class Progress:
    """One-line progress on stderr: simulated time, wall time, speed-up over real time."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.last = -1.0

    def __call__(self, t, t_end, wall):
        if wall - self.last < 0.2 and t < t_end:
            return
        self.last = wall
        frac = min(1.0, t / t_end) if t_end > 0 else 1.0
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        speed = t / wall if wall > 0 else float("inf")
        self.stream.write(
            f"\r[{bar}] t = {t:9.3f} / {t_end:.3f} s  wall {wall:7.2f} s  x{speed:8.1f} real time"
        )
        self.stream.flush()

    def compiling(self):
        """Say why the line stands still: numba compiles kernels that its cache does not hold."""
        from kanemb.kernels.jit import COMPILING

        self.stream.write(f"\r[{'-' * 30}] {COMPILING} ...".ljust(90))
        self.stream.flush()

    def close(self):
        self.stream.write("\n")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that a run ends like Ctrl-C (status ``interrupted``)."""


def _on_sigterm(signum, frame):
    raise Terminated()


def cmd_run(args) -> int:
    from kanemb.kernels.jit import notify_compile

    prog = None if args.quiet else Progress()
    with notify_compile(prog.compiling if prog else lambda: None):
        return _run(args, prog)


def _run(args, prog) -> int:
    import signal

    import kanemb
    from kanemb.description.errors import ModelError, SimulationError
    from kanemb.results.recorder import OutputPathError, check_output_path

    try:
        check_output_path(args.output, overwrite=args.overwrite)
    except OutputPathError as e:
        print(f"kanemb run: {e}", file=sys.stderr)
        return 2
    try:
        model = kanemb.load_model(
            args.model, overrides=args.set, allow_outside=args.allow_outside, allow_python=args.allow_python
        )
    except ModelError as e:
        _print_model_error(e)
        return 2
    except OSError as e:
        print(f"{args.model}: {e.strerror or e}", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"{args.model}:1:1: (model): the model is nested too deeply", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - never a traceback for the user; the message says what happened
        print(
            f"{args.model}:1:1: (model): internal error while loading the model: {type(e).__name__}: {e}",
            file=sys.stderr,
        )
        return 2
    old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        res = model.simulate(t_end=args.t_end, output=args.output, progress=prog, overwrite=args.overwrite)
    except (ModelError, OutputPathError) as e:
        if prog:
            prog.close()
        msg = (
            f"{args.model}: {e}"
            if isinstance(e, ModelError) and not str(e).startswith(args.model)
            else str(e)
        )
        print(f"kanemb run: {msg}", file=sys.stderr)
        return 2
    except SimulationError as e:
        if prog:
            prog.close()
        print(f"kanemb run: simulation failed: {e}\n  results so far are in {args.output}", file=sys.stderr)
        if getattr(e, "result", None) is not None:
            e.result.close()
        return 1
    except KeyboardInterrupt as e:
        if prog:
            prog.close()
        how = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        print(f"kanemb run: {how}; results so far are in {args.output}", file=sys.stderr)
        return 143 if isinstance(e, Terminated) else 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
    if prog:
        prog.close()
    try:
        if not args.quiet:
            n = len(res.time)
            end = f" to t = {res.time[-1]:.3f} s" if n else ""
            print(f"wrote {args.output}: {n} samples{end}, {len(res.events)} event(s)")
    finally:
        res.close()
    return 0


def _print_model_error(e) -> None:
    errs = getattr(e, "errors", None) or [str(e)]
    for msg in errs:
        print(str(msg), file=sys.stderr)


def cmd_check(args) -> int:
    from kanemb.modelfile.cli import check_main

    return check_main(args.model, args.set)


def _check_results_files(cmd: str, paths) -> bool:
    """One line per unreadable results file (missing, empty, not HDF5, truncated, no samples)."""
    from kanemb.results.reader import ResultsFileError, check_results

    ok = True
    for p in paths:
        try:
            check_results(p)
        except ResultsFileError as e:
            print(f"kanemb {cmd}: {e}", file=sys.stderr)
            ok = False
    return ok


def cmd_info(args) -> int:
    from kanemb.results.summary import info_text

    if not _check_results_files("info", [args.results]):
        return 2
    try:
        print(info_text(args.results))
    except (OSError, KeyError, ValueError, RuntimeError, IndexError) as e:
        print(f"kanemb info: {args.results}: cannot read results: {e}", file=sys.stderr)
        return 2
    return 0


def cmd_plot(args) -> int:
    from kanemb.results.plot import plot_channels

    files = [a for a in args.results if a.endswith((".h5", ".hdf5"))]
    specs = [a for a in args.results if a not in files]
    if not files or not specs:
        print("kanemb plot: give one or more .h5 files and one or more channel specs", file=sys.stderr)
        return 2
    if not _check_results_files("plot", files):
        return 2
    try:
        plot_channels(files if len(files) > 1 else files[0], specs, args.output)
    except (LookupError, OSError, ValueError) as e:
        print(f"kanemb plot: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.output}")
    return 0


def cmd_schema(args) -> int:
    if args.install:
        from kanemb.modelfile.schema import install_main

        return install_main(args.folder, args.pattern)
    from kanemb.modelfile.cli import schema_main

    return schema_main()


def cmd_canopies(args) -> int:
    from kanemb.parachute.cli import canopies_main

    return canopies_main(args.types, args.estimates)


def cmd_new(args) -> int:
    from kanemb.modelfile.starter import new_main

    return new_main(args)


def cmd_view(args) -> int:
    from kanemb.viewer.app import main_view

    # damaged results files are refused here, with one line each, before the viewer starts (model
    # files, for --watch, are the viewer's to judge)
    results = [p for p in args.paths if not str(p).endswith((".yaml", ".yml"))]
    if not getattr(args, "watch", False) and not _check_results_files("view", results):
        return 2
    return main_view(args)


def cmd_trim(args) -> int:
    from kanemb.analysis.cli import trim_main

    return trim_main(args)


def cmd_linearize(args) -> int:
    from kanemb.analysis.cli import linearize_main

    return linearize_main(args)


def cmd_sweep(args) -> int:
    from kanemb.study.cli import sweep_main

    return sweep_main(args)


def cmd_report(args) -> int:
    from kanemb.fit.writer import is_fit_file

    if is_fit_file(args.results):
        from kanemb.fit.cli import report_main as fit_report_main

        return fit_report_main(args)
    from kanemb.study.cli import report_main

    return report_main(args)


def cmd_fit(args) -> int:
    from kanemb.fit.cli import fit_main

    return fit_main(args)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    first = next((a for a in argv if not a.startswith("-")), None)
    args = _parser(first if first in EXAMPLES else None).parse_args(argv)
    handler = globals()[f"cmd_{args.command}"]
    return handler(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

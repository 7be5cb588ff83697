"""`pa10 fidelity RESULTS`: a campaign's results against the real arm's Appendix E (issue 12).

    pa10 fidelity results/results.csv                       # summary on stdout
    pa10 fidelity results/ --out fid/ --plot fid/fidelity.png --split heldout
    pa10 fidelity results/ --model-eval me_7.1.csv --model-eval me_7.5.csv   # + Tables 7.x (torque)

Wiring: the `pa10` command's verb table (pa10_bringup.cli.VERBS) names this module; ``register(parser)``.
Exit status 0, or 2 with one line on stderr for a bad input (never a traceback).
"""
from __future__ import annotations

import argparse
import sys


def _fidelity(args: argparse.Namespace) -> int:
    from .compare import compare
    from .errors import FidelityError
    from .report import to_markdown, write_report
    from .results import read_results
    from .torque import compare_torque, read_model_evals, torque_markdown

    try:
        report = compare(read_results(args.results), exclude=tuple(args.exclude.split(",")) if args.exclude else ())
        torque = torque_markdown(compare_torque(read_model_evals(args.model_eval))) if args.model_eval else ""
        text = to_markdown(report, args.split) + ("\n" + torque if torque else "")
        written = write_report(report, args.out, args.split) if args.out else []
        if args.out and torque:
            from pathlib import Path

            path = Path(args.out) / "torque.md"
            path.write_text(torque, encoding="utf-8")
            written.append(path)
        if args.plot:
            from .plot import plot_fidelity

            written.append(plot_fidelity(report, args.plot, args.split))
    except FidelityError as error:
        print(f"pa10 fidelity: {error}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as error:  # writing the outputs: a bad --plot format, a read-only --out
        print(f"pa10 fidelity: {args.out if isinstance(error, OSError) and args.out else args.plot}: {error}",
              file=sys.stderr)
        return 2
    if written:
        m = report.summary(args.split).figures
        mf = "n/a" if m.median_factor is None else f"{m.median_factor:.2f}"
        print(f"fidelity ({args.split}): {m.cells} cells, {m.missing} missing, median factor {mf}; "
              f"wrote {', '.join(str(p) for p in written)}")
    else:
        sys.stdout.write(text)
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of `pa10 fidelity` to its parser (the `pa10` command's verb table)."""
    parser.add_argument("results", help="results.csv of `pa10 campaign` (or its directory)")
    parser.add_argument("--out", help="directory for fidelity.md and the CSV tables (default: print the summary)")
    parser.add_argument("--plot", help="image file: simulated vs measured, log-log, one colour per family")
    parser.add_argument("--split", choices=("train", "heldout", "all"), default="all",
                        help="training tables E.1-E.6, held-out E.7-E.14, or all (both reported separately)")
    parser.add_argument("--model-eval", action="append", default=[], metavar="CSV",
                        help="a model_eval.csv of `pa10 model-eval --format csv` (repeatable): its cells against "
                             "Tables 7.x (torque), train and held-out apart")
    parser.add_argument("--exclude", default="PA10_vel",
                        help="comma-separated controllers left out (default PA10_vel; '' for none)")
    parser.set_defaults(func=_fidelity)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (`python -m pa10_fidelity.cli`) until the `pa10` command wires it in."""
    parser = argparse.ArgumentParser(prog="pa10 fidelity")
    register(parser)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())

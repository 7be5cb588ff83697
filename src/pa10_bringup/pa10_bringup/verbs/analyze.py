"""`pa10 analyze BAG... [--format md|csv|json] [--plots DIR] [--output FILE]` (issue 5 section 1).

Every bag is analysed on its own: a bad bag (missing topic, truncated or corrupt, no
configuration, non-monotonic stamps) is reported on stderr with its name and problem, the other
bags are still analysed, and the exit status is 1.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

FORMATS = ("csv", "json", "md")  # pa10_analysis.tables.rows_to_<format>


def register(parser: argparse.ArgumentParser) -> None:
    parser.description, parser.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    parser.add_argument("bags", nargs="+", metavar="BAG", help="rosbag2 bag directories")
    parser.add_argument("--format", choices=sorted(FORMATS), default="md",
                        help="md: Appendix E/F tables; csv: controller,platform,arm,joint,wmise,"
                             "wmcnr; json: every row with diagnostics (default md)")
    parser.add_argument("--plots", metavar="DIR", type=Path,
                        help="write PNG plots (TVA, tracking error, gravity, bar charts) here")
    parser.add_argument("--output", metavar="FILE", type=Path, help="write the table here, not stdout")
    parser.set_defaults(func=run_analyze)


def _fail(message: str) -> int:
    print(f"pa10 analyze: error: {message}", file=sys.stderr)
    return 1


def run_analyze(args) -> int:
    from pa10_analysis import tables
    from pa10_metrics.run import completeness, flagged

    from .arguments import writable_directory, writable_file

    problem = (writable_file(args.output, "--output") if args.output else None) or (
        writable_directory(args.plots, "--plots") if args.plots else None)
    if problem:
        return _fail(problem)
    formats = {"md": tables.rows_to_markdown, "csv": tables.rows_to_csv, "json": tables.rows_to_json}
    outcomes = tables.analyze_bags(args.bags, sensors=args.plots is not None)
    rows = [row for outcome in outcomes for row in outcome.rows]
    for outcome in outcomes:
        if outcome.error:
            print(f"pa10 analyze: error: {outcome.error}", file=sys.stderr)
        elif flagged(outcome.rows):
            print(f"pa10 analyze: warning: {outcome.path}: {completeness(outcome.rows)}", file=sys.stderr)
    if rows:
        text = formats[args.format](rows)
        if args.output:
            try:
                args.output.write_text(text)
            except OSError as error:
                return _fail(f"--output {args.output}: {error.strerror or error}")
        else:
            sys.stdout.write(text)
        if args.plots:
            from pa10_analysis.plots import plot_all  # matplotlib only when plots are asked for

            try:
                written = plot_all([o.run for o in outcomes if o.run is not None], rows, args.plots)
            except OSError as error:
                return _fail(f"--plots {args.plots}: {error.strerror or error}")
            print(f"pa10 analyze: {len(written)} plots in {args.plots}", file=sys.stderr)
    failed = sum(1 for o in outcomes if o.error)
    if failed and len(outcomes) > 1:  # one bag: its error line says it all
        print(f"pa10 analyze: {failed} of {len(outcomes)} bags could not be analysed",
              file=sys.stderr)
    return 1 if failed else 0

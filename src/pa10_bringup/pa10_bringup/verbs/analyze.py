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


def run_analyze(args) -> int:
    from pa10_analysis import tables

    formats = {"md": tables.rows_to_markdown, "csv": tables.rows_to_csv, "json": tables.rows_to_json}
    outcomes = tables.analyze_bags(args.bags, sensors=args.plots is not None)
    rows = [row for outcome in outcomes for row in outcome.rows]
    for outcome in outcomes:
        if outcome.error:
            print(f"pa10 analyze: error: {outcome.error}", file=sys.stderr)
    if rows:
        text = formats[args.format](rows)
        if args.output:
            args.output.write_text(text)
        else:
            sys.stdout.write(text)
        if args.plots:
            from pa10_analysis.plots import plot_all  # matplotlib only when plots are asked for

            written = plot_all([o.run for o in outcomes if o.run is not None], rows, args.plots)
            print(f"pa10 analyze: {len(written)} plots in {args.plots}", file=sys.stderr)
    failed = sum(1 for o in outcomes if o.error)
    if failed:
        print(f"pa10 analyze: {failed} of {len(outcomes)} bags could not be analysed",
              file=sys.stderr)
    return 1 if failed else 0

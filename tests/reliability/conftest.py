"""The reliability suite (issue 14): fault injection and fuzzing, bounded in time, loopback only.

Each test module feeds bad input to the project (random and invalid command lines over every
verb, corrupt bags, bad parameter files to every node) and judges each case with
tests/reliability/harness.py; the counts (cases tried, refused, survived) are printed at the end
of the session and written to $PA10_RELIABILITY_SUMMARY when that is set.
"""
from __future__ import annotations

import json
import os

import pytest

from . import harness


def summary() -> dict[str, int]:
    counts = harness.COUNTS
    tried = counts["REFUSED"] + counts["SURVIVED"] + counts["FAILED"]
    return {"tried": tried, "refused": counts["REFUSED"], "survived": counts["SURVIVED"],
            "failed": counts["FAILED"]}


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    if not harness.COUNTS:
        return
    totals = summary()
    terminalreporter.section("reliability")
    terminalreporter.write_line(
        f"reliability: {totals['tried']} cases tried, {totals['refused']} refused (one line, exit != 0), "
        f"{totals['survived']} survived (a right or flagged result), {totals['failed']} failed")
    categories = sorted({key.split("|")[0] for key in harness.COUNTS if "|" in key})
    for category in categories:
        parts = [f"{verdict.lower()} {harness.COUNTS[f'{category}|{verdict}']}"
                 for verdict in ("REFUSED", "SURVIVED", "FAILED") if harness.COUNTS[f"{category}|{verdict}"]]
        terminalreporter.write_line(f"  {category}: " + ", ".join(parts))
    for failure in harness.FAILURES[:20]:
        terminalreporter.write_line("  FAILED " + failure.splitlines()[0])
    target = os.environ.get("PA10_RELIABILITY_SUMMARY")
    if target:
        with open(target, "w") as stream:
            json.dump({"totals": totals, "counts": dict(harness.COUNTS)}, stream, indent=1)

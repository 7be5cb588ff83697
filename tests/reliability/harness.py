"""The reliability suite's harness: run a `pa10` command in this process, judge its outcome, count.

Every case ends in one of three ways: REFUSED (exit status != 0, exactly one line on stderr
naming the problem, no traceback), SURVIVED (exit status 0 and a result the case accepts, e.g. a
corrupt bag whose damage the analysis flags, or that recovers every message), or FAILED (a
traceback, a multi-line refusal, a silently wrong number, a deletion). The suite asserts that
nothing FAILED and prints the counts (tests/reliability/conftest.py).
"""
from __future__ import annotations

import contextlib
import io
import signal
import sys
from collections import Counter
from dataclasses import dataclass

from pa10_bringup.cli import main

COUNTS: Counter[str] = Counter()
FAILURES: list[str] = []


@dataclass
class Outcome:
    args: list[str]
    status: int
    out: str
    err: str

    @property
    def traceback(self) -> bool:
        return "Traceback" in self.out + self.err

    @property
    def error_lines(self) -> list[str]:
        return [line for line in self.err.splitlines() if line.strip()]


class CaseTimeout(Exception):
    """A case ran longer than its bound (a hang is a failure, as a traceback is)."""


def _alarm(signum: int, frame: object) -> None:
    raise CaseTimeout("the case did not finish within its time bound")


def run(args: list[str], timeout_s: float = 30.0) -> Outcome:
    """`pa10 ARGS` in this process: exit status, stdout, stderr (an escaping exception becomes a
    traceback in stderr, as the console script would print it; so does a case that outlives
    `timeout_s`)."""
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(list(args))
        except SystemExit as exit_:
            code = exit_.code
            status = code if isinstance(code, int) else (0 if code is None else 1)
            if isinstance(code, str):
                print(code, file=sys.stderr)
        except BaseException:  # the suite records it as a traceback
            import traceback

            traceback.print_exc(file=err)
            status = 1
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    return Outcome(list(args), int(status or 0), out.getvalue(), err.getvalue())


def judge(category: str, outcome: Outcome, *, may_succeed: bool = False, check_success=None) -> str:
    """REFUSED, SURVIVED or FAILED (recorded under `category`); see the module docstring.

    may_succeed: exit 0 is acceptable when `check_success(outcome)` (default: always) says so."""
    verdict = "FAILED"
    if outcome.traceback:
        why = "traceback"
    elif outcome.status != 0:
        lines = [line for line in outcome.error_lines if not line.startswith("pa10 analyze: warning:")]
        if len(lines) == 1:
            verdict, why = "REFUSED", ""
        else:
            why = f"{len(lines)} error lines"
    elif may_succeed and (check_success is None or check_success(outcome)):
        verdict, why = "SURVIVED", ""
    else:
        why = "exit 0 for bad input" if not may_succeed else "exit 0 with a wrong or unflagged result"
    COUNTS[f"{category}|{verdict}"] += 1
    COUNTS[verdict] += 1
    if verdict == "FAILED":
        FAILURES.append(f"[{category}] pa10 {' '.join(outcome.args)}: {why}\n{outcome.err[-2000:]}")
    return verdict

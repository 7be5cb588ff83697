"""Shared helpers of the benchmarks: robust per-call timing and Markdown tables."""
from __future__ import annotations

import platform
import time
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def per_call_us(fn, *, repeat: int = 7, min_time: float = 0.05) -> float:
    """Best-of-``repeat`` mean time of one call, microseconds (min over repeats resists machine noise)."""
    number = 1
    while True:
        start = time.perf_counter()
        for _ in range(number):
            fn()
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            break
        number *= 2
    best = elapsed / number
    for _ in range(repeat - 1):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - start) / number)
    return best * 1e6


def write_table(name: str, title: str, header: list[str], rows: list[list], notes: str = "") -> Path:
    RESULTS.mkdir(exist_ok=True)
    machine = platform.processor() or platform.machine()
    lines = [f"# {title}", "", f"Machine: {machine}, Python {platform.python_version()}, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}", ""]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for row in rows:
        lines.append("| " + " | ".join(str(cell) for cell in row) + " |")
    if notes:
        lines += ["", notes]
    path = RESULTS / f"{name}.md"
    path.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return path

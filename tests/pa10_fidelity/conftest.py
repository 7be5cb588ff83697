"""Fixtures of the pa10_fidelity tests: synthetic campaign results built from the real arm's own
numbers (known answers)."""
from __future__ import annotations

from collections.abc import Callable

import pytest

from pa10_fidelity import Cell, load_real_arm

HEADER = "controller,platform,arm,joint,wmise,wmcnr"


def synthetic_csv(scale: Callable[[Cell], float | None] = lambda c: 2.0, *,
                  controllers: set[str] | None = None, tables: set[str] | None = None) -> str:
    """results.csv with sim = scale(cell) x real for every Appendix E cell (None: leave the cell out)."""
    lines = [HEADER]
    for cell in load_real_arm().cells():
        if controllers is not None and cell.row not in controllers:
            continue
        if tables is not None and cell.table not in tables:
            continue
        factor = scale(cell)
        if factor is not None:
            lines.append(f"{cell.row},{cell.platform},{cell.arm},{cell.joint},{factor * cell.value:.6e},1.0e-2")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="session")
def make_csv() -> Callable[..., str]:
    """synthetic_csv(scale, controllers=..., tables=...) -> results.csv text."""
    return synthetic_csv

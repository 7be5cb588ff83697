"""Simulated against measured angle WMISE, log-log, one colour per family (matplotlib Agg, lazy)."""
from __future__ import annotations

from pathlib import Path

from .compare import FAMILIES, FidelityReport


def plot_fidelity(report: FidelityReport, path: str | Path, split: str = "all") -> Path:
    """PNG (or any matplotlib format by suffix) of sim vs real per cell, with the 1x, 2x and 3x lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = report.cells_of(split)
    summary = report.summary(split)
    fig, ax = plt.subplots(figsize=(7.0, 6.5))
    colours = plt.get_cmap("tab10")
    values = [c.real for c in cells] + [c.sim for c in cells]
    lo, hi = (min(values) / 2.0, max(values) * 2.0) if values else (1e-7, 1e-2)
    for i, family in enumerate(FAMILIES):
        members = [c for c in cells if c.family == family]
        if members:
            ax.scatter([c.real for c in members], [c.sim for c in members], s=9, alpha=0.6,
                       color=colours(i % 10), label=f"{family} ({len(members)})")
    for factor, style, label in ((1.0, "-", "1x"), (2.0, "--", "2x"), (3.0, ":", "3x")):
        ax.plot([lo, hi], [lo * factor, hi * factor], "k" + style, lw=0.8, label=label)
        if factor != 1.0:
            ax.plot([lo, hi], [lo / factor, hi / factor], "k" + style, lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("real arm, angle WMISE (Appendix E)")
    ax.set_ylabel("simulated, angle WMISE")
    f = summary.figures
    mf = "n/a" if f.median_factor is None else f"{f.median_factor:.2f}"
    w2 = "n/a" if f.within_2x is None else f"{100 * f.within_2x:.0f} %"
    ax.set_title(f"{split}: {f.cells} cells, median factor {mf}, within 2x {w2}"
                 + (f", {f.missing} missing" if f.missing else ""), fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return out

"""The whole thesis matrix (Appendix E: 39 controllers x 7 platforms x 2 arms = 546 runs of 20 s)
as `pa10 campaign --controllers all --platforms all --arms all --duration 20 --jobs 2` runs it, timed
end to end (the target: < 10 min on this 2-core machine). Takes about 10 minutes; the quick
proxy is bench_lab.py's campaign sample. Baseline: the same matrix's runs priced at the
in-process cycle cost of one run measured in the same process (one core, no pool, no tape cache).
"""
import os
import time

from common import write_table

from pa10_lab.campaign import rows_of, run_campaign, thesis_matrix
from pa10_lab.lab import ExperimentConfig, run_in_process

DURATION_S = 20.0
TARGET_MIN = 10.0


def main():
    configs = thesis_matrix(DURATION_S, seed=0)
    probe = ExperimentConfig(controller="W-B_FULL_adap", arm="sine", platform="sin_r0p2", duration_s=DURATION_S)
    start = time.perf_counter()
    run_in_process(probe)
    one_run_s = time.perf_counter() - start
    cpu0 = os.times()
    start = time.perf_counter()
    outcomes = run_campaign(configs, jobs=2, progress=False)
    wall_s = time.perf_counter() - start
    cpu1 = os.times()
    cpu_s = (cpu1.user + cpu1.system + cpu1.children_user + cpu1.children_system
             - cpu0.user - cpu0.system - cpu0.children_user - cpu0.children_system)
    failed = [o.config.name for o in outcomes if o.error]
    cycles = len(configs) * (round(DURATION_S / 0.002) + 1)
    rows = [
        [f"thesis matrix, {len(configs)} runs x {DURATION_S:g} s, 2 processes", f"{wall_s / 60:.2f} min "
         f"({len(configs) * DURATION_S / wall_s:.1f} simulated s per s, {1e6 * cpu_s / cycles:.0f} us CPU per cycle)",
         "one run alone (W-B_FULL_adap, sin_r0p2) x 546 / 2 cores", f"{one_run_s * len(configs) / 2 / 60:.2f} min",
         f"< {TARGET_MIN:g} min", "yes" if wall_s / 60 < TARGET_MIN else "NO"],
        ["runs failed", f"{len(failed)} {failed[:3]}", "", "", "0", "yes" if not failed else "NO"],
        ["result rows", f"{len(rows_of(outcomes))}", "", "", f"{len(configs) * 6}", ""],
    ]
    write_table("campaign", "The thesis campaign, end to end",
                ["measure", "value", "baseline", "baseline value", "target", "met"], rows,
                "CPU per cycle = CPU time of the launcher and its workers / simulated cycles (analysis included).")


if __name__ == "__main__":
    main()

"""Campaigns: many in-process experiments across the cores, or across a Dask cluster.

``thesis_matrix()`` is Appendix E's matrix: every Table 8.1 controller plus PA10_vel, on zero and
the six platform motions, for the sine and ssine arm trajectories (39 x 7 x 2 = 546 runs).
``run_campaign(configs, jobs=J)`` runs them in a local process pool; ``cluster="tcp://host:8786"``
hands the same function to a Dask distributed scheduler instead. Either way each run is
``run_in_process`` (the library objects the graph's nodes wrap) followed by ``analyze_run``, so
the rows equal those of `pa10 analyze` on a graph bag of the same configuration and seed.

The platform side of a run (bridge, emulator, base sensors, arm-base motion) does not depend on the
controller or the arm trajectory: each worker process keeps the last ``TAPE_CACHE_SIZE`` platform
tapes (``lab.platform_side``) and runs every configuration of the same (platform, duration, seed)
on one, and the campaign hands the configurations out grouped by platform motion. Same numbers
bit for bit (tests/pa10_lab/test_lab_tape.py).
"""
from __future__ import annotations

import functools
import os
from collections import OrderedDict
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pa10_metrics.run import ResultRow, analyze_run, write_run_bag

from .lab import ExperimentConfig, ExperimentError, PlatformTape, platform_side, run_in_process, tape_key

# Appendix E: the platform motions of the study (zero and six disturbances) and the arm trajectories.
THESIS_PLATFORMS = ("zero", "sin_r2p0", "sin_r0p2", "sin_r1p2_pi2", "sin2_s20", "sin2_s20_2", "sea_all_2")
THESIS_ARMS = ("sine", "ssine")


def thesis_controllers() -> tuple[str, ...]:
    """Table 8.1's 38 controllers plus the native velocity mode PA10_vel (Appendix E's rows)."""
    from pa10_controllers import controller_names

    return tuple(name for name in controller_names() if name != "grv_PD")


@dataclass(frozen=True)
class RunOutcome:
    config: ExperimentConfig
    rows: tuple[ResultRow, ...]
    error: str = ""


def thesis_matrix(duration_s: float = 20.0, seed: int = 0) -> list[ExperimentConfig]:
    return make_matrix(thesis_controllers(), THESIS_PLATFORMS, THESIS_ARMS, duration_s, seed)


def make_matrix(controllers: Iterable[str], platforms: Iterable[str], arms: Iterable[str], duration_s: float,
                seed: int, **common: Any) -> list[ExperimentConfig]:
    """Every combination; a bad name in any list is refused up front, listing the valid ones."""
    return [ExperimentConfig(controller=c, platform=p, arm=a, duration_s=duration_s, seed=seed, **common)
            for c in controllers for p in platforms for a in arms]


@functools.lru_cache(maxsize=1)
def _worker_model() -> Any:  # a PA10Model (pa10_dynamics imported in the worker)
    # one model per worker process: building it reads the data files
    from pa10_dynamics import PA10Model

    return PA10Model()


# Platform tapes a worker keeps: the thesis matrix has 7 platform motions (one seed, one duration).
# One 20 s tape holds 10^4 cycles of base motion and IMU reading: ~10 MB, ~25 MB once the plant's
# midpoint motions are memoised in it (measured with tracemalloc), so ~200 MB per worker at most.
TAPE_CACHE_SIZE = 8
_TAPES: OrderedDict[tuple[str, float, int, float], PlatformTape] = OrderedDict()


def worker_tape(config: ExperimentConfig, offset_x: float) -> PlatformTape:
    """The platform tape of ``config`` from this process' bounded cache (least recently used
    evicted), computed on a miss."""
    key = tape_key(config, offset_x)
    tape = _TAPES.get(key)
    if tape is None:
        tape = _TAPES[key] = platform_side(config, offset_x)
        while len(_TAPES) > TAPE_CACHE_SIZE:
            _TAPES.popitem(last=False)
    else:
        _TAPES.move_to_end(key)
    return tape


def run_one(config: ExperimentConfig, bag_dir: str | None = None) -> RunOutcome:
    """One run and its result rows; an exception becomes an error string (the campaign goes on)."""
    try:
        model = _worker_model()
        run = run_in_process(config, model, worker_tape(config, model.params.offset_x))
        if bag_dir is not None:
            write_run_bag(Path(bag_dir) / config.name, run, overwrite=True)
        return RunOutcome(config, tuple(analyze_run(run)))
    except Exception as error:
        return RunOutcome(config, (), f"{type(error).__name__}: {error}")


def run_campaign(configs: list[ExperimentConfig], *, jobs: int | None = None, cluster: str | None = None,
                 bag_dir: str | None = None, progress: bool = True,
                 cluster_timeout_s: float = 20.0) -> list[RunOutcome]:
    """Run every configuration; outcomes come back in the order of `configs`."""
    if not configs:
        return []
    jobs = jobs or os.cpu_count() or 1
    bar = _progress(len(configs), progress)
    outcomes: dict[int, RunOutcome] = {}
    # Handed out grouped by platform motion (stable: the given order within a group), so that a
    # worker's bounded tape cache hits however many platforms and seeds the campaign has.
    order = sorted(range(len(configs)), key=lambda i: (configs[i].platform, configs[i].seed,
                                                       float(configs[i].duration_s)))
    try:
        if cluster:
            grouped = [configs[i] for i in order]
            for index, outcome in _run_on_dask(grouped, cluster, bag_dir, cluster_timeout_s):
                outcomes[order[index]] = outcome
                bar.update(1)
        elif jobs == 1:
            for index in order:
                outcomes[index] = run_one(configs[index], bag_dir)
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = {pool.submit(run_one, configs[i], bag_dir): i for i in order}
                for future in as_completed(futures):
                    outcomes[futures[future]] = future.result()
                    bar.update(1)
    finally:
        bar.close()
    return [outcomes[i] for i in range(len(configs))]


def _run_on_dask(configs: list[ExperimentConfig], address: str, bag_dir: str | None,
                 timeout_s: float) -> Iterator[tuple[int, RunOutcome]]:
    """The same run_one on a Dask distributed scheduler (no home-made job distribution)."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as error:  # pragma: no cover - distributed is in requirements.txt
        raise ExperimentError("--cluster needs the 'distributed' package") from error
    try:
        client = Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as error:
        raise ExperimentError(f"--cluster {address}: cannot reach the Dask scheduler: {error}") from error
    try:
        futures = client.map(run_one, configs, bag_dir=bag_dir, pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        for future in dask_completed(futures):
            yield index[future.key], future.result()
    finally:
        client.close()


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, enabled: bool) -> Any:  # a tqdm bar or _NoBar
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="campaign", dynamic_ncols=True)


def rows_of(outcomes: Iterable[RunOutcome]) -> list[ResultRow]:
    return [row for outcome in outcomes for row in outcome.rows]

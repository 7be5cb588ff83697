"""Campaigns: many in-process experiments across the cores, or across a Dask cluster.

``thesis_matrix()`` is Appendix E's matrix: every Table 8.1 controller plus PA10_vel, on zero and
the six platform motions, for the sine and ssine arm trajectories (39 x 7 x 2 = 546 runs).
``run_campaign(configs, jobs=J)`` runs them in a local process pool; ``cluster="tcp://host:8786"``
hands the same work to a Dask distributed scheduler instead.

By default the configurations go out in batches (``make_batches``: grouped by duration and
platform motion so that a batch shares its tapes, at most ``batch_size`` runs and within
``memory_limit_bytes``, as many batches as it takes to keep every process busy), each run by
``pa10_lab.batch.iter_batch`` (N runs per cycle, each run's numbers those of ``run_in_process``)
and analysed as it finishes. ``per_run=True`` is the path of before: each run alone,
``run_in_process`` (the library objects the graph's nodes wrap, the node-equal path). Either way
each run is followed by ``analyze_run``, so the rows equal those of `pa10 analyze` on a graph bag
of the same configuration and seed. A run that fails (a non-finite state, an error) is an outcome
with its error; the others go on.

The platform side of a run (bridge, emulator, base sensors, arm-base motion) does not depend on the
controller or the arm trajectory: each worker process keeps the last ``TAPE_CACHE_SIZE`` platform
tapes (``lab.platform_side``) and runs every configuration of the same (platform, duration, seed)
on one, and the campaign hands the configurations out grouped by platform motion. Same numbers
bit for bit (tests/pa10_lab/test_lab_tape.py).
"""
from __future__ import annotations

import functools
import math
import os
from collections import OrderedDict
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pa10_metrics.run import ResultRow, RunData, analyze_run, write_run_bag

from .batch import DEFAULT_MEMORY_LIMIT_BYTES, BatchFailure, batch_bytes, engine_named, iter_batch, nonfinite_state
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


def _outcome(config: ExperimentConfig, run: RunData, bag_dir: str | None) -> RunOutcome:
    """A finished run's outcome: its bag (``bag_dir``), its rows; a non-finite state fails it."""
    reason = nonfinite_state(run.position, run.velocity, run.applied_torque)
    if reason is not None:
        return RunOutcome(config, (), reason)
    if bag_dir is not None:
        write_run_bag(Path(bag_dir) / config.name, run, overwrite=True)
    return RunOutcome(config, tuple(analyze_run(run)))


def run_one(config: ExperimentConfig, bag_dir: str | None = None) -> RunOutcome:
    """One run alone (``run_in_process``) and its result rows; an exception becomes an error
    string (the campaign goes on)."""
    try:
        model = _worker_model()
        return _outcome(config, run_in_process(config, model, worker_tape(config, model.params.offset_x)), bag_dir)
    except Exception as error:
        return RunOutcome(config, (), f"{type(error).__name__}: {error}")


def run_batch_outcomes(configs: list[ExperimentConfig], bag_dir: str | None = None,
                       memory_limit_bytes: int = DEFAULT_MEMORY_LIMIT_BYTES,
                       engine: str | None = None) -> list[RunOutcome]:
    """One batch (``iter_batch`` on this process' model and tape cache, on the engine named
    ``engine``, default pa10_lab.batch.DEFAULT_ENGINE), each run analysed (and its bag written) as
    it finishes; outcomes in the order of ``configs``."""
    model = _worker_model()
    outcomes: dict[int, RunOutcome] = {}
    try:
        tapes = [worker_tape(config, model.params.offset_x) for config in configs]
        for index, result in iter_batch(configs, model, tapes, engine=engine_named(engine),
                                        memory_limit_bytes=memory_limit_bytes):
            config = configs[index]
            if isinstance(result, BatchFailure):
                outcomes[index] = RunOutcome(config, (), result.reason)
                continue
            try:
                outcomes[index] = _outcome(config, result, bag_dir)
            except Exception as error:
                outcomes[index] = RunOutcome(config, (), f"{type(error).__name__}: {error}")
    except Exception as error:   # the batch itself (memory, a tape): every run not done has its error
        for index, config in enumerate(configs):
            outcomes.setdefault(index, RunOutcome(config, (), f"{type(error).__name__}: {error}"))
    return [outcomes[i] for i in range(len(configs))]


# Runs per batch unless told: per-cycle costs shared by the batch are spread over this many runs;
# one platform motion of the thesis matrix is 78 runs.
DEFAULT_BATCH_SIZE = 300


def make_batches(configs: list[ExperimentConfig], batch_size: int = DEFAULT_BATCH_SIZE, jobs: int = 1,
                 memory_limit_bytes: int = DEFAULT_MEMORY_LIMIT_BYTES) -> list[list[int]]:
    """Indices of ``configs`` in batches: grouped by duration (a batch's recording is as long as
    its longest run), ordered by platform motion and seed within a group (a batch shares its
    tapes; the given order otherwise), each of at most ``batch_size`` runs and within
    ``memory_limit_bytes``, and per group a multiple of ``jobs`` batches where it has that many
    runs (no process idles while another finishes a last batch), the sizes balanced."""
    if batch_size < 1 or jobs < 1:
        raise ExperimentError(f"batch_size and jobs must be >= 1, got {batch_size}, {jobs}")
    groups: dict[float, list[int]] = {}
    for i in sorted(range(len(configs)), key=lambda i: (float(configs[i].duration_s), configs[i].platform,
                                                        configs[i].seed)):
        groups.setdefault(float(configs[i].duration_s), []).append(i)
    batches: list[list[int]] = []
    for members in groups.values():
        per_run = batch_bytes([configs[members[0]]])
        fit = max(1, memory_limit_bytes // per_run)
        if per_run > memory_limit_bytes:
            raise ExperimentError(f"one run of {configs[members[0]].duration_s:g} s needs about "
                                  f"{per_run / 2**20:.0f} MiB, over the batch memory limit of "
                                  f"{memory_limit_bytes / 2**20:.0f} MiB")
        count = math.ceil(len(members) / min(batch_size, fit))
        if len(members) >= jobs:
            count = min(len(members), math.ceil(count / jobs) * jobs)
        size, extra = divmod(len(members), count)
        start = 0
        for b in range(count):
            stop = start + size + (1 if b < extra else 0)
            batches.append(members[start:stop])
            start = stop
    return batches


def run_campaign(configs: list[ExperimentConfig], *, jobs: int | None = None, cluster: str | None = None,
                 bag_dir: str | None = None, progress: bool = True, cluster_timeout_s: float = 20.0,
                 per_run: bool = False, batch_size: int = DEFAULT_BATCH_SIZE,
                 memory_limit_bytes: int = DEFAULT_MEMORY_LIMIT_BYTES, engine: str | None = None) -> list[RunOutcome]:
    """Run every configuration, in batches (default; ``engine``: the name of a
    pa10_lab.batch.ENGINES engine, default its DEFAULT_ENGINE) or each alone (``per_run``);
    outcomes come back in the order of `configs`. ExperimentError up front for a run over the
    memory limit or an unknown engine."""
    if not configs:
        return []
    engine_named(engine)
    jobs = jobs or os.cpu_count() or 1
    if per_run:
        # Handed out grouped by platform motion (stable: the given order within a group), so that a
        # worker's bounded tape cache hits however many platforms and seeds the campaign has.
        order = sorted(range(len(configs)), key=lambda i: (configs[i].platform, configs[i].seed,
                                                           float(configs[i].duration_s)))
        batches = [[i] for i in order]
    else:
        batches = make_batches(configs, batch_size, jobs, memory_limit_bytes)
    bar = _progress(len(configs), progress)
    outcomes: dict[int, RunOutcome] = {}

    def task(batch: list[int]) -> tuple[Any, tuple[Any, ...]]:
        if per_run:
            return run_one, (configs[batch[0]], bag_dir)
        return run_batch_outcomes, ([configs[i] for i in batch], bag_dir, memory_limit_bytes, engine)

    def done(batch: list[int], result: RunOutcome | list[RunOutcome]) -> None:
        for index, outcome in zip(batch, result if isinstance(result, list) else [result]):
            outcomes[index] = outcome
        bar.update(len(batch))

    try:
        if cluster:
            for number, result in _run_on_dask([task(batch) for batch in batches], cluster, cluster_timeout_s):
                done(batches[number], result)
        elif jobs == 1:
            for batch in batches:
                function, args = task(batch)
                done(batch, function(*args))
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = {}
                for number, batch in enumerate(batches):
                    function, args = task(batch)
                    futures[pool.submit(function, *args)] = number
                for future in as_completed(futures):
                    done(batches[futures[future]], future.result())
    finally:
        bar.close()
    return [outcomes[i] for i in range(len(configs))]


def _run_on_dask(tasks: list[tuple[Any, tuple[Any, ...]]], address: str,
                 timeout_s: float) -> Iterator[tuple[int, Any]]:
    """The same tasks (function, arguments) on a Dask distributed scheduler (no home-made job
    distribution); yields (task number, result) as they finish."""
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
        futures = [client.submit(function, *args, pure=False) for function, args in tasks]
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

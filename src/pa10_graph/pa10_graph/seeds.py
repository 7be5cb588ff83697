"""The valid seeds, defined once.

Every node's ``seed`` parameter accepts [SEED_MIN, SEED_MAX] (numpy ``default_rng`` takes any
non-negative integer; the bound is the int32 range that DDS tools and the thesis' tooling handle).
An experiment's seed s seeds the plant (s) and the platform (s), and the base sensors get
s + SENSOR_SEED_OFFSET, so an EXPERIMENT seed is valid in [SEED_MIN, EXPERIMENT_SEED_MAX]:
``--seed 2147483647`` is refused by the command line, never inside a node.
"""
from __future__ import annotations

from .errors import GraphError

SEED_MIN = 0
SEED_MAX = 2**31 - 1
SENSOR_SEED_OFFSET = 1
EXPERIMENT_SEED_MAX = SEED_MAX - SENSOR_SEED_OFFSET


def check_experiment_seed(seed: object) -> int:
    """The seed of an experiment, checked; GraphError naming the valid range otherwise."""
    if not isinstance(seed, int) or isinstance(seed, bool) or not SEED_MIN <= seed <= EXPERIMENT_SEED_MAX:
        raise GraphError(f"seed must be an integer in [{SEED_MIN}, {EXPERIMENT_SEED_MAX}], got {seed!r}")
    return seed


def sensor_seed(seed: int) -> int:
    """The base sensors' seed of an experiment seed."""
    return check_experiment_seed(seed) + SENSOR_SEED_OFFSET

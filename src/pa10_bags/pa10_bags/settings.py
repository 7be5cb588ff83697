"""The package data file (`data/bags_metrics.yaml`): the one source of every number used here."""
from __future__ import annotations

import functools
from importlib import resources

import yaml


@functools.cache
def load_settings() -> dict:
    """The parsed `data/bags_metrics.yaml` (sections `metrics`, `bags`, `recorder`)."""
    text = resources.files("pa10_experiments").joinpath("data/bags_metrics.yaml").read_text()
    return yaml.safe_load(text)

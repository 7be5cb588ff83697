"""The package data file (`data/bags.yaml`): the one source of every number used here."""
from __future__ import annotations

import functools
from importlib import resources

import yaml


@functools.cache
def load_settings() -> dict:
    """The parsed `data/bags.yaml` (sections `bags`, `recorder`)."""
    text = resources.files("pa10_bags").joinpath("data/bags.yaml").read_text()
    return yaml.safe_load(text)

"""The package data file (`data/bags.yaml`): the one source of every number used here."""
from __future__ import annotations

import functools
from importlib import resources
from typing import Any

import yaml


@functools.cache
def load_settings() -> dict[str, Any]:
    """The parsed `data/bags.yaml` (sections `bags`, `recorder`)."""
    text = resources.files("pa10_bags").joinpath("data/bags.yaml").read_text()
    settings: dict[str, Any] = yaml.safe_load(text)
    return settings

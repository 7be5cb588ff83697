"""The package data file (`data/bags.yaml`): the one source of every number used here."""
from __future__ import annotations

import functools
from importlib import resources
from typing import Any

import yaml

# libyaml's safe loader where PyYAML has it (as pa10_graph.YAML_LOADER, which this module does
# not import: the graph watch and the nodes' ready files need only it and .files, and pa10_graph
# loads numpy): the same documents, ~10x faster to read
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@functools.cache
def load_settings() -> dict[str, Any]:
    """The parsed `data/bags.yaml` (sections `bags`, `recorder`)."""
    text = resources.files("pa10_bags").joinpath("data/bags.yaml").read_text()
    settings: dict[str, Any] = yaml.load(text, Loader=YAML_LOADER)
    return settings

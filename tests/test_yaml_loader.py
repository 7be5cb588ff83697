"""The data files are read with libyaml's safe loader where PyYAML has it (``YAML_LOADER`` of the
modules that read them: ~10x faster than PyYAML's Python loader, which cost every node process
0.1-1 s at start-up): it must read every YAML file of the repository exactly as the Python loader
does, and refuse what it refuses."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from pa10_bags.reader import YAML_LOADER

pytestmark = pytest.mark.parallel

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(p for p in (ROOT / "src").rglob("*.yaml") if "egg-info" not in str(p))


def test_the_fast_loader_is_libyamls_here() -> None:
    from pa10_dynamics.parameters import YAML_LOADER as DYNAMICS_LOADER
    from pa10_graph import YAML_LOADER as GRAPH_LOADER

    assert yaml.__with_libyaml__ and YAML_LOADER is yaml.CSafeLoader
    assert DYNAMICS_LOADER is GRAPH_LOADER is yaml.CSafeLoader


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_data_file_reads_the_same_with_either_loader(path: Path) -> None:
    text = path.read_text()
    assert yaml.load(text, Loader=YAML_LOADER) == yaml.load(text, Loader=yaml.SafeLoader)


@pytest.mark.parametrize("text", ["a: [1, 2", "a: b: c", "- a\nb: 1", "!!python/object:os.system {}"])
def test_what_the_python_loader_refuses_the_fast_one_refuses(text: str) -> None:
    with pytest.raises(yaml.YAMLError):
        yaml.load(text, Loader=yaml.SafeLoader)
    with pytest.raises(yaml.YAMLError):
        yaml.load(text, Loader=YAML_LOADER)

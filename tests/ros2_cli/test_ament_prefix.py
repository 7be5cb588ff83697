"""mk/ament_prefix.py: packages from package.xml, executables from the installed entry points,
symlinks for package.xml and launch files, its own stale entries removed and nothing else touched."""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def ament_prefix() -> ModuleType:
    spec = importlib.util.spec_from_file_location("ament_prefix", ROOT / "mk" / "ament_prefix.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["ament_prefix"] = module
    spec.loader.exec_module(module)
    return module


def _package(src: Path, name: str, launch: tuple[str, ...] = ()) -> None:
    (src / name).mkdir(parents=True)
    (src / name / "package.xml").write_text(f'<?xml version="1.0"?>\n<package format="3"><name>{name}</name></package>\n')
    for file in launch:
        (src / name / "launch").mkdir(exist_ok=True)
        (src / name / "launch" / file).write_text("# launch\n")


def test_prefix_of_installed_packages_with_stale_entries_removed(ament_prefix: ModuleType, tmp_path: Path) -> None:
    src, venv = tmp_path / "src", tmp_path / "venv"
    _package(src, "pa10_sim", launch=("arm.launch.py", "notes.txt"))
    _package(src, "not_installed_here")
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "pa10_sim_node").write_text("#!/bin/sh\n")
    index = venv / "share/ament_index/resource_index/packages"
    index.mkdir(parents=True)
    (index / "rclpy").write_text("")  # a wheel's own marker: never touched

    packages, missing = ament_prefix.discover(src)
    assert [p.name for p in packages] == ["pa10_sim"] and missing == ["not_installed_here"]
    assert packages[0].executables == ("pa10_sim_node",)  # from the installed distribution
    assert [p.name for p in packages[0].launch_files] == ["arm.launch.py"]

    written = ament_prefix.build_prefix(venv, packages)
    assert (index / "pa10_sim").is_file()
    assert (venv / "share/pa10_sim/package.xml").resolve() == (src / "pa10_sim/package.xml").resolve()
    assert (venv / "share/pa10_sim/launch/arm.launch.py").resolve() == (src / "pa10_sim/launch/arm.launch.py").resolve()
    exe = venv / "lib/pa10_sim/pa10_sim_node"
    assert exe.is_symlink() and os.readlink(exe) == "../../bin/pa10_sim_node"
    assert ament_prefix.build_prefix(venv, packages) == written  # idempotent

    removed = ament_prefix.remove_stale(venv, written, [])
    assert sorted(removed) == sorted(written)
    assert not (venv / "share/pa10_sim").exists() and not (venv / "lib/pa10_sim").exists()
    assert (index / "rclpy").exists()


def test_bad_package_xml_is_named(ament_prefix: ModuleType, tmp_path: Path) -> None:
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "package.xml").write_text("<package><name>x</name><!-- a -- b --></package>")
    with pytest.raises(SystemExit, match="not well-formed"):
        ament_prefix.package_name(tmp_path / "p" / "package.xml")

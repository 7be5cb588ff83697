"""Every package.xml declares what its package imports, with keys rosdep resolves (issue 13).

The imports of src/<pkg>/<pkg>/ (library and nodes) must each be an exec_depend; those of
tests/<pkg>/ an exec_depend or a test_depend. Keys are checked against the rosdep keys verified
in ros/rosdistro (commit 8468e88ccd52, 2026-08-22: rosdep/base.yaml, rosdep/python.yaml and the
packages of jazzy/distribution.yaml). A Python package with no key must be a pip requirement of
setup.py (or of requirements.txt, for an optional one) and named in a comment of the package.xml (and in docs/ROS2.md).
"""
from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# import name -> rosdep key (or NO_KEY)
NO_KEY = None
MODULE_KEYS: dict[str, str | None] = {
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "yaml": "python3-yaml",
    "scipy": "python3-scipy",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "tqdm": "python3-tqdm",
    "psutil": "python3-psutil",
    "pytest": "python3-pytest",
    "pinocchio": "pinocchio",            # ROS package of the Jazzy distribution (ros-jazzy-pinocchio)
    "rosbags": "python3-rosbags-pip",    # a pip key of rosdep/python.yaml
    "mcap_ros2": "mcap-ros2-support",    # a pip key of rosdep/python.yaml
    "mcap": NO_KEY,
    "lz4": NO_KEY,
    "zstandard": NO_KEY,                 # zstd chunks of MCAP (pa10_bags.scan)                       # only to read lz4-compressed MCAP chunks (pa10_bags.scan)
    "dask": NO_KEY,
    "distributed": NO_KEY,
}
# ROS 2 Jazzy packages whose Python module has the package's name
ROS_PACKAGES = {
    "rclpy", "rcl_interfaces", "builtin_interfaces", "rosgraph_msgs", "std_msgs", "sensor_msgs",
    "geometry_msgs", "trajectory_msgs", "diagnostic_msgs", "visualization_msgs", "tf2_msgs",
    "launch", "launch_ros", "ament_index_python", "rosidl_runtime_py",
}
# keys verified in rosdistro (see the module docstring)
VERIFIED_KEYS = ROS_PACKAGES | {
    "python3-numpy", "python3-numba", "python3-yaml", "python3-scipy", "python3-matplotlib", "python3-pil", "python3-tqdm",
    "python3-psutil", "python3-pytest", "python3-pytest-timeout", "pinocchio", "python3-rosbags-pip",
    "mcap-ros2-support",
}


def _packages() -> dict[str, Path]:
    found = {}
    for package_xml in sorted(ROOT.glob("src/*/package.xml")):
        found[(ET.parse(package_xml).getroot().findtext("name") or "").strip()] = package_xml.parent
    return found


PACKAGES = _packages()


def _depends(package_dir: Path) -> tuple[set[str], set[str], str]:
    text = (package_dir / "package.xml").read_text()
    root = ET.fromstring(text)
    run = {e.text.strip() for tag in ("exec_depend", "depend") for e in root.iter(tag) if e.text}
    test = {e.text.strip() for e in root.iter("test_depend") if e.text}
    return run, test, text


def _imports(folder: Path) -> set[str]:
    """Top-level modules imported (absolute imports) by the .py files under `folder`."""
    names: set[str] = set()
    local = {p.stem for p in folder.rglob("*.py")} | {p.name for p in folder.rglob("*") if p.is_dir()}
    for path in folder.rglob("*.py"):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names if n not in sys.stdlib_module_names and n not in local and n != "__future__"}


def _key(module: str) -> str | None:
    if module in PACKAGES or module in ROS_PACKAGES:
        return module
    if module in MODULE_KEYS:
        return MODULE_KEYS[module]
    raise AssertionError(f"import {module!r}: no rosdep key known to this test; find its key in rosdistro "
                         "(rosdep/base.yaml, rosdep/python.yaml) and add it to MODULE_KEYS, or NO_KEY")


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_run_dependencies_cover_the_imports(package: str) -> None:
    package_dir = PACKAGES[package]
    run, _, text = _depends(package_dir)
    pip_requirements = (package_dir / "setup.py").read_text() + (ROOT / "requirements.txt").read_text()
    missing, unkeyed = [], []
    for module in sorted(_imports(package_dir / package)):
        if module == package:
            continue
        key = _key(module)
        if key is None:
            if not re.search(rf"^{module}\b|['\"]{module}['\"]", pip_requirements, re.M) or module not in text:
                unkeyed.append(module)
        elif key not in run:
            missing.append(key)
    assert not missing, f"{package}/package.xml: add <exec_depend> for {missing}"
    assert not unkeyed, (f"{package}: {unkeyed} have no rosdep key: list them in setup.py install_requires "
                         "(or requirements.txt) and name them in a package.xml comment")


@pytest.mark.parametrize("package", sorted(p for p in PACKAGES if (ROOT / "tests" / p).is_dir()))
def test_test_dependencies_cover_the_test_imports(package: str) -> None:
    run, test, _ = _depends(PACKAGES[package])
    missing = []
    for module in sorted(_imports(ROOT / "tests" / package)):
        key = _key(module)
        if module != package and key is not None and key not in run | test:
            missing.append(key)
    assert not missing, f"{package}/package.xml: add <test_depend> for {missing}"


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_every_key_is_a_project_package_or_a_verified_rosdep_key(package: str) -> None:
    run, test, _ = _depends(PACKAGES[package])
    unknown = sorted(k for k in run | test if k not in PACKAGES and k not in VERIFIED_KEYS)
    assert not unknown, f"{package}/package.xml: keys not verified in rosdistro: {unknown}"


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_colcon_installs_package_xml_marker_and_launch_files(package: str) -> None:
    """What `colcon build` needs from setup.py: the ament marker, package.xml and, for a package
    with a launch/ folder, its launch files in share/<pkg>/launch (docs/ROS2.md)."""
    package_dir = PACKAGES[package]
    setup_py = (package_dir / "setup.py").read_text()
    assert (package_dir / "resource" / package).exists(), f"{package}: resource/{package} (the ament marker) missing"
    assert "share/ament_index/resource_index/packages" in setup_py and "package.xml" in setup_py, (
        f"{package}/setup.py: data_files must install resource/{package} and package.xml")
    if any((package_dir / "launch").glob("*.launch.py")):
        assert re.search(r"glob\(\s*['\"]launch/\*\.launch\.py['\"]\s*\)", setup_py), (
            f'{package}/setup.py: add ("share/" + package_name + "/launch", glob("launch/*.launch.py")) to data_files')


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_colcon_test_runs_the_packages_tests_with_pytest(package: str) -> None:
    """What `colcon test` needs (docs/ROS2.md): setup.py's test extra names pytest (colcon's pytest
    step), and setup.cfg's [tool:pytest] points at the package's tests in tests/<pkg>."""
    package_dir = PACKAGES[package]
    setup_py = (package_dir / "setup.py").read_text()
    assert re.search(r"extras_require=\{\s*['\"]test['\"]:\s*\[\s*['\"]pytest['\"]", setup_py), (
        f'{package}/setup.py: add extras_require={{"test": ["pytest"]}}')
    if (ROOT / "tests" / package).is_dir():
        setup_cfg = (package_dir / "setup.cfg").read_text()
        assert "[tool:pytest]" in setup_cfg and f"testpaths = ../../tests/{package}" in setup_cfg, (
            f"{package}/setup.cfg: add [tool:pytest] testpaths = ../../tests/{package}")


PIP_NAMES = {"yaml": "pyyaml", "PIL": "pillow"}


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_setup_py_requires_what_the_package_imports(package: str) -> None:
    """pip (and `make`) installs what the package imports: every project package and every
    third-party module with a PyPI distribution is in install_requires (ROS packages come from
    the rclpy wheels or the ROS install; dask and distributed are optional, requirements.txt)."""
    package_dir = PACKAGES[package]
    setup_py = (package_dir / "setup.py").read_text()
    required = set(re.findall(r"['\"]([A-Za-z0-9_.-]+)['\"]",
                              re.search(r"install_requires=\[(.*?)\]", setup_py, re.S).group(1)))
    missing = []
    for module in sorted(_imports(package_dir / package)):
        if module == package or module in ROS_PACKAGES or module in ("dask", "distributed", "pinocchio"):
            continue
        name = module if module in PACKAGES else PIP_NAMES.get(module, module if module in MODULE_KEYS else None)
        if name is not None and name not in required:
            missing.append(name)
    assert not missing, f"{package}/setup.py: add {missing} to install_requires"

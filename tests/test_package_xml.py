"""Every package.xml names real dependencies, and exactly those the package's modules import.

Keys are checked against vendored copies of rosdistro's `rosdep/base.yaml`, `rosdep/python.yaml`
and `jazzy/distribution.yaml` (tests/data/ros, BSD-3-Clause). A Python dependency that has no
rosdep key is named in a comment `<!-- pip: NAME==VERSION (no rosdep key) -->` instead, and the
README gives its `pip install` line.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

import pytest
import yaml

from datafiles import DATA

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())
PYTHON_PACKAGES = [p for p in PACKAGES if (SRC / p / "setup.py").exists()]

#: Python import name -> its rosdep key. Imports that name a ROS package (rclpy, *_msgs, ...)
#: are their own key.
ROSDEP_KEY_OF_IMPORT = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "serial": "python3-serial",
    "matplotlib": "python3-matplotlib",
    "aiohttp": "python3-aiohttp",
    "rosbags": "python3-rosbags-pip",
    "pynmeagps": "python3-pynmeagps-pip",
    "pandas": "python3-pandas",
    "websockets": "python3-websockets",
}
#: Python import name -> its PyPI distribution, for dependencies rosdep has no key for.
PIP_ONLY_OF_IMPORT = {
    "pyais": "pyais",
    "mcap": "mcap",
    "lz4": "lz4",
    "zstandard": "zstandard",
    "eccodes": "eccodes",
    "cfgrib": "cfgrib",
    "xarray": "xarray",
    "global_land_mask": "global-land-mask",
    "dask": "dask",
    "distributed": "distributed",
    "pyarrow": "pyarrow",
    "foxglove": "foxglove-sdk",
    "weatherrouting": "weatherrouting",
}
PIP_COMMENT = re.compile(r"pip:\s*([A-Za-z0-9_.-]+)==([^\s]+)\s*\(no rosdep key\)")
DEPEND_TAGS = ("depend", "exec_depend", "build_depend", "build_export_depend", "buildtool_depend")


@cache
def rosdep_keys() -> frozenset[str]:
    keys: set[str] = set()
    for name in ("base.yaml", "python.yaml"):
        keys |= set(yaml.safe_load((DATA / "ros" / "rosdep" / name).read_text()))
    return frozenset(keys)


@cache
def jazzy_packages() -> frozenset[str]:
    dist = yaml.safe_load((DATA / "ros" / "jazzy-distribution.yaml").read_text())
    names: set[str] = set()
    for repo_name, repo in dist["repositories"].items():
        release = repo.get("release") or {}
        names |= set(release.get("packages") or [repo_name] if release else [])
    return frozenset(names)


@cache
def pinned_versions() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==", 1)
            pins[name.strip().lower()] = version.strip()
    return pins


def declared(pkg: str) -> tuple[set[str], set[str]]:
    """(run/build dependency keys, pip-only distributions named in comments) of ``pkg``'s package.xml."""
    text = (SRC / pkg / "package.xml").read_text()
    tree = ET.fromstring(text)
    keys = {el.text.strip() for tag in DEPEND_TAGS for el in tree.iter(tag) if el.text}
    pips = {m.group(1).lower() for m in PIP_COMMENT.finditer(text)}
    return keys, pips


def imported(pkg: str) -> set[str]:
    """Top-level non-stdlib modules imported by ``pkg``'s Python sources (not setup.py), itself excluded."""
    mods: set[str] = set()
    for path in (SRC / pkg / pkg).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                mods |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module.split(".")[0])
    return {m for m in mods if m not in sys.stdlib_module_names and m != pkg}


def key_of(module: str) -> str:
    if module in ROSDEP_KEY_OF_IMPORT:
        return ROSDEP_KEY_OF_IMPORT[module]
    if module in PIP_ONLY_OF_IMPORT:
        return "pip:" + PIP_ONLY_OF_IMPORT[module]
    return module  # a ROS package: avalon_*, rclpy, *_msgs, *_interfaces, ament_index_python


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_dependency_is_a_rosdep_key_or_a_jazzy_package(pkg: str) -> None:
    keys, _ = declared(pkg)
    unknown = sorted(
        k for k in keys if k not in rosdep_keys() and k not in jazzy_packages() and k not in PACKAGES
    )
    assert not unknown, f"{pkg}/package.xml: not a rosdep key nor a Jazzy package: {unknown}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_pip_only_dependencies_are_pinned_as_in_requirements(pkg: str) -> None:
    text = (SRC / pkg / "package.xml").read_text()
    for match in PIP_COMMENT.finditer(text):
        name, version = match.group(1).lower(), match.group(2)
        assert pinned_versions().get(name) == version, (
            f"{pkg}/package.xml names {name}=={version}; requirements.txt pins {pinned_versions().get(name)}"
        )


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_imports_match_declarations(pkg: str) -> None:
    keys, pips = declared(pkg)
    needed = {key_of(m) for m in imported(pkg)}
    needed_keys = {k for k in needed if not k.startswith("pip:")}
    needed_pips = {k[4:] for k in needed if k.startswith("pip:")}
    missing = sorted(needed_keys - keys) + sorted(f"pip: {p}" for p in needed_pips - pips)
    assert not missing, f"{pkg} imports these but its package.xml does not declare them: {missing}"
    ament_build = {"ament_cmake", "ament_python", "rosidl_default_generators", "rosidl_default_runtime"}
    unused = sorted(keys - needed_keys - ament_build) + sorted(f"pip: {p}" for p in pips - needed_pips)
    assert not unused, f"{pkg}/package.xml declares dependencies no module imports: {unused}"


def test_the_check_sees_a_real_import_and_a_real_key() -> None:
    assert "numpy" in imported("avalon_common")
    assert "python3-numpy" in rosdep_keys() and "rclpy" in jazzy_packages()
    assert "mcap-pip" not in rosdep_keys() and "rosbags-pip" not in rosdep_keys()

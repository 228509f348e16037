"""The hygiene gate: ruff (lint and format), mypy on every package's core, and core purity.

ruff and mypy are the pinned ones of the workspace's interpreter (``python -m ruff``,
``python -m mypy``), configured in pyproject.toml; mypy keeps its cache in ``.cache/mypy``
so a run after a small change takes seconds. The purity check reads every module under a
``core/`` with ``ast``: a core imports neither ROS (rclpy, ``*_msgs``, ``rosidl*``) nor
anything from a ``nodes`` package, so it runs and is tested without ROS.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE_DIRS = sorted(p for p in (ROOT / "src").glob("*/*/core") if p.is_dir())


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def _assert_ok(proc: subprocess.CompletedProcess[str], what: str) -> None:
    if proc.returncode != 0:
        pytest.fail(f"{what} failed (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}", pytrace=False)


def test_ruff_lint_passes() -> None:
    _assert_ok(_run("ruff", "check", "--no-cache", "."), "ruff check")


def test_ruff_format_is_applied() -> None:
    _assert_ok(_run("ruff", "format", "--check", "--no-cache", "."), "ruff format --check")


def test_mypy_passes_on_every_core_package() -> None:
    # The files to check (every core/) and the strictness are in pyproject.toml's [tool.mypy].
    _assert_ok(_run("mypy"), "mypy")


def test_mypy_config_covers_every_core_package() -> None:
    try:
        import tomllib
    except ImportError:  # Python 3.10: mypy depends on tomli there
        import tomli as tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    assert sorted(cfg["files"]) == sorted(str(p.relative_to(ROOT)) for p in CORE_DIRS)
    strict = next(o for o in cfg["overrides"] if o.get("disallow_untyped_defs"))
    for p in CORE_DIRS:
        assert f"{p.parent.name}.core.*" in strict["module"]


def _module_name(path: Path) -> str:
    """Dotted name of a module under src/<pkg>/<pkg>/ (``pkg.core.x``)."""
    parts = list(path.relative_to(ROOT / "src").with_suffix("").parts[1:])
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imported(tree: ast.AST, module: str, is_package: bool) -> list[tuple[int, list[str]]]:
    """(line, absolute dotted names) of every import statement in ``tree``, relative ones
    resolved against ``module``; ``from a import b, c`` yields ``[a, a.b, a.c]``."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    out: list[tuple[int, list[str]]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, [alias.name]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, [name] + [f"{name}.{a.name}" for a in node.names if a.name != "*"]))
    return out


def _forbidden(name: str) -> str | None:
    """Why a core may not import ``name`` (None if it may)."""
    parts = name.split(".")
    top = parts[0]
    if top == "rclpy":
        return "rclpy"
    if top.endswith("_msgs"):
        return "a ROS message package"
    if top.startswith("rosidl"):
        return "rosidl"
    if "nodes" in parts[1:]:
        return "a nodes package"
    return None


def purity_violations(source: str, module: str, is_package: bool = False) -> list[str]:
    """One line per forbidden import in ``source`` (the text of module ``module``)."""
    found = []
    for line, names in _imported(ast.parse(source), module, is_package):
        bad = [(name, why) for name in names if (why := _forbidden(name)) is not None]
        if bad:
            found.append(f"{module}:{line}: imports {bad[0][0]} ({bad[0][1]})")
    return found


def test_purity_check_catches_every_kind_of_forbidden_import() -> None:
    mod = "avalon_x.core.thing"
    assert purity_violations("import math\nimport numpy as np\nfrom .other import f\n", mod) == []
    assert purity_violations("from avalon_common.core.angles import wrap_pi\n", mod) == []
    cases = {
        "import rclpy\n": "rclpy",
        "from rclpy.node import Node\n": "rclpy.node",
        "from sensor_msgs.msg import Imu\n": "sensor_msgs.msg",
        "import avalon_msgs.msg\n": "avalon_msgs.msg",
        "from rosidl_runtime_py import set_message_fields\n": "rosidl_runtime_py",
        "from avalon_x.nodes.port import open_port\n": "avalon_x.nodes.port",
        "from ..nodes import convert\n": "avalon_x.nodes",
        "from .. import nodes\n": "avalon_x.nodes",
        "def f():\n    from ..nodes.base import DriverNode\n": "avalon_x.nodes.base",
    }
    for source, name in cases.items():
        found = purity_violations(source, mod)
        assert len(found) == 1 and f"imports {name} (" in found[0], (source, found)
    # In a core package's __init__, one dot is the core itself, two the package.
    assert purity_violations("from .nodes import x\n", "avalon_x.core", is_package=True)
    assert purity_violations("from .sub import x\n", "avalon_x.core", is_package=True) == []


def test_core_modules_import_no_ros_and_no_nodes() -> None:
    files = [f for d in CORE_DIRS for f in sorted(d.rglob("*.py"))]
    assert len(CORE_DIRS) >= 7 and len(files) > 50
    found = []
    for f in files:
        found += purity_violations(f.read_text(encoding="utf-8"), _module_name(f), f.name == "__init__.py")
    assert not found, "core modules must not import ROS or nodes:\n" + "\n".join(found)

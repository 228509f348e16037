"""Find executables the way `ros2 run` does: ament index -> <prefix>/lib/<pkg>/<exe>."""

from __future__ import annotations

import os
from pathlib import Path


class ResolveError(LookupError):
    """Unknown package or executable; the message names which."""


def package_prefix(package: str) -> Path:
    """Install prefix of ``package`` from the ament resource index (AMENT_PREFIX_PATH)."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and Path(prefix, "share", "ament_index", "resource_index", "packages", package).exists():
            return Path(prefix)
    raise ResolveError(f"package '{package}' not found (is the workspace built and sourced?)")


def executables(package: str) -> list[str]:
    """Names of the executables in ``<prefix>/lib/<package>``."""
    libdir = package_prefix(package) / "lib" / package
    if not libdir.is_dir():
        return []
    return sorted(p.name for p in libdir.iterdir() if p.is_file() and os.access(p, os.X_OK))


def resolve_executable(package: str, executable: str) -> Path:
    """Path of ``executable`` of ``package`` exactly where `ros2 run` looks."""
    path = package_prefix(package) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        known = ", ".join(executables(package)) or "none"
        raise ResolveError(f"no executable '{executable}' in package '{package}' (has: {known})")
    return path

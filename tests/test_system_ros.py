"""A boat's own ROS install: `scripts/setup` in a fresh clone uses a sourced Jazzy as it is.

The system install is emulated: the pinned ROS wheels go into a prefix of their own (not a venv),
and the environment is set as sourcing a ROS setup.bash sets it (ROS_DISTRO, AMENT_PREFIX_PATH,
CMAKE_PREFIX_PATH, PYTHONPATH, LD_LIBRARY_PATH, PATH). A fresh clone's `scripts/setup` must then
install no ROS distribution into its own venv, build against the prefix, and run a node.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from rosutil import stop_group, wait_until

ROOT = Path(__file__).resolve().parents[1]
BASE_PYTHON = Path(getattr(sys, "_base_executable", sys.executable))
pytestmark = pytest.mark.heavy


def run(argv: list[str], env: dict[str, str], cwd: Path, timeout_s: float, log: Path) -> None:
    """Run a step of the emulation; fail with the tail of its log."""
    with log.open("w") as out:
        proc = subprocess.run(argv, env=env, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, timeout=timeout_s)
    assert proc.returncode == 0, f"{' '.join(argv)} failed:\n" + log.read_text()[-3000:]


def clean_env() -> dict[str, str]:
    """This process's environment without anything the workspace's own venv or install put there."""
    venv = str(ROOT / ".venv")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("AMENT", "COLCON", "VIRTUAL_ENV"))}
    for var in ("PYTHONPATH", "LD_LIBRARY_PATH", "CMAKE_PREFIX_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE"):
        env.pop(var, None)
    env["PATH"] = ":".join(p for p in os.environ["PATH"].split(":") if not p.startswith((venv, str(ROOT))))
    return env


def sourced_ros_env(prefix: Path) -> dict[str, str]:
    """What sourcing the emulated install's setup.bash gives a shell."""
    site = Path(sysconfig.get_paths(vars={"base": str(prefix), "platbase": str(prefix)})["purelib"])
    libs = [str(prefix / "lib"), *sorted(str(p) for p in site.glob("ros_*.libs"))]
    env = clean_env()
    env.update(
        ROS_DISTRO="jazzy",
        ROS_VERSION="2",
        ROS_PYTHON_VERSION="3",
        AMENT_PREFIX_PATH=str(prefix),
        CMAKE_PREFIX_PATH=str(prefix),
        PYTHONPATH=str(site),
        LD_LIBRARY_PATH=":".join(libs),
        PATH=f"{prefix / 'bin'}:{BASE_PYTHON.parent}:{env['PATH']}",
    )
    return env


@pytest.fixture(scope="module")
def system_ros(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A prefix holding the pinned ROS 2 Jazzy wheels and colcon, as a system install would."""
    base = tmp_path_factory.mktemp("system_ros")
    prefix = base / "opt_ros_jazzy"
    env = clean_env()
    pip = [
        str(BASE_PYTHON),
        "-m",
        "pip",
        "install",
        "--disable-pip-version-check",
        "-q",
        "--no-compile",  # an emulated install needs no byte-compiled ROS modules
        "--prefix",
        str(prefix),
    ]
    run(
        [
            *pip,
            "--no-warn-script-location",
            "-r",
            str(ROOT / "requirements-ros.txt"),
            "-c",
            str(ROOT / "requirements.txt"),
        ],
        env,
        base,
        500,
        base / "pip.log",
    )
    ros_env = sourced_ros_env(prefix)
    run(
        [str(BASE_PYTHON), str(ROOT / "scripts" / "fix_wheel_cmake.py"), str(prefix)],
        ros_env,
        base,
        60,
        base / "fix.log",
    )
    return prefix


@pytest.mark.timeout(1200)  # two pip installs and a colcon build; about 4 min on a quiet machine
def test_setup_in_a_fresh_clone_uses_the_sourced_ros(system_ros: Path, tmp_path: Path) -> None:
    clone = tmp_path / "avalon"
    subprocess.run(["git", "clone", "-q", "--no-hardlinks", str(ROOT), str(clone)], check=True, timeout=120)
    env = sourced_ros_env(system_ros)
    env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]  # the private domain conftest.py gives this process
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PIP_COMPILE"] = "0"  # pip's --no-compile (PIP_NO_COMPILE=1 would mean compile): no .pyc needed
    run([str(clone / "scripts" / "setup")], env, clone, 900, tmp_path / "setup.log")
    setup_log = (tmp_path / "setup.log").read_text()
    assert "using the sourced ROS 2 Jazzy" in setup_log and "ready (system ROS)" in setup_log, setup_log

    site = next((clone / ".venv" / "lib").glob("python3*/site-packages"))
    in_venv = sorted(p.name for p in site.glob("*.dist-info"))
    ros_in_venv = [n for n in in_venv if n.lower().startswith(("ros_", "ros-", "colcon"))]
    assert not ros_in_venv, f"ROS distributions installed over the sourced ROS: {ros_in_venv}"
    assert any(n.startswith("scipy-") for n in in_venv), "the venv lacks Avalon's own pins"
    assert not any(n.startswith("numpy-") for n in in_venv), "the venv shadows the system's numpy"
    assert (clone / ".venv" / ".avalon-mode").read_text().strip() == "system"

    # started with exactly the sourced environment (rosutil's Processes adds this process's own)
    dummy = subprocess.Popen(
        [str(clone / "scripts" / "avalon"), "run", "avalon_common", "dummy_node"],
        env=env,
        stdout=(tmp_path / "dummy.log").open("wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        seen: list[str] = []

        def dummy_listed() -> bool:
            out = subprocess.run(
                [str(clone / "scripts" / "avalon"), "node", "list"],
                env=env,
                capture_output=True,
                text=True,
                timeout=60,
            )
            seen[:] = out.stdout.split()
            return "/dummy" in seen

        assert wait_until(dummy_listed, timeout_s=90.0, poll_s=1.0), (
            f"nodes: {seen}; dummy log:\n{(tmp_path / 'dummy.log').read_text()[-2000:]}"
        )
    finally:
        stop_group(dummy, 10.0)

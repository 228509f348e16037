"""Build script for avalon_sim (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_sim"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "simulator = avalon_sim.nodes.simulator:main",
    "serial_bridge = avalon_sim.nodes.serial_bridge:main",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Avalon developers",
    maintainer_email="dev@avalon.invalid",
    description=(
        "Simulator: thesis 3-DOF sailboat model integration, environment, sensors, AIS traffic, faults, "
        "/clock, lockstep, HIL ptys."
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

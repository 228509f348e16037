"""Build script for avalon_health (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_health"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "health_monitor = avalon_health.nodes.health_monitor:main",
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
    description="Health monitor: sensor faults, dead nodes, yaw-rate residual, blocked rudder, diagnostics.",
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

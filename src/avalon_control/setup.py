"""Build script for avalon_control (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_control"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "sailor = avalon_control.nodes.sailor:main",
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
    description="Sailor: sail trim and cascaded yaw-rate rudder controller with model inversion.",
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

"""Build script for avalon_common (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_common"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "dummy_node = avalon_common.nodes.dummy:main",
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
        "Shared pure code: angles, geodesy, the boat model, polar, QoS, heartbeat, message conversions."
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

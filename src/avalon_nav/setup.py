"""Build script for avalon_nav (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_nav"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "skipper = avalon_nav.nodes.skipper:main",
    "navigator = avalon_nav.nodes.navigator:main",
    "avoidance = avalon_nav.nodes.avoidance:main",
    "router = avalon_nav.nodes.router:main",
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
    description="Navigation: skipper, polar-optimal navigator, velocity-obstacle avoidance.",
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

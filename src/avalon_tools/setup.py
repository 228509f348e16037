"""Build script for avalon_tools (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_tools"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "launcher = avalon_tools.nodes.launcher:main",
    "recorder = avalon_tools.nodes.recorder:main",
    "player = avalon_tools.nodes.player:main",
    "dashboard = avalon_tools.nodes.dashboard:main",
    "foxglove_bridge = avalon_tools.nodes.foxglove_bridge:main",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["web/*.html", "web/*.js", "web/*.css"]},  # the dashboard's front end
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/profiles", glob("profiles/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Avalon developers",
    maintainer_email="dev@avalon.invalid",
    description="Launcher and the avalon CLI: launch, run, topic, bag, plot, dashboard, bench.",
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

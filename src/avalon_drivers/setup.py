"""Build script for avalon_drivers (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "avalon_drivers"

# One console script per node: "executable = module:function".
CONSOLE_SCRIPTS: list[str] = [
    "gps_driver = avalon_drivers.nodes.gps_driver:main",
    "imu_driver = avalon_drivers.nodes.imu_driver:main",
    "ais_driver = avalon_drivers.nodes.ais_driver:main",
    "servo_driver = avalon_drivers.nodes.servo_driver:main",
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
    description="Drivers: NMEA GPS/wind, IMU, AIS, Pololu Maestro servos over pyserial URLs.",
    license="Apache-2.0",
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)

"""ament_python package hpa_bag_tools.

The ROS 2 command-line tools for bags: ``hpa-record``, ``hpa-play``, ``hpa-recover``.
"""

from setuptools import find_packages, setup

package_name = "hpa_bag_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hpa developers",
    maintainer_email="hpa@example.com",
    description="ROS 2 command-line tools for rosbag2-compatible MCAP bags: record, play, recover.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-record = hpa_bag_tools.recorder:main",
            "hpa-play = hpa_bag_tools.player:main",
            "hpa-recover = hpa_bag_tools.recover:main",
        ]
    },
)

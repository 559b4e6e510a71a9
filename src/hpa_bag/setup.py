"""ament_python package hpa_bag.

rosbag2-compatible MCAP recorder, player, recovery, bag-replay checks and analysis report.
"""

from setuptools import find_packages, setup

package_name = "hpa_bag"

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
    description=(
        "rosbag2-compatible MCAP recorder, player, recovery, bag-replay checks and analysis report."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-record = hpa_bag.recorder:main",
            "hpa-play = hpa_bag.player:main",
            "hpa-recover = hpa_bag.recover:main",
            "hpa-replay-check = hpa_bag.replay:main",
            "hpa-report = hpa_bag.report:main",
        ]
    },
)

"""ament_python package hpa_bag.

Storage of rosbag2-compatible MCAP bags: writer, reader, recovery, schemas, CDR, QoS.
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
    description="Storage of rosbag2-compatible MCAP bags: writer, reader, recovery, schemas, CDR, QoS.",
    license="Apache-2.0",
)

"""ament_python package hpa_bringup (see package.xml)."""
from setuptools import setup

package_name = "hpa_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", ["launch/suite.launch.py"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hpa developers",
    maintainer_email="hpa@example.com",
    description="Launch file of the HPA node suite for full ROS 2 installs (ros2 launch).",
    license="Apache-2.0",
)

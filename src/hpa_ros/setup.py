"""ament_python package hpa_ros: Shared rclpy glue for the HPA nodes (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_ros"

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
        "Shared rclpy glue for the HPA nodes: parameters from the core schema, message conversion, "
        "diagnostics, lifecycle."
    ),
    license="Apache-2.0",
    entry_points={
        # the nodes' own settings, known to hpa_core.loader (and so to every tool)
        "hpa.parameters": ["nodes = hpa_ros.schema:node_sections"],
    },
)

"""ament_python package hpa_driver: the hardware driver template node (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_driver"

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
        "Hardware driver template: a lifecycle node that speaks the plant's contract and "
        "reaches the rig only through one adapter class (the simulated rig, a rig behind UDP, "
        "or a lab's own)."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["hpa-driver = hpa_driver.node:main"],
        # driver.*: known to hpa_core.loader (and so to every tool), like hpa_ros's settings
        # (the loader orders entry points by name: after "nodes" in docs/parameters.md)
        "hpa.parameters": ["nodes_driver = hpa_driver.schema:driver_sections"],
    },
)

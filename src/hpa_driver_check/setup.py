"""ament_python package hpa_driver_check: the driver conformance checker (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_driver_check"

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
    description="Conformance checker for HPA drivers: hpa-driver-check against the plant topics.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["hpa-driver-check = hpa_driver_check.cli:main"]},
)

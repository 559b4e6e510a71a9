"""ament_python package hpa_description (see package.xml)."""
from setuptools import setup

package_name = "hpa_description"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/urdf", ["urdf/hpa.urdf"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hpa developers",
    maintainer_email="hpa@example.com",
    description="URDF of the 2-DoF HPA arm (revolute pitch, prismatic reach).",
    license="Apache-2.0",
)

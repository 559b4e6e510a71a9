"""ament_python package hpa_guidance_node: Guidance node (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_guidance_node"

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
    description="Guidance node: passive velocity field control and obstacle potential fields.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["hpa-guidance = hpa_guidance_node.node:main"]},
)

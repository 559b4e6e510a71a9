"""ament_python package hpa_procs: process tools of the suite (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_procs"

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
    description="Process tools of the HPA suite: supervisor, hpa-suite, hpa-lifecycle, bench floor.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-lifecycle = hpa_procs.lifecycle:main",
            "hpa-suite = hpa_procs.suite:main",
        ],
    },
)

"""ament_python package hpa_core (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_core"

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
    description="ROS-free HPA physics, hydraulics, controllers, guidance and the offline simulator.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-sim = hpa_core.cli:sim_main",
            "hpa-bench = hpa_core.bench:bench_main",
        ]
    },
)

"""ament_python package hpa_tools: the offline tools around the core (see package.xml)."""
from setuptools import find_packages, setup

package_name = "hpa_tools"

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
    description="Offline tools around the core: hpa-sim, figures, progress bars, core benchmark.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-sim = hpa_tools.sim_cli:sim_main",
        ]
    },
)

"""ament_python package hpa_udp.

ROS-free UDP test rig: a documented datagram protocol, the UDP hardware adapter, and the
simulated plant behind UDP in a process of its own.
"""

from setuptools import find_packages, setup

package_name = "hpa_udp"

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
        "ROS-free UDP test rig: a documented datagram protocol, the UDP hardware adapter, and "
        "the simulated plant behind UDP in a process of its own."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-udp-rig = hpa_udp.rig:main",
            "hpa-udp-host = hpa_udp.host:main",
        ],
        "hpa.parameters": ["nodes_udp = hpa_udp.settings:udp_sections"],
    },
)

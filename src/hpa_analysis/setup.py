"""ament_python package hpa_analysis.

The HPA analysis of recorded bags: columns, ``hpa-report``, ``hpa-replay-check``, golden bags,
the configuration of a recorded run, the Foxglove layout.
"""

from setuptools import find_packages, setup

package_name = "hpa_analysis"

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
    description="HPA analysis of recorded bags: report, replay check, golden bags, Foxglove layout.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-replay-check = hpa_analysis.replay:main",
            "hpa-report = hpa_analysis.report:main",
            "hpa-bench = hpa_analysis.bench:main",
        ]
    },
)

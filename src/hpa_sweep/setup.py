"""ament_python package hpa_sweep.

Parameter sweeps and Monte Carlo runs of the offline simulator on a process pool or a Dask
cluster, with a results table, resume, progress and maps.
"""

from setuptools import find_packages, setup

package_name = "hpa_sweep"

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
        "Parameter sweeps and Monte Carlo runs of the offline simulator on a process pool or a "
        "Dask cluster, with a results table, resume, progress and maps."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hpa-sweep = hpa_sweep.cli:main",
            "hpa-sweep-report = hpa_sweep.report:main",
        ]
    },
)

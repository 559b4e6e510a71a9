"""ament_python package hpa_core (see package.xml)."""
import os
from pathlib import Path

from setuptools import find_packages, setup

package_name = "hpa_core"


def config_files():
    """The workspace config/ (parameter files, scenarios, examples, Foxglove layout ...) for
    share/hpa_core/config, where hpa_core.config.config_dir() finds it through the ament index."""
    here = Path(__file__).resolve().parent
    root = here.parent.parent / "config"
    out = {}
    for dirpath, _dirs, files in os.walk(root):
        rel = Path(dirpath).relative_to(root)
        dest = Path("share", package_name, "config", rel).as_posix()
        for name in sorted(files):
            out.setdefault(dest, []).append(os.path.relpath(Path(dirpath) / name, here))
    return sorted(out.items())


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        *config_files(),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hpa developers",
    maintainer_email="hpa@example.com",
    description="ROS-free HPA physics, hydraulics, controllers, guidance, the offline simulator.",
    license="Apache-2.0",
)

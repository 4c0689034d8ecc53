"""Build script for drillriser_ros, laid out as a ROS 2 ament_python package.

The same file serves two installers:

* colcon (``colcon build``), which installs the package into ``install/`` with
  the ament index marker, ``package.xml`` and the YAML configs under
  ``share/drillriser_ros``;
* pip (``pip install -e '.[all]'``, see the Makefile), where ROS 2 itself comes
  from the ``ros-jazzy-*`` wheels on PyPI (the ``ros`` extra).
"""

import re
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE_NAME = "drillriser_ros"
HERE = Path(__file__).resolve().parent


def read_version() -> str:
    """Read ``__version__`` from the package without importing it."""
    text = (HERE / PACKAGE_NAME / "__init__.py").read_text(encoding="utf-8")
    match = re.search(r'^__version__\s*=\s*["\']([^"\']+)["\']', text, re.MULTILINE)
    if match is None:
        raise RuntimeError("__version__ not found in drillriser_ros/__init__.py")
    return match.group(1)


def config_files(subdir: str, pattern: str = "*.yaml") -> list:
    """Data-file entries for config files; a missing or empty directory is skipped."""
    files = sorted(glob(f"{subdir}/{pattern}"))
    return [(f"share/{PACKAGE_NAME}/{subdir}", files)] if files else []


# Versions verified together on CPython 3.11 from PyPI (see CHANGELOG.md).
ROS_REQUIRES = [
    "ros-jazzy-rclpy==7.1.6",
    "ros-jazzy-common-interfaces==5.3.6",
    "ros-jazzy-rmw-fastrtps-cpp==8.4.3",
]
IO_REQUIRES = [
    "mcap==1.6.0",
    "mcap-ros2-support==0.6.0",
    "rerun-sdk==0.41.0",
    "matplotlib==3.11.2",
]
SWEEP_REQUIRES = [
    "dask[distributed]==2026.11.0",
    "pandas==3.1.2",
]
TEST_REQUIRES = [
    "pytest==9.2.0",
    "pytest-timeout==2.4.0",
    "geographiclib==2.1",
    "rosbags==0.11.9",
    "ruff==0.17.7",
]
TYPING_REQUIRES = [
    "mypy==2.4.1",
]
# install_requires stays open for downstream users; `all` pins the verified set.
CORE_PINNED = [
    "numpy==2.4.6",
    "scipy==1.17.1",
    "pyyaml==6.0.4",
    "numba==0.68.1",
    "llvmlite==0.50.0",
    "fatpack==0.7.8",
    "tqdm==4.70.2",
    "pymap3d==3.2.0",
    "pynmea2==1.19.0",
    "pyserial==3.5",
    "rich==15.0.0",
]

setup(
    name=PACKAGE_NAME,
    version=read_version(),
    description="Digital twin of a deep-water drilling riser for ROS 2",
    license="Apache-2.0",
    maintainer="drillriser_ros maintainers",
    maintainer_email="maintainers@users.noreply.drillriserros.example",
    python_requires=">=3.11",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE_NAME}"]),
        (f"share/{PACKAGE_NAME}", ["package.xml"]),
        *config_files("config"),
        *config_files("config/cases"),
        *config_files("config/sweeps"),
        *config_files("config/dds", "*.xml"),
    ],
    install_requires=[
        "numpy>=2.0",
        "scipy>=1.13",
        "pyyaml>=6.0",
        "numba>=0.60",
        "fatpack>=0.7.8",
        "tqdm>=4.66,<5",
        "pymap3d>=3.1",
        "pynmea2>=1.19",
        "pyserial>=3.5",
        "rich>=13",
    ],
    extras_require={
        "ros": ROS_REQUIRES,
        "io": IO_REQUIRES,
        "sweep": SWEEP_REQUIRES,
        "test": TEST_REQUIRES,
        "typing": TYPING_REQUIRES,
        "all": CORE_PINNED
        + ROS_REQUIRES
        + IO_REQUIRES
        + SWEEP_REQUIRES
        + TEST_REQUIRES
        + TYPING_REQUIRES,
    },
    zip_safe=False,
    classifiers=[
        "Programming Language :: Python :: 3",
        "Programming Language :: Python :: 3.11",
    ],
    entry_points={
        "console_scripts": [
            "drillriser = drillriser_ros.cli:main",
        ],
    },
)

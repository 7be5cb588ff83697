"""ament_python package pa10_bags: builds with colcon on ROS 2 Jazzy and installs with plain pip."""
from glob import glob

from setuptools import find_packages, setup

package_name = "pa10_bags"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={package_name: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=['setuptools', 'numpy', 'pyyaml', 'mcap', 'zstandard', 'lz4', 'rosbags', 'pa10_dynamics', 'pa10_graph'],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=False,
    maintainer="PA10 moving-base project",
    maintainer_email="pa10@example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
)

"""ament_python build of uvs_ros2: the launch file, the params file, the package marker and the
uvs_servo executable (``ros2 run uvs_ros2 uvs_servo`` is ``uvs ros2 servo``)."""

from glob import glob

from setuptools import setup

PACKAGE = "uvs_ros2"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="uvs",
    maintainer_email="uvs@example.org",
    description="The UVS node of uvs for ros2 launch",
    license="MIT",
    entry_points={"console_scripts": ["uvs_servo = uvs_ros2.servo:main"]},
)

from glob import glob

from setuptools import find_packages, setup

package_name = "stvtol_mocap_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="stvtol team",
    maintainer_email="stvtol@example.com",
    description="Mocap pose bridge (ENU/Y-up to NED/FRD odometry) and lockstep mocap emulator",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "bridge = stvtol_mocap_bridge.bridge_node:main",
            "mocap_emulator = stvtol_mocap_bridge.emulator_node:main",
        ]
    },
)

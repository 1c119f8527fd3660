from glob import glob

from setuptools import find_packages, setup

package_name = "stvtol_dynamics"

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
    description="ST-VTOL vehicle plant: parameters, propulsion, aerodynamics, 3-/6-DOF models",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "plant = stvtol_dynamics.plant_node:main",
        ],
    },
)

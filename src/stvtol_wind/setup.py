from glob import glob

from setuptools import find_packages, setup

package_name = "stvtol_wind"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/profiles", glob("profiles/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="stvtol team",
    maintainer_email="stvtol@example.com",
    description="Dryden turbulence (MIL-F-8785C) and the fan-array wind generator for stvtol",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "dryden = stvtol_wind.dryden_node:main",
            "fawg = stvtol_wind.fawg_node:main",
        ]
    },
)

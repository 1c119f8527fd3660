from glob import glob

from setuptools import find_packages, setup

package_name = "stvtol_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "benchmarks"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/scenarios", glob("scenarios/*.yaml")),
        (f"share/{package_name}/foxglove", glob("foxglove/*.json")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="stvtol team",
    maintainer_email="stvtol@example.com",
    description="Bring-up of the stvtol graph: scenarios, graph runner, bag recorder/player/tools",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "recorder = stvtol_bringup.recorder:main",
            "player = stvtol_bringup.player:main",
            "stvtol-bag = stvtol_bringup.bag_cli:main",
            "stvtol-sim = stvtol_bringup.sim_cli:main",
            "stvtol-demo = stvtol_bringup.demo:main",
            "foxglove = stvtol_bringup.foxglove_bridge:main",
            "flight_stack = stvtol_bringup.flight_stack:main",
        ]
    },
)

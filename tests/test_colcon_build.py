"""The packages are real ament_python packages: ``colcon build`` installs the ``ros2 run`` layout.

Builds the whole workspace with colcon (colcon-core + colcon-ros from PyPI) into a temporary
directory, then checks for every package: ``share/<pkg>/package.xml``, the config files under
``share/<pkg>/config``, the ament resource marker, and every console script as an executable at
``lib/<pkg>/<exe>``; finally runs installed executables from the install tree alone.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent for p in (ROOT / "src").glob("*/package.xml"))
COLCON = Path(sys.executable).with_name("colcon")


def console_scripts(package_dir: Path) -> list[str]:
    """Executable names declared in a package's setup.py console_scripts."""
    text = (package_dir / "setup.py").read_text()
    return re.findall(r"['\"]([A-Za-z0-9_\-]+)\s*=\s*[\w.]+:\w+['\"]", text)


@pytest.fixture(scope="module")
def install_base(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("colcon")
    result = subprocess.run(
        [str(COLCON), "--log-base", str(base / "log"), "build", "--base-paths", str(ROOT / "src"),
         "--build-base", str(base / "build"), "--install-base", str(base / "install")],
        cwd=base, capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return base / "install"


def install_environment(install: Path) -> dict[str, str]:
    """What sourcing install/setup.bash would give a Python node: the index and PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH")}
    prefixes = [str(install / p.name) for p in PACKAGES]
    venv_prefix = str(Path(sys.executable).parents[1])  # the ROS wheels' own ament index
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([*prefixes, venv_prefix])
    site = [str(next((install / p.name / "lib").glob("python3*/site-packages"))) for p in PACKAGES]
    env["PYTHONPATH"] = os.pathsep.join(site)
    return env


def test_workspace_has_the_expected_packages():
    names = {p.name for p in PACKAGES}
    assert {"stvtol_common", "stvtol_dynamics"} <= names


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_ros2_run_layout(install_base, package):
    name = package.name
    prefix = install_base / name
    assert (prefix / "share" / name / "package.xml").is_file()
    assert (prefix / "share/ament_index/resource_index/packages" / name).is_file()
    for config in sorted((package / "config").glob("*.yaml")):
        installed = prefix / "share" / name / "config" / config.name
        assert installed.read_text() == config.read_text()
    assert 'format="3"' in (package / "package.xml").read_text()
    assert f"script_dir=$base/lib/{name}" in (package / "setup.cfg").read_text()
    for executable in console_scripts(package):
        path = prefix / "lib" / name / executable
        assert path.is_file() and os.access(path, os.X_OK), f"missing {path}"


def test_installed_plant_finds_its_config_through_the_ament_index(install_base):
    env = install_environment(install_base)
    code = "from stvtol_dynamics.parameters import default_vehicle_file as f; print(f())"
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                            text=True, timeout=60, cwd=install_base)
    assert result.returncode == 0, result.stderr
    expected = install_base / "stvtol_dynamics/share/stvtol_dynamics/config/vehicle.yaml"
    assert Path(result.stdout.strip()) == expected


def test_installed_executable_parses_ros_args(install_base):
    """`ros2 run stvtol_dynamics plant --ros-args -p …` equivalent, from the install tree."""
    env = install_environment(install_base)
    plant = install_base / "stvtol_dynamics/lib/stvtol_dynamics/plant"
    result = subprocess.run([str(plant), "--ros-args", "-p", "physics_rate_hz:=1100.0"],
                            env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert "error:" in result.stderr and "not an integer multiple" in result.stderr
    assert "Traceback" not in result.stderr

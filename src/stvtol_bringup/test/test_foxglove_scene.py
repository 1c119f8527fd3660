"""The live view's scene maths, its layout file and the ``foxglove`` node's refusals (issue 19)."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from stvtol_bringup import foxglove_scene as scene
from stvtol_bringup.contract import CONTRACT_TYPES
from stvtol_bringup.foxglove_bridge import FLIGHT_TOPIC, SCENE_TOPIC, TRANSFORMS_TOPIC
from stvtol_bringup.scenario import load_scenario, plan_run
from stvtol_bringup.sim_cli import _parser
from stvtol_bringup.sim_cli import main as sim_main
from stvtol_common.frames import pitch_to_quaternion
from stvtol_common.resources import package_file
from stvtol_wind.fawg_geometry import FanArrayGeometry

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
FOXGLOVE = Path(sys.executable).with_name("foxglove")


def test_the_wall_is_the_fan_area_turned_about_the_ned_origin():
    wall = scene.wall_box(FanArrayGeometry())
    assert wall.center_ned == pytest.approx((1.5, 0.0, -1.0))
    assert wall.size == pytest.approx((scene.WALL_DEPTH_M, 1.2, 1.2))
    assert scene.rotate(wall.blowing_orientation, (1.0, 0.0, 0.0)) == pytest.approx(
        (-1.0, 0.0, 0.0), abs=1e-12)  # blows south, towards the vehicle
    turned = scene.wall_box(FanArrayGeometry(azimuth_deg=90.0, module_cols=2))
    assert turned.center_ned == pytest.approx((0.0, 1.5, -1.0), abs=1e-12)  # east of the origin
    assert turned.size[1] == pytest.approx(0.6)
    assert scene.rotate(turned.blowing_orientation, (1.0, 0.0, 0.0)) == pytest.approx(
        (0.0, -1.0, 0.0), abs=1e-12)  # blows west


def test_the_wall_comes_from_the_run_info_of_a_fawg_run_and_not_otherwise():
    plan = plan_run(load_scenario("crosswind_fawg"), Path("bags"))
    expected = scene.wall_geometry(plan.parameters["fawg"])
    text = yaml.safe_dump(plan.run_info(), sort_keys=True)
    assert scene.wall_from_run_info(text) == expected
    plain = plan_run(load_scenario("paper_observers"), Path("bags"))
    assert scene.wall_from_run_info(yaml.safe_dump(plain.run_info())) is None
    with pytest.raises(ValueError, match="no 'parameters'"):
        scene.wall_from_run_info("label: x\n")


@pytest.mark.parametrize("vector", [(1, 0, 0), (0, 2, 0), (0, 0, -3), (-1, 0, 0), (1, -2, 0.5),
                                    (-1, 1e-12, 0)])
def test_an_arrow_points_along_its_vector(vector):
    q = scene.arrow_orientation(vector)
    assert math.fsum(c * c for c in q) == pytest.approx(1.0)
    unit = np.asarray(vector, dtype=float) / np.linalg.norm(vector)
    assert scene.rotate(q, (1.0, 0.0, 0.0)) == pytest.approx(tuple(unit), abs=1e-9)


def test_flight_values_are_the_contract_pitch_and_the_altitude():
    values = scene.flight_values((0.2, -0.1, -1.5), pitch_to_quaternion(math.radians(80.0)))
    assert values == pytest.approx({"pitch_deg": 80.0, "altitude_m": 1.5, "north_m": 0.2,
                                    "east_m": -0.1})


def _ids(update: object) -> list[str]:
    """Entity ids of an encoded SceneUpdate (protobuf: the id strings travel as they are)."""
    data = update.encode()  # type: ignore[attr-defined]
    found = [(data.find(name.encode()), name)
             for name in ("fan_wall", "target", "vehicle", "wind") if name.encode() in data]
    return [name for _, name in sorted(found)]


def test_the_scene_holds_what_is_known():
    pose = ((0.0, 0.0, -1.0), tuple(pitch_to_quaternion(math.pi / 2)))
    wall = scene.wall_box(FanArrayGeometry())
    full = scene.scene_update(1_500_000_000, pose, (0.0, 0.0, -1.0), (-3.0, 0.0, 0.0), wall)
    assert _ids(full) == ["fan_wall", "target", "vehicle", "wind"]
    assert full.encode().count(b"map_ned") == 4  # every entity in the contract's world frame
    calm = scene.scene_update(0, pose, None, (0.0, 0.0, 0.0), None)
    assert _ids(calm) == ["vehicle"]
    assert scene.scene_update(0, None, None, None, None).encode() == b""
    transforms = scene.frame_transforms(0).encode()
    assert transforms.index(b"world") < transforms.index(b"map_ned")  # parent, then child


def test_the_shipped_layout_shows_the_scene_pitch_altitude_wind_and_disturbances():
    path = package_file("stvtol_bringup", "foxglove/stvtol_layout.json", PACKAGE_ROOT)
    layout = json.loads(path.read_text())
    panels = layout["configById"]

    def leaves(node: object) -> list[str]:
        if isinstance(node, str):
            return [node]
        assert isinstance(node, dict)
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)  # every panel placed, no dangling
    assert {p.split("!")[0] for p in panels} >= {"3D", "Plot"}
    assert panels["3D!stvtol"]["topics"][SCENE_TOPIC]["visible"]
    assert panels["3D!stvtol"]["followTf"] == "world"
    ours = {SCENE_TOPIC, TRANSFORMS_TOPIC, FLIGHT_TOPIC}
    plotted = [path["value"] for key, panel in panels.items() if key.startswith("Plot!")
               for path in panel["paths"]]
    for value in plotted:
        topic = value.split(".")[0]
        assert topic in CONTRACT_TYPES or topic in ours, value
        if topic == FLIGHT_TOPIC:
            assert value.split(".", 1)[1] in scene.FLIGHT_SCHEMA["properties"], value
    assert {"/foxglove/flight.pitch_deg", "/foxglove/flight.altitude_m",
            "/wind/fawg/velocity.vector.x", "/stvtol/observer/disturbance.accel.linear.z",
            "/stvtol/observer/disturbance.accel.angular.y"} <= set(plotted)


def _run_node(*parameters: str) -> subprocess.CompletedProcess:
    command = [str(FOXGLOVE), "--ros-args"]
    for parameter in parameters:
        command += ["-p", parameter]
    return subprocess.run(command, capture_output=True, text=True, timeout=30)


@pytest.mark.ros
@pytest.mark.parametrize(("parameter", "message"), [
    ("port:=70000", "error: foxglove: invalid parameter 'port'"),
    ("wall_size_m:=[1.0]", "error: foxglove: invalid parameter 'wall_size_m' = [1.0]"),
])
def test_the_node_refuses_bad_parameters_by_name(parameter, message):
    result = _run_node(parameter)
    assert result.returncode == 1
    assert result.stderr.startswith(message), result.stderr
    assert "Traceback" not in result.stderr + result.stdout


@pytest.mark.ros
def test_a_port_in_use_is_named_and_nothing_runs(tmp_path, capsys):
    """``stvtol-sim run --foxglove PORT`` with PORT taken: the node's reason, exit 1."""
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        status = sim_main(["run", "paper_fawg_hover", "--foxglove", str(port),
                           "--out", str(tmp_path / "run")])
    assert status == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == (
        f"error: foxglove: cannot serve on 127.0.0.1:{port}: "
        "Failed to bind port: Address already in use (os error 98)")
    assert "Traceback" not in err
    assert not (tmp_path / "run" / "bag").exists()  # no node of the graph was started


def test_foxglove_port_defaults_to_8765_and_is_off_unless_asked():
    assert _parser().parse_args(["run", "s"]).foxglove is None
    assert _parser().parse_args(["run", "s", "--foxglove"]).foxglove == 8765
    assert _parser().parse_args(["run", "s", "--foxglove", "0"]).foxglove == 0

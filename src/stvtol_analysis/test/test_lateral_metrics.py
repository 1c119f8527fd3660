"""Lateral (6-DOF) ground-truth metrics and hover error vs wind angle (issue 8, docs/design.md §9).

Synthetic bags with known roll φ, yaw ψ and y (attitude R_y(θ)·Exp(φ e_x) or R_y(θ)·Exp(ψ e_z),
for which the roll/yaw split is exact), so every number has a closed form; tolerance 1e-9
(float64 round-off through quaternions and CDR).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from analysis_helpers import DT_NS, TS, T, header, pose_stamped, vec
from rosbags.rosbag2 import StoragePlugin, Writer
from scipy.spatial.transform import Rotation

from stvtol_analysis.report import RunInput, make_report
from stvtol_common.frames import pitch_to_quaternion

N = 400
THETA = 1.4


def _odom(ns: int, y: float, roll: float, yaw: float, child: str) -> object:
    quat = (Rotation.from_quat(pitch_to_quaternion(THETA))
            * Rotation.from_rotvec([roll, 0.0, yaw])).as_quat()
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=0.0, y=float(y), z=-1.0),
        orientation=T["geometry_msgs/msg/Quaternion"](
            x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3])))
    twist = T["geometry_msgs/msg/Twist"](linear=vec(), angular=vec())
    return T["nav_msgs/msg/Odometry"](
        header=header(ns), child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def write_lateral_run(path: Path, y_offset: float, wind: str | None, seed: int = 1) -> Path:
    """First half rolled 0.02 rad, second half ψ = ψ_r + 0.03 rad with ψ_r = 0.05 sin t;
    y = y_d ± ``y_offset`` (alternating), y_d = 0.5 m from the reference (setpoint y = 0.5)."""
    info = f"scenario: synthetic\nseed: {seed}\n" + (wind or "")
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        gt = writer.add_connection("/stvtol/ground_truth/odom", "nav_msgs/msg/Odometry",
                                   typestore=TS)
        ref = writer.add_connection("/stvtol/controller/reference", "nav_msgs/msg/Odometry",
                                    typestore=TS)
        sp = writer.add_connection("/stvtol/setpoint", "geometry_msgs/msg/PoseStamped",
                                   typestore=TS)
        ri = writer.add_connection("/stvtol/run/info", "std_msgs/msg/String", typestore=TS)
        writer.write(ri, 1, TS.serialize_cdr(T["std_msgs/msg/String"](data=info),
                                             "std_msgs/msg/String"))
        writer.write(sp, 2, TS.serialize_cdr(pose_stamped(0, 0.0, 0.5, -1.0),
                                             "geometry_msgs/msg/PoseStamped"))
        for k in range(N):
            ns = k * DT_NS
            yaw_r = 0.05 * math.sin(k * DT_NS / 1e9)
            first = k < N // 2
            roll, yaw = (0.02, 0.0) if first else (0.0, yaw_r + 0.03)
            y = 0.5 + (y_offset if k % 2 else -y_offset)
            writer.write(gt, 10 + ns, TS.serialize_cdr(
                _odom(ns, y, roll, yaw, "base_link_frd"), "nav_msgs/msg/Odometry"))
            writer.write(ref, 10 + ns, TS.serialize_cdr(
                _odom(ns, 0.5, 0.0, 0.0 if first else yaw_r, "map_ned"),
                "nav_msgs/msg/Odometry"))
    return path


def test_lateral_rmse_of_roll_yaw_and_y(tmp_path):
    bag = write_lateral_run(tmp_path / "a", 0.1, None)
    report = make_report([RunInput(bag, "A")], tmp_path / "out", figures=False)
    (m,) = report.metrics
    assert abs(m["track_phi"] - math.sqrt(0.5) * 0.02) < 1e-9
    assert abs(m["track_psi"] - math.sqrt(0.5) * 0.03) < 1e-9
    assert abs(m["track_Y"] - 0.1) < 1e-9
    assert abs(m["lateral_max_Y"] - 0.1) < 1e-9
    assert report.runs[0].lateral_reference_source == "controller reference"
    assert (tmp_path / "out" / "table5_lateral.csv").is_file()
    assert "Table 5" in (tmp_path / "out" / "report.md").read_text()
    assert report.wind_angle == []  # untagged: no wind-angle view
    assert not (tmp_path / "out" / "hover_vs_wind_angle.csv").exists()


def test_hover_error_vs_wind_angle_groups_seeds_by_model_and_angle(tmp_path):
    inputs = [
        RunInput(write_lateral_run(tmp_path / "f15a", 0.1, "wind: {model: FAWG, angle_deg: 15}",
                                   seed=1), "FAWG 15°"),
        RunInput(write_lateral_run(tmp_path / "f15b", 0.3, "wind: {model: FAWG, angle_deg: 15}",
                                   seed=2), "FAWG 15°"),
        RunInput(write_lateral_run(tmp_path / "f30", 0.2, "wind: {model: FAWG, angle_deg: 30.0}"),
                 "FAWG 30°"),
        RunInput(write_lateral_run(tmp_path / "d0", 0.05, "wind: {model: Dryden, angle_deg: 0}"),
                 "Dryden 0°"),
        RunInput(write_lateral_run(tmp_path / "bad", 0.05, "wind: {model: FAWG, angle_deg: x}"),
                 "untagged"),
    ]
    out = tmp_path / "out"
    report = make_report(inputs, out, figures=True)
    rows = {(r["wind_model"], r["angle_deg"]): r for r in report.wind_angle}
    assert set(rows) == {("Dryden", 0.0), ("FAWG", 15.0), ("FAWG", 30.0)}
    r15 = rows[("FAWG", 15.0)]
    assert r15["runs"] == 2
    # e(t) = ‖p − p_target‖ = |y − 0.5| = the offset at every sample: RMSE = max = offset.
    assert abs(r15["hover_rmse_mean"] - 0.2) < 1e-9
    assert abs(r15["hover_rmse_std"] - np.std([0.1, 0.3], ddof=1)) < 1e-9
    assert abs(rows[("FAWG", 30.0)]["hover_max_mean"] - 0.2) < 1e-9
    assert math.isnan(rows[("FAWG", 30.0)]["hover_rmse_std"])  # one seed
    assert abs(rows[("Dryden", 0.0)]["track_Y_mean"] - 0.05) < 1e-9
    assert (out / "fig12_hover_vs_wind_angle.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "hover_vs_wind_angle.csv").read_text().count("\n") == 4
    markdown = (out / "report.md").read_text()
    assert "## Hover error vs wind angle" in markdown and "| FAWG | 15 | 2 |" in markdown
    assert "FAWG 15°: hover RMSE 0.2000 m" in report.summary()

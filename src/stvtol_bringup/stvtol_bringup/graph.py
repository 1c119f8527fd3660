"""The stvtol node graph: which nodes exist and where their executables and classes live.

ROS-free: names and strings only.
"""

from __future__ import annotations

from dataclasses import dataclass

RUN_INFO = "/stvtol/run/info"


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: ROS name, package, executable and class."""

    name: str
    package: str
    executable: str
    node_class: str  # "module:Class"
    sim_time: bool = True  # use_sim_time (everything but the plant, which owns time)


#: Start order: the recorder first (it must see tick 0), the plant last.
NODES: dict[str, NodeSpec] = {
    spec.name: spec
    for spec in (
        NodeSpec("recorder", "stvtol_bringup", "recorder", "stvtol_bringup.recorder:Recorder"),
        NodeSpec("setpoint", "stvtol_control", "setpoint",
                 "stvtol_control.setpoint_node:SetpointNode"),
        NodeSpec("controller", "stvtol_control", "controller",
                 "stvtol_control.controller_node:ControllerNode"),
        NodeSpec("observer", "stvtol_control", "observer",
                 "stvtol_control.observer_node:ObserverNode"),
        NodeSpec("bridge", "stvtol_mocap_bridge", "bridge",
                 "stvtol_mocap_bridge.bridge_node:MocapBridgeNode"),
        NodeSpec("mocap_emulator", "stvtol_mocap_bridge", "mocap_emulator",
                 "stvtol_mocap_bridge.emulator_node:MocapEmulatorNode"),
        NodeSpec("dryden", "stvtol_wind", "dryden", "stvtol_wind.dryden_node:DrydenNode"),
        NodeSpec("fawg", "stvtol_wind", "fawg", "stvtol_wind.fawg_node:FawgNode"),
        NodeSpec("plant", "stvtol_dynamics", "plant", "stvtol_dynamics.plant_node:PlantNode",
                 sim_time=False),
    )
}

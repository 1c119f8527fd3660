"""The stvtol node graph: which nodes exist, where their executables and classes live, and
which topics each one subscribes to (so the runner can tell when the graph is connected).

ROS-free: names and strings only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

RUN_INFO = "/stvtol/run/info"
GROUND_TRUTH = "/stvtol/ground_truth/odom"
IMU = "/stvtol/imu"
COMMAND = "/stvtol/actuators/command"
PLANT_STATUS = "/stvtol/plant/status"
OBSERVER_STATE = "/stvtol/observer/state"
OBSERVER_DISTURBANCE = "/stvtol/observer/disturbance"

Inputs = Callable[[Mapping[str, Any]], list[str]]


def _plant_inputs(params: Mapping[str, Any]) -> list[str]:
    winds = [*params.get("wind_velocity_topics", []), *params.get("wind_lumped_topics", [])]
    return [COMMAND, *[topic for topic in winds if topic]]


def _bridge_inputs(params: Mapping[str, Any]) -> list[str]:
    topic = params.get("pose_topic") or f"/mocap/{params.get('body_name', 'stvtol')}/pose"
    return [topic, "/clock"] if params.get("use_sim_time") else [topic]


def _odom(params: Mapping[str, Any]) -> str:
    return params.get("odom_topic", "/stvtol/odom")


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: ROS name, package, executable, class and input topics."""

    name: str
    package: str
    executable: str
    node_class: str  # "module:Class"
    inputs: Inputs  # parameters → the topics the node subscribes to
    #: When the runner sets ``use_sim_time``: "always", "realtime" (only in real-time mode) or
    #: "never" (the plant, which owns time, and the nodes that tick on message stamps and never
    #: read their node clock — the mocap emulator, observer and controller: their waits use the
    #: steady clock). Such a node is left on system time: rclpy's TimeSource would otherwise
    #: take every /clock message (one more delivery per tick in that process).
    sim_time: str = "always"
    #: parameters → the topics the node publishes that others of its process take (only the
    #: flight stack's members need it: :func:`expected_subscriptions`).
    outputs: Inputs = lambda p: []

    def use_sim_time(self, realtime: bool) -> bool:
        """Whether this node gets ``use_sim_time: true`` in the given timing mode."""
        return self.sim_time == "always" or (self.sim_time == "realtime" and realtime)


#: Start order: the recorder first (it must see tick 0), the plant last.
NODES: dict[str, NodeSpec] = {
    spec.name: spec
    for spec in (
        # The recorder's inputs are checked separately (every recorded topic).
        NodeSpec("recorder", "stvtol_bringup", "recorder", "stvtol_bringup.recorder:Recorder",
                 lambda p: [RUN_INFO]),
        NodeSpec("setpoint", "stvtol_control", "setpoint",
                 "stvtol_control.setpoint_node:SetpointNode",
                 lambda p: ["/clock"] if p.get("lockstep", True) else [], sim_time="realtime"),
        NodeSpec("controller", "stvtol_control", "controller",
                 "stvtol_control.controller_node:ControllerNode",
                 lambda p: [OBSERVER_STATE, OBSERVER_DISTURBANCE, IMU, _odom(p),
                            "/stvtol/setpoint"], sim_time="never", outputs=lambda p: [COMMAND]),
        NodeSpec("observer", "stvtol_control", "observer",
                 "stvtol_control.observer_node:ObserverNode",
                 lambda p: [IMU, _odom(p), COMMAND], sim_time="never",
                 outputs=lambda p: [OBSERVER_STATE, OBSERVER_DISTURBANCE]),
        NodeSpec("bridge", "stvtol_mocap_bridge", "bridge",
                 "stvtol_mocap_bridge.bridge_node:MocapBridgeNode", _bridge_inputs,
                 outputs=lambda p: [_odom(p)]),
        NodeSpec("mocap_emulator", "stvtol_mocap_bridge", "mocap_emulator",
                 "stvtol_mocap_bridge.emulator_node:MocapEmulatorNode", lambda p: [GROUND_TRUTH],
                 sim_time="never"),
        NodeSpec("dryden", "stvtol_wind", "dryden", "stvtol_wind.dryden_node:DrydenNode",
                 lambda p: [GROUND_TRUTH]),
        NodeSpec("fawg", "stvtol_wind", "fawg", "stvtol_wind.fawg_node:FawgNode",
                 lambda p: [GROUND_TRUTH]),
        NodeSpec("plant", "stvtol_dynamics", "plant", "stvtol_dynamics.plant_node:PlantNode",
                 _plant_inputs, sim_time="never"),
    )
}


PLANT_OUTPUTS = ("/clock", GROUND_TRUTH, IMU, "/stvtol/ground_truth/disturbance")

#: The flight stack: the nodes a vehicle's companion computer runs, always one process (one
#: ``flight_stack`` process, or their share of a composed graph) whose nodes hand their topics
#: to each other inside it (:mod:`stvtol_common.intra_process`); in registry order, the order
#: they are built in.
FLIGHT_STACK = tuple(name for name in NODES if name in ("controller", "observer", "bridge"))
FLIGHT_STACK_PROCESS = "flight_stack"


def flight_stack_members(parameters: Mapping[str, Any]) -> list[str]:
    """The flight-stack nodes a plan has (its ``parameters`` by node), in build order."""
    return [name for name in FLIGHT_STACK if name in parameters]


def process_of(name: str) -> str:
    """The process a node runs in: ``flight_stack`` for the flight stack, else its own."""
    return FLIGHT_STACK_PROCESS if name in FLIGHT_STACK else name


def processes(parameters: Mapping[str, Any]) -> list[str]:
    """The processes a plan runs, in start order: its nodes' (``parameters`` in registry
    order), the flight stack at its first member's place."""
    return list(dict.fromkeys(process_of(name) for name in parameters))


def _node_inputs(name: str, params: Mapping[str, Any]) -> list[str]:
    inputs = list(NODES[name].inputs(params))
    if params.get("use_sim_time") and "/clock" not in inputs:
        inputs.append("/clock")  # rclpy's TimeSource
    return inputs


def expected_subscriptions(parameters: Mapping[str, Mapping[str, Any]]) -> set[tuple[str, str]]:
    """Every (topic, node) DDS subscription the planned nodes make, from their parameters (a
    node with ``use_sim_time`` also subscribes to ``/clock``; the recorder to every plant
    output). The flight stack's members subscribe over DDS only to topics none of them
    publishes, each once, on the first member (registry order) that takes it."""
    members = flight_stack_members(parameters)
    local = {topic for name in members for topic in NODES[name].outputs(parameters[name])}
    pairs = set()
    owned: set[str] = set()
    for name in [name for name in NODES if name in parameters]:
        for topic in _node_inputs(name, parameters[name]):
            if name not in members:
                pairs.add((topic, name))
            elif topic not in local and topic not in owned:
                owned.add(topic)
                pairs.add((topic, name))
    if "recorder" in parameters:
        pairs |= {(topic, "recorder") for topic in PLANT_OUTPUTS}
    return pairs


def reader_counts(parameters: Mapping[str, Mapping[str, Any]]) -> dict[str, int]:
    """How many of the planned nodes subscribe to each topic (:func:`expected_subscriptions`):
    every node's ``expected_readers``, which holds a publisher's first sample until they have
    all matched (:class:`stvtol_common.node.StvtolNode`)."""
    counts: dict[str, int] = {}
    for topic, _ in expected_subscriptions(parameters):
        counts[topic] = counts.get(topic, 0) + 1
    return dict(sorted(counts.items()))


def plant_reader_counts(parameters: Mapping[str, Mapping[str, Any]]) -> dict[str, int]:
    """How many matched readers each plant output must have before tick 0 (the plant checks
    its own publishers' matches, which — unlike the graph view — proves delivery)."""
    counts = reader_counts(parameters)
    return {topic: counts[topic] for topic in PLANT_OUTPUTS if topic in counts}

"""The flight stack — mocap bridge, observer and controller — as one process (docs/design.md §4).

The nodes a vehicle's companion computer runs, in the process set it would run them in: one
process, one executor, the topics between them (odometry, the observer's state and disturbance,
the actuator command) handed over inside the process (:mod:`stvtol_common.intra_process`) and
still published over DDS for the plant, the recorder and any other reader. Only the pose, the
IMU, the setpoint (and ``/clock`` for a node on sim time) arrive over DDS, each once; the
actuator command is written to DDS first, the members' other topics after it. The graph
runner always runs the flight stack this way; each node also runs alone (``ros2 run
stvtol_control observer`` …).

    ros2 run stvtol_bringup flight_stack [bridge] [observer] [controller] \\
        --ros-args --params-file bridge.yaml --params-file observer.yaml \\
        --params-file controller.yaml

The node names choose the members (default: all three); each takes its section of the params
files, as a node of its own would.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any

from stvtol_bringup.graph import COMMAND, FLIGHT_STACK, NODES
from stvtol_common.entry import run_node
from stvtol_common.intra_process import IntraProcess

#: The flight stack's output the rest of the graph waits for within a tick (the plant steps on
#: it): written to DDS the moment the controller publishes it. The members' other topics are
#: written once the tick's hand-over is complete (:mod:`stvtol_common.intra_process`).
PROMPT_TOPICS = frozenset({COMMAND})


def node_class(name: str) -> type:
    """The class of the graph's node ``name`` (its registry entry, "module:Class")."""
    module_name, class_name = NODES[name].node_class.split(":")
    return getattr(importlib.import_module(module_name), class_name)


def build(members: Sequence[str], node_arguments: dict[str, dict[str, Any]] | None = None
          ) -> list[Any]:
    """Construct ``members`` (in :data:`FLIGHT_STACK` order) with one :class:`IntraProcess`
    and connect it; ``node_arguments``: extra constructor arguments per node (a composed
    graph's context and ``cli_args``). A member that fails to construct destroys the others
    and re-raises."""
    unknown = sorted(set(members) - set(FLIGHT_STACK))
    if unknown:
        raise ValueError(f"not flight-stack nodes: {unknown} (expected some of "
                         f"{list(FLIGHT_STACK)})")
    intra = IntraProcess(prompt_topics=PROMPT_TOPICS)
    nodes: list[Any] = []
    try:
        for name in [n for n in FLIGHT_STACK if n in members]:
            nodes.append(node_class(name)(intra_process=intra,
                                          **(node_arguments or {}).get(name, {})))
        intra.connect()
    except BaseException:
        for node in nodes:
            node.destroy_node()
        raise
    return nodes


def main(argv: Sequence[str] | None = None) -> int:
    """``flight_stack [members] --ros-args …``: spin the members until the run ends."""
    args = list(sys.argv if argv is None else argv)
    split = args.index("--ros-args") if "--ros-args" in args else len(args)
    members = args[1:split] or list(FLIGHT_STACK)
    return run_node(lambda: build(members), [args[0], *args[split:]])


if __name__ == "__main__":
    raise SystemExit(main())

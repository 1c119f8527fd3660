"""The graph runner's own ROS node: the start gate, ``/stvtol/run/info`` and progress.

The start gate holds the run until the whole graph is connected — every node of the plan is
on the graph with every subscription its parameters imply (:func:`expected_subscriptions`), the
recorder subscribes to every recorded topic that has a publisher, and the set of (topic,
subscriber) pairs has been stable for ``settle_s`` (2 s: the graph view can run ahead of the
DDS endpoint matching on a loaded machine, and a publisher that has not matched its reader yet
would lose tick 0; the plant's own outputs are checked on matched readers) — then publishes
the run info (transient local). The plant, started with ``wait_for_run_info``, emits tick 0
only then, so no node misses a tick. Before the release every publisher/subscription pair is
checked for QoS compatibility (the nodes carry no QoS event handlers, see
:mod:`stvtol_common.node`). Progress (sim time from the plant's status, real-time factor) is
drawn with tqdm.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSCompatibility, qos_check_compatible
from std_msgs.msg import String
from tqdm import tqdm

from stvtol_bringup.contract import DEFAULT_PREFIXES, wanted
from stvtol_bringup.graph import PLANT_STATUS, RUN_INFO, expected_subscriptions
from stvtol_common.node import StvtolNode
from stvtol_common.qos import latched_qos, lockstep_qos
from stvtol_common.timing import stamp_to_seconds


class RunnerNode(StvtolNode):
    """Gate, run info and progress bar for one run."""

    def __init__(self, parameters: Mapping[str, Mapping[str, Any]], run_info: dict,
                 duration_s: float, show_progress: bool = True, settle_s: float = 2.0,
                 progress_label: str | None = None, progress_position: int | None = None,
                 **kwargs: object) -> None:
        # Runs side by side in one process (progress rows) need distinct names: rcl keeps one
        # /rosout publisher per node name and process.
        super().__init__("stvtol_sim" if progress_position is None
                         else f"stvtol_sim_{progress_position}", **kwargs)
        self.expected_nodes = set(parameters)
        self.expected_pairs = expected_subscriptions(parameters)
        self.run_info_text = yaml.safe_dump(run_info, sort_keys=True)
        self.settle_s = settle_s
        self.duration_s = duration_s
        self.info_pub = self.create_publisher(String, RUN_INFO, latched_qos())
        self.released = False
        self.sim_time = 0.0
        self.wall_start: float | None = None
        self._last_pairs: frozenset | None = None
        self._stable_since = time.monotonic()
        # progress_label/position: one bar per row when several runs go at once.
        self.bar = tqdm(total=round(duration_s, 3), unit="sim s", disable=not show_progress,
                        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}{postfix}]",
                        dynamic_ncols=True, mininterval=0.25, desc=progress_label,
                        position=progress_position, leave=progress_position is None)
        # Progress from the plant's status (every status_period_s of sim time, and at the end),
        # not from /clock: one message per sim second instead of one per tick.
        self.create_subscription(DiagnosticArray, PLANT_STATUS, self._on_plant_status,
                                 lockstep_qos(100))

    # -- start gate ------------------------------------------------------------------------
    def missing(self) -> list[str]:
        """What still keeps the graph from being connected (empty when it is)."""
        present = {name for name, _ in self.get_node_names_and_namespaces()}
        missing = [f"node '{n}' not on the graph" for n in sorted(self.expected_nodes - present)]
        if missing:
            return missing
        pairs = set()
        for topic, _types in self.get_topic_names_and_types():
            subscribers = {info.node_name for info in self.get_subscriptions_info_by_topic(topic)}
            pairs.update((topic, node) for node in subscribers)
            recorded = "recorder" in self.expected_nodes and wanted(topic, [RUN_INFO],
                                                                    DEFAULT_PREFIXES)
            publishers = {info.node_name for info in self.get_publishers_info_by_topic(topic)}
            if recorded and publishers - {"recorder"} and "recorder" not in subscribers:
                missing.append(f"recorder not yet subscribed to {topic}")
        missing += [f"'{node}' not yet subscribed to {topic}"
                    for topic, node in sorted(self.expected_pairs - pairs)]
        frozen = frozenset(pairs)
        if frozen != self._last_pairs:
            self._last_pairs = frozen
            self._stable_since = time.monotonic()
        if time.monotonic() - self._stable_since < self.settle_s:
            missing.append("graph still changing")
        return missing

    def incompatible(self) -> list[str]:
        """Publisher/subscription pairs whose QoS can never match, named (empty when none).

        The nodes create their endpoints without rclpy's default QoS event handlers
        (:mod:`stvtol_common.node`), so the gate checks every pair once before tick 0.
        """
        problems = []
        for topic, _types in self.get_topic_names_and_types():
            readers = self.get_subscriptions_info_by_topic(topic)
            for writer in self.get_publishers_info_by_topic(topic):
                for reader in readers:
                    check = qos_check_compatible(writer.qos_profile, reader.qos_profile)
                    if check[0] == QoSCompatibility.ERROR:
                        problems.append(f"{topic}: '{reader.node_name}' cannot receive from "
                                        f"'{writer.node_name}' (QoS: {check[1]})")
        return problems

    def release(self) -> None:
        """Publish the run info: the plant starts."""
        self.info_pub.publish(String(data=self.run_info_text))
        self.released = True
        self.wall_start = time.monotonic()

    # -- progress --------------------------------------------------------------------------
    def _on_plant_status(self, message: DiagnosticArray) -> None:
        self.sim_time = max(self.sim_time, stamp_to_seconds(message.header.stamp))
        if self.wall_start is None:
            return
        shown = round(min(self.sim_time, self.duration_s), 3)
        if shown - self.bar.n >= 0.25 or shown >= self.duration_s:
            self.bar.set_postfix_str(f"RTF {self.real_time_factor():.2f}", refresh=False)
            self.bar.update(shown - self.bar.n)

    def real_time_factor(self) -> float:
        """Sim seconds per wall second since tick 0."""
        if self.wall_start is None:
            return 0.0
        return self.sim_time / max(time.monotonic() - self.wall_start, 1e-9)

    def close(self) -> None:
        """Finish the progress bar."""
        self.bar.close()

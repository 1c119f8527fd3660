"""``stvtol-sim replay``: a recorded run's measurements, tick by tick, into observer nodes.

    stvtol-sim replay BAG [--observer scfo leso lesof] [--omega-o W …] [--out DIR]

The measured streams of the bag — ``/stvtol/odom``, ``/stvtol/imu``,
``/stvtol/actuators/command`` and ``/clock``, as the recorded CDR bytes — are published in
lockstep (docs/design.md §4) into one real :class:`~stvtol_control.observer_node.ObserverNode`
per requested observer, all in this process on one executor (like ``stvtol-sim run
--composed``) and over DDS in a ROS domain of their own. Tick k sends the ``/clock`` of t_k,
the odometry the observer's schedule delivers at tick k (capture stamp t_{k−ℓ}, ℓ =
``odom_latency_ticks``), the command stamped t_{k−1} and the IMU sample stamped t_k, then
waits until every observer has published its state and disturbance of tick k: each observer
sees exactly what it saw in the recorded lockstep run, in the same order, so replaying a run
through its own observer with its own parameters reproduces the recorded ``/stvtol/observer/*``
payloads byte for byte (tested). A PID run does not close the loop through the observer, and
a real-time run (``--realtime``: stamps on the tick grid, samples taken as they arrived) is
replayed in lockstep all the same, so their recorded estimates depend on the arrival order of
the original run and need not match. Stamps off the tick grid (a flight recorded by another
stack) are refused.

Each observer starts from the run's own observer parameters (``params/observer.yaml`` of the
run directory — exactly what the node was started with — else the run info recorded in the
bag) with ``kind`` and, when given, ``omega_o`` [rad/s] replaced; its outputs are remapped to
``/replay/<label>/observer/{state,disturbance,status}`` (label = the kind, ``<kind>_w<ω_o>``
when ``--omega-o`` is given). ``--omega-o`` takes one value for every observer or one per
observer.

Output ``DIR`` (default ``<run dir>/replay``, next to the run's ``bag/``):

* ``bag/`` — rosbag2/MCAP (:class:`~stvtol_bringup.bag_writer.BagWriter`): the estimates as
  published (raw CDR), log time = header stamp [sim ns]; ``custom_data["stvtol/replay_info"]``
  names the source bag and each observer's parameters;
* ``params/<node>.yaml`` — exactly what each replay observer was started with;
* ``report.md`` and ``metrics.yaml`` — :mod:`stvtol_bringup.replay_report`.

The directory is built under a temporary name and renamed when complete, so a failed replay
leaves nothing half-written (an earlier replay in ``DIR`` is replaced only on success). An
expected odometry sample that is missing from the bag (a mocap dropout) costs the observer's
``odom_wait_timeout_s`` of wall time, as it did in the run.
"""

from __future__ import annotations

import os
import shutil
import struct
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from stvtol_bringup.bag_writer import BagWriter, qos_dict
from stvtol_bringup.playback import BagOpenError, BagSource
from stvtol_bringup.ros_types import import_message_type
from stvtol_common.domain import reserve_domain_id
from stvtol_common.node import StvtolNode
from stvtol_common.qos import lockstep_qos

NS = 1_000_000_000
CLOCK = "/clock"
ODOM = "/stvtol/odom"
IMU = "/stvtol/imu"
COMMAND = "/stvtol/actuators/command"
#: The measured streams a replay feeds, and the type each must have.
REQUIRED_TOPICS: dict[str, str] = {
    ODOM: "nav_msgs/msg/Odometry",
    IMU: "sensor_msgs/msg/Imu",
    COMMAND: "sensor_msgs/msg/JointState",
    CLOCK: "rosgraph_msgs/msg/Clock",
}
#: The observer's outputs: suffix → (recorded topic, type).
OUTPUTS: dict[str, tuple[str, str]] = {
    "state": ("/stvtol/observer/state", "nav_msgs/msg/Odometry"),
    "disturbance": ("/stvtol/observer/disturbance", "geometry_msgs/msg/AccelStamped"),
    "status": ("/stvtol/observer/status", "diagnostic_msgs/msg/DiagnosticArray"),
}
#: Marker file of a replay output directory (what may be replaced by a new replay).
MARKER = "replay.yaml"
#: Wall time [s] for the replay graph to connect before tick 0.
CONNECT_TIMEOUT_S = 30.0
#: Wall time [s] a tick may take beyond the observers' own wait timeouts.
TICK_MARGIN_S = 10.0
#: Wall time [s] spun after the last tick so that the last status arrays are recorded.
DRAIN_S = 0.3


class ReplayError(Exception):
    """A replay cannot be done; the message says why (printed as ``error: …``)."""


def cdr_stamp_ns(data: bytes) -> int:
    """The leading ``builtin_interfaces/Time`` of a CDR payload [ns]: the header stamp of a
    stamped message, the time of a ``rosgraph_msgs/Clock`` (sec int32, nanosec uint32 after the
    4-byte encapsulation header, little or big endian)."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f"not a plain CDR payload (encapsulation {bytes(data[:2]).hex()})")
    sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return sec * NS + nanosec


# -- the bag ---------------------------------------------------------------------------------
def resolve_bag(path: Path) -> tuple[Path, Path | None]:
    """(bag directory, run directory or None): ``path`` is the bag (``metadata.yaml``) or a run
    directory holding ``bag/``; the run directory is the bag's parent when that holds
    ``params/``."""
    if not path.exists():
        raise ReplayError(f"{path}: no such bag directory")
    if not (path / "metadata.yaml").is_file() and (path / "bag" / "metadata.yaml").is_file():
        path = path / "bag"
    run_dir = path.parent if (path.parent / "params").is_dir() else None
    return path, run_dir


def source_observer_parameters(bag: Path, run_dir: Path | None) -> tuple[dict[str, Any], str]:
    """The recorded run's observer parameters and where they came from: the run directory's
    ``params/observer.yaml``, else the run info in the bag's ``metadata.yaml``."""
    if run_dir is not None and (run_dir / "params" / "observer.yaml").is_file():
        path = run_dir / "params" / "observer.yaml"
        try:
            loaded = yaml.safe_load(path.read_text())
            parameters = loaded["observer"]["ros__parameters"]
        except (OSError, yaml.YAMLError, KeyError, TypeError) as error:
            raise ReplayError(f"{path}: not an observer parameters file ({error})") from None
        if not isinstance(parameters, dict):
            raise ReplayError(f"{path}: observer ros__parameters is not a mapping")
        return dict(parameters), str(path)
    try:
        metadata = yaml.safe_load((bag / "metadata.yaml").read_text())
        text = metadata["rosbag2_bagfile_information"]["custom_data"]["stvtol/run_info"]
        parameters = yaml.safe_load(text)["parameters"]["observer"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        parameters = None
    if not isinstance(parameters, dict):
        raise ReplayError(f"{bag}: the observer parameters of the run are unknown (no "
                          "params/observer.yaml beside the bag and no observer in its run info)")
    return dict(parameters), f"{bag}/metadata.yaml (run info)"


@dataclass
class ReplayInputs:
    """The bag's measured streams per tick (raw CDR) and the ticks to replay (0 … n − 1)."""

    bag: Path
    period_ns: int
    ticks: int
    imu: dict[int, bytes] = field(default_factory=dict)
    command: dict[int, bytes] = field(default_factory=dict)
    clock: dict[int, bytes] = field(default_factory=dict)
    #: tick → the odometry samples published to the observer at that tick (capture order)
    odom: dict[int, list[bytes]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)


def _open(bag: Path) -> BagSource:
    try:
        return BagSource(bag)
    except BagOpenError as error:
        raise ReplayError(str(error)) from None


def check_topics(source: BagSource) -> dict[str, int]:
    """Message counts of the :data:`REQUIRED_TOPICS`; raises ReplayError naming every one
    that is missing (or empty), or recorded with another type."""
    types = {c.topic: c.msgtype for c in source.reader.connections}
    counts: dict[str, int] = {}
    for connection in source.reader.connections:
        counts[connection.topic] = counts.get(connection.topic, 0) + connection.msgcount
    missing = [t for t in REQUIRED_TOPICS if not counts.get(t)]
    if missing:
        present = sorted(t for t in types if counts.get(t))
        raise ReplayError(f"{source.path}: cannot replay: missing topic(s) "
                          f"{', '.join(missing)} (a replay needs {', '.join(REQUIRED_TOPICS)}; "
                          f"the bag has {', '.join(present) or 'no messages'})")
    wrong = [f"{t} is {types[t]}, not {m}" for t, m in REQUIRED_TOPICS.items()
             if types[t] != m]
    if wrong:
        raise ReplayError(f"{source.path}: cannot replay: {'; '.join(wrong)}")
    return {t: counts[t] for t in REQUIRED_TOPICS}


def load_inputs(bag: Path, control_rate_hz: float, latency_ticks: int) -> ReplayInputs:
    """Read the measured streams of ``bag``; raises ReplayError naming what is missing or
    unusable (topics, off-grid or missing IMU ticks)."""
    source = _open(bag)
    try:
        counts = check_topics(source)
        period_ns = round(NS / control_rate_hz)
        inputs = ReplayInputs(bag, period_ns, 0, counts={t: counts[t] for t in REQUIRED_TOPICS})
        odometry: list[tuple[int, bytes]] = []
        selected = [c for c in source.reader.connections if c.topic in REQUIRED_TOPICS]
        for connection, _, raw in source.reader.messages(connections=selected):
            data = bytes(raw)
            try:
                stamp = cdr_stamp_ns(data)
            except (ValueError, struct.error) as error:
                raise ReplayError(f"{bag}: a {connection.topic} message has no readable stamp: "
                                  f"{error}") from None
            tick, off_grid = divmod(stamp, period_ns)
            if connection.topic == ODOM:
                odometry.append((stamp, data))
            elif connection.topic == IMU:
                if off_grid:
                    raise ReplayError(
                        f"{bag}: cannot replay: {IMU} stamp {stamp} ns is not on the "
                        f"{control_rate_hz:g} Hz tick grid (a replay needs a lockstep "
                        "recording, docs/design.md §4)")
                if tick in inputs.imu:
                    raise ReplayError(f"{bag}: cannot replay: two {IMU} samples of tick {tick}")
                inputs.imu[tick] = data
            elif not off_grid:
                (inputs.command if connection.topic == COMMAND else inputs.clock)[tick] = data
    except (OSError, ValueError, KeyError) as error:
        raise ReplayError(f"{bag}: unreadable bag ({type(error).__name__}: {error})") from None
    finally:
        source.close()
    gaps = [k for k in range(len(inputs.imu)) if k not in inputs.imu]
    if gaps:
        raise ReplayError(f"{bag}: cannot replay: {IMU} has no sample of tick {gaps[0]} (a "
                          "replay needs every tick from 0 on, as the observer processes them "
                          "in order)")
    inputs.ticks = len(inputs.imu)
    for stamp, data in sorted(odometry, key=lambda item: item[0]):
        tick = -(-stamp // period_ns) + latency_ticks  # the tick it was delivered at
        if tick < inputs.ticks:
            inputs.odom.setdefault(tick, []).append(data)
    return inputs


# -- the observers ---------------------------------------------------------------------------
@dataclass(frozen=True)
class ReplayObserver:
    """One observer node of a replay: label, kind, its parameters, node name and topics."""

    label: str
    kind: str
    parameters: dict[str, Any]

    @property
    def node_name(self) -> str:
        """ROS node name (``observer_<label>``)."""
        return f"observer_{self.label}"

    def topic(self, output: str) -> str:
        """Where ``output`` (state, disturbance, status) goes: ``/replay/<label>/observer/…``."""
        return f"/replay/{self.label}/observer/{output}"


def observer_label(kind: str, omega: float | None) -> str:
    """``kind``, or ``<kind>_w<ω_o>`` (``.`` as ``p``) when ω_o is given."""
    return kind if omega is None else f"{kind}_w{omega:g}".replace(".", "p").replace("-", "m")


def plan_observers(source: Mapping[str, Any], kinds: Sequence[str],
                   omegas: Sequence[float] | None) -> list[ReplayObserver]:
    """The replay's observers: the source parameters with ``kind``/``omega_o`` replaced,
    ``lockstep`` on, and ``expected_readers`` set to the replay's one reader per output."""
    if omegas and len(omegas) not in (1, len(kinds)):
        raise ReplayError(f"--omega-o takes one value or one per observer ({len(kinds)}), "
                          f"got {len(omegas)}")
    per_observer = [None] * len(kinds) if not omegas else (
        list(omegas) * len(kinds) if len(omegas) == 1 else list(omegas))
    observers: list[ReplayObserver] = []
    for kind, omega in zip(kinds, per_observer, strict=True):
        label = observer_label(kind, omega)
        if any(o.label == label for o in observers):
            raise ReplayError(f"observer '{label}' requested twice")
        parameters = dict(source)
        parameters["kind"] = kind
        if omega is not None:
            parameters["omega_o"] = float(omega)
        parameters["lockstep"] = True
        observer = ReplayObserver(label, kind, parameters)
        parameters["expected_readers"] = [f"{observer.topic(o)}:1" for o in OUTPUTS]
        observers.append(observer)
    return observers


def write_parameter_files(observers: Sequence[ReplayObserver], directory: Path) -> dict[str, Path]:
    """``<node>.yaml`` (ros__parameters) per observer; returns label → path."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for observer in observers:
        path = directory / f"{observer.node_name}.yaml"
        path.write_text(yaml.safe_dump({observer.node_name: {
            "ros__parameters": observer.parameters}}, sort_keys=True))
        paths[observer.label] = path
    return paths


# -- running ---------------------------------------------------------------------------------
@dataclass
class ReplayResult:
    """What a replay produced: messages per recorded topic, wall time [s]."""

    counts: dict[str, int]
    wall_time_s: float


def run_replay(inputs: ReplayInputs, observers: Sequence[ReplayObserver],
               parameter_files: Mapping[str, Path], bag_dir: Path,
               replay_info: Mapping[str, Any], show_progress: bool = False) -> ReplayResult:
    """Feed ``inputs`` tick by tick into the observers and record their outputs into
    ``bag_dir``; raises ReplayError when a node refuses its parameters or stops answering."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    reservation = None
    if "ROS_DOMAIN_ID" in os.environ:
        domain_id = int(os.environ["ROS_DOMAIN_ID"])
    else:
        reservation = reserve_domain_id()
        domain_id = reservation.domain_id
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    started = time.monotonic()
    nodes: list[Any] = []
    writer = BagWriter(bag_dir)
    writer.set_custom_data("stvtol/replay_info", yaml.safe_dump(dict(replay_info),
                                                                sort_keys=True))
    try:
        executor = SingleThreadedExecutor(context=context)
        driver = ReplayDriver(observers, writer, context=context)
        nodes.append(driver)
        executor.add_node(driver)
        for observer in observers:
            node = _make_observer(context, observer, parameter_files[observer.label])
            nodes.append(node)
            executor.add_node(node)
        _connect(executor, driver, observers)
        _drive(executor, driver, inputs, observers, show_progress)
        drain_until = time.monotonic() + DRAIN_S
        while time.monotonic() < drain_until:
            executor.spin_once(timeout_sec=0.02)
        counts = {topic: record.message_count for topic, record in writer.topics.items()}
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        nodes.clear()
        executor.shutdown()
    finally:
        for node in nodes:
            node.destroy_node()
        writer.close()
        rclpy.shutdown(context=context)
        if reservation is not None:
            reservation.release()
    return ReplayResult(counts, time.monotonic() - started)


def _make_observer(context: Any, observer: ReplayObserver, parameter_file: Path) -> Any:
    from stvtol_control.observer_node import ObserverNode

    remaps = [arg for output, (recorded, _) in OUTPUTS.items()
              for arg in ("-r", f"{recorded}:={observer.topic(output)}")]
    try:
        return ObserverNode(context=context, cli_args=[
            "--ros-args", "-r", f"__node:={observer.node_name}", *remaps,
            "--params-file", str(parameter_file)])
    except ValueError as error:  # ParameterError, ObserverStabilityError
        raise ReplayError(f"observer '{observer.label}' refused its parameters: {error}") \
            from None


class ReplayDriver(StvtolNode):
    """The replay's own node: publishes the recorded inputs, records the observers' outputs
    (raw) into the bag and counts the estimates per (label, output)."""

    def __init__(self, observers: Sequence[ReplayObserver], writer: BagWriter,
                 **kwargs: Any) -> None:
        super().__init__("stvtol_replay", **kwargs)
        self.writer = writer
        self.estimates: dict[tuple[str, str], int] = {}  # (label, output) → messages
        self.inputs = {topic: self.create_publisher(import_message_type(msgtype), topic,
                                                    lockstep_qos())
                       for topic, msgtype in REQUIRED_TOPICS.items()}
        self.outputs = []
        for observer in observers:
            for output, (_, msgtype) in OUTPUTS.items():
                topic = observer.topic(output)
                channel = writer.add_topic(topic, msgtype, [qos_dict()])
                self.outputs.append(self.create_subscription(
                    import_message_type(msgtype), topic,
                    self._recording(channel, (observer.label, output)), lockstep_qos(),
                    raw=True))

    def _recording(self, channel: int, key: tuple[str, str]) -> Callable[[bytes], None]:
        def on_message(data: bytes) -> None:
            self.writer.write(channel, cdr_stamp_ns(data), data)
            self.estimates[key] = self.estimates.get(key, 0) + 1

        return on_message


def _connect(executor: Any, driver: ReplayDriver, observers: Sequence[ReplayObserver]) -> None:
    """Spin until every observer has matched the driver's inputs and the driver every
    observer's outputs (tick 0 must not be lost)."""
    clock_readers = sum(bool(o.parameters.get("use_sim_time")) for o in observers)
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while True:
        missing = [topic for topic, publisher in driver.inputs.items()
                   if publisher.get_subscription_count()
                   < (clock_readers if topic == CLOCK else len(observers))]
        missing += [s.topic_name for s in driver.outputs if s.get_publisher_count() < 1]
        if not missing:
            return
        if time.monotonic() > deadline:
            raise ReplayError(f"replay graph not connected after {CONNECT_TIMEOUT_S:g} s: "
                              f"{', '.join(missing[:6])}")
        executor.spin_once(timeout_sec=0.05)


def _drive(executor: Any, driver: ReplayDriver, inputs: ReplayInputs,
           observers: Sequence[ReplayObserver], show_progress: bool) -> None:
    from tqdm import tqdm

    publish = {topic: publisher.publish for topic, publisher in driver.inputs.items()}
    tick_timeout = TICK_MARGIN_S + max(
        float(o.parameters.get("odom_wait_timeout_s", 0.2))
        + float(o.parameters.get("command_wait_timeout_s", 0.5)) for o in observers)
    waited_for = [(o.label, output) for o in observers for output in ("state", "disturbance")]
    bar = tqdm(total=inputs.ticks, unit="tick", disable=not show_progress, mininterval=0.5,
               desc="replay", leave=False)
    try:
        for tick in range(inputs.ticks):
            if tick in inputs.clock:
                publish[CLOCK](inputs.clock[tick])
            for data in inputs.odom.get(tick, ()):
                publish[ODOM](data)
            if tick - 1 in inputs.command:
                publish[COMMAND](inputs.command[tick - 1])
            publish[IMU](inputs.imu[tick])
            deadline = time.monotonic() + tick_timeout
            while any(driver.estimates.get(key, 0) <= tick for key in waited_for):
                if time.monotonic() > deadline:
                    late = sorted({label for label, output in waited_for
                                   if driver.estimates.get((label, output), 0) <= tick})
                    raise ReplayError(f"tick {tick}: no estimate from observer(s) "
                                      f"{', '.join(late)} within {tick_timeout:g} s")
                try:
                    executor.spin_once(timeout_sec=0.05)
                except Exception as error:  # noqa: BLE001 - a node failed: say which tick
                    raise ReplayError(f"tick {tick}: a replay node failed: "
                                      f"{type(error).__name__}: {error}") from None
            bar.update(1)
    finally:
        bar.close()


# -- the command -----------------------------------------------------------------------------
def default_output(bag: Path) -> Path:
    """``<run dir>/replay`` for a run's ``bag/``, else ``<bag>_replay`` beside the bag."""
    return bag.parent / "replay" if bag.name == "bag" else bag.parent / f"{bag.name}_replay"


def replay(bag_path: Path, kinds: Sequence[str], omegas: Sequence[float] | None = None,
           out: Path | None = None, show_progress: bool = False) -> Path:
    """Replay ``bag_path`` into the observers ``kinds`` and write ``out``; returns ``out``.

    Raises ReplayError (bad input, a refused parameter, a stalled node); then nothing is left
    of ``out`` but what was there before.
    """
    from stvtol_bringup.replay_report import write_report

    bag, run_dir = resolve_bag(bag_path)
    source = _open(bag)
    try:
        check_topics(source)  # first: a bag that cannot be replayed is refused for that
    finally:
        source.close()
    source_parameters, source_where = source_observer_parameters(bag, run_dir)
    observers = plan_observers(source_parameters, kinds, omegas)
    rate = float(source_parameters.get("control_rate_hz", 200.0))
    latency = int(source_parameters.get("odom_latency_ticks", 0))
    inputs = load_inputs(bag, rate, latency)
    out = out if out is not None else default_output(bag)
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                                and not (out / MARKER).is_file())):
        raise ReplayError(f"{out}: exists and is not an earlier replay; not overwriting "
                          "(choose another --out)")
    if out.resolve() == bag.resolve() or bag.resolve().is_relative_to(out.resolve()):
        raise ReplayError(f"{out}: would replace the bag being replayed")
    partial = out.parent / f".{out.name}.partial-{os.getpid()}"
    if partial.exists():
        shutil.rmtree(partial)
    try:
        partial.mkdir(parents=True)
        files = write_parameter_files(observers, partial / "params")
        info = {"source_bag": str(bag), "source_parameters": source_where,
                "ticks": inputs.ticks, "control_rate_hz": rate,
                "observers": {o.label: {"node": o.node_name, "kind": o.kind,
                                        "topics": {k: o.topic(k) for k in OUTPUTS},
                                        "parameters": o.parameters} for o in observers}}
        (partial / MARKER).write_text(yaml.safe_dump(info, sort_keys=False))
        result = run_replay(inputs, observers, files, partial / "bag", info, show_progress)
        write_report(partial, bag, inputs, observers, source_parameters, result)
        if out.exists():
            shutil.rmtree(out)
        partial.rename(out)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return out


def replay_command(args: Any) -> int:
    """``stvtol-sim replay``: exit 0 with the report's summary, 1 with ``error: …``."""
    from stvtol_analysis.errors import AnalysisInputError

    kinds = args.observer or ["scfo", "leso", "lesof"]
    try:
        out = replay(args.bag, kinds, args.omega_o, args.out,
                     show_progress=sys.stderr.isatty())
    except (ReplayError, AnalysisInputError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C); nothing written", file=sys.stderr)
        return 130
    print((out / "summary.txt").read_text(), end="")
    print(f"report: {out / 'report.md'}")
    return 0

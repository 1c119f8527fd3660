"""Real time (``lockstep: false``): the observer and the controller hold a tick for the odometry
the mocap schedule expects (docs/design.md §4), and a tick whose capture never comes goes on
once the wait is over. The samples are handed to the nodes' subscription callbacks as CDR, in
the order a real-time tick delivers them (the IMU before the capture it waits for)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.parameter import Parameter

from stvtol_common import wire
from stvtol_common.frames import BASE_LINK_FRD, MAP_NED
from stvtol_common.timing import TickClock
from stvtol_control.controller_node import ControllerNode
from stvtol_control.messages import ControlEncoders
from stvtol_control.observer_node import ObserverNode

pytestmark = pytest.mark.ros
CLOCK = TickClock(200.0)
HOVER = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))


def _params(**values: object) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in values.items()]


def _callbacks(node: object) -> dict[str, object]:
    node.expected_readers = dict  # no reader will come: the first publish need not wait
    return {s.topic_name: s.callback for s in node.subscriptions}


def _imu(tick: int) -> bytes:
    return wire.encode(wire.imu(CLOCK.stamp(tick), BASE_LINK_FRD, (0.0, 0.0, 0.0),
                                (0.0, 0.0, -9.81), np.zeros(9), np.zeros(9)))


def _odometry(tick: int) -> bytes:
    return wire.OdometryEncoder(MAP_NED, BASE_LINK_FRD).encode(
        tick * CLOCK.period_ns, (0.0, 0.0, -1.0), HOVER, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def _controller_inputs(calls: dict[str, object], tick: int, imu: bool = True) -> None:
    """Hand the controller tick ``tick``'s observer state and disturbance at hover, and its IMU
    sample unless ``imu`` is False (lost on the way)."""
    encoders = ControlEncoders()
    calls["/stvtol/observer/state"](encoders.state(tick * CLOCK.period_ns, 0.0, -1.0, 0.0, 0.0,
                                                   math.pi / 2, 0.0))
    calls["/stvtol/observer/disturbance"](encoders.disturbance(tick * CLOCK.period_ns, 0.0,
                                                               0.0))
    if imu:
        calls["/stvtol/imu"](_imu(tick))


def test_the_realtime_observer_holds_a_tick_for_its_capture_and_goes_on_without_a_lost_one(
        ros_context):
    observer = ObserverNode(context=ros_context, parameter_overrides=_params(
        lockstep=False, odom_divisor=1, odom_latency_ticks=1, odom_wait_timeout_s=30.0))
    try:
        calls = _callbacks(observer)
        imu, odom = calls["/stvtol/imu"], calls["/stvtol/odom"]
        imu(_imu(0))  # tick 0 expects no capture (ℓ = 1): processed at once
        assert observer.counters["estimates"] == 1
        imu(_imu(1))  # tick 1 expects the capture of tick 0: held
        assert observer.counters["estimates"] == 1 and observer.next_tick == 1
        odom(_odometry(0))
        assert observer.counters["estimates"] == 2
        assert observer.counters["odom_corrections"] == 1
        imu(_imu(2))  # the capture of tick 1 is lost: held while the wait lasts
        assert observer.counters["estimates"] == 2
        observer.set_parameters(_params(odom_wait_timeout_s=0.0))
        imu(_imu(3))  # no wait any more: ticks 2 and 3 go on, predicting, each counted
        assert observer.counters["estimates"] == 4 and observer.next_tick == 4
        assert observer.counters["odom_missing"] == 2
        assert observer.counters["odom_corrections"] == 1
    finally:
        observer.destroy_node()


def test_the_realtime_controller_holds_a_tick_for_its_capture(ros_context):
    controller = ControllerNode(context=ros_context, parameter_overrides=_params(
        lockstep=False, odom_divisor=1, odom_latency_ticks=1, odom_wait_timeout_s=30.0))
    try:
        calls = _callbacks(controller)
        odom = calls["/stvtol/odom"]
        odom(_odometry(0))  # tick 1's capture: tick 1 needs nothing more once its inputs come

        _controller_inputs(calls, 0)
        _controller_inputs(calls, 1)
        assert controller.counters["commands"] == 2 and controller.next_tick == 2
        _controller_inputs(calls, 2)  # expects the capture of tick 1: held
        assert controller.counters["commands"] == 2
        odom(_odometry(1))
        assert controller.counters["commands"] == 3
        assert controller.counters["odom_missing"] == 0
    finally:
        controller.destroy_node()


def test_a_lost_realtime_imu_sample_costs_the_observer_no_tick(ros_context):
    observer = ObserverNode(context=ros_context, parameter_overrides=_params(
        lockstep=False, odom_divisor=0))
    try:
        imu = _callbacks(observer)["/stvtol/imu"]
        imu(_imu(0))
        imu(_imu(3))  # ticks 1 and 2 lost on the way: triggered by tick 3's sample, in order
        assert observer.counters["estimates"] == 4 and observer.next_tick == 4
        assert observer.counters["imu_missing"] == 2
        imu(_imu(2))  # a lost sample that turns up after all: too late, counted
        assert observer.counters["imu_rejected"] == 1 and observer.counters["estimates"] == 4
    finally:
        observer.destroy_node()


def test_the_realtime_controller_gives_up_a_tick_that_lost_its_imu_once_a_later_one_is_complete(
        ros_context):
    controller = ControllerNode(context=ros_context, parameter_overrides=_params(
        lockstep=False, odom_divisor=0))
    try:
        calls = _callbacks(controller)
        calls["/stvtol/odom"](_odometry(0))

        _controller_inputs(calls, 0)
        _controller_inputs(calls, 1, imu=False)  # its IMU sample is lost: tick 1 cannot complete
        assert controller.counters["commands"] == 1 and controller.next_tick == 1
        _controller_inputs(calls, 2)
        assert controller.counters["commands"] == 2 and controller.next_tick == 3
        assert controller.counters["ticks_skipped"] == 1
    finally:
        controller.destroy_node()

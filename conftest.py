"""Workspace-wide pytest setup: keep DDS on loopback and give each test run its own domain.

A run takes the first free ROS domain in 101..230 by holding an exclusive lock file for its
lifetime, so parallel test runs on one machine never share a domain (and never cross-talk).
"""

from __future__ import annotations

import os

import pytest

from stvtol_common.domain import reserve_domain_id

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "1")
_DOMAIN = reserve_domain_id()
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN.domain_id)


def pytest_report_header(config: pytest.Config) -> str:
    return f"ROS_DOMAIN_ID={_DOMAIN.domain_id} (reserved), ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"


@pytest.fixture
def ros_context():
    """A fresh, initialised rclpy Context for one test; shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=_DOMAIN.domain_id)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)

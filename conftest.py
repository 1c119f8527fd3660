"""Workspace-wide pytest setup: keep DDS on loopback and give every test a ROS domain of its own.

A domain is reserved by holding an exclusive lock file (stvtol_common.domain), so parallel test
runs on one machine never share one. Each test gets a fresh domain (``ROS_DOMAIN_ID`` set for
the test and its subprocesses, chosen round-robin over 101..230 so that a domain comes back only
after a hundred other tests): a node or process that outlives a failing test cannot talk to the
next one. Module-scoped fixtures run in the session's domain.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator

import pytest

from stvtol_common.domain import FIRST_DOMAIN, LAST_DOMAIN, reserve_domain_id

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "1")
_SESSION_DOMAIN = reserve_domain_id()
os.environ["ROS_DOMAIN_ID"] = str(_SESSION_DOMAIN.domain_id)
_ROUND_ROBIN = itertools.count(_SESSION_DOMAIN.domain_id + 1)


def pytest_report_header(config: pytest.Config) -> str:
    return (f"ROS_DOMAIN_ID={_SESSION_DOMAIN.domain_id} (session; each test reserves its own), "
            "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST")


@pytest.fixture(autouse=True)
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A freshly reserved ROS domain for this test (also in its subprocesses' environment)."""
    span = LAST_DOMAIN - FIRST_DOMAIN + 1
    start = FIRST_DOMAIN + (next(_ROUND_ROBIN) - FIRST_DOMAIN) % span
    reservation = reserve_domain_id(start=start)
    monkeypatch.setenv("ROS_DOMAIN_ID", str(reservation.domain_id))
    try:
        yield reservation.domain_id
    finally:
        reservation.release()


@pytest.fixture
def ros_context(ros_domain: int) -> Iterator[object]:
    """A fresh, initialised rclpy Context on this test's domain; shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)

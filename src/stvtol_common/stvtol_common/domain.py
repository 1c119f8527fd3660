"""Reserve a ROS domain id for one process tree (tests, the graph runner).

A domain is reserved by holding an exclusive ``fcntl`` lock on
``$TMPDIR/stvtol-ros-domain-<id>.lock``; the lock is released when the process exits, so a
crashed run never leaks a domain. No rclpy import: usable before ``rclpy.init``.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass
from typing import IO

# Fast DDS computes ports as 7400 + 250·domain (+ offsets); 232 is the largest valid domain.
FIRST_DOMAIN = 101
LAST_DOMAIN = 230


@dataclass
class DomainReservation:
    """A held domain id; keep the object alive for as long as the domain is in use."""

    domain_id: int
    lock_file: IO[bytes]

    def release(self) -> None:
        """Give the domain back (also happens automatically at process exit)."""
        self.lock_file.close()


def reserve_domain_id(first: int = FIRST_DOMAIN, last: int = LAST_DOMAIN,
                      start: int | None = None) -> DomainReservation:
    """Return the first domain in ``[first, last]``, searching from ``start`` (default: one
    derived from the process id), that no other process holds.

    Raises ``RuntimeError`` naming the range when all are taken.
    """
    lock_dir = tempfile.gettempdir()
    if start is None:
        start = first + os.getpid() % (last - first + 1)
    for offset in range(last - first + 1):
        domain = first + (start - first + offset) % (last - first + 1)
        handle = open(os.path.join(lock_dir, f"stvtol-ros-domain-{domain}.lock"), "wb")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return DomainReservation(domain, handle)
    raise RuntimeError(f"no free ROS domain id in {first}..{last}: all are held by other runs")

"""How a real-time run favours the processes whose timing is the experiment (docs/design.md §4).

Light on purpose (no rclpy): :func:`realtime_scheduling_refused` tries :func:`set_nice` in a
child Python that imports only this module.
"""

from __future__ import annotations

import os
import subprocess
import sys

from stvtol_bringup.graph import FLIGHT_STACK_PROCESS

#: Real-time mode: the nice value of each process whose timing is the experiment (−20 is the
#: most favoured; everything else — the recorder, the runner, other work on the machine —
#: stays at 0 and gets ≈ 1 % of a core's share against a −20 process). The plant (it stands for
#: physics, which is never late, and its steps are the clock) and the capture chain (mocap
#: emulator → flight stack, whose command is due before the plant's next step) at −20; the
#: wind and setpoint nodes, whose samples are due a whole tick later, at −10. Nice, not
#: SCHED_FIFO: under SCHED_FIFO the flight stack's executor thread and Fast DDS's asynchronous
#: writer thread, of equal priority, spun against each other for minutes (seen on the 2-core
#: VM, intermittently); the fair scheduler cannot starve a thread that way.
REALTIME_NICE = {"plant": -20, "mocap_emulator": -20, FLIGHT_STACK_PROCESS: -20,
                 "fawg": -10, "dryden": -10, "setpoint": -10}


def set_nice(nice: int) -> None:
    """Give this process (in a session of its own) the nice value ``nice``: its own and, where
    the kernel groups each session's processes for fair scheduling (``sched_autogroup``), its
    group's — otherwise a process's nice weighs only against its own session's processes, and
    every node is a session of its own."""
    os.setpriority(os.PRIO_PROCESS, 0, nice)
    if os.path.exists("/proc/self/autogroup"):
        with open("/proc/self/autogroup", "w") as autogroup:
            autogroup.write(str(nice))


def realtime_scheduling_refused() -> str | None:
    """None when this machine lets a child process in a session of its own lower its nice
    value to −20 (root or CAP_SYS_NICE), else why not."""
    try:
        result = subprocess.run(
            [sys.executable, "-c", "from stvtol_bringup.scheduling import set_nice; "
             "set_nice(-20)"], capture_output=True, text=True, timeout=60,
            start_new_session=True)
    except (OSError, subprocess.TimeoutExpired) as error:
        return str(error)
    if result.returncode == 0:
        return None
    lines = result.stderr.strip().splitlines()
    return lines[-1] if lines else f"exit status {result.returncode}"


#: Real-time mode on a machine with two cores or more: the processes of the capture chain
#: (mocap emulator → flight stack, whose work in a tick comes one after the other) get the
#: last core; every other process of the run — the rest of the world, the recorder, a live
#: view — the others. The plant's step and the run's own other work then never delay the
#: chain; other work on the machine should stay off that core too (docs/design.md §4).
CAPTURE_CHAIN = ("mocap_emulator", FLIGHT_STACK_PROCESS)


def realtime_cpus(name: str) -> set[int] | None:
    """The CPUs real-time process ``name`` is pinned to (None: not pinned — one core)."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        return None
    return {cpus[-1]} if name in CAPTURE_CHAIN else set(cpus[:-1])

"""Mocap pose bridge and mocap emulator for stvtol (docs/design.md §3): ROS-free cores + nodes."""

"""Mocap pose bridge and mocap emulator for stvtol (DESIGN.md §3): ROS-free cores + nodes."""

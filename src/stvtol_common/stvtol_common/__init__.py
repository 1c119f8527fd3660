"""Shared ROS glue for the stvtol nodes (QoS, tick stamps, frames, parameters, entry points)."""

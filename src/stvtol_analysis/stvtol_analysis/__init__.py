"""Offline analysis of stvtol runs (docs/design.md §9): bags → metrics → tables, figures, report.

No ROS runtime: bags are read with ``rosbags``; everything else is numpy/scipy/matplotlib.
"""

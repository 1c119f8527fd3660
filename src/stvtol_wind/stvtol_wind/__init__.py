"""Wind disturbances for stvtol (docs/design.md §6).

ROS-free, batch-ready cores: :mod:`lumped` (the paper's §4.2 lumped Dryden disturbance),
:mod:`mil8785c` + :mod:`shaping_filters` + :mod:`dryden_wind` (physical MIL-F-8785C Dryden
wind), and the fan-array wind generator :mod:`fawg_geometry`, :mod:`fawg_profile`,
:mod:`fawg_flow`, :mod:`fawg_generator`. The ROS nodes are :mod:`dryden_node` and
:mod:`fawg_node`.
"""

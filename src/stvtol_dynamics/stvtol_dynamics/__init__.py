"""ST-VTOL vehicle plant: parameters, propulsion, aerodynamics, actuators, 3-/6-DOF models.

The modules here import neither rclpy nor message types (docs/design.md §2); the ``plant`` node in
``stvtol_dynamics.plant_node`` is the only ROS adapter.
"""

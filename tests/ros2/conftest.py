"""pytest: the scenario driver and the namespace harness are helpers, not test modules.

The driver imports rclpy at module level and runs only inside a network namespace.
"""

collect_ignore = ["_ros2_driver.py", "_ros2_harness.py"]

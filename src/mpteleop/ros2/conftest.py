"""pytest: skip the docstring collection of the ROS modules where ROS 2 is not installed.

The test suite runs ``--doctest-modules`` over the package; :mod:`convert`, :mod:`node`,
:mod:`sim` and :mod:`world_msgs` import the ROS 2 message packages and rclpy (the ``ros2``
extra) at module level, so without them they cannot be imported for collection. They have
no doctests; their tests are in ``tests/ros2`` (skipped with the reason there).
"""

import importlib.util

collect_ignore = ["conftest.py"]
if importlib.util.find_spec("rclpy") is None or importlib.util.find_spec("geometry_msgs") is None:
    collect_ignore += ["convert.py", "node.py", "sim.py", "world_msgs.py"]

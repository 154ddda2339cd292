"""ROS 2 integration: the assistance as a node between a joystick and a robot.

:mod:`~mpteleop.ros2.params`, :mod:`~mpteleop.ros2.inputs` and
:mod:`~mpteleop.ros2.session` are plain Python (testable without ROS); the node
(:mod:`~mpteleop.ros2.node`), the simulated robot (:mod:`~mpteleop.ros2.sim`) and the
message conversions (:mod:`~mpteleop.ros2.convert`) need the ``ros2`` extra
(``pip install 'mpteleop[ros2]'``: rclpy and the message packages of ROS 2 Kilted from
PyPI, Linux x86_64, Python 3.11 wheels). Start it with ``mpteleop ros2``.
"""

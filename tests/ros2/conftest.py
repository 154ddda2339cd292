"""pytest: helpers of the ROS 2 tests.

The scenario driver and the namespace harness are helper modules, not test modules (the
driver imports rclpy at module level and runs only inside a network namespace).
"""

import time

import pytest

collect_ignore = ["_ros2_driver.py", "_ros2_harness.py"]


@pytest.fixture(scope="session")
def warm_jit():
    """Compile the kernels the node uses once, in this process, before any node starts.

    Numba writes them to its on-disk cache, and the node processes started later load them
    from there. On a cold cache (a fresh clone) every node process would otherwise
    compile them at start-up, for minutes on a loaded machine.
    """
    from mpteleop.ros2.params import build_config
    from mpteleop.ros2.session import AssistSession
    from mpteleop.ros2.vehicle import OdometryVehicle

    for policy in ("adaptive", "none"):
        cfg = build_config({"condition": policy})
        AssistSession(cfg, OdometryVehicle(time.monotonic)).warm_up()

"""Run ROS 2 processes inside a private network namespace with only loopback up.

DDS discovery multicasts on every interface, so nothing that starts a ROS node may run on
the machine's real interfaces: each scenario runs as
``unshare -n sh -c 'ip link set lo up && exec python driver ...'`` (root), or with
``unshare -rn`` (an unprivileged user namespace) where that works. Every process the
scenario starts inherits the namespace, so they discover each other and nothing else.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

DRIVER = Path(__file__).with_name("_ros2_driver.py")
_LO_UP = 'ip link set lo up && exec "$0" "$@"'


def ros2_missing() -> str | None:
    """Why ROS 2 cannot be used here, or None."""
    try:
        import diagnostic_msgs.msg  # noqa: F401
        import geometry_msgs.msg  # noqa: F401
        import nav_msgs.msg  # noqa: F401
        import rclpy  # noqa: F401
        import sensor_msgs.msg  # noqa: F401
        import visualization_msgs.msg  # noqa: F401
    except ImportError as exc:
        return f"ROS 2 is not installed ({exc}); pip install -e '.[ros2]'"
    return None


@functools.cache
def netns_prefix() -> tuple[str, ...] | None:
    """The command prefix that runs a program in a fresh loopback-only namespace."""
    if not (shutil.which("unshare") and shutil.which("ip")):
        return None
    for flags in (("-n",), ("-rn",)):
        prefix = ("unshare", *flags, "sh", "-c", _LO_UP)
        probe = subprocess.run(
            [*prefix, "ip", "-o", "link", "show", "up"], capture_output=True, text=True, check=False
        )
        links = [line.split(":")[1].strip() for line in probe.stdout.splitlines() if ":" in line]
        if probe.returncode == 0 and links == ["lo"]:
            return prefix
    return None


def skip_reason() -> str | None:
    """Why the ROS 2 scenarios cannot run here, or None."""
    missing = ros2_missing()
    if missing:
        return missing
    if netns_prefix() is None:
        return (
            "cannot make a loopback-only network namespace (needs `unshare` from util-linux, "
            "`ip` from iproute2, and root or unprivileged user namespaces)"
        )
    return None


def run_scenario(name: str, tmp_path: Path, timeout: float = 120.0, **options) -> dict:
    """Run the driver's scenario ``name`` in a new namespace; returns its JSON result."""
    prefix = netns_prefix()
    assert prefix is not None
    env = {
        **os.environ,
        "ROS_LOG_DIR": str(tmp_path / "ros_log"),
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
        "PYTHONUNBUFFERED": "1",
    }
    cmd = [*prefix, sys.executable, str(DRIVER), name, json.dumps(options), str(tmp_path)]
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=timeout, env=env, check=False
    )
    lines = [line for line in proc.stdout.splitlines() if line.startswith("RESULT ")]
    if proc.returncode != 0 or not lines:
        raise AssertionError(
            f"scenario {name} failed (exit {proc.returncode})\n"
            f"stdout:\n{proc.stdout[-4000:]}\nstderr:\n{proc.stderr[-4000:]}"
        )
    return json.loads(lines[-1].removeprefix("RESULT "))

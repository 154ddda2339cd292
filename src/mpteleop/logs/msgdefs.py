"""ROS 2 message definitions (``ros2msg`` text) of the session-log channels.

Standard types (``sensor_msgs/msg/Joy``, ``geometry_msgs/msg/Twist``, ``nav_msgs/msg/Path``,
``geometry_msgs/msg/PoseStamped``) carry their field lists as ROS 2 defines them, so the logs
open in Foxglove and ROS 2 tools; mpteleop's own records are ``mpteleop_msgs/msg/*`` types
written the same way (any ``ros2msg`` reader decodes them from the schema in the file).
A schema is the type's definition followed by each dependency, separated by a line of
``=`` and a ``MSG: package/Type`` line.
"""

from __future__ import annotations

_SEP = "=" * 80

_DEPS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\nPose pose\n",
}

_MAIN = {
    "sensor_msgs/msg/Joy": (
        "std_msgs/Header header\nfloat32[] axes\nint32[] buttons\n",
        ("std_msgs/Header", "builtin_interfaces/Time"),
    ),
    "geometry_msgs/msg/Twist": (
        "Vector3 linear\nVector3 angular\n",
        ("geometry_msgs/Vector3",),
    ),
    "geometry_msgs/msg/PoseStamped": (
        _DEPS["geometry_msgs/PoseStamped"],
        (
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
        ),
    ),
    "nav_msgs/msg/Path": (
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
        (
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseStamped",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
        ),
    ),
    # one input tick of the teleoperation loop: what it was given and what it did
    "mpteleop_msgs/msg/Tick": (
        (
            "std_msgs/Header header\n"
            "uint32 tick\n"
            "float64 t\n"
            "bool has_reading\n"
            "float64[] reading\n"
            "float64[] stick\n"
            "int32 index\n"
            "bool new_input\n"
            "bool switched\n"
            "bool stale\n"
            "uint32 n_candidates\n"
            "float64 overrun_s\n"
        ),
        ("std_msgs/Header", "builtin_interfaces/Time"),
    ),
    # the available set offered at a new input and the belief weights of its members
    "mpteleop_msgs/msg/AvailableSet": (
        "std_msgs/Header header\nint32 selected\nint32[] indices\nfloat32[] weights\n",
        ("std_msgs/Header", "builtin_interfaces/Time"),
    ),
    "mpteleop_msgs/msg/BeliefSummary": (
        "std_msgs/Header header\nfloat64[] mean\nfloat64[] std\nuint32[] n_available_next\n",
        ("std_msgs/Header", "builtin_interfaces/Time"),
    ),
    "mpteleop_msgs/msg/Metrics": (
        (
            "std_msgs/Header header\n"
            "float64 input_rate_hz\n"
            "float64 steering_entropy\n"
            "float64 distance_to_path_m\n"
            "float64 progress\n"
            "float64 lap_time_s\n"
            "float64 overrun_max_s\n"
        ),
        ("std_msgs/Header", "builtin_interfaces/Time"),
    ),
}


def schema_text(datatype: str) -> str:
    """The ``ros2msg`` schema text of ``datatype`` (e.g. ``"sensor_msgs/msg/Joy"``)."""
    body, deps = _MAIN[datatype]
    parts = [body]
    for dep in deps:
        parts.append(f"{_SEP}\nMSG: {dep}\n{_DEPS[dep]}")
    return "\n".join(parts)


#: Channel topic → datatype of a session log.
CHANNELS: dict[str, str] = {
    "/joy": "sensor_msgs/msg/Joy",
    "/teleop/tick": "mpteleop_msgs/msg/Tick",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/teleop/primitive": "nav_msgs/msg/Path",
    "/vehicle/pose": "geometry_msgs/msg/PoseStamped",
    "/teleop/available": "mpteleop_msgs/msg/AvailableSet",
    "/teleop/belief": "mpteleop_msgs/msg/BeliefSummary",
    "/teleop/metrics": "mpteleop_msgs/msg/Metrics",
}

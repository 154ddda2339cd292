"""The walker model's sizes, importable without pinocchio (the command line's choices)."""

#: The model sizes: actuated joints (legs only, or legs and waist).
JOINT_COUNTS = (12, 15)
#: The model the shipped gait, library and studies use: the paper's 6-DoF base and 15 joints.
DEFAULT_JOINTS = 15


def check_joints(joints: int) -> int:
    """``joints`` as an int if it is one of :data:`JOINT_COUNTS`, else ValueError."""
    if joints not in JOINT_COUNTS:
        raise ValueError(f"joints must be one of {JOINT_COUNTS}, got {joints!r}")
    return int(joints)

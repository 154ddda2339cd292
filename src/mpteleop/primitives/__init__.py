"""Forward-arc motion primitives, their snap-continuous transitions and libraries."""

from mpteleop.primitives.kinematics import MotionState, advance, evaluate
from mpteleop.primitives.library import (
    ForwardArcLibrary,
    LibraryConfig,
    air_library,
    forward_arcs,
    ground_library,
)
from mpteleop.primitives.reference import (
    FLAT_OUTPUT_KEYS,
    ReferenceTrajectory,
    flat_output_keys,
)
from mpteleop.primitives.trajectory import Segment, Trajectory

__all__ = [
    "FLAT_OUTPUT_KEYS",
    "ForwardArcLibrary",
    "LibraryConfig",
    "MotionState",
    "ReferenceTrajectory",
    "Segment",
    "Trajectory",
    "advance",
    "air_library",
    "evaluate",
    "flat_output_keys",
    "forward_arcs",
    "ground_library",
]

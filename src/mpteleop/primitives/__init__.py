"""Forward-arc motion primitives, their snap-continuous transitions and libraries."""

from mpteleop.primitives.kinematics import MotionState, advance, evaluate
from mpteleop.primitives.library import (
    ForwardArcLibrary,
    LibraryConfig,
    air_library,
    forward_arcs,
    ground_library,
)
from mpteleop.primitives.trajectory import Segment, Trajectory

__all__ = [
    "ForwardArcLibrary",
    "LibraryConfig",
    "MotionState",
    "Segment",
    "Trajectory",
    "advance",
    "air_library",
    "evaluate",
    "forward_arcs",
    "ground_library",
]

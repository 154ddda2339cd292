"""The reference contract: what the executed trajectory hands a vehicle.

A *flat-output sample* (RotorPy's naming) is a dict of NumPy arrays in the world frame.
:meth:`mpteleop.primitives.Trajectory.sample` returns it for M times at once, every entry
with a leading axis of length M:

============ ========== ====== =============================================
key          shape      unit   meaning
============ ========== ====== =============================================
``x``        (M, 3)     m      position
``x_dot``    (M, 3)     m/s    velocity
``x_ddot``   (M, 3)     m/s²   acceleration
``x_dddot``  (M, 3)     m/s³   jerk
``x_ddddot`` (M, 3)     m/s⁴   snap
``yaw``      (M,)       rad    yaw (= heading for forward-arc primitives)
``yaw_dot``  (M,)       rad/s  yaw rate
``yaw_ddot`` (M,)       rad/s² yaw acceleration
============ ========== ====== =============================================

A sample requested up to derivative ``order`` carries the keys of
:func:`flat_output_keys`. :meth:`Trajectory.flat_output` gives one sample, shapes (3,) and
scalars. Vehicles take any object with this ``sample`` method (:class:`ReferenceTrajectory`).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

#: Position derivatives, in order (velocity … snap).
DERIVATIVE_KEYS = ("x_dot", "x_ddot", "x_dddot", "x_ddddot")
#: Every key of a full (order 4) flat-output sample.
FLAT_OUTPUT_KEYS = ("x", *DERIVATIVE_KEYS, "yaw", "yaw_dot", "yaw_ddot")


def flat_output_keys(order: int) -> tuple[str, ...]:
    """Keys of a sample up to position derivative ``order`` (0–4)."""
    if order not in range(5):
        raise ValueError(f"order must be 0..4, got {order!r}")
    yaw = ("yaw", "yaw_dot", "yaw_ddot")[: 1 + min(order, 2)]
    return ("x", *DERIVATIVE_KEYS[:order], *yaw)


@runtime_checkable
class ReferenceTrajectory(Protocol):
    """A reference a vehicle can track: flat outputs at any sorted times."""

    def sample(self, times: np.ndarray, order: int = 4) -> dict[str, np.ndarray]:
        """Flat outputs at sorted ``times`` (M,) s; see the module docstring."""
        ...

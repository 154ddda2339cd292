"""Evaluation metrics for teleoperation trials (DESIGN.md §6; paper Sect. 4.1).

Pure NumPy functions over plain arrays or a :class:`TrialResult`; see ``docs/metrics.md``.
"""

from mpteleop.metrics.entropy import (
    BIN_LABELS,
    SteeringEntropyResult,
    bin_counts,
    entropy_bin_edges,
    entropy_from_counts,
    error_bins,
    prediction_error,
    sample_at_rate,
    steering_alpha,
    steering_entropy,
    steering_entropy_histogram,
)

__all__ = [
    "BIN_LABELS",
    "SteeringEntropyResult",
    "bin_counts",
    "entropy_bin_edges",
    "entropy_from_counts",
    "error_bins",
    "prediction_error",
    "sample_at_rate",
    "steering_alpha",
    "steering_entropy",
    "steering_entropy_histogram",
]

"""Evaluation metrics for teleoperation trials (paper Sect. 4.1; docs/metrics.md).

Pure NumPy functions over plain arrays or a :class:`TrialResult`; definitions and
conventions are in ``docs/metrics.md``.

- :mod:`~mpteleop.metrics.entropy`: joystick steering entropy (Eq. 17–18) and its α.
- :mod:`~mpteleop.metrics.frequency`: input events per second / per walking step.
- :mod:`~mpteleop.metrics.path`: distance to a reference path, progress, lap time.
- :mod:`~mpteleop.metrics.subsample`: size of the available primitive set over time.
- :mod:`~mpteleop.metrics.result`: :class:`TrialResult`, :class:`TrialStatus`,
  :func:`summarize`.
- :mod:`~mpteleop.metrics.aggregate`: mean ± std and relative change for report tables.
"""

from mpteleop.metrics.aggregate import (
    MeanStd,
    condition_table,
    group_values,
    mean_std,
    relative_change,
)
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
from mpteleop.metrics.frequency import (
    InputFrequency,
    InputsPerStep,
    input_events,
    input_frequency,
    inputs_per_step,
)
from mpteleop.metrics.path import (
    LapProgress,
    PathDistance,
    PolylineProjection,
    cumulative_arc_length,
    distance_to_path,
    lap_progress,
    path_distance_stats,
    polyline_length,
    project_to_polyline,
)
from mpteleop.metrics.result import TrialResult, TrialStatus, summarize
from mpteleop.metrics.subsample import SubsampleStats, subsample_sizes, subsample_stats

__all__ = [
    "BIN_LABELS",
    "InputFrequency",
    "InputsPerStep",
    "LapProgress",
    "MeanStd",
    "PathDistance",
    "PolylineProjection",
    "SteeringEntropyResult",
    "SubsampleStats",
    "TrialResult",
    "TrialStatus",
    "bin_counts",
    "condition_table",
    "cumulative_arc_length",
    "distance_to_path",
    "entropy_bin_edges",
    "entropy_from_counts",
    "error_bins",
    "group_values",
    "input_events",
    "input_frequency",
    "inputs_per_step",
    "lap_progress",
    "mean_std",
    "path_distance_stats",
    "polyline_length",
    "prediction_error",
    "project_to_polyline",
    "relative_change",
    "sample_at_rate",
    "steering_alpha",
    "steering_entropy",
    "steering_entropy_histogram",
    "subsample_sizes",
    "subsample_stats",
    "summarize",
]
